//! REINFORCE with baseline (Algorithm 1) for K lanes at once: every lane generates one episode
//! (acting in lock-step; a lane whose episode ended waits), then the lanes update together. Time
//! is padded to the longest episode (or to `pad_to`); padded rows have coefficient 0.
//!
//! ```text
//! for every lane: generate S_0, A_0, R_1, …, S_{T_k−1}, A_{T_k−1}, R_{T_k} following π(·|·, θ_k)
//! --update episode:  one step on Σ_k Σ_{t<T_k} [δ_kt v̂(S_t, w_k) + γ^t δ_kt ln π(A_t|S_t, θ_k)]
//! --update step:     for t = 0 … max T_k − 1: one step on the lanes' terms at t (δ with current w_k)
//! ```

use super::{BatchAgent, BatchLearner, Lane};
use crate::learn::reinforce::Trajectory;
use crate::learn::{returns, EpisodeStats, Reinforce, Tally, Truncation, UpdateMode};
use rand::RngExt;

pub struct BatchReinforce(pub Reinforce);

/// One lane's generated episode, its tally, and whether it still updates.
#[derive(Default)]
struct LaneEpisode {
    tr: Trajectory,
    tally: Tally,
    /// No update for this lane any more (it diverged).
    stopped: bool,
}

impl BatchReinforce {
    fn generate(&self, agent: &mut BatchAgent, lanes: &mut [Lane]) -> Vec<LaneEpisode> {
        let k = lanes.len();
        let dp = agent.policy().feature_dim();
        let mut eps: Vec<LaneEpisode> = (0..k).map(|_| LaneEpisode::default()).collect();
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
                agent.policy().features(&lane.obs, &mut phi);
            }
            let probs = agent.action_probs(&phi);
            let n_actions = probs.len() / k;
            for (i, lane) in lanes.iter_mut().enumerate() {
                if !acting[i] {
                    continue;
                }
                let ep = &mut eps[i];
                let p = &probs[i * n_actions..(i + 1) * n_actions];
                let action = self.0.behaviour.choose(p, lane.rng.random::<f64>());
                let step = lane.env.step(action);
                ep.tally.act(p, action, step.reward);
                ep.tr.policy_phi.extend_from_slice(&phi[i * dp..(i + 1) * dp]);
                agent.value().features(&lane.obs, &mut ep.tr.value_phi);
                ep.tr.actions.push(action);
                ep.tr.rewards.push(step.reward);
                ep.tr.log_probs.push((p[action] as f64).ln());
                if step.terminated || step.truncated || ep.tally.stats.diverged {
                    ep.tr.terminated = step.terminated;
                    ep.tr.truncated = step.truncated;
                    ep.stopped = ep.tally.stats.diverged;
                    lane.env.observe(&mut ep.tr.last_obs);
                    acting[i] = false;
                }
            }
        }
        eps
    }

    /// G_t of every lane (with the partial-episode bootstrap where it applies).
    fn lane_returns(&self, agent: &mut BatchAgent, eps: &[LaneEpisode]) -> Vec<Vec<f64>> {
        let needs_bootstrap = |ep: &LaneEpisode| {
            self.0.truncation == Truncation::Bootstrap && ep.tr.truncated && !ep.tr.terminated && !ep.stopped
        };
        let bootstrap = if eps.iter().any(needs_bootstrap) {
            let mut phi = Vec::new();
            for ep in eps {
                agent.value().features(&ep.tr.last_obs, &mut phi);
            }
            agent.values_untracked(&phi)
        } else {
            vec![0.0; eps.len()]
        };
        eps.iter()
            .zip(bootstrap)
            .map(|(ep, b)| {
                let b = if needs_bootstrap(ep) { b as f64 } else { 0.0 };
                returns(&ep.tr.rewards, self.0.gamma, b)
            })
            .collect()
    }

    fn gamma_t(&self, t: usize) -> f64 {
        if self.0.gamma_t {
            self.0.gamma.powi(t as i32)
        } else {
            1.0
        }
    }
}

impl BatchLearner for BatchReinforce {
    fn advance(&mut self, agent: &mut BatchAgent, lanes: &mut [Lane]) -> Vec<(usize, EpisodeStats)> {
        let k = lanes.len();
        let mut eps = self.generate(agent, lanes);
        let g = self.lane_returns(agent, &eps);
        let dp = agent.policy().feature_dim();
        let dv = agent.value().feature_dim();
        let longest = eps.iter().map(|ep| ep.tr.actions.len()).max().unwrap_or(0);
        match self.0.update {
            UpdateMode::Episode => {
                let rows = longest.max(self.0.pad_to.unwrap_or(0));
                let mut policy_phi = vec![0.0f32; k * rows * dp];
                let mut value_phi = vec![0.0f32; k * rows * dv];
                let mut actions = vec![0usize; k * rows];
                for (i, ep) in eps.iter().enumerate() {
                    let n = ep.tr.actions.len();
                    policy_phi[i * rows * dp..(i * rows + n) * dp].copy_from_slice(&ep.tr.policy_phi);
                    value_phi[i * rows * dv..(i * rows + n) * dv].copy_from_slice(&ep.tr.value_phi);
                    actions[i * rows..i * rows + n].copy_from_slice(&ep.tr.actions);
                }
                let (v, v_host) = agent.values(&value_phi, rows);
                let mut c_theta = vec![0.0f32; k * rows];
                let mut c_w = vec![0.0f32; k * rows];
                for (i, ep) in eps.iter_mut().enumerate() {
                    if ep.stopped {
                        continue;
                    }
                    for t in 0..ep.tr.actions.len() {
                        let delta = g[i][t] - v_host[i * rows + t] as f64;
                        let c = self.gamma_t(t) * delta;
                        ep.tally.update(c, ep.tr.log_probs[t], delta);
                        c_theta[i * rows + t] = c as f32;
                        c_w[i * rows + t] = delta as f32;
                    }
                    if ep.tally.stats.diverged {
                        c_theta[i * rows..(i + 1) * rows].fill(0.0);
                        c_w[i * rows..(i + 1) * rows].fill(0.0);
                    }
                }
                if eps.iter().any(|ep| !ep.tally.stats.diverged) {
                    let logits = agent.policy_logits(&policy_phi, rows);
                    agent.ascend(logits, &actions, &c_theta, v, &c_w);
                }
            }
            UpdateMode::Step => {
                for t in 0..longest {
                    let live = |ep: &LaneEpisode| !ep.stopped && t < ep.tr.actions.len();
                    if !eps.iter().any(live) {
                        break;
                    }
                    let mut policy_phi = vec![0.0f32; k * dp];
                    let mut value_phi = vec![0.0f32; k * dv];
                    let mut actions = vec![0usize; k];
                    for (i, ep) in eps.iter().enumerate() {
                        if live(ep) {
                            policy_phi[i * dp..(i + 1) * dp].copy_from_slice(&ep.tr.policy_phi[t * dp..(t + 1) * dp]);
                            value_phi[i * dv..(i + 1) * dv].copy_from_slice(&ep.tr.value_phi[t * dv..(t + 1) * dv]);
                            actions[i] = ep.tr.actions[t];
                        }
                    }
                    let (v, v_host) = agent.values(&value_phi, 1);
                    let mut c_theta = vec![0.0f32; k];
                    let mut c_w = vec![0.0f32; k];
                    for (i, ep) in eps.iter_mut().enumerate() {
                        if !live(ep) {
                            continue;
                        }
                        let delta = g[i][t] - v_host[i] as f64;
                        let c = self.gamma_t(t) * delta;
                        ep.tally.update(c, ep.tr.log_probs[t], delta);
                        if ep.tally.stats.diverged {
                            ep.stopped = true;
                        } else {
                            c_theta[i] = c as f32;
                            c_w[i] = delta as f32;
                        }
                    }
                    let logits = agent.policy_logits(&policy_phi, 1);
                    agent.ascend(logits, &actions, &c_theta, v, &c_w);
                }
            }
        }
        eps.into_iter()
            .enumerate()
            .map(|(i, ep)| (i, ep.tally.finish(ep.tr.terminated, ep.tr.truncated)))
            .collect()
    }
}
