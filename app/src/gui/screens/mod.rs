//! One screen per step of the bench workflow, each behind [`Screen`] (as egui_demo_lib puts
//! one demo per file behind a trait).

// The bench screen's two faces (recording, then the feedback view).
mod demonstrate;
mod feedback;

// The screens of the top bar, one file each.
mod bench;
mod evaluate;
mod questionnaire;
mod results;
mod sessions;
mod setup;
mod training;

use super::state::AppState;

/// A screen's id: what navigation and the top bar name it by. Each screen's file declares its
/// own (`impl ScreenId { pub const … }`), so adding a screen touches no list of ids.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct ScreenId(&'static str);

impl ScreenId {
    /// The id as text.
    pub fn as_str(self) -> &'static str {
        self.0
    }
}

/// A screen of the app.
pub trait Screen {
    /// Its id.
    fn id(&self) -> ScreenId;
    /// Its title in the top bar.
    fn title(&self) -> &'static str;
    /// True for a screen that lays out its own panels (the bench, the evaluation's 3-D view);
    /// the others are forms on a central panel.
    fn own_panels(&self) -> bool {
        false
    }
    /// Called every frame, whichever screen is shown, after it is drawn: take what other
    /// screens asked of this one (the questionnaire a session's end opens).
    fn poll(&mut self, _state: &mut AppState) {}
    /// Draw it into `ui`; may ask to move to another screen.
    fn ui(&mut self, ui: &mut egui::Ui, frame: &eframe::Frame, state: &mut AppState) -> Option<ScreenId>;
}

/// Every screen in the order of the top bar: a new screen is its file and one line here.
pub fn all() -> Vec<Box<dyn Screen>> {
    vec![
        Box::new(setup::SetupScreen::default()),
        Box::new(bench::BenchScreen::default()),
        Box::new(sessions::SessionsScreen::default()),
        Box::new(training::TrainingScreen::default()),
        Box::new(evaluate::EvaluateScreen::default()),
        Box::new(questionnaire::QuestionnaireScreen::default()),
        Box::new(results::ResultsScreen::default()),
    ]
}
