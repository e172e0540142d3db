//! One check per part of the bench (arm, motion capture, gripper, finger encoder): connect
//! through the real driver, read a little, say what it saw. `fabco check-bench` and the
//! Setup screen's bench selector both use them.

use std::time::{Duration, Instant};

use anyhow::Result;
use fabco_hw::encoder::FingerEncoder;
use fabco_hw::gripper::{Gripper, RhP12Rn};
use fabco_hw::natnet::NatNetClient;
use fabco_hw::{BenchConfig, PoseTracker, RobotArm, open_bench};

/// The arm the bench names: its name, TCP and (UR5e) modes.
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
    if let Some(s) = arm.inner_mut().ur().and_then(|ur| ur.robot_state()) {
        line.push_str(&format!(
            ", robot mode {}, safety mode {}",
            s.robot_mode, s.safety_mode
        ));
    }
    Ok(line)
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
