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
pub struct ActorCritic;

impl Learner for ActorCritic {
    fn advance(&mut self, agent: &mut Agent, lanes: &mut [Lane]) -> Vec<(usize, EpisodeStats)> {
        let k = lanes.len();
        let mut policy_phi = Vec::new();
        for lane in lanes.iter_mut() {
            if !lane.in_episode {
                // S ← first state; I ← 1
                lane.env.reset(&mut lane.rng);
                lane.env.observe(&mut lane.obs);
                lane.s_phi.clear();
                agent.value_features(&lane.obs, &mut lane.s_phi);
                lane.tally = Tally::default();
                lane.i_factor = 1.0;
                lane.in_episode = true;
            }
            agent.policy_features(&lane.obs, &mut policy_phi);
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
        for (i, lane) in lanes.iter_mut().enumerate() {
            let p = &probs[i * n_actions..(i + 1) * n_actions];
            let action = lane.behaviour.choose(p, lane.rng.random::<f64>());
            let step = lane.env.step(action);
            lane.env.observe(&mut lane.next_obs);
            lane.tally.act(p, action, step.reward);
            // S' of this step is S of the next: its features (a Fourier basis is dozens of
            // cosines) are computed once.
            lane.next_phi.clear();
            agent.value_features(&lane.next_obs, &mut lane.next_phi);
            value_phi.extend_from_slice(&lane.s_phi);
            value_phi.extend_from_slice(&lane.next_phi);
            actions.push(action);
            steps.push(step);
        }
        let (v, v_host) = agent.values(&value_phi, 2);

        // δ ← R + γ v̂(S', w) − v̂(S, w)
        let mut c_theta = Vec::with_capacity(k);
        let mut c_w = Vec::with_capacity(2 * k);
        let mut moves = vec![false; k];
        for (i, lane) in lanes.iter_mut().enumerate() {
            let step = &steps[i];
            let v_next = if step.terminated { 0.0 } else { v_host[2 * i + 1] as f64 };
            let delta = step.reward + lane.gamma * v_next - v_host[2 * i] as f64;
            let c = lane.i_factor * delta;
            let p = probs[i * n_actions + actions[i]];
            lane.tally.update(c, (p as f64).ln(), delta);
            if lane.tally.stats.diverged {
                // The run ends here, unchanged by this step.
                c_theta.push(0.0);
                c_w.extend([0.0, 0.0]);
            } else {
                c_theta.push(c as f32);
                c_w.extend([delta as f32, 0.0]);
                moves[i] = true;
            }
        }
        // w ← w + α_w δ ∇v̂(S, w);  θ ← θ + α_θ I δ ∇ln π(A|S, θ).
        // S' gets no gradient (coefficient 0): semi-gradient TD.
        if moves.iter().any(|&m| m) {
            agent.ascend(logits, &actions, &c_theta, v, &c_w, &moves);
        }

        // I ← γ I;  S ← S'
        let mut ended = Vec::new();
        for (i, lane) in lanes.iter_mut().enumerate() {
            let step = &steps[i];
            lane.i_factor *= lane.gamma;
            if step.terminated || step.truncated || lane.tally.stats.diverged {
                let tally = std::mem::take(&mut lane.tally);
                ended.push((i, tally.finish(step.terminated, step.truncated)));
                lane.in_episode = false;
            } else {
                std::mem::swap(&mut lane.obs, &mut lane.next_obs);
                std::mem::swap(&mut lane.s_phi, &mut lane.next_phi);
            }
        }
        ended
    }
}
