//! One-step actor-critic (the study's Algorithm 2; Sutton & Barto §13.5), for every lane.
//!
//! ```text
//! S ← first state; I ← 1
//! while S is not terminal (and the time limit has not cut the episode):
//!     A ~ π(·|S, θ);  take A, observe R, S'
//!     δ ← R + γ v̂(S', w) − v̂(S, w)          (v̂(S', w) = 0 only if S' is terminal)
//!     w ← w + α_w δ ∇v̂(S, w)
//!     θ ← θ + α_θ I δ ∇ln π(A|S, θ)
//!     I ← γ I;  S ← S'
//! ```
//!
//! One call of [`Learner::advance`] is one pass of the loop in every lane: each lane takes one
//! step and makes its one update (one update on the sum of the lanes' terms; lane k's terms move
//! only θ_k and w_k), and a lane whose episode ended starts its next one on the following call.

use super::{Agent, EpisodeStats, Lane, Learner, Tally};
use rand::RngExt;

#[derive(Clone, Copy, Debug, Default)]
pub struct ActorCritic {
    /// The study's slip: the critic descends +δ·v̂(S), w ← w − α_w δ ∇v̂(S, w).
    pub flipped_critic: bool,
}

/// One lane's episode in progress.
struct Episode {
    obs: Vec<f32>,
    next_obs: Vec<f32>,
    /// Value features of S and S' (S' of one step is S of the next: a Fourier basis is dozens
    /// of cosines, computed once).
    s_phi: Vec<f32>,
    next_phi: Vec<f32>,
    tally: Tally,
    /// I = γ^t.
    i_factor: f64,
}

impl Learner for ActorCritic {
    fn advance(&mut self, agent: &mut Agent, lanes: &mut [Lane]) -> Vec<(usize, EpisodeStats)> {
        let k = lanes.len();
        let mut policy_phi = Vec::new();
        let mut eps: Vec<Episode> = Vec::with_capacity(k);
        for lane in lanes.iter_mut() {
            let ep = lane.take_state().unwrap_or_else(|| {
                // S ← first state; I ← 1
                let mut ep = Episode {
                    obs: Vec::new(),
                    next_obs: Vec::new(),
                    s_phi: Vec::new(),
                    next_phi: Vec::new(),
                    tally: Tally::default(),
                    i_factor: 1.0,
                };
                lane.env.reset(&mut lane.rng);
                lane.env.observe(&mut ep.obs);
                agent.value_features(&ep.obs, &mut ep.s_phi);
                ep
            });
            agent.policy_features(&ep.obs, &mut policy_phi);
            eps.push(ep);
        }
        // The update's policy forward pass, taken before the step: its softmax acts.
        let logits = agent.policy_logits(&policy_phi, 1);
        let n_actions = logits.n_actions;
        let probs: Vec<f32> = (0..k).flat_map(|i| logits.probs(i)).collect();

        // A ~ π(·|S, θ); take A, observe R, S'
        let mut actions = Vec::with_capacity(k);
        let mut steps = Vec::with_capacity(k);
        // Value features of [S; S'] for every lane: one forward for all of them.
        let mut value_phi = Vec::new();
        for (i, (lane, ep)) in lanes.iter_mut().zip(eps.iter_mut()).enumerate() {
            let p = &probs[i * n_actions..(i + 1) * n_actions];
            let action = lane.behaviour.choose(p, lane.rng.random::<f64>());
            let step = lane.env.step(action);
            lane.env.observe(&mut ep.next_obs);
            ep.tally.act(p, action, step.reward);
            ep.next_phi.clear();
            agent.value_features(&ep.next_obs, &mut ep.next_phi);
            value_phi.extend_from_slice(&ep.s_phi);
            value_phi.extend_from_slice(&ep.next_phi);
            actions.push(action);
            steps.push(step);
        }
        let (v, v_host) = agent.values(&value_phi, 2);

        // δ ← R + γ v̂(S', w) − v̂(S, w)
        let mut c_theta = Vec::with_capacity(k);
        let mut c_w = Vec::with_capacity(2 * k);
        let mut moves = vec![false; k];
        for (i, (lane, ep)) in lanes.iter().zip(eps.iter_mut()).enumerate() {
            let step = &steps[i];
            let v_next = if step.terminated { 0.0 } else { v_host[2 * i + 1] as f64 };
            let delta = step.reward + lane.gamma * v_next - v_host[2 * i] as f64;
            let c = ep.i_factor * delta;
            let p = probs[i * n_actions + actions[i]];
            ep.tally.update(c, (p as f64).ln(), Some(delta));
            if ep.tally.stats.diverged {
                // The run ends here, unchanged by this step.
                c_theta.push(0.0);
                c_w.extend([0.0, 0.0]);
            } else {
                let c_v = if self.flipped_critic { -delta } else { delta };
                c_theta.push(c as f32);
                c_w.extend([c_v as f32, 0.0]);
                moves[i] = true;
            }
        }
        // w ← w + α_w δ ∇v̂(S, w);  θ ← θ + α_θ I δ ∇ln π(A|S, θ).
        // S' gets no gradient (coefficient 0): semi-gradient TD.
        if moves.iter().any(|&m| m) {
            if lanes.iter().any(|l| l.cosine_period.is_some()) {
                agent.scale_rates_once(lanes.iter().map(Lane::rate_scale).collect());
            }
            agent.ascend(logits, &actions, &c_theta, Some((v, &c_w)), &moves);
        }
        for lane in lanes.iter_mut() {
            lane.steps += 1;
        }

        // I ← γ I;  S ← S'
        let mut ended = Vec::new();
        for (i, (lane, mut ep)) in lanes.iter_mut().zip(eps).enumerate() {
            let step = &steps[i];
            ep.i_factor *= lane.gamma;
            if step.terminated || step.truncated || ep.tally.stats.diverged {
                ended.push((i, ep.tally.finish(step.terminated, step.truncated)));
            } else {
                std::mem::swap(&mut ep.obs, &mut ep.next_obs);
                std::mem::swap(&mut ep.s_phi, &mut ep.next_phi);
                lane.keep_state(ep);
            }
        }
        ended
    }
}
