//! Pendulum, step for step equal to Gymnasium's `Pendulum-v1` under NumPy 2.
//!
//! A rod hinged at one end, θ = 0 upright, swung by a torque u ∈ [−2, 2] (clipped where
//! applied). Reward −(θ̃² + 0.1 θ̇² + 0.001 u²) with θ̃ the angle normalised to [−π, π); never
//! terminal, cut at 200 steps. The state is float64; the torque terms are float32 (NumPy 2 keeps
//! a float32 times a Python float in float32), as [`Num`] computes them.

use super::nep50::{pow2, pow2_f32, Num};
use super::scene::{Scene, Shape, BLACK};
use super::{Action, ActionSpace, Clock, Env, EnvKind, EnvSpec, Step};
use rand::rngs::StdRng;
use rand::RngExt;
use std::f64::consts::PI;

const MAX_SPEED: f64 = 8.0;
const MAX_TORQUE: f32 = 2.0;
const DT: f64 = 0.05;
/// 3g / (2l) with g = 10, l = 1.
const GRAVITY_TERM: f64 = 15.0;
/// 3 / (m l²) with m = l = 1.
const TORQUE_TERM: f64 = 3.0;

pub const SPEC: EnvSpec = EnvSpec {
    kind: EnvKind::Pendulum,
    name: "pendulum",
    // Gymnasium's TimeLimit for Pendulum-v1.
    default_max_steps: 200,
    default_gamma: 0.99,
    // Gymnasium has none. −200 over 100 episodes: the swing-up from a random start and balancing
    // for the rest of the 200 steps (rl-baselines-zoo's tuned agents reach −150 to −200).
    solved_threshold: |_| -200.0,
    threshold_source: "pgrad's",
    // Every step at the worst cost: π² + 0.1·8² + 0.001·2².
    minimum_return: |max_steps| -(PI * PI + 6.4 + 0.004) * max_steps as f64,
    state_names: &["theta", "theta_dot"],
    action_names: &[],
    action_space: ActionSpace::Interval {
        low: -MAX_TORQUE,
        high: MAX_TORQUE,
    },
    // cos θ, sin θ, θ̇: Gymnasium's observation space.
    observation_bounds: || (vec![-1.0, -1.0, -MAX_SPEED as f32], vec![1.0, 1.0, MAX_SPEED as f32]),
    // θ from its (cos, sin) pair, and θ̇.
    state_input: || {
        (
            vec![[0, 1]],
            vec![-PI as f32, -MAX_SPEED as f32],
            vec![PI as f32, MAX_SPEED as f32],
        )
    },
    make: |max_steps| Box::new(Pendulum::new(max_steps)),
    scene,
};

/// NumPy's `((x + π) % (2π)) − π`: the remainder takes the divisor's sign.
fn angle_normalize(x: f64) -> f64 {
    (x + PI).rem_euclid(2.0 * PI) - PI
}

/// The rod from its hinge, θ = 0 pointing up, and the torque about to be applied: an arc round
/// the hinge, its length |u| (clipped, as applied) over the bound, clockwise for u > 0 (θ
/// grows clockwise), with a dot at its head.
fn scene(s: &[f64], action: Option<Action>) -> Scene {
    let theta = s[0];
    let tip = (theta.sin(), theta.cos());
    let mut shapes = vec![
        Shape::Line {
            points: vec![(0.0, 0.0), tip],
            colour: (204, 77, 77),
            width: 10,
            dashes: None,
        },
        Shape::Dot {
            at: (0.0, 0.0),
            radius: 6,
            colour: BLACK,
        },
    ];
    let u = action.map_or(0.0, |a| a.value().clamp(-MAX_TORQUE, MAX_TORQUE) as f64);
    if u != 0.0 {
        // Up to three quarters of a turn, in steps of 1/32 of the bound.
        let (radius, steps) = (0.35, (32.0 * u.abs() / MAX_TORQUE as f64).ceil() as usize);
        let span = 1.5 * PI * u / MAX_TORQUE as f64;
        let points: Vec<(f64, f64)> = (0..=steps)
            .map(|i| {
                let phi = PI / 2.0 - span * i as f64 / steps as f64;
                (radius * phi.cos(), radius * phi.sin())
            })
            .collect();
        let head = points[points.len() - 1];
        shapes.push(Shape::Line {
            points,
            colour: (51, 102, 204),
            width: 4,
            dashes: None,
        });
        shapes.push(Shape::Dot {
            at: head,
            radius: 5,
            colour: (51, 102, 204),
        });
    }
    Scene {
        x: (-1.3, 1.3),
        y: (-1.3, 1.3),
        shapes,
    }
}

#[derive(Clone, Debug)]
pub struct Pendulum {
    /// θ, θ̇ (float64).
    state: [f64; 2],
    clock: Clock,
}

impl Pendulum {
    pub fn new(max_steps: usize) -> Self {
        Pendulum {
            state: [0.0; 2],
            clock: Clock::new(max_steps),
        }
    }
}

impl Env for Pendulum {
    fn spec(&self) -> &'static EnvSpec {
        &SPEC
    }
    fn clock(&self) -> &Clock {
        &self.clock
    }

    /// θ uniform in [−π, π), θ̇ uniform in [−1, 1).
    fn reset(&mut self, rng: &mut StdRng) {
        self.state = [rng.random_range(-PI..PI), rng.random_range(-1.0..1.0)];
        self.clock.restart();
    }

    fn step(&mut self, action: Action) -> Step {
        let [th, thdot] = self.state;
        // np.clip of the float32 action: float32.
        let u = Num::F32(action.value().clamp(-MAX_TORQUE, MAX_TORQUE));
        let (py, f64n) = (Num::Py, Num::F64);
        let u_cost = py(0.001).mul(Num::F32(pow2_f32(u.value() as f32)));
        let costs = f64n(pow2(angle_normalize(th)) + 0.1 * pow2(thdot)).add(u_cost);
        let push = f64n(GRAVITY_TERM * th.sin()).add(py(TORQUE_TERM).mul(u));
        let newthdot = (thdot + push.value() * DT).clamp(-MAX_SPEED, MAX_SPEED);
        let newth = th + newthdot * DT;
        self.state = [newth, newthdot];
        Step {
            reward: -costs.value(),
            terminated: false,
            truncated: self.clock.tick(),
        }
    }

    fn observe(&self, out: &mut Vec<f32>) {
        out.clear();
        let [th, thdot] = self.state;
        out.extend([th.cos() as f32, th.sin() as f32, thdot as f32]);
    }

    fn state(&self) -> Vec<f64> {
        self.state.to_vec()
    }

    fn set_state(&mut self, state: &[f64]) {
        self.state.copy_from_slice(state);
    }
}
