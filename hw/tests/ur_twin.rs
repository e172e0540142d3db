//! The UR5e driver against its digital twin on loopback: the handshake and recipes, the same
//! motion as the simulator, the watchdog, disconnects and protective stops.

use std::io::Write;
use std::net::TcpStream;
use std::time::{Duration, Instant};

use fabco_hw::ur::program::{self, ProgramParams, STATE_WATCHDOG};
use fabco_hw::ur::rtde::{RtdeClient, RtdeError, Value};
use fabco_hw::ur::{Dashboard, RobotMode, SafetyMode, TwinClock, TwinOptions, UrArm, UrError, UrTwin};
use fabco_hw::{BenchConfig, HwError, RandomMotion, RobotArm, SafeArm, Twist, open_bench, sim_bench};
use rand::SeedableRng;

fn twin(clock: TwinClock) -> (UrTwin, BenchConfig) {
    let bench = BenchConfig::default_sim();
    let twin = UrTwin::start(
        &bench,
        &TwinOptions {
            clock,
            ..TwinOptions::default()
        },
    )
    .expect("twin");
    let cfg = twin.bench_config(&bench);
    (twin, cfg)
}

fn timeout() -> Duration {
    Duration::from_secs(2)
}

#[test]
fn handshake_and_recipes_and_a_refused_variable() {
    let (twin, _) = twin(TwinClock::Stepped);
    let mut c = RtdeClient::connect(twin.addresses().rtde, timeout()).expect("connect");
    c.negotiate_protocol_version().expect("protocol 2");
    let v = c.controller_version().expect("version");
    assert_eq!((v.major, v.minor), (5, 15));
    let outputs = program::output_variables();
    let recipe = c
        .setup_outputs(100.0, &outputs.iter().map(String::as_str).collect::<Vec<_>>())
        .expect("outputs");
    let types: Vec<&str> = recipe.variables().iter().map(|(_, t)| t.name()).collect();
    assert_eq!(
        &types[..7],
        &[
            "DOUBLE", "VECTOR6D", "VECTOR6D", "VECTOR6D", "INT32", "INT32", "UINT32"
        ]
    );
    let inputs = program::input_variables();
    c.setup_inputs(&inputs.iter().map(String::as_str).collect::<Vec<_>>())
        .expect("inputs");
    c.start().expect("start");
    let values = c.receive_outputs().expect("first data package");
    assert_eq!(values.len(), outputs.len());
    assert_eq!(values[4], Value::Int32(RobotMode::Running.code()));
    assert_eq!(values[5], Value::Int32(SafetyMode::Normal.code()));

    // A variable the controller does not know: NOT_FOUND, named.
    let mut c2 = RtdeClient::connect(twin.addresses().rtde, timeout()).expect("connect");
    c2.negotiate_protocol_version().expect("protocol");
    match c2.setup_outputs(100.0, &["timestamp", "actual_TCP_pose_typo"]) {
        Err(RtdeError::RecipeRefused { variable, reason }) => {
            assert_eq!(variable, "actual_TCP_pose_typo");
            assert_eq!(reason, "NOT_FOUND");
        }
        other => panic!("expected NOT_FOUND, got {other:?}"),
    }
    // The inputs belong to the first client: IN_USE.
    match c2.setup_inputs(&["input_int_register_24"]) {
        Err(RtdeError::RecipeRefused { reason, .. }) => assert_eq!(reason, "IN_USE"),
        other => panic!("expected IN_USE, got {other:?}"),
    }
    // An output name is not an input.
    match c2.setup_inputs(&["actual_q"]) {
        Err(RtdeError::RecipeRefused { variable, reason }) => {
            assert_eq!((variable.as_str(), reason.as_str()), ("actual_q", "NOT_FOUND"));
        }
        other => panic!("expected NOT_FOUND, got {other:?}"),
    }
}

#[test]
fn random_motion_through_the_driver_equals_the_simulator() {
    let (_twin, cfg) = twin(TwinClock::Stepped);
    let mut real = open_bench(&cfg).expect("UR driver on the twin");
    assert!(real.inner().is_real());
    let mut sim = sim_bench(&cfg).expect("sim");
    let motion = RandomMotion::new(&cfg);
    let mut rng_real = rand::rngs::StdRng::seed_from_u64(11);
    let mut rng_sim = rand::rngs::StdRng::seed_from_u64(11);
    let mut worst_m: f64 = 0.0;
    let mut worst_action: f64 = 0.0;
    for _ in 0..3 {
        let a = motion
            .run_trajectory(&mut real, &mut rng_real)
            .expect("through UrArm");
        let b = motion.run_trajectory(&mut sim, &mut rng_sim).expect("SimArm");
        assert_eq!(a.poses.len(), b.poses.len());
        for (pa, pb) in a.poses.iter().zip(&b.poses) {
            for k in 0..6 {
                worst_m = worst_m.max((pa[k] - pb[k]).abs());
            }
        }
        for (aa, ab) in a.actions.iter().zip(&b.actions) {
            for k in 0..6 {
                worst_action = worst_action.max((aa[k] - ab[k]).abs());
            }
        }
    }
    assert!(worst_m < 1e-9, "poses differ by up to {worst_m:e}");
    assert!(worst_action < 1e-9, "actions differ by up to {worst_action:e}");
}

fn raw_client_with_program(twin: &UrTwin, bench: &BenchConfig) -> RtdeClient {
    let mut c = RtdeClient::connect(twin.addresses().rtde, timeout()).expect("connect");
    c.negotiate_protocol_version().expect("protocol");
    let outputs = program::output_variables();
    c.setup_outputs(100.0, &outputs.iter().map(String::as_str).collect::<Vec<_>>())
        .expect("outputs");
    let inputs = program::input_variables();
    c.setup_inputs(&inputs.iter().map(String::as_str).collect::<Vec<_>>())
        .expect("inputs");
    c.start().expect("start");
    c.receive_outputs().expect("first");
    let mut s = TcpStream::connect(twin.addresses().script).expect("script port");
    let params = ProgramParams::for_arm(&bench.arm, 0.1);
    s.write_all(program::script(&params).as_bytes())
        .expect("send program");
    drop(s);
    c
}

fn inputs(counter: i32, mode: i32, twist: [f64; 6]) -> Vec<Value> {
    let mut v = vec![Value::Int32(counter), Value::Int32(mode), Value::Int32(0)];
    v.extend(twist.iter().map(|x| Value::Double(*x)));
    v
}

#[test]
fn the_watchdog_stops_the_arm_within_100_ms_of_the_last_command() {
    let (twin, cfg) = twin(TwinClock::Stepped);
    let mut c = raw_client_with_program(&twin, &cfg);
    let twist = [0.05, 0.0, -0.03, 0.0, 0.0, 0.1];
    // Wait for the program, then move with an advancing counter.
    let mut counter = 0;
    let deadline = Instant::now() + timeout();
    while twin.with_state(|s| s.program.is_none()) {
        counter += 1;
        c.send_inputs(&inputs(counter, program::mode::VELOCITY, twist))
            .expect("send");
        c.receive_outputs().expect("recv");
        assert!(Instant::now() < deadline, "the program did not start");
    }
    for _ in 0..30 {
        counter += 1;
        c.send_inputs(&inputs(counter, program::mode::VELOCITY, twist))
            .expect("send");
        c.receive_outputs().expect("recv");
    }
    let moving = twin.with_state(|s| s.arm.actual_twist().linear_mps.length());
    assert!(moving > 0.04, "the arm should move, speed {moving}");
    // The host hangs: inputs keep coming (the clock runs) but the counter is frozen.
    for _ in 0..40 {
        c.send_inputs(&inputs(counter, program::mode::VELOCITY, twist))
            .expect("send");
        c.receive_outputs().expect("recv");
    }
    let (last_change, trips, state, speed) = twin.with_state(|s| {
        (
            s.last_counter_change_secs,
            s.watchdog_trips_secs.clone(),
            s.output_int[program::REGISTER_BASE],
            s.arm.actual_twist().linear_mps.length(),
        )
    });
    assert_eq!(trips.len(), 1, "one watchdog trip");
    let after_ms = (trips[0] - last_change) * 1000.0;
    assert!(
        after_ms <= 100.0 + 1e-6,
        "tripped {after_ms} ms after the last command"
    );
    assert!(after_ms >= 90.0 - 1e-6, "tripped too early: {after_ms} ms");
    assert_eq!(state, STATE_WATCHDOG);
    assert!(
        speed < 1e-9,
        "the arm is still moving at {speed} m/s, 300 ms after the trip"
    );
}

#[test]
fn a_protective_stop_is_reported_and_refuses_commands_until_rearmed() {
    let (twin, cfg) = twin(TwinClock::Stepped);
    let mut arm = SafeArm::new(UrArm::connect(&cfg).expect("connect"), &cfg);
    let twist = Twist::from_array([0.03, 0.02, 0.0, 0.0, 0.0, 0.0]);
    for _ in 0..3 {
        arm.send_twist(twist).expect("send");
        arm.step().expect("step");
    }
    twin.inject_safety_stop(SafetyMode::ProtectiveStop);
    arm.send_twist(twist).expect("the stop is seen on the next cycle");
    match arm.step() {
        Err(HwError::Ur(UrError::Stopped { safety_mode, .. })) => {
            assert_eq!(safety_mode, SafetyMode::ProtectiveStop)
        }
        other => panic!("expected a protective stop, got {other:?}"),
    }
    assert!(matches!(
        arm.send_twist(twist),
        Err(HwError::Ur(UrError::NotArmed(_)))
    ));
    assert!(matches!(arm.step(), Err(HwError::Ur(UrError::NotArmed(_)))));
    // No motion after the stop, however long the controller runs.
    let before = twin.with_state(|s| s.arm.joints_rad());
    twin.with_state(|s| (0..50).for_each(|_| s.tick()));
    let after = twin.with_state(|s| s.arm.joints_rad());
    let moved = before
        .iter()
        .zip(&after)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(
        moved < 1e-15,
        "the arm moved {moved} rad during the protective stop"
    );
    // The operator re-arms: the stop is unlocked, the program sent again, motion resumes.
    arm.inner_mut().rearm().expect("rearm");
    let p0 = arm.tcp_pose().expect("pose");
    arm.send_twist(twist).expect("send");
    arm.step().expect("step");
    arm.step().expect("step");
    assert!(arm.tcp_pose().expect("pose").distance_m(&p0) > 1e-3);
}

#[test]
fn a_disconnect_mid_trajectory_is_an_error_and_the_arm_stops() {
    let (twin, mut cfg) = twin(TwinClock::RealTime);
    // Real time on a loaded machine: a longer watchdog than the robot's, so that a test thread
    // descheduled for a moment is not taken for a hung host.
    cfg.robot.ur5e.watchdog_secs = 0.5;
    let mut arm = SafeArm::new(UrArm::connect(&cfg).expect("connect"), &cfg);
    let twist = Twist::from_array([0.04, 0.0, 0.02, 0.0, 0.0, 0.0]);
    for _ in 0..3 {
        arm.send_twist(twist).expect("send");
        arm.step().expect("step");
    }
    twin.drop_connections();
    let mut failed = None;
    for _ in 0..5 {
        match arm.send_twist(twist).and_then(|_| arm.step()) {
            Ok(()) => {}
            Err(e) => {
                failed = Some(e);
                break;
            }
        }
    }
    assert!(
        matches!(failed, Some(HwError::Ur(UrError::Connection(_)))),
        "expected a lost connection, got {failed:?}"
    );
    assert!(matches!(
        arm.send_twist(twist),
        Err(HwError::Ur(UrError::NotArmed(_)))
    ));
    // The controller's watchdog stops the arm without the host.
    std::thread::sleep(Duration::from_millis(1000));
    let (trips, q0) = twin.with_state(|s| (s.watchdog_trips_secs.len(), s.arm.joints_rad()));
    std::thread::sleep(Duration::from_millis(200));
    let q1 = twin.with_state(|s| s.arm.joints_rad());
    assert_eq!(trips, 1, "the watchdog stopped the arm");
    let moved = q0.iter().zip(&q1).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    assert!(
        moved < 1e-9,
        "the arm moved {moved} rad after the disconnect had been handled"
    );
    // Re-arming reconnects.
    arm.inner_mut().rearm().expect("rearm after the disconnect");
    arm.send_twist(twist).expect("send");
    arm.step().expect("step");
}

#[test]
fn a_host_that_stops_stepping_trips_the_watchdog_and_the_driver_says_so() {
    let (twin, mut cfg) = twin(TwinClock::RealTime);
    cfg.robot.ur5e.watchdog_secs = 0.5;
    let mut arm = UrArm::connect(&cfg).expect("connect");
    arm.send_twist(Twist::from_array([0.03, 0.0, 0.0, 0.0, 0.0, 0.0]))
        .expect("send");
    arm.step().expect("step");
    std::thread::sleep(Duration::from_millis(1000));
    assert_eq!(twin.with_state(|s| s.watchdog_trips_secs.len()), 1);
    match arm.step() {
        Err(HwError::Ur(UrError::Stopped { reason, .. })) => assert!(reason.contains("watchdog"), "{reason}"),
        other => panic!("expected the watchdog, got {other:?}"),
    }
    arm.rearm().expect("rearm");
    arm.step().expect("step after re-arming");
}

#[test]
fn a_powered_off_arm_is_refused_until_the_dashboard_powers_it() {
    let (twin, cfg) = twin(TwinClock::Stepped);
    let mut dash = Dashboard::connect(twin.addresses().dashboard, timeout()).expect("dashboard");
    assert!(dash.greeting.contains("Dashboard Server"));
    dash.power_off().expect("power off");
    assert_eq!(dash.robot_mode().expect("mode"), RobotMode::PowerOff);
    match UrArm::connect(&cfg) {
        Err(UrError::NotArmed(reason)) => assert!(reason.contains("POWER_OFF"), "{reason}"),
        other => panic!("expected a refusal, got {other:?}"),
    }
    dash.power_on().expect("power on");
    dash.brake_release().expect("brake release");
    assert_eq!(dash.robot_mode().expect("mode"), RobotMode::Running);
    assert_eq!(dash.safety_status().expect("safety"), SafetyMode::Normal);
    assert!(
        dash.command("fly")
            .expect("reply")
            .starts_with("could not understand")
    );
    let arm = UrArm::connect(&cfg).expect("connect once powered");
    assert_eq!(arm.controller_version().map(|v| v.major), Some(5));
}

#[test]
fn the_twin_ignores_programs_that_are_not_ours() {
    let (twin, _) = twin(TwinClock::Stepped);
    let mut s = TcpStream::connect(twin.addresses().script).expect("script port");
    s.write_all(b"def other():\n  movej([0,0,0,0,0,0])\nend\n")
        .expect("send");
    drop(s);
    let deadline = Instant::now() + timeout();
    while twin.with_state(|s| s.events.is_empty()) {
        assert!(Instant::now() < deadline, "no event");
        std::thread::sleep(Duration::from_millis(5));
    }
    assert!(twin.with_state(|s| s.program.is_none()));
    assert!(twin.with_state(|s| s.events[0].contains("ignored")));
}

#[test]
fn an_emergency_stop_is_reported_and_rearming_waits_for_its_release() {
    let (twin, cfg) = twin(TwinClock::Stepped);
    let mut arm = SafeArm::new(UrArm::connect(&cfg).expect("connect"), &cfg);
    arm.send_twist(Twist::from_array([0.02, 0.0, 0.0, 0.0, 0.0, 0.0]))
        .expect("send");
    arm.step().expect("step");
    twin.inject_safety_stop(SafetyMode::RobotEmergencyStop);
    match arm.step() {
        Err(HwError::Ur(UrError::Stopped { safety_mode, .. })) => {
            assert_eq!(safety_mode, SafetyMode::RobotEmergencyStop)
        }
        other => panic!("expected an emergency stop, got {other:?}"),
    }
    match arm.inner_mut().rearm() {
        Err(UrError::NotArmed(reason)) => {
            assert!(reason.contains("ROBOT_EMERGENCY_STOP"), "{reason}")
        }
        other => panic!("re-arming during an emergency stop must be refused, got {other:?}"),
    }
    assert!(matches!(
        arm.send_twist(Twist::ZERO),
        Err(HwError::Ur(UrError::NotArmed(_)))
    ));
    // Released at the robot (the twin's safety mode back to normal): re-arming works.
    twin.with_state(|s| s.safety_mode = SafetyMode::Normal);
    arm.inner_mut().rearm().expect("rearm after the release");
    arm.send_twist(Twist::ZERO).expect("send");
    arm.step().expect("step");
}
