//! NASA-TLX questionnaires in the study store: answers committed as given, resumed after the
//! store is closed, finished ones never overwritten, revisions kept as versions.

use fabco::domain::Condition;
use fabco::store::{NewParticipant, NextItem, QuestionnaireSettings, Store};
use fabco::tlx::{Subscale, TlxScale};

fn store_with_participant() -> (tempfile::TempDir, std::path::PathBuf, Store, i64) {
    let dir = tempfile::tempdir().expect("tmp");
    let path = dir.path().join("s.sqlite3");
    let mut s = Store::open(&path).expect("open");
    let p = s
        .create_participant(&NewParticipant {
            code: "P1".into(),
            ..NewParticipant::default()
        })
        .expect("participant");
    (dir, path, s, p.id)
}

#[test]
fn an_interrupted_questionnaire_resumes_at_its_first_unanswered_item() {
    let (_dir, path, mut s, pid) = store_with_participant();
    let q = s
        .open_questionnaire(pid, Condition::WithFeedback, QuestionnaireSettings::default(), 42)
        .expect("open");
    assert_eq!(q.next_item(), NextItem::Rating(Subscale::MentalDemand));
    s.answer_rating(q.id, Subscale::MentalDemand, 20)
        .expect("mental: the top of the scale");
    s.answer_rating(q.id, Subscale::PhysicalDemand, 0)
        .expect("physical: the bottom");
    drop(s); // the app closes
    let mut s = Store::open(&path).expect("reopen");
    let q = s
        .open_questionnaire(pid, Condition::WithFeedback, QuestionnaireSettings::default(), 7)
        .expect("resume");
    assert_eq!(q.pair_seed, 42, "the stored seed, not the new one");
    assert_eq!(q.next_item(), NextItem::Rating(Subscale::TemporalDemand));
    for sub in &Subscale::ALL[2..] {
        s.answer_rating(q.id, *sub, 10).expect("rating");
    }
    let q = s.questionnaire(q.id).expect("reload");
    assert_eq!(q.next_item(), NextItem::Pair(0));
    for (k, pair) in q.pairs.clone().iter().enumerate().take(9) {
        s.answer_pair(q.id, k, pair.left).expect("pair");
    }
    drop(s);
    let s = Store::open(&path).expect("reopen");
    let q = s
        .latest_questionnaire(pid, Condition::WithFeedback)
        .expect("query")
        .expect("there");
    assert_eq!(q.next_item(), NextItem::Pair(9));
}

#[test]
fn finishing_needs_every_item_and_a_finished_questionnaire_is_only_revised_as_a_new_version() {
    let (_dir, _path, mut s, pid) = store_with_participant();
    let settings = QuestionnaireSettings {
        scale: TlxScale::Paper,
        pairs_offered: true,
    };
    let q = s
        .open_questionnaire(pid, Condition::WithoutFeedback, settings, 3)
        .expect("open");
    // The paper's scale ends at position 19 (9.5); 20 is refused with the scale named.
    let err = s
        .answer_rating(q.id, Subscale::Effort, 20)
        .unwrap_err()
        .to_string();
    assert!(err.contains("paper_0_9_5"), "{err}");
    for (k, sub) in Subscale::ALL.iter().enumerate() {
        if *sub != Subscale::Frustration {
            s.answer_rating(q.id, *sub, 19 - k as u8).expect("rating");
        }
    }
    let err = s.finish_questionnaire(q.id).unwrap_err().to_string();
    assert!(err.contains("Frustration is not answered"), "{err}");
    s.answer_rating(q.id, Subscale::Frustration, 0).expect("rating");
    let err = s.finish_questionnaire(q.id).unwrap_err().to_string();
    assert!(err.contains("pairwise comparison 1 of 15"), "{err}");
    let q = s.questionnaire(q.id).expect("reload");
    // A choice that is not one of the pair's two is refused.
    let outsider = Subscale::ALL
        .into_iter()
        .find(|x| *x != q.pairs[0].left && *x != q.pairs[0].right)
        .expect("third");
    assert!(s.answer_pair(q.id, 0, outsider).is_err());
    for (k, pair) in q.pairs.iter().enumerate() {
        // Always the subscale earlier in questionnaire order: weights 5, 4, 3, 2, 1, 0.
        s.answer_pair(q.id, k, pair.left.min(pair.right)).expect("pair");
    }
    let done = s.finish_questionnaire(q.id).expect("finish");
    let score = done.score().expect("score");
    // Ratings 9.5, 9.0, 8.5, 8.0, 7.5, 0: raw 42.5 / 6; weighted (47.5 + 36 + 25.5 + 16 + 7.5) / 15.
    assert!((score.raw - 42.5 / 6.0).abs() < 1e-12, "{score:?}");
    assert!(
        (score.weighted.expect("weighted") - 132.5 / 15.0).abs() < 1e-12,
        "{score:?}"
    );
    // Finished: answers are refused, not overwritten.
    let err = s
        .answer_rating(q.id, Subscale::Effort, 3)
        .unwrap_err()
        .to_string();
    assert!(err.contains("finished") && err.contains("revise"), "{err}");
    // A revision is a new version with the answers copied; the first stays as it was.
    let v2 = s.revise_questionnaire(q.id).expect("revise");
    assert_eq!(v2.version, 2);
    assert_eq!(v2.next_item(), NextItem::Done);
    s.answer_rating(v2.id, Subscale::Effort, 3)
        .expect("edit the new version");
    let v1 = s.questionnaire(q.id).expect("v1");
    assert_eq!(v1.ratings, done.ratings, "the finished version is unchanged");
    assert!(
        s.revise_questionnaire(q.id).is_err(),
        "only the newest version is revised"
    );
    let latest = s
        .latest_questionnaire(pid, Condition::WithoutFeedback)
        .expect("query")
        .expect("there");
    assert_eq!(latest.id, v2.id);
}

#[test]
fn the_workload_table_pairs_participants_and_uses_the_newest_finished_version() {
    use fabco::tlx::analysis::{SdKind, answer_rows, workload_markdown, workload_table, workload_table_with};
    let (_dir, _path, mut s, p1) = store_with_participant();
    let mut ids = vec![p1];
    for code in ["P2", "P3"] {
        let p = s
            .create_participant(&NewParticipant {
                code: code.into(),
                ..NewParticipant::default()
            })
            .expect("participant");
        ids.push(p.id);
    }
    let raw_only = QuestionnaireSettings {
        scale: TlxScale::Standard,
        pairs_offered: false,
    };
    let fill = |s: &mut Store, pid: i64, c: Condition, position: u8, finish: bool| {
        let q = s.open_questionnaire(pid, c, raw_only, 1).expect("open");
        for sub in Subscale::ALL {
            s.answer_rating(q.id, sub, position).expect("rating");
        }
        if finish {
            s.finish_questionnaire(q.id).expect("finish")
        } else {
            q
        }
    };
    // With feedback 20, 25, 30; without 40, 50, 55 (standard scale, all six subscales alike).
    for (pid, (w, wo)) in ids.iter().zip([(4, 8), (5, 10), (6, 11)]) {
        fill(&mut s, *pid, Condition::WithFeedback, w, true);
        fill(&mut s, *pid, Condition::WithoutFeedback, wo, true);
    }
    // P1 revises "without feedback" to 45: the newest finished version counts.
    let v1 = s
        .latest_questionnaire(p1, Condition::WithoutFeedback)
        .expect("q")
        .expect("there");
    let v2 = s.revise_questionnaire(v1.id).expect("revise");
    s.answer_rating(v2.id, Subscale::MentalDemand, 9).expect("edit");
    s.finish_questionnaire(v2.id).expect("finish v2");
    let all = s.questionnaires().expect("all");
    let table = workload_table(&all, TlxScale::Standard);
    assert_eq!(table.len(), 8);
    let mental = &table[0];
    assert_eq!((mental.n_with, mental.n_without), (3, 3));
    assert!((mental.with_feedback.0 - 25.0).abs() < 1e-9, "{mental:?}");
    assert!((mental.without_feedback.0 - 50.0).abs() < 1e-9, "{mental:?}");
    let expected = fabco_learning::stats::paired_t_test(&[20.0, 25.0, 30.0], &[45.0, 50.0, 55.0]);
    assert!(expected.is_none(), "constant differences give no t");
    let physical = &table[1];
    let expected = fabco_learning::stats::paired_t_test(&[20.0, 25.0, 30.0], &[40.0, 50.0, 55.0]).expect("t");
    let got = physical.paired_t.expect("t");
    assert!(
        (got.t - expected.t).abs() < 1e-9 && (got.p_two_sided - expected.p_two_sided).abs() < 1e-12,
        "{got:?}"
    );
    assert!(physical.wilcoxon.expect("wilcoxon").exact);
    assert!(table[7].n_with == 0, "no weighted TLX without the pairs");
    // On the paper's scale the same table is scaled ends to ends.
    let paper = workload_table(&all, TlxScale::Paper);
    assert!((paper[0].with_feedback.0 - 25.0 * 9.5 / 100.0).abs() < 1e-9);
    let md = workload_markdown(&table, TlxScale::Standard);
    assert!(
        md.contains("| Mental demand | 25.00 ± 5.00 (n 3) | 50.00 ± 5.00 (n 3) |"),
        "{md}"
    );
    // The population SD (divided by n, as the paper's table is reproduced): 5 · sqrt(2/3).
    let population = workload_table_with(&all, TlxScale::Standard, SdKind::Population);
    assert!((population[0].with_feedback.1 - 5.0 * (2.0f64 / 3.0).sqrt()).abs() < 1e-9);
    assert!((population[0].with_feedback.0 - table[0].with_feedback.0).abs() < 1e-12);
    // One CSV row per answer: 7 questionnaires x 6 ratings.
    assert_eq!(answer_rows(&all).len(), 7 * 6);
}

#[test]
fn the_study_setting_for_new_questionnaires_is_kept_in_the_store() {
    let (_dir, path, mut s, _pid) = store_with_participant();
    assert_eq!(
        s.questionnaire_settings().expect("read"),
        QuestionnaireSettings::default()
    );
    let paper = QuestionnaireSettings {
        scale: TlxScale::Paper,
        pairs_offered: false,
    };
    s.set_questionnaire_settings(paper).expect("save");
    drop(s);
    let s = Store::open(&path).expect("reopen");
    assert_eq!(s.questionnaire_settings().expect("read"), paper);
}

#[test]
fn answers_on_the_paper_scale_give_the_same_table_as_after_conversion_to_the_standard_scale() {
    use fabco::tlx::analysis::workload_table;
    let (_dir, _path, mut s, p1) = store_with_participant();
    let mut ids = vec![p1];
    for code in ["P2", "P3", "P4"] {
        ids.push(
            s.create_participant(&NewParticipant {
                code: code.into(),
                ..NewParticipant::default()
            })
            .expect("participant")
            .id,
        );
    }
    let settings = QuestionnaireSettings {
        scale: TlxScale::Paper,
        pairs_offered: true,
    };
    for (k, pid) in ids.iter().enumerate() {
        for (c, base) in [(Condition::WithFeedback, 3u8), (Condition::WithoutFeedback, 9u8)] {
            let q = s.open_questionnaire(*pid, c, settings, k as u64).expect("open");
            for (j, sub) in Subscale::ALL.iter().enumerate() {
                // Different patterns per condition, so that the paired differences vary.
                let spread = if base == 3 {
                    (k * 2 + j) % 7
                } else {
                    (k * 5 + j * 3) % 4
                };
                let position = (base + spread as u8).min(19);
                s.answer_rating(q.id, *sub, position).expect("rating");
            }
            let q = s.questionnaire(q.id).expect("reload");
            for (j, pair) in q.pairs.iter().enumerate() {
                let side = if (j + k) % 3 == 0 { pair.left } else { pair.right };
                s.answer_pair(q.id, j, side).expect("pair");
            }
            s.finish_questionnaire(q.id).expect("finish");
        }
    }
    let all = s.questionnaires().expect("all");
    let paper = workload_table(&all, TlxScale::Paper);
    let standard = workload_table(&all, TlxScale::Standard);
    let factor = 100.0 / 9.5;
    for (p, st) in paper.iter().zip(&standard) {
        assert_eq!(p.measure, st.measure);
        assert_eq!((p.n_with, p.n_without), (4, 4));
        for (a, b) in [
            (p.with_feedback, st.with_feedback),
            (p.without_feedback, st.without_feedback),
        ] {
            assert!(
                (a.0 * factor - b.0).abs() < 1e-9 && (a.1 * factor - b.1).abs() < 1e-9,
                "{p:?} {st:?}"
            );
        }
        // Tests are scale-free: the same t, p and W+.
        let (tp, ts) = (p.paired_t.expect("t"), st.paired_t.expect("t"));
        assert!((tp.t - ts.t).abs() < 1e-9 && (tp.p_two_sided - ts.p_two_sided).abs() < 1e-9);
        let (wp, ws) = (p.wilcoxon.expect("w"), st.wilcoxon.expect("w"));
        assert!((wp.w_plus - ws.w_plus).abs() < 1e-9 && (wp.p_two_sided - ws.p_two_sided).abs() < 1e-12);
    }
}
