//! Acrobot, step for step equal to Gymnasium's `Acrobot-v1` ("book" dynamics, one RK4 step).

use super::scene::{Scene, Shape, RED};
use super::{Action, ActionSpace, Clock, Env, EnvKind, EnvSpec, Step};
use rand::rngs::StdRng;
use rand::RngExt;
use std::f64::consts::PI;

const DT: f64 = 0.2;
const LINK_LENGTH_1: f64 = 1.0;
const LINK_MASS_1: f64 = 1.0;
const LINK_MASS_2: f64 = 1.0;
const LINK_COM_POS_1: f64 = 0.5;
const LINK_COM_POS_2: f64 = 0.5;
const LINK_MOI: f64 = 1.0;
const G: f64 = 9.8;
pub const MAX_VEL_1: f64 = 4.0 * PI;
pub const MAX_VEL_2: f64 = 9.0 * PI;
const AVAIL_TORQUE: [f64; 3] = [-1.0, 0.0, 1.0];

pub const SPEC: EnvSpec = EnvSpec {
    kind: EnvKind::Acrobot,
    name: "acrobot",
    // Gymnasium's Acrobot-v1 cap.
    default_max_steps: 500,
    default_gamma: 0.99,
    solved_threshold: |_| -100.0,
    threshold_source: "pgrad's",
    // Every step −1 and cut by the cap.
    minimum_return: |max_steps| -(max_steps as f64),
    state_names: &["theta1", "theta2", "theta1_dot", "theta2_dot"],
    action_names: &["torque −1", "torque 0", "torque +1"],
    action_space: ActionSpace::Discrete(3),
    observation_bounds,
    // The raw state: the two angles from their (cos, sin) pairs, bounds ±π, and the velocities.
    state_input: || {
        let (v1, v2) = (MAX_VEL_1 as f32, MAX_VEL_2 as f32);
        let pi = std::f32::consts::PI;
        (vec![[0, 1], [2, 3]], vec![-pi, -pi, -v1, -v2], vec![pi, pi, v1, v2])
    },
    make: |max_steps| Box::new(Acrobot::new(max_steps)),
    scene,
};

/// cos θ1, sin θ1, cos θ2, sin θ2 in [−1, 1]; the velocities within their limits.
fn observation_bounds() -> (Vec<f32>, Vec<f32>) {
    let (v1, v2) = (MAX_VEL_1 as f32, MAX_VEL_2 as f32);
    (vec![-1.0, -1.0, -1.0, -1.0, -v1, -v2], vec![1.0, 1.0, 1.0, 1.0, v1, v2])
}

/// The two links hanging from the pivot, and the goal height one link above it.
fn scene(s: &[f64], _action: Option<Action>) -> Scene {
    let (t1, t2) = (s[0], s[1]);
    let p1 = (t1.sin(), -t1.cos());
    let p2 = (p1.0 + (t1 + t2).sin(), p1.1 - (t1 + t2).cos());
    debug_assert!((p2.1 - Acrobot::tip_height(s)).abs() < 1e-9);
    let link = |from, to| Shape::Line {
        points: vec![from, to],
        colour: (0, 204, 204),
        width: 10,
        dashes: None,
    };
    let joint = |at| Shape::Dot {
        at,
        radius: 7,
        colour: (204, 204, 0),
    };
    Scene {
        x: (-2.6, 2.6),
        y: (-2.3, 2.3),
        shapes: vec![
            Shape::Line {
                points: vec![(-2.6, 1.0), (2.6, 1.0)],
                colour: RED,
                width: 2,
                dashes: Some((8, 5)),
            },
            link((0.0, 0.0), p1),
            link(p1, p2),
            joint((0.0, 0.0)),
            joint(p1),
        ],
    }
}

#[derive(Clone, Debug)]
pub struct Acrobot {
    /// θ1, θ2, θ̇1, θ̇2
    state: [f64; 4],
    clock: Clock,
}

impl Acrobot {
    pub fn new(max_steps: usize) -> Self {
        Acrobot {
            state: [0.0; 4],
            clock: Clock::new(max_steps),
        }
    }

    /// Height of the tip above the pivot, in link lengths: the goal is > 1.
    pub fn tip_height(state: &[f64]) -> f64 {
        -state[0].cos() - (state[1] + state[0]).cos()
    }
}

/// Gymnasium's `_dsdt` with book dynamics; `s` is (θ1, θ2, θ̇1, θ̇2) and `a` the torque.
fn dsdt(s: [f64; 4], a: f64) -> [f64; 4] {
    let (m1, m2, l1, lc1, lc2, i1, i2) = (
        LINK_MASS_1,
        LINK_MASS_2,
        LINK_LENGTH_1,
        LINK_COM_POS_1,
        LINK_COM_POS_2,
        LINK_MOI,
        LINK_MOI,
    );
    let [theta1, theta2, dtheta1, dtheta2] = s;
    let d1 = m1 * (lc1 * lc1) + m2 * ((l1 * l1) + (lc2 * lc2) + 2.0 * l1 * lc2 * theta2.cos()) + i1 + i2;
    let d2 = m2 * ((lc2 * lc2) + l1 * lc2 * theta2.cos()) + i2;
    let phi2 = m2 * lc2 * G * (theta1 + theta2 - PI / 2.0).cos();
    let phi1 = -m2 * l1 * lc2 * (dtheta2 * dtheta2) * theta2.sin()
        - 2.0 * m2 * l1 * lc2 * dtheta2 * dtheta1 * theta2.sin()
        + (m1 * lc1 + m2 * l1) * G * (theta1 - PI / 2.0).cos()
        + phi2;
    let ddtheta2 = (a + d2 / d1 * phi1 - m2 * l1 * lc2 * (dtheta1 * dtheta1) * theta2.sin() - phi2)
        / (m2 * (lc2 * lc2) + i2 - (d2 * d2) / d1);
    let ddtheta1 = -(d2 * ddtheta2 + phi1) / d1;
    [dtheta1, dtheta2, ddtheta1, ddtheta2]
}

/// One classical Runge-Kutta step over [0, DT], in Gymnasium's order of operations.
fn rk4(y0: [f64; 4], a: f64) -> [f64; 4] {
    let dt2 = DT / 2.0;
    let add = |y: [f64; 4], h: f64, k: [f64; 4]| std::array::from_fn(|i| y[i] + h * k[i]);
    let k1 = dsdt(y0, a);
    let k2 = dsdt(add(y0, dt2, k1), a);
    let k3 = dsdt(add(y0, dt2, k2), a);
    let k4 = dsdt(add(y0, DT, k3), a);
    std::array::from_fn(|i| y0[i] + DT / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
}

fn wrap(mut x: f64, m: f64, big_m: f64) -> f64 {
    let diff = big_m - m;
    while x > big_m {
        x -= diff;
    }
    while x < m {
        x += diff;
    }
    x
}

impl Env for Acrobot {
    fn spec(&self) -> &'static EnvSpec {
        &SPEC
    }
    fn clock(&self) -> &Clock {
        &self.clock
    }

    fn reset(&mut self, rng: &mut StdRng) {
        // Gymnasium draws in f64 and stores the start state as float32.
        for s in self.state.iter_mut() {
            *s = rng.random_range(-0.1f64..0.1) as f32 as f64;
        }
        self.clock.restart();
    }

    fn step(&mut self, action: Action) -> Step {
        let action = action.index();
        let mut ns = rk4(self.state, AVAIL_TORQUE[action]);
        ns[0] = wrap(ns[0], -PI, PI);
        ns[1] = wrap(ns[1], -PI, PI);
        ns[2] = ns[2].clamp(-MAX_VEL_1, MAX_VEL_1);
        ns[3] = ns[3].clamp(-MAX_VEL_2, MAX_VEL_2);
        self.state = ns;
        let terminated = Self::tip_height(&self.state) > 1.0;
        Step {
            reward: if terminated { 0.0 } else { -1.0 },
            terminated,
            truncated: self.clock.tick(),
        }
    }

    fn observe(&self, out: &mut Vec<f32>) {
        let [t1, t2, d1, d2] = self.state;
        out.clear();
        out.extend([t1.cos(), t1.sin(), t2.cos(), t2.sin(), d1, d2].map(|v| v as f32));
    }

    fn state(&self) -> Vec<f64> {
        self.state.to_vec()
    }

    fn set_state(&mut self, state: &[f64]) {
        self.state.copy_from_slice(state);
    }
}
