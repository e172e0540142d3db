//! The operator's window over every screen while an evaluation runs on a real arm: the next
//! trial waits for "Start trial" (or Enter); while a trial runs, any key stops the arm.

use crate::gui::state::AppState;

/// Show the prompt or the running trial, if any; take the operator's keys.
pub fn show(ctx: &egui::Context, state: &AppState) {
    let panel = &state.operator;
    let arm = state.bench.robot.describe();
    if let Some(p) = panel.prompt() {
        egui::Window::new("Operator: next trial")
            .collapsible(false)
            .resizable(false)
            .anchor(egui::Align2::CENTER_CENTER, [0.0, 0.0])
            .show(ctx, |ui| {
                ui.label(format!(
                    "{}: trial {} of {} on the {arm}.",
                    p.policy,
                    p.trial + 1,
                    p.total
                ));
                ui.label(format!(
                    "The arm first moves to ({:.0}, {:.0}, {:.0}) mm (workspace frame). Clear the workspace.",
                    p.start_mm[0], p.start_mm[1], p.start_mm[2]
                ));
                ui.label("Once it runs, any key stops the arm.");
                ui.horizontal(|ui| {
                    let enter = ui.input(|i| i.key_pressed(egui::Key::Enter));
                    if ui.button("Start trial (Enter)").clicked() || enter {
                        panel.answer(true);
                    }
                    if ui.button("End the evaluation").clicked() {
                        panel.answer(false);
                        if let Some(job) = &state.training {
                            job.cancel();
                        }
                    }
                });
            });
        // The job waits on the window: look again soon.
        ctx.request_repaint_after(std::time::Duration::from_millis(100));
    } else if let Some(p) = panel.running() {
        let key = ctx.input(|i| {
            i.events
                .iter()
                .any(|e| matches!(e, egui::Event::Key { pressed: true, .. }))
        });
        egui::Window::new("Operator: trial running")
            .collapsible(false)
            .resizable(false)
            .anchor(egui::Align2::RIGHT_TOP, [-10.0, 40.0])
            .show(ctx, |ui| {
                ui.label(format!(
                    "{}: trial {} of {} running on the {arm}.",
                    p.policy,
                    p.trial + 1,
                    p.total
                ));
                ui.strong("Press any key to stop the arm.");
                if ui.button("Stop the arm").clicked() || key {
                    panel.request_stop();
                }
            });
        ctx.request_repaint_after(std::time::Duration::from_millis(50));
    }
}
