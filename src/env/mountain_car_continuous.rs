//! MountainCarContinuous, step for step equal to Gymnasium's `MountainCarContinuous-v0` under
//! NumPy 2.
//!
//! The car of MountainCar with a real force a ∈ [−1, 1] (clipped where applied), the goal at
//! x ≥ 0.45, +100 on reaching it, and an action cost of 0.1·a² on every step, taken on the
//! unclipped action as Gymnasium does. Gymnasium holds the state as float64 after a reset and as
//! float32 after every step, and its update mixes the float32 action with Python floats, so the
//! step is written with NumPy's promotion rules ([`Num`]).

use super::mountain_car::{observation_bounds, state_input, MAX_POSITION, MAX_SPEED, MIN_POSITION};
use super::nep50::{pow2, Num};
use super::scene::Scene;
use super::{Action, ActionSpace, Clock, Env, EnvKind, EnvSpec, Step};
use rand::rngs::StdRng;
use rand::RngExt;

const GOAL_POSITION: f64 = 0.45;
const POWER: f64 = 0.0015;

pub const SPEC: EnvSpec = EnvSpec {
    kind: EnvKind::MountainCarContinuous,
    name: "mountain-car-continuous",
    // Gymnasium's TimeLimit for MountainCarContinuous-v0.
    default_max_steps: 999,
    default_gamma: 0.99,
    // Gymnasium's reward_threshold for MountainCarContinuous-v0.
    solved_threshold: |_| 90.0,
    threshold_source: "pgrad's",
    // Every step at full force, never at the goal.
    minimum_return: |max_steps| -0.1 * max_steps as f64,
    state_names: &["position", "velocity"],
    action_names: &[],
    action_space: ActionSpace::Interval { low: -1.0, high: 1.0 },
    observation_bounds,
    state_input,
    make: |max_steps| Box::new(MountainCarContinuous::new(max_steps)),
    scene,
};

/// The hill, the flag at the goal, and the car: MountainCar's picture with this goal.
fn scene(s: &[f64], _action: Option<Action>) -> Scene {
    super::mountain_car::picture(s[0], GOAL_POSITION)
}

#[derive(Clone, Debug)]
pub struct MountainCarContinuous {
    /// position, velocity, each as Gymnasium holds it.
    state: [Num; 2],
    clock: Clock,
}

impl MountainCarContinuous {
    pub fn new(max_steps: usize) -> Self {
        MountainCarContinuous {
            state: [Num::F64(0.0); 2],
            clock: Clock::new(max_steps),
        }
    }
}

impl Env for MountainCarContinuous {
    fn spec(&self) -> &'static EnvSpec {
        &SPEC
    }
    fn clock(&self) -> &Clock {
        &self.clock
    }

    /// Position uniform in [−0.6, −0.4), at rest, as a float64 array.
    fn reset(&mut self, rng: &mut StdRng) {
        self.state = [Num::F64(rng.random_range(-0.6..-0.4)), Num::F64(0.0)];
        self.clock.restart();
    }

    fn step(&mut self, action: Action) -> Step {
        let a = Num::F32(action.value());
        let py = Num::Py;
        let [mut position, mut velocity] = self.state;
        let force = a.py_max(py(-1.0)).py_min(py(1.0));
        let slope = py((py(3.0).mul(position).value()).cos() * 0.0025);
        velocity = velocity.add(force.mul(py(POWER)).sub(slope));
        if velocity.gt(py(MAX_SPEED)) {
            velocity = py(MAX_SPEED);
        }
        if velocity.lt(py(-MAX_SPEED)) {
            velocity = py(-MAX_SPEED);
        }
        position = position.add(velocity);
        if position.gt(py(MAX_POSITION)) {
            position = py(MAX_POSITION);
        }
        if position.lt(py(MIN_POSITION)) {
            position = py(MIN_POSITION);
        }
        if position.eq(py(MIN_POSITION)) && velocity.lt(py(0.0)) {
            velocity = py(0.0);
        }
        let terminated = position.ge(py(GOAL_POSITION)) && velocity.ge(py(0.0));
        // math.pow of the float32 action, in f64.
        let cost = pow2(a.value()) * 0.1;
        let reward = if terminated { 100.0 } else { 0.0 } - cost;
        self.state = [Num::F32(position.value() as f32), Num::F32(velocity.value() as f32)];
        Step {
            reward,
            terminated,
            truncated: self.clock.tick(),
        }
    }

    fn observe(&self, out: &mut Vec<f32>) {
        out.clear();
        out.extend(self.state.iter().map(|v| v.value() as f32));
    }

    fn state(&self) -> Vec<f64> {
        self.state.iter().map(|v| v.value()).collect()
    }

    /// A value that a float32 holds exactly is taken as a float32 (the state after a step), any
    /// other as a float64 (the state of a reset).
    fn set_state(&mut self, state: &[f64]) {
        for (s, &v) in self.state.iter_mut().zip(state) {
            *s = if (v as f32) as f64 == v {
                Num::F32(v as f32)
            } else {
                Num::F64(v)
            };
        }
    }
}
