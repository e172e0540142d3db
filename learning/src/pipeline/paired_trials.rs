//! The paired trials every method is evaluated on: one set of seeded starts and one seed of
//! the tracking noise per evaluation seed, so methods differ only by their policy.

use fabco_hw::{BenchConfig, TaskScene, TaskStart};

use crate::error::LearningResult;
use crate::evaluate::{EvalProgress, Rollout, TrialGate, evaluate_policy_on_bench, trial_starts};
use crate::policy::Policy;

/// Derivation of the starts' seed from an evaluation seed.
const STARTS_SALT: u64 = 0x7121;
/// Derivation of the tracking noise's seed from an evaluation seed.
const TRACKING_NOISE_SALT: u64 = 0xE7A1;

/// The trials of one evaluation seed.
#[derive(Debug, Clone, PartialEq)]
pub struct PairedTrials {
    /// The seeded starts (randomised pose and grasp), the same for every policy.
    pub starts: Vec<TaskStart>,
    /// Seed of the tracking noise during the rollouts, the same for every policy.
    pub tracking_noise_seed: u64,
}

impl PairedTrials {
    /// `trials` starts on `bench`'s task scene for the evaluation seed `seed`.
    pub fn new(bench: &BenchConfig, trials: usize, seed: u64) -> Self {
        Self {
            starts: trial_starts(&TaskScene::new(bench), trials, seed ^ STARTS_SALT),
            tracking_noise_seed: seed ^ TRACKING_NOISE_SALT,
        }
    }

    /// Roll `policy` out from every start on the arm `bench` names (a real arm trial by trial
    /// behind `gate`).
    pub fn evaluate<'g>(
        &self,
        policy: &Policy,
        bench: &BenchConfig,
        gate: Option<&mut (dyn TrialGate + 'g)>,
        on_step: &mut dyn FnMut(EvalProgress),
    ) -> LearningResult<Vec<Rollout>> {
        evaluate_policy_on_bench(
            policy,
            bench,
            &self.starts,
            self.tracking_noise_seed,
            gate,
            on_step,
        )
    }
}
