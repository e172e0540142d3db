//! Every screen of the top bar, from `fabco::gui::screens::all()`, drawn on a fresh store and
//! compared with its golden `screen_<id>.png`: a new screen gets a golden (blessed with
//! `UPDATE_SNAPSHOTS=1`, then looked at) without a new test.

use crate::app_common;

use app_common::{FixedDir, snapshot};
use fabco::gui::AppState;
use fabco::gui::screens;
use fabco_hw::BenchConfig;

#[test]
fn every_screen_of_the_top_bar_renders_its_golden_on_a_fresh_store() {
    let dir = FixedDir::new("fabco-app-screens");
    let state = AppState::new(app_common::options(
        dir.path(),
        BenchConfig::default_sim(),
        vec![],
    ))
    .expect("app state");
    let mut h = app_common::harness(state, [1100.0, 720.0], true);
    h.run_steps(3);
    let all = screens::all();
    assert!(all.len() >= 7, "the top bar lists {} screens", all.len());
    let mut ids = Vec::new();
    for screen in &all {
        let id = screen.id();
        assert!(!ids.contains(&id), "two screens share the id `{}`", id.as_str());
        ids.push(id);
        h.state_mut().show_screen(id);
        h.run_steps(3);
        assert_eq!(
            h.state().screen(),
            id,
            "the app did not move to `{}`",
            id.as_str()
        );
        snapshot(&mut h, &format!("screen_{}", id.as_str()));
    }
}
