//! The bench screen: recording a take ([`DemonstrateScreen`]), then its review with the
//! feedback view ([`FeedbackScreen`]) until the demonstrator accepts or redoes it.

use super::demonstrate::DemonstrateScreen;
use super::feedback::FeedbackScreen;
use super::{Screen, ScreenId};
use crate::bench_session::Phase;
use crate::gui::state::AppState;

impl ScreenId {
    /// Demonstrate and review (the feedback view).
    pub const BENCH: Self = Self("bench");
}

/// Recording, then review.
#[derive(Default)]
pub struct BenchScreen {
    demonstrate: DemonstrateScreen,
    feedback: FeedbackScreen,
}

impl Screen for BenchScreen {
    fn id(&self) -> ScreenId {
        ScreenId::BENCH
    }

    fn title(&self) -> &'static str {
        "Bench"
    }

    fn own_panels(&self) -> bool {
        true
    }

    fn ui(&mut self, ui: &mut egui::Ui, frame: &eframe::Frame, state: &mut AppState) -> Option<ScreenId> {
        let in_review = state
            .session
            .as_ref()
            .is_some_and(|s| matches!(s.phase, Phase::Review(_)));
        if in_review {
            let next = self.feedback.ui(ui, frame, state);
            if state.frame_stats {
                self.feedback.report_latency(state);
            }
            next
        } else {
            self.demonstrate.ui(ui, frame, state)
        }
    }
}
