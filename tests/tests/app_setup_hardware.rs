//! The Setup screen's hardware calls run on a worker thread: against a UR twin that answers
//! every dashboard and RTDE handshake request 2 s late, the window goes on drawing frames while
//! a call waits, says what it waits for, then shows the answer.

use std::time::{Duration, Instant};

use crate::app_common;

use app_common::FixedDir;
use egui_kittest::kittest::Queryable;
use fabco::gui::AppState;
use fabco_hw::BenchConfig;
use fabco_hw::ur::{RobotMode, TwinOptions, UrTwin};

#[test]
fn a_controller_that_answers_two_seconds_late_does_not_stop_the_window() {
    let sim = BenchConfig::default_sim();
    let ur = UrTwin::start(
        &sim,
        &TwinOptions {
            reply_delay: Duration::from_secs(2),
            ..TwinOptions::default()
        },
    )
    .expect("UR twin");
    let dir = FixedDir::new("fabco-app-setup-slow-twin");
    let mut bench = ur.bench_config(&sim);
    // Each reply comes 2 s late; the driver waits up to 5 s for one.
    bench.robot.ur5e.timeout_secs = 5.0;
    let state = AppState::new(app_common::options(dir.path(), bench, vec![])).expect("state");
    let mut h = app_common::harness(state, [960.0, 1000.0], false);
    h.run_steps(3);
    h.get_by_label("Arm, motion capture, gripper, encoder").click();
    h.run_steps(3);
    assert!(h.query_by_label("Not checked yet.").is_some());

    // A connection check: the RTDE handshake, every reply 2 s late.
    h.get_by_label("Check connection").click();
    h.run_steps(3);
    assert!(h.query_by_label("checking the connection…").is_some());
    let start = Instant::now();
    while h.query_by_label("checking the connection…").is_some() {
        assert!(start.elapsed() < Duration::from_secs(60), "the check did not end");
        h.run_steps(1);
        std::thread::sleep(Duration::from_millis(20));
    }
    h.run_steps(2);
    assert!(
        h.query_by_label_contains("controller 5.15.0, robot mode")
            .is_some(),
        "the check's answer is not shown"
    );

    // A dashboard command to an arm that is powered off.
    ur.with_state(|s| s.robot_mode = RobotMode::PowerOff);
    h.get_by_label("Power on").click();
    h.run_steps(3);
    // The frames above returned before the twin answered: the call did not run on them.
    assert_eq!(
        ur.with_state(|s| s.robot_mode),
        RobotMode::PowerOff,
        "the twin answered within the click's frames: the call was not delayed"
    );
    assert!(
        h.query_by_label("powering on…").is_some(),
        "the spinner line says what the window waits for"
    );
    let (start, mut frames) = (Instant::now(), 0);
    while h.query_by_label("powering on").is_none() {
        assert!(start.elapsed() < Duration::from_secs(30), "no answer came");
        h.run_steps(1);
        frames += 1;
        std::thread::sleep(Duration::from_millis(20));
    }
    assert!(
        frames >= 20,
        "only {frames} frames were drawn while the call waited 2 s"
    );
    assert_eq!(ur.with_state(|s| s.robot_mode), RobotMode::Idle);
}
