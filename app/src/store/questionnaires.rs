//! NASA-TLX questionnaires: one per participant, condition and version. Every rating and every
//! pairwise choice is committed the moment it is given, so a questionnaire interrupted by a
//! closed or killed app resumes at its first unanswered item. A finished questionnaire is never
//! changed: [`Store::revise_questionnaire`] starts a new version with the earlier answers, and
//! the earlier version stays as it was.

use rusqlite::{OptionalExtension, params};

use super::{Store, StoreError, StoreResult, now_unix_s};
use crate::domain::Condition;
use crate::tlx::pairs::{Pair, pair_sequence, weights};
use crate::tlx::score::{TlxScore, score};
use crate::tlx::{Rating, Ratings, Subscale, TlxScale};

/// How a questionnaire is given (a study setting, stored with every questionnaire).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct QuestionnaireSettings {
    /// The rating scale.
    pub scale: TlxScale,
    /// Whether the 15 pairwise comparisons follow the ratings (weighted TLX).
    pub pairs_offered: bool,
}

impl Default for QuestionnaireSettings {
    /// The standard scale with the pairs offered (raw and weighted TLX both available).
    fn default() -> Self {
        Self {
            scale: TlxScale::Standard,
            pairs_offered: true,
        }
    }
}

/// A stored questionnaire with its answers so far.
#[derive(Debug, Clone, PartialEq)]
pub struct QuestionnaireRow {
    /// Row id.
    pub id: i64,
    /// Participant.
    pub participant_id: i64,
    /// Condition it asks about.
    pub condition: Condition,
    /// 1 for the first, higher for revisions.
    pub version: i64,
    /// How it is given.
    pub settings: QuestionnaireSettings,
    /// Seed of the pair order and sides.
    pub pair_seed: u64,
    /// The pairs in the order shown.
    pub pairs: Vec<Pair>,
    /// The ratings given so far.
    pub ratings: Ratings,
    /// The choice of each pair given so far.
    pub choices: Vec<Option<Subscale>>,
    /// Set once finished.
    pub finished_at_unix_s: Option<f64>,
}

/// The next thing to ask.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NextItem {
    /// A rating.
    Rating(Subscale),
    /// A pairwise comparison (0-based index into [`QuestionnaireRow::pairs`]).
    Pair(usize),
    /// Everything is answered; it can be finished.
    Done,
}

impl QuestionnaireRow {
    /// The first unanswered item: ratings in order, then the pairs in order.
    pub fn next_item(&self) -> NextItem {
        if let Some(s) = self.ratings.first_unanswered() {
            return NextItem::Rating(s);
        }
        if self.settings.pairs_offered
            && let Some(k) = self.choices.iter().position(Option::is_none)
        {
            return NextItem::Pair(k);
        }
        NextItem::Done
    }

    /// Raw and (when the pairs were given) weighted TLX; an error names the first missing item.
    pub fn score(&self) -> Result<TlxScore, crate::tlx::TlxError> {
        let ratings = self.ratings.complete()?;
        let w = if self.settings.pairs_offered {
            let chosen: Option<Vec<Subscale>> = self.choices.iter().copied().collect();
            let chosen =
                chosen.ok_or_else(|| crate::tlx::TlxError::Pairs("not every pair is answered yet".into()))?;
            Some(weights(&self.pairs, &chosen)?)
        } else {
            None
        };
        score(&ratings, w.as_ref())
    }
}

fn invalid(what: &str, reason: impl Into<String>) -> StoreError {
    StoreError::Invalid {
        what: what.into(),
        reason: reason.into(),
    }
}

const SETTINGS_KEY: &str = "questionnaire";

impl Store {
    /// The study's setting for new questionnaires (the default until one is saved).
    pub fn questionnaire_settings(&self) -> StoreResult<QuestionnaireSettings> {
        let json: Option<String> = self
            .conn
            .query_row(
                "SELECT value_json FROM study_settings WHERE key = ?1",
                params![SETTINGS_KEY],
                |r| r.get(0),
            )
            .optional()
            .map_err(|e| self.err(e))?;
        match json {
            None => Ok(QuestionnaireSettings::default()),
            Some(j) => serde_json::from_str(&j).map_err(|e| invalid("questionnaire settings", e.to_string())),
        }
    }

    /// Save the study's setting for new questionnaires (questionnaires already started keep
    /// the setting they were started with).
    pub fn set_questionnaire_settings(&mut self, settings: QuestionnaireSettings) -> StoreResult<()> {
        let json =
            serde_json::to_string(&settings).map_err(|e| invalid("questionnaire settings", e.to_string()))?;
        self.conn
            .execute(
                "INSERT INTO study_settings (key, value_json) VALUES (?1, ?2)
                 ON CONFLICT (key) DO UPDATE SET value_json = excluded.value_json",
                params![SETTINGS_KEY, json],
            )
            .map_err(|e| self.err(e))?;
        Ok(())
    }

    /// The newest version of the questionnaire of `participant_id` about `condition`, if any.
    pub fn latest_questionnaire(
        &self,
        participant_id: i64,
        condition: Condition,
    ) -> StoreResult<Option<QuestionnaireRow>> {
        let id: Option<i64> = self
            .conn
            .query_row(
                "SELECT id FROM questionnaires WHERE participant_id = ?1 AND condition = ?2
                 ORDER BY version DESC LIMIT 1",
                params![participant_id, condition.as_str()],
                |r| r.get(0),
            )
            .optional()
            .map_err(|e| self.err(e))?;
        id.map(|id| self.questionnaire(id)).transpose()
    }

    /// Open the questionnaire of `participant_id` about `condition`: the unfinished one if
    /// there is one (to resume), else a new first version with `settings` and `pair_seed`. A
    /// finished one is returned as it is; revising it is [`Store::revise_questionnaire`].
    pub fn open_questionnaire(
        &mut self,
        participant_id: i64,
        condition: Condition,
        settings: QuestionnaireSettings,
        pair_seed: u64,
    ) -> StoreResult<QuestionnaireRow> {
        if let Some(q) = self.latest_questionnaire(participant_id, condition)? {
            return Ok(q);
        }
        self.insert_questionnaire(participant_id, condition, 1, settings, pair_seed)
    }

    fn insert_questionnaire(
        &mut self,
        participant_id: i64,
        condition: Condition,
        version: i64,
        settings: QuestionnaireSettings,
        pair_seed: u64,
    ) -> StoreResult<QuestionnaireRow> {
        self.conn
            .execute(
                "INSERT INTO questionnaires (participant_id, condition, version, scale, pairs_offered,
                     pair_seed, started_at_unix_s) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7)",
                params![
                    participant_id,
                    condition.as_str(),
                    version,
                    settings.scale.name(),
                    settings.pairs_offered,
                    // SQLite integers are signed: the seed is stored by its bits.
                    pair_seed as i64,
                    now_unix_s()
                ],
            )
            .map_err(|e| self.err(e))?;
        let id = self.conn.last_insert_rowid();
        self.questionnaire(id)
    }

    /// Every questionnaire (every version), in creation order.
    pub fn questionnaires(&self) -> StoreResult<Vec<QuestionnaireRow>> {
        let mut stmt = self
            .conn
            .prepare("SELECT id FROM questionnaires ORDER BY id")
            .map_err(|e| self.err(e))?;
        let ids = stmt
            .query_map([], |r| r.get::<_, i64>(0))
            .map_err(|e| self.err(e))?
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| self.err(e))?;
        ids.into_iter().map(|id| self.questionnaire(id)).collect()
    }

    /// One questionnaire with its answers.
    pub fn questionnaire(&self, id: i64) -> StoreResult<QuestionnaireRow> {
        let head = self
            .conn
            .query_row(
                "SELECT participant_id, condition, version, scale, pairs_offered, pair_seed,
                        finished_at_unix_s FROM questionnaires WHERE id = ?1",
                params![id],
                |r| {
                    Ok((
                        r.get::<_, i64>("participant_id")?,
                        r.get::<_, String>("condition")?,
                        r.get::<_, i64>("version")?,
                        r.get::<_, String>("scale")?,
                        r.get::<_, bool>("pairs_offered")?,
                        r.get::<_, i64>("pair_seed")?,
                        r.get::<_, Option<f64>>(6)?,
                    ))
                },
            )
            .optional()
            .map_err(|e| self.err(e))?
            .ok_or_else(|| invalid("questionnaire", format!("no questionnaire {id}")))?;
        let (participant_id, condition, version, scale, pairs_offered, seed, finished) = head;
        let condition = Condition::parse(&condition)
            .ok_or_else(|| invalid("questionnaire condition", condition.clone()))?;
        let scale =
            TlxScale::from_name(&scale).ok_or_else(|| invalid("questionnaire scale", scale.clone()))?;
        let pair_seed = seed as u64;
        let pairs = pair_sequence(pair_seed);
        let mut ratings = Ratings::default();
        let mut stmt = self
            .conn
            .prepare("SELECT subscale, position FROM tlx_ratings WHERE questionnaire_id = ?1")
            .map_err(|e| self.err(e))?;
        let rows = stmt
            .query_map(params![id], |r| Ok((r.get::<_, String>(0)?, r.get::<_, i64>(1)?)))
            .map_err(|e| self.err(e))?;
        for row in rows {
            let (key, position) = row.map_err(|e| self.err(e))?;
            let s = Subscale::from_key(&key).ok_or_else(|| invalid("stored subscale", key.clone()))?;
            let position =
                u8::try_from(position).map_err(|_| invalid("stored rating", position.to_string()))?;
            let rating = Rating::new(scale, position).map_err(|e| invalid("stored rating", e.to_string()))?;
            ratings.set(s, rating);
        }
        let mut choices = vec![None; pairs.len()];
        let mut stmt = self
            .conn
            .prepare("SELECT pair_index, chosen FROM tlx_pair_choices WHERE questionnaire_id = ?1")
            .map_err(|e| self.err(e))?;
        let rows = stmt
            .query_map(params![id], |r| Ok((r.get::<_, i64>(0)?, r.get::<_, String>(1)?)))
            .map_err(|e| self.err(e))?;
        for row in rows {
            let (k, key) = row.map_err(|e| self.err(e))?;
            let s = Subscale::from_key(&key).ok_or_else(|| invalid("stored choice", key.clone()))?;
            if let Some(slot) = usize::try_from(k).ok().and_then(|k| choices.get_mut(k)) {
                *slot = Some(s);
            }
        }
        Ok(QuestionnaireRow {
            id,
            participant_id,
            condition,
            version,
            settings: QuestionnaireSettings { scale, pairs_offered },
            pair_seed,
            pairs,
            ratings,
            choices,
            finished_at_unix_s: finished,
        })
    }

    fn unfinished(&self, id: i64) -> StoreResult<QuestionnaireRow> {
        let q = self.questionnaire(id)?;
        if q.finished_at_unix_s.is_some() {
            return Err(invalid(
                "answer",
                format!(
                    "questionnaire {id} (version {}) is finished; revise it to change an answer",
                    q.version
                ),
            ));
        }
        Ok(q)
    }

    /// Commit one rating (replacing an earlier answer to the same item of this unfinished
    /// questionnaire). The position is checked against the questionnaire's scale.
    pub fn answer_rating(
        &mut self,
        id: i64,
        subscale: Subscale,
        position: u8,
    ) -> StoreResult<QuestionnaireRow> {
        let q = self.unfinished(id)?;
        let rating =
            Rating::new(q.settings.scale, position).map_err(|e| invalid(subscale.label(), e.to_string()))?;
        self.conn
            .execute(
                "INSERT INTO tlx_ratings (questionnaire_id, subscale, position, value, answered_at_unix_s)
                 VALUES (?1, ?2, ?3, ?4, ?5)
                 ON CONFLICT (questionnaire_id, subscale) DO UPDATE SET
                     position = excluded.position, value = excluded.value,
                     answered_at_unix_s = excluded.answered_at_unix_s",
                params![id, subscale.key(), position, rating.value(), now_unix_s()],
            )
            .map_err(|e| self.err(e))?;
        self.questionnaire(id)
    }

    /// Commit the choice of pair `index` (0-based, in the order shown).
    pub fn answer_pair(&mut self, id: i64, index: usize, chosen: Subscale) -> StoreResult<QuestionnaireRow> {
        let q = self.unfinished(id)?;
        if !q.settings.pairs_offered {
            return Err(invalid("pairwise choice", "this questionnaire gives no pairs"));
        }
        let pair = *q
            .pairs
            .get(index)
            .ok_or_else(|| invalid("pairwise choice", format!("pair {index} of 15")))?;
        if chosen != pair.left && chosen != pair.right {
            return Err(invalid(
                "pairwise choice",
                format!(
                    "{} is not one of {} / {}",
                    chosen.label(),
                    pair.left.label(),
                    pair.right.label()
                ),
            ));
        }
        self.conn
            .execute(
                "INSERT INTO tlx_pair_choices (questionnaire_id, pair_index, left_subscale, right_subscale,
                     chosen, answered_at_unix_s) VALUES (?1, ?2, ?3, ?4, ?5, ?6)
                 ON CONFLICT (questionnaire_id, pair_index) DO UPDATE SET
                     chosen = excluded.chosen, answered_at_unix_s = excluded.answered_at_unix_s",
                params![
                    id,
                    index as i64,
                    pair.left.key(),
                    pair.right.key(),
                    chosen.key(),
                    now_unix_s()
                ],
            )
            .map_err(|e| self.err(e))?;
        self.questionnaire(id)
    }

    /// Finish a questionnaire: refused, naming the first unanswered item, unless every rating
    /// (and every pair, when offered) is given.
    pub fn finish_questionnaire(&mut self, id: i64) -> StoreResult<QuestionnaireRow> {
        let q = self.unfinished(id)?;
        match q.next_item() {
            NextItem::Done => {}
            NextItem::Rating(s) => {
                return Err(invalid(
                    "questionnaire",
                    format!("{} is not answered yet", s.label()),
                ));
            }
            NextItem::Pair(k) => {
                return Err(invalid(
                    "questionnaire",
                    format!("pairwise comparison {} of 15 is not answered yet", k + 1),
                ));
            }
        }
        self.conn
            .execute(
                "UPDATE questionnaires SET finished_at_unix_s = ?2 WHERE id = ?1",
                params![id, now_unix_s()],
            )
            .map_err(|e| self.err(e))?;
        self.questionnaire(id)
    }

    /// Start a new version of a finished questionnaire with its answers copied, to be edited
    /// and finished again; the finished version stays unchanged. One transaction.
    pub fn revise_questionnaire(&mut self, id: i64) -> StoreResult<QuestionnaireRow> {
        let q = self.questionnaire(id)?;
        if q.finished_at_unix_s.is_none() {
            return Err(invalid(
                "revision",
                format!("questionnaire {id} is not finished yet"),
            ));
        }
        if let Some(latest) = self.latest_questionnaire(q.participant_id, q.condition)?
            && latest.version != q.version
        {
            return Err(invalid(
                "revision",
                format!("version {} is not the newest ({})", q.version, latest.version),
            ));
        }
        let path = self.path.display().to_string();
        let tx = self
            .conn
            .transaction_with_behavior(rusqlite::TransactionBehavior::Immediate)
            .map_err(|e| super::classify(&path, e))?;
        let now = now_unix_s();
        tx.execute(
            "INSERT INTO questionnaires (participant_id, condition, version, scale, pairs_offered, pair_seed,
                 started_at_unix_s)
             SELECT participant_id, condition, version + 1, scale, pairs_offered, pair_seed, ?2
             FROM questionnaires WHERE id = ?1",
            params![id, now],
        )
        .map_err(|e| super::classify(&path, e))?;
        let new_id = tx.last_insert_rowid();
        tx.execute(
            "INSERT INTO tlx_ratings SELECT ?2, subscale, position, value, answered_at_unix_s
             FROM tlx_ratings WHERE questionnaire_id = ?1",
            params![id, new_id],
        )
        .map_err(|e| super::classify(&path, e))?;
        tx.execute(
            "INSERT INTO tlx_pair_choices SELECT ?2, pair_index, left_subscale, right_subscale, chosen,
                 answered_at_unix_s FROM tlx_pair_choices WHERE questionnaire_id = ?1",
            params![id, new_id],
        )
        .map_err(|e| super::classify(&path, e))?;
        tx.commit().map_err(|e| super::classify(&path, e))?;
        self.questionnaire(new_id)
    }
}
