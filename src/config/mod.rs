//! The resolved configuration of a run, saved as `config.json` beside every run.

mod build;
mod kinds;
mod settings;
mod study;
mod validate;

pub use kinds::{parse_step_size, Algo, Baseline, ParamKind, PolicyFeatures, ValueInput};
pub use settings::{run_name, step_size, Setting, SETTINGS};
pub use study::{Profile, ProfileDefaults, Study, StudyChoice};
pub use validate::ConfigError;

use crate::backend::Backend;
use crate::env::EnvKind;
use crate::learn::{OptimizerKind, Truncation, UpdateMode};
use crate::param::{Distribution, FourierKind};
use serde::{Deserialize, Serialize};

/// Largest Fourier order accepted. The uncoupled basis has 1 + M·n features; past a few dozen
/// frequencies the cosines oscillate faster than the state moves in one step, and at 128 the
/// Acrobot basis is already 769 wide.
pub const MAX_FOURIER_ORDER: usize = 128;
pub const MAX_HIDDEN: usize = 4096;
/// The Fourier order of the book profile.
pub const DEFAULT_FOURIER_ORDER: usize = 15;
pub const MAX_EPISODES: usize = 10_000_000;
pub const MAX_STEPS_LIMIT: usize = 1_000_000;
/// Largest coupled Fourier basis: (M + 1)ⁿ features cost that many cosines per value call.
pub const MAX_FOURIER_FEATURES: usize = 100_000;
/// Up to this many rows, flex computes a [rows, n]·[n, 1] product with one kernel; above it,
/// another, whose result for a row depends on the row count (measured; a test checks flex Acrobot
/// batches against runs alone).
pub const FLEX_EXACT_ROWS: usize = 256;

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunConfig {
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
    /// Hidden units of the MLP policy and value (none without an MLP: see [`RunConfig::resolved`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hidden: Option<usize>,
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

impl RunConfig {
    /// The study's hidden sizes: 128 for REINFORCE; 64 (CartPole) / 100 (Acrobot) for actor-critic.
    pub fn default_hidden(algo: Algo, env: EnvKind) -> usize {
        match algo {
            Algo::Reinforce => 128,
            Algo::ActorCritic => study::facts::actor_critic_hidden(env),
        }
    }

    /// Whether the policy or the value is an MLP (`hidden` applies).
    pub fn uses_mlp(&self) -> bool {
        self.policy == ParamKind::Mlp || self.value == Some(ParamKind::Mlp)
    }

    /// Whether the value is linear.
    pub fn linear_value(&self) -> bool {
        self.value == Some(ParamKind::Linear)
    }

    /// Whether a Fourier basis is used (the linear value's, or a linear policy's on Fourier
    /// features): the Fourier settings apply.
    pub fn uses_basis(&self) -> bool {
        self.linear_value()
            || (self.policy == ParamKind::Linear && self.policy_features == Some(PolicyFeatures::Fourier))
    }

    /// Whether there is a value module: a baseline (REINFORCE) or a critic (actor-critic).
    pub fn has_value(&self) -> bool {
        self.value.is_some()
    }

    /// α_w, or 0 without a value module (whose optimiser then has nothing to step).
    pub fn alpha_w(&self) -> f64 {
        self.alpha_w.unwrap_or(0.0)
    }

    /// The config as it is saved and compared: a setting that does not apply to this run's
    /// parameterisation (`hidden` without an MLP, `fourier_order` without a linear value) is
    /// left out, and one that applies but is missing gets its default. Configs saved before
    /// settings were left out read back through this too, so their runs still match.
    pub fn resolved(mut self) -> Self {
        let (mlp, linear_value) = (self.uses_mlp(), self.uses_basis());
        let (linear_policy, reinforce) = (self.policy == ParamKind::Linear, self.algo == Algo::Reinforce);
        self.hidden = mlp.then(|| self.hidden());
        // A basis with no varying input (the short corridor's) is the constant alone, whatever M.
        let constant_basis = linear_value && self.basis().inputs() == 0;
        // … and so neither its coupling nor what it reads applies.
        self.fourier_order = (linear_value && !constant_basis).then(|| self.fourier_order());
        self.fourier_basis = (linear_value && !constant_basis).then(|| self.fourier_basis());
        self.value_input = (linear_value && !constant_basis).then(|| self.value_input());
        self.policy_features = linear_policy.then(|| self.policy_features());
        self.initial_theta = self.initial_theta.filter(|_| linear_policy);
        self.update = reinforce.then(|| self.update());
        self.truncation = reinforce.then(|| self.truncation());
        self.gamma_t = reinforce.then(|| self.gamma_t());
        self.lambda_theta = (!reinforce).then(|| self.lambda_theta.unwrap_or(0.0));
        self.lambda_w = (!reinforce).then(|| self.lambda_w.unwrap_or(0.0));
        if self.value.is_none() {
            self.alpha_w = None;
        }
        self
    }

    pub fn fourier_basis(&self) -> FourierKind {
        self.fourier_basis.unwrap_or_default()
    }

    pub fn value_input(&self) -> ValueInput {
        self.value_input.unwrap_or_default()
    }

    pub fn policy_features(&self) -> PolicyFeatures {
        self.policy_features.unwrap_or_default()
    }

    pub fn update(&self) -> UpdateMode {
        self.update.unwrap_or_default()
    }

    pub fn truncation(&self) -> Truncation {
        self.truncation.unwrap_or_default()
    }

    /// Algorithm 1's γ^t factor (on unless `--no-gamma-t`).
    pub fn gamma_t(&self) -> bool {
        self.gamma_t.unwrap_or(true)
    }

    /// Hidden units of the MLPs (the default when not given).
    pub fn hidden(&self) -> usize {
        self.hidden.unwrap_or_else(|| Self::default_hidden(self.algo, self.env))
    }

    /// Fourier order M of the linear value (the book's default of 15 when not given).
    pub fn fourier_order(&self) -> usize {
        self.fourier_order.unwrap_or(DEFAULT_FOURIER_ORDER)
    }

    /// `runs/<env>__<algo>__<param>__s<seed>`.
    pub fn default_run_name(&self) -> String {
        let param = match self.value {
            Some(value) if value == self.policy => self.policy.name().to_string(),
            Some(value) => format!("{}-{}", self.policy.name(), value.name()),
            None => format!("{}-nobaseline", self.policy.name()),
        };
        format!("{}__{}__{}__s{}", self.env, self.algo.name(), param, self.seed)
    }

    /// The configuration a run belongs to: everything but its seed (the runs a table row or a
    /// plot's line aggregates).
    pub fn without_seed(&self) -> RunConfig {
        RunConfig {
            seed: 0,
            ..self.clone()
        }
    }

    /// What runs of one batch share: everything but the settings a lane carries for itself
    /// (its seed, step sizes, γ, confidence threshold, episode count and initialisation filter).
    /// Runs with equal keys have parameters of one shape and one learner.
    /// (Compared as a config, so no encoding can fail and make unlike runs look alike.)
    pub fn batch_key(&self) -> RunConfig {
        RunConfig {
            seed: 0,
            alpha_theta: 1.0,
            alpha_w: self.alpha_w.map(|_| 1.0),
            gamma: 1.0,
            confidence_threshold: None,
            episodes: 1,
            init_filter: None,
            init_filter_tries: 1,
            ..self.clone()
        }
    }
}

/// A small valid config for tests: CartPole REINFORCE, hidden 16, M = 4, one episode.
#[cfg(test)]
pub(crate) fn test_config(policy: ParamKind, value: ParamKind) -> RunConfig {
    RunConfig {
        env: EnvKind::Cartpole,
        max_steps: 200,
        algo: Algo::Reinforce,
        policy,
        distribution: Distribution::Softmax,
        value: Some(value),
        hidden: Some(16),
        fourier_order: Some(4),
        fourier_basis: None,
        value_input: None,
        policy_features: Some(PolicyFeatures::ObsBias),
        initial_theta: None,
        alpha_theta: 0.01,
        alpha_w: Some(0.001),
        gamma: 0.99,
        update: Some(UpdateMode::Step),
        truncation: Some(Truncation::Ignore),
        gamma_t: Some(true),
        lambda_theta: None,
        lambda_w: None,
        optimizer: OptimizerKind::Sgd,
        pi_floor: None,
        confidence_threshold: None,
        init_filter: None,
        init_filter_tries: 20,
        episodes: 1,
        seed: 3,
        backend: Backend::Ndarray,
        study: Default::default(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn linear_config() -> RunConfig {
        test_config(ParamKind::Linear, ParamKind::Linear)
    }

    /// A setting that does not apply is left out of the resolved config (and of config.json);
    /// one that applies keeps its value, or gets its default.
    #[test]
    fn resolving_leaves_out_the_settings_that_do_not_apply() {
        let linear = RunConfig {
            policy: ParamKind::Linear,
            value: Some(ParamKind::Linear),
            hidden: Some(32),
            fourier_order: Some(5),
            ..linear_config()
        }
        .resolved();
        assert_eq!((linear.hidden, linear.fourier_order), (None, Some(5)));
        let json = serde_json::to_string(&linear).expect("json");
        assert!(!json.contains("hidden"), "{json}");
        let mlp = RunConfig {
            policy: ParamKind::Mlp,
            value: Some(ParamKind::Mlp),
            hidden: None,
            fourier_order: Some(5),
            ..linear_config()
        }
        .resolved();
        assert_eq!(
            (mlp.hidden, mlp.fourier_order),
            (Some(128), None),
            "the default hidden size"
        );
        let mixed = RunConfig {
            policy: ParamKind::Mlp,
            value: Some(ParamKind::Linear),
            ..linear_config()
        }
        .resolved();
        assert!(mixed.hidden.is_some() && mixed.fourier_order.is_some());
        assert_eq!(
            mixed.policy_features, None,
            "an MLP policy has no policy features setting"
        );
        let ac = RunConfig {
            algo: Algo::ActorCritic,
            ..linear_config()
        }
        .resolved();
        assert_eq!(
            (ac.update, ac.truncation, ac.gamma_t),
            (None, None, None),
            "REINFORCE-only settings"
        );
        let json = serde_json::to_string(&ac).expect("json");
        assert!(!json.contains("update") && !json.contains("gamma_t"), "{json}");
    }

    /// A config.json written before settings were left out (a linear run with "hidden": 128)
    /// reads back as the same resolved config as today's.
    #[test]
    fn configs_that_stored_every_setting_read_back_resolved() {
        let today = RunConfig {
            policy: ParamKind::Linear,
            value: Some(ParamKind::Linear),
            ..linear_config()
        }
        .resolved();
        let mut old: serde_json::Value = serde_json::to_value(&today).expect("json");
        old["hidden"] = serde_json::json!(128);
        let read: RunConfig = serde_json::from_value(old).expect("an old config reads");
        assert_ne!(read, today);
        assert_eq!(read.resolved(), today);
    }

    /// Out of range is an error also where the setting does not apply.
    #[test]
    fn a_setting_out_of_range_is_an_error_even_where_it_does_not_apply() {
        let linear = RunConfig {
            policy: ParamKind::Linear,
            value: Some(ParamKind::Linear),
            hidden: Some(0),
            ..linear_config()
        };
        assert!(matches!(
            linear.validate(),
            Err(ConfigError::OutOfRange { flag: "hidden", .. })
        ));
    }

    #[test]
    fn step_sizes_parse_in_the_studys_notations() {
        assert_eq!(parse_step_size("0.01"), Ok(0.01));
        assert_eq!(parse_step_size("1e-3"), Ok(1e-3));
        assert_eq!(parse_step_size("2^-12"), Ok(1.0 / 4096.0));
        assert!(parse_step_size("0").is_err());
        assert!(parse_step_size("-0.1").is_err());
        assert!(parse_step_size("nan").is_err());
        assert!(parse_step_size("inf").is_err());
        assert!(parse_step_size("2^x").is_err());
        assert!(parse_step_size("fast").is_err());
    }
}
