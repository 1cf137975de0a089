//! Environments defined outside pgrad: a type implementing [`Environment`], registered once
//! with [`register`], trains with every learner, writes the same run folders and checkpoints,
//! resumes and runs as lanes exactly as pgrad's own environments do.
//!
//! The registered environment gets an [`EnvKind`] of its own, named by [`Environment::NAME`] in
//! `config.json` and checkpoints; a program reads those back only after registering the same
//! environment (the `pgrad` command line knows none, and says so).

use super::{Action, ActionSpace, Clock, Env, EnvKind, EnvSpec, Scene, StateInput, Step};
use rand::rngs::StdRng;
use rand::RngExt;
use std::any::TypeId;
use std::sync::RwLock;

/// An episodic environment of your own, in Gymnasium's terms.
///
/// pgrad adds the time limit: an episode is truncated after [`Environment::MAX_STEPS`] steps
/// (or the run's `--max-steps`), and a truncation is not a terminal state. An observation is a
/// vector of [`Environment::observation_space`]'s length.
pub trait Environment: Send + 'static {
    /// Its name in configs, checkpoints and run-folder names: letters, digits, `-` and `_`, and
    /// not the name of one of pgrad's environments.
    const NAME: &'static str;
    /// The episode cap when a run gives none.
    const MAX_STEPS: usize;
    /// The discount γ of the episodic learners when a run gives none (the rollout learners
    /// default to 0.99, as Stable-Baselines3 does).
    const GAMMA: f64 = 0.99;

    /// A fresh environment: a run makes one per lane and environment.
    fn new() -> Self;
    /// The lower and upper bound of each observation entry (finite: the Fourier basis scales
    /// observations by them).
    fn observation_space() -> (Vec<f32>, Vec<f32>);
    /// Its actions: `Discrete(n)` for 0 … n − 1 (n ≥ 2), or one real number in an interval.
    fn action_space() -> ActionSpace;
    /// The mean return over 100 episodes at which the task counts as solved under the episode
    /// cap `max_steps` (`summary.json`'s `solved_at_episode`, `evaluate`'s verdict); never, by
    /// default.
    fn solved_threshold(_max_steps: usize) -> f64 {
        f64::INFINITY
    }

    /// Start an episode; its randomness comes from `seed`, which pgrad draws from the run's own
    /// stream (so a run is reproducible and a lane equals its run alone). The first observation.
    fn reset(&mut self, seed: u64) -> Vec<f32>;
    /// Take `action`: [`Action::Discrete`] below the number of actions, or [`Action::Continuous`]
    /// (unclipped: clip it to your bounds where you apply it).
    fn step(&mut self, action: Action) -> Transition;
}

/// What one [`Environment::step`] returned.
#[derive(Clone, Debug, PartialEq)]
pub struct Transition {
    /// The observation after the step (of `observation_space`'s length).
    pub observation: Vec<f32>,
    /// The reward of the step.
    pub reward: f64,
    /// The MDP reached a terminal state: v(S') = 0.
    pub terminated: bool,
    /// Cut by the environment's own limit (pgrad's episode cap is added to it): bootstrapped.
    pub truncated: bool,
}

/// A registered environment's handle inside an [`EnvKind`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct CustomId(u16);

struct Entry {
    type_id: TypeId,
    spec: &'static EnvSpec,
}

static REGISTRY: RwLock<Vec<Entry>> = RwLock::new(Vec::new());

/// Why an environment could not be registered.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RegisterError {
    /// The name is empty or has characters other than letters, digits, `-` and `_`.
    #[error("environment name {0:?}: use letters, digits, '-' and '_' only")]
    BadName(String),
    /// One of pgrad's environments, or another registered type, has the name.
    #[error("environment name {0:?} is already taken (by one of pgrad's or another registered environment)")]
    NameTaken(String),
    /// The observation bounds, the action space or `MAX_STEPS` cannot be used.
    #[error("environment {name}: {problem}")]
    BadSpace { name: String, problem: String },
}

/// Make `E` known to pgrad; its [`EnvKind`], to put in a run's config. Registering the same type
/// again returns the same kind.
pub fn register<E: Environment>() -> Result<EnvKind, RegisterError> {
    let mut registry = REGISTRY.write().unwrap_or_else(|e| e.into_inner());
    if let Some(i) = registry.iter().position(|e| e.type_id == TypeId::of::<E>()) {
        return Ok(EnvKind::Custom(CustomId(i as u16)));
    }
    let name = E::NAME;
    if name.is_empty() || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_') {
        return Err(RegisterError::BadName(name.into()));
    }
    let taken = <EnvKind as crate::choices::Choices>::ALL
        .iter()
        .any(|k| k.name() == name)
        || registry.iter().any(|e| e.spec.name == name);
    if taken {
        return Err(RegisterError::NameTaken(name.into()));
    }
    let bad = |problem: String| RegisterError::BadSpace {
        name: name.into(),
        problem,
    };
    let (low, high) = E::observation_space();
    if low.is_empty() || low.len() != high.len() {
        return Err(bad(format!(
            "observation bounds of {} and {} entries",
            low.len(),
            high.len()
        )));
    }
    if let Some(i) = (0..low.len()).find(|&i| !(low[i].is_finite() && high[i].is_finite() && low[i] < high[i])) {
        return Err(bad(format!(
            "observation entry {i} has bounds [{}, {}]: they must be finite, low below high",
            low[i], high[i]
        )));
    }
    match E::action_space() {
        ActionSpace::Discrete(n) if n < 2 => return Err(bad(format!("{n} discrete actions: at least 2"))),
        ActionSpace::Interval { low, high } if !(low.is_finite() && high.is_finite() && low < high) => {
            return Err(bad(format!("action interval [{low}, {high}]")))
        }
        _ => {}
    }
    if E::MAX_STEPS == 0 {
        return Err(bad("MAX_STEPS is 0".into()));
    }
    let id = CustomId(registry.len() as u16);
    let names: Vec<&'static str> = (0..low.len())
        .map(|i| &*Box::leak(format!("obs{i}").into_boxed_str()))
        .collect();
    let spec = Box::leak(Box::new(EnvSpec {
        kind: EnvKind::Custom(id),
        name,
        default_max_steps: E::MAX_STEPS,
        default_gamma: E::GAMMA,
        solved_threshold: E::solved_threshold,
        threshold_source: "the environment's own",
        minimum_return: |_| f64::NEG_INFINITY,
        state_names: Box::leak(names.into_boxed_slice()),
        action_names: &[],
        action_space: E::action_space(),
        observation_bounds: E::observation_space,
        state_input: state_input::<E>,
        make: make::<E>,
        scene: |_, _| Scene {
            x: (0.0, 1.0),
            y: (0.0, 1.0),
            shapes: Vec::new(),
        },
    }));
    registry.push(Entry {
        type_id: TypeId::of::<E>(),
        spec,
    });
    Ok(EnvKind::Custom(id))
}

/// The spec of a registered environment.
pub(super) fn spec(id: CustomId) -> &'static EnvSpec {
    let registry = REGISTRY.read().unwrap_or_else(|e| e.into_inner());
    registry[id.0 as usize].spec
}

/// The registered environment named `name`, if any.
pub(super) fn find(name: &str) -> Option<EnvKind> {
    let registry = REGISTRY.read().unwrap_or_else(|e| e.into_inner());
    registry.iter().find(|e| e.spec.name == name).map(|e| e.spec.kind)
}

fn state_input<E: Environment>() -> StateInput {
    let (low, high) = E::observation_space();
    (Vec::new(), low, high)
}

fn make<E: Environment>(max_steps: usize) -> Box<dyn Env> {
    let registry = REGISTRY.read().unwrap_or_else(|e| e.into_inner());
    let spec = registry
        .iter()
        .find(|e| e.type_id == TypeId::of::<E>())
        .map(|e| e.spec)
        .expect("made only through its registered spec");
    Box::new(Registered {
        env: E::new(),
        spec,
        clock: Clock::new(max_steps),
        observation: Vec::new(),
    })
}

/// A user's environment as pgrad's loop sees every environment.
struct Registered<E> {
    env: E,
    spec: &'static EnvSpec,
    clock: Clock,
    observation: Vec<f32>,
}

impl<E: Environment> Registered<E> {
    fn keep(&mut self, observation: Vec<f32>) {
        let dim = self.spec.state_names.len();
        assert_eq!(
            observation.len(),
            dim,
            "environment {} returned an observation of {} entries; its observation_space has {dim}",
            self.spec.name,
            observation.len()
        );
        self.observation = observation;
    }
}

impl<E: Environment> Env for Registered<E> {
    fn spec(&self) -> &'static EnvSpec {
        self.spec
    }

    fn clock(&self) -> &Clock {
        &self.clock
    }

    fn reset(&mut self, rng: &mut StdRng) {
        let seed = rng.random::<u64>();
        let observation = self.env.reset(seed);
        self.keep(observation);
        self.clock.restart();
    }

    fn step(&mut self, action: Action) -> Step {
        let t = self.env.step(action);
        self.keep(t.observation);
        let capped = self.clock.tick();
        Step {
            reward: t.reward,
            terminated: t.terminated,
            truncated: t.truncated || capped,
        }
    }

    fn observe(&self, out: &mut Vec<f32>) {
        out.clear();
        out.extend_from_slice(&self.observation);
    }

    /// The observation: pgrad sees no other state of a user's environment.
    fn state(&self) -> Vec<f64> {
        self.observation.iter().map(|&x| x as f64).collect()
    }

    /// Not settable: `verify-env` and `render` are for pgrad's own environments.
    fn set_state(&mut self, _state: &[f64]) {}
}
