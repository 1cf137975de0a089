//! Learners: REINFORCE with and without baseline (Algorithm 1 and the box before it), one-step
//! actor-critic (Algorithm 2) and actor-critic with eligibility traces (the episodic box after
//! it), each written once over lanes ([`lanes`]): a run alone is a batch of one.
//!
//! All change parameters through one optimiser path in [`Agent`]: one loss (from
//! [`Agent::ascend`], or [`Agent::ascend_along`] for a trace's direction), one `backward()`, the
//! gradients split per module, each module stepped by its own optimiser with its own step size
//! (α_θ for the policy, α_w for the value, per lane). Gradient *ascent* on the policy-gradient
//! objective is done by minimising its negation, never by a negative step size. They act from a
//! host copy of θ or from the outputs of the update's own forward pass, never from an extra
//! tensor forward.

mod a2c;
mod actor_critic;
mod agent;
mod behaviour;
mod collect;
mod direction;
pub mod dist;
pub mod gae;
pub mod lanes;
mod minibatch;
mod on_policy;
mod optim;
mod pi;
mod ppo;
mod reinforce;
pub mod rollout;
mod score;
mod study;

use crate::env::Action;
pub use a2c::A2c;

/// Each learner's loss as Burn expressions on the policy's outputs and v̂: the reference path
/// (each is written in its learner's file, beside its pseudocode; the fast path seeds the same
/// gradient, tested equal in `loss_tests.rs`).
pub mod loss {
    pub use super::a2c::loss as a2c;
    pub use super::actor_critic::loss as actor_critic;
    pub use super::on_policy::Batch;
    pub use super::ppo::loss as ppo;
    pub use super::reinforce::loss as reinforce;
}
pub use actor_critic::ActorCritic;
pub use agent::{Agent, HostAdam, LaneParams, Out, PolicyForm, PolicyOutputs, Timing};
pub use behaviour::{is_non_greedy, Behaviour};
pub use direction::{LaneVectors, ParamVectors};
pub use lanes::{cosine_scale, lockstep, Event, Lane, Next, Snapshot};
pub use on_policy::{Rollout, RolloutState, Schedule};
pub use optim::{OptimizerKind, OptimizerState, SB3_ADAM_EPSILON};
pub use pi::Pi;
pub use ppo::{approx_kl, minibatches, surrogate, Ppo, PpoSettings, Surrogate};
pub use reinforce::{returns, Reinforce, Truncation, UpdateMode};
pub use score::{neg_entropy_weights, neg_gaussian_weights, neg_logit_weights, neg_score_weights};
use serde::{Deserialize, Serialize};
pub use study::{shifted_returns, StudyCode};

/// What one training episode did, for `episodes.csv`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct EpisodeStats {
    pub episode_return: f64,
    pub length: usize,
    pub terminated: bool,
    pub truncated: bool,
    /// Mean over the episode's updates of −c·ln π(A_t|S_t) (c = γ^t δ or I δ), with π as it acted.
    pub policy_loss: f64,
    /// Mean over the episode's updates of ½δ²; none without a value.
    pub value_loss: Option<f64>,
    /// Fraction of actions that were not an argmax of π(·|S_t); none for a real action.
    pub non_greedy_fraction: Option<f64>,
    /// How many actions were not an argmax of π(·|S_t).
    pub non_greedy: usize,
    /// A δ, probability or parameter was NaN or infinite: the run cannot go on.
    pub diverged: bool,
    /// The environment it ran in, of a run's N (a rollout learner's; none for one environment).
    pub env: Option<usize>,
    /// The run's environment steps, over all its environments, when it ended (a rollout
    /// learner's; none where that is the sum of the episodes' lengths).
    pub ended_at_step: Option<u64>,
}

/// Running sums from which [`EpisodeStats`] is made (saved mid-episode in a rollout run's
/// checkpoint).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Tally {
    stats: EpisodeStats,
    /// Actions below the most probable; none for real actions, where "greedy" has no meaning.
    non_greedy: Option<usize>,
    updates: usize,
}

impl Tally {
    pub(crate) fn act(&mut self, pi: &Pi, action: Action, reward: f64) {
        self.stats.length += 1;
        // A Gaussian whose μ or σ is no longer finite acts NaN or ±∞, and the environment's
        // reward for it is not a number either: the episode is marked diverged below, and its
        // return stays the sum of the rewards that were numbers.
        if reward.is_finite() {
            self.stats.episode_return += reward;
        }
        if let Some(non_greedy) = pi.is_non_greedy(action) {
            *self.non_greedy.get_or_insert(0) += non_greedy as usize;
        }
        if !pi.is_finite() {
            self.stats.diverged = true;
        }
    }

    /// One update term: coefficient `c` of ln π(A|S), its log-probability, and the value's
    /// error δ (none without a value).
    pub(crate) fn update(&mut self, c: f64, log_prob: f64, delta: Option<f64>) {
        self.updates += 1;
        self.stats.policy_loss += -c * log_prob;
        if let Some(delta) = delta {
            self.stats.value_loss = Some(self.stats.value_loss.unwrap_or(0.0) + 0.5 * delta * delta);
        }
        if !c.is_finite() || delta.is_some_and(|d| !d.is_finite()) {
            self.stats.diverged = true;
        }
    }

    pub(crate) fn finish(mut self, terminated: bool, truncated: bool) -> EpisodeStats {
        let n = self.updates.max(1) as f64;
        self.stats.policy_loss /= n;
        self.stats.value_loss = self.stats.value_loss.map(|v| v / n);
        // Some only once an action was counted, so the length is at least 1.
        self.stats.non_greedy_fraction = self.non_greedy.map(|n| n as f64 / self.stats.length as f64);
        self.stats.non_greedy = self.non_greedy.unwrap_or(0);
        self.stats.terminated = terminated;
        self.stats.truncated = truncated;
        self.stats
    }
}

/// What one update of a rollout learner did, for `updates.csv`: means over the update's batch.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct UpdateStats {
    /// −mean(Â ln π(A|S)), with Â as the loss used it (normalised if asked).
    pub policy_loss: f64,
    /// mean((G − v̂(S))²), the targets G = Â + v̂(S).
    pub value_loss: f64,
    /// mean(H(π(·|S))).
    pub entropy: f64,
    /// 1 − Var(G − v̂)/Var(G) over the rollout (NaN when the targets do not vary).
    pub explained_variance: f64,
    /// The global gradient norm before clipping (none without clipping).
    pub grad_norm: Option<f64>,
    /// The step size of this update.
    pub learning_rate: f64,
    /// A loss or statistic was NaN or infinite: the run cannot go on.
    pub diverged: bool,
    /// PPO's clipping (none for A2C).
    pub clipping: Option<Clipping>,
}

/// What PPO's clipping did in one update.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Clipping {
    /// ε of the surrogate at this update.
    pub clip_range: f64,
    /// mean((r − 1) − ln r) over the minibatches of the last epoch.
    pub approx_kl: f64,
    /// The fraction of samples with |r − 1| > ε, over every minibatch.
    pub clip_fraction: f64,
}

/// A learning algorithm over lanes.
pub trait Learner {
    /// Advance every lane: REINFORCE per episode, one episode of each lane and its update;
    /// REINFORCE per step, one update of each lane at the next t of its own episode (a lane whose
    /// updates are done generates its next episode at once); actor-critic, one step of each lane
    /// and its update; a rollout learner, one rollout of each lane and its update. The episodes
    /// that ended, as (lane position, stats).
    fn advance(&mut self, agent: &mut Agent, lanes: &mut [Lane]) -> Vec<(usize, EpisodeStats)>;

    /// The updates the last `advance` made, as (lane position, stats): a rollout learner's; the
    /// episodic learners' updates are their episodes'.
    fn take_updates(&mut self) -> Vec<(usize, UpdateStats)> {
        Vec::new()
    }
}

#[cfg(test)]
mod loss_tests;
#[cfg(test)]
mod tests;
