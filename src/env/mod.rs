//! Environments: Gymnasium-exact CartPole-v1 and Acrobot-v1.
//!
//! An environment knows nothing of learning. Physical state is f64, as in Gymnasium; observations
//! are handed out as f32, the precision the networks use.

mod acrobot;
mod cartpole;
pub mod verify;

pub use acrobot::Acrobot;
pub use cartpole::CartPole;

use rand::rngs::StdRng;
use serde::{Deserialize, Serialize};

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

/// An episodic environment with a discrete action set.
pub trait Env: Send {
    fn kind(&self) -> EnvKind;
    fn observation_dim(&self) -> usize;
    fn n_actions(&self) -> usize;
    /// Start a new episode from a state drawn with `rng`.
    fn reset(&mut self, rng: &mut StdRng);
    /// Apply `action` (must be `< n_actions()`).
    fn step(&mut self, action: usize) -> Step;
    /// The current observation, written into `out` (cleared first).
    fn observe(&self, out: &mut Vec<f32>);
    /// The raw physical state (CartPole: x, ẋ, θ, θ̇; Acrobot: θ1, θ2, θ̇1, θ̇2).
    fn state(&self) -> Vec<f64>;
    /// Set the raw physical state (for replay and tests); the step counter is left alone.
    fn set_state(&mut self, state: &[f64]);
    /// Steps taken in the current episode.
    fn elapsed_steps(&self) -> usize;
}

/// Which environment, with its episode cap: the part of a config that builds one.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum EnvKind {
    Cartpole,
    Acrobot,
}

impl EnvKind {
    pub fn name(self) -> &'static str {
        match self {
            EnvKind::Cartpole => "cartpole",
            EnvKind::Acrobot => "acrobot",
        }
    }

    /// The episode cap used when none is given: the study's 200 for CartPole, Gymnasium's 500 for
    /// Acrobot.
    pub fn default_max_steps(self) -> usize {
        match self {
            EnvKind::Cartpole => 200,
            EnvKind::Acrobot => 500,
        }
    }

    /// The mean return over the last 100 episodes at which the task counts as solved.
    pub fn solved_threshold(self, max_steps: usize) -> f64 {
        match self {
            // Gym's CartPole-v0 (200 steps) is solved at 195, v1 (500 steps) at 475: 97.5 % of the cap.
            EnvKind::Cartpole => 0.975 * max_steps as f64,
            EnvKind::Acrobot => -100.0,
        }
    }

    /// The lowest return an episode can have (every step penalised and cut by the cap), if any.
    pub fn minimum_return(self, max_steps: usize) -> f64 {
        match self {
            EnvKind::Cartpole => 1.0,
            EnvKind::Acrobot => -(max_steps as f64),
        }
    }

    /// Names of the raw physical state variables, as `verify-env` and `render --csv` use them.
    pub fn state_names(self) -> &'static [&'static str] {
        match self {
            EnvKind::Cartpole => &["x", "x_dot", "theta", "theta_dot"],
            EnvKind::Acrobot => &["theta1", "theta2", "theta1_dot", "theta2_dot"],
        }
    }

    /// Bounds of each observation entry used for min-max scaling. CartPole's velocities are
    /// unbounded: ±3 and ±3.5 cover what a balancing policy visits, and values beyond are clamped.
    pub fn observation_bounds(self) -> (Vec<f32>, Vec<f32>) {
        match self {
            EnvKind::Cartpole => (
                vec![-2.4, -3.0, -cartpole::THETA_THRESHOLD as f32, -3.5],
                vec![2.4, 3.0, cartpole::THETA_THRESHOLD as f32, 3.5],
            ),
            EnvKind::Acrobot => (
                vec![
                    -1.0,
                    -1.0,
                    -1.0,
                    -1.0,
                    -acrobot::MAX_VEL_1 as f32,
                    -acrobot::MAX_VEL_2 as f32,
                ],
                vec![1.0, 1.0, 1.0, 1.0, acrobot::MAX_VEL_1 as f32, acrobot::MAX_VEL_2 as f32],
            ),
        }
    }

    /// The raw physical state as a function of the observation, for a Fourier basis over it:
    /// (cos, sin) index pairs to turn back into angles, and the bounds of the resulting inputs.
    pub fn state_input(self) -> (Vec<[usize; 2]>, Vec<f32>, Vec<f32>) {
        match self {
            EnvKind::Cartpole => {
                let (lower, upper) = self.observation_bounds();
                (Vec::new(), lower, upper)
            }
            EnvKind::Acrobot => {
                let pi = std::f32::consts::PI;
                let (v1, v2) = (acrobot::MAX_VEL_1 as f32, acrobot::MAX_VEL_2 as f32);
                (vec![[0, 1], [2, 3]], vec![-pi, -pi, -v1, -v2], vec![pi, pi, v1, v2])
            }
        }
    }

    pub fn make(self, max_steps: usize) -> Box<dyn Env> {
        match self {
            EnvKind::Cartpole => Box::new(CartPole::new(max_steps)),
            EnvKind::Acrobot => Box::new(Acrobot::new(max_steps)),
        }
    }
}

impl std::fmt::Display for EnvKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}
