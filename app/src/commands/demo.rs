//! `fabco demo`: a short text session on the simulated bench (no window).

use anyhow::Result;
use fabco_hw::{BenchConfig, RobotArm, open_bench};
use fabco_learning::pipeline::{Silent, collect_robot_motion};

/// Run it.
pub fn run(bench: &BenchConfig) -> Result<()> {
    {
        let arm = open_bench(bench)?;
        println!(
            "FABCO bench: {} (control period {} s)",
            arm.name(),
            arm.control_period_secs()
        );
    }
    // The pipeline's collection (its safety layer, and no motion on an arm that needs an
    // operator's go: the demo cannot ask, so a real arm's bench is refused with the way to go).
    let data = collect_robot_motion(bench, 3, 0, 1.0, &mut Silent)?;
    for (i, t) in data.trajectories.iter().enumerate() {
        let path_m: f64 = t
            .poses
            .windows(2)
            .map(|w| {
                ((w[1][0] - w[0][0]).powi(2) + (w[1][1] - w[0][1]).powi(2) + (w[1][2] - w[0][2]).powi(2))
                    .sqrt()
            })
            .sum();
        println!(
            "random trajectory {i}: {} samples, path {:.0} mm",
            t.poses.len(),
            path_m * 1000.0
        );
    }
    println!(
        "\nnext: fabco              (the bench app, in a window)\n      fabco study --preset smoke   (the whole paper in seconds; --preset quick: ~12 min)"
    );
    Ok(())
}
