//! REINFORCE with baseline (the study's Algorithm 1; Sutton & Barto §13.4), for every lane.
//!
//! ```text
//! Generate an episode S_0, A_0, R_1, …, S_{T−1}, A_{T−1}, R_T following π(·|·, θ)
//! for t = 0 … T−1:
//!     G ← Σ_{k=t+1}^{T} γ^{k−t−1} R_k            (+ γ^{T−t} v̂(S_T, w) if the time limit cut it)
//!     δ ← G − v̂(S_t, w)
//!     w ← w + α_w δ ∇v̂(S_t, w)
//!     θ ← θ + α_θ γ^t δ ∇ln π(A_t|S_t, θ)
//! ```
//!
//! Every lane generates one episode (acting in lock-step; a lane whose episode ended waits),
//! then the lanes update together: `--update step` makes the pseudo-code's update at each t in
//! turn (δ with the current w), `--update episode` one update on the sum over t at the episode's
//! parameters. Time is padded to the longest episode (or to `pad_to`); padded rows have
//! coefficient 0.

use super::{Agent, EpisodeStats, Lane, Learner, Tally};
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
    pub update: UpdateMode,
    pub truncation: Truncation,
    /// Keep Algorithm 1's γ^t factor in the θ update (`--no-gamma-t` drops it).
    pub gamma_t: bool,
    /// `--update episode`: pad the update to this many rows (coefficient 0 on padded rows).
    /// Flex's matrix-vector kernel changes above 256 rows, so a batch (padded to its longest
    /// episode) equals a run alone only if both use one fixed length: the episode cap.
    pub pad_to: Option<usize>,
}

/// One lane's generated episode, kept on the host.
#[derive(Default)]
struct Trajectory {
    policy_phi: Vec<f32>,
    value_phi: Vec<f32>,
    actions: Vec<usize>,
    rewards: Vec<f64>,
    /// ln π(A_t|S_t) as it acted, for the logged loss.
    log_probs: Vec<f64>,
    last_obs: Vec<f32>,
    terminated: bool,
    truncated: bool,
    tally: Tally,
    /// No update for this lane any more (it diverged).
    stopped: bool,
}

impl Trajectory {
    fn len(&self) -> usize {
        self.actions.len()
    }
}

impl Reinforce {
    /// Generate an episode S_0, A_0, R_1, … following π(·|·, θ) in every lane.
    fn generate(&self, agent: &mut Agent, lanes: &mut [Lane]) -> Vec<Trajectory> {
        let k = lanes.len();
        let dp = agent.policy_feature_dim();
        let mut eps: Vec<Trajectory> = (0..k).map(|_| Trajectory::default()).collect();
        let mut acting = vec![true; k];
        for lane in lanes.iter_mut() {
            lane.env.reset(&mut lane.rng);
        }
        let mut phi = Vec::new();
        while acting.iter().any(|&a| a) {
            phi.clear();
            for lane in lanes.iter_mut() {
                // A lane that has finished still fills its row; its output is not used.
                lane.env.observe(&mut lane.obs);
                agent.policy_features(&lane.obs, &mut phi);
            }
            let probs = agent.action_probs(&phi);
            let n_actions = probs.len() / k;
            for (i, lane) in lanes.iter_mut().enumerate() {
                if !acting[i] {
                    continue;
                }
                let ep = &mut eps[i];
                let p = &probs[i * n_actions..(i + 1) * n_actions];
                let action = lane.behaviour.choose(p, lane.rng.random::<f64>());
                let step = lane.env.step(action);
                ep.tally.act(p, action, step.reward);
                ep.policy_phi.extend_from_slice(&phi[i * dp..(i + 1) * dp]);
                agent.value_features(&lane.obs, &mut ep.value_phi);
                ep.actions.push(action);
                ep.rewards.push(step.reward);
                ep.log_probs.push((p[action] as f64).ln());
                if step.terminated || step.truncated || ep.tally.stats.diverged {
                    ep.terminated = step.terminated;
                    ep.truncated = step.truncated;
                    ep.stopped = ep.tally.stats.diverged;
                    lane.env.observe(&mut ep.last_obs);
                    acting[i] = false;
                }
            }
        }
        eps
    }

    /// G_t of every lane (with the partial-episode bootstrap where it applies).
    fn lane_returns(&self, agent: &Agent, lanes: &[Lane], eps: &[Trajectory]) -> Vec<Vec<f64>> {
        let needs_bootstrap =
            |ep: &Trajectory| self.truncation == Truncation::Bootstrap && ep.truncated && !ep.terminated && !ep.stopped;
        let bootstrap = if eps.iter().any(needs_bootstrap) {
            let mut phi = Vec::new();
            for ep in eps {
                agent.value_features(&ep.last_obs, &mut phi);
            }
            agent.values_untracked(&phi)
        } else {
            vec![0.0; eps.len()]
        };
        eps.iter()
            .zip(lanes)
            .zip(bootstrap)
            .map(|((ep, lane), b)| {
                let b = if needs_bootstrap(ep) { b as f64 } else { 0.0 };
                returns(&ep.rewards, lane.gamma, b)
            })
            .collect()
    }

    /// γ^t, or 1 with `--no-gamma-t`.
    fn gamma_t(&self, gamma: f64, t: usize) -> f64 {
        if self.gamma_t {
            gamma.powi(t as i32)
        } else {
            1.0
        }
    }

    /// `--update episode`: one step on Σ_k Σ_{t<T_k} [δ_kt v̂(S_t, w_k) + γ^t δ_kt ln π(A_t|S_t, θ_k)].
    fn update_per_episode(&self, agent: &mut Agent, lanes: &[Lane], eps: &mut [Trajectory], g: &[Vec<f64>]) {
        let k = eps.len();
        let (dp, dv) = (agent.policy_feature_dim(), agent.value_feature_dim());
        let longest = eps.iter().map(Trajectory::len).max().unwrap_or(0);
        let rows = longest.max(self.pad_to.unwrap_or(0));
        let mut policy_phi = vec![0.0f32; k * rows * dp];
        let mut value_phi = vec![0.0f32; k * rows * dv];
        let mut actions = vec![0usize; k * rows];
        for (i, ep) in eps.iter().enumerate() {
            let n = ep.len();
            policy_phi[i * rows * dp..(i * rows + n) * dp].copy_from_slice(&ep.policy_phi);
            value_phi[i * rows * dv..(i * rows + n) * dv].copy_from_slice(&ep.value_phi);
            actions[i * rows..i * rows + n].copy_from_slice(&ep.actions);
        }
        let (v, v_host) = agent.values(&value_phi, rows);
        let mut c_theta = vec![0.0f32; k * rows];
        let mut c_w = vec![0.0f32; k * rows];
        for (i, ep) in eps.iter_mut().enumerate() {
            if ep.stopped {
                continue;
            }
            for t in 0..ep.len() {
                let delta = g[i][t] - v_host[i * rows + t] as f64;
                let c = self.gamma_t(lanes[i].gamma, t) * delta;
                ep.tally.update(c, ep.log_probs[t], delta);
                c_theta[i * rows + t] = c as f32;
                c_w[i * rows + t] = delta as f32;
            }
            if ep.tally.stats.diverged {
                c_theta[i * rows..(i + 1) * rows].fill(0.0);
                c_w[i * rows..(i + 1) * rows].fill(0.0);
            }
        }
        let live: Vec<bool> = eps.iter().map(|ep| !ep.tally.stats.diverged).collect();
        if live.iter().any(|&l| l) {
            let logits = agent.policy_logits(&policy_phi, rows);
            agent.ascend(logits, &actions, &c_theta, v, &c_w, &live);
        }
    }

    /// `--update step`: for t = 0 … max T_k − 1, one step on the lanes' terms at t.
    fn update_per_step(&self, agent: &mut Agent, lanes: &[Lane], eps: &mut [Trajectory], g: &[Vec<f64>]) {
        let k = eps.len();
        let (dp, dv) = (agent.policy_feature_dim(), agent.value_feature_dim());
        let longest = eps.iter().map(Trajectory::len).max().unwrap_or(0);
        let (mut policy_phi, mut value_phi, mut actions) = (Vec::new(), Vec::new(), Vec::new());
        for t in 0..longest {
            let live = |ep: &Trajectory| !ep.stopped && t < ep.len();
            if !eps.iter().any(live) {
                break;
            }
            policy_phi.clear();
            policy_phi.resize(k * dp, 0.0f32);
            value_phi.clear();
            value_phi.resize(k * dv, 0.0f32);
            actions.clear();
            actions.resize(k, 0usize);
            for (i, ep) in eps.iter().enumerate() {
                if live(ep) {
                    policy_phi[i * dp..(i + 1) * dp].copy_from_slice(&ep.policy_phi[t * dp..(t + 1) * dp]);
                    value_phi[i * dv..(i + 1) * dv].copy_from_slice(&ep.value_phi[t * dv..(t + 1) * dv]);
                    actions[i] = ep.actions[t];
                }
            }
            let (v, v_host) = agent.values(&value_phi, 1);
            let mut c_theta = vec![0.0f32; k];
            let mut c_w = vec![0.0f32; k];
            let mut moves = vec![false; k];
            for (i, ep) in eps.iter_mut().enumerate() {
                if !live(ep) {
                    continue;
                }
                let delta = g[i][t] - v_host[i] as f64;
                let c = self.gamma_t(lanes[i].gamma, t) * delta;
                ep.tally.update(c, ep.log_probs[t], delta);
                if ep.tally.stats.diverged {
                    ep.stopped = true;
                } else {
                    c_theta[i] = c as f32;
                    c_w[i] = delta as f32;
                    moves[i] = true;
                }
            }
            if !moves.iter().any(|&m| m) {
                break;
            }
            let logits = agent.policy_logits(&policy_phi, 1);
            agent.ascend(logits, &actions, &c_theta, v, &c_w, &moves);
        }
    }
}

impl Learner for Reinforce {
    fn advance(&mut self, agent: &mut Agent, lanes: &mut [Lane]) -> Vec<(usize, EpisodeStats)> {
        let mut eps = self.generate(agent, lanes);
        let g = self.lane_returns(agent, lanes, &eps);
        match self.update {
            UpdateMode::Episode => self.update_per_episode(agent, lanes, &mut eps, &g),
            UpdateMode::Step => self.update_per_step(agent, lanes, &mut eps, &g),
        }
        eps.into_iter()
            .enumerate()
            .map(|(i, ep)| (i, ep.tally.finish(ep.terminated, ep.truncated)))
            .collect()
    }
}
