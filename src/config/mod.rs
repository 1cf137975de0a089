//! The resolved configuration of a run, saved as `config.json` beside every run.

mod settings;
mod study;

pub use settings::{run_name, step_size, Setting, SETTINGS};
pub use study::{Profile, ProfileDefaults, Study, StudyChoice};

use crate::backend::Backend;
use crate::choices::Choices;
use crate::env::ActionSpace;
use crate::env::EnvKind;
use crate::learn::{ActorCritic, Behaviour, Learner, OptimizerKind, PolicyForm, Reinforce, Truncation, UpdateMode};
use crate::param::{Distribution, FourierBasis, FourierKind, Init, LinearPolicy, ModelSpec, PolicySpec, ValueSpec};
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

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Algo {
    /// REINFORCE with baseline (Algorithm 1).
    Reinforce,
    /// One-step actor-critic (Algorithm 2).
    ActorCritic,
}

impl Algo {
    pub fn name(self) -> &'static str {
        match self {
            Algo::Reinforce => "reinforce",
            Algo::ActorCritic => "actor-critic",
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ParamKind {
    /// Policy: linear softmax on one-hot state-action features. Value: linear in a Fourier basis.
    Linear,
    /// One hidden ReLU layer.
    Mlp,
}

impl ParamKind {
    pub fn name(self) -> &'static str {
        match self {
            ParamKind::Linear => "linear",
            ParamKind::Mlp => "mlp",
        }
    }
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum PolicyFeatures {
    /// The raw observation (the study's choice).
    #[default]
    #[serde(rename = "obs")]
    Obs,
    /// [1, observation]: a per-action bias.
    #[serde(rename = "obs+bias")]
    ObsBias,
    /// The value's Fourier basis of the observation (its M, coupling and input).
    #[serde(rename = "fourier")]
    Fourier,
}

/// What the linear value's Fourier basis reads.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ValueInput {
    /// The observation (the study's choice).
    #[default]
    Obs,
    /// The raw physical state: Acrobot's angles from their (cos, sin) pairs, and its velocities.
    State,
}

/// REINFORCE's baseline: the learned v̂ of Algorithm 1, or none (the book's box before it).
/// Not a field of the config: without a baseline the config has no value (`value` is absent).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Baseline {
    None,
    #[default]
    Value,
}

impl Choices for Baseline {
    const ALL: &'static [Self] = &[Baseline::Value, Baseline::None];
}

impl Choices for Algo {
    const ALL: &'static [Self] = &[Algo::Reinforce, Algo::ActorCritic];
}

impl Choices for Distribution {
    const ALL: &'static [Self] = &[Distribution::Softmax, Distribution::Gaussian];
}

impl Choices for ParamKind {
    const ALL: &'static [Self] = &[ParamKind::Linear, ParamKind::Mlp];
}

impl Choices for PolicyFeatures {
    const ALL: &'static [Self] = &[PolicyFeatures::Obs, PolicyFeatures::ObsBias, PolicyFeatures::Fourier];
}

impl Choices for ValueInput {
    const ALL: &'static [Self] = &[ValueInput::Obs, ValueInput::State];
}

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum ConfigError {
    #[error("--{flag} must be {rule}, got {value}")]
    OutOfRange {
        flag: &'static str,
        rule: String,
        value: String,
    },
}

fn out_of_range(flag: &'static str, rule: impl Into<String>, value: impl std::fmt::Display) -> ConfigError {
    ConfigError::OutOfRange {
        flag,
        rule: rule.into(),
        value: value.to_string(),
    }
}

/// Parse a positive step size: `0.01`, `1e-3`, or a power `2^-12`.
pub fn parse_step_size(s: &str) -> Result<f64, String> {
    let value = match s.split_once('^') {
        Some((base, exp)) => {
            let base: f64 = base
                .trim()
                .parse()
                .map_err(|_| format!("cannot read {s:?}: the base of a power must be a number"))?;
            let exp: f64 = exp
                .trim()
                .parse()
                .map_err(|_| format!("cannot read {s:?}: the exponent must be a number"))?;
            base.powf(exp)
        }
        None => s
            .trim()
            .parse::<f64>()
            .map_err(|_| format!("cannot read {s:?} as a number (e.g. 0.01, 1e-3, 2^-12)"))?,
    };
    if !value.is_finite() || value <= 0.0 {
        return Err(format!("{s:?} is not a finite number > 0"));
    }
    Ok(value)
}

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

    pub fn validate(&self) -> Result<(), ConfigError> {
        let step = |flag, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(out_of_range(flag, "a finite number > 0", v))
            }
        };
        step("alpha-theta", self.alpha_theta)?;
        let gaussian = self.distribution == Distribution::Gaussian;
        match (self.env.action_space(), self.distribution) {
            (ActionSpace::Discrete(_), Distribution::Gaussian) => {
                return Err(out_of_range(
                    "distribution",
                    format!("softmax on {}, whose actions are discrete", self.env),
                    "gaussian",
                ))
            }
            (ActionSpace::Interval { .. }, Distribution::Softmax) => {
                return Err(out_of_range(
                    "distribution",
                    format!("gaussian on {}, whose action is a real number", self.env),
                    "softmax",
                ))
            }
            _ => {}
        }
        if gaussian {
            // (flag, given, what was given)
            let discrete_only = [
                ("pi-floor", self.pi_floor.is_some(), "given"),
                ("confidence-threshold", self.confidence_threshold.is_some(), "given"),
                ("study", self.study.logit_ascent, "logit-ascent"),
            ];
            if let Some(&(flag, _, what)) = discrete_only.iter().find(|(_, given, _)| *given) {
                return Err(out_of_range(
                    flag,
                    "left out with a Gaussian policy (it is defined for discrete actions)",
                    what,
                ));
            }
        }
        if let Some(alpha_w) = self.alpha_w {
            step("alpha-w", alpha_w)?;
        }
        if self.value.is_none() && self.algo != Algo::Reinforce {
            return Err(out_of_range(
                "baseline",
                "value for actor-critic (its critic is the value)",
                "none",
            ));
        }
        if self.value.is_none() && self.truncation() == Truncation::Bootstrap {
            return Err(out_of_range(
                "truncation",
                "ignore without a baseline (the bootstrap is the value's)",
                "bootstrap",
            ));
        }
        if !(0.0..=1.0).contains(&self.gamma) {
            return Err(out_of_range("gamma", "in [0, 1]", self.gamma));
        }
        if self.episodes == 0 || self.episodes > MAX_EPISODES {
            return Err(out_of_range(
                "episodes",
                format!("between 1 and {MAX_EPISODES}"),
                self.episodes,
            ));
        }
        if self.max_steps == 0 || self.max_steps > MAX_STEPS_LIMIT {
            return Err(out_of_range(
                "max-steps",
                format!("between 1 and {MAX_STEPS_LIMIT}"),
                self.max_steps,
            ));
        }
        // Out of range is an error whether or not an MLP uses the value (checked before
        // `resolved` leaves a setting out).
        if let Some(h) = self.hidden.filter(|&h| h == 0 || h > MAX_HIDDEN) {
            return Err(out_of_range("hidden", format!("between 1 and {MAX_HIDDEN}"), h));
        }
        if let Some(m) = self.fourier_order.filter(|&m| m == 0 || m > MAX_FOURIER_ORDER) {
            return Err(out_of_range(
                "fourier-order",
                format!("between 1 and {MAX_FOURIER_ORDER} (higher frequencies alias the state's scale)"),
                m,
            ));
        }
        if self.uses_basis() {
            {
                let basis = self.basis();
                let n = basis.dim();
                if n > MAX_FOURIER_FEATURES {
                    return Err(out_of_range(
                        "fourier-order",
                        format!(
                            "small enough for at most {MAX_FOURIER_FEATURES} coupled features ((M + 1)^{} = {n})",
                            basis.inputs()
                        ),
                        self.fourier_order(),
                    ));
                }
            }
        } else {
            // Each names the flag that was given: neither applies without a basis.
            let without_basis =
                "left at its default without a Fourier basis (a linear value or --policy-features fourier)";
            if self.value_input() != ValueInput::Obs {
                return Err(out_of_range(
                    "value-input",
                    without_basis,
                    self.value_input().choice_name(),
                ));
            }
            if self.fourier_basis() != FourierKind::Uncoupled {
                return Err(out_of_range(
                    "fourier-basis",
                    without_basis,
                    self.fourier_basis().choice_name(),
                ));
            }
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
        if self.study.study_fourier
            && (self.value_input() != ValueInput::Obs || self.fourier_basis() != FourierKind::Uncoupled)
        {
            return Err(out_of_range(
                "study",
                "without study-fourier unless the basis is the uncoupled one over observations",
                "study-fourier",
            ));
        }
        if self.study.shifted_return && self.truncation() == Truncation::Bootstrap {
            return Err(out_of_range(
                "study",
                "without shifted-return when --truncation bootstrap (the study's return has no bootstrap)",
                "shifted-return",
            ));
        }
        if let Some(theta) = &self.initial_theta {
            let spec = self.model_spec();
            let d = match &spec.policy {
                PolicySpec::Linear { bias, basis, .. } => {
                    LinearPolicy::feature_count(spec.obs_dim, *bias, basis.as_ref())
                }
                PolicySpec::Mlp { .. } => 0,
            };
            if self.policy != ParamKind::Linear {
                return Err(out_of_range(
                    "initial-theta",
                    "given only with a linear policy",
                    "an MLP policy",
                ));
            }
            let (rows, what) = match spec.distribution {
                Distribution::Softmax => (spec.n_actions, format!("{} actions", spec.n_actions)),
                Distribution::Gaussian => (2, "μ and ln σ".to_string()),
            };
            if theta.len() != rows * d || theta.iter().any(|x| !x.is_finite()) {
                return Err(out_of_range(
                    "initial-theta",
                    format!("{} finite numbers ({what} × {d} features)", rows * d),
                    format!("{theta:?}"),
                ));
            }
        }
        for (flag, lambda) in [("lambda-theta", self.lambda_theta), ("lambda-w", self.lambda_w)] {
            if let Some(l) = lambda.filter(|l| !(0.0..=1.0).contains(l)) {
                return Err(out_of_range(flag, "in [0, 1]", l));
            }
        }
        if let Some(eps) = self.pi_floor {
            let n = self.env.make(1).n_actions() as f64;
            // (A Gaussian policy's floor was refused above.)
            if !(eps > 0.0 && eps < 1.0 / n) {
                return Err(out_of_range("pi-floor", format!("in (0, 1/{n}) for {n} actions"), eps));
            }
        }
        if let Some(p) = self.confidence_threshold {
            if !(p > 0.0 && p <= 1.0) {
                return Err(out_of_range("confidence-threshold", "in (0, 1]", p));
            }
        }
        Ok(())
    }

    pub fn model_spec(&self) -> ModelSpec {
        let env = self.env.make(1);
        let policy = match self.policy {
            ParamKind::Mlp => PolicySpec::Mlp {
                hidden: self.hidden(),
                init: self.network_init(),
            },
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
            Some(ParamKind::Mlp) => ValueSpec::Mlp {
                hidden: self.hidden(),
                init: self.network_init(),
            },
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
    fn basis(&self) -> FourierBasis {
        let from_zero = self.study.study_fourier;
        let (angle_pairs, lower, upper) = match self.value_input() {
            ValueInput::Obs if from_zero => {
                let (lower, upper) = study::facts::observation_space(self.env);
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
                flipped_critic: self.study.flipped_critic,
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
            shifted_return: self.study.shifted_return,
            pad_to: (self.backend == Backend::Flex && self.max_steps > FLEX_EXACT_ROWS).then_some(self.max_steps),
        }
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
