//! The resolved configuration of a run, saved as `config.json` beside every run.

mod build;
pub mod flags;
mod given;
mod kinds;
pub mod registry;
pub mod sections;
mod settings;
mod study;
mod train_settings;
mod validate;

pub use crate::learn::{Rollout, Schedule};
pub use given::Given;
pub use kinds::{parse_step_size, Baseline, ParamKind, PolicyFeatures, ValueInput};
pub use registry::{Algo, Algorithm, BudgetUnit, Data, Description, Form, Networks};
pub use sections::{Features, Fourier, InitFilter, Network, PolicyParam, ValueParam, ValueSettings};
pub use settings::{run_name, step_size, Setting, SETTINGS};
pub use study::{Profile, ProfileDefaults, Study, StudyChoice};
pub use train_settings::TrainSettings;
pub use validate::{check_fourier_order, check_hidden, ConfigError};

use crate::backend::Backend;
use crate::env::{EnvKind, GymId};
use crate::learn::OptimizerKind;
#[cfg(test)]
use crate::learn::{Truncation, UpdateMode};
use crate::param::{Distribution, Hidden, LogStd};
use serde::{Deserialize, Serialize};

/// Largest Fourier order accepted. The uncoupled basis has 1 + M·n features; past a few dozen
/// frequencies the cosines oscillate faster than the state moves in one step, and at 128 the
/// Acrobot basis is already 769 wide.
pub const MAX_FOURIER_ORDER: usize = 128;
pub const MAX_HIDDEN: usize = 4096;
/// The Fourier order of the book profile.
pub const DEFAULT_FOURIER_ORDER: usize = 15;
pub const MAX_EPISODES: usize = 10_000_000;
pub const MAX_TIMESTEPS: u64 = 10_000_000_000;
/// Environments of one run, and steps of each per rollout.
pub const MAX_ENVS: usize = 1024;
pub const MAX_N_STEPS: usize = 1_000_000;
/// PPO's minibatch size and passes per rollout.
pub const MAX_BATCH_SIZE: usize = 1_000_000;
pub const MAX_EPOCHS: usize = 10_000;
pub const MAX_STEPS_LIMIT: usize = 1_000_000;
/// Largest coupled Fourier basis: (M + 1)ⁿ features cost that many cosines per value call.
pub const MAX_FOURIER_FEATURES: usize = 100_000;
/// Up to this many rows, flex computes a [rows, n]·[n, 1] product with one kernel; above it,
/// another, whose result for a row depends on the row count (measured; a test checks flex Acrobot
/// batches against runs alone).
pub const FLEX_EXACT_ROWS: usize = 256;

/// A run's configuration, by section ([`sections`]): what is saved as `config.json` beside every
/// run, in sweeps and in checkpoints. Each setting sits in the section it belongs to, so one
/// that does not apply to the run cannot be held.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunConfig {
    /// The environment.
    pub env: EnvKind,
    /// The Gymnasium ID the task was named by (`CartPole-v1`), where it was: it names the run.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gym_id: Option<GymId>,
    /// Episode cap: reaching it truncates the episode (not a terminal state).
    pub max_steps: usize,
    /// The algorithm and only its settings.
    pub algo: Algorithm,
    /// The policy's parameterisation.
    pub policy: PolicyParam,
    /// What the policy's outputs parameterise: a softmax over discrete actions, or a Gaussian
    /// over a real one (left out of `config.json` for a softmax).
    #[serde(default, skip_serializing_if = "Distribution::is_softmax")]
    pub distribution: Distribution,
    /// A Gaussian network's ln σ: its output, or one parameter (left out of `config.json` when
    /// it is the output).
    #[serde(default, skip_serializing_if = "LogStd::is_output")]
    pub log_std: LogStd,
    /// The value and α_w; none for REINFORCE without baseline (`--baseline none`): then there
    /// is no value module, no α_w and no value loss.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub value: Option<ValueSettings>,
    /// The policy's step size α_θ (a rollout algorithm's learning rate).
    pub alpha_theta: f64,
    /// The discount γ.
    pub gamma: f64,
    /// SGD, Adam or RMSprop.
    pub optimizer: OptimizerKind,
    /// Act from, and form ∇ln π with, π floored at this ε (the book's authors' short-corridor
    /// code, ε = 0.05); none: the softmax itself.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pi_floor: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    /// The study's exploration experiment: act greedily where max_a π(a|s) reaches it, else sample.
    pub confidence_threshold: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    /// The study's Acrobot filter of initial parameters.
    pub init_filter: Option<InitFilter>,
    /// The budget of an episodic algorithm: episodes.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub episodes: Option<usize>,
    /// The budget of an algorithm shaped by rollouts: environment steps over all its
    /// environments (the last rollout is finished, as Stable-Baselines3 does).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub timesteps: Option<u64>,
    /// The run's seed: every random draw of the run comes from streams derived from it.
    pub seed: u64,
    /// The Burn backend it trains on.
    pub backend: Backend,
    /// The study's implementation choices this run makes (none: the book; left out of
    /// `config.json` then).
    #[serde(default, skip_serializing_if = "Study::is_book")]
    pub study: Study,
}

/// A config as a file holds it: in sections, or in the flat layout `config.json`, `sweep.json`
/// and checkpoints had before sections (told apart by `algo`, a name there), read as settings
/// given and resolved as they were then.
pub fn read<'de, D: serde::Deserializer<'de>>(d: D) -> Result<RunConfig, D::Error> {
    use serde::de::Error;
    let json = serde_json::Value::deserialize(d)?;
    if json.get("algo").is_some_and(serde_json::Value::is_string) {
        let given: Given = serde_json::from_value(json).map_err(D::Error::custom)?;
        return given.resolve().map_err(D::Error::custom);
    }
    RunConfig::deserialize(json).map_err(D::Error::custom)
}

impl RunConfig {
    /// A config from a file's text, in either layout ([`read`]).
    pub fn from_json(text: &str) -> serde_json::Result<RunConfig> {
        read(&mut serde_json::Deserializer::from_str(text))
    }

    /// The hidden widths of `algo`'s networks on `env` when none are given: the study's (128 for
    /// REINFORCE; 64 on CartPole, 100 on Acrobot for actor-critic), SB3's 64x64 for its own.
    pub fn default_hidden(algo: Algo, env: EnvKind) -> Hidden {
        (algo.describe().hidden)(env)
    }

    /// The rollout settings of an algorithm shaped by rollouts.
    pub fn rollout(&self) -> Option<&Rollout> {
        self.algo.rollout()
    }

    /// The environment steps a rollout algorithm's `timesteps` budget takes, where that is not a
    /// whole number of rollouts (`n_steps` × `envs` steps each, the last finished): (asked, taken).
    pub fn rollout_overrun(&self) -> Option<(u64, u64)> {
        let rollout = self.rollout()?;
        let size = (rollout.n_steps * rollout.envs) as u64;
        let asked = self.timesteps?;
        let taken = asked.div_ceil(size).max(1) * size;
        (taken != asked).then_some((asked, taken))
    }

    /// The budget this run trains for: episodes, or environment steps.
    pub fn budget(&self) -> Budget {
        match (self.episodes, self.timesteps) {
            (_, Some(t)) => Budget::Timesteps(t),
            (e, None) => Budget::Episodes(e.unwrap_or(0)),
        }
    }

    pub fn algo_kind(&self) -> Algo {
        self.algo.kind()
    }

    pub fn policy_kind(&self) -> ParamKind {
        self.policy.kind()
    }

    /// The value's parameterisation; none without a value module.
    pub fn value_kind(&self) -> Option<ParamKind> {
        self.value.as_ref().map(|v| v.param.kind())
    }

    /// Whether there is a value module: a baseline (REINFORCE) or a critic (actor-critic).
    pub fn has_value(&self) -> bool {
        self.value.is_some()
    }

    /// α_w; none without a value module.
    pub fn alpha_w(&self) -> Option<f64> {
        self.value.as_ref().map(|v| v.alpha_w)
    }

    /// The first network of the run (the policy's, else the value's); none without one.
    pub fn network(&self) -> Option<&Network> {
        let value = self.value.as_ref().and_then(|v| v.param.network());
        self.policy.network().or(value)
    }

    /// The hidden widths of the networks (the policy's, else the value's); none without one.
    pub fn hidden(&self) -> Option<Hidden> {
        self.network().map(|n| n.hidden.clone())
    }

    /// The Fourier basis settings (the value's, else the policy features'); none without a
    /// basis, or with a constant one.
    pub fn fourier(&self) -> Option<Fourier> {
        let value = self.value.as_ref().and_then(|v| v.param.fourier());
        value.or(self.policy.fourier()).copied()
    }

    /// Actor-critic's trace decays (λ^θ, λ^w); none for REINFORCE.
    pub fn lambdas(&self) -> Option<(f64, f64)> {
        match self.algo {
            Algorithm::ActorCritic { lambda_theta, lambda_w } => Some((lambda_theta, lambda_w)),
            _ => None,
        }
    }

    /// M of the Fourier basis; none without one.
    pub fn fourier_order(&self) -> Option<usize> {
        self.fourier().map(|f| f.order)
    }

    /// A linear policy's features; none for a network.
    pub fn policy_features(&self) -> Option<PolicyFeatures> {
        self.policy.features()
    }

    /// A linear policy's θ at the start, when given.
    pub fn initial_theta(&self) -> Option<&[f64]> {
        match &self.policy {
            PolicyParam::Linear { initial_theta, .. } => initial_theta.as_deref(),
            PolicyParam::Mlp(_) => None,
        }
    }

    /// Every network of the run (the policy's first).
    fn networks(&mut self) -> Vec<&mut Network> {
        let value = self.value.as_mut().and_then(|v| v.param.network_mut());
        self.policy.network_mut().into_iter().chain(value).collect()
    }

    /// Every Fourier basis of the run (the value's first).
    fn fouriers(&mut self) -> Vec<&mut Fourier> {
        let value = self.value.as_mut().and_then(|v| v.param.fourier_mut());
        value.into_iter().chain(self.policy.fourier_mut()).collect()
    }

    /// This config with every network of `hidden` widths (a sweep's axis; nothing without one).
    pub fn with_hidden(mut self, hidden: &Hidden) -> Self {
        for net in self.networks() {
            net.hidden = hidden.clone();
        }
        self
    }

    /// This config with every Fourier basis of order `m` (a sweep's axis; nothing without one).
    pub fn with_fourier_order(mut self, m: usize) -> Self {
        for fourier in self.fouriers() {
            fourier.order = m;
        }
        self
    }

    /// This config with α_w = `alpha_w` (nothing without a value).
    pub fn with_alpha_w(mut self, alpha_w: f64) -> Self {
        if let Some(v) = self.value.as_mut() {
            v.alpha_w = alpha_w;
        }
        self
    }

    /// `runs/<env>__<algo>__<param>__s<seed>`.
    pub fn default_run_name(&self) -> String {
        let policy = self.policy_kind();
        let param = match self.value_kind() {
            Some(value) if value == policy => policy.name().to_string(),
            Some(value) => format!("{}-{}", policy.name(), value.name()),
            None => format!("{}-nobaseline", policy.name()),
        };
        format!(
            "{}__{}__{}__s{}",
            self.task_name(),
            self.algo_kind().name(),
            param,
            self.seed
        )
    }

    /// The task as it was named: its Gymnasium ID, or the environment's short name.
    pub fn task_name(&self) -> &'static str {
        self.gym_id.map_or(self.env.name(), GymId::name)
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
            gamma: 1.0,
            confidence_threshold: None,
            episodes: self.episodes.map(|_| 1),
            timesteps: self.timesteps.map(|_| 1),
            init_filter: None,
            ..self.clone()
        }
        .with_alpha_w(1.0)
    }
}

/// How long a run trains.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Budget {
    Episodes(usize),
    Timesteps(u64),
}

/// The settings of a small valid config for tests: CartPole REINFORCE, hidden 16, M = 4, one
/// episode.
#[cfg(test)]
pub(crate) fn test_given(policy: ParamKind, value: ParamKind) -> Given {
    Given {
        env: EnvKind::Cartpole,
        gym_id: None,
        max_steps: 200,
        algo: Algo::Reinforce,
        policy,
        distribution: Distribution::Softmax,
        log_std: None,
        value: Some(value),
        hidden: Some(Hidden::one(16)),
        activation: None,
        init: None,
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
        episodes: Some(1),
        timesteps: None,
        envs: None,
        n_steps: None,
        gae_lambda: None,
        ent_coef: None,
        vf_coef: None,
        max_grad_norm: None,
        normalize_advantage: None,
        normalize: None,
        lr_schedule: None,
        batch_size: None,
        n_epochs: None,
        clip_range: None,
        clip_schedule: None,
        clip_range_vf: None,
        target_kl: None,
        seed: 3,
        backend: Backend::Ndarray,
        study: Default::default(),
    }
}

/// A small valid config for tests ([`test_given`]).
#[cfg(test)]
pub(crate) fn test_config(policy: ParamKind, value: ParamKind) -> RunConfig {
    test_given(policy, value).resolve().expect("a valid test config")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn linear_given() -> Given {
        test_given(ParamKind::Linear, ParamKind::Linear)
    }

    /// The settings an algorithm's description owns are those whose giving is checked (the
    /// CLI's always-given REINFORCE flags aside), and each is a flag of `pgrad train`: a setting
    /// added to a description and not to the check, or renamed on one side, fails this.
    #[test]
    fn the_owned_settings_are_the_checked_flags() {
        use clap::Args;
        let flags: Vec<String> = TrainSettings::augment_args(clap::Command::new("train"))
            .get_arguments()
            .filter_map(|a| a.get_long().map(str::to_string))
            .collect();
        let checked: Vec<&str> = linear_given().owned_given().iter().map(|(flag, _)| *flag).collect();
        let always_given = ["update", "truncation", "no-gamma-t"];
        let mut owned: Vec<&str> = registry::DESCRIPTIONS
            .iter()
            .flat_map(|d| d.settings.iter().flat_map(|group| group.iter().copied()))
            .filter(|flag| !always_given.contains(flag))
            .collect();
        owned.sort_unstable();
        owned.dedup();
        let mut sorted = checked.clone();
        sorted.sort_unstable();
        assert_eq!(owned, sorted);
        for flag in checked.iter().chain(&always_given) {
            assert!(flags.iter().any(|f| f == flag), "--{flag} is not a flag of pgrad train");
        }
    }

    /// A setting that does not apply has no place in the config (nor in config.json); one that
    /// applies keeps its value, or gets its default.
    #[test]
    fn resolving_keeps_only_the_settings_that_apply() {
        let linear = Given {
            hidden: Some(Hidden::one(32)),
            fourier_order: Some(5),
            ..linear_given()
        }
        .resolve()
        .expect("valid");
        assert_eq!((linear.hidden(), linear.fourier_order()), (None, Some(5)));
        let json = serde_json::to_string(&linear).expect("json");
        assert!(!json.contains("hidden"), "{json}");
        let mlp = Given {
            policy: ParamKind::Mlp,
            value: Some(ParamKind::Mlp),
            hidden: None,
            fourier_order: Some(5),
            ..linear_given()
        }
        .resolve()
        .expect("valid");
        assert_eq!(
            (mlp.hidden(), mlp.fourier_order()),
            (Some(Hidden::one(128)), None),
            "the default hidden size"
        );
        let mixed = Given {
            policy: ParamKind::Mlp,
            ..linear_given()
        }
        .resolve()
        .expect("valid");
        assert!(mixed.hidden().is_some() && mixed.fourier_order().is_some());
        assert_eq!(mixed.policy_features(), None, "an MLP policy has no features setting");
        let ac = Given {
            algo: Algo::ActorCritic,
            ..linear_given()
        }
        .resolve()
        .expect("valid");
        assert_eq!(
            ac.algo,
            Algorithm::ActorCritic {
                lambda_theta: 0.0,
                lambda_w: 0.0
            },
            "only actor-critic's settings"
        );
        let json = serde_json::to_string(&ac).expect("json");
        assert!(!json.contains("update") && !json.contains("gamma_t"), "{json}");
        let corridor = Given {
            env: EnvKind::ShortCorridor,
            ..linear_given()
        }
        .resolve()
        .expect("valid");
        assert_eq!(
            corridor.fourier(),
            None,
            "a constant basis has no order, coupling or input"
        );
    }

    /// Configs in the flat layout of files written before sections (every setting stored, some
    /// that did not apply) read back as the config today's settings give.
    #[test]
    fn flat_configs_read_back_in_sections() {
        let given = linear_given();
        let today = given.clone().resolve().expect("valid");
        let mut old: serde_json::Value = serde_json::to_value(&given).expect("json");
        old["hidden"] = serde_json::json!(128);
        let text = old.to_string();
        assert_eq!(RunConfig::from_json(&text).expect("an old config reads"), today);
        let typed = serde_json::to_string(&today).expect("json");
        assert_eq!(RunConfig::from_json(&typed).expect("reads"), today);
        assert!(!typed.contains("\"algo\":\"reinforce\""), "{typed}");
        // A flat file is held to the rules of what was given.
        old["fourier_order"] = serde_json::json!(0);
        assert!(RunConfig::from_json(&old.to_string()).is_err());
    }

    /// Out of range is an error also where the setting does not apply.
    #[test]
    fn a_setting_out_of_range_is_an_error_even_where_it_does_not_apply() {
        let linear = Given {
            hidden: Some(Hidden(vec![64, 0])),
            ..linear_given()
        };
        assert!(matches!(
            linear.resolve(),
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
