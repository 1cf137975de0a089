//! REINFORCE with baseline (the study's Algorithm 1; Sutton & Barto §13.4), and without (the
//! book's box before it, §13.3), for every lane.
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
//! Without a baseline there is no w: θ ← θ + α_θ γ^t G ∇ln π(A_t|S_t, θ) (δ is G itself).
//!
//! Each lane generates its episodes on its own, acting from the host copy of its θ. With
//! `--update episode` the lanes then make one update together (the sum over t at the episode's
//! parameters, time padded to the longest episode or to `pad_to`, padded rows with coefficient
//! 0). With `--update step` (the pseudo-code literally) every call makes one update of every lane
//! at the next t of its own episode: a lane whose episode's updates are done generates its next
//! episode at once, so no lane waits for another's longer episode.

use super::{Agent, EpisodeStats, Lane, Learner, StudyCode, Tally};
use crate::env::Action;
use burn::prelude::*;
use serde::{Deserialize, Serialize};

/// The update of one episode's steps (or one step) as the gradient of a loss, in Burn: the
/// reference path, whose gradient the learner's own (weights seeded on the outputs) is tested
/// equal to. With a baseline, δ_t = G_t − v̂(S_t, w) held constant in the policy's term:
///
/// L(θ, w) = Σ_t [−γ^t δ_t ln π(A_t|S_t, θ) + ½ (G_t − v̂(S_t, w))²],
///
/// so −∇_θ L = Σ_t γ^t δ_t ∇ln π and −∇_w L = Σ_t δ_t ∇v̂, each taken at its own step size:
/// one-step actor-critic's loss with G_t as the target and γ^t as I. Without one (`value`
/// None), L = −Σ_t γ^t G_t ln π(A_t|S_t, θ). `discount` holds γ^t (or 1s with `--no-gamma-t`).
pub fn loss(log_prob: Tensor<1>, value: Option<Tensor<1>>, g: Tensor<1>, discount: Tensor<1>) -> Tensor<1> {
    match value {
        None => -(discount * g * log_prob).sum(),
        Some(v) => super::actor_critic::loss(log_prob, v, g, discount),
    }
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum UpdateMode {
    /// The pseudo-code literally: for each t in turn, update w and θ (δ uses the current w).
    #[default]
    Step,
    /// One batched update: the sum over t of the same terms, at the episode's θ and w.
    Episode,
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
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

impl crate::choices::Choices for UpdateMode {
    const ALL: &'static [Self] = &[UpdateMode::Step, UpdateMode::Episode];
}

impl crate::choices::Choices for Truncation {
    const ALL: &'static [Self] = &[Truncation::Ignore, Truncation::Bootstrap];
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
    /// Subtract the learned v̂(S_t, w) from G (Algorithm 1); without it there is no value.
    pub baseline: bool,
    pub update: UpdateMode,
    pub truncation: Truncation,
    /// Keep Algorithm 1's γ^t factor in the θ update (`--no-gamma-t` drops it).
    pub gamma_t: bool,
    /// The study's code where it differs (its return).
    pub study: StudyCode,
    /// `--update episode`: pad the update to this many rows (coefficient 0 on padded rows).
    /// Flex's matrix-vector kernel changes above 256 rows, so a batch (padded to its longest
    /// episode) equals a run alone only if both use one fixed length: the episode cap.
    pub pad_to: Option<usize>,
}

/// One lane's generated episode, kept on the host, and how far its updates have come.
#[derive(Default)]
struct Trajectory {
    policy_phi: Vec<f32>,
    value_phi: Vec<f32>,
    actions: Vec<Action>,
    rewards: Vec<f64>,
    /// ln π(A_t|S_t) as it acted, for the logged loss.
    log_probs: Vec<f64>,
    last_obs: Vec<f32>,
    terminated: bool,
    truncated: bool,
    tally: Tally,
    /// No update for this lane any more (it diverged).
    stopped: bool,
    /// G_t, once computed.
    g: Vec<f64>,
    /// The next t to update (`--update step`).
    t: usize,
}

impl Trajectory {
    fn len(&self) -> usize {
        self.actions.len()
    }

    fn finish(self) -> EpisodeStats {
        self.tally.finish(self.terminated, self.truncated)
    }
}

impl Reinforce {
    /// Generate an episode S_0, A_0, R_1, … following π(·|·, θ) in the lane at `position`.
    fn generate(agent: &mut Agent, position: usize, lane: &mut Lane) -> Trajectory {
        let mut ep = Trajectory::default();
        let (mut obs, mut phi) = (Vec::new(), Vec::new());
        lane.env.reset(&mut lane.rng);
        loop {
            lane.env.observe(&mut obs);
            phi.clear();
            agent.policy_features(&obs, &mut phi);
            let pi = agent.lane_pi(position, &phi);
            let action = pi.choose(&lane.behaviour, &mut lane.rng);
            let step = lane.env.step(action);
            lane.steps += 1;
            ep.tally.act(&pi, action, step.reward);
            ep.policy_phi.extend_from_slice(&phi);
            agent.value_features(&obs, &mut ep.value_phi);
            ep.actions.push(action);
            ep.rewards.push(step.reward);
            ep.log_probs.push(pi.log_prob(action));
            if step.terminated || step.truncated || ep.tally.stats.diverged {
                ep.terminated = step.terminated;
                ep.truncated = step.truncated;
                ep.stopped = ep.tally.stats.diverged;
                lane.env.observe(&mut ep.last_obs);
                return ep;
            }
        }
    }

    /// G_t of the episodes `fresh` (positions into `eps`), with the partial-episode bootstrap
    /// where it applies.
    fn returns_of(&self, agent: &Agent, lanes: &[Lane], eps: &mut [Trajectory], fresh: &[usize]) {
        let needs_bootstrap =
            |ep: &Trajectory| self.truncation == Truncation::Bootstrap && ep.truncated && !ep.terminated && !ep.stopped;
        let bootstrap = if fresh.iter().any(|&i| needs_bootstrap(&eps[i])) {
            // One untracked forward for every lane (rows of the others are left at zero).
            let dv = agent.value_feature_dim();
            let mut phi = vec![0.0f32; eps.len() * dv];
            let mut row = Vec::with_capacity(dv);
            for &i in fresh {
                row.clear();
                agent.value_features(&eps[i].last_obs, &mut row);
                phi[i * dv..(i + 1) * dv].copy_from_slice(&row);
            }
            agent.values_untracked(&phi)
        } else {
            vec![0.0; eps.len()]
        };
        for &i in fresh {
            let b = if needs_bootstrap(&eps[i]) {
                bootstrap[i] as f64
            } else {
                0.0
            };
            eps[i].g = self.study.returns(&eps[i].rewards, lanes[i].gamma, b);
        }
    }

    /// γ^t, or 1 with `--no-gamma-t`.
    fn gamma_t(&self, gamma: f64, t: usize) -> f64 {
        if self.gamma_t {
            gamma.powi(t as i32)
        } else {
            1.0
        }
    }

    /// `--update episode`: every lane generates an episode, then one step on
    /// Σ_k Σ_{t<T_k} [δ_kt v̂(S_t, w_k) + γ^t δ_kt ln π(A_t|S_t, θ_k)].
    fn advance_per_episode(&self, agent: &mut Agent, lanes: &mut [Lane]) -> Vec<(usize, EpisodeStats)> {
        let k = lanes.len();
        // Every lane acts now: one copy of θ for the whole batch.
        agent.copy_policies_out();
        let mut eps: Vec<Trajectory> = lanes
            .iter_mut()
            .enumerate()
            .map(|(i, lane)| Self::generate(agent, i, lane))
            .collect();
        let all: Vec<usize> = (0..k).collect();
        self.returns_of(agent, lanes, &mut eps, &all);
        let (dp, dv) = (agent.policy_feature_dim(), agent.value_feature_dim());
        let longest = eps.iter().map(Trajectory::len).max().unwrap_or(0);
        let rows = longest.max(self.pad_to.unwrap_or(0));
        let mut policy_phi = vec![0.0f32; k * rows * dp];
        let mut value_phi = vec![0.0f32; k * rows * dv];
        // Padded rows (coefficient 0) repeat an action of the right kind.
        let mut actions = vec![eps[0].actions[0]; k * rows];
        for (i, ep) in eps.iter().enumerate() {
            let n = ep.len();
            policy_phi[i * rows * dp..(i * rows + n) * dp].copy_from_slice(&ep.policy_phi);
            value_phi[i * rows * dv..(i * rows + n) * dv].copy_from_slice(&ep.value_phi);
            actions[i * rows..i * rows + n].copy_from_slice(&ep.actions);
        }
        let v = self.baseline.then(|| agent.values(&value_phi, rows));
        let mut c_theta = vec![0.0f32; k * rows];
        let mut c_w = vec![0.0f32; k * rows];
        for (i, ep) in eps.iter_mut().enumerate() {
            if ep.stopped {
                continue;
            }
            for t in 0..ep.len() {
                // δ ← G − v̂(S_t, w)
                let v_hat = v.as_ref().map(|(_, host)| host[i * rows + t] as f64);
                let delta = v_hat.map_or(ep.g[t], |v_hat| ep.g[t] - v_hat);
                let c = self.gamma_t(lanes[i].gamma, t) * delta;
                ep.tally.update(c, ep.log_probs[t], v_hat.map(|_| delta));
                c_theta[i * rows + t] = c as f32;
                c_w[i * rows + t] = delta as f32;
            }
            if ep.tally.stats.diverged {
                c_theta[i * rows..(i + 1) * rows].fill(0.0);
                c_w[i * rows..(i + 1) * rows].fill(0.0);
            }
        }
        // w ← w + α_w Σ_t δ ∇v̂(S_t, w);  θ ← θ + α_θ Σ_t γ^t δ ∇ln π(A_t|S_t, θ)
        let live: Vec<bool> = eps.iter().map(|ep| !ep.tally.stats.diverged).collect();
        if live.iter().any(|&l| l) {
            let outputs = agent.policy_outputs(&policy_phi, rows);
            agent.ascend(outputs, &actions, &c_theta, v.map(|(v, _)| (v, &c_w[..])), &live);
        }
        eps.into_iter().map(Trajectory::finish).enumerate().collect()
    }

    /// `--update step`: one update of every lane at the next t of its episode (a lane that has
    /// none generates its next episode first).
    fn advance_per_step(&self, agent: &mut Agent, lanes: &mut [Lane]) -> Vec<(usize, EpisodeStats)> {
        let k = lanes.len();
        let mut ended = Vec::new();
        let mut eps: Vec<Trajectory> = Vec::with_capacity(k);
        let mut fresh = Vec::new();
        for (i, lane) in lanes.iter_mut().enumerate() {
            match lane.take_state::<Trajectory>() {
                Some(ep) => eps.push(ep),
                None => {
                    fresh.push(i);
                    eps.push(Self::generate(agent, i, lane));
                }
            }
        }
        self.returns_of(agent, lanes, &mut eps, &fresh);
        let (dp, dv) = (agent.policy_feature_dim(), agent.value_feature_dim());
        let mut policy_phi = vec![0.0f32; k * dp];
        let mut value_phi = vec![0.0f32; k * dv];
        let mut actions: Vec<Action> = eps.iter().map(|ep| ep.actions[0]).collect();
        for (i, ep) in eps.iter().enumerate() {
            if !ep.stopped {
                let t = ep.t;
                policy_phi[i * dp..(i + 1) * dp].copy_from_slice(&ep.policy_phi[t * dp..(t + 1) * dp]);
                value_phi[i * dv..(i + 1) * dv].copy_from_slice(&ep.value_phi[t * dv..(t + 1) * dv]);
                actions[i] = ep.actions[t];
            }
        }
        let v = self.baseline.then(|| agent.values(&value_phi, 1));
        let mut c_theta = vec![0.0f32; k];
        let mut c_w = vec![0.0f32; k];
        let mut moves = vec![false; k];
        for (i, ep) in eps.iter_mut().enumerate() {
            if ep.stopped {
                continue;
            }
            // δ ← G − v̂(S_t, w)
            let t = ep.t;
            let v_hat = v.as_ref().map(|(_, host)| host[i] as f64);
            let delta = v_hat.map_or(ep.g[t], |v_hat| ep.g[t] - v_hat);
            let c = self.gamma_t(lanes[i].gamma, t) * delta;
            ep.tally.update(c, ep.log_probs[t], v_hat.map(|_| delta));
            if ep.tally.stats.diverged {
                ep.stopped = true;
            } else {
                c_theta[i] = c as f32;
                c_w[i] = delta as f32;
                moves[i] = true;
            }
        }
        // w ← w + α_w δ ∇v̂(S_t, w);  θ ← θ + α_θ γ^t δ ∇ln π(A_t|S_t, θ)
        if moves.iter().any(|&m| m) {
            let outputs = agent.policy_outputs(&policy_phi, 1);
            agent.ascend(outputs, &actions, &c_theta, v.map(|(v, _)| (v, &c_w[..])), &moves);
        }
        for (i, (lane, mut ep)) in lanes.iter_mut().zip(eps).enumerate() {
            ep.t += 1;
            if ep.stopped || ep.t == ep.len() {
                ended.push((i, ep.finish()));
            } else {
                lane.keep_state(ep);
            }
        }
        ended
    }
}

impl Learner for Reinforce {
    fn advance(&mut self, agent: &mut Agent, lanes: &mut [Lane]) -> Vec<(usize, EpisodeStats)> {
        match self.update {
            UpdateMode::Episode => self.advance_per_episode(agent, lanes),
            UpdateMode::Step => self.advance_per_step(agent, lanes),
        }
    }
}
