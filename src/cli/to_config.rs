//! Turning flags into configs: the defaults a setting takes when it is not given (the profile's,
//! the algorithm's description's, the environment's), the grid of a sweep, and the library's
//! `run_config`.

use super::args::{OutputArgs, ReportArgs, RunArgs, SettingsArgs, SweepArgs, TrainArgs};
use crate::config::{Baseline, BudgetUnit, ConfigError, Given, ParamKind, ProfileDefaults, RunConfig, Study};
use crate::env::{ActionSpace, EnvKind};
use crate::param::{Distribution, Hidden};
use crate::sweep::{Grid, Sweep};

impl SettingsArgs {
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

    /// A flag that cannot go with the others, as one line.
    pub fn check(&self) -> Result<(), String> {
        if self.baseline == Baseline::None && self.value.is_some() {
            return Err("--value and --baseline none do not go together: without a baseline there is no value".into());
        }
        Ok(())
    }

    /// What the profile sets for these settings.
    pub fn profile_defaults(&self) -> ProfileDefaults {
        self.profile
            .defaults(self.algo, self.env, self.policy_kind(), self.value_kind())
    }

    /// The config with these settings and the given grid values (`None`: the defaults). A
    /// rollout algorithm's α_θ is its learning rate (given, else `--learning-rate`'s) and steps
    /// the value too: an α_w is an error there.
    pub fn config(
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
            env: self.env,
            max_steps: self.max_steps.unwrap_or_else(|| self.env.default_max_steps()),
            algo: self.algo,
            policy,
            distribution: self.distribution.unwrap_or(match self.env.action_space() {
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
                .unwrap_or_else(|| described.default_gamma().unwrap_or(self.env.default_gamma())),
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

impl OutputArgs {
    pub fn outputs(&self) -> crate::run::Outputs {
        crate::run::Outputs {
            checkpoints: crate::run::Cadence {
                every: self.checkpoint_every,
                seconds: self.checkpoint_minutes * 60.0,
            },
            tensorboard: !self.no_tensorboard,
        }
    }
}

impl TrainArgs {
    pub fn config(&self) -> Result<RunConfig, ConfigError> {
        self.run.config(&self.settings)
    }
}

impl RunArgs {
    fn config(&self, settings: &SettingsArgs) -> Result<RunConfig, ConfigError> {
        if let (true, Some(at)) = (settings.algo.describe().one_learning_rate(), self.alpha_theta) {
            return Err(ConfigError::OutOfRange {
                flag: "alpha-theta",
                rule: format!(
                    "left out for {}: its step size is --learning-rate",
                    settings.algo.name()
                ),
                value: at.to_string(),
            });
        }
        settings.config(
            self.alpha_theta,
            self.alpha_w,
            self.fourier_order,
            self.hidden.clone(),
            self.seed,
        )
    }
}

/// The flags of a run's config, as a library call takes them.
#[derive(clap::Parser, Debug)]
#[command(name = "pgrad::run_config")]
struct ConfigFlags {
    #[command(flatten)]
    settings: SettingsArgs,
    #[command(flatten)]
    run: RunArgs,
}

/// The config that `pgrad train --env <env> FLAGS…` would train, on `env`: one of pgrad's
/// environments or one made known by [`crate::env::register`]. `flags` are `train`'s
/// settings, with the same defaults and checks (the README's `train` table), e.g.
/// `["--algo", "ppo", "--timesteps", "20000", "--seed", "3"]`; where a run goes and how it
/// is logged are the arguments of [`crate::train::train`] instead, and `--env` is `env`.
pub fn run_config(env: EnvKind, flags: &[&str]) -> anyhow::Result<RunConfig> {
    if let Some(f) = flags.iter().find(|f| **f == "--env" || f.starts_with("--env=")) {
        crate::bail_usage!("{f}: the environment is run_config's first argument");
    }
    let parsed = <ConfigFlags as clap::Parser>::try_parse_from(std::iter::once("pgrad").chain(flags.iter().copied()))
        .map_err(|e| {
        let text = e.to_string();
        let line = text.lines().next().unwrap_or("bad flags").trim_start_matches("error: ");
        crate::error::usage(line)
    })?;
    let mut settings = parsed.settings;
    settings.env = env;
    settings.check().map_err(crate::error::usage)?;
    Ok(parsed.run.config(&settings)?)
}

impl SweepArgs {
    /// The sweep these flags ask for: the grid, and the base config of everything else (its
    /// grid settings are the grid's first values).
    pub fn sweep(&self, file: Option<Grid>) -> Result<Sweep, ConfigError> {
        let grid = self.grid(file);
        let first = |v: &Vec<f64>| v.first().copied().unwrap_or(f64::NAN);
        let one_rate = self.settings.algo.describe().one_learning_rate();
        let base = self.settings.config(
            Some(first(&grid.alpha_theta)),
            (!one_rate || !self.alpha_w.is_empty()).then(|| first(&grid.alpha_w)),
            grid.fourier_order.first().copied(),
            grid.hidden.first().cloned(),
            0,
        )?;
        Ok(Sweep { base, grid })
    }

    /// The grid from the flags, falling back to the grid file, then to the train defaults.
    pub fn grid(&self, file: Option<Grid>) -> Grid {
        let file = file.unwrap_or_default();
        let pick = |flag: &Vec<f64>, from_file: Vec<f64>, default: f64| {
            if !flag.is_empty() {
                flag.clone()
            } else if !from_file.is_empty() {
                from_file
            } else {
                vec![default]
            }
        };
        // With one learning rate, α_θ is it (α_w follows it).
        let described = self.settings.algo.describe();
        let alpha_theta = match (described.default_learning_rate(), self.settings.learning_rate) {
            (Some(_), Some((lr, _))) => lr,
            (Some(lr), None) => lr,
            (None, _) => 0.01,
        };
        Grid {
            alpha_theta: pick(&self.alpha_theta, file.alpha_theta, alpha_theta),
            alpha_w: pick(&self.alpha_w, file.alpha_w, 0.001),
            fourier_order: if !self.fourier_order.is_empty() {
                self.fourier_order.clone()
            } else if !file.fourier_order.is_empty() {
                file.fourier_order
            } else {
                vec![self.settings.profile_defaults().fourier_order]
            },
            hidden: if !self.hidden.is_empty() {
                self.hidden.clone()
            } else {
                file.hidden
            },
            seeds: self
                .seeds
                .clone()
                .map(|s| s.0)
                .unwrap_or(if file.seeds.is_empty() { vec![0] } else { file.seeds }),
            paired: self.paired || file.paired,
        }
    }
}

impl ReportArgs {
    pub fn options(&self) -> crate::report::ReportOptions {
        let defaults = crate::report::ReportOptions::new(self.methods.clone());
        crate::report::ReportOptions {
            score: self.score,
            eval_episodes: self.eval_episodes,
            stochastic: self.stochastic,
            checkpoint: self.checkpoint,
            eval_seed: self.eval_seed,
            normalize: self.normalize.clone(),
            reps: self.reps,
            curve_reps: self.curve_reps,
            confidence: self.confidence,
            seed: self.seed,
            tau: if self.tau.is_empty() {
                defaults.tau.clone()
            } else {
                self.tau.clone()
            },
            points: self.points,
            x: self.x,
            epsilon: self.epsilon,
            sweeps: self.sweeps.clone(),
            ..defaults
        }
    }
}
