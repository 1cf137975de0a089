//! Environments: Gymnasium-exact CartPole-v1, Acrobot-v1, MountainCar-v0,
//! MountainCarContinuous-v0 and Pendulum-v1, and the book's short corridor (Example 13.1).
//!
//! An environment knows nothing of learning. Physical state is f64, as in Gymnasium; observations
//! are handed out as f32, the precision the networks use.

mod acrobot;
mod cartpole;
pub mod custom;
pub mod gym;
mod mountain_car;
mod mountain_car_continuous;
mod nep50;
pub mod normalize;
mod pendulum;
pub mod scene;
pub mod short_corridor;
pub mod vector;
pub mod verify;

pub use acrobot::Acrobot;
pub use cartpole::{CartPole, THETA_THRESHOLD as CARTPOLE_THETA_THRESHOLD, X_THRESHOLD as CARTPOLE_X_THRESHOLD};
pub use custom::{register, Environment, Transition};
pub use gym::{GymId, Task};
pub use mountain_car::MountainCar;
pub use normalize::Normalization;
pub use scene::Scene;
pub use short_corridor::ShortCorridor;
pub use vector::{VecEnv, VecEnvState, VecStep};

use rand::rngs::StdRng;
use serde::{Deserialize, Serialize};

/// What an agent does in one step: an index into a discrete set, or a real number (the
/// one-dimensional Box of MountainCarContinuous and Pendulum) as Gymnasium receives it, float32,
/// unclipped: the environment clips it to its bounds where it applies it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Action {
    /// Action `i` of a discrete set.
    Discrete(usize),
    /// A real action, unclipped.
    Continuous(f32),
}

impl Action {
    /// The index of a discrete action (a config never pairs a discrete environment with another).
    pub fn index(self) -> usize {
        match self {
            Action::Discrete(a) => a,
            Action::Continuous(u) => unreachable!("a continuous action {u} given to a discrete environment"),
        }
    }

    /// The value of a continuous action.
    pub fn value(self) -> f32 {
        match self {
            Action::Continuous(u) => u,
            Action::Discrete(a) => unreachable!("a discrete action {a} given to a continuous environment"),
        }
    }
}

/// The actions of an environment.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ActionSpace {
    /// Actions 0 … n − 1.
    Discrete(usize),
    /// One real number; values outside [low, high] are clipped by the environment.
    Interval { low: f32, high: f32 },
}

/// What one `step` returned.
#[derive(Clone, Debug, PartialEq)]
pub struct Step {
    pub reward: f64,
    /// The MDP reached a terminal state: v(S') = 0.
    pub terminated: bool,
    /// The time limit was reached. As in Gymnasium's `TimeLimit`, both flags can be set when the
    /// last allowed step also terminates; `terminated` then decides (v(S') = 0).
    pub truncated: bool,
}

/// An episodic environment.
pub trait Env: Send {
    /// Everything pgrad knows of it besides its dynamics.
    fn spec(&self) -> &'static EnvSpec;
    /// Its step counter and episode cap.
    fn clock(&self) -> &Clock;
    /// Start a new episode from a state drawn with `rng`.
    fn reset(&mut self, rng: &mut StdRng);
    /// Apply `action` (of the environment's own kind; a discrete one must be `< n_actions()`).
    fn step(&mut self, action: Action) -> Step;
    /// The current observation, written into `out` (cleared first).
    fn observe(&self, out: &mut Vec<f32>);
    /// The raw physical state (CartPole: x, ẋ, θ, θ̇; Acrobot: θ1, θ2, θ̇1, θ̇2; …, as
    /// `EnvSpec::state_names` names them).
    fn state(&self) -> Vec<f64>;
    /// Set the raw physical state (for replay and tests); the step counter is left alone.
    fn set_state(&mut self, state: &[f64]);

    fn kind(&self) -> EnvKind {
        self.spec().kind
    }
    fn observation_dim(&self) -> usize {
        (self.spec().observation_bounds)().0.len()
    }
    /// The number of discrete actions (0 for a continuous action).
    fn n_actions(&self) -> usize {
        match self.spec().action_space {
            ActionSpace::Discrete(n) => n,
            ActionSpace::Interval { .. } => 0,
        }
    }
    /// Steps taken in the current episode.
    fn elapsed_steps(&self) -> usize {
        self.clock().steps
    }
}

/// An episode's steps and its cap (a time limit, as Gymnasium's `TimeLimit`).
#[derive(Clone, Debug)]
pub struct Clock {
    max_steps: usize,
    steps: usize,
}

impl Clock {
    pub fn new(max_steps: usize) -> Self {
        Clock { max_steps, steps: 0 }
    }

    /// A new episode.
    pub fn restart(&mut self) {
        self.steps = 0;
    }

    /// One more step; whether the cap is reached (truncation).
    pub fn tick(&mut self) -> bool {
        self.steps += 1;
        self.steps >= self.max_steps
    }
}

/// Which environment: the part of a config that builds one. In `config.json` it is the
/// environment's name.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EnvKind {
    /// Gymnasium's CartPole.
    Cartpole,
    /// Gymnasium's Acrobot-v1.
    Acrobot,
    /// Sutton & Barto's short corridor (Example 13.1).
    ShortCorridor,
    /// Gymnasium's MountainCar-v0.
    MountainCar,
    /// Gymnasium's MountainCarContinuous-v0.
    MountainCarContinuous,
    /// Gymnasium's Pendulum-v1.
    Pendulum,
    /// An environment defined outside pgrad, made known by [`register`].
    Custom(custom::CustomId),
}

impl Serialize for EnvKind {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

impl<'de> Deserialize<'de> for EnvKind {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let name = String::deserialize(d)?;
        EnvKind::from_name(&name).ok_or_else(|| serde::de::Error::custom(unknown_env(&name)))
    }
}

/// The one-line error for an environment name neither pgrad's nor registered.
pub fn unknown_env(name: &str) -> String {
    let ours: Vec<&str> = <EnvKind as crate::choices::Choices>::ALL
        .iter()
        .map(|k| k.name())
        .collect();
    format!(
        "environment {name:?} is not one of pgrad's ({}): a custom environment's runs and checkpoints are read by a program that registers it (pgrad::register), not by the pgrad command",
        ours.join(", ")
    )
}

/// The environment name a config's JSON holds under `env`, if no environment of that name is
/// known here (a registered one's config read by a program that has not registered it).
pub fn foreign_env(config: &serde_json::Value) -> Option<String> {
    let name = config.get("env")?.as_str()?;
    EnvKind::from_name(name).is_none().then(|| name.to_string())
}

/// The raw state as a Fourier basis reads it: the (cos, sin) index pairs of the observation to
/// turn back into angles, and the lower and upper bounds of the resulting inputs.
pub type StateInput = (Vec<[usize; 2]>, Vec<f32>, Vec<f32>);

/// Everything pgrad knows of an environment besides its dynamics; one per environment, in its
/// file. A new environment of pgrad's own is its file, its variant of [`EnvKind`] and one arm of
/// [`EnvKind::spec`]; one defined outside pgrad gets its spec from [`register`].
pub struct EnvSpec {
    pub kind: EnvKind,
    pub name: &'static str,
    /// The episode cap used when none is given.
    pub default_max_steps: usize,
    /// The discount used when none is given.
    pub default_gamma: f64,
    /// The mean return over the last 100 episodes at which the task counts as solved, for a cap.
    pub solved_threshold: fn(usize) -> f64,
    /// Where that threshold comes from under a cap Gymnasium's registry gives none for (train's
    /// last line says it; `gym::threshold_source`).
    pub threshold_source: &'static str,
    /// The lowest return an episode can have under a cap (every step penalised and cut by it).
    pub minimum_return: fn(usize) -> f64,
    /// Names of the raw physical state variables, as `verify-env` and `render --csv` use them.
    pub state_names: &'static [&'static str],
    /// What each action does, for captions (none for a continuous action).
    pub action_names: &'static [&'static str],
    pub action_space: ActionSpace,
    /// Bounds of each observation entry, for min-max scaling.
    pub observation_bounds: fn() -> (Vec<f32>, Vec<f32>),
    /// The raw physical state as a function of the observation, for a Fourier basis over it:
    /// (cos, sin) index pairs to turn back into angles, and the bounds of the resulting inputs.
    pub state_input: fn() -> StateInput,
    pub make: fn(usize) -> Box<dyn Env>,
    /// A frame showing a raw state and the action about to be taken there (none at the end).
    pub scene: fn(&[f64], Option<Action>) -> Scene,
}

impl crate::choices::Choices for EnvKind {
    const ALL: &'static [Self] = &[
        EnvKind::Cartpole,
        EnvKind::Acrobot,
        EnvKind::ShortCorridor,
        EnvKind::MountainCar,
        EnvKind::MountainCarContinuous,
        EnvKind::Pendulum,
    ];
}

impl EnvKind {
    /// The one place an environment is looked up.
    pub fn spec(self) -> &'static EnvSpec {
        match self {
            EnvKind::Cartpole => &cartpole::SPEC,
            EnvKind::Acrobot => &acrobot::SPEC,
            EnvKind::ShortCorridor => &short_corridor::SPEC,
            EnvKind::MountainCar => &mountain_car::SPEC,
            EnvKind::MountainCarContinuous => &mountain_car_continuous::SPEC,
            EnvKind::Pendulum => &pendulum::SPEC,
            EnvKind::Custom(id) => custom::spec(id),
        }
    }

    /// pgrad's environment or the registered one of this name.
    pub fn from_name(name: &str) -> Option<EnvKind> {
        <EnvKind as crate::choices::Choices>::ALL
            .iter()
            .copied()
            .find(|k| k.name() == name)
            .or_else(|| custom::find(name))
    }

    /// Whether it is one of pgrad's own environments (not a registered one).
    pub fn is_builtin(self) -> bool {
        !matches!(self, EnvKind::Custom(_))
    }

    pub fn name(self) -> &'static str {
        self.spec().name
    }

    pub fn default_max_steps(self) -> usize {
        self.spec().default_max_steps
    }

    pub fn action_space(self) -> ActionSpace {
        self.spec().action_space
    }

    pub fn default_gamma(self) -> f64 {
        self.spec().default_gamma
    }

    pub fn solved_threshold(self, max_steps: usize) -> f64 {
        (self.spec().solved_threshold)(max_steps)
    }

    pub fn minimum_return(self, max_steps: usize) -> f64 {
        (self.spec().minimum_return)(max_steps)
    }

    pub fn state_names(self) -> &'static [&'static str] {
        self.spec().state_names
    }

    pub fn observation_bounds(self) -> (Vec<f32>, Vec<f32>) {
        (self.spec().observation_bounds)()
    }

    pub fn state_input(self) -> StateInput {
        (self.spec().state_input)()
    }

    pub fn make(self, max_steps: usize) -> Box<dyn Env> {
        (self.spec().make)(max_steps)
    }
}

impl std::fmt::Display for EnvKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}
