//! The NASA-TLX screen driven by egui_kittest from the keyboard alone: Tab to each item, the
//! arrows (and Home / End) to rate, Enter to pick a side of each pair and to submit. A submit
//! with an item unanswered is refused with a message naming it; the answers are in the store.

use crate::app_common;

use app_common::{FixedDir, snapshot};
use egui::Key;
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use fabco::domain::Condition;
use fabco::gui::screens::ScreenId;
use fabco::gui::{AppState, FabcoApp};
use fabco::store::{NewParticipant, QuestionnaireSettings, Store};
use fabco::tlx::Subscale;
use fabco_hw::BenchConfig;

fn app(dir: &std::path::Path) -> (Harness<'static, FabcoApp>, i64) {
    let store_path = dir.join("study.sqlite3");
    let pid = Store::open(&store_path)
        .expect("store")
        .create_participant(&NewParticipant {
            code: "P1".into(),
            ..NewParticipant::default()
        })
        .expect("participant")
        .id;
    let mut state =
        AppState::new(app_common::options(dir, BenchConfig::default_sim(), vec![])).expect("state");
    state.tlx_request = Some((pid, Condition::WithFeedback));
    let mut h = app_common::harness(state, [1000.0, 2400.0], false);
    h.state_mut().show_screen(ScreenId::QUESTIONNAIRE);
    h.run_steps(3);
    (h, pid)
}

/// Press Tab until the node labelled `label` (the first of that label) has the focus.
fn tab_to(h: &mut Harness<'static, FabcoApp>, label: &str) {
    for _ in 0..80 {
        if h.query_all_by_label(label).any(|n| n.is_focused()) {
            return;
        }
        h.key_press(Key::Tab);
        h.run_steps(2);
    }
    panic!("Tab never reached `{label}`");
}

fn press(h: &mut Harness<'static, FabcoApp>, key: Key) {
    h.key_press(key);
    h.run_steps(2);
}

#[test]
fn the_whole_questionnaire_is_filled_from_the_keyboard_and_lands_in_the_store() {
    let dir = tempfile::tempdir().expect("tmp");
    let (mut h, pid) = app(dir.path());
    tab_to(&mut h, "Open questionnaire");
    press(&mut h, Key::Enter);
    // The 15 pairs are listed once each (numbered 1 to 15, no more).
    for k in 1..=15 {
        assert_eq!(h.query_all_by_label(&format!("{k}.")).count(), 1, "pair {k}");
    }
    assert!(h.query_by_label("16.").is_none());
    // Ratings: the top end, the bottom end, then one step right of the middle for the rest;
    // Frustration is left for later.
    for (k, s) in Subscale::ALL.iter().take(5).enumerate() {
        tab_to(&mut h, &format!("{} rating", s.label()));
        match k {
            0 => press(&mut h, Key::End),
            1 => press(&mut h, Key::Home),
            _ => {
                press(&mut h, Key::ArrowRight);
                press(&mut h, Key::ArrowRight);
            }
        }
    }
    tab_to(&mut h, "Submit");
    press(&mut h, Key::Enter);
    assert!(
        h.query_by_label_contains("Frustration is not answered yet")
            .is_some(),
        "submit with an item unanswered names it"
    );
    tab_to(&mut h, "Frustration rating");
    press(&mut h, Key::ArrowLeft);
    // The 15 pairs: from the last rating, Tab reaches each pair's left side every second press.
    for k in 0..15 {
        press(&mut h, Key::Tab);
        press(&mut h, Key::Enter);
        if k < 14 {
            press(&mut h, Key::Tab);
        }
    }
    tab_to(&mut h, "Submit");
    press(&mut h, Key::Enter);
    assert!(h.query_by_label_contains("questionnaire saved").is_some());

    let store = Store::open(&dir.path().join("study.sqlite3")).expect("store");
    let q = store
        .latest_questionnaire(pid, Condition::WithFeedback)
        .expect("query")
        .expect("saved");
    assert!(q.finished_at_unix_s.is_some());
    let positions: Vec<u8> = q
        .ratings
        .complete()
        .expect("all six")
        .iter()
        .map(|r| r.position)
        .collect();
    // Standard scale: End = 20, Home = 0; from unanswered the first arrow sets the middle (10)
    // and the second steps to 11; Frustration got one arrow: the middle.
    assert_eq!(positions, vec![20, 0, 11, 11, 11, 10]);
    // Every pair answered with its left side.
    let chosen: Vec<Subscale> = q.choices.iter().map(|c| c.expect("answered")).collect();
    let left: Vec<Subscale> = q.pairs.iter().map(|p| p.left).collect();
    assert_eq!(chosen, left);
    let score = q.score().expect("score");
    assert!(score.weighted.is_some());
}

#[test]
fn the_form_shows_answered_and_unanswered_items() {
    let dir = FixedDir::new("fabco-app-questionnaire-form");
    let store_path = dir.path().join("study.sqlite3");
    let (pid, qid) = {
        let mut s = Store::open(&store_path).expect("store");
        let pid = s
            .create_participant(&NewParticipant {
                code: "P1".into(),
                ..NewParticipant::default()
            })
            .expect("participant")
            .id;
        let q = s
            .open_questionnaire(
                pid,
                Condition::WithoutFeedback,
                QuestionnaireSettings::default(),
                1,
            )
            .expect("questionnaire");
        s.answer_rating(q.id, Subscale::MentalDemand, 14).expect("rating");
        s.answer_rating(q.id, Subscale::PhysicalDemand, 3)
            .expect("rating");
        (pid, q.id)
    };
    let mut state = AppState::new(app_common::options(
        dir.path(),
        BenchConfig::default_sim(),
        vec![],
    ))
    .expect("state");
    state.tlx_request = Some((pid, Condition::WithoutFeedback));
    let mut h = app_common::harness(state, [900.0, 820.0], true);
    h.state_mut().show_screen(ScreenId::QUESTIONNAIRE);
    h.run_steps(3);
    h.get_by_label("Open questionnaire").click();
    h.run_steps(3);
    assert!(
        h.query_by_label_contains("next: Temporal demand").is_some(),
        "resumes at item 3 of {qid}"
    );
    snapshot(&mut h, "app_questionnaire");
}

#[test]
fn the_results_screen_shows_the_workload_table_and_exports_it() {
    let dir = FixedDir::new("fabco-app-results");
    let store_path = dir.path().join("study.sqlite3");
    {
        let mut s = Store::open(&store_path).expect("store");
        for (code, with, without) in [("P1", 4, 8), ("P2", 6, 9)] {
            let pid = s
                .create_participant(&NewParticipant {
                    code: code.into(),
                    ..NewParticipant::default()
                })
                .expect("participant")
                .id;
            for (c, pos) in [
                (Condition::WithFeedback, with),
                (Condition::WithoutFeedback, without),
            ] {
                let settings = QuestionnaireSettings {
                    pairs_offered: false,
                    ..QuestionnaireSettings::default()
                };
                let q = s.open_questionnaire(pid, c, settings, 1).expect("open");
                for sub in Subscale::ALL {
                    s.answer_rating(q.id, sub, pos).expect("rating");
                }
                s.finish_questionnaire(q.id).expect("finish");
            }
        }
    }
    let state = AppState::new(app_common::options(
        dir.path(),
        BenchConfig::default_sim(),
        vec![],
    ))
    .expect("state");
    let mut h = app_common::harness(state, [1150.0, 900.0], true);
    h.state_mut().show_screen(ScreenId::RESULTS);
    h.run_steps(3);
    snapshot(&mut h, "app_results");

    // With feedback 20 and 30 (mean 25), without 40 and 45 (mean 42.5), on the 0-100 scale.
    // Every subscale and raw TLX alike: 7 cells each (no weighted TLX without the pairs).
    assert_eq!(h.query_all_by_label_contains("25.00 ± 7.07 (n 2)").count(), 7);
    assert_eq!(h.query_all_by_label_contains("42.50 ± 3.54 (n 2)").count(), 7);
    let out = dir.path().join("export");
    h.state_mut().show_screen(ScreenId::RESULTS);
    app_common::retype_the_text_field(&mut h, &out.display().to_string());
    h.get_by_label("Export (Markdown, PNG, CSV)").click();
    h.run_steps(3);
    for f in ["workload.md", "workload.png", "tlx_answers.csv"] {
        assert!(out.join(f).exists(), "{f} exported");
    }
}
