//! The settings of the on-policy algorithms shaped by rollouts (Stable-Baselines3's
//! `OnPolicyAlgorithm`): how they collect rollouts and weigh their loss, and how a quantity moves
//! over a run.

use super::Tally;
use serde::{Deserialize, Serialize};

/// How an algorithm shaped by rollouts collects and weighs them, with Stable-Baselines3's names.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Rollout {
    /// N: environments stepped in lock-step.
    pub envs: usize,
    /// Steps of each environment per rollout.
    pub n_steps: usize,
    /// GAE's λ (1: n-step returns; 0: one-step TD).
    pub gae_lambda: f64,
    /// The entropy bonus's weight in the loss.
    pub ent_coef: f64,
    /// The value loss's weight.
    pub vf_coef: f64,
    /// Clip each update's global gradient norm at this.
    pub max_grad_norm: f64,
    /// Normalise the advantages over the update's batch.
    pub normalize_advantage: bool,
    /// Normalise observations and rewards as Stable-Baselines3's `VecNormalize` does (left out
    /// of `config.json` when off).
    #[serde(default, skip_serializing_if = "is_false")]
    pub normalize: bool,
    /// The step size over the run: constant, or linear to 0 over the budget.
    pub lr_schedule: Schedule,
}

/// A rollout learner's lane between rollouts: each environment's episode in progress. It is
/// saved in the checkpoint of an interrupted run, which resumes from it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RolloutState {
    pub(crate) tallies: Vec<Tally>,
    /// Rollouts made so far (the next one draws from (seed, Rollout, rollouts)).
    pub rollouts: u64,
}

impl RolloutState {
    pub(crate) fn new(envs: usize) -> Self {
        RolloutState {
            tallies: (0..envs).map(|_| Tally::default()).collect(),
            rollouts: 0,
        }
    }
}

fn is_false(b: &bool) -> bool {
    !*b
}

/// A quantity over a run, as the zoo writes it (`lin_0.0007`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Schedule {
    #[default]
    Constant,
    /// Its initial value times the fraction of the budget that remains (Stable-Baselines3's
    /// `progress_remaining`, taken after each rollout).
    Linear,
}

impl Schedule {
    /// The multiple of the initial value after `done` of `total` steps.
    pub fn scale(self, done: u64, total: u64) -> f64 {
        match self {
            Schedule::Constant => 1.0,
            // Clamped at 0: SB3's goes negative on the last rollout when it overshoots.
            Schedule::Linear => (1.0 - done as f64 / total.max(1) as f64).max(0.0),
        }
    }
}
