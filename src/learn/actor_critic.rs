//! One-step actor-critic (the study's Algorithm 2; Sutton & Barto §13.5).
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

use super::{Agent, Behaviour, EpisodeStats, Learner, Tally};
use crate::env::Env;
use crate::param::{Policy, Value};
use rand::rngs::StdRng;
use rand::RngExt;

#[derive(Clone, Debug)]
pub struct ActorCritic {
    pub gamma: f64,
    pub behaviour: Behaviour,
}

impl<P: Policy, V: Value> Learner<P, V> for ActorCritic {
    fn episode(&mut self, agent: &mut Agent<P, V>, env: &mut dyn Env, rng: &mut StdRng) -> EpisodeStats {
        let mut tally = Tally::default();
        let mut obs = Vec::with_capacity(env.observation_dim());
        let mut next_obs = Vec::with_capacity(env.observation_dim());
        let mut policy_phi = Vec::new();
        // Value features of [S; S'], one forward for both; S' of one step is S of the next, so
        // its features (a Fourier basis is dozens of cosines) are computed once.
        let mut value_phi = Vec::new();
        let (mut s_phi, mut next_phi) = (Vec::new(), Vec::new());
        let mut i_factor = 1.0f64;
        env.reset(rng);
        env.observe(&mut obs);
        agent.value().features(&obs, &mut s_phi);
        loop {
            policy_phi.clear();
            agent.policy().features(&obs, &mut policy_phi);
            // The update's policy forward pass, taken before the step: its softmax acts.
            let logits = agent.policy_logits(&policy_phi, 1);
            let probs = logits.probs(0);
            let action = self.behaviour.choose(&probs, rng.random::<f64>());
            let step = env.step(action);
            env.observe(&mut next_obs);
            tally.act(&probs, action, step.reward);

            next_phi.clear();
            agent.value().features(&next_obs, &mut next_phi);
            value_phi.clear();
            value_phi.extend_from_slice(&s_phi);
            value_phi.extend_from_slice(&next_phi);
            let (v, v_host) = agent.values(&value_phi, 2);
            let v_next = if step.terminated { 0.0 } else { v_host[1] as f64 };
            let delta = step.reward + self.gamma * v_next - v_host[0] as f64;
            let c = i_factor * delta;
            tally.update(c, (probs[action] as f64).ln(), delta);
            if tally.stats.diverged {
                return tally.finish(step.terminated, step.truncated);
            }
            // S' gets no gradient (coefficient 0): semi-gradient TD.
            agent.ascend(logits, &[action], &[c as f32], v, &[delta as f32, 0.0]);
            i_factor *= self.gamma;
            if step.terminated || step.truncated {
                return tally.finish(step.terminated, step.truncated);
            }
            std::mem::swap(&mut obs, &mut next_obs);
            std::mem::swap(&mut s_phi, &mut next_phi);
        }
    }
}
