//! The study's own implementation choices (docs/study-implementation.md), each a
//! named setting that is off by default: pgrad's default is Sutton & Barto's box, and each choice
//! can be switched on alone to measure what it did to the study's numbers.

use crate::choices::Choices;
use serde::{Deserialize, Serialize};

/// One of the study's implementation choices.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StudyChoice {
    /// REINFORCE: the study's return G_t = Σ_{k=0}^{T−t−2} γ^{k−t−1} r_{t+1+k} (without the
    /// step's own reward, its exponent shifted by −(t+1)).
    ShiftedReturn,
    /// Actor-critic: the critic descends +δ·v̂(S), so w moves away from its TD target.
    FlippedCritic,
    /// The linear policy ascends the taken action's logit, c·∇h(S, A, θ), instead of c·∇ln π.
    LogitAscent,
    /// Actor-critic: both step sizes follow lr₀ (1 + cos(π n / T_max)) / 2 after n environment
    /// steps, T_max = the run's episodes (a cosine cycle stepped per step, not per episode).
    CosineLr,
    /// REINFORCE's networks start as PyTorch's `nn.Linear` does, weights and biases
    /// U(±1/√fan_in), instead of Xavier-uniform weights and zero biases.
    TorchInit,
    /// The linear value's Fourier basis as the study's: frequencies 0 … M−1 per observation
    /// entry, min-max scaled by the observation space's bounds (CartPole's velocities at float32's
    /// maximum, so their features are constant).
    StudyFourier,
    /// The non-greedy fraction divided by T − 1 (the last step index) instead of T.
    FractionOverTMinus1,
}

impl Choices for StudyChoice {
    const ALL: &'static [Self] = &[
        StudyChoice::ShiftedReturn,
        StudyChoice::FlippedCritic,
        StudyChoice::LogitAscent,
        StudyChoice::CosineLr,
        StudyChoice::TorchInit,
        StudyChoice::StudyFourier,
        StudyChoice::FractionOverTMinus1,
    ];
}

impl std::ops::BitOr for Study {
    type Output = Study;

    /// The choices of either.
    fn bitor(self, other: Study) -> Study {
        Study {
            shifted_return: self.shifted_return || other.shifted_return,
            flipped_critic: self.flipped_critic || other.flipped_critic,
            logit_ascent: self.logit_ascent || other.logit_ascent,
            cosine_lr: self.cosine_lr || other.cosine_lr,
            torch_init: self.torch_init || other.torch_init,
            study_fourier: self.study_fourier || other.study_fourier,
            fraction_over_t_minus_1: self.fraction_over_t_minus_1 || other.fraction_over_t_minus_1,
        }
    }
}

/// Which of the study's choices a run makes; all off is the book.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Study {
    pub shifted_return: bool,
    pub flipped_critic: bool,
    pub logit_ascent: bool,
    pub cosine_lr: bool,
    pub torch_init: bool,
    pub study_fourier: bool,
    pub fraction_over_t_minus_1: bool,
}

impl Study {
    /// The choices that change what a learner computes, for the learners.
    pub fn code(&self) -> crate::learn::StudyCode {
        crate::learn::StudyCode {
            shifted_return: self.shifted_return,
            flipped_critic: self.flipped_critic,
            logit_ascent: self.logit_ascent,
        }
    }

    /// Every choice off: the book's boxes.
    pub fn is_book(&self) -> bool {
        *self == Study::default()
    }

    /// Only the choices that apply to `algo` and the `policy` and `value` parameterisations (a
    /// choice that does not apply is left out of the resolved config).
    pub fn for_run(mut self, algo: super::Algo, policy: super::ParamKind, value: Option<super::ParamKind>) -> Self {
        if !algo.describe().has_study_choices() {
            // The study's choices are of its own algorithms.
            return Study::default();
        }
        let mlp = policy == super::ParamKind::Mlp || value == Some(super::ParamKind::Mlp);
        self.torch_init &= algo == super::Algo::Reinforce && mlp;
        self.study_fourier &= value == Some(super::ParamKind::Linear);
        self.shifted_return &= algo == super::Algo::Reinforce;
        self.flipped_critic &= algo == super::Algo::ActorCritic;
        self.cosine_lr &= algo == super::Algo::ActorCritic;
        self.logit_ascent &= policy == super::ParamKind::Linear;
        self
    }

    /// The names of the choices switched on, in [`StudyChoice`]'s order.
    pub fn names(&self) -> Vec<String> {
        StudyChoice::ALL
            .iter()
            .filter(|&&c| *self == (Study::with(&[c]) | *self))
            .map(|c| c.choice_name())
            .collect()
    }

    /// The choices `list` names switched on.
    pub fn with(list: &[StudyChoice]) -> Self {
        let mut s = Study::default();
        for &c in list {
            s.set(c, true);
        }
        s
    }

    /// Switch `choice` on or off.
    fn set(&mut self, choice: StudyChoice, on: bool) {
        let flag = match choice {
            StudyChoice::ShiftedReturn => &mut self.shifted_return,
            StudyChoice::FlippedCritic => &mut self.flipped_critic,
            StudyChoice::LogitAscent => &mut self.logit_ascent,
            StudyChoice::CosineLr => &mut self.cosine_lr,
            StudyChoice::TorchInit => &mut self.torch_init,
            StudyChoice::StudyFourier => &mut self.study_fourier,
            StudyChoice::FractionOverTMinus1 => &mut self.fraction_over_t_minus_1,
        };
        *flag = on;
    }
}

/// A set of defaults: the book's boxes, or everything the study's code did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Profile {
    #[default]
    Book,
    Study,
}

impl Choices for Profile {
    const ALL: &'static [Self] = &[Profile::Book, Profile::Study];
}

/// What a profile sets for a run of `algo` with these parameterisations; flags given on the
/// command line win over it.
#[derive(Clone, Debug, PartialEq)]
pub struct ProfileDefaults {
    pub study: Study,
    pub optimizer: crate::learn::OptimizerKind,
    pub hidden: crate::param::Hidden,
    pub fourier_order: usize,
}

impl Profile {
    pub fn defaults(
        self,
        algo: super::Algo,
        env: crate::env::EnvKind,
        policy: super::ParamKind,
        value: Option<super::ParamKind>,
    ) -> ProfileDefaults {
        use super::{Algo, ParamKind};
        let network = policy == ParamKind::Mlp || value == Some(ParamKind::Mlp);
        if let Some(optimizer) = algo.describe().optimizer() {
            // The study ran no algorithm of Stable-Baselines3's: both profiles take SB3's.
            return ProfileDefaults {
                study: Study::default(),
                optimizer,
                hidden: super::RunConfig::default_hidden(algo, env),
                fourier_order: super::DEFAULT_FOURIER_ORDER,
            };
        }
        match self {
            Profile::Book => ProfileDefaults {
                study: Study::default(),
                optimizer: crate::learn::OptimizerKind::Sgd,
                hidden: super::RunConfig::default_hidden(algo, env),
                fourier_order: super::DEFAULT_FOURIER_ORDER,
            },
            // Every network with Adam; actor-critic's networks 64 wide on both environments; M = 5
            // for REINFORCE's value and 3 for actor-critic's.
            Profile::Study => ProfileDefaults {
                study: Study::with(StudyChoice::ALL).for_run(algo, policy, value),
                optimizer: if network {
                    crate::learn::OptimizerKind::Adam
                } else {
                    crate::learn::OptimizerKind::Sgd
                },
                hidden: crate::param::Hidden::one(match algo {
                    Algo::Reinforce => 128,
                    _ => 64,
                }),
                fourier_order: match algo {
                    Algo::Reinforce => 5,
                    _ => 3,
                },
            },
        }
    }
}

impl Study {
    /// These choices without those `list` names.
    pub fn without(mut self, list: &[StudyChoice]) -> Self {
        for &c in list {
            self.set(c, false);
        }
        self
    }
}

/// The study's facts about its environments, which are not the environments' own.
pub mod facts {
    use crate::env::EnvKind;
    use crate::env::{CARTPOLE_THETA_THRESHOLD as THETA_THRESHOLD, CARTPOLE_X_THRESHOLD as X_THRESHOLD};

    /// The observation bounds the study's code min-max scaled by: gym 0.21's declared space. Only
    /// CartPole's differ from pgrad's bounds: x within 2 × 2.4, θ within 2 × 12°, the velocities
    /// at float32's maximum.
    pub fn observation_space(env: EnvKind) -> (Vec<f32>, Vec<f32>) {
        match env {
            EnvKind::Cartpole => {
                let high = vec![
                    2.0 * X_THRESHOLD as f32,
                    f32::MAX,
                    2.0 * THETA_THRESHOLD as f32,
                    f32::MAX,
                ];
                (high.iter().map(|h| -h).collect(), high)
            }
            _ => env.observation_bounds(),
        }
    }

    /// The report's actor-critic hidden size: 100 on Acrobot, 64 elsewhere (CartPole).
    pub fn actor_critic_hidden(env: EnvKind) -> usize {
        match env {
            EnvKind::Acrobot => 100,
            _ => 64,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn choices_switch_on_alone() {
        assert!(Study::default().is_book());
        let s = Study::with(&[StudyChoice::FlippedCritic]);
        assert!(s.flipped_critic && !s.shifted_return && !s.fraction_over_t_minus_1);
        assert!(!s.is_book());
        assert_eq!(s.names(), vec!["flipped-critic"]);
        let both = Study::with(&[StudyChoice::FractionOverTMinus1, StudyChoice::ShiftedReturn]);
        assert_eq!(both.names(), vec!["shifted-return", "fraction-over-t-minus1"]);
        assert_eq!(
            both.without(&[StudyChoice::ShiftedReturn]).names(),
            vec!["fraction-over-t-minus1"]
        );
    }

    #[test]
    fn the_study_profile_turns_on_what_the_study_did_for_each_learner() {
        use crate::config::{Algo, ParamKind};
        use crate::env::EnvKind;
        use crate::learn::OptimizerKind;
        let book = Profile::Book.defaults(
            Algo::ActorCritic,
            EnvKind::Acrobot,
            ParamKind::Mlp,
            Some(ParamKind::Mlp),
        );
        assert!(book.study.is_book());
        assert_eq!(
            (book.optimizer, book.hidden, book.fourier_order),
            (OptimizerKind::Sgd, crate::param::Hidden::one(100), 15)
        );
        let ac = Profile::Study.defaults(
            Algo::ActorCritic,
            EnvKind::Acrobot,
            ParamKind::Mlp,
            Some(ParamKind::Mlp),
        );
        assert_eq!(
            (ac.optimizer, ac.hidden.clone()),
            (OptimizerKind::Adam, crate::param::Hidden::one(64))
        );
        assert_eq!(
            ac.study.names(),
            vec!["flipped-critic", "cosine-lr", "fraction-over-t-minus1"]
        );
        let linear = Profile::Study.defaults(
            Algo::Reinforce,
            EnvKind::Cartpole,
            ParamKind::Linear,
            Some(ParamKind::Linear),
        );
        assert_eq!((linear.optimizer, linear.fourier_order), (OptimizerKind::Sgd, 5));
        assert_eq!(
            linear.study.names(),
            vec![
                "shifted-return",
                "logit-ascent",
                "study-fourier",
                "fraction-over-t-minus1"
            ]
        );
        let mlp = Profile::Study.defaults(Algo::Reinforce, EnvKind::Cartpole, ParamKind::Mlp, Some(ParamKind::Mlp));
        assert_eq!(mlp.optimizer, OptimizerKind::Adam);
        assert_eq!(
            mlp.study.names(),
            vec!["shifted-return", "torch-init", "fraction-over-t-minus1"]
        );
    }
}
