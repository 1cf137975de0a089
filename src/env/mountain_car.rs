//! MountainCar, step for step equal to Gymnasium's `MountainCar-v0`.
//!
//! A car in a valley, y = 0.45 sin(3x) + 0.55, too weak to drive up the right hill directly: it
//! must rock back and forth. State (f64, as Gymnasium keeps it): position x ∈ [−1.2, 0.6] and
//! velocity v ∈ [−0.07, 0.07]; observation: the state as f32.

use super::scene::{Scene, Shape, BLACK, RED};
use super::{Action, ActionSpace, Clock, Env, EnvKind, EnvSpec, Step};
use rand::rngs::StdRng;
use rand::RngExt;

// The valley, shared with MountainCarContinuous.
pub(super) const MIN_POSITION: f64 = -1.2;
pub(super) const MAX_POSITION: f64 = 0.6;
pub(super) const MAX_SPEED: f64 = 0.07;
const GOAL_POSITION: f64 = 0.5;
const GOAL_VELOCITY: f64 = 0.0;
const FORCE: f64 = 0.001;
const GRAVITY: f64 = 0.0025;

pub const SPEC: EnvSpec = EnvSpec {
    kind: EnvKind::MountainCar,
    name: "mountain-car",
    // Gymnasium's TimeLimit for MountainCar-v0.
    default_max_steps: 200,
    default_gamma: 0.99,
    // Gymnasium's reward_threshold for MountainCar-v0.
    solved_threshold: |_| -110.0,
    threshold_source: "pgrad's",
    minimum_return: |max_steps| -(max_steps as f64),
    state_names: &["position", "velocity"],
    action_names: &["push left", "no push", "push right"],
    action_space: ActionSpace::Discrete(3),
    observation_bounds,
    state_input,
    make: |max_steps| Box::new(MountainCar::new(max_steps)),
    scene,
};

/// Gymnasium's observation space, which bounds the state exactly (both MountainCars').
pub(super) fn observation_bounds() -> (Vec<f32>, Vec<f32>) {
    (
        vec![MIN_POSITION as f32, -MAX_SPEED as f32],
        vec![MAX_POSITION as f32, MAX_SPEED as f32],
    )
}

/// The state is the observation: no angles to recover.
pub(super) fn state_input() -> super::StateInput {
    let (lower, upper) = observation_bounds();
    (Vec::new(), lower, upper)
}

/// The hill's height at x, as Gymnasium draws it.
fn height(x: f64) -> f64 {
    (3.0 * x).sin() * 0.45 + 0.55
}

/// The hill, the goal's flag, and the car.
fn scene(s: &[f64], _action: Option<Action>) -> Scene {
    picture(s[0], GOAL_POSITION)
}

/// The hill with the flag at `goal` and the car at `x` (MountainCarContinuous draws the same).
pub(super) fn picture(x: f64, goal: f64) -> Scene {
    let hill: Vec<(f64, f64)> = (0..=100)
        .map(|i| MIN_POSITION + (MAX_POSITION - MIN_POSITION) * i as f64 / 100.0)
        .map(|x| (x, height(x)))
        .collect();
    let flag = (goal, height(goal));
    Scene {
        x: (MIN_POSITION - 0.05, MAX_POSITION + 0.05),
        y: (-0.05, 1.15),
        shapes: vec![
            Shape::Line {
                points: hill,
                colour: BLACK,
                width: 2,
                dashes: None,
            },
            Shape::Line {
                points: vec![flag, (flag.0, flag.1 + 0.15)],
                colour: BLACK,
                width: 2,
                dashes: None,
            },
            Shape::Rect {
                from: (flag.0, flag.1 + 0.1),
                to: (flag.0 + 0.06, flag.1 + 0.15),
                colour: RED,
            },
            Shape::Dot {
                at: (x, height(x) + 0.03),
                radius: 9,
                colour: (129, 132, 203),
            },
        ],
    }
}

#[derive(Clone, Debug)]
pub struct MountainCar {
    /// position, velocity
    state: [f64; 2],
    clock: Clock,
}

impl MountainCar {
    pub fn new(max_steps: usize) -> Self {
        MountainCar {
            state: [0.0; 2],
            clock: Clock::new(max_steps),
        }
    }
}

impl Env for MountainCar {
    fn spec(&self) -> &'static EnvSpec {
        &SPEC
    }
    fn clock(&self) -> &Clock {
        &self.clock
    }

    /// Position uniform in [−0.6, −0.4), at rest (kept in f64, as Gymnasium's array is).
    fn reset(&mut self, rng: &mut StdRng) {
        self.state = [rng.random_range(-0.6..-0.4), 0.0];
        self.clock.restart();
    }

    fn step(&mut self, action: Action) -> Step {
        let action = action.index();
        debug_assert!(action < 3);
        let [mut position, mut velocity] = self.state;
        velocity += (action as f64 - 1.0) * FORCE + (3.0 * position).cos() * (-GRAVITY);
        velocity = velocity.clamp(-MAX_SPEED, MAX_SPEED);
        position += velocity;
        position = position.clamp(MIN_POSITION, MAX_POSITION);
        // The left wall stops the car.
        if position == MIN_POSITION && velocity < 0.0 {
            velocity = 0.0;
        }
        self.state = [position, velocity];
        Step {
            reward: -1.0,
            terminated: position >= GOAL_POSITION && velocity >= GOAL_VELOCITY,
            truncated: self.clock.tick(),
        }
    }

    fn observe(&self, out: &mut Vec<f32>) {
        out.clear();
        out.extend(self.state.iter().map(|&v| v as f32));
    }

    fn state(&self) -> Vec<f64> {
        self.state.to_vec()
    }

    fn set_state(&mut self, state: &[f64]) {
        self.state.copy_from_slice(state);
    }
}
