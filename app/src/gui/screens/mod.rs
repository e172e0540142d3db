//! One screen per step of the bench workflow, each behind [`Screen`] (as egui_demo_lib puts
//! one demo per file behind a trait).

mod demonstrate;
mod evaluate;
mod feedback;
mod questionnaire;
mod results;
mod sessions;
mod setup;
mod training;

pub use demonstrate::DemonstrateScreen;
pub use evaluate::EvaluateScreen;
pub use feedback::FeedbackScreen;
pub use questionnaire::QuestionnaireScreen;
pub use results::ResultsScreen;
pub use sessions::SessionsScreen;
pub use setup::SetupScreen;
pub use training::TrainingScreen;

use super::state::AppState;

/// The screens the top bar switches between.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ScreenId {
    /// Bench, participant, condition, models.
    Setup,
    /// Demonstrate and review (the feedback view).
    Bench,
    /// Every session and its progress.
    Sessions,
    /// Robot data, dynamics models and their curves.
    Training,
    /// Roll the policies out; rollouts in 3-D.
    Evaluate,
    /// NASA-TLX questionnaires.
    Questionnaire,
    /// Results of the whole store.
    Results,
}

/// A screen of the app.
pub trait Screen {
    /// Its title in the top bar.
    fn title(&self) -> &'static str;
    /// Draw it into `ui`; may ask to move to another screen.
    fn ui(&mut self, ui: &mut egui::Ui, frame: &eframe::Frame, state: &mut AppState) -> Option<ScreenId>;
}
