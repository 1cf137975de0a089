//! Whether a config can run: each section of settings checks its own rules, in the order the
//! sections are listed in [`RunConfig::validate`]. An error names the flag that was given. (The
//! rules on what was given but may not apply are [`super::Given`]'s.)

use super::registry::{Algorithm, Networks};
use super::sections::PolicyParam;
use super::{
    ParamKind, RunConfig, ValueInput, MAX_EPISODES, MAX_FOURIER_FEATURES, MAX_FOURIER_ORDER, MAX_HIDDEN,
    MAX_STEPS_LIMIT, MAX_TIMESTEPS,
};
use crate::env::ActionSpace;
use crate::learn::Truncation;
use crate::param::{Distribution, FourierKind, LinearPolicy, LogStd, PolicySpec};

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum ConfigError {
    #[error("--{flag} must be {rule}, got {value}")]
    OutOfRange {
        flag: &'static str,
        rule: String,
        value: String,
    },
    /// Settings that do not go together, said in one line.
    #[error("{0}")]
    Rule(String),
    #[error("--{flag} does not apply to {algo}: it is a setting of {owners}")]
    NotApplicable {
        flag: &'static str,
        algo: &'static str,
        owners: String,
    },
}

pub(super) fn out_of_range(flag: &'static str, rule: impl Into<String>, value: impl std::fmt::Display) -> ConfigError {
    ConfigError::OutOfRange {
        flag,
        rule: rule.into(),
        value: value.to_string(),
    }
}

/// Hidden units: 1 to [`MAX_HIDDEN`] (a sweep's axis and `--hidden`, also where no network uses it).
pub fn check_hidden(h: usize) -> Result<(), ConfigError> {
    if h == 0 || h > MAX_HIDDEN {
        return Err(out_of_range("hidden", format!("between 1 and {MAX_HIDDEN}"), h));
    }
    Ok(())
}

/// The Fourier order M: 1 to [`MAX_FOURIER_ORDER`] (also where no basis uses it).
pub fn check_fourier_order(m: usize) -> Result<(), ConfigError> {
    if m == 0 || m > MAX_FOURIER_ORDER {
        return Err(out_of_range(
            "fourier-order",
            format!("between 1 and {MAX_FOURIER_ORDER} (higher frequencies alias the state's scale)"),
            m,
        ));
    }
    Ok(())
}

impl RunConfig {
    /// Every rule a config must meet to run, section by section.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.validate_step_sizes()?;
        self.validate_distribution()?;
        self.validate_baseline()?;
        self.validate_budget()?;
        self.validate_model()?;
        self.validate_study()?;
        self.validate_behaviour()
    }

    /// α_θ and α_w: finite and positive.
    fn validate_step_sizes(&self) -> Result<(), ConfigError> {
        let step = |flag, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(out_of_range(flag, "a finite number > 0", v))
            }
        };
        if self.algo_kind().describe().one_learning_rate() {
            step("learning-rate", self.alpha_theta)?;
            // One optimiser steps both modules at one rate.
            if let Some(alpha_w) = self.alpha_w().filter(|&a| a != self.alpha_theta) {
                return Err(out_of_range("alpha-w", "the learning rate (one optimiser)", alpha_w));
            }
            return Ok(());
        }
        step("alpha-theta", self.alpha_theta)?;
        if let Some(alpha_w) = self.alpha_w() {
            step("alpha-w", alpha_w)?;
        }
        Ok(())
    }

    /// The distribution fits the action space, and discrete-only settings are not given with a
    /// Gaussian.
    fn validate_distribution(&self) -> Result<(), ConfigError> {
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
        if self.log_std == LogStd::Parameter && !(gaussian && self.policy_kind() == ParamKind::Mlp) {
            return Err(out_of_range(
                "log-std",
                "output unless the policy is a Gaussian network (--distribution gaussian, --param mlp)",
                "parameter",
            ));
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
        Ok(())
    }

    /// What needs a value module has one.
    fn validate_baseline(&self) -> Result<(), ConfigError> {
        if self.value.is_some() {
            return Ok(());
        }
        if self.algo_kind().describe().networks == Networks::ActorCritic {
            return Err(out_of_range(
                "baseline",
                format!("value for {} (its critic is the value)", self.algo_kind().name()),
                "none",
            ));
        }
        match self.algo {
            Algorithm::Reinforce {
                truncation: Truncation::Bootstrap,
                ..
            } => Err(out_of_range(
                "truncation",
                "ignore without a baseline (the bootstrap is the value's)",
                "bootstrap",
            )),
            _ => Ok(()),
        }
    }

    /// γ, the episode count and the cap.
    fn validate_budget(&self) -> Result<(), ConfigError> {
        if !(0.0..=1.0).contains(&self.gamma) {
            return Err(out_of_range("gamma", "in [0, 1]", self.gamma));
        }
        let steps_only = self.algo_kind().describe().budget == super::BudgetUnit::Timesteps;
        match (steps_only, self.episodes, self.timesteps) {
            (false, Some(e), None) => {
                if e == 0 || e > MAX_EPISODES {
                    return Err(out_of_range("episodes", format!("between 1 and {MAX_EPISODES}"), e));
                }
            }
            (true, None, Some(t)) => {
                if t == 0 || t > MAX_TIMESTEPS {
                    return Err(out_of_range("timesteps", format!("between 1 and {MAX_TIMESTEPS}"), t));
                }
            }
            (false, None, Some(t)) => {
                if t == 0 || t > MAX_TIMESTEPS {
                    return Err(out_of_range("timesteps", format!("between 1 and {MAX_TIMESTEPS}"), t));
                }
                if self.study.cosine_lr {
                    // Its period is the run's episodes.
                    return Err(out_of_range(
                        "study",
                        "without cosine-lr under --timesteps (its period is --episodes)",
                        "cosine-lr",
                    ));
                }
            }
            (false, _, _) => {
                return Err(out_of_range(
                    "episodes",
                    format!("the budget of {} (and --timesteps left out)", self.algo_kind().name()),
                    "missing",
                ))
            }
            (true, _, _) => {
                return Err(out_of_range(
                    "timesteps",
                    format!("the budget of {} (and --episodes left out)", self.algo_kind().name()),
                    "missing",
                ))
            }
        }
        if self.max_steps == 0 || self.max_steps > MAX_STEPS_LIMIT {
            return Err(out_of_range(
                "max-steps",
                format!("between 1 and {MAX_STEPS_LIMIT}"),
                self.max_steps,
            ));
        }
        Ok(())
    }

    /// The parameterisations: the basis's size and the initial θ's.
    fn validate_model(&self) -> Result<(), ConfigError> {
        if let Some(fourier) = self.fourier() {
            let basis = self.basis(Some(fourier));
            let n = basis.dim();
            if n > MAX_FOURIER_FEATURES {
                return Err(out_of_range(
                    "fourier-order",
                    format!(
                        "small enough for at most {MAX_FOURIER_FEATURES} coupled features ((M + 1)^{} = {n})",
                        basis.inputs()
                    ),
                    fourier.order,
                ));
            }
        }
        if let PolicyParam::Linear {
            initial_theta: Some(theta),
            ..
        } = &self.policy
        {
            let spec = self.model_spec();
            let d = match &spec.policy {
                PolicySpec::Linear { bias, basis, .. } => {
                    LinearPolicy::feature_count(spec.obs_dim, *bias, basis.as_ref())
                }
                PolicySpec::Mlp(_) => 0,
            };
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
        Ok(())
    }

    /// The study's choices that cannot go with another setting.
    fn validate_study(&self) -> Result<(), ConfigError> {
        if self.study.torch_init && self.network().is_some_and(|n| n.init != crate::param::Init::Xavier) {
            return Err(out_of_range(
                "study",
                "without torch-init when --init is given (both say how the networks start)",
                "torch-init",
            ));
        }
        if self.study.study_fourier
            && self
                .fourier()
                .is_some_and(|f| f.input != ValueInput::Obs || f.coupling != FourierKind::Uncoupled)
        {
            return Err(out_of_range(
                "study",
                "without study-fourier unless the basis is the uncoupled one over observations",
                "study-fourier",
            ));
        }
        if self.study.shifted_return
            && matches!(
                self.algo,
                Algorithm::Reinforce {
                    truncation: Truncation::Bootstrap,
                    ..
                }
            )
        {
            return Err(out_of_range(
                "study",
                "without shifted-return when --truncation bootstrap (the study's return has no bootstrap)",
                "shifted-return",
            ));
        }
        Ok(())
    }

    /// How the policy acts: the π floor and the confidence threshold.
    fn validate_behaviour(&self) -> Result<(), ConfigError> {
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
}
