//! NASA-TLX, UI-free: the six subscales with their questions and anchors, the two rating
//! scales, the 15 pairwise comparisons and the raw and weighted scores. The form (issue 10),
//! the store tables and the analysis build on these types.
//!
//! Scales. Both are grids of positions from 0; a rating is stored as its scale and position,
//! exactly as given.
//! * [`TlxScale::Standard`]: 0-100 in steps of 5 (21 positions), the usual paper-and-pencil form.
//! * [`TlxScale::Paper`]: 0-9.5 in steps of 0.5 (20 positions), the FABCO paper's Table II.
//!
//! Conversion keeps the ends: a value is a fraction of its scale's maximum, so paper 9.5 is
//! standard 100 and paper `v` is standard `v / 9.5 * 100` (not always on the 5-point grid, so
//! analysis works in the fraction or in the study's own scale, never by rounding).

pub mod analysis;
pub mod chart;
pub mod export;
pub mod pairs;
pub mod score;

use serde::{Deserialize, Serialize};

/// The six subscales, in the order of the questionnaire.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Subscale {
    /// Mental demand.
    MentalDemand,
    /// Physical demand.
    PhysicalDemand,
    /// Temporal demand.
    TemporalDemand,
    /// Performance (runs from good to poor).
    Performance,
    /// Effort.
    Effort,
    /// Frustration.
    Frustration,
}

impl Subscale {
    /// All six, in questionnaire order.
    pub const ALL: [Self; 6] = [
        Self::MentalDemand,
        Self::PhysicalDemand,
        Self::TemporalDemand,
        Self::Performance,
        Self::Effort,
        Self::Frustration,
    ];

    /// Position in [`Subscale::ALL`].
    pub fn index(self) -> usize {
        self as usize
    }

    /// Name in the store and in files.
    pub fn key(self) -> &'static str {
        match self {
            Self::MentalDemand => "mental_demand",
            Self::PhysicalDemand => "physical_demand",
            Self::TemporalDemand => "temporal_demand",
            Self::Performance => "performance",
            Self::Effort => "effort",
            Self::Frustration => "frustration",
        }
    }

    /// Parse [`Subscale::key`].
    pub fn from_key(key: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|s| s.key() == key)
    }

    /// Short name for tables.
    pub fn label(self) -> &'static str {
        match self {
            Self::MentalDemand => "Mental demand",
            Self::PhysicalDemand => "Physical demand",
            Self::TemporalDemand => "Temporal demand",
            Self::Performance => "Performance",
            Self::Effort => "Effort",
            Self::Frustration => "Frustration",
        }
    }

    /// The question put to the demonstrator, in the project's own words, covering every element
    /// of the subscale's rating-scale definition in NASA-TLX (Hart & Staveland 1988; NASA Ames,
    /// "NASA Task Load Index (TLX) v1.0"): mental and perceptual activity; physical activity;
    /// time pressure from the pace; success and satisfaction; working mentally and physically
    /// for one's level of performance; both poles of frustration.
    pub fn question(self) -> &'static str {
        match self {
            Self::MentalDemand => {
                "How much mental and perceptual work did the task take: thinking, deciding, \
                 calculating, remembering, looking, searching? Did it feel easy or demanding, \
                 simple or complex, exacting or forgiving?"
            }
            Self::PhysicalDemand => {
                "How much physical work did the task take: pushing, pulling, turning, \
                 controlling, activating? Did it feel easy or demanding, slow or brisk, slack or \
                 strenuous, restful or laborious?"
            }
            Self::TemporalDemand => {
                "How much time pressure did the pace of the task and its steps put on you? Did \
                 that pace feel slow and leisurely, or rapid and frantic?"
            }
            Self::Performance => {
                "How successful were you, as you see it, at reaching the goals of the task that \
                 the experimenter (or you yourself) set? And how satisfied were you with how you \
                 did?"
            }
            Self::Effort => {
                "How hard did you have to work, mentally and physically, to reach the level of \
                 performance you reached?"
            }
            Self::Frustration => {
                "During the task, how insecure, discouraged, irritated, stressed and annoyed did \
                 you feel, as against secure, gratified, content, relaxed and complacent?"
            }
        }
    }

    /// The anchors at the low and the high end of the scale.
    pub fn anchors(self) -> (&'static str, &'static str) {
        match self {
            Self::Performance => ("Perfect", "Failure"),
            _ => ("Very low", "Very high"),
        }
    }
}

/// A rating scale (see the module documentation).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum TlxScale {
    /// 0-100 in steps of 5.
    #[default]
    Standard,
    /// 0-9.5 in steps of 0.5 (the FABCO paper).
    Paper,
}

impl TlxScale {
    /// Value of one step.
    pub fn step(self) -> f64 {
        match self {
            Self::Standard => 5.0,
            Self::Paper => 0.5,
        }
    }

    /// Number of positions.
    pub fn positions(self) -> u8 {
        match self {
            Self::Standard => 21,
            Self::Paper => 20,
        }
    }

    /// The largest value.
    pub fn max_value(self) -> f64 {
        f64::from(self.positions() - 1) * self.step()
    }

    /// Name used in the store and in files.
    pub fn name(self) -> &'static str {
        match self {
            Self::Standard => "standard_0_100",
            Self::Paper => "paper_0_9_5",
        }
    }

    /// What a person reads: the range, the step and which scale it is.
    pub fn label(self) -> &'static str {
        match self {
            Self::Standard => "0–100 in steps of 5 (the standard NASA-TLX)",
            Self::Paper => "0–9.5 in steps of 0.5 (the paper's)",
        }
    }

    /// Parse [`TlxScale::name`].
    pub fn from_name(name: &str) -> Option<Self> {
        [Self::Standard, Self::Paper]
            .into_iter()
            .find(|s| s.name() == name)
    }
}

/// One answered rating, as given.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Rating {
    /// The scale it was given on.
    pub scale: TlxScale,
    /// 0 ..= positions - 1.
    pub position: u8,
}

/// What went wrong with a questionnaire input.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TlxError {
    /// A position outside the scale.
    #[error("position {position} is outside the {} scale (0..={max})", .scale.name())]
    OutOfScale {
        /// The scale.
        scale: TlxScale,
        /// The position given.
        position: u8,
        /// The last valid position.
        max: u8,
    },
    /// A subscale without an answer.
    #[error("{} is not answered yet", .0.label())]
    Unanswered(Subscale),
    /// The pairwise comparisons are not a complete, consistent set.
    #[error("pairwise comparisons: {0}")]
    Pairs(String),
    /// Ratings or weights that cannot be scored together.
    #[error("scoring: {0}")]
    Score(String),
}

impl Rating {
    /// A rating at `position`, checked against the scale.
    pub fn new(scale: TlxScale, position: u8) -> Result<Self, TlxError> {
        if position >= scale.positions() {
            return Err(TlxError::OutOfScale {
                scale,
                position,
                max: scale.positions() - 1,
            });
        }
        Ok(Self { scale, position })
    }

    /// The value on its own scale.
    pub fn value(self) -> f64 {
        f64::from(self.position) * self.scale.step()
    }

    /// The value as a fraction of the scale, 0 ..= 1.
    pub fn fraction(self) -> f64 {
        self.value() / self.scale.max_value()
    }

    /// The value on another scale (ends map to ends; see the module documentation).
    pub fn value_on(self, scale: TlxScale) -> f64 {
        self.fraction() * scale.max_value()
    }
}

/// The six ratings of one questionnaire; `None` until answered.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Ratings(pub [Option<Rating>; 6]);

impl Ratings {
    /// Set one subscale.
    pub fn set(&mut self, subscale: Subscale, rating: Rating) {
        self.0[subscale.index()] = Some(rating);
    }

    /// The first subscale without an answer, in questionnaire order.
    pub fn first_unanswered(&self) -> Option<Subscale> {
        Subscale::ALL.into_iter().find(|s| self.0[s.index()].is_none())
    }

    /// All six, or the first one missing.
    pub fn complete(&self) -> Result<[Rating; 6], TlxError> {
        let mut out = [Rating {
            scale: TlxScale::Standard,
            position: 0,
        }; 6];
        for s in Subscale::ALL {
            out[s.index()] = self.0[s.index()].ok_or(TlxError::Unanswered(s))?;
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn both_scales_reach_both_ends_and_the_ends_map_onto_each_other() {
        let lo = Rating::new(TlxScale::Standard, 0).expect("low end");
        let hi = Rating::new(TlxScale::Standard, 20).expect("high end");
        assert!(lo.value().abs() < 1e-12 && (hi.value() - 100.0).abs() < 1e-12);
        let plo = Rating::new(TlxScale::Paper, 0).expect("low end");
        let phi = Rating::new(TlxScale::Paper, 19).expect("high end");
        assert!(plo.value().abs() < 1e-12 && (phi.value() - 9.5).abs() < 1e-12);
        assert!((phi.value_on(TlxScale::Standard) - 100.0).abs() < 1e-12);
        assert!((hi.value_on(TlxScale::Paper) - 9.5).abs() < 1e-12);
        assert!(plo.value_on(TlxScale::Standard).abs() < 1e-12);
        // The middle of the standard scale is 4.75 on the paper's.
        let mid = Rating::new(TlxScale::Standard, 10).expect("middle");
        assert!((mid.value_on(TlxScale::Paper) - 4.75).abs() < 1e-12);
        assert_eq!(TlxScale::Standard.positions(), 21);
        assert_eq!(TlxScale::Paper.positions(), 20);
    }

    #[test]
    fn a_position_past_the_end_is_refused_with_the_scale_named() {
        let err = Rating::new(TlxScale::Paper, 20).unwrap_err().to_string();
        assert!(err.contains("paper_0_9_5") && err.contains("0..=19"), "{err}");
    }

    #[test]
    fn ratings_start_unanswered_and_name_the_first_missing_item() {
        let mut r = Ratings::default();
        assert_eq!(r.first_unanswered(), Some(Subscale::MentalDemand));
        for s in Subscale::ALL {
            if s != Subscale::Effort {
                r.set(s, Rating::new(TlxScale::Standard, 3).expect("rating"));
            }
        }
        assert_eq!(r.first_unanswered(), Some(Subscale::Effort));
        let err = r.complete().unwrap_err().to_string();
        assert!(err.contains("Effort"), "{err}");
        r.set(
            Subscale::Effort,
            Rating::new(TlxScale::Standard, 0).expect("rating"),
        );
        assert!(r.complete().is_ok());
        assert_eq!(Subscale::Performance.anchors(), ("Perfect", "Failure"));
        assert_eq!(Subscale::Effort.anchors(), ("Very low", "Very high"));
        // Every element of Hart & Staveland's definitions is asked about.
        let elements: [(Subscale, &[&str]); 6] = [
            (
                Subscale::MentalDemand,
                &[
                    "mental and perceptual",
                    "thinking",
                    "searching",
                    "exacting or forgiving",
                ],
            ),
            (
                Subscale::PhysicalDemand,
                &["physical", "pushing", "activating", "restful or laborious"],
            ),
            (
                Subscale::TemporalDemand,
                &["time pressure", "pace", "slow and leisurely", "rapid and frantic"],
            ),
            (
                Subscale::Performance,
                &["successful", "goals", "experimenter", "satisfied"],
            ),
            (
                Subscale::Effort,
                &["how hard", "mentally and physically", "level of performance"],
            ),
            (
                Subscale::Frustration,
                &[
                    "insecure",
                    "discouraged",
                    "irritated",
                    "stressed",
                    "annoyed",
                    "secure",
                    "gratified",
                    "content",
                    "relaxed",
                    "complacent",
                ],
            ),
        ];
        for (s, words) in elements {
            let q = s.question().to_lowercase();
            for w in words {
                assert!(q.contains(w), "{s:?} does not ask about `{w}`: {q}");
            }
        }
    }
}
