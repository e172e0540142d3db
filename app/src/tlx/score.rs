//! Raw TLX (the mean of the six ratings) and weighted TLX (the sum of rating x weight over 15),
//! both on the scale the ratings were given on.

use serde::{Deserialize, Serialize};

use super::{Rating, TlxError, TlxScale};

/// The scores of one questionnaire.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TlxScore {
    /// The scale of the ratings (and of both scores).
    pub scale: TlxScale,
    /// Mean of the six ratings.
    pub raw: f64,
    /// Sum of rating x weight / 15, when the pairwise weights were given.
    pub weighted: Option<f64>,
}

/// Score six ratings (one scale) with optional weights from [`super::pairs::weights`].
pub fn score(ratings: &[Rating; 6], weights: Option<&[u8; 6]>) -> Result<TlxScore, TlxError> {
    let scale = ratings[0].scale;
    if let Some(r) = ratings.iter().find(|r| r.scale != scale) {
        return Err(TlxError::Score(format!(
            "ratings on two scales ({} and {})",
            scale.name(),
            r.scale.name()
        )));
    }
    let raw = ratings.iter().map(|r| r.value()).sum::<f64>() / 6.0;
    let weighted = match weights {
        None => None,
        Some(w) => {
            let total: u32 = w.iter().map(|v| u32::from(*v)).sum();
            if total != 15 {
                return Err(TlxError::Score(format!("weights sum to {total}, not 15")));
            }
            Some(
                ratings
                    .iter()
                    .zip(w)
                    .map(|(r, w)| r.value() * f64::from(*w))
                    .sum::<f64>()
                    / 15.0,
            )
        }
    };
    Ok(TlxScore { scale, raw, weighted })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ratings(scale: TlxScale, positions: [u8; 6]) -> [Rating; 6] {
        positions.map(|p| Rating::new(scale, p).expect("rating"))
    }

    #[test]
    fn hand_computed_raw_and_weighted_scores() {
        // Standard scale 50, 20, 60, 30, 70, 40 with weights 5, 4, 3, 2, 1, 0:
        // raw = 270 / 6 = 45; weighted = (250 + 80 + 180 + 60 + 70 + 0) / 15 = 640 / 15.
        let r = ratings(TlxScale::Standard, [10, 4, 12, 6, 14, 8]);
        let s = score(&r, Some(&[5, 4, 3, 2, 1, 0])).expect("score");
        assert!((s.raw - 45.0).abs() < 1e-12, "{s:?}");
        assert!(
            (s.weighted.expect("weighted") - 640.0 / 15.0).abs() < 1e-12,
            "{s:?}"
        );
        // The paper's scale, all at 9.5: both scores are 9.5 whatever the weights.
        let top = ratings(TlxScale::Paper, [19; 6]);
        let s = score(&top, Some(&[0, 0, 0, 5, 5, 5])).expect("score");
        assert!((s.raw - 9.5).abs() < 1e-12 && (s.weighted.expect("weighted") - 9.5).abs() < 1e-12);
        assert_eq!(score(&top, None).expect("raw only").weighted, None);
    }

    #[test]
    fn weights_that_do_not_sum_to_fifteen_or_mixed_scales_are_refused() {
        let r = ratings(TlxScale::Standard, [1; 6]);
        assert!(score(&r, Some(&[5, 5, 5, 5, 0, 0])).is_err());
        let mut mixed = r;
        mixed[2] = Rating::new(TlxScale::Paper, 1).expect("rating");
        assert!(score(&mixed, None).is_err());
    }
}
