//! One description per algorithm: what the CLI, the config's rules, the profiles, sweeps and the
//! logs need to know of an algorithm, said once. Code that must treat algorithms differently
//! asks the description for the property it depends on (its budget, its step sizes, its
//! networks, its settings), never for the algorithm's name. Adding an algorithm is its learner
//! (with its settings' struct), its registration here (a name in [`Algo`], its section in
//! [`Algorithm`] and the learner it builds, and its [`Description`]), its tests and the README;
//! a flag of its own adds the flag to `TrainSettings`, `Given` and the table of `SETTINGS`.

use super::{Given, ParamKind, RunConfig};
use crate::env::EnvKind;
use crate::learn::{A2c, ActorCritic, Learner, OptimizerKind, Ppo, PpoSettings, Rollout, Truncation, UpdateMode};
use crate::param::{Activation, Hidden, Init, LogStd};
use serde::{Deserialize, Serialize};

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Algo {
    /// REINFORCE with baseline (Algorithm 1).
    Reinforce,
    /// One-step actor-critic (Algorithm 2).
    ActorCritic,
    /// Advantage actor-critic on rollouts of N environments, as Stable-Baselines3 runs it.
    A2c,
    /// Proximal policy optimisation (clipped surrogate) on rollouts, as Stable-Baselines3 runs it.
    Ppo,
}

/// The algorithm, with the settings only it has.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum Algorithm {
    /// REINFORCE, with baseline (Algorithm 1) or without.
    Reinforce {
        update: UpdateMode,
        truncation: Truncation,
        /// Algorithm 1's γ^t factor.
        gamma_t: bool,
    },
    /// Actor-critic: one-step (Algorithm 2) when both λs are 0, else with eligibility traces.
    ActorCritic {
        /// The decay λ^θ of the policy's eligibility trace.
        lambda_theta: f64,
        /// The decay λ^w of the value's eligibility trace.
        lambda_w: f64,
    },
    /// A2C: one update per rollout of n steps × N environments (its step size is α_θ, shared
    /// by the value).
    A2c(Rollout),
    /// PPO: n_epochs passes over each rollout in minibatches, with the clipped surrogate (its
    /// step size is α_θ, shared by the value).
    Ppo(PpoSettings),
}

impl Algorithm {
    pub fn kind(&self) -> Algo {
        match self {
            Algorithm::Reinforce { .. } => Algo::Reinforce,
            Algorithm::ActorCritic { .. } => Algo::ActorCritic,
            Algorithm::A2c(_) => Algo::A2c,
            Algorithm::Ppo(_) => Algo::Ppo,
        }
    }

    /// The learner this section trains with, in `config`'s run.
    pub fn learner(&self, config: &RunConfig) -> Box<dyn Learner> {
        match self {
            Algorithm::Reinforce {
                update,
                truncation,
                gamma_t,
            } => Box::new(config.reinforce_with(*update, *truncation, *gamma_t)),
            Algorithm::ActorCritic { lambda_theta, lambda_w } => Box::new(ActorCritic {
                study: config.study.code(),
                lambda_theta: *lambda_theta,
                lambda_w: *lambda_w,
            }),
            Algorithm::A2c(rollout) => Box::new(A2c::new(rollout.clone(), config.max_steps)),
            Algorithm::Ppo(ppo) => Box::new(Ppo::new(ppo.clone(), config.max_steps)),
        }
    }

    /// The rollout settings of an algorithm shaped by rollouts.
    pub fn rollout(&self) -> Option<&Rollout> {
        match self {
            Algorithm::A2c(rollout) => Some(rollout),
            Algorithm::Ppo(ppo) => Some(&ppo.rollout),
            Algorithm::Reinforce { .. } | Algorithm::ActorCritic { .. } => None,
        }
    }

    /// PPO's own settings.
    pub fn ppo(&self) -> Option<&PpoSettings> {
        match self {
            Algorithm::Ppo(ppo) => Some(ppo),
            _ => None,
        }
    }
}

/// What a run's budget counts.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BudgetUnit {
    /// Episodes (`--episodes`), or environment steps (`--timesteps`) where those are given.
    Episodes,
    /// Environment steps alone (`--timesteps`).
    Timesteps,
}

/// What an algorithm learns from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Data {
    /// Whole episodes, each generated before its updates.
    Episodes,
    /// Each transition as it happens.
    Steps,
    /// Rollouts of n steps in each of N environments.
    Rollouts,
}

/// The modules an algorithm learns.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Networks {
    /// The policy π, and the value v̂ as a baseline that may be left out (`--baseline none`).
    PolicyAndBaseline,
    /// The policy π and its critic, the value v̂, which it cannot do without.
    ActorCritic,
}

/// Whose form of the algorithm pgrad runs, and so its step sizes and defaults.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Form {
    /// Sutton & Barto's box: a step size per module (α_θ, α_w), the profile's optimiser, linear
    /// modules unless told otherwise, and the study's choices under `--profile study`.
    Book,
    /// Stable-Baselines3's: one optimiser over θ and w at one `--learning-rate`, tanh networks
    /// with orthogonal initialisation, a Gaussian's ln σ a parameter, and SB3's defaults.
    Sb3 {
        learning_rate: f64,
        optimizer: OptimizerKind,
    },
}

/// What an algorithm writes per update (`updates.csv` and TensorBoard's `train/` tags).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Updates {
    /// SB3's tag for the policy loss of this algorithm.
    pub policy_loss_tag: &'static str,
    /// PPO's clip range, approx_kl and clip fraction.
    pub clipping: bool,
}

#[derive(Clone, Copy, Debug)]
pub struct Description {
    pub algo: Algo,
    /// Its `--algo` name.
    pub name: &'static str,
    /// What it is, for `--help`.
    pub summary: &'static str,
    pub budget: BudgetUnit,
    pub data: Data,
    pub networks: Networks,
    pub form: Form,
    /// The settings only it, or it and some others, take (their flags, in groups): given to an
    /// algorithm that does not take them, they are an error ([`Description::refuses`]).
    pub settings: &'static [&'static [&'static str]],
    /// Its rows of `updates.csv`; none for an algorithm that logs per episode alone.
    pub updates: Option<Updates>,
    /// Its section of a run's config from the settings given, with its defaults for the rest
    /// (SB3's where SB3 has the algorithm).
    pub section: fn(&Given) -> Algorithm,
    /// Its networks' hidden widths on `env` when none are given.
    pub hidden: fn(EnvKind) -> Hidden,
}

/// The settings of every algorithm shaped by rollouts (SB3's `OnPolicyAlgorithm`).
const ROLLOUT: &[&str] = &[
    "envs",
    "n-steps",
    "gae-lambda",
    "ent-coef",
    "vf-coef",
    "max-grad-norm",
    "normalize-advantage",
    "normalize",
    "learning-rate",
];

/// The settings of the algorithms that learn from whole episodes or single steps.
const EPISODIC: &[&str] = &["init-filter"];

pub const DESCRIPTIONS: &[Description] = &[
    Description {
        algo: Algo::Reinforce,
        name: "reinforce",
        summary: "REINFORCE, with baseline (Algorithm 1, S&B §13.4) or without (§13.3)",
        budget: BudgetUnit::Episodes,
        data: Data::Episodes,
        networks: Networks::PolicyAndBaseline,
        form: Form::Book,
        settings: &[&["update", "truncation", "no-gamma-t"], EPISODIC],
        updates: None,
        section: |given| Algorithm::Reinforce {
            update: given.update.unwrap_or_default(),
            truncation: given.truncation.unwrap_or_default(),
            gamma_t: given.gamma_t.unwrap_or(true),
        },
        hidden: |_| Hidden::one(128),
    },
    Description {
        algo: Algo::ActorCritic,
        name: "actor-critic",
        summary: "one-step actor-critic (Algorithm 2, S&B §13.5), or with eligibility traces",
        budget: BudgetUnit::Episodes,
        data: Data::Steps,
        networks: Networks::ActorCritic,
        form: Form::Book,
        settings: &[&["lambda-theta", "lambda-w"], EPISODIC],
        updates: None,
        section: |given| Algorithm::ActorCritic {
            lambda_theta: given.lambda_theta.unwrap_or(0.0),
            lambda_w: given.lambda_w.unwrap_or(0.0),
        },
        hidden: |env| Hidden::one(super::study::facts::actor_critic_hidden(env)),
    },
    Description {
        algo: Algo::A2c,
        name: "a2c",
        summary: "advantage actor-critic on rollouts of N environments, as Stable-Baselines3 runs it",
        budget: BudgetUnit::Timesteps,
        data: Data::Rollouts,
        networks: Networks::ActorCritic,
        form: Form::Sb3 {
            learning_rate: 7e-4,
            optimizer: OptimizerKind::Rmsprop,
        },
        settings: &[ROLLOUT],
        updates: Some(Updates {
            policy_loss_tag: "train/policy_loss",
            clipping: false,
        }),
        // SB3's A2C: n_steps 5, λ 1, advantages as they are.
        section: |given| Algorithm::A2c(given.rollout(5, 1.0, false)),
        hidden: |_| Hidden(vec![64, 64]),
    },
    Description {
        algo: Algo::Ppo,
        name: "ppo",
        summary: "proximal policy optimisation (clipped surrogate) on rollouts, as Stable-Baselines3 runs it",
        budget: BudgetUnit::Timesteps,
        data: Data::Rollouts,
        networks: Networks::ActorCritic,
        form: Form::Sb3 {
            learning_rate: 3e-4,
            optimizer: OptimizerKind::Adam,
        },
        settings: &[
            ROLLOUT,
            &["batch-size", "n-epochs", "clip-range", "clip-range-vf", "target-kl"],
        ],
        updates: Some(Updates {
            policy_loss_tag: "train/policy_gradient_loss",
            clipping: true,
        }),
        // SB3's PPO.
        section: |given| {
            Algorithm::Ppo(PpoSettings {
                rollout: given.rollout(2048, 0.95, true),
                batch_size: given.batch_size.unwrap_or(64),
                n_epochs: given.n_epochs.unwrap_or(10),
                clip_range: given.clip_range.unwrap_or(0.2),
                clip_schedule: given.clip_schedule.unwrap_or_default(),
                clip_range_vf: given.clip_range_vf,
                target_kl: given.target_kl,
            })
        },
        hidden: |_| Hidden(vec![64, 64]),
    },
];

impl Algo {
    /// Its description.
    pub fn describe(self) -> &'static Description {
        DESCRIPTIONS
            .iter()
            .find(|d| d.algo == self)
            .expect("every algorithm is described")
    }

    pub fn name(self) -> &'static str {
        self.describe().name
    }
}

impl crate::choices::Choices for Algo {
    const ALL: &'static [Self] = &[Algo::Reinforce, Algo::ActorCritic, Algo::A2c, Algo::Ppo];
}

impl Description {
    /// One optimiser steps θ and w at one learning rate (no α_w of its own).
    pub fn one_learning_rate(&self) -> bool {
        matches!(self.form, Form::Sb3 { .. })
    }

    /// The learning rate when none is given: SB3's, for an algorithm in its form.
    pub fn default_learning_rate(&self) -> Option<f64> {
        match self.form {
            Form::Sb3 { learning_rate, .. } => Some(learning_rate),
            Form::Book => None,
        }
    }

    /// γ when none is given: SB3's 0.99 in its form; none where it is the environment's.
    pub fn default_gamma(&self) -> Option<f64> {
        match self.form {
            Form::Sb3 { .. } => Some(0.99),
            Form::Book => None,
        }
    }

    /// Its optimiser whatever the profile (SB3's), or none where the profile chooses.
    pub fn optimizer(&self) -> Option<OptimizerKind> {
        match self.form {
            Form::Sb3 { optimizer, .. } => Some(optimizer),
            Form::Book => None,
        }
    }

    /// Both modules' parameterisation when none is given.
    pub fn default_param(&self) -> ParamKind {
        match self.form {
            Form::Sb3 { .. } => ParamKind::Mlp,
            Form::Book => ParamKind::Linear,
        }
    }

    /// A network's activation and initialisation when none is given: SB3's, or the study's.
    pub fn network_defaults(&self) -> (Activation, Init) {
        match self.form {
            Form::Sb3 { .. } => (Activation::Tanh, Init::Orthogonal),
            Form::Book => (Activation::Relu, Init::Xavier),
        }
    }

    /// A Gaussian MLP policy's ln σ when none is given: a parameter in SB3's form.
    pub fn gaussian_mlp_log_std(&self) -> LogStd {
        match self.form {
            Form::Sb3 { .. } => LogStd::Parameter,
            Form::Book => LogStd::Output,
        }
    }

    /// The study's choices apply only to the study's own algorithms.
    pub fn has_study_choices(&self) -> bool {
        self.form == Form::Book
    }

    pub fn takes(&self, flag: &str) -> bool {
        self.settings.iter().any(|group| group.contains(&flag))
    }

    /// Whether `flag`, one of some algorithm's own settings, is an error given to this one.
    /// The book's algorithms let each other's settings pass (ignored): the files written before
    /// sections stored every setting of a run, those that did not apply among them.
    pub fn refuses(&self, flag: &str) -> bool {
        let owners: Vec<&Description> = DESCRIPTIONS.iter().filter(|d| d.takes(flag)).collect();
        let among_the_books = self.form == Form::Book && owners.iter().all(|d| d.form == Form::Book);
        !(owners.is_empty() || self.takes(flag) || among_the_books)
    }

    /// The names of the algorithms that take `flag`, for an error: "ppo", "a2c and ppo".
    pub fn owners(flag: &str) -> String {
        let names: Vec<&str> = DESCRIPTIONS.iter().filter(|d| d.takes(flag)).map(|d| d.name).collect();
        match names.split_last() {
            Some((last, [])) => last.to_string(),
            Some((last, rest)) => format!("{} and {last}", rest.join(", ")),
            None => String::new(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::choices::Choices;

    #[test]
    fn every_algorithm_has_one_description() {
        for &algo in Algo::ALL {
            assert_eq!(DESCRIPTIONS.iter().filter(|d| d.algo == algo).count(), 1, "{algo:?}");
            assert_eq!(algo.describe().algo, algo);
        }
        assert_eq!(DESCRIPTIONS.len(), Algo::ALL.len());
    }

    /// The rules on settings as they were before the registry: a rollout or PPO setting is an
    /// error elsewhere, an episodic one for a rollout algorithm, and the book's algorithms let
    /// each other's pass.
    #[test]
    fn which_settings_are_refused() {
        let (reinforce, ac, a2c, ppo) = (
            Algo::Reinforce.describe(),
            Algo::ActorCritic.describe(),
            Algo::A2c.describe(),
            Algo::Ppo.describe(),
        );
        assert!(a2c.refuses("batch-size") && reinforce.refuses("batch-size") && !ppo.refuses("batch-size"));
        assert!(reinforce.refuses("envs") && ac.refuses("n-steps") && !a2c.refuses("envs"));
        assert!(a2c.refuses("lambda-theta") && ppo.refuses("init-filter"));
        assert!(!reinforce.refuses("lambda-theta") && !ac.refuses("update") && !ac.refuses("init-filter"));
        assert!(!ppo.refuses("gamma"), "a setting of every algorithm is no one's own");
        assert_eq!(Description::owners("batch-size"), "ppo");
        assert_eq!(Description::owners("envs"), "a2c and ppo");
        assert_eq!(Description::owners("init-filter"), "reinforce and actor-critic");
    }
}
