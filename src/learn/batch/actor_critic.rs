//! One-step actor-critic (Algorithm 2) for K lanes at once: every tick, every lane takes one step
//! and makes its one update; a lane whose episode ended starts its next one on the following tick.
//!
//! ```text
//! for every lane:  A ~ π(·|S, θ_k);  take A, observe R, S'
//!                  δ_k ← R + γ v̂(S', w_k) − v̂(S, w_k)        (v̂(S') = 0 only if S' is terminal)
//! one step on Σ_k [δ_k v̂(S, w_k) + I_k δ_k ln π(A|S, θ_k)]   (run k's terms move only θ_k, w_k)
//! for every lane:  I_k ← γ I_k;  S ← S'
//! ```

use super::{BatchAgent, BatchLearner, Lane};
use crate::learn::{ActorCritic, EpisodeStats, Tally};
use rand::RngExt;

pub struct BatchActorCritic(pub ActorCritic);

impl BatchLearner for BatchActorCritic {
    fn advance(&mut self, agent: &mut BatchAgent, lanes: &mut [Lane]) -> Vec<(usize, EpisodeStats)> {
        let ActorCritic { gamma, behaviour } = self.0.clone();
        let k = lanes.len();
        let mut policy_phi = Vec::new();
        for lane in lanes.iter_mut() {
            if !lane.in_episode {
                lane.env.reset(&mut lane.rng);
                lane.env.observe(&mut lane.obs);
                lane.s_phi.clear();
                agent.value().features(&lane.obs, &mut lane.s_phi);
                lane.tally = Tally::default();
                lane.i_factor = 1.0;
                lane.in_episode = true;
            }
            agent.policy().features(&lane.obs, &mut policy_phi);
        }
        // The update's policy forward pass, taken before the step: its softmax acts.
        let logits = agent.policy_logits(&policy_phi, 1);
        let n_actions = logits.host.len() / k;
        let probs: Vec<f32> = (0..k).flat_map(|i| logits.probs(i)).collect();

        let mut actions = Vec::with_capacity(k);
        let mut steps = Vec::with_capacity(k);
        // Value features of [S; S'] for every lane: one forward for all of them.
        let mut value_phi = Vec::new();
        for (i, lane) in lanes.iter_mut().enumerate() {
            let p = &probs[i * n_actions..(i + 1) * n_actions];
            let action = behaviour.choose(p, lane.rng.random::<f64>());
            let step = lane.env.step(action);
            lane.env.observe(&mut lane.next_obs);
            lane.tally.act(p, action, step.reward);
            // S' of this step is S of the next: its features are computed once.
            lane.next_phi.clear();
            agent.value().features(&lane.next_obs, &mut lane.next_phi);
            value_phi.extend_from_slice(&lane.s_phi);
            value_phi.extend_from_slice(&lane.next_phi);
            actions.push(action);
            steps.push(step);
        }
        let (v, v_host) = agent.values(&value_phi, 2);

        let mut c_theta = Vec::with_capacity(k);
        let mut c_w = Vec::with_capacity(2 * k);
        for (i, lane) in lanes.iter_mut().enumerate() {
            let step = &steps[i];
            let v_next = if step.terminated { 0.0 } else { v_host[2 * i + 1] as f64 };
            let delta = step.reward + gamma * v_next - v_host[2 * i] as f64;
            let c = lane.i_factor * delta;
            let p = probs[i * n_actions + actions[i]];
            lane.tally.update(c, (p as f64).ln(), delta);
            if lane.tally.stats.diverged {
                // The run ends here, unchanged by this step, as it would alone.
                c_theta.push(0.0);
                c_w.extend([0.0, 0.0]);
            } else {
                c_theta.push(c as f32);
                c_w.extend([delta as f32, 0.0]);
            }
        }
        // S' gets no gradient (coefficient 0): semi-gradient TD.
        agent.ascend(logits, &actions, &c_theta, v, &c_w);

        let mut ended = Vec::new();
        for (i, lane) in lanes.iter_mut().enumerate() {
            let step = &steps[i];
            lane.i_factor *= gamma;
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
