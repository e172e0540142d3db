//! Calibration end to end through the real drivers: the UR driver moves the twin's arm to the
//! calibration poses, the NatNet client reads the pipette body that the NatNet twin streams
//! from that arm in a Motive frame offset from the base, and the fit recovers the offset.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use fabco_hw::calibration::{BaseFromMocap, calibration_poses, collect_pairs, fit_rigid};
use fabco_hw::natnet::{NatNetClient, NatNetTwin, NatNetTwinOptions, Version};
use fabco_hw::ur::{TwinOptions, UrTwin};
use fabco_hw::{BenchConfig, GraspOffset, RobotArm, TaskScene, TrackerFrame, open_bench};
use glam::{DQuat, DVec3};

#[test]
fn the_fit_recovers_motives_frame_through_both_drivers() {
    let bench = BenchConfig::default_sim();
    let truth = BaseFromMocap {
        rotation_xyzw: DQuat::from_euler(glam::EulerRot::ZYX, 2.1, 0.05, -0.03).to_array(),
        translation_m: [1.2, -0.6, -0.9],
    };
    let ur = Arc::new(UrTwin::start(&bench, &TwinOptions::default()).expect("UR twin"));
    let mut cfg = ur.bench_config(&bench);
    let mut natnet = NatNetTwin::start(NatNetTwinOptions {
        command_port: 0,
        version: Version::new(4, 1),
        bodies: ["interface".into(), "pipette".into()],
        rate_hz: 200.0,
        base_from_mocap: truth,
        centre_in_base_m: bench.workspace.centre_in_base_m,
        multicast: None,
    })
    .expect("NatNet twin");
    cfg.mocap.natnet.command_port = natnet.address().port();
    let scene = TaskScene::new(&bench);
    // The NatNet twin follows the UR twin's arm: the pipette body is the gripped pipette.
    let stop = Arc::new(AtomicBool::new(false));
    let (s, arm_twin, sc) = (Arc::clone(&stop), Arc::clone(&ur), scene.clone());
    let streamer = std::thread::spawn(move || {
        let mut t = 0.0;
        while !s.load(Ordering::Relaxed) {
            let tcp = arm_twin.with_state(|st| st.arm.tcp_pose()).expect("pose");
            let pipette = sc.pipette_pose(&tcp, &GraspOffset::NOMINAL);
            natnet
                .send_frame(&TrackerFrame {
                    time_secs: t,
                    interface: Some(tcp),
                    pipette: Some(pipette),
                    gripper_opening_m: None,
                })
                .expect("send");
            t += 0.005;
            std::thread::sleep(Duration::from_millis(5));
        }
    });
    let mut tracker = NatNetClient::connect(&cfg).expect("NatNet client");
    let mut arm = open_bench(&cfg).expect("UR driver");
    let poses = calibration_poses(&bench, 0.3);
    let centre = DVec3::from_array(bench.workspace.centre_in_base_m);
    let marker = |tcp: &fabco_hw::Pose| scene.pipette_pose(tcp, &GraspOffset::NOMINAL).position_m + centre;
    let pipette_id = tracker.body_ids()[1];
    let pairs = collect_pairs(
        &mut arm,
        &mut tracker,
        pipette_id,
        &poses,
        10,
        &marker,
        &mut |_| true,
    )
    .expect("pairs");
    stop.store(true, Ordering::Relaxed);
    streamer.join().expect("streamer");
    assert_eq!(pairs.len(), 9);
    let fit = fit_rigid(&pairs, 0.02)
        .expect("fit")
        .accept(0.001)
        .expect("within 1 mm");
    let angle_deg = fit
        .base_from_mocap
        .rotation()
        .angle_between(truth.rotation())
        .to_degrees();
    let dt_mm = (DVec3::from_array(fit.base_from_mocap.translation_m)
        - DVec3::from_array(truth.translation_m))
    .length()
        * 1e3;
    println!(
        "calibration through the twins: rotation error {angle_deg:.5} deg, translation error {dt_mm:.4} mm, rms residual {:.4} mm",
        fit.rms_m * 1e3
    );
    assert!(angle_deg < 0.01 && dt_mm < 0.1, "{angle_deg} deg, {dt_mm} mm");
    arm.stop().expect("stop");
}
