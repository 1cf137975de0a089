//! CartPole, step for step equal to Gymnasium's `CartPole-v1` (Euler integrator).

use super::scene::{Scene, Shape, BLACK, RED};
use super::{Action, ActionSpace, Clock, Env, EnvKind, EnvSpec, Step};
use rand::rngs::StdRng;
use rand::RngExt;

const GRAVITY: f64 = 9.8;
const MASS_CART: f64 = 1.0;
const MASS_POLE: f64 = 0.1;
const TOTAL_MASS: f64 = MASS_POLE + MASS_CART;
/// Half the pole's length, as Gymnasium names it `length`.
const LENGTH: f64 = 0.5;
const POLE_MASS_LENGTH: f64 = MASS_POLE * LENGTH;
const FORCE_MAG: f64 = 10.0;
const TAU: f64 = 0.02;
pub const X_THRESHOLD: f64 = 2.4;
/// 12 degrees, computed as Gymnasium does (`12 * 2 * math.pi / 360`).
pub const THETA_THRESHOLD: f64 = 12.0 * 2.0 * std::f64::consts::PI / 360.0;

pub const SPEC: EnvSpec = EnvSpec {
    kind: EnvKind::Cartpole,
    name: "cartpole",
    // The study's cap (Gymnasium's v1 uses 500).
    default_max_steps: 200,
    default_gamma: 0.99,
    // Gymnasium's reward_threshold of the version with this cap: CartPole-v1 (500 steps) 475,
    // CartPole-v0 (200 steps) 195; under any other cap 97.5 % of it, as v0's.
    solved_threshold: |max_steps| match max_steps {
        500 => 475.0,
        cap => 0.975 * cap as f64,
    },
    threshold_source: "97.5 % of the cap, as CartPole-v0's",
    minimum_return: |_| 1.0,
    state_names: &["x", "x_dot", "theta", "theta_dot"],
    action_names: &["push left", "push right"],
    action_space: ActionSpace::Discrete(2),
    observation_bounds,
    state_input: || {
        let (lower, upper) = observation_bounds();
        (Vec::new(), lower, upper)
    },
    make: |max_steps| Box::new(CartPole::new(max_steps)),
    scene,
};

/// Bounds of each observation entry for min-max scaling. The velocities are unbounded: ±3 and
/// ±3.5 cover what a balancing policy visits, and values beyond are clamped.
fn observation_bounds() -> (Vec<f32>, Vec<f32>) {
    (
        vec![-2.4, -3.0, -THETA_THRESHOLD as f32, -3.5],
        vec![2.4, 3.0, THETA_THRESHOLD as f32, 3.5],
    )
}

/// The cart on its track between the limits, the pole leaning by θ.
fn scene(s: &[f64], _action: Option<Action>) -> Scene {
    let (x, theta) = (s[0], s[2]);
    let (w, h) = (0.5, 0.3);
    // The pole is 2 × the half-length 0.5; θ > 0 leans it to the right.
    let pivot = (x, h / 2.0);
    let tip = (x + theta.sin(), h / 2.0 + theta.cos());
    let mut shapes = vec![Shape::Line {
        points: vec![(-3.0, 0.0), (3.0, 0.0)],
        colour: BLACK,
        width: 2,
        dashes: None,
    }];
    for lim in [-X_THRESHOLD, X_THRESHOLD] {
        shapes.push(Shape::Line {
            points: vec![(lim, -0.4), (lim, 1.4)],
            colour: RED,
            width: 2,
            dashes: Some((6, 4)),
        });
    }
    shapes.extend([
        Shape::Rect {
            from: (x - w / 2.0, -h / 2.0),
            to: (x + w / 2.0, h / 2.0),
            colour: BLACK,
        },
        Shape::Line {
            points: vec![pivot, tip],
            colour: (202, 152, 101),
            width: 8,
            dashes: None,
        },
        Shape::Dot {
            at: pivot,
            radius: 5,
            colour: (129, 132, 203),
        },
    ]);
    Scene {
        x: (-3.0, 3.0),
        y: (-0.6, 1.6),
        shapes,
    }
}

#[derive(Clone, Debug)]
pub struct CartPole {
    /// x, ẋ, θ, θ̇
    state: [f64; 4],
    clock: Clock,
}

impl CartPole {
    pub fn new(max_steps: usize) -> Self {
        CartPole {
            state: [0.0; 4],
            clock: Clock::new(max_steps),
        }
    }
}

impl Env for CartPole {
    fn spec(&self) -> &'static EnvSpec {
        &SPEC
    }
    fn clock(&self) -> &Clock {
        &self.clock
    }

    fn reset(&mut self, rng: &mut StdRng) {
        for s in self.state.iter_mut() {
            *s = rng.random_range(-0.05..0.05);
        }
        self.clock.restart();
    }

    fn step(&mut self, action: Action) -> Step {
        let action = action.index();
        debug_assert!(action < 2);
        let [x, x_dot, theta, theta_dot] = self.state;
        let force = if action == 1 { FORCE_MAG } else { -FORCE_MAG };
        let (sintheta, costheta) = theta.sin_cos();
        let temp = (force + POLE_MASS_LENGTH * (theta_dot * theta_dot) * sintheta) / TOTAL_MASS;
        let thetaacc = (GRAVITY * sintheta - costheta * temp)
            / (LENGTH * (4.0 / 3.0 - MASS_POLE * (costheta * costheta) / TOTAL_MASS));
        let xacc = temp - POLE_MASS_LENGTH * thetaacc * costheta / TOTAL_MASS;
        // Euler: positions move with the old velocities.
        self.state = [
            x + TAU * x_dot,
            x_dot + TAU * xacc,
            theta + TAU * theta_dot,
            theta_dot + TAU * thetaacc,
        ];
        let [x, _, theta, _] = self.state;
        // Gymnasium's comparisons, whose NaN is not terminal (a range's `contains` would say it is).
        #[allow(clippy::manual_range_contains)]
        let terminated = x < -X_THRESHOLD || x > X_THRESHOLD || theta < -THETA_THRESHOLD || theta > THETA_THRESHOLD;
        Step {
            reward: 1.0,
            terminated,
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
