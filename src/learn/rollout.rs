//! Act-only episodes: a fixed policy acts until the episode ends, nothing learns. `evaluate`,
//! `render` and the initialisation filter all run their episodes through [`rollout`].

use super::{Behaviour, Pi};
use crate::env::{Action, Env, Normalization, Step};
use crate::param::{AnyPolicy, Distribution, HostPolicy, Policy};
use rand::rngs::StdRng;

/// A policy ready to act: its features and its host copy (as the learners act).
pub struct Actor<'a> {
    policy: &'a AnyPolicy,
    acting: HostPolicy,
    distribution: Distribution,
    phi: Vec<f32>,
    /// A normalised run's statistics, frozen, and the observation they standardise.
    normalization: Option<(Normalization, Vec<f32>)>,
}

impl<'a> Actor<'a> {
    /// The policy whose outputs parameterise `distribution`.
    pub fn new(policy: &'a AnyPolicy, distribution: Distribution) -> Self {
        Actor {
            policy,
            acting: policy.to_host(),
            distribution,
            phi: Vec::new(),
            normalization: None,
        }
    }

    /// A policy trained on normalised observations sees each one standardised by these
    /// statistics, which stay as they are (as Stable-Baselines3 evaluates a `VecNormalize` run).
    pub fn normalized(mut self, normalization: Option<&Normalization>) -> Self {
        self.normalization = normalization.map(|n| (n.clone(), Vec::new()));
        self
    }

    /// π(·|s) for one observation.
    pub fn pi(&mut self, obs: &[f32]) -> Pi {
        self.phi.clear();
        let obs = match &mut self.normalization {
            Some((stats, seen)) => {
                seen.resize(obs.len(), 0.0);
                stats.normalize_obs(obs, seen);
                &seen[..]
            }
            None => obs,
        };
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::env::normalize::Normalizer;
    use crate::param::{Activation, Hidden, Init, MlpSpec, ModelSpec, PolicySpec, ValueSpec};

    /// A normalised actor's π of an observation is the plain actor's π of that observation
    /// standardised by the frozen statistics.
    #[test]
    fn a_normalized_actor_sees_standardised_observations() {
        let device = crate::backend::Backend::Ndarray.device();
        let spec = ModelSpec {
            obs_dim: 4,
            n_actions: 2,
            distribution: Distribution::Softmax,
            log_std: Default::default(),
            policy: PolicySpec::Mlp(MlpSpec {
                hidden: Hidden(vec![8]),
                init: Init::Orthogonal,
                activation: Activation::Tanh,
            }),
            value: ValueSpec::None,
        };
        let policy = spec.policy(Some(&mut crate::rng::stream(1, crate::rng::Stream::Init, 0)), &device);
        let mut normalizer = Normalizer::new(4, 2, 0.99);
        let mut seen = [0.0f32; 8];
        normalizer.observe(&[0.1, 2.0, -0.3, 4.0, 0.5, -1.0, 0.2, 3.0], &mut seen);
        let stats = normalizer.stats.clone();
        let raw = [0.3f32, 1.0, 0.0, -2.0];
        let mut standardised = [0.0f32; 4];
        stats.normalize_obs(&raw, &mut standardised);
        let mut normal = Actor::new(&policy, Distribution::Softmax).normalized(Some(&stats));
        let mut plain = Actor::new(&policy, Distribution::Softmax);
        assert_eq!(normal.pi(&raw), plain.pi(&standardised));
        assert_ne!(plain.pi(&raw), plain.pi(&standardised));
    }
}
