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

#[test]
fn minimum_jerk_timing_rests_at_the_waypoints_and_peaks_at_one_point_eight_seven_five() {
    use fabco_hw::Timing;
    let mj = Timing::MinimumJerk;
    assert!(mj.progress(0.0).abs() < 1e-15);
    assert!((mj.progress(1.0) - 1.0).abs() < 1e-12);
    assert!((mj.progress(0.5) - 0.5).abs() < 1e-12);
    let h = 1e-6;
    let speed = |u: f64| (mj.progress(u + h) - mj.progress(u - h)) / (2.0 * h);
    assert!(speed(1e-3) < 1e-4, "starts at rest");
    assert!((speed(0.5) - fabco_hw::random_motion::MINIMUM_JERK_PEAK_TO_MEAN).abs() < 1e-6);
}

#[test]
fn smooth_trajectories_are_slower_and_steadier_than_the_constant_speed_ones() {
    let mut cfg = BenchConfig::default_sim();
    let measure = |cfg: &BenchConfig| {
        let motion = RandomMotion::new(cfg);
        let mut arm = sim_bench(cfg).expect("sim");
        let mut rng = rand::rngs::StdRng::seed_from_u64(11);
        let (mut speed, mut jerk, mut n) = (0.0, 0.0, 0.0);
        for _ in 0..12 {
            let t = motion.run_trajectory(&mut arm, &mut rng).expect("run");
            for a in t.actions.windows(2) {
                speed += (a[0][0].powi(2) + a[0][1].powi(2) + a[0][2].powi(2)).sqrt();
                jerk += (0..3).map(|k| (a[1][k] - a[0][k]).abs()).sum::<f64>();
                n += 1.0;
            }
        }
        (speed / n, jerk / n)
    };
    cfg.random_motion.smooth_fraction = 0.0;
    let (fast_speed, fast_change) = measure(&cfg);
    cfg.random_motion.smooth_fraction = 1.0;
    cfg.random_motion.smooth_speed_scale_range = [0.1, 0.3];
    let (slow_speed, slow_change) = measure(&cfg);
    assert!(slow_speed < 0.5 * fast_speed, "{slow_speed} vs {fast_speed}");
    assert!(slow_change < 0.5 * fast_change, "{slow_change} vs {fast_change}");
}
