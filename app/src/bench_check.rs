//! One check per part of the bench (arm, motion capture, gripper, finger encoder): connect
//! through the real driver, read a little, say what it saw; and the UR5e's dashboard commands
//! (power, brakes, stop, re-arming). `fabco check-bench` and the Setup screen's bench selector
//! both use them: the window has no driver code of its own.

use std::time::{Duration, Instant};

use anyhow::Result;
use fabco_hw::encoder::FingerEncoder;
use fabco_hw::gripper::{Gripper, RhP12Rn};
use fabco_hw::natnet::NatNetClient;
use fabco_hw::ur::{Dashboard, SafetyMode};
use fabco_hw::{BenchConfig, PoseTracker, RobotArm, open_bench};

/// The arm the bench names, opened as a job opens it (behind the safety layer; on a UR5e its
/// control program sent): its name and TCP, and on a UR5e the controller's version, robot
/// and safety modes.
pub fn arm(bench: &BenchConfig) -> Result<String> {
    let mut arm = open_bench(bench)?;
    let pose = arm.tcp_pose()?;
    let p = pose.position_m * 1000.0;
    let mut line = format!(
        "{}: TCP at ({:.0}, {:.0}, {:.0}) mm (workspace frame)",
        arm.name(),
        p.x,
        p.y,
        p.z
    );
    if let Some(ur) = arm.inner_mut().ur() {
        let v = ur
            .controller_version()
            .map_or_else(|| "?".into(), |v| format!("{}.{}.{}", v.major, v.minor, v.bugfix));
        let s = ur
            .robot_state()
            .ok_or_else(|| anyhow::anyhow!("no data from the controller"))?;
        line.push_str(&format!(
            ", controller {v}, robot mode {}, safety mode {}, control program running",
            s.robot_mode, s.safety_mode
        ));
    }
    Ok(line)
}

fn dashboard(bench: &BenchConfig) -> Result<Dashboard> {
    let u = &bench.robot.ur5e;
    Ok(Dashboard::connect(
        u.address(u.dashboard_port),
        Duration::from_secs_f64(u.timeout_secs),
    )?)
}

/// One of the UR5e dashboard's operator commands (`Dashboard::power_on`, `brake_release`,
/// `stop`).
pub type DashboardCommand = fn(&mut Dashboard) -> fabco_hw::ur::UrResult<()>;

/// Run a dashboard command; says `done` when it went through.
pub fn dashboard_command(bench: &BenchConfig, command: DashboardCommand, done: &str) -> Result<String> {
    let mut d = dashboard(bench)?;
    command(&mut d)?;
    Ok(done.to_owned())
}

/// Clear what stops the UR5e (a protective stop, the safety pop-up), then check the arm again.
pub fn rearm(bench: &BenchConfig) -> Result<String> {
    let mut d = dashboard(bench)?;
    let mode = d.safety_status()?;
    if mode == SafetyMode::ProtectiveStop {
        d.unlock_protective_stop()?;
    } else if !mode.allows_motion() {
        anyhow::bail!("safety mode {mode}: release the stop at the robot first");
    }
    d.close_safety_popup()?;
    arm(bench)
}

/// The motion capture: version, rate, bodies, frames and dropouts over `secs`.
pub fn tracker(bench: &BenchConfig, secs: f64) -> Result<String> {
    let mut c = NatNetClient::connect(bench)?;
    let ids = c.body_ids();
    let end = Instant::now() + Duration::from_secs_f64(secs);
    while Instant::now() < end {
        c.next_frame()?;
    }
    let s = c.status();
    let n = &bench.mocap.natnet;
    Ok(format!(
        "{} (bitstream {}, {:.0} Hz): `{}` id {} and `{}` id {}; {} frames, dropouts {} / {}, seen now: {} / {}",
        c.name(),
        c.version(),
        c.rate_hz(),
        n.interface_body,
        ids[0],
        n.pipette_body,
        ids[1],
        s.frames,
        s.interface_dropouts,
        s.pipette_dropouts,
        s.seen[0],
        s.seen[1]
    ))
}

/// The gripper: model and closure.
pub fn gripper(bench: &BenchConfig) -> Result<String> {
    let mut g = RhP12Rn::open(&bench.gripper)?;
    let model = g.ping()?;
    let closure = g.closure()?;
    Ok(format!(
        "{}: model {model}, closure {:.2} (0 open, 1 closed)",
        g.name(),
        closure
    ))
}

/// The finger encoder: opening and line counts over `secs`.
pub fn encoder(bench: &BenchConfig, secs: f64) -> Result<String> {
    let mut e = FingerEncoder::open(&bench.encoder)?;
    let end = Instant::now() + Duration::from_secs_f64(secs);
    let mut last = e.next_reading()?;
    while Instant::now() < end {
        last = e.next_reading()?;
    }
    let s = e.stats();
    Ok(format!(
        "{}: opening {:.1} mm, {} lines, {} rejected, {} lost",
        bench.encoder.port,
        last.opening_m * 1000.0,
        s.lines,
        s.rejected,
        s.lost
    ))
}
