//! Property tests: whatever is commanded, the simulated arm behind the safety layer never
//! leaves the workspace box, the rotation limits or the TCP speed limits.

use fabco_hw::{BenchConfig, Pose, RandomMotion, RobotArm, SafeArm, SimArm, Twist, sim_bench};
use glam::DVec3;
use proptest::prelude::*;
use rand::SeedableRng;

fn cfg() -> BenchConfig {
    BenchConfig::default_sim()
}

/// A command from a small alphabet of adversarial and random kinds.
#[derive(Debug, Clone)]
enum Cmd {
    Random([f64; 6]),
    /// Full speed towards a corner of the box / a corner of the angle limits.
    Corner([bool; 6]),
    /// Absurdly large.
    Huge([f64; 6]),
    NonFinite(usize, u8),
    Stop,
}

fn cmd_strategy() -> impl Strategy<Value = Cmd> {
    prop_oneof![
        4 => prop::array::uniform6(-1.0_f64..1.0).prop_map(Cmd::Random),
        4 => prop::array::uniform6(any::<bool>()).prop_map(Cmd::Corner),
        1 => prop::array::uniform6(-1e6_f64..1e6).prop_map(Cmd::Huge),
        1 => (0usize..6, 0u8..3).prop_map(|(i, k)| Cmd::NonFinite(i, k)),
        1 => Just(Cmd::Stop),
    ]
}

fn to_twist(c: &Cmd) -> Twist {
    match c {
        Cmd::Random(a) | Cmd::Huge(a) => Twist::from_array(*a),
        Cmd::Corner(s) => Twist::from_array(std::array::from_fn(|k| if s[k] { 10.0 } else { -10.0 })),
        Cmd::NonFinite(i, k) => {
            let mut a = [0.1; 6];
            a[*i] = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY][*k as usize];
            Twist::from_array(a)
        }
        Cmd::Stop => Twist::ZERO,
    }
}

fn check_inside(arm: &SafeArm<SimArm>, step: usize) -> Result<(), TestCaseError> {
    let pose = arm.tcp_pose().map_err(|e| TestCaseError::fail(e.to_string()))?;
    prop_assert!(
        arm.limits().contains(&pose),
        "step {step}: {}",
        arm.limits().describe_violation(&pose)
    );
    let v = arm.inner().actual_twist();
    let s = arm.speed_limits();
    prop_assert!(
        v.linear_mps.length() <= s.linear_mps * (1.0 + 1e-9),
        "speed {v:?}"
    );
    prop_assert!(
        v.angular_radps.length() <= s.angular_radps * (1.0 + 1e-9),
        "angular {v:?}"
    );
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, .. ProptestConfig::default() })]

    #[test]
    fn no_command_sequence_leaves_the_limits(
        seed in any::<u64>(),
        cmds in prop::collection::vec((cmd_strategy(), 1usize..8), 1..12),
    ) {
        let cfg = cfg();
        let mut arm = sim_bench(&cfg).expect("sim");
        let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
        let start = RandomMotion::new(&cfg).random_pose(&mut rng);
        arm.move_to(&start).expect("start pose inside");
        let mut step = 0;
        for (cmd, repeat) in &cmds {
            for _ in 0..*repeat {
                let twist = to_twist(cmd);
                let res = arm.send_twist(twist);
                if twist.is_finite() {
                    prop_assert!(res.is_ok(), "{res:?}");
                } else {
                    prop_assert!(res.is_err());
                    prop_assert_eq!(arm.last_report().sent, Twist::ZERO);
                }
                arm.step().expect("step");
                step += 1;
                check_inside(&arm, step)?;
            }
        }
    }
}

#[test]
fn full_speed_into_every_wall_stops_inside() {
    let cfg = cfg();
    for axis in 0..6 {
        for sign in [-1.0, 1.0] {
            let mut arm = sim_bench(&cfg).expect("sim");
            let mut a = [0.0; 6];
            a[axis] = sign * 5.0;
            let mut reached = 0.0_f64;
            for step in 0..80 {
                arm.send_twist(Twist::from_array(a)).expect("finite");
                arm.step().expect("step");
                let pose = arm.tcp_pose().expect("pose");
                assert!(
                    arm.limits().contains(&pose),
                    "axis {axis} sign {sign} step {step}: {}",
                    arm.limits().describe_violation(&pose)
                );
                let six = pose.to_pose6();
                reached = reached.max(six[axis].abs());
            }
            // The arm got close to the limit (within the margin plus a few mm / a degree).
            let limit = if axis < 3 {
                arm.limits().half_size_m[axis]
            } else {
                arm.limits().rotation_limit_rad[axis - 3]
            };
            let slack = if axis < 3 { 0.01 } else { 2.0_f64.to_radians() };
            assert!(
                reached > limit - slack,
                "axis {axis}: reached {reached}, limit {limit}"
            );
        }
    }
}

#[test]
fn non_finite_command_stops_the_arm() {
    let cfg = cfg();
    let mut arm = sim_bench(&cfg).expect("sim");
    arm.send_twist(Twist::from_array([0.2, 0.0, 0.0, 0.0, 0.0, 0.0]))
        .expect("ok");
    arm.step().expect("step");
    let err = arm
        .send_twist(Twist::from_array([f64::NAN, 0.0, 0.0, 0.0, 0.0, 0.0]))
        .unwrap_err();
    assert!(err.to_string().contains("non-finite"), "{err}");
    for _ in 0..10 {
        arm.step().expect("step");
    }
    let v = arm.inner().actual_twist();
    assert!(v.linear_mps.length() < 1e-3, "still moving: {v:?}");
}

#[test]
fn move_outside_limits_is_refused() {
    let cfg = cfg();
    let mut arm = sim_bench(&cfg).expect("sim");
    let err = arm
        .move_to(&Pose::from_position_euler(DVec3::new(0.0, 0.0, 0.3), DVec3::ZERO))
        .unwrap_err();
    assert!(err.to_string().contains("outside"), "{err}");
    let err = arm
        .move_to(&Pose::from_position_euler(DVec3::ZERO, DVec3::new(0.0, 0.0, 1.0)))
        .unwrap_err();
    assert!(err.to_string().contains("outside"), "{err}");
}

#[test]
fn every_corner_of_the_limits_is_reachable() {
    let cfg = cfg();
    let mut arm = SimArm::new(&cfg).expect("sim");
    let limits = fabco_hw::PoseLimits::from_config(&cfg);
    for corner in 0..64u32 {
        let s = |b: u32| if corner & (1 << b) != 0 { 1.0 } else { -1.0 };
        let p = DVec3::new(s(0), s(1), s(2)) * limits.half_size_m;
        let e = DVec3::new(s(3), s(4), s(5)) * limits.rotation_limit_rad;
        let target = Pose::from_position_euler(p, e);
        arm.move_to(&target)
            .unwrap_or_else(|err| panic!("corner {corner}: {err}"));
        let got = arm.tcp_pose().expect("pose");
        assert!(got.distance_m(&target) < 1e-6);
    }
}

#[test]
fn tracking_a_slow_line_is_accurate() {
    // Far from the limits, a slow constant twist is reproduced by the arm.
    let cfg = cfg();
    let mut arm = sim_bench(&cfg).expect("sim");
    let v = Twist::from_array([0.05, -0.03, 0.02, 0.0, 0.0, 0.1]);
    let start = arm.tcp_pose().expect("pose");
    for _ in 0..10 {
        arm.send_twist(v).expect("ok");
        arm.step().expect("step");
    }
    let end = arm.tcp_pose().expect("pose");
    let moved = end.position_m - start.position_m;
    // 1 s at the commanded speed, minus what latency and lag eat at the start (< 0.1 s).
    let expected = v.linear_mps * 1.0;
    assert!(
        (moved - expected).length() < 0.1 * expected.length(),
        "{moved:?} vs {expected:?}"
    );
}
