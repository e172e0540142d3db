//! The weighting part of NASA-TLX: the 15 pairs of the six subscales, each shown once, in a
//! seeded random order with seeded random sides; the demonstrator picks the one that counted
//! more. A subscale's weight is how often it was picked (0 ..= 5); the weights sum to 15.

use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};

use super::{Subscale, TlxError};

/// One comparison as shown: `left` and `right` in screen order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Pair {
    /// Shown on the left.
    pub left: Subscale,
    /// Shown on the right.
    pub right: Subscale,
}

/// The 15 pairs in the order and with the sides given by `seed` (store the seed with the
/// answers: the same seed gives the same sequence).
pub fn pair_sequence(seed: u64) -> Vec<Pair> {
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    let mut pairs = Vec::with_capacity(15);
    for (i, a) in Subscale::ALL.iter().enumerate() {
        for b in &Subscale::ALL[i + 1..] {
            pairs.push(if rng.random_bool(0.5) {
                Pair { left: *a, right: *b }
            } else {
                Pair { left: *b, right: *a }
            });
        }
    }
    pairs.shuffle(&mut rng);
    pairs
}

/// The weights of 15 choices (`chosen[k]` is the subscale picked in `pairs[k]`), indexed like
/// [`Subscale::ALL`]. Refused unless the pairs are the 15 distinct ones and every choice is one
/// of its pair's two.
pub fn weights(pairs: &[Pair], chosen: &[Subscale]) -> Result<[u8; 6], TlxError> {
    if pairs.len() != 15 || chosen.len() != 15 {
        return Err(TlxError::Pairs(format!(
            "{} pairs and {} choices, expected 15 of each",
            pairs.len(),
            chosen.len()
        )));
    }
    let mut seen = std::collections::BTreeSet::new();
    let mut w = [0u8; 6];
    for (k, (p, c)) in pairs.iter().zip(chosen).enumerate() {
        if p.left == p.right || !seen.insert((p.left.min(p.right), p.left.max(p.right))) {
            return Err(TlxError::Pairs(format!(
                "pair {} ({} / {}) repeats or compares a subscale with itself",
                k + 1,
                p.left.label(),
                p.right.label()
            )));
        }
        if *c != p.left && *c != p.right {
            return Err(TlxError::Pairs(format!(
                "choice {} is {}, not one of {} / {}",
                k + 1,
                c.label(),
                p.left.label(),
                p.right.label()
            )));
        }
        w[c.index()] += 1;
    }
    Ok(w)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_pair_appears_once_and_the_seed_fixes_order_and_sides() {
        let a = pair_sequence(7);
        assert_eq!(a.len(), 15);
        let mut keys: Vec<_> = a
            .iter()
            .map(|p| (p.left.min(p.right), p.left.max(p.right)))
            .collect();
        keys.sort();
        keys.dedup();
        assert_eq!(keys.len(), 15);
        assert_eq!(a, pair_sequence(7));
        assert_ne!(a, pair_sequence(8));
        // Both sides occur: the sides really are randomised.
        let first_left = a.iter().filter(|p| p.left.index() < p.right.index()).count();
        assert!(first_left > 0 && first_left < 15, "{first_left}");
    }

    #[test]
    fn weights_count_the_choices_and_always_sum_to_fifteen() {
        for seed in 0..20 {
            let pairs = pair_sequence(seed);
            // Always the subscale that comes first in questionnaire order: 5, 4, 3, 2, 1, 0.
            let chosen: Vec<Subscale> = pairs.iter().map(|p| p.left.min(p.right)).collect();
            let w = weights(&pairs, &chosen).expect("weights");
            assert_eq!(w, [5, 4, 3, 2, 1, 0]);
            // Random choices: the sum is still 15 and no weight passes 5.
            let mut rng = rand::rngs::StdRng::seed_from_u64(seed + 100);
            let chosen: Vec<Subscale> = pairs
                .iter()
                .map(|p| if rng.random_bool(0.5) { p.left } else { p.right })
                .collect();
            let w = weights(&pairs, &chosen).expect("weights");
            assert_eq!(w.iter().map(|v| u32::from(*v)).sum::<u32>(), 15);
            assert!(w.iter().all(|v| *v <= 5));
        }
    }

    #[test]
    fn an_incomplete_or_inconsistent_set_is_refused() {
        let pairs = pair_sequence(1);
        let chosen: Vec<Subscale> = pairs.iter().map(|p| p.left).collect();
        assert!(weights(&pairs[..14], &chosen[..14]).is_err());
        let mut wrong = chosen.clone();
        wrong[0] = Subscale::ALL
            .into_iter()
            .find(|s| *s != pairs[0].left && *s != pairs[0].right)
            .expect("a third subscale");
        let err = weights(&pairs, &wrong).unwrap_err().to_string();
        assert!(err.contains("choice 1"), "{err}");
        let mut repeated = pairs.clone();
        repeated[1] = repeated[0];
        assert!(weights(&repeated, &chosen).is_err());
    }
}
