//! The settings as given: by the command line, or by a `config.json` written before the
//! configuration had sections (the layout that file had, kept to read it). Every setting may be
//! present whether or not it applies; [`Given::resolve`] checks what was given and keeps what
//! applies, in the sections of a [`RunConfig`].

use super::sections::{Algorithm, Features, Fourier, InitFilter, Network, PolicyParam, ValueParam, ValueSettings};
use super::validate::{check_fourier_order, check_hidden, out_of_range};
use super::{Algo, ConfigError, ParamKind, PolicyFeatures, RunConfig, Study, ValueInput, DEFAULT_FOURIER_ORDER};
use crate::backend::Backend;
use crate::choices::Choices;
use crate::env::EnvKind;
use crate::learn::{OptimizerKind, Truncation, UpdateMode};
use crate::param::{Activation, Distribution, FourierKind, Hidden, Init};
use serde::{Deserialize, Serialize};

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Given {
    pub env: EnvKind,
    /// Episode cap: reaching it truncates the episode (not a terminal state).
    pub max_steps: usize,
    pub algo: Algo,
    pub policy: ParamKind,
    /// What the policy's outputs parameterise: a softmax over discrete actions, or a Gaussian
    /// over a real one (left out of `config.json` for a softmax, as before Gaussians existed).
    #[serde(default, skip_serializing_if = "Distribution::is_softmax")]
    pub distribution: Distribution,
    /// The value's parameterisation; none for REINFORCE without baseline (`--baseline none`):
    /// then there is no value module, no α_w and no value loss.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub value: Option<ParamKind>,
    /// Hidden units of the MLP policy and value.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hidden: Option<Hidden>,
    /// The networks' activation (absent: ReLU).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub activation: Option<Activation>,
    /// The networks' initialisation (absent: Xavier).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub init: Option<Init>,
    /// The study's M: Fourier frequencies per observation entry (linear value only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fourier_order: Option<usize>,
    /// Linear value only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fourier_basis: Option<FourierKind>,
    /// Linear value only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub value_input: Option<ValueInput>,
    /// Linear policy only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub policy_features: Option<PolicyFeatures>,
    /// Linear policy only: θ at the start, row-major [action, feature] (default 0; the book's
    /// short-corridor figures start at 1.47, −1.47, π(right) ≈ 0.05).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub initial_theta: Option<Vec<f64>>,
    pub alpha_theta: f64,
    /// None without a value module.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub alpha_w: Option<f64>,
    pub gamma: f64,
    /// REINFORCE only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub update: Option<UpdateMode>,
    /// REINFORCE only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub truncation: Option<Truncation>,
    /// REINFORCE only: keep Algorithm 1's γ^t factor.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gamma_t: Option<bool>,
    /// Actor-critic only: the decay λ^θ of the policy's eligibility trace (0: one-step).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lambda_theta: Option<f64>,
    /// Actor-critic only: the decay λ^w of the value's eligibility trace (0: one-step).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lambda_w: Option<f64>,
    pub optimizer: OptimizerKind,
    /// Act from, and form ∇ln π with, π floored at this ε (the book's authors' short-corridor
    /// code, ε = 0.05); none: the softmax itself.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pi_floor: Option<f64>,
    pub confidence_threshold: Option<f64>,
    /// The study's Acrobot filter: re-draw initial parameters whose K evaluation episodes all
    /// return the minimum.
    #[serde(default)]
    pub init_filter: Option<usize>,
    #[serde(default = "default_init_filter_tries")]
    pub init_filter_tries: usize,
    pub episodes: usize,
    pub seed: u64,
    pub backend: Backend,
    /// The study's implementation choices this run makes (none: the book; left out of
    /// `config.json` then, so book runs' files are as before).
    #[serde(default, skip_serializing_if = "Study::is_book")]
    pub study: Study,
}

fn default_init_filter_tries() -> usize {
    20
}

impl Given {
    /// Whether the policy or the value is a network (the network settings apply).
    fn uses_network(&self) -> bool {
        self.policy == ParamKind::Mlp || self.value == Some(ParamKind::Mlp)
    }

    /// Whether a Fourier basis is used (the linear value's, or a linear policy's on Fourier
    /// features): the Fourier settings apply.
    fn uses_basis(&self) -> bool {
        self.value == Some(ParamKind::Linear)
            || (self.policy == ParamKind::Linear && self.policy_features == Some(PolicyFeatures::Fourier))
    }

    /// The settings a run of these keeps, each where it applies, after the rules on what was
    /// given: a value out of range is an error also where it does not apply, and a choice away
    /// from its default that does not apply names its flag. Then the config's own rules
    /// ([`RunConfig::validate`]).
    pub fn resolve(self) -> Result<RunConfig, ConfigError> {
        self.check()?;
        let cfg = self.sections();
        cfg.validate()?;
        Ok(cfg)
    }

    fn check(&self) -> Result<(), ConfigError> {
        for &h in self.hidden.iter().flat_map(|h| &h.0) {
            check_hidden(h)?;
        }
        if !self.uses_network() {
            // Each names the flag that was given: neither applies without a network.
            let without_network = "left at its default without a network (--param mlp or --value mlp)";
            let activation = self.activation.unwrap_or_default();
            if activation != Activation::Relu {
                return Err(out_of_range("activation", without_network, activation.choice_name()));
            }
            let init = self.init.unwrap_or_default();
            if init != Init::Xavier {
                return Err(out_of_range("init", without_network, init.choice_name()));
            }
        }
        if let Some(m) = self.fourier_order {
            check_fourier_order(m)?;
        }
        if !self.uses_basis() {
            // Each names the flag that was given: neither applies without a basis.
            let without_basis =
                "left at its default without a Fourier basis (a linear value or --policy-features fourier)";
            let value_input = self.value_input.unwrap_or_default();
            if value_input != ValueInput::Obs {
                return Err(out_of_range("value-input", without_basis, value_input.choice_name()));
            }
            let coupling = self.fourier_basis.unwrap_or_default();
            if coupling != FourierKind::Uncoupled {
                return Err(out_of_range("fourier-basis", without_basis, coupling.choice_name()));
            }
        }
        if self.initial_theta.is_some() && self.policy != ParamKind::Linear {
            return Err(out_of_range(
                "initial-theta",
                "given only with a linear policy",
                "an MLP policy",
            ));
        }
        if self.init_filter == Some(0) || self.init_filter.is_some_and(|k| k > 1000) {
            return Err(out_of_range(
                "init-filter",
                "between 1 and 1000 episodes",
                self.init_filter.unwrap_or(0),
            ));
        }
        if self.init_filter_tries == 0 || self.init_filter_tries > 10_000 {
            return Err(out_of_range(
                "init-filter-tries",
                "between 1 and 10000",
                self.init_filter_tries,
            ));
        }
        for (flag, lambda) in [("lambda-theta", self.lambda_theta), ("lambda-w", self.lambda_w)] {
            if let Some(l) = lambda.filter(|l| !(0.0..=1.0).contains(l)) {
                return Err(out_of_range(flag, "in [0, 1]", l));
            }
        }
        Ok(())
    }

    /// What applies, in sections, with defaults for what applies but was not given.
    fn sections(self) -> RunConfig {
        let network = Network {
            hidden: self
                .hidden
                .clone()
                .unwrap_or_else(|| Hidden::one(RunConfig::default_hidden(self.algo, self.env))),
            activation: self.activation.unwrap_or_default(),
            init: self.init.unwrap_or_default(),
        };
        // A basis with no varying input (the short corridor's) is the constant alone, whatever
        // M, and so neither its coupling nor what it reads applies.
        let fourier = Fourier {
            order: self.fourier_order.unwrap_or(DEFAULT_FOURIER_ORDER),
            coupling: self.fourier_basis.unwrap_or_default(),
            input: self.value_input.unwrap_or_default(),
        };
        let fourier =
            (super::build::basis_inputs(self.env, fourier.input, self.study.study_fourier) > 0).then_some(fourier);
        let algo = match self.algo {
            Algo::Reinforce => Algorithm::Reinforce {
                update: self.update.unwrap_or_default(),
                truncation: self.truncation.unwrap_or_default(),
                gamma_t: self.gamma_t.unwrap_or(true),
            },
            Algo::ActorCritic => Algorithm::ActorCritic {
                lambda_theta: self.lambda_theta.unwrap_or(0.0),
                lambda_w: self.lambda_w.unwrap_or(0.0),
            },
        };
        let policy = match self.policy {
            ParamKind::Mlp => PolicyParam::Mlp(network.clone()),
            ParamKind::Linear => PolicyParam::Linear {
                features: match self.policy_features.unwrap_or_default() {
                    PolicyFeatures::Obs => Features::Obs,
                    PolicyFeatures::ObsBias => Features::ObsBias,
                    PolicyFeatures::Fourier => Features::Fourier(fourier),
                },
                initial_theta: self.initial_theta,
            },
        };
        let value = self.value.map(|kind| ValueSettings {
            // A value module always has a step size; a file without one never had a value.
            alpha_w: self.alpha_w.unwrap_or(0.0),
            param: match kind {
                ParamKind::Mlp => ValueParam::Mlp(network.clone()),
                ParamKind::Linear => ValueParam::Linear { fourier },
            },
        });
        RunConfig {
            env: self.env,
            max_steps: self.max_steps,
            algo,
            policy,
            distribution: self.distribution,
            value,
            alpha_theta: self.alpha_theta,
            gamma: self.gamma,
            optimizer: self.optimizer,
            pi_floor: self.pi_floor,
            confidence_threshold: self.confidence_threshold,
            init_filter: self.init_filter.map(|episodes| InitFilter {
                episodes,
                tries: self.init_filter_tries,
            }),
            episodes: self.episodes,
            seed: self.seed,
            backend: self.backend,
            study: self.study,
        }
    }
}
