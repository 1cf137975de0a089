//! The settings as given: by the command line, or by a `config.json` written before the
//! configuration had sections (the layout that file had, kept to read it). Every setting may be
//! present whether or not it applies; [`Given::resolve`] checks what was given and keeps what
//! applies, in the sections of a [`RunConfig`].

use super::sections::{Features, Fourier, InitFilter, Network, PolicyParam, ValueParam, ValueSettings};
use super::validate::{check_fourier_order, check_hidden, out_of_range};
use super::{
    Algo, BudgetUnit, ConfigError, Description, ParamKind, PolicyFeatures, RunConfig, Study, ValueInput,
    DEFAULT_FOURIER_ORDER, MAX_BATCH_SIZE, MAX_ENVS, MAX_EPOCHS, MAX_N_STEPS,
};
use crate::backend::Backend;
use crate::choices::Choices;
use crate::env::{EnvKind, GymId};
use crate::learn::{OptimizerKind, Rollout, Schedule, Truncation, UpdateMode};
use crate::param::{Activation, Distribution, FourierKind, Hidden, Init, LogStd};
use serde::{Deserialize, Serialize};

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Given {
    pub env: EnvKind,
    /// The Gymnasium ID the task was named by, where it was.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gym_id: Option<GymId>,
    /// Episode cap: reaching it truncates the episode (not a terminal state).
    pub max_steps: usize,
    pub algo: Algo,
    pub policy: ParamKind,
    /// What the policy's outputs parameterise: a softmax over discrete actions, or a Gaussian
    /// over a real one (left out of `config.json` for a softmax, as before Gaussians existed).
    #[serde(default, skip_serializing_if = "Distribution::is_softmax")]
    pub distribution: Distribution,
    /// A Gaussian network's ln σ [default: one parameter for the rollout algorithms (SB3's),
    /// the network's output for the others].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub log_std: Option<LogStd>,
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
    /// The budget of an episodic algorithm.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub episodes: Option<usize>,
    /// The budget of a rollout algorithm, in environment steps.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub timesteps: Option<u64>,
    /// Rollout algorithms only: their settings, with Stable-Baselines3's names.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub envs: Option<usize>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub n_steps: Option<usize>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gae_lambda: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ent_coef: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vf_coef: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_grad_norm: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub normalize_advantage: Option<bool>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub normalize: Option<bool>,
    /// How the step size α_θ (a rollout algorithm's learning rate) moves over the run.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lr_schedule: Option<Schedule>,
    /// PPO only: its settings, with Stable-Baselines3's names.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub batch_size: Option<usize>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub n_epochs: Option<usize>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub clip_range: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub clip_schedule: Option<Schedule>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub clip_range_vf: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub target_kl: Option<f64>,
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
        for (flag, lambda) in [
            ("lambda-theta", self.lambda_theta),
            ("lambda-w", self.lambda_w),
            ("gae-lambda", self.gae_lambda),
        ] {
            if let Some(l) = lambda.filter(|l| !(0.0..=1.0).contains(l)) {
                return Err(out_of_range(flag, "in [0, 1]", l));
            }
        }
        self.check_budget()?;
        self.check_rollout()
    }

    /// Each algorithm takes the budget that fits it.
    fn check_budget(&self) -> Result<(), ConfigError> {
        let name = self.algo.name();
        let steps_only = self.algo.describe().budget == BudgetUnit::Timesteps;
        match (steps_only, self.episodes, self.timesteps) {
            (true, Some(e), _) => Err(out_of_range(
                "episodes",
                format!("left out for {name}: its budget is --timesteps, environment steps"),
                e,
            )),
            (false, Some(_), Some(t)) => Err(out_of_range(
                "timesteps",
                format!("left out with --episodes: {name} trains for one budget, episodes or environment steps"),
                t,
            )),
            (true, None, None) => Err(out_of_range("timesteps", format!("given for {name}"), "none")),
            (false, None, None) => Err(out_of_range("episodes", format!("given for {name}"), "none")),
            _ => Ok(()),
        }
    }

    /// The rollout settings: in range, and given only to an algorithm shaped by rollouts.
    fn check_rollout(&self) -> Result<(), ConfigError> {
        if let Some(n) = self.envs.filter(|&n| n == 0 || n > MAX_ENVS) {
            return Err(out_of_range("envs", format!("between 1 and {MAX_ENVS}"), n));
        }
        if let Some(n) = self.n_steps.filter(|&n| n == 0 || n > MAX_N_STEPS) {
            return Err(out_of_range("n-steps", format!("between 1 and {MAX_N_STEPS}"), n));
        }
        for (flag, c) in [("ent-coef", self.ent_coef), ("vf-coef", self.vf_coef)] {
            if let Some(c) = c.filter(|c| !(c.is_finite() && *c >= 0.0)) {
                return Err(out_of_range(flag, "a finite number ≥ 0", c));
            }
        }
        for (flag, c) in [
            ("max-grad-norm", self.max_grad_norm),
            ("clip-range", self.clip_range),
            ("clip-range-vf", self.clip_range_vf),
            ("target-kl", self.target_kl),
        ] {
            if let Some(c) = c.filter(|c| !(c.is_finite() && *c > 0.0)) {
                return Err(out_of_range(flag, "a finite number > 0", c));
            }
        }
        if let Some(b) = self.batch_size.filter(|&b| b == 0 || b > MAX_BATCH_SIZE) {
            return Err(out_of_range("batch-size", format!("between 1 and {MAX_BATCH_SIZE}"), b));
        }
        if let Some(e) = self.n_epochs.filter(|&e| e == 0 || e > MAX_EPOCHS) {
            return Err(out_of_range("n-epochs", format!("between 1 and {MAX_EPOCHS}"), e));
        }
        self.check_owned()
    }

    /// The settings some algorithms own, given to one that does not take them
    /// ([`Description::refuses`]). REINFORCE's `update`, `truncation` and γ^t are not among
    /// those checked: the CLI always gives them (their defaults), so they cannot tell.
    fn check_owned(&self) -> Result<(), ConfigError> {
        let given = self.owned_given();
        let described = self.algo.describe();
        match given.iter().find(|(flag, given)| *given && described.refuses(flag)) {
            Some(&(flag, _)) => Err(ConfigError::NotApplicable {
                flag,
                algo: described.name,
                owners: Description::owners(flag),
            }),
            None => Ok(()),
        }
    }

    /// Whether each setting some algorithm owns was given, by its flag.
    pub(super) fn owned_given(&self) -> [(&'static str, bool); 17] {
        [
            ("batch-size", self.batch_size.is_some()),
            ("n-epochs", self.n_epochs.is_some()),
            ("clip-range", self.clip_range.is_some() || self.clip_schedule.is_some()),
            ("clip-range-vf", self.clip_range_vf.is_some()),
            ("target-kl", self.target_kl.is_some()),
            ("lambda-theta", self.lambda_theta.is_some()),
            ("lambda-w", self.lambda_w.is_some()),
            ("init-filter", self.init_filter.is_some()),
            ("envs", self.envs.is_some()),
            ("n-steps", self.n_steps.is_some()),
            ("gae-lambda", self.gae_lambda.is_some()),
            ("ent-coef", self.ent_coef.is_some()),
            ("vf-coef", self.vf_coef.is_some()),
            ("max-grad-norm", self.max_grad_norm.is_some()),
            ("normalize-advantage", self.normalize_advantage.is_some()),
            ("normalize", self.normalize.is_some()),
            ("learning-rate", self.lr_schedule.is_some()),
        ]
    }

    /// The rollout settings given, with Stable-Baselines3's defaults where not (those that differ
    /// by algorithm passed in).
    pub(super) fn rollout(&self, n_steps: usize, gae_lambda: f64, normalize_advantage: bool) -> Rollout {
        Rollout {
            envs: self.envs.unwrap_or(1),
            n_steps: self.n_steps.unwrap_or(n_steps),
            gae_lambda: self.gae_lambda.unwrap_or(gae_lambda),
            ent_coef: self.ent_coef.unwrap_or(0.0),
            vf_coef: self.vf_coef.unwrap_or(0.5),
            max_grad_norm: self.max_grad_norm.unwrap_or(0.5),
            normalize_advantage: self.normalize_advantage.unwrap_or(normalize_advantage),
            normalize: self.normalize.unwrap_or(false),
            lr_schedule: self.lr_schedule.unwrap_or_default(),
        }
    }

    /// What applies, in sections, with defaults for what applies but was not given.
    fn sections(self) -> RunConfig {
        let described = self.algo.describe();
        // Stable-Baselines3's networks for its algorithms, the study's for the others.
        let (activation, init) = described.network_defaults();
        let network = Network {
            hidden: self.hidden.clone().unwrap_or_else(|| (described.hidden)(self.env)),
            activation: self.activation.unwrap_or(activation),
            init: self.init.unwrap_or(init),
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
        let algo = (described.section)(&self);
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
            // A value module always has a step size; a file without one never had a value. An
            // algorithm with one learning rate steps both modules at it.
            alpha_w: if described.one_learning_rate() {
                self.alpha_theta
            } else {
                self.alpha_w.unwrap_or(0.0)
            },
            param: match kind {
                ParamKind::Mlp => ValueParam::Mlp(network.clone()),
                ParamKind::Linear => ValueParam::Linear { fourier },
            },
        });
        RunConfig {
            env: self.env,
            gym_id: self.gym_id,
            max_steps: self.max_steps,
            algo,
            policy,
            distribution: self.distribution,
            log_std: self.log_std.unwrap_or(
                if self.distribution == Distribution::Gaussian && self.policy == ParamKind::Mlp {
                    described.gaussian_mlp_log_std()
                } else {
                    LogStd::Output
                },
            ),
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
            timesteps: self.timesteps,
            seed: self.seed,
            backend: self.backend,
            study: self.study,
        }
    }
}
