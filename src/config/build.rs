//! What a config builds: the model spec (and so the modules), the learner, the agent's policy
//! form and the behaviour it acts with.

use super::study::facts;
use super::{Algo, ParamKind, PolicyFeatures, RunConfig, ValueInput, FLEX_EXACT_ROWS};
use crate::backend::Backend;
use crate::learn::{ActorCritic, Behaviour, Learner, PolicyForm, Reinforce};
use crate::param::{FourierBasis, Init, MlpSpec, ModelSpec, PolicySpec, ValueSpec};

impl RunConfig {
    pub fn model_spec(&self) -> ModelSpec {
        let env = self.env.make(1);
        let policy = match self.policy {
            ParamKind::Mlp => PolicySpec::Mlp(MlpSpec::one_layer(self.hidden(), self.network_init())),
            ParamKind::Linear => PolicySpec::Linear {
                bias: self.policy_features() == PolicyFeatures::ObsBias,
                theta0: self
                    .initial_theta
                    .as_ref()
                    .map(|t| t.iter().map(|&x| x as f32).collect()),
                basis: (self.policy_features() == PolicyFeatures::Fourier).then(|| self.basis()),
            },
        };
        let value = match self.value {
            None => ValueSpec::None,
            Some(ParamKind::Mlp) => ValueSpec::Mlp(MlpSpec::one_layer(self.hidden(), self.network_init())),
            Some(ParamKind::Linear) => ValueSpec::Fourier(self.basis()),
        };
        ModelSpec {
            obs_dim: env.observation_dim(),
            n_actions: env.n_actions(),
            distribution: self.distribution,
            policy,
            value,
        }
    }

    /// The Fourier basis of the linear value and of a `--policy-features fourier` policy.
    pub(super) fn basis(&self) -> FourierBasis {
        let from_zero = self.study.study_fourier;
        let (angle_pairs, lower, upper) = match self.value_input() {
            ValueInput::Obs if from_zero => {
                let (lower, upper) = facts::observation_space(self.env);
                (Vec::new(), lower, upper)
            }
            ValueInput::Obs => {
                let (lower, upper) = self.env.observation_bounds();
                (Vec::new(), lower, upper)
            }
            ValueInput::State => self.env.state_input(),
        };
        FourierBasis {
            order: self.fourier_order(),
            lower,
            upper,
            coupling: self.fourier_basis(),
            angle_pairs,
            from_zero,
        }
    }

    /// How the networks start: Xavier-uniform with zero biases, or PyTorch's default.
    fn network_init(&self) -> Init {
        if self.study.torch_init {
            Init::Torch
        } else {
            Init::Xavier
        }
    }

    /// What the policy's outputs parameterise and the floor on π, for the agent.
    pub fn policy_form(&self) -> PolicyForm {
        PolicyForm {
            distribution: self.distribution,
            pi_floor: self.pi_floor,
        }
    }

    pub fn behaviour(&self) -> Behaviour {
        Behaviour {
            confidence_threshold: self.confidence_threshold,
            greedy: false,
        }
    }

    /// The one place an algorithm is chosen: the learner this config trains with.
    pub fn learner(&self) -> Box<dyn Learner> {
        match self.algo {
            Algo::Reinforce => Box::new(self.reinforce()),
            Algo::ActorCritic => Box::new(ActorCritic {
                study: self.study.code(),
                lambda_theta: self.lambda_theta.unwrap_or(0.0),
                lambda_w: self.lambda_w.unwrap_or(0.0),
            }),
        }
    }

    pub fn reinforce(&self) -> Reinforce {
        Reinforce {
            baseline: self.has_value(),
            update: self.update(),
            truncation: self.truncation(),
            gamma_t: self.gamma_t(),
            study: self.study.code(),
            pad_to: (self.backend == Backend::Flex && self.max_steps > FLEX_EXACT_ROWS).then_some(self.max_steps),
        }
    }
}
