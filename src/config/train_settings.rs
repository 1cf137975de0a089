//! `pgrad train`'s settings as a typed struct: what the library builds a run's config from
//! (`TrainSettings { algo: Algo::Ppo, timesteps: Some(20_000), ..TrainSettings::new(env) }`), and
//! what the command line's flags are turned into. Every field is a flag of the README's `train`
//! table, its default in its clap attribute (`TrainSettings::new` reads them there); [`TrainSettings::config`] applies the defaults
//! that depend on other settings (the profile's, the algorithm's description's, the
//! environment's) and the config's rules.

use super::flags::{algorithms_help, choice, heading, parse_count, parse_schedule, task_choice};
use super::{
    Algo, Baseline, BudgetUnit, ConfigError, Given, ParamKind, PolicyFeatures, Profile, ProfileDefaults, RunConfig,
    Schedule, Study, StudyChoice, ValueInput,
};
use crate::backend::Backend;
use crate::env::{ActionSpace, Task};
use crate::learn::{OptimizerKind, Truncation, UpdateMode};
use crate::param::{Activation, Distribution, FourierKind, Hidden, Init, LogStd};

/// The settings of one run, as `pgrad train` takes them (`None`: the default that depends on the
/// others).
#[derive(Clone, Debug, PartialEq, clap::Args)]
pub struct TrainSettings {
    /// The task: one of pgrad's environments, by its short name or its Gymnasium ID (CartPole-v1,
    /// which also sets that version's cap: 500; CartPole-v0 200).
    #[arg(long, value_parser = task_choice(), default_value = "cartpole", help_heading = heading::TASK)]
    pub env: Task,
    /// Discount γ in [0, 1] [default: 0.99; 1 on the short corridor, as in the book; 0.99 for
    /// a2c and ppo everywhere, as Stable-Baselines3].
    #[arg(long, allow_negative_numbers = true, help_heading = heading::TASK)]
    pub gamma: Option<f64>,
    /// The budget of reinforce and actor-critic, in episodes [default: 500, unless --timesteps].
    #[arg(long, allow_negative_numbers = true, help_heading = heading::TASK)]
    pub episodes: Option<usize>,
    /// The budget of a2c and ppo, in environment steps over all its environments (the last rollout is
    /// finished) [default: 100000]; reinforce and actor-critic take it instead of --episodes (the
    /// episode in which the run's steps reach it is finished).
    #[arg(long, value_parser = parse_count, allow_negative_numbers = true, help_heading = heading::TASK)]
    pub timesteps: Option<u64>,
    /// Episode cap (a time limit: truncation, not termination) [default: the environment's: 200
    /// CartPole, 500 Acrobot, 1000 short corridor, 200 MountainCar, 999 MountainCarContinuous,
    /// 200 Pendulum].
    #[arg(long, allow_negative_numbers = true, help_heading = heading::TASK)]
    pub max_steps: Option<usize>,
    /// The algorithm (what each is: `--help`).
    #[arg(long, value_parser = choice::<Algo>(), default_value = "reinforce", long_help = algorithms_help(), help_heading = heading::ALGORITHM)]
    pub algo: Algo,
    /// The optimiser of the book's algorithms' steps [default: sgd; with --profile study, adam for
    /// networks; rmsprop for a2c; adam for ppo].
    #[arg(long, value_parser = choice::<OptimizerKind>(), help_heading = heading::ALGORITHM)]
    pub optimizer: Option<OptimizerKind>,
    /// The Burn backend the modules are trained on (their records differ by backend).
    #[arg(long, value_parser = choice::<Backend>(), default_value = "ndarray", help_heading = heading::ALGORITHM)]
    pub backend: Backend,
    /// The study's own implementation choices to make, comma-separated (each off by default: the
    /// book): shifted-return, flipped-critic, logit-ascent, cosine-lr, torch-init, study-fourier,
    /// fraction-over-t-minus1.
    #[arg(long, value_parser = choice::<StudyChoice>(), value_delimiter = ',', help_heading = heading::ALGORITHM)]
    pub study: Vec<StudyChoice>,
    /// Defaults as the book's boxes (`book`) or as the study's code ran (`study`: every study
    /// choice that applies, Adam for networks, actor-critic hidden 64, M = 5 for REINFORCE and 3
    /// for actor-critic); flags given win.
    #[arg(long, value_parser = choice::<Profile>(), default_value = "book", help_heading = heading::ALGORITHM)]
    pub profile: Profile,
    /// Study choices to leave off under --profile study, comma-separated (to measure each alone).
    #[arg(long, value_parser = choice::<StudyChoice>(), value_delimiter = ',', help_heading = heading::ALGORITHM)]
    pub without: Vec<StudyChoice>,
    /// Parameterisation of both policy and value [default: linear; mlp for a2c and ppo].
    #[arg(long, value_parser = choice::<ParamKind>(), help_heading = heading::MODULES)]
    pub param: Option<ParamKind>,
    /// Policy parameterisation (overrides --param).
    #[arg(long, value_parser = choice::<ParamKind>(), help_heading = heading::MODULES)]
    pub policy: Option<ParamKind>,
    /// What π is over the actions: a softmax over discrete actions or a Gaussian over a real one
    /// (S&B §13.7: μ and ln σ as the policy's two outputs) [default: the environment's kind].
    #[arg(long, value_parser = choice::<Distribution>(), help_heading = heading::MODULES)]
    pub distribution: Option<Distribution>,
    /// A Gaussian network's ln σ: its second output, ln σ(s, θ), or one parameter initialised at
    /// 0, whatever the state (Stable-Baselines3's log_std) [default: parameter for a2c and ppo,
    /// output for the others].
    #[arg(long, value_parser = choice::<LogStd>(), help_heading = heading::MODULES)]
    pub log_std: Option<LogStd>,
    /// Value parameterisation (overrides --param).
    #[arg(long, value_parser = choice::<ParamKind>(), help_heading = heading::MODULES)]
    pub value: Option<ParamKind>,
    /// REINFORCE: with the learned value as baseline (Algorithm 1), or none (the box before it:
    /// no value module, no α_w, no value loss).
    #[arg(long, value_parser = choice::<Baseline>(), default_value = "value", help_heading = heading::MODULES)]
    pub baseline: Baseline,
    /// Features of the linear policy.
    #[arg(long, value_parser = choice::<PolicyFeatures>(), default_value = "obs", help_heading = heading::MODULES)]
    pub policy_features: PolicyFeatures,
    /// θ of the linear policy at the start, comma-separated, row-major [action, feature]
    /// [default: 0] (the book's short-corridor figures: 1.47,-1.47, π(right) ≈ 0.05).
    #[arg(long, value_delimiter = ',', allow_negative_numbers = true, help_heading = heading::MODULES)]
    pub initial_theta: Option<Vec<f64>>,
    /// Fourier basis of the linear value: the study's uncoupled one, or the full coupled basis
    /// with per-feature step sizes α/‖c‖.
    #[arg(long, value_parser = choice::<FourierKind>(), default_value = "uncoupled", help_heading = heading::MODULES)]
    pub fourier_basis: FourierKind,
    /// What the Fourier basis reads: the observation, or the raw state (Acrobot: the two angles
    /// and velocities instead of cos/sin pairs).
    #[arg(long, value_parser = choice::<ValueInput>(), default_value = "obs", help_heading = heading::MODULES)]
    pub value_input: ValueInput,
    /// The networks' nonlinearity after each hidden layer [default: relu; tanh for a2c and ppo].
    #[arg(long, value_parser = choice::<Activation>(), help_heading = heading::MODULES)]
    pub activation: Option<Activation>,
    /// How the networks' layers start: Xavier-uniform with zero biases, or orthogonal with zero
    /// biases and Stable-Baselines3's gains (√2 hidden, 0.01 the policy's output, 1 the value's)
    /// [default: xavier; orthogonal for a2c and ppo].
    #[arg(long, value_parser = choice::<Init>(), help_heading = heading::MODULES)]
    pub init: Option<Init>,
    /// REINFORCE: sequential per-step updates (the pseudo-code) or one batched update per episode.
    #[arg(long, value_parser = choice::<UpdateMode>(), default_value = "step", help_heading = heading::REINFORCE)]
    pub update: UpdateMode,
    /// REINFORCE: bootstrap the return of a time-limited episode with v̂(S_T), or use the plain
    /// Monte-Carlo return as the study did.
    #[arg(long, value_parser = choice::<Truncation>(), default_value = "ignore", help_heading = heading::REINFORCE)]
    pub truncation: Truncation,
    /// REINFORCE: drop Algorithm 1's γ^t factor from the θ update.
    #[arg(long, help_heading = heading::REINFORCE)]
    pub no_gamma_t: bool,
    /// Actor-critic: decay λ^θ of the policy's eligibility trace, in [0, 1] [default: 0, one-step].
    #[arg(long, allow_negative_numbers = true, help_heading = heading::ACTOR_CRITIC)]
    pub lambda_theta: Option<f64>,
    /// Actor-critic: decay λ^w of the value's eligibility trace, in [0, 1] [default: 0, one-step].
    #[arg(long, allow_negative_numbers = true, help_heading = heading::ACTOR_CRITIC)]
    pub lambda_w: Option<f64>,
    /// a2c, ppo: environments stepped in lock-step, each with its own reset stream [default: 1].
    #[arg(long, allow_negative_numbers = true, help_heading = heading::ROLLOUT)]
    pub envs: Option<usize>,
    /// a2c, ppo: steps of each environment per rollout [default: 5; 2048 for ppo].
    #[arg(long, allow_negative_numbers = true, help_heading = heading::ROLLOUT)]
    pub n_steps: Option<usize>,
    /// a2c, ppo: GAE's λ in [0, 1] (1: n-step returns; 0: one-step TD) [default: 1; 0.95 for
    /// ppo].
    #[arg(long, allow_negative_numbers = true, help_heading = heading::ROLLOUT)]
    pub gae_lambda: Option<f64>,
    /// a2c, ppo: the entropy bonus's weight [default: 0].
    #[arg(long, allow_negative_numbers = true, help_heading = heading::ROLLOUT)]
    pub ent_coef: Option<f64>,
    /// a2c, ppo: the value loss's weight [default: 0.5].
    #[arg(long, allow_negative_numbers = true, help_heading = heading::ROLLOUT)]
    pub vf_coef: Option<f64>,
    /// a2c, ppo: clip each gradient step's global norm (policy and value together) at this
    /// [default: 0.5].
    #[arg(long, allow_negative_numbers = true, help_heading = heading::ROLLOUT)]
    pub max_grad_norm: Option<f64>,
    /// a2c, ppo: normalise the advantages over each update's batch (PPO's: each minibatch of
    /// more than one sample); `--normalize-advantage false` turns it off [default: off for a2c,
    /// on for ppo].
    #[arg(long, num_args = 0..=1, default_missing_value = "true", value_parser = clap::value_parser!(bool), help_heading = heading::ROLLOUT)]
    pub normalize_advantage: Option<bool>,
    /// a2c, ppo: normalise observations (running mean and variance, clipped at ±10) and rewards (by
    /// the running standard deviation of the discounted return, clipped at ±10) as
    /// Stable-Baselines3's VecNormalize does; the statistics are saved with the checkpoint.
    #[arg(long, help_heading = heading::ROLLOUT)]
    pub normalize: bool,
    /// a2c, ppo: the learning rate of its one optimiser, constant (0.0007) or linear to 0 over
    /// the budget as the zoo writes it (lin_0.0007) [default: 0.0007 for a2c, 0.0003 for ppo].
    #[arg(long, value_parser = parse_schedule, allow_negative_numbers = true, help_heading = heading::ROLLOUT)]
    pub learning_rate: Option<(f64, Schedule)>,
    /// ppo: samples per gradient step; each epoch's last minibatch may be short [default: 64].
    #[arg(long, allow_negative_numbers = true, help_heading = heading::PPO)]
    pub batch_size: Option<usize>,
    /// ppo: passes over each rollout [default: 10].
    #[arg(long, allow_negative_numbers = true, help_heading = heading::PPO)]
    pub n_epochs: Option<usize>,
    /// ppo: ε of the clipped surrogate, constant (0.2) or linear to 0 over the budget (lin_0.2)
    /// [default: 0.2].
    #[arg(long, value_parser = parse_schedule, allow_negative_numbers = true, help_heading = heading::PPO)]
    pub clip_range: Option<(f64, Schedule)>,
    /// ppo: clip each value prediction to ± this around the rollout's [default: no clipping].
    #[arg(long, allow_negative_numbers = true, help_heading = heading::PPO)]
    pub clip_range_vf: Option<f64>,
    /// ppo: stop training on a rollout once a minibatch's approx_kl exceeds 1.5 × this, checked
    /// before each step [default: no limit].
    #[arg(long, allow_negative_numbers = true, help_heading = heading::PPO)]
    pub target_kl: Option<f64>,
    /// Floor π at ε for acting and in ∇ln π, as the book's authors' short-corridor code does
    /// (0.05 there); ε in (0, 1/actions).
    #[arg(long, allow_negative_numbers = true, help_heading = heading::ACTING)]
    pub pi_floor: Option<f64>,
    /// Act greedily when max_a π(a|s) ≥ p (the study's exploration experiment); p in (0, 1].
    #[arg(long, allow_negative_numbers = true, help_heading = heading::ACTING)]
    pub confidence_threshold: Option<f64>,
    /// Re-draw the initial parameters while all of K evaluation episodes return the environment's
    /// minimum (the study's Acrobot practice); the draws are reported.
    #[arg(long, allow_negative_numbers = true, help_heading = heading::ACTING)]
    pub init_filter: Option<usize>,
    /// Draws the initialisation filter may make before the run fails.
    #[arg(long, default_value_t = 20, allow_negative_numbers = true, help_heading = heading::ACTING)]
    pub init_filter_tries: usize,
    /// Hidden units of the MLPs, layer by layer.
    #[arg(skip)]
    pub hidden: Option<Hidden>,
    /// Fourier order M of the linear value.
    #[arg(skip)]
    pub fourier_order: Option<usize>,
    /// Policy step size α_θ (a2c, ppo: see `learning_rate`).
    #[arg(skip)]
    pub alpha_theta: Option<f64>,
    /// Value step size α_w.
    #[arg(skip)]
    pub alpha_w: Option<f64>,
    #[arg(skip)]
    pub seed: u64,
}

impl TrainSettings {
    /// `pgrad train --env <env>`'s settings: every flag at its default, as the flags' own
    /// definitions give them (so the library's defaults and the command line's are one list).
    pub fn new(env: impl Into<Task>) -> Self {
        use clap::{Args, FromArgMatches};
        let matches = TrainSettings::augment_args(clap::Command::new("train"))
            .try_get_matches_from(["train"])
            .expect("every flag has a default or is optional");
        let defaults = TrainSettings::from_arg_matches(&matches).expect("the defaults parse");
        TrainSettings {
            env: env.into(),
            ..defaults
        }
    }
}

impl TrainSettings {
    /// The parameterisation of both modules unless one is given: linear, or networks for a2c and ppo.
    fn param(&self) -> ParamKind {
        self.param.unwrap_or(self.algo.describe().default_param())
    }

    fn policy_kind(&self) -> ParamKind {
        self.policy.unwrap_or(self.param())
    }

    /// None without a baseline.
    fn value_kind(&self) -> Option<ParamKind> {
        (self.baseline == Baseline::Value).then(|| self.value.unwrap_or(self.param()))
    }

    /// A setting that cannot go with the others, as one line.
    pub fn check(&self) -> Result<(), String> {
        if self.baseline == Baseline::None && self.value.is_some() {
            return Err("--value and --baseline none do not go together: without a baseline there is no value".into());
        }
        Ok(())
    }

    /// What the profile sets for these settings.
    pub fn profile_defaults(&self) -> ProfileDefaults {
        self.profile
            .defaults(self.algo, self.env.env, self.policy_kind(), self.value_kind())
    }

    /// The config of these settings, as `pgrad train` makes it: with one learning rate (a2c,
    /// ppo), `learning_rate` is it and an α_θ or α_w is an error.
    pub fn config(&self) -> Result<RunConfig, ConfigError> {
        self.check().map_err(ConfigError::Rule)?;
        if let (true, Some(at)) = (self.algo.describe().one_learning_rate(), self.alpha_theta) {
            return Err(ConfigError::OutOfRange {
                flag: "alpha-theta",
                rule: format!("left out for {}: its step size is --learning-rate", self.algo.name()),
                value: at.to_string(),
            });
        }
        self.config_at(
            self.alpha_theta,
            self.alpha_w,
            self.fourier_order,
            self.hidden.clone(),
            self.seed,
        )
    }

    /// The config with these settings and the given grid values (`None`: the defaults): a
    /// sweep's. With one learning rate, α_θ is it (given, else `learning_rate`'s) and steps the
    /// value too: an α_w is an error there.
    pub fn config_at(
        &self,
        alpha_theta: Option<f64>,
        alpha_w: Option<f64>,
        fourier_order: Option<usize>,
        hidden: Option<Hidden>,
        seed: u64,
    ) -> Result<RunConfig, ConfigError> {
        let profile = self.profile_defaults();
        let (policy, value) = (self.policy_kind(), self.value_kind());
        let described = self.algo.describe();
        let steps_only = described.budget == BudgetUnit::Timesteps;
        if let (true, Some(aw)) = (described.one_learning_rate(), alpha_w) {
            return Err(ConfigError::OutOfRange {
                flag: "alpha-w",
                rule: format!(
                    "left out for {}: its one optimiser steps both modules at --learning-rate",
                    self.algo.name()
                ),
                value: aw.to_string(),
            });
        }
        let (alpha_theta, alpha_w) = match described.default_learning_rate() {
            Some(default) => {
                let lr = alpha_theta.or(self.learning_rate.map(|(lr, _)| lr)).unwrap_or(default);
                (lr, lr)
            }
            None => (alpha_theta.unwrap_or(0.01), alpha_w.unwrap_or(0.001)),
        };
        let study = (profile.study.without(&self.without) | Study::with(&self.study)).for_run(self.algo, policy, value);
        Given {
            env: self.env.env,
            gym_id: self.env.gym_id,
            max_steps: self.max_steps.unwrap_or_else(|| self.env.default_max_steps()),
            algo: self.algo,
            policy,
            distribution: self.distribution.unwrap_or(match self.env.env.action_space() {
                ActionSpace::Discrete(_) => Distribution::Softmax,
                ActionSpace::Interval { .. } => Distribution::Gaussian,
            }),
            log_std: self.log_std,
            value,
            hidden: Some(hidden.unwrap_or(profile.hidden.clone())),
            activation: self.activation,
            init: self.init,
            fourier_order: Some(fourier_order.unwrap_or(profile.fourier_order)),
            fourier_basis: Some(self.fourier_basis),
            value_input: Some(self.value_input),
            policy_features: Some(self.policy_features),
            initial_theta: self.initial_theta.clone(),
            alpha_theta,
            alpha_w: value.map(|_| alpha_w),
            gamma: self
                .gamma
                .unwrap_or_else(|| described.default_gamma().unwrap_or(self.env.env.default_gamma())),
            update: Some(self.update),
            truncation: Some(self.truncation),
            gamma_t: Some(!self.no_gamma_t),
            lambda_theta: self.lambda_theta,
            lambda_w: self.lambda_w,
            optimizer: self.optimizer.unwrap_or(profile.optimizer),
            pi_floor: self.pi_floor,
            confidence_threshold: self.confidence_threshold,
            init_filter: self.init_filter,
            init_filter_tries: self.init_filter_tries,
            // An episodic run's budget is --episodes, or --timesteps instead where given.
            episodes: if steps_only || self.timesteps.is_some() {
                self.episodes
            } else {
                Some(self.episodes.unwrap_or(500))
            },
            timesteps: if steps_only {
                Some(self.timesteps.unwrap_or(100_000))
            } else {
                self.timesteps
            },
            envs: self.envs,
            n_steps: self.n_steps,
            gae_lambda: self.gae_lambda,
            ent_coef: self.ent_coef,
            vf_coef: self.vf_coef,
            max_grad_norm: self.max_grad_norm,
            normalize_advantage: self.normalize_advantage,
            normalize: self.normalize.then_some(true),
            lr_schedule: self.learning_rate.map(|(_, schedule)| schedule),
            batch_size: self.batch_size,
            n_epochs: self.n_epochs,
            clip_range: self.clip_range.map(|(eps, _)| eps),
            clip_schedule: self.clip_range.map(|(_, schedule)| schedule),
            clip_range_vf: self.clip_range_vf,
            target_kl: self.target_kl,
            seed,
            backend: self.backend,
            study,
        }
        .resolve()
    }
}
