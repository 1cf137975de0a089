//! Act-only episodes: a fixed policy acts until the episode ends, nothing learns. `evaluate`,
//! `render` and the initialisation filter all run their episodes through [`rollout`].

use super::Behaviour;
use crate::env::{Env, Step};
use crate::param::{AnyPolicy, HostPolicy, Policy};
use rand::rngs::StdRng;
use rand::RngExt;

/// A policy ready to act: its features and its host copy (as the learners act).
pub struct Actor<'a> {
    policy: &'a AnyPolicy,
    acting: HostPolicy,
    phi: Vec<f32>,
}

impl<'a> Actor<'a> {
    pub fn new(policy: &'a AnyPolicy) -> Self {
        Actor {
            policy,
            acting: policy.to_host(),
            phi: Vec::new(),
        }
    }

    /// π(·|s) for one observation.
    pub fn probs(&mut self, obs: &[f32]) -> Vec<f32> {
        self.phi.clear();
        self.policy.features(obs, &mut self.phi);
        self.acting.probs(&self.phi)
    }
}

/// The rest of an episode from the state `env` was reset to (the caller resets it with `rng`, so
/// it can look at the first state): `on_step(env, π(·|S_t), A_t, step)` sees every step, after
/// it. Returns the return.
pub fn rollout(
    env: &mut dyn Env,
    actor: &mut Actor,
    behaviour: Behaviour,
    rng: &mut StdRng,
    mut on_step: impl FnMut(&dyn Env, &[f32], usize, &Step),
) -> f64 {
    let mut obs = Vec::with_capacity(env.observation_dim());
    let mut ret = 0.0;
    loop {
        env.observe(&mut obs);
        let probs = actor.probs(&obs);
        let action = behaviour.choose(&probs, rng.random::<f64>());
        let step = env.step(crate::env::Action::Discrete(action));
        ret += step.reward;
        on_step(&*env, &probs, action, &step);
        if step.terminated || step.truncated {
            return ret;
        }
    }
}
