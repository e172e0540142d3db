//! `UrArm`: a UR5e under TCP velocity control through RTDE and the project's control program.
//!
//! Connecting negotiates RTDE protocol 2, sets up the output and input recipes, starts the
//! synchronisation and sends the control program ([`super::program`]) to the script port.
//! Every RTDE cycle inside [`RobotArm::step`] writes the twist with an advanced counter and
//! reads the robot's state, so the controller-side watchdog stops the arm as soon as the host's
//! control loop stops calling `step`. A lost connection, a protective or emergency stop, the
//! watchdog or an ended program disarms the driver: every later command is refused with
//! [`UrError::NotArmed`] until [`UrArm::rearm`] (the operator, from the app).
//!
//! Always drive it behind [`crate::SafeArm`] (see [`crate::open_bench`]): the limits hold
//! whatever a model outputs.

use std::io::Write;
use std::net::{TcpStream, ToSocketAddrs};
use std::time::{Duration, Instant};

use glam::DVec3;

use super::config::Ur5eConfig;
use super::dashboard::Dashboard;
use super::error::{UrError, UrResult};
use super::frames::{base_from_workspace, workspace_from_base};
use super::modes::{RobotMode, RuntimeState, SafetyMode};
use super::program::{self, ProgramParams, STATE_RUNNING, STATE_WATCHDOG};
use super::rtde::{ControllerVersion, RtdeClient, RtdeError, Value};
use crate::arm::{ArmCapabilities, RobotArm};
use crate::config::BenchConfig;
use crate::error::HwResult;
use crate::pose::Pose;
use crate::twist::Twist;

/// What the controller reported in its latest data package.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobotState {
    /// Controller time, seconds.
    pub timestamp_secs: f64,
    /// Actual TCP pose in the base frame: metres and rotation vector (rad).
    pub tcp_in_base: [f64; 6],
    /// Actual TCP speed in the base frame: m/s and rad/s.
    pub tcp_speed_in_base: [f64; 6],
    /// Actual joint positions, radians.
    pub joints_rad: [f64; 6],
    /// Robot mode.
    pub robot_mode: RobotMode,
    /// Safety mode.
    pub safety_mode: SafetyMode,
    /// Program runtime state.
    pub runtime_state: RuntimeState,
    /// The control program's state register.
    pub program_state: i32,
    /// The counter the program last saw.
    pub counter_seen: i32,
    /// Id of the last finished move.
    pub move_done: i32,
}

impl RobotState {
    fn from_values(v: &[Value]) -> UrResult<Self> {
        let bad = |what: &str| UrError::Connection(format!("data package: `{what}` has the wrong type"));
        let f = |i: usize, what: &str| v.get(i).and_then(Value::as_f64).ok_or_else(|| bad(what));
        let v6 = |i: usize, what: &str| v.get(i).and_then(Value::as_vector6d).ok_or_else(|| bad(what));
        let int = |i: usize, what: &str| v.get(i).and_then(Value::as_i64).ok_or_else(|| bad(what));
        let s = Self {
            timestamp_secs: f(0, "timestamp")?,
            tcp_in_base: v6(1, "actual_TCP_pose")?,
            tcp_speed_in_base: v6(2, "actual_TCP_speed")?,
            joints_rad: v6(3, "actual_q")?,
            robot_mode: RobotMode::from_code(int(4, "robot_mode")? as i32),
            safety_mode: SafetyMode::from_code(int(5, "safety_mode")? as i32),
            runtime_state: RuntimeState::from_code(int(6, "runtime_state")? as u32),
            program_state: int(7, "program state register")? as i32,
            counter_seen: int(8, "counter register")? as i32,
            move_done: int(9, "move register")? as i32,
        };
        if !s.tcp_in_base.iter().all(|v| v.is_finite()) {
            return Err(UrError::Connection(format!(
                "data package: non-finite value in `actual_TCP_pose`: {:?}",
                s.tcp_in_base
            )));
        }
        Ok(s)
    }
}

/// The UR5e driver.
#[derive(Debug)]
pub struct UrArm {
    name: String,
    cfg: Ur5eConfig,
    control_period_secs: f64,
    centre_in_base_m: DVec3,
    params: ProgramParams,
    rtde: Option<RtdeClient>,
    controller_version: Option<ControllerVersion>,
    latest: Option<RobotState>,
    command: Twist,
    counter: i32,
    move_id: i32,
    disarmed: Option<String>,
}

impl UrArm {
    /// A real arm (or its twin, treated as the arm it stands in for): an operator's go before it
    /// moves, one motion at a time, in real time.
    pub const CAPABILITIES: ArmCapabilities = ArmCapabilities {
        needs_operator_go: true,
        steps_in_lockstep: false,
        one_motion_at_a_time: true,
    };

    /// The name of the UR5e at `host` ("UR5e at 192.168.1.10").
    pub fn name_at(host: &str) -> String {
        format!("UR5e at {host}")
    }

    /// Connect to the controller named in `bench.robot.ur5e`, send the control program and
    /// wait until it runs.
    pub fn connect(bench: &BenchConfig) -> UrResult<Self> {
        let cfg = bench.robot.ur5e.clone();
        cfg.validate()?;
        let mut arm = Self {
            name: Self::name_at(&cfg.host),
            params: ProgramParams::for_arm(&bench.arm, cfg.watchdog_secs),
            cfg,
            control_period_secs: bench.arm.control_period_secs,
            centre_in_base_m: DVec3::from_array(bench.workspace.centre_in_base_m),
            rtde: None,
            controller_version: None,
            latest: None,
            command: Twist::ZERO,
            counter: 0,
            move_id: 0,
            disarmed: Some("not started".into()),
        };
        arm.open_rtde()?;
        arm.start_program()?;
        Ok(arm)
    }

    fn timeout(&self) -> Duration {
        Duration::from_secs_f64(self.cfg.timeout_secs)
    }

    fn open_rtde(&mut self) -> UrResult<()> {
        let mut c = RtdeClient::connect(self.cfg.address(self.cfg.rtde_port), self.timeout())?;
        c.negotiate_protocol_version()?;
        self.controller_version = Some(c.controller_version()?);
        let outputs = program::output_variables();
        let inputs = program::input_variables();
        c.setup_outputs(
            self.cfg.rtde_frequency_hz,
            &outputs.iter().map(String::as_str).collect::<Vec<_>>(),
        )?;
        // A previous connection of ours may still hold the inputs for a moment after it closed
        // (the controller answers IN_USE): try again until the timeout.
        let names: Vec<&str> = inputs.iter().map(String::as_str).collect();
        let deadline = Instant::now() + self.timeout();
        loop {
            match c.setup_inputs(&names) {
                Ok(_) => break,
                Err(RtdeError::RecipeRefused { reason, .. })
                    if reason == "IN_USE" && Instant::now() < deadline =>
                {
                    std::thread::sleep(Duration::from_millis(10));
                }
                Err(e) => return Err(e.into()),
            }
        }
        c.start()?;
        let state = RobotState::from_values(&c.receive_outputs()?)?;
        // Continue from what the controller holds, so that a reconnect is not a new move.
        self.counter = state.counter_seen;
        self.move_id = state.move_done;
        self.latest = Some(state);
        self.rtde = Some(c);
        Ok(())
    }

    /// The controller's software version.
    pub fn controller_version(&self) -> Option<ControllerVersion> {
        self.controller_version
    }

    /// The latest state the controller reported.
    pub fn robot_state(&self) -> Option<RobotState> {
        self.latest
    }

    /// Why the driver refuses commands, if it does.
    pub fn disarmed_reason(&self) -> Option<&str> {
        self.disarmed.as_deref()
    }

    /// A dashboard connection to this arm's controller.
    pub fn dashboard(&self) -> UrResult<Dashboard> {
        Dashboard::connect(self.cfg.address(self.cfg.dashboard_port), self.timeout())
    }

    fn send_program(&self) -> UrResult<()> {
        let addr = self.cfg.address(self.cfg.script_port);
        let a = addr
            .to_socket_addrs()
            .map_err(|e| UrError::Connection(format!("resolving {addr}: {e}")))?
            .next()
            .ok_or_else(|| UrError::Connection(format!("{addr} resolved to nothing")))?;
        let mut s = TcpStream::connect_timeout(&a, self.timeout())
            .map_err(|e| UrError::Connection(format!("script port {addr}: {e}")))?;
        s.write_all(program::script(&self.params).as_bytes())
            .and_then(|()| s.shutdown(std::net::Shutdown::Write))
            .map_err(|e| UrError::Connection(format!("sending the control program to {addr}: {e}")))
    }

    fn start_program(&mut self) -> UrResult<()> {
        let s = self
            .latest
            .ok_or_else(|| UrError::Connection("no data from the controller".into()))?;
        if s.robot_mode != RobotMode::Running || !s.safety_mode.allows_motion() {
            let reason = format!(
                "the arm is in robot mode {} and safety mode {}: power it on, release the brakes and clear any stop",
                s.robot_mode, s.safety_mode
            );
            self.disarmed = Some(reason.clone());
            return Err(UrError::NotArmed(reason));
        }
        self.send_program()?;
        let deadline = Instant::now() + 3 * self.timeout();
        loop {
            let s = self.exchange_raw(program::mode::STOP, [0.0; 6])?;
            if s.program_state == STATE_RUNNING && s.runtime_state == RuntimeState::Playing {
                break;
            }
            if Instant::now() > deadline {
                let reason = format!(
                    "the control program did not start (runtime state {}, program state {})",
                    s.runtime_state, s.program_state
                );
                self.disarmed = Some(reason.clone());
                return Err(UrError::NotArmed(reason));
            }
        }
        self.command = Twist::ZERO;
        self.disarmed = None;
        Ok(())
    }

    /// Clear a stop and arm the driver again: reconnect when the connection was lost, unlock a
    /// protective stop through the dashboard, send the control program again. An emergency
    /// stop must be released at the robot first.
    pub fn rearm(&mut self) -> UrResult<()> {
        let mut dash = self.dashboard()?;
        match dash.safety_status()? {
            SafetyMode::ProtectiveStop => dash.unlock_protective_stop()?,
            m if !m.allows_motion() => {
                return Err(UrError::NotArmed(format!(
                    "safety mode {m}: release the stop at the robot first"
                )));
            }
            _ => {}
        }
        dash.close_safety_popup()?;
        if self.rtde.is_none() {
            self.open_rtde()?;
        } else {
            // Read the state after the unlock.
            self.exchange_raw(program::mode::STOP, [0.0; 6])?;
        }
        self.start_program()
    }

    /// The socket failed: close it, disarm, and say so.
    fn lose_connection(&mut self, e: &dyn std::fmt::Display) -> UrError {
        if let Some(c) = self.rtde.take() {
            c.shutdown();
        }
        let reason = format!("connection lost: {e}");
        self.disarm(reason.clone());
        UrError::Connection(reason)
    }

    fn disarm(&mut self, reason: String) {
        log::warn!("{}: {reason}", self.name);
        self.disarmed = Some(reason);
    }

    /// One RTDE cycle: write the registers (counter advanced), read the state. Errors of the
    /// connection drop it.
    fn exchange_raw(&mut self, mode: i32, values: [f64; 6]) -> UrResult<RobotState> {
        let Some(c) = self.rtde.as_mut() else {
            return Err(UrError::NotArmed("not connected".into()));
        };
        self.counter = self.counter.wrapping_add(1);
        let mut inputs = vec![
            Value::Int32(self.counter),
            Value::Int32(mode),
            Value::Int32(self.move_id),
        ];
        inputs.extend(values.iter().map(|v| Value::Double(*v)));
        let result = c
            .send_inputs(&inputs)
            .and_then(|()| c.receive_outputs())
            .map_err(UrError::from)
            .and_then(|v| RobotState::from_values(&v));
        match result {
            Ok(s) => {
                self.latest = Some(s);
                Ok(s)
            }
            Err(e) => Err(self.lose_connection(&e)),
        }
    }

    /// Take the newest state waiting on the socket (after the host fell behind) and check it.
    fn catch_up(&mut self) -> UrResult<()> {
        if self.disarmed.is_some() {
            return Ok(());
        }
        let Some(c) = self.rtde.as_mut() else {
            return Ok(());
        };
        match c.newest_waiting_outputs() {
            Ok(Some(v)) => {
                let s = RobotState::from_values(&v)?;
                self.latest = Some(s);
                self.check(s)
            }
            Ok(None) => Ok(()),
            Err(e) => Err(self.lose_connection(&e)),
        }
    }

    /// One cycle while armed: stops of any kind disarm and are errors.
    fn exchange(&mut self, mode: i32, values: [f64; 6]) -> UrResult<RobotState> {
        if let Some(reason) = &self.disarmed {
            return Err(UrError::NotArmed(reason.clone()));
        }
        let s = self.exchange_raw(mode, values)?;
        self.check(s).map(|()| s)
    }

    /// A state that stops the arm disarms the driver and is an error.
    fn check(&mut self, s: RobotState) -> UrResult<()> {
        let stopped = |reason: &str| UrError::Stopped {
            reason: reason.to_owned(),
            safety_mode: s.safety_mode,
            robot_mode: s.robot_mode,
        };
        let err = if !s.safety_mode.allows_motion() {
            Some(stopped(&format!("safety stop: {}", s.safety_mode)))
        } else if s.program_state == STATE_WATCHDOG {
            Some(stopped(
                "the control program's watchdog stopped the arm (no command for too long)",
            ))
        } else if s.robot_mode != RobotMode::Running {
            Some(stopped(&format!("robot mode {}", s.robot_mode)))
        } else if s.runtime_state != RuntimeState::Playing || s.program_state != STATE_RUNNING {
            Some(stopped(&format!(
                "the control program is not running ({})",
                s.runtime_state
            )))
        } else {
            None
        };
        match err {
            Some(e) => {
                self.disarm(e.to_string());
                Err(e)
            }
            None => Ok(()),
        }
    }
}

impl RobotArm for UrArm {
    fn name(&self) -> &str {
        &self.name
    }

    fn capabilities(&self) -> ArmCapabilities {
        Self::CAPABILITIES
    }

    fn control_period_secs(&self) -> f64 {
        self.control_period_secs
    }

    fn tcp_pose(&self) -> HwResult<Pose> {
        let s = self
            .latest
            .ok_or_else(|| UrError::Connection("no data from the controller yet".into()))?;
        let pose = workspace_from_base(s.tcp_in_base, self.centre_in_base_m);
        pose.validate()?;
        Ok(pose)
    }

    fn send_twist(&mut self, twist: Twist) -> HwResult<Twist> {
        if let Some(reason) = &self.disarmed {
            self.command = Twist::ZERO;
            return Err(UrError::NotArmed(reason.clone()).into());
        }
        self.command = Twist::ZERO;
        self.command = twist.checked("twist command")?;
        Ok(twist)
    }

    fn step(&mut self) -> HwResult<()> {
        self.catch_up()?;
        let start = self
            .latest
            .map(|s| s.timestamp_secs)
            .ok_or_else(|| UrError::Connection("no data from the controller yet".into()))?;
        let deadline =
            Instant::now() + Duration::from_secs_f64(self.control_period_secs) + 2 * self.timeout();
        loop {
            let s = self.exchange(program::mode::VELOCITY, self.command.to_array())?;
            if s.timestamp_secs - start >= self.control_period_secs - 1e-6 {
                return Ok(());
            }
            if Instant::now() > deadline {
                let reason = "the controller's clock did not advance".to_owned();
                self.disarm(reason.clone());
                return Err(UrError::Connection(reason).into());
            }
        }
    }

    fn move_to(&mut self, pose: &Pose) -> HwResult<()> {
        pose.validate()?;
        let target = base_from_workspace(pose, self.centre_in_base_m);
        let distance_m = self.tcp_pose().map_or(1.0, |p| p.distance_m(pose));
        let budget = Duration::from_secs_f64(5.0 + 3.0 * distance_m / self.params.move_speed_mps.max(1e-3));
        let deadline = Instant::now() + budget;
        self.move_id = self.move_id.wrapping_add(1);
        self.command = Twist::ZERO;
        loop {
            let s = self.exchange(program::mode::MOVE, target)?;
            if s.move_done == self.move_id {
                break;
            }
            if Instant::now() > deadline {
                let reason = format!("the move to {target:?} did not finish within {budget:?}");
                self.disarm(reason.clone());
                return Err(UrError::NotArmed(reason).into());
            }
        }
        self.exchange(program::mode::STOP, [0.0; 6])?;
        Ok(())
    }

    fn stop(&mut self) -> HwResult<()> {
        self.command = Twist::ZERO;
        if self.disarmed.is_some() {
            return Ok(());
        }
        self.exchange(program::mode::STOP, [0.0; 6])?;
        Ok(())
    }
}

impl Drop for UrArm {
    fn drop(&mut self) {
        if self.disarmed.is_none() {
            let _ = self.exchange_raw(program::mode::STOP, [0.0; 6]);
        }
        if let Some(c) = self.rtde.take() {
            c.shutdown();
        }
    }
}
