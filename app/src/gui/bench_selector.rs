//! The bench selector of the Setup screen: the built-in simulator or a UR5e (or its twin) over
//! RTDE with its host and ports, a connection check that reports the controller's state, and
//! the operator's dashboard commands (power, brakes, stopping the program, clearing a
//! protective stop: re-arming).
//!
//! The choice is `AppState::bench.robot`, which the Training screen's robot data and the
//! Evaluate screen's rollouts use. Below it: the motion capture (simulated or OptiTrack over
//! NatNet, with the Calibrate step), the gripper and the finger encoder, each with a check
//! through its driver. Every call to the hardware runs on a worker ([`BenchTask`]): the window
//! keeps drawing while a controller or a port is slow to answer.

use fabco_hw::RobotKind;
use fabco_hw::ur::Dashboard;

use crate::bench_check::{DashboardCommand, dashboard_command, rearm};
use crate::gui::bench_task::{BenchTask, status_ui};
use crate::gui::state::AppState;

/// The form's state: what the last check or command said, the calibration.
#[derive(Debug)]
pub struct BenchSelector {
    arm: BenchTask,
    sensing: BenchTask,
    calibration: Option<crate::jobs::calibration::CalibrationRun>,
    /// The largest residual a calibration may have, millimetres.
    pub bound_mm: f64,
    calibration_verdict: Option<(bool, String)>,
    save_path: String,
}

impl Default for BenchSelector {
    fn default() -> Self {
        Self {
            arm: BenchTask::default(),
            sensing: BenchTask::default(),
            calibration: None,
            bound_mm: 5.0,
            calibration_verdict: None,
            save_path: "bench.toml".into(),
        }
    }
}

/// The operator's dashboard buttons: label, what the spinner says, the command, what it says
/// when it went through.
const DASHBOARD_BUTTONS: [(&str, &str, DashboardCommand, &str); 3] = [
    ("Power on", "powering on", Dashboard::power_on, "powering on"),
    (
        "Release brakes",
        "releasing the brakes",
        Dashboard::brake_release,
        "releasing the brakes",
    ),
    (
        "Stop program",
        "stopping the program",
        Dashboard::stop,
        "program stopped",
    ),
];

impl BenchSelector {
    /// The selector; disabled while a job runs on the arm.
    pub fn ui(&mut self, ui: &mut egui::Ui, state: &mut AppState) {
        use fabco_hw::config::TrackerKind;
        ui.heading("Bench");
        let b = &state.bench;
        let mut parts = vec![
            b.robot.describe(),
            match b.mocap.tracker {
                TrackerKind::Simulated => "simulated motion capture".to_owned(),
                TrackerKind::Natnet => format!("OptiTrack at {}", b.mocap.natnet.server),
            },
        ];
        if b.gripper.enabled {
            parts.push("gripper".into());
        }
        if b.encoder.enabled {
            parts.push("finger encoder".into());
        }
        ui.label(parts.join(", "));
        // Folded by default: the form is for setting up the bench, not for every session.
        egui::CollapsingHeader::new("Arm, motion capture, gripper, encoder")
            .id_salt("bench-parts")
            .default_open(false)
            .show(ui, |ui| {
                self.arm_ui(ui, state);
                let busy = state
                    .training
                    .as_ref()
                    .is_some_and(crate::jobs::TrainingJob::is_running);
                self.sensing_ui(ui, state, busy);
            });
    }

    fn arm_ui(&mut self, ui: &mut egui::Ui, state: &mut AppState) {
        let busy = state
            .training
            .as_ref()
            .is_some_and(crate::jobs::TrainingJob::is_running);
        let before = state.bench.robot.clone();
        ui.add_enabled_ui(!busy, |ui| {
            let robot = &mut state.bench.robot;
            let l = ui.label("Arm");
            egui::ComboBox::from_id_salt("bench-arm")
                .selected_text(match robot.kind {
                    RobotKind::Simulated => "Simulated UR5e (built-in)",
                    RobotKind::Ur5e => "UR5e over RTDE",
                })
                .show_ui(ui, |ui| {
                    ui.selectable_value(&mut robot.kind, RobotKind::Simulated, "Simulated UR5e (built-in)");
                    ui.selectable_value(
                        &mut robot.kind,
                        RobotKind::Ur5e,
                        "UR5e over RTDE (or its twin: fabco twin)",
                    );
                })
                .response
                .labelled_by(l.id);
            if robot.kind == RobotKind::Ur5e {
                let u = &mut robot.ur5e;
                egui::Grid::new("bench-ur5e").num_columns(2).show(ui, |ui| {
                    let l = ui.label("Controller host");
                    ui.text_edit_singleline(&mut u.host).labelled_by(l.id);
                    ui.end_row();
                    for (label, port) in [
                        ("RTDE port", &mut u.rtde_port),
                        ("Script port", &mut u.script_port),
                        ("Dashboard port", &mut u.dashboard_port),
                    ] {
                        let l = ui.label(label);
                        ui.add(egui::DragValue::new(port).range(1..=65535))
                            .labelled_by(l.id);
                        ui.end_row();
                    }
                });
            }
        });
        if state.bench.robot != before {
            self.arm.clear();
        }
        if state.bench.robot.capabilities().steps_in_lockstep {
            return;
        }
        if let Err(e) = state.bench.robot.ur5e.validate() {
            ui.colored_label(ui.visuals().error_fg_color, e.to_string());
            return;
        }
        let ctx = ui.ctx().clone();
        ui.add_enabled_ui(!busy && !self.arm.is_running(), |ui| {
            ui.horizontal_wrapped(|ui| {
                let b = state.bench.clone();
                if ui.button("Check connection").clicked() {
                    self.arm.start(&ctx, "checking the connection", move || {
                        crate::bench_check::arm(&b)
                    });
                }
                for (label, doing, command, done) in DASHBOARD_BUTTONS {
                    if ui.button(label).clicked() {
                        let b = state.bench.clone();
                        self.arm
                            .start(&ctx, doing, move || dashboard_command(&b, command, done));
                    }
                }
                if ui
                    .button("Re-arm")
                    .on_hover_text(
                        "Unlock a protective stop, close the safety pop-up and check the connection",
                    )
                    .clicked()
                {
                    let b = state.bench.clone();
                    self.arm.start(&ctx, "re-arming", move || rearm(&b));
                }
            });
        });
        self.arm.ui(ui, Some("Not checked yet."));
        ui.label("Robot data (Training) and rollouts (Evaluate, one trial at a time after your go) run on this arm.");
    }

    /// The motion capture (with its calibration), the gripper and the finger encoder.
    fn sensing_ui(&mut self, ui: &mut egui::Ui, state: &mut AppState, busy: bool) {
        use fabco_hw::config::TrackerKind;
        let before = (
            state.bench.mocap.clone(),
            state.bench.gripper.clone(),
            state.bench.encoder.clone(),
        );
        ui.add_enabled_ui(!busy, |ui| {
            let mocap = &mut state.bench.mocap;
            let l = ui.label("Motion capture");
            egui::ComboBox::from_id_salt("bench-tracker")
                .selected_text(match mocap.tracker {
                    TrackerKind::Simulated => "Simulated motion capture",
                    TrackerKind::Natnet => "OptiTrack Motive (NatNet)",
                })
                .show_ui(ui, |ui| {
                    ui.selectable_value(
                        &mut mocap.tracker,
                        TrackerKind::Simulated,
                        "Simulated motion capture",
                    );
                    ui.selectable_value(
                        &mut mocap.tracker,
                        TrackerKind::Natnet,
                        "OptiTrack Motive (NatNet)",
                    );
                })
                .response
                .labelled_by(l.id);
            if mocap.tracker == TrackerKind::Natnet {
                let n = &mut mocap.natnet;
                egui::Grid::new("bench-natnet").num_columns(2).show(ui, |ui| {
                    for (label, text) in [
                        ("Motive host", &mut n.server),
                        ("Interface body", &mut n.interface_body),
                        ("Pipette body", &mut n.pipette_body),
                    ] {
                        let l = ui.label(label);
                        ui.text_edit_singleline(text).labelled_by(l.id);
                        ui.end_row();
                    }
                    let l = ui.label("Command port");
                    ui.add(egui::DragValue::new(&mut n.command_port).range(1..=65535))
                        .labelled_by(l.id);
                    ui.end_row();
                    let l = ui.label("Multicast");
                    ui.checkbox(&mut n.multicast, "").labelled_by(l.id);
                    ui.end_row();
                });
            }
            let g = &mut state.bench.gripper;
            ui.checkbox(&mut g.enabled, "ROBOTIS RH-P12-RN(A) gripper connected");
            if g.enabled {
                ui.horizontal(|ui| {
                    let l = ui.label("Gripper port");
                    ui.text_edit_singleline(&mut g.port).labelled_by(l.id);
                });
            }
            let e = &mut state.bench.encoder;
            ui.checkbox(&mut e.enabled, "Finger encoder of the interface connected");
            if e.enabled {
                ui.horizontal(|ui| {
                    let l = ui.label("Encoder port");
                    ui.text_edit_singleline(&mut e.port).labelled_by(l.id);
                });
            }
        });
        if (
            state.bench.mocap.clone(),
            state.bench.gripper.clone(),
            state.bench.encoder.clone(),
        ) != before
        {
            self.sensing.clear();
        }
        let natnet = state.bench.mocap.tracker == TrackerKind::Natnet;
        let ctx = ui.ctx().clone();
        ui.add_enabled_ui(!busy && !self.sensing.is_running(), |ui| {
            ui.horizontal_wrapped(|ui| {
                let b = state.bench.clone();
                if natnet && ui.button("Check tracking").clicked() {
                    self.sensing.start(&ctx, "reading the motion capture", move || {
                        crate::bench_check::tracker(&b, 0.5)
                    });
                }
                let b = state.bench.clone();
                if state.bench.gripper.enabled && ui.button("Check gripper").clicked() {
                    self.sensing.start(&ctx, "asking the gripper", move || {
                        crate::bench_check::gripper(&b)
                    });
                }
                let b = state.bench.clone();
                if state.bench.encoder.enabled && ui.button("Check encoder").clicked() {
                    self.sensing.start(&ctx, "reading the finger encoder", move || {
                        crate::bench_check::encoder(&b, 0.2)
                    });
                }
            });
        });
        self.sensing.ui(ui, None);
        if natnet {
            self.calibration_ui(ui, state, busy);
        }
    }

    /// The Calibrate step: run, show the residual of every pair, accept within the bound.
    fn calibration_ui(&mut self, ui: &mut egui::Ui, state: &mut AppState, busy: bool) {
        ui.strong("Calibration: motion capture to robot base");
        let t = &state.bench.mocap.natnet.base_from_mocap;
        ui.label(format!(
            "in use: rotation (x, y, z, w) = ({:.4}, {:.4}, {:.4}, {:.4}), translation ({:.1}, {:.1}, {:.1}) mm",
            t.rotation_xyzw[0],
            t.rotation_xyzw[1],
            t.rotation_xyzw[2],
            t.rotation_xyzw[3],
            t.translation_m[0] * 1e3,
            t.translation_m[1] * 1e3,
            t.translation_m[2] * 1e3
        ));
        let running = self
            .calibration
            .as_ref()
            .is_some_and(crate::jobs::calibration::CalibrationRun::is_running);
        ui.horizontal(|ui| {
            let l = ui.label("Largest residual allowed (mm)");
            ui.add(
                egui::DragValue::new(&mut self.bound_mm)
                    .range(0.0..=50.0)
                    .speed(0.1),
            )
            .labelled_by(l.id);
        });
        if ui
            .add_enabled(
                !busy && !running,
                egui::Button::new("Calibrate (the arm carries the pipette to 9 poses)"),
            )
            .clicked()
        {
            let ctx = ui.ctx().clone();
            match crate::jobs::calibration::spawn(
                state.bench.clone(),
                std::sync::Arc::clone(&state.operator),
                move || ctx.request_repaint(),
            ) {
                Ok(r) => {
                    self.calibration = Some(r);
                    self.calibration_verdict = None;
                }
                Err(e) => self.calibration_verdict = Some((false, format!("{e:#}"))),
            }
        }
        if let Some(run) = &mut self.calibration {
            run.poll();
            match &run.result {
                None => {
                    ui.label(format!("calibrating: {}", run.stage));
                    if ui.button("Cancel the calibration").clicked() {
                        run.cancel();
                    }
                    ui.ctx()
                        .request_repaint_after(std::time::Duration::from_millis(100));
                }
                Some(Err(e)) => {
                    ui.colored_label(ui.visuals().error_fg_color, format!("calibration failed: {e}"));
                }
                Some(Ok(fit)) => {
                    egui::Grid::new("calibration-residuals")
                        .striped(true)
                        .show(ui, |ui| {
                            for (i, r) in fit.residuals_m.iter().enumerate() {
                                ui.label(format!("pair {}", i + 1));
                                ui.label(format!("{:.2} mm", r * 1e3));
                                ui.end_row();
                            }
                        });
                    ui.label(format!(
                        "rms {:.2} mm, largest {:.2} mm",
                        fit.rms_m * 1e3,
                        fit.max_residual_m * 1e3
                    ));
                    if self.calibration_verdict.is_none() {
                        self.calibration_verdict = Some(match fit.clone().accept(self.bound_mm * 1e-3) {
                            Ok(f) => {
                                state.bench.mocap.natnet.base_from_mocap = f.base_from_mocap;
                                (true, "accepted: this transform is now in use".to_owned())
                            }
                            Err(e) => (false, format!("refused: {e}")),
                        });
                    }
                }
            }
        }
        if let Some(verdict) = &self.calibration_verdict {
            status_ui(ui, verdict);
        }
        ui.horizontal(|ui| {
            let l = ui.label("Bench file");
            ui.text_edit_singleline(&mut self.save_path).labelled_by(l.id);
            if ui.button("Save the bench configuration").clicked() {
                let path = std::path::PathBuf::from(&self.save_path);
                let r = toml::to_string(&state.bench)
                    .map_err(anyhow::Error::from)
                    .and_then(|t| Ok(std::fs::write(&path, t)?))
                    .map(|()| {
                        format!(
                            "saved to {}: start with `fabco --bench {}`",
                            path.display(),
                            path.display()
                        )
                    });
                self.calibration_verdict = Some(as_status(r));
            }
        });
    }
}

fn as_status(r: anyhow::Result<String>) -> (bool, String) {
    match r {
        Ok(t) => (true, t),
        Err(e) => (false, format!("{e:#}")),
    }
}
