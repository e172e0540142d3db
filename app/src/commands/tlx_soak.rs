//! `fabco tlx-soak` (hidden): resume the participant's questionnaire about a condition (with
//! feedback unless told) and answer it item by item (ratings, then pairs), printing `ACK <item>` after each
//! commit and pausing between them. The durability test kills it with SIGKILL part-way and
//! checks that a reopened store resumes at the item after the last acknowledged one.

use std::io::Write as _;
use std::path::Path;

use anyhow::Result;

use crate::cli::TlxSoakArgs;
use crate::domain::Condition;
use crate::store::{NewParticipant, NextItem, QuestionnaireSettings, Store};

/// Run it.
pub fn run(a: &TlxSoakArgs, store_path: &Path) -> Result<()> {
    let mut store = Store::open(store_path)?;
    let participant = match store.participant_by_code(&a.participant)? {
        Some(p) => p,
        None => store.create_participant(&NewParticipant {
            code: a.participant.clone(),
            ..NewParticipant::default()
        })?,
    };
    let condition = if a.without_feedback {
        Condition::WithoutFeedback
    } else {
        Condition::WithFeedback
    };
    let settings = QuestionnaireSettings::default();
    let q = store.open_questionnaire(participant.id, condition, settings, 5)?;
    let last = settings.scale.positions() - 1;
    let mut out = std::io::stdout().lock();
    loop {
        let q = store.questionnaire(q.id)?;
        match q.next_item() {
            NextItem::Rating(s) => {
                let position = a.position.saturating_add(s.index() as u8).min(last);
                store.answer_rating(q.id, s, position)?;
                writeln!(out, "ACK rating {}", s.key())?;
            }
            NextItem::Pair(k) => {
                store.answer_pair(q.id, k, q.pairs[k].right)?;
                writeln!(out, "ACK pair {k}")?;
            }
            NextItem::Done => {
                store.finish_questionnaire(q.id)?;
                writeln!(out, "DONE")?;
                return Ok(());
            }
        }
        out.flush()?;
        std::thread::sleep(std::time::Duration::from_millis(a.pause_ms));
    }
}
