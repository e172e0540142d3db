//! The bench app driven by egui_kittest with simulated time (the harness advances egui's clock
//! by a fixed step; nothing waits on the wall clock): set up a participant, demonstrate with a
//! synthetic participant, review, accept or redo; the condition without feedback shows no
//! feasibility; a take tracking rejects offers only Redo. Snapshots (lavapipe) of the setup,
//! demonstrate and feedback screens go through the project's one snapshot function.

use std::sync::OnceLock;

use crate::app_common;

use app_common::{FixedDir, snapshot};
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use fabco::bench_session::Phase;
use fabco::domain::{AttemptStatus, Condition};
use fabco::gui::{AppState, FabcoApp};
use fabco_hw::BenchConfig;
use fabco_tests::dynamics::small_dynamics;

/// A small IDM/FDM saved once for every test of this file.
fn models_dir() -> &'static std::path::Path {
    static DIR: OnceLock<FixedDir> = OnceLock::new();
    DIR.get_or_init(|| {
        let d = small_dynamics(150, 11);
        let dir = FixedDir::new("fabco-app-bench-models");
        let models = dir.path().join("small");
        d.idm.save(&models).expect("save idm");
        d.fdm.save(&models).expect("save fdm");
        dir
    })
    .path()
}

struct Bench {
    harness: Harness<'static, FabcoApp>,
    _dir: FixedDir,
}

/// The app on a fresh store in a folder named after the test (`name`).
fn bench_app(name: &str, bench: BenchConfig) -> Bench {
    bench_app_sized(name, bench, [960.0, 600.0])
}

/// [`bench_app`] in a window of `size` points.
fn bench_app_sized(name: &str, bench: BenchConfig, size: [f32; 2]) -> Bench {
    let dir = FixedDir::new(&format!("fabco-app-bench-{name}"));
    let options = app_common::options(dir.path(), bench, vec![models_dir().to_path_buf()]);
    let state = AppState::new(options).expect("app state");
    let harness = app_common::harness(state, size, true);
    Bench { harness, _dir: dir }
}

fn click(h: &mut Harness<'static, FabcoApp>, label: &str) {
    h.get_by_label(label).click();
    h.run_steps(3);
}

/// Create the participant the form suggests (P1, played by the synthetic P1) and open
/// `condition`.
fn set_up(h: &mut Harness<'static, FabcoApp>, condition: Condition) {
    h.run_steps(3);
    click(h, "Create participant");
    assert_eq!(h.state().state.store.participants().expect("list").len(), 1);
    if condition == Condition::WithoutFeedback {
        click(h, "Without feedback (control)");
    }
    click(h, "Start session");
    let s = h.state().state.session.as_ref().expect("a session is open");
    assert_eq!(s.condition(), condition);
}

fn phase_is_review(h: &Harness<'static, FabcoApp>) -> bool {
    h.state()
        .state
        .session
        .as_ref()
        .is_some_and(|s| matches!(s.phase, Phase::Review(_)))
}

/// Start a take and step simulated time until the feedback view is up.
fn demonstrate(h: &mut Harness<'static, FabcoApp>) {
    click(h, "Start demonstration (Space)");
    for _ in 0..600 {
        if phase_is_review(h) {
            h.run_steps(2);
            return;
        }
        h.step();
    }
    panic!("the take did not stop within 30 s of simulated time");
}

fn accepted(h: &Harness<'static, FabcoApp>) -> Vec<fabco::store::DemonstrationRow> {
    h.state()
        .state
        .store
        .all_demonstrations()
        .expect("rows")
        .into_iter()
        .filter(|d| d.status == AttemptStatus::Accepted)
        .collect()
}

#[test]
fn demonstrate_review_with_colour_bar_and_accept_stores_it_with_w() {
    let mut b = bench_app("accept", BenchConfig::default_sim());
    let h = &mut b.harness;
    h.run_steps(3);
    snapshot(h, "app_setup");
    set_up(h, Condition::WithFeedback);
    assert!(
        h.query_by_label_contains("Demonstration 1 of 50, with feedback")
            .is_some()
    );
    click(h, "Start demonstration (Space)");
    h.run_steps(40);
    assert!(
        h.state()
            .state
            .session
            .as_ref()
            .is_some_and(|s| matches!(s.phase, Phase::Recording { .. })),
        "2 s in, the take is still being recorded"
    );
    snapshot(h, "app_demonstrate");
    for _ in 0..600 {
        if phase_is_review(h) {
            break;
        }
        h.step();
    }
    assert!(phase_is_review(h), "the take stopped by itself");
    h.run_steps(2);
    // The feedback view: colour bar and the summary's feasibility.
    assert!(h.query_by_label("Feasibility w").is_some(), "colour bar");
    assert!(h.query_by_label_contains("Mean feasibility w =").is_some());
    assert!(h.query_by_label("Accept (Enter)").is_some() && h.query_by_label("Redo (R)").is_some());
    snapshot(h, "app_feedback");
    pick_a_point_then_orbit_and_resume(h);
    let shown_w = {
        let s = h.state().state.session.as_ref().expect("session");
        let r = s.review().expect("review");
        r.scored.report.as_ref().expect("scored").mean_w()
    };
    h.key_press(egui::Key::Enter);
    h.run_steps(3);
    let rows = accepted(h);
    assert_eq!(rows.len(), 1);
    let w = rows[0].mean_w.expect("w stored");
    assert!((w - shown_w).abs() < 1e-12, "stored {w} vs shown {shown_w}");
    assert!(rows[0].feedback_shown && rows[0].frames > 100 && rows[0].steps > 10);
    let stored = h
        .state()
        .state
        .store
        .load_demonstration(rows[0].id)
        .expect("load");
    assert!(
        stored
            .steps
            .iter()
            .all(|s| s.w.is_some_and(|w| (0.0..=1.0).contains(&w)))
    );
    // Back on the demonstrate screen with the next one.
    assert!(h.query_by_label_contains("Demonstration 2 of 50").is_some());
}

/// Click a point of the path: its w, worst axis and limits appear. A drag orbits and pauses the
/// auto-rotation; a double-click resumes it.
fn pick_a_point_then_orbit_and_resume(h: &mut Harness<'static, FabcoApp>) {
    assert!(
        h.state().state.scene_view.is_auto_rotating(),
        "the feedback view turns"
    );
    h.step();
    let point = {
        let s = h.state().state.session.as_ref().expect("session");
        let demo = s
            .review()
            .expect("review")
            .scored
            .take
            .demonstration
            .as_ref()
            .expect("demo");
        let p = demo.interface[demo.interface.len() / 2];
        glam::Vec3::new(p[0] as f32, p[1] as f32, p[2] as f32)
    };
    let pos = h
        .state()
        .state
        .scene_view
        .project(point)
        .expect("the middle of the path is on screen");
    let button = |pressed| egui::Event::PointerButton {
        pos,
        button: egui::PointerButton::Primary,
        pressed,
        modifiers: egui::Modifiers::NONE,
    };
    h.hover_at(pos);
    h.step();
    h.event(button(true));
    h.step();
    h.event(button(false));
    h.run_steps(2);
    assert!(
        h.query_by_label("Selected point").is_some(),
        "a clicked point is pinned"
    );
    assert!(h.query_by_label_contains("worst axis:").is_some());
    assert!(h.query_all_by_label_contains(": w = ").next().is_some());
    // Orbit with a left-drag: the rotation pauses.
    let far = pos + egui::vec2(80.0, 10.0);
    h.event(button(true));
    h.step();
    h.hover_at(far);
    h.step();
    h.event(egui::Event::PointerButton {
        pos: far,
        button: egui::PointerButton::Primary,
        pressed: false,
        modifiers: egui::Modifiers::NONE,
    });
    h.run_steps(2);
    assert!(
        !h.state().state.scene_view.is_auto_rotating(),
        "a drag pauses the rotation"
    );
    // Double-click resumes it.
    for _ in 0..2 {
        h.event(egui::Event::PointerButton {
            pos: far,
            button: egui::PointerButton::Primary,
            pressed: true,
            modifiers: egui::Modifiers::NONE,
        });
        h.event(egui::Event::PointerButton {
            pos: far,
            button: egui::PointerButton::Primary,
            pressed: false,
            modifiers: egui::Modifiers::NONE,
        });
        h.step();
    }
    h.run_steps(2);
    assert!(
        h.state().state.scene_view.is_auto_rotating(),
        "a double-click resumes the rotation"
    );
}

#[test]
fn redo_keeps_the_attempt_but_not_as_accepted() {
    let mut b = bench_app("redo", BenchConfig::default_sim());
    let h = &mut b.harness;
    set_up(h, Condition::WithFeedback);
    demonstrate(h);
    h.key_press(egui::Key::R);
    h.run_steps(3);
    let rows = h.state().state.store.all_demonstrations().expect("rows");
    assert_eq!(rows.len(), 1);
    assert_eq!(rows[0].status, AttemptStatus::Redone);
    assert_eq!(rows[0].accepted_index, None);
    assert!(rows[0].frames > 100, "the redone take keeps its frames");
    assert!(accepted(h).is_empty());
    assert!(
        h.query_by_label_contains("Demonstration 1 of 50").is_some(),
        "still the first"
    );
}

#[test]
fn without_feedback_no_feasibility_is_visible_but_w_is_stored() {
    let mut b = bench_app("without-feedback", BenchConfig::default_sim());
    let h = &mut b.harness;
    set_up(h, Condition::WithoutFeedback);
    demonstrate(h);
    assert!(h.query_by_label("Accept (Enter)").is_some());
    assert!(h.query_by_label("Feasibility w").is_none(), "no colour bar");
    assert!(
        h.query_all_by_label_contains("easib").next().is_none(),
        "no feasibility text"
    );
    assert!(h.query_all_by_label_contains("w =").next().is_none(), "no scores");
    assert!(h.query_by_label_contains("without feedback").is_some());
    // The path is plain: one colour, no scalar.
    let scene = h.state().state.scene_view.scene();
    assert!(
        scene
            .paths
            .iter()
            .all(|p| matches!(p.colors, fabco_render::scene::PathColors::Solid(_)))
    );
    click(h, "Accept (Enter)");
    let rows = accepted(h);
    assert_eq!(rows.len(), 1);
    assert!(!rows[0].feedback_shown);
    assert!(rows[0].mean_w.is_some(), "w is computed and stored all the same");
}

#[test]
fn a_take_tracking_rejects_offers_only_redo() {
    let mut bench = BenchConfig::default_sim();
    // Occlusions everywhere: every take loses far more than the rules allow.
    bench.mocap.dropout_start_probability = 0.3;
    bench.mocap.dropout_mean_frames = 30.0;
    let mut b = bench_app("tracking-rejected", bench);
    let h = &mut b.harness;
    set_up(h, Condition::WithFeedback);
    demonstrate(h);
    assert!(h.query_by_label("Accept (Enter)").is_none(), "no Accept");
    assert!(h.query_by_label("Redo (R)").is_some());
    assert!(
        h.query_by_label("Motion capture lost too much of this take.")
            .is_some()
    );
    assert!(
        h.query_by_label_contains("please repeat the demonstration")
            .is_some(),
        "says why"
    );
    h.key_press(egui::Key::Enter);
    h.run_steps(3);
    assert!(
        h.state()
            .state
            .store
            .all_demonstrations()
            .expect("rows")
            .is_empty(),
        "Enter does not accept"
    );
    click(h, "Redo (R)");
    let rows = h.state().state.store.all_demonstrations().expect("rows");
    assert_eq!(rows.len(), 1);
    assert_eq!(rows[0].status, AttemptStatus::Rejected);
    assert!(rows[0].frames > 0);
}

/// The real motion capture's path through the app: a NatNet twin streams a synthetic
/// participant in real time; the Demonstrate screen shows which bodies are tracked and lets the
/// take start only when both are; the accepted demonstration is stored with the transform
/// that mapped Motive's frame.
#[test]
fn a_take_from_the_motion_capture_twin_waits_for_tracking_and_keeps_its_transform() {
    use std::sync::Arc;
    use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
    use std::time::{Duration, Instant};

    use fabco_hw::PoseTracker;
    use fabco_hw::calibration::BaseFromMocap;
    use fabco_hw::natnet::{NatNetTwin, NatNetTwinOptions};
    use rand::SeedableRng;

    let mut bench = BenchConfig::default_sim();
    let calibration = BaseFromMocap {
        rotation_xyzw: glam::DQuat::from_rotation_z(0.7).to_array(),
        translation_m: [0.1, -0.4, 0.05],
    };
    let mut twin = NatNetTwin::start(NatNetTwinOptions {
        base_from_mocap: calibration,
        ..NatNetTwinOptions::default()
    })
    .expect("twin");
    bench.mocap.tracker = fabco_hw::config::TrackerKind::Natnet;
    bench.mocap.natnet.command_port = twin.address().port();
    bench.mocap.natnet.base_from_mocap = calibration;
    // The interface's finger encoder, streaming a fixed opening of 12.3 mm.
    let mut encoder = fabco_hw::encoder::EncoderTwin::start().expect("encoder twin");
    bench.encoder.enabled = true;
    bench.encoder.port = encoder.port().display().to_string();
    // A slow demonstration streamed in real time, over and over, first with the pipette hidden.
    let stop = Arc::new(AtomicBool::new(false));
    let hide_pipette = Arc::new(AtomicBool::new(true));
    // Where the stream is in the looped demonstration, in ms from its start: the take starts
    // just after a loop begins, so it never straddles the jump to the next loop.
    let position_ms = Arc::new(AtomicU64::new(u64::MAX));
    let (s, hide, b) = (Arc::clone(&stop), Arc::clone(&hide_pipette), bench.clone());
    let position = Arc::clone(&position_ms);
    let streamer = std::thread::spawn(move || {
        let scene = fabco_hw::TaskScene::new(&b);
        let mut rng = rand::rngs::StdRng::seed_from_u64(3);
        let person =
            fabco_hw::sim::Participant::new(fabco_hw::sim::ParticipantConfig::shipped().remove(3), &b);
        let start = scene.random_demonstration_start(&mut rng);
        let motion = person.demonstrate(&scene, &start, &mut rng);
        let mut cfg = b.mocap.clone();
        cfg.dropout_start_probability = 0.0;
        let mut t_offset = 0.0;
        while !s.load(Ordering::Relaxed) {
            let mut tracker =
                fabco_hw::sim::SimTracker::new(&motion, &cfg, rand::rngs::StdRng::seed_from_u64(9))
                    .expect("tracker");
            let mut last = 0.0;
            while let Ok(Some(mut f)) = tracker.next_frame() {
                if s.load(Ordering::Relaxed) {
                    return;
                }
                last = f.time_secs;
                position.store((last * 1e3) as u64, Ordering::Relaxed);
                f.time_secs += t_offset;
                if hide.load(Ordering::Relaxed) {
                    f.pipette = None;
                }
                twin.send_frame(&f).expect("send");
                let reading = fabco_hw::encoder::EncoderReading {
                    seq: (f.time_secs * cfg.rate_hz) as u32,
                    device_time_secs: f.time_secs,
                    raw: 1234,
                    opening_m: 0.0123,
                };
                encoder.send(&reading).expect("encoder");
                std::thread::sleep(Duration::from_secs_f64(1.0 / cfg.rate_hz));
            }
            t_offset += last + 1.0;
        }
    });

    let mut b = bench_app("mocap", bench);
    let h = &mut b.harness;
    h.run_steps(3);
    click(h, "Create participant");
    h.get_by_label_contains("Motion capture (OptiTrack at 127.0.0.1")
        .click();
    h.run_steps(2);
    click(h, "Start session");
    let wait =
        |h: &mut Harness<'static, FabcoApp>, what: &str, f: &dyn Fn(&Harness<'static, FabcoApp>) -> bool| {
            let t = Instant::now();
            while !f(h) {
                assert!(t.elapsed() < Duration::from_secs(30), "waited for {what}");
                h.run_steps(1);
                std::thread::sleep(Duration::from_millis(10));
            }
        };
    wait(h, "the pipette reported missing", &|h| {
        h.query_by_label_contains("interface tracked, pipette NOT TRACKED")
            .is_some()
    });
    // Start is refused while a body is missing.
    h.get_by_label("Start demonstration (Space)").click();
    h.run_steps(2);
    assert!(
        h.state()
            .state
            .session
            .as_ref()
            .is_some_and(|s| matches!(s.phase, Phase::Ready))
    );
    hide_pipette.store(false, Ordering::Relaxed);
    wait(h, "both bodies tracked", &|h| {
        h.query_by_label_contains("interface tracked, pipette tracked")
            .is_some()
    });
    wait(h, "the streamed demonstration starting over", &|_| {
        position_ms.load(Ordering::Relaxed) < 400
    });
    h.get_by_label("Start demonstration (Space)").click();
    h.run_steps(2);
    wait(h, "a take recording", &|h| {
        h.state()
            .state
            .session
            .as_ref()
            .is_some_and(|s| matches!(s.phase, Phase::Recording { .. }))
    });
    let started = Instant::now();
    while started.elapsed() < Duration::from_secs(2) && !phase_is_review(h) {
        h.run_steps(1);
        std::thread::sleep(Duration::from_millis(10));
    }
    if !phase_is_review(h) {
        click(h, "Stop (Space)");
    }
    wait(h, "the review", &phase_is_review);
    h.run_steps(2);
    click(h, "Accept (Enter)");
    stop.store(true, Ordering::Relaxed);
    streamer.join().expect("streamer");
    let rows = accepted(h);
    assert_eq!(rows.len(), 1, "one accepted demonstration");
    assert_eq!(
        rows[0].base_from_mocap,
        Some(calibration),
        "stored with the transform that mapped it"
    );
    assert!(rows[0].frames > 30, "{} frames from the twin", rows[0].frames);
    assert!(rows[0].steps > 5, "{} resampled steps", rows[0].steps);
    let stored = h
        .state()
        .state
        .store
        .load_demonstration(rows[0].id)
        .expect("load");
    assert!(
        stored
            .steps
            .iter()
            .all(|st| (st.gripper_opening_m - 0.0123).abs() < 1e-6),
        "every step carries the encoder's opening"
    );
}

/// The Calibrate step of the bench setup against the twins: the UR twin's arm carries the
/// pipette, the NatNet twin streams it in a Motive frame offset from the base; after the
/// operator's go the residuals are shown and the fit is taken into use; with a bound of 0 mm
/// the same fit is refused.
#[test]
fn the_calibrate_step_shows_residuals_and_takes_the_fit_or_refuses_it() {
    use std::sync::Arc;
    use std::sync::atomic::{AtomicBool, Ordering};
    use std::time::{Duration, Instant};

    use egui::Key;
    use fabco_hw::RobotArm;
    use fabco_hw::calibration::BaseFromMocap;
    use fabco_hw::natnet::{NatNetTwin, NatNetTwinOptions, Version};
    use fabco_hw::ur::{TwinOptions, UrTwin};

    let sim = BenchConfig::default_sim();
    let truth = BaseFromMocap {
        rotation_xyzw: glam::DQuat::from_rotation_z(-1.1).to_array(),
        translation_m: [0.9, 0.3, -0.7],
    };
    let ur = Arc::new(UrTwin::start(&sim, &TwinOptions::default()).expect("UR twin"));
    let mut bench = ur.bench_config(&sim);
    let mut natnet = NatNetTwin::start(NatNetTwinOptions {
        version: Version::new(3, 1),
        rate_hz: 200.0,
        base_from_mocap: truth,
        centre_in_base_m: sim.workspace.centre_in_base_m,
        ..NatNetTwinOptions::default()
    })
    .expect("NatNet twin");
    bench.mocap.tracker = fabco_hw::config::TrackerKind::Natnet;
    bench.mocap.natnet.command_port = natnet.address().port();
    let stop = Arc::new(AtomicBool::new(false));
    let (s, arm, scene) = (Arc::clone(&stop), Arc::clone(&ur), fabco_hw::TaskScene::new(&sim));
    let streamer = std::thread::spawn(move || {
        let mut t = 0.0;
        while !s.load(Ordering::Relaxed) {
            let tcp = arm.with_state(|st| st.arm.tcp_pose()).expect("pose");
            let pipette = scene.pipette_pose(&tcp, &fabco_hw::GraspOffset::NOMINAL);
            let f = fabco_hw::TrackerFrame {
                time_secs: t,
                interface: Some(tcp),
                pipette: Some(pipette),
                gripper_opening_m: None,
            };
            natnet.send_frame(&f).expect("send");
            t += 0.005;
            std::thread::sleep(Duration::from_millis(5));
        }
    });
    // Tall enough for the whole bench form and the residuals.
    let mut b = bench_app_sized("calibrate", bench, [960.0, 1200.0]);
    let h = &mut b.harness;
    h.run_steps(3);
    assert!(
        h.query_by_label_contains("UR5e at 127.0.0.1, OptiTrack at 127.0.0.1")
            .is_some(),
        "the bench in one line"
    );
    click(h, "Arm, motion capture, gripper, encoder");
    let calibrate = |h: &mut Harness<'static, FabcoApp>| {
        h.get_by_label("Calibrate (the arm carries the pipette to 9 poses)")
            .click();
        let t = Instant::now();
        loop {
            assert!(
                t.elapsed() < Duration::from_secs(60),
                "the calibration did not end"
            );
            h.run_steps(1);
            if h.query_by_label("Start trial (Enter)").is_some() {
                h.get_by_label("Start trial (Enter)").click();
            }
            if h.query_by_label_contains("accepted: ").is_some()
                || h.query_by_label_contains("refused: ").is_some()
            {
                break;
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        h.run_steps(2);
    };
    calibrate(h);
    assert!(h.query_by_label("pair 9").is_some(), "a residual per pair");
    assert!(
        h.query_by_label_contains("accepted: this transform is now in use")
            .is_some()
    );
    let used = h.state().state.bench.mocap.natnet.base_from_mocap;
    let angle = used.rotation().angle_between(truth.rotation()).to_degrees();
    let dt =
        (glam::DVec3::from_array(used.translation_m) - glam::DVec3::from_array(truth.translation_m)).length();
    assert!(angle < 0.01 && dt < 1e-4, "{angle} deg, {dt} m");
    // A bound of 0 mm: the same kind of fit is refused, and the transform in use stays.
    h.get_by_label("Largest residual allowed (mm)").click();
    h.run_steps(1);
    h.key_press_modifiers(egui::Modifiers::COMMAND, Key::A);
    h.get_by_label("Largest residual allowed (mm)").type_text("0");
    h.key_press(Key::Enter);
    h.run_steps(2);
    calibrate(h);
    assert!(
        h.query_by_label_contains("refused: calibration: pair").is_some(),
        "refused by the bound"
    );
    assert_eq!(h.state().state.bench.mocap.natnet.base_from_mocap, used);
    stop.store(true, Ordering::Relaxed);
    streamer.join().expect("streamer");
}
