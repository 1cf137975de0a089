//! REINFORCE with baseline (the study's Algorithm 1; Sutton & Barto §13.4).
//!
//! ```text
//! Generate an episode S_0, A_0, R_1, …, S_{T−1}, A_{T−1}, R_T following π(·|·, θ)
//! for t = 0 … T−1:
//!     G ← Σ_{k=t+1}^{T} γ^{k−t−1} R_k            (+ γ^{T−t} v̂(S_T, w) if the time limit cut it)
//!     δ ← G − v̂(S_t, w)
//!     w ← w + α_w δ ∇v̂(S_t, w)
//!     θ ← θ + α_θ γ^t δ ∇ln π(A_t|S_t, θ)
//! ```

use super::{Agent, Behaviour, EpisodeStats, Learner, Tally};
use crate::env::Env;
use crate::param::{Policy, Value};
use rand::rngs::StdRng;
use rand::RngExt;
use serde::{Deserialize, Serialize};

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum UpdateMode {
    /// The pseudo-code literally: for each t in turn, update w and θ (δ uses the current w).
    #[default]
    Step,
    /// One batched update: the sum over t of the same terms, at the episode's θ and w.
    Episode,
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum Truncation {
    /// Partial-episode bootstrap (Pardo et al. 2018): a time-limit cut is not a terminal state,
    /// so G_t of a truncated episode gets γ^{T−t} v̂(S_T, w).
    Bootstrap,
    /// The plain Monte-Carlo return of Algorithm 1, as the study used it (the default: on the
    /// study's CartPole setting it is the more stable of the two, see the README).
    #[default]
    Ignore,
}

/// G_t = Σ_{k=t+1}^{T} γ^{k−t−1} R_k + γ^{T−t}·`bootstrap`, for t = 0 … T−1.
pub fn returns(rewards: &[f64], gamma: f64, bootstrap: f64) -> Vec<f64> {
    let mut g = vec![0.0; rewards.len()];
    let mut acc = bootstrap;
    for t in (0..rewards.len()).rev() {
        acc = rewards[t] + gamma * acc;
        g[t] = acc;
    }
    g
}

#[derive(Clone, Debug)]
pub struct Reinforce {
    pub gamma: f64,
    pub update: UpdateMode,
    pub truncation: Truncation,
    /// Keep Algorithm 1's γ^t factor in the θ update (`--no-gamma-t` drops it).
    pub gamma_t: bool,
    pub behaviour: Behaviour,
    /// `--update episode`: pad the batched update to this many rows (coefficient 0 on padded
    /// rows). Flex's matrix-vector kernel changes above 256 rows, so a vectorised batch (padded to
    /// its longest episode) equals a solo run only if both use one fixed length: the episode cap.
    pub pad_to: Option<usize>,
}

/// One generated episode, kept on the host.
#[derive(Default)]
pub(crate) struct Trajectory {
    pub(crate) policy_phi: Vec<f32>,
    pub(crate) value_phi: Vec<f32>,
    pub(crate) actions: Vec<usize>,
    pub(crate) rewards: Vec<f64>,
    /// π(A_t|S_t) as it acted, for the logged loss.
    pub(crate) log_probs: Vec<f64>,
    pub(crate) last_obs: Vec<f32>,
    pub(crate) terminated: bool,
    pub(crate) truncated: bool,
}

impl Reinforce {
    fn generate<P: Policy, V: Value>(
        &self,
        agent: &mut Agent<P, V>,
        env: &mut dyn Env,
        rng: &mut StdRng,
        tally: &mut Tally,
    ) -> Trajectory {
        let mut tr = Trajectory::default();
        let mut obs = Vec::with_capacity(env.observation_dim());
        let mut phi = Vec::new();
        env.reset(rng);
        loop {
            env.observe(&mut obs);
            phi.clear();
            agent.policy().features(&obs, &mut phi);
            let probs = agent.action_probs(&phi);
            let action = self.behaviour.choose(&probs, rng.random::<f64>());
            let step = env.step(action);
            tally.act(&probs, action, step.reward);
            tr.policy_phi.extend_from_slice(&phi);
            agent.value().features(&obs, &mut tr.value_phi);
            tr.actions.push(action);
            tr.rewards.push(step.reward);
            tr.log_probs.push((probs[action] as f64).ln());
            if step.terminated || step.truncated || tally.stats.diverged {
                tr.terminated = step.terminated;
                tr.truncated = step.truncated;
                env.observe(&mut tr.last_obs);
                return tr;
            }
        }
    }
}

impl<P: Policy, V: Value> Learner<P, V> for Reinforce {
    fn episode(&mut self, agent: &mut Agent<P, V>, env: &mut dyn Env, rng: &mut StdRng) -> EpisodeStats {
        let mut tally = Tally::default();
        let tr = self.generate(agent, env, rng, &mut tally);
        if tally.stats.diverged {
            return tally.finish(tr.terminated, tr.truncated);
        }
        let bootstrap = match self.truncation {
            Truncation::Bootstrap if tr.truncated && !tr.terminated => agent.value_of(&tr.last_obs),
            _ => 0.0,
        };
        let g = returns(&tr.rewards, self.gamma, bootstrap);
        let big_t = tr.actions.len();
        let dv = tr.value_phi.len() / big_t;
        let dp = tr.policy_phi.len() / big_t;
        let gamma_t = |t: usize| {
            if self.gamma_t {
                self.gamma.powi(t as i32)
            } else {
                1.0
            }
        };
        match self.update {
            UpdateMode::Step => {
                for t in 0..big_t {
                    let (v, v_host) = agent.values(&tr.value_phi[t * dv..(t + 1) * dv], 1);
                    let delta = g[t] - v_host[0] as f64;
                    let c = gamma_t(t) * delta;
                    tally.update(c, tr.log_probs[t], delta);
                    if tally.stats.diverged {
                        break;
                    }
                    let logits = agent.policy_logits(&tr.policy_phi[t * dp..(t + 1) * dp], 1);
                    agent.ascend(logits, &tr.actions[t..t + 1], &[c as f32], v, &[delta as f32]);
                }
            }
            UpdateMode::Episode => {
                let rows = big_t.max(self.pad_to.unwrap_or(0));
                let (mut policy_phi, mut value_phi, mut actions) = (tr.policy_phi, tr.value_phi, tr.actions);
                policy_phi.resize(rows * dp, 0.0);
                value_phi.resize(rows * dv, 0.0);
                actions.resize(rows, 0);
                let (v, v_host) = agent.values(&value_phi, rows);
                let mut c_theta = vec![0.0f32; rows];
                let mut c_w = vec![0.0f32; rows];
                for t in 0..big_t {
                    let delta = g[t] - v_host[t] as f64;
                    let c = gamma_t(t) * delta;
                    tally.update(c, tr.log_probs[t], delta);
                    c_theta[t] = c as f32;
                    c_w[t] = delta as f32;
                }
                if !tally.stats.diverged {
                    let logits = agent.policy_logits(&policy_phi, rows);
                    agent.ascend(logits, &actions, &c_theta, v, &c_w);
                }
            }
        }
        tally.finish(tr.terminated, tr.truncated)
    }
}
