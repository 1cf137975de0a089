//! The settings of the on-policy algorithms shaped by rollouts (Stable-Baselines3's
//! `OnPolicyAlgorithm`): how they collect rollouts and weigh their loss, and how a quantity moves
//! over a run.

use super::Tally;
use crate::env::Action;
use crate::param::Distribution;
use burn::prelude::*;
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

/// A rollout's samples (or a minibatch of them) on the reference path: the policy's outputs and
/// v̂ as tracked tensors ([`super::Agent::tracked_outputs`]), and the rollout's data for the same
/// rows as constants. A2C's and PPO's `loss` take it.
pub struct Batch {
    /// The policy's outputs on S: logits, or (μ, ln σ).
    pub z: Tensor<2>,
    pub distribution: Distribution,
    pub actions: Vec<Action>,
    /// v̂(S, w).
    pub v: Tensor<1>,
    /// Â, before any normalisation.
    pub advantages: Tensor<1>,
    /// G = Â + v̂_old: the value's regression targets.
    pub returns: Tensor<1>,
    /// ln π_old(A|S) as the rollout acted (PPO's ratio).
    pub old_log_prob: Tensor<1>,
    /// v̂_old(S) as the rollout saw it (PPO's value clipping).
    pub v_old: Tensor<1>,
}

impl Batch {
    pub fn len(&self) -> usize {
        self.actions.len()
    }

    pub fn is_empty(&self) -> bool {
        self.actions.is_empty()
    }

    /// Â as the loss uses it: standardised over the batch with `normalize_advantage` (not for a
    /// batch of one, whose std is 0/0, as Stable-Baselines3 skips it).
    pub fn advantages_used(&self, normalize_advantage: bool) -> Tensor<1> {
        let a = self.advantages.clone();
        if !normalize_advantage || self.len() < 2 {
            return a;
        }
        let (var, mean) = a.clone().var_mean(0);
        (a - mean) / (var.sqrt() + 1e-8)
    }
}
