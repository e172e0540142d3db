//! `fabco check-bench`: connect to everything the bench configuration names — the arm, the
//! motion capture, the gripper, the finger encoder — read for a while and report what each
//! says (bring-up of a real bench, or of the twins). Exits non-zero when any part fails.

use anyhow::{Result, bail};
use fabco_hw::BenchConfig;
use fabco_hw::config::TrackerKind;

use crate::bench_check::{arm, encoder, gripper, tracker};
use crate::cli::CheckBenchArgs;

/// Run it.
pub fn run(bench: &BenchConfig, a: &CheckBenchArgs) -> Result<()> {
    let mut failed = 0;
    let mut report = |what: &str, r: Result<String>| match r {
        Ok(line) => println!("ok    {what}: {line}"),
        Err(e) => {
            failed += 1;
            println!("FAIL  {what}: {e:#}");
        }
    };
    report("arm", arm(bench));
    match bench.mocap.tracker {
        TrackerKind::Natnet => report("motion capture", tracker(bench, a.seconds)),
        TrackerKind::Simulated => println!("--    motion capture: simulated"),
    }
    if bench.gripper.enabled {
        report("gripper", gripper(bench));
    } else {
        println!("--    gripper: not enabled");
    }
    if bench.encoder.enabled {
        report("finger encoder", encoder(bench, a.seconds));
    } else {
        println!("--    finger encoder: not enabled (simulated opening)");
    }
    if failed > 0 {
        bail!("{failed} part(s) of the bench failed");
    }
    Ok(())
}
