//! The random-motion generator records what the paper's data collection records.

use fabco_hw::{BenchConfig, PoseLimits, RandomMotion, sim_bench};
use rand::SeedableRng;

#[test]
fn trajectories_have_fifty_samples_inside_the_limits() {
    let cfg = BenchConfig::default_sim();
    let mut arm = sim_bench(&cfg).expect("sim");
    let motion = RandomMotion::new(&cfg);
    let limits = PoseLimits::from_config(&cfg);
    let mut rng = rand::rngs::StdRng::seed_from_u64(7);
    let mut total_motion_m = 0.0;
    for _ in 0..5 {
        let traj = motion.run_trajectory(&mut arm, &mut rng).expect("run");
        assert_eq!(traj.poses.len(), 50);
        assert_eq!(traj.actions.len(), 50);
        for p in &traj.poses {
            let pose = fabco_hw::Pose::from_pose6(p).expect("finite");
            assert!(limits.contains(&pose), "{}", limits.describe_violation(&pose));
        }
        for a in &traj.actions {
            let lin = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
            assert!(lin <= cfg.arm.tcp_speed_limit_mps + 1e-9);
        }
        total_motion_m += traj
            .poses
            .windows(2)
            .map(|w| {
                ((w[1][0] - w[0][0]).powi(2) + (w[1][1] - w[0][1]).powi(2) + (w[1][2] - w[0][2]).powi(2))
                    .sqrt()
            })
            .sum::<f64>();
    }
    // The arm really moves: on average well over 10 cm per trajectory.
    assert!(total_motion_m / 5.0 > 0.1, "{total_motion_m}");
}

#[test]
fn same_seed_same_data() {
    let cfg = BenchConfig::default_sim();
    let motion = RandomMotion::new(&cfg);
    let run = |seed| {
        let mut arm = sim_bench(&cfg).expect("sim");
        let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
        motion.run_trajectory(&mut arm, &mut rng).expect("run")
    };
    assert_eq!(run(3), run(3));
    assert_ne!(run(3), run(4));
}
