//! Act-only episodes: a fixed policy acts until the episode ends, nothing learns. `evaluate`,
//! `render` and the initialisation filter all run their episodes through [`rollout`].

use super::{Behaviour, Pi};
use crate::env::{Action, Env, Step};
use crate::param::{AnyPolicy, Distribution, HostPolicy, Policy};
use rand::rngs::StdRng;

/// A policy ready to act: its features and its host copy (as the learners act).
pub struct Actor<'a> {
    policy: &'a AnyPolicy,
    acting: HostPolicy,
    distribution: Distribution,
    phi: Vec<f32>,
}

impl<'a> Actor<'a> {
    /// The policy whose outputs parameterise `distribution`.
    pub fn new(policy: &'a AnyPolicy, distribution: Distribution) -> Self {
        Actor {
            policy,
            acting: policy.to_host(),
            distribution,
            phi: Vec::new(),
        }
    }

    /// π(·|s) for one observation.
    pub fn pi(&mut self, obs: &[f32]) -> Pi {
        self.phi.clear();
        self.policy.features(obs, &mut self.phi);
        Pi::of(self.distribution, &self.acting.outputs(&self.phi), None)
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
    mut on_step: impl FnMut(&dyn Env, &Pi, Action, &Step),
) -> f64 {
    let mut obs = Vec::with_capacity(env.observation_dim());
    let mut ret = 0.0;
    loop {
        env.observe(&mut obs);
        let pi = actor.pi(&obs);
        let action = pi.choose(&behaviour, rng);
        let step = env.step(action);
        ret += step.reward;
        on_step(&*env, &pi, action, &step);
        if step.terminated || step.truncated {
            return ret;
        }
    }
}
