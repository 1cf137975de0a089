//! What a config builds: the model spec (and so the modules), the learner, the agent's policy
//! form and the behaviour it acts with.

use super::sections::{Features, Fourier, Network, PolicyParam, ValueParam};
use super::study::facts;
use super::Algorithm;
use super::{RunConfig, ValueInput, FLEX_EXACT_ROWS};
use crate::backend::Backend;
use crate::env::EnvKind;
use crate::learn::{Behaviour, Learner, PolicyForm, Reinforce, Truncation, UpdateMode};
use crate::param::{FourierBasis, Init, MlpSpec, ModelSpec, PolicySpec, ValueSpec};

/// The Fourier basis `fourier` describes on `env` (the study's scaling with `study_fourier`); a
/// constant basis (`None`: no varying input) is the constant feature alone.
pub(super) fn basis(env: EnvKind, fourier: Option<Fourier>, study_fourier: bool) -> FourierBasis {
    let fourier = fourier.unwrap_or(Fourier {
        order: super::DEFAULT_FOURIER_ORDER,
        coupling: Default::default(),
        input: ValueInput::Obs,
    });
    let (angle_pairs, lower, upper) = match fourier.input {
        ValueInput::Obs if study_fourier => {
            let (lower, upper) = facts::observation_space(env);
            (Vec::new(), lower, upper)
        }
        ValueInput::Obs => {
            let (lower, upper) = env.observation_bounds();
            (Vec::new(), lower, upper)
        }
        ValueInput::State => env.state_input(),
    };
    FourierBasis {
        order: fourier.order,
        lower,
        upper,
        coupling: fourier.coupling,
        angle_pairs,
        from_zero: study_fourier,
    }
}

/// How many varying inputs a basis reading `input` on `env` has (0: the basis is a constant).
pub(super) fn basis_inputs(env: EnvKind, input: ValueInput, study_fourier: bool) -> usize {
    let fourier = Fourier {
        order: 1,
        coupling: Default::default(),
        input,
    };
    basis(env, Some(fourier), study_fourier).inputs()
}

impl RunConfig {
    pub fn model_spec(&self) -> ModelSpec {
        let env = self.env.make(1);
        let network = |net: &Network| MlpSpec {
            hidden: net.hidden.clone(),
            init: self.network_init(net),
            activation: net.activation,
        };
        let policy = match &self.policy {
            PolicyParam::Mlp(net) => PolicySpec::Mlp(network(net)),
            PolicyParam::Linear {
                features,
                initial_theta,
            } => PolicySpec::Linear {
                bias: *features == Features::ObsBias,
                theta0: initial_theta.as_ref().map(|t| t.iter().map(|&x| x as f32).collect()),
                basis: match features {
                    Features::Fourier(fourier) => Some(self.basis(*fourier)),
                    Features::Obs | Features::ObsBias => None,
                },
            },
        };
        let value = match self.value.as_ref().map(|v| &v.param) {
            None => ValueSpec::None,
            Some(ValueParam::Mlp(net)) => ValueSpec::Mlp(network(net)),
            Some(ValueParam::Linear { fourier }) => ValueSpec::Fourier(self.basis(*fourier)),
        };
        ModelSpec {
            obs_dim: env.observation_dim(),
            n_actions: env.n_actions(),
            distribution: self.distribution,
            log_std: self.log_std,
            policy,
            value,
        }
    }

    /// The Fourier basis `fourier` describes for this run.
    pub fn basis(&self, fourier: Option<Fourier>) -> FourierBasis {
        basis(self.env, fourier, self.study.study_fourier)
    }

    /// How a network starts: as its section says, or PyTorch's default under the study's
    /// `torch-init`.
    fn network_init(&self, net: &Network) -> Init {
        if self.study.torch_init {
            Init::Torch
        } else {
            net.init
        }
    }

    /// What the policy's outputs parameterise and the floor on π, for the agent.
    pub fn policy_form(&self) -> PolicyForm {
        PolicyForm {
            distribution: self.distribution,
            pi_floor: self.pi_floor,
            log_std: self.log_std,
        }
    }

    pub fn behaviour(&self) -> Behaviour {
        Behaviour {
            confidence_threshold: self.confidence_threshold,
            greedy: false,
        }
    }

    /// The learner this config trains with (its algorithm's registration builds it).
    pub fn learner(&self) -> Box<dyn Learner> {
        self.algo.learner(self)
    }

    /// The REINFORCE learner of a REINFORCE config.
    pub fn reinforce(&self) -> Option<Reinforce> {
        match self.algo {
            Algorithm::Reinforce {
                update,
                truncation,
                gamma_t,
            } => Some(self.reinforce_with(update, truncation, gamma_t)),
            _ => None,
        }
    }

    pub(super) fn reinforce_with(&self, update: UpdateMode, truncation: Truncation, gamma_t: bool) -> Reinforce {
        Reinforce {
            baseline: self.value.is_some(),
            update,
            truncation,
            gamma_t,
            study: self.study.code(),
            pad_to: (self.backend == Backend::Flex && self.max_steps > FLEX_EXACT_ROWS).then_some(self.max_steps),
        }
    }
}
