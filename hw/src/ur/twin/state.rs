//! The twin's controller: a [`SimArm`], the registers, the modes, and the control program as
//! the twin runs it (the register protocol of [`crate::ur::program`], not URScript).

use glam::DVec3;

use crate::arm::RobotArm;
use crate::config::BenchConfig;
use crate::error::HwResult;
use crate::sim::SimArm;
use crate::twist::Twist;
use crate::ur::frames::{base_from_workspace, workspace_from_base};
use crate::ur::modes::{RobotMode, RuntimeState, SafetyMode};
use crate::ur::program::{self, ProgramParams, REGISTER_BASE, STATE_RUNNING, STATE_WATCHDOG};
use crate::ur::rtde::{Value, VarType};

/// Registers of each kind.
pub const REGISTERS: usize = 48;

/// The twin's controller state.
#[derive(Debug)]
pub struct TwinState {
    /// The simulated arm.
    pub arm: SimArm,
    centre_in_base_m: DVec3,
    servo_period_secs: f64,
    /// Servo ticks since start.
    pub ticks: u64,
    /// Robot mode.
    pub robot_mode: RobotMode,
    /// Safety mode.
    pub safety_mode: SafetyMode,
    /// Program runtime state.
    pub runtime_state: RuntimeState,
    /// The control program, while it runs.
    pub program: Option<ProgramParams>,
    /// The last program text that was accepted (the dashboard's `play` restarts it).
    pub last_program: Option<ProgramParams>,
    last_counter: i32,
    stale_secs: f64,
    done_move: i32,
    /// Controller time of the last counter change, seconds.
    pub last_counter_change_secs: f64,
    /// Controller times at which the watchdog stopped the arm, seconds.
    pub watchdog_trips_secs: Vec<f64>,
    /// Input integer registers.
    pub input_int: [i32; REGISTERS],
    /// Input double registers.
    pub input_double: [f64; REGISTERS],
    /// Output integer registers.
    pub output_int: [i32; REGISTERS],
    /// Output double registers.
    pub output_double: [f64; REGISTERS],
    /// The RTDE connection that owns the input registers.
    pub input_owner: Option<u64>,
    /// Events for the log (program started, watchdog, stops).
    pub events: Vec<String>,
}

/// The controller's input variables besides the registers (RTDE guide, inputs), with their
/// types: what IO clients such as ur_rtde's IO interface set up. The twin grants them as a
/// controller does; it simulates no IO, so their values go nowhere.
const IO_INPUTS: [(&str, VarType); 15] = [
    ("speed_slider_mask", VarType::Uint32),
    ("speed_slider_fraction", VarType::Double),
    ("standard_digital_output_mask", VarType::Uint8),
    ("standard_digital_output", VarType::Uint8),
    ("configurable_digital_output_mask", VarType::Uint8),
    ("configurable_digital_output", VarType::Uint8),
    ("tool_digital_output_mask", VarType::Uint8),
    ("tool_digital_output", VarType::Uint8),
    ("standard_analog_output_mask", VarType::Uint8),
    ("standard_analog_output_type", VarType::Uint8),
    ("standard_analog_output_0", VarType::Double),
    ("standard_analog_output_1", VarType::Double),
    ("input_bit_registers0_to_31", VarType::Uint32),
    ("input_bit_registers32_to_63", VarType::Uint32),
    ("external_force_torque", VarType::Vector6d),
];

fn register(name: &str, prefix: &str) -> Option<usize> {
    let n: usize = name.strip_prefix(prefix)?.parse().ok()?;
    (n < REGISTERS).then_some(n)
}

impl TwinState {
    /// A controller with a powered arm, brakes released, no program.
    pub fn new(bench: &BenchConfig) -> HwResult<Self> {
        Ok(Self {
            arm: SimArm::new(bench)?,
            centre_in_base_m: DVec3::from_array(bench.workspace.centre_in_base_m),
            servo_period_secs: bench.arm.servo_period_secs,
            ticks: 0,
            robot_mode: RobotMode::Running,
            safety_mode: SafetyMode::Normal,
            runtime_state: RuntimeState::Stopped,
            program: None,
            last_program: None,
            last_counter: 0,
            stale_secs: 0.0,
            done_move: 0,
            last_counter_change_secs: 0.0,
            watchdog_trips_secs: Vec::new(),
            input_int: [0; REGISTERS],
            input_double: [0.0; REGISTERS],
            output_int: [0; REGISTERS],
            output_double: [0.0; REGISTERS],
            input_owner: None,
            events: Vec::new(),
        })
    }

    /// Controller time, seconds.
    pub fn time_secs(&self) -> f64 {
        self.ticks as f64 * self.servo_period_secs
    }

    /// The servo period, seconds.
    pub fn servo_period_secs(&self) -> f64 {
        self.servo_period_secs
    }

    fn event(&mut self, text: String) {
        log::info!("UR twin: {text}");
        self.events.push(text);
    }

    /// Start the control program (sent to the script port), when the arm may move.
    pub fn start_program(&mut self, params: ProgramParams) -> Result<(), String> {
        if self.robot_mode != RobotMode::Running || !self.safety_mode.allows_motion() {
            return Err(format!(
                "cannot run a program in robot mode {} / safety mode {}",
                self.robot_mode, self.safety_mode
            ));
        }
        let b = REGISTER_BASE;
        self.last_counter = self.input_int[b];
        self.stale_secs = 0.0;
        self.last_counter_change_secs = self.time_secs();
        self.done_move = self.input_int[b + 2];
        self.output_int[b + 2] = self.done_move;
        self.output_int[b] = STATE_RUNNING;
        self.program = Some(params);
        self.last_program = Some(params);
        self.runtime_state = RuntimeState::Playing;
        self.event(format!("control program started at {:.3} s", self.time_secs()));
        Ok(())
    }

    /// End the program (dashboard `stop`, errors): a stop with the bounded deceleration.
    pub fn stop_program(&mut self, why: &str) {
        if self.program.take().is_some() {
            self.event(format!("program stopped at {:.3} s: {why}", self.time_secs()));
        }
        let _ = self.arm.send_twist(Twist::ZERO);
        self.output_int[REGISTER_BASE] = 0;
        self.runtime_state = RuntimeState::Stopped;
    }

    /// Enter a safety stop: the arm halts at once, the program ends.
    pub fn safety_stop(&mut self, mode: SafetyMode) {
        self.arm.halt();
        self.program = None;
        self.output_int[REGISTER_BASE] = 0;
        self.safety_mode = mode;
        self.runtime_state = RuntimeState::Paused;
        self.event(format!("safety stop {mode} at {:.3} s", self.time_secs()));
    }

    /// One servo period: the program reads the registers and commands the arm, the arm moves.
    pub fn tick(&mut self) {
        let h = self.servo_period_secs;
        if let Some(p) = self.program {
            let b = REGISTER_BASE;
            let counter = self.input_int[b];
            if counter != self.last_counter {
                self.last_counter = counter;
                self.stale_secs = 0.0;
                self.last_counter_change_secs = self.time_secs();
            } else {
                self.stale_secs += h;
            }
            if self.stale_secs >= p.watchdog_secs - 1e-9 {
                // stopl(ACCEL): the controller model decelerates within its limits.
                let _ = self.arm.send_twist(Twist::ZERO);
                self.output_int[b] = STATE_WATCHDOG;
                self.program = None;
                self.runtime_state = RuntimeState::Stopped;
                let t = self.time_secs();
                self.watchdog_trips_secs.push(t);
                self.event(format!("watchdog stopped the arm at {t:.3} s"));
            } else {
                self.output_int[b + 1] = counter;
                let values: [f64; 6] = std::array::from_fn(|k| self.input_double[b + k]);
                match self.input_int[b + 1] {
                    program::mode::VELOCITY => {
                        if self.arm.send_twist(Twist::from_array(values)).is_err() {
                            self.stop_program("speedl with a non-finite speed");
                        }
                    }
                    program::mode::MOVE => {
                        let id = self.input_int[b + 2];
                        if id != self.done_move {
                            let target = workspace_from_base(values, self.centre_in_base_m);
                            match self.arm.move_to(&target) {
                                Ok(()) => {
                                    self.done_move = id;
                                    self.output_int[b + 2] = id;
                                }
                                Err(e) => self.stop_program(&format!("movel failed: {e}")),
                            }
                        }
                    }
                    _ => {
                        let _ = self.arm.send_twist(Twist::ZERO);
                    }
                }
            }
        }
        self.arm.step_servo();
        self.ticks += 1;
    }

    /// The value of an output variable, `None` for a name the controller does not know.
    pub fn output_value(&self, name: &str) -> Option<Value> {
        let pose = || {
            self.arm
                .tcp_pose()
                .map(|p| base_from_workspace(&p, self.centre_in_base_m))
                .unwrap_or([f64::NAN; 6])
        };
        Some(match name {
            "timestamp" => Value::Double(self.time_secs()),
            "actual_TCP_pose" => Value::Vector6d(pose()),
            "actual_TCP_speed" => Value::Vector6d(self.arm.actual_twist().to_array()),
            "actual_q" => Value::Vector6d(self.arm.joints_rad()),
            "robot_mode" => Value::Int32(self.robot_mode.code()),
            "safety_mode" => Value::Int32(self.safety_mode.code()),
            "runtime_state" => Value::Uint32(self.runtime_state.code()),
            "speed_scaling" => Value::Double(1.0),
            _ => {
                if let Some(n) = register(name, "output_int_register_") {
                    Value::Int32(self.output_int[n])
                } else if let Some(n) = register(name, "output_double_register_") {
                    Value::Double(self.output_double[n])
                } else if let Some(n) = register(name, "input_int_register_") {
                    Value::Int32(self.input_int[n])
                } else if let Some(n) = register(name, "input_double_register_") {
                    Value::Double(self.input_double[n])
                } else {
                    return None;
                }
            }
        })
    }

    /// The type of an input variable, `None` for a name that is not writable.
    pub fn input_type(name: &str) -> Option<VarType> {
        if register(name, "input_int_register_").is_some() {
            Some(VarType::Int32)
        } else if register(name, "input_double_register_").is_some() {
            Some(VarType::Double)
        } else {
            IO_INPUTS.iter().find(|(n, _)| *n == name).map(|(_, t)| *t)
        }
    }

    /// Write an input variable.
    pub fn write_input(&mut self, name: &str, value: Value) {
        if let Some(n) = register(name, "input_int_register_")
            && let Value::Int32(x) = value
        {
            self.input_int[n] = x;
        } else if let Some(n) = register(name, "input_double_register_")
            && let Value::Double(x) = value
        {
            self.input_double[n] = x;
        }
    }
}
