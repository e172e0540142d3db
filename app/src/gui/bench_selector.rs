//! The bench selector of the Setup screen: the built-in simulator or a UR5e (or its twin) over
//! RTDE with its host and ports, a connection check that reports the controller's state, and
//! the operator's dashboard commands (power, brakes, stopping the program, clearing a
//! protective stop: re-arming).
//!
//! The choice is `AppState::bench.robot`, which the Training screen's robot data and the
//! Evaluate screen's rollouts use. Motion capture stays simulated until its driver lands.

use fabco_hw::RobotKind;
use fabco_hw::ur::{Dashboard, UrArm};

use crate::gui::state::AppState;

/// What the last check or command said.
#[derive(Debug, Default)]
pub struct BenchSelector {
    status: Option<(bool, String)>,
}

fn dashboard(state: &AppState) -> anyhow::Result<Dashboard> {
    let u = &state.bench.robot.ur5e;
    Ok(Dashboard::connect(
        u.address(u.dashboard_port),
        std::time::Duration::from_secs_f64(u.timeout_secs),
    )?)
}

/// Connect, send the control program, read the state, disconnect: what a job will meet.
fn check(state: &AppState) -> anyhow::Result<String> {
    let arm = UrArm::connect(&state.bench)?;
    let v = arm
        .controller_version()
        .map_or_else(|| "?".into(), |v| format!("{}.{}.{}", v.major, v.minor, v.bugfix));
    let s = arm
        .robot_state()
        .ok_or_else(|| anyhow::anyhow!("no data from the controller"))?;
    Ok(format!(
        "connected: controller {v}, robot mode {}, safety mode {}, control program running; TCP at ({:.0}, {:.0}, {:.0}) mm in the base frame",
        s.robot_mode,
        s.safety_mode,
        s.tcp_in_base[0] * 1000.0,
        s.tcp_in_base[1] * 1000.0,
        s.tcp_in_base[2] * 1000.0
    ))
}

/// Clear what stops the arm (a protective stop, the pop-up), then check again.
fn rearm(state: &AppState) -> anyhow::Result<String> {
    let mut d = dashboard(state)?;
    let mode = d.safety_status()?;
    if mode == fabco_hw::ur::SafetyMode::ProtectiveStop {
        d.unlock_protective_stop()?;
    } else if !mode.allows_motion() {
        anyhow::bail!("safety mode {mode}: release the stop at the robot first");
    }
    d.close_safety_popup()?;
    check(state)
}

impl BenchSelector {
    /// The selector; disabled while a job runs on the arm.
    pub fn ui(&mut self, ui: &mut egui::Ui, state: &mut AppState) {
        ui.heading("Bench");
        let busy = state
            .training
            .as_ref()
            .is_some_and(crate::training::TrainingJob::is_running);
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
            self.status = None;
        }
        if state.bench.robot.kind == RobotKind::Simulated {
            ui.label("Motion capture: simulated (the OptiTrack driver is not connected yet).");
            return;
        }
        if let Err(e) = state.bench.robot.ur5e.validate() {
            ui.colored_label(ui.visuals().error_fg_color, e.to_string());
            return;
        }
        ui.add_enabled_ui(!busy, |ui| {
            ui.horizontal_wrapped(|ui| {
                if ui.button("Check connection").clicked() {
                    self.status = Some(as_status(check(state)));
                }
                if ui.button("Power on").clicked() {
                    self.status =
                        Some(as_status(dashboard(state).and_then(|mut d| {
                            Ok(d.power_on().map(|()| "powering on".to_owned())?)
                        })));
                }
                if ui.button("Release brakes").clicked() {
                    self.status = Some(as_status(dashboard(state).and_then(|mut d| {
                        Ok(d.brake_release().map(|()| "releasing the brakes".to_owned())?)
                    })));
                }
                if ui.button("Stop program").clicked() {
                    self.status =
                        Some(as_status(dashboard(state).and_then(|mut d| {
                            Ok(d.stop().map(|()| "program stopped".to_owned())?)
                        })));
                }
                if ui
                    .button("Re-arm")
                    .on_hover_text(
                        "Unlock a protective stop, close the safety pop-up and check the connection",
                    )
                    .clicked()
                {
                    self.status = Some(as_status(rearm(state)));
                }
            });
        });
        match &self.status {
            Some((true, text)) => {
                ui.label(text);
            }
            Some((false, text)) => {
                ui.colored_label(ui.visuals().error_fg_color, text);
            }
            None => {
                ui.label("Not checked yet.");
            }
        }
        ui.label("Robot data (Training) and rollouts (Evaluate, one trial at a time after your go) run on this arm; motion capture stays simulated.");
    }
}

fn as_status(r: anyhow::Result<String>) -> (bool, String) {
    match r {
        Ok(t) => (true, t),
        Err(e) => (false, format!("{e:#}")),
    }
}
