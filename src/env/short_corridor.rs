//! The short corridor with switched actions (Sutton & Barto, Example 13.1).
//!
//! Three non-terminal states in a row, then the goal: `right` moves right and `left` moves left
//! (from the first state it stays put), except in the second state, where the two are switched.
//! Every step costs −1, the one that reaches the goal too, so under π(right) = p the start
//! state's value is (2p − 4) / (p(1 − p)): at best ≈ −11.6, at p ≈ 0.59.
//!
//! The states are aliased: every state gives the same observation, the constant \[1\]. A linear
//! policy then sees only the action (h(s, a, θ) = θ_a, the book's x(s, right) = [1, 0] and
//! x(s, left) = [0, 1]), and a linear value is a single weight (a Fourier basis drops an input
//! whose bounds are equal: its cosines are constants).

use super::scene::{Scene, Shape, BLACK, RED};
use super::{Action, ActionSpace, Clock, Env, EnvKind, EnvSpec, Step};
use rand::rngs::StdRng;

/// The goal, entered from the third state.
const GOAL: usize = 3;

/// v_π(s₀) for π(right) = p, from the three Bellman equations.
pub fn start_value(p: f64) -> f64 {
    (2.0 * p - 4.0) / (p * (1.0 - p))
}

pub const SPEC: EnvSpec = EnvSpec {
    kind: EnvKind::ShortCorridor,
    name: "short-corridor",
    // An episode under π(right) = 0.05 (the book's start) averages 82 steps; 1000 cuts the
    // long tail of a policy that has all but stopped going right.
    default_max_steps: 1000,
    default_gamma: 1.0,
    // Within 1.5 of the best value, −11.6: the mean of 100 episodes of the optimal policy (whose
    // returns have a standard deviation near 9) lies above it nine times in ten.
    solved_threshold: |_| -13.0,
    threshold_source: "pgrad's",
    minimum_return: |max_steps| -(max_steps as f64),
    state_names: &["position"],
    action_names: &["left", "right"],
    action_space: ActionSpace::Discrete(2),
    observation_bounds: || (vec![1.0], vec![1.0]),
    state_input: || (Vec::new(), vec![1.0], vec![1.0]),
    make: |max_steps| Box::new(ShortCorridor::new(max_steps)),
    scene,
};

/// The four cells, the agent's a dot; the switched cell is marked in red, the goal with a flag.
fn scene(s: &[f64], _action: Option<Action>) -> Scene {
    let at = s[0];
    let mut shapes = Vec::new();
    for cell in 0..=GOAL {
        let x = cell as f64;
        let colour = if cell == 1 { RED } else { BLACK };
        shapes.push(Shape::Line {
            points: vec![
                (x - 0.45, -0.4),
                (x + 0.45, -0.4),
                (x + 0.45, 0.4),
                (x - 0.45, 0.4),
                (x - 0.45, -0.4),
            ],
            colour,
            width: 2,
            dashes: (cell == GOAL).then_some((6, 4)),
        });
    }
    let goal = GOAL as f64;
    shapes.extend([
        Shape::Line {
            points: vec![(goal, -0.3), (goal, 0.3)],
            colour: BLACK,
            width: 2,
            dashes: None,
        },
        Shape::Rect {
            from: (goal, 0.15),
            to: (goal + 0.25, 0.3),
            colour: (60, 160, 60),
        },
        Shape::Dot {
            at: (at, 0.0),
            radius: 10,
            colour: (129, 132, 203),
        },
    ]);
    Scene {
        x: (-0.6, 3.6),
        y: (-0.8, 0.8),
        shapes,
    }
}

#[derive(Clone, Debug)]
pub struct ShortCorridor {
    /// 0, 1, 2, or the goal 3.
    position: usize,
    clock: Clock,
}

impl ShortCorridor {
    pub fn new(max_steps: usize) -> Self {
        ShortCorridor {
            position: 0,
            clock: Clock::new(max_steps),
        }
    }
}

impl Env for ShortCorridor {
    fn spec(&self) -> &'static EnvSpec {
        &SPEC
    }
    fn clock(&self) -> &Clock {
        &self.clock
    }

    /// Every episode starts in the first state (no randomness to draw).
    fn reset(&mut self, _rng: &mut StdRng) {
        self.position = 0;
        self.clock.restart();
    }

    fn step(&mut self, action: Action) -> Step {
        let action = action.index();
        debug_assert!(action < 2 && self.position < GOAL);
        let right = action == 1;
        // The second state switches the actions.
        let forward = if self.position == 1 { !right } else { right };
        self.position = if forward {
            self.position + 1
        } else {
            self.position.saturating_sub(1)
        };
        Step {
            reward: -1.0,
            terminated: self.position == GOAL,
            truncated: self.clock.tick(),
        }
    }

    fn observe(&self, out: &mut Vec<f32>) {
        out.clear();
        out.push(1.0);
    }

    fn state(&self) -> Vec<f64> {
        vec![self.position as f64]
    }

    fn set_state(&mut self, state: &[f64]) {
        self.position = (state[0].round().max(0.0) as usize).min(GOAL);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    /// Where each action leads from each state, and the −1 on every step, the last one too.
    #[test]
    fn transitions_are_the_books() {
        let mut env = ShortCorridor::new(100);
        env.reset(&mut StdRng::seed_from_u64(0));
        // (from, action, to): right moves right except in state 1; left from 0 stays.
        let table = [(0, 0, 0), (0, 1, 1), (1, 0, 2), (1, 1, 0), (2, 0, 1), (2, 1, 3)];
        for (from, action, to) in table {
            env.set_state(&[from as f64]);
            let step = env.step(Action::Discrete(action));
            assert_eq!(env.state(), vec![to as f64], "{from} --{action}-->");
            assert_eq!(step.reward, -1.0);
            assert_eq!(step.terminated, to == GOAL);
        }
        let mut obs = Vec::new();
        env.observe(&mut obs);
        assert_eq!(obs, vec![1.0], "every state looks the same");
    }

    /// The shortest path, right-left-right, is three steps; the cap truncates without terminating.
    #[test]
    fn an_episode_ends_at_the_goal_or_is_cut_by_the_cap() {
        let mut env = ShortCorridor::new(4);
        env.reset(&mut StdRng::seed_from_u64(0));
        let steps: Vec<Step> = [1, 0, 1].iter().map(|&a| env.step(Action::Discrete(a))).collect();
        assert!(steps[2].terminated && !steps[2].truncated);
        assert!(steps[..2].iter().all(|s| !s.terminated));
        env.reset(&mut StdRng::seed_from_u64(0));
        let last = (0..4).map(|_| env.step(Action::Discrete(0))).last().expect("4 steps");
        assert!(last.truncated && !last.terminated);
    }

    /// The book's optimum: v(s₀) ≈ −11.6 at π(right) ≈ 0.59, and −82 for ε-greedy left.
    #[test]
    fn the_start_value_is_the_books() {
        let (p, v) = (1..1000)
            .map(|i| i as f64 / 1000.0)
            .map(|p| (p, start_value(p)))
            .fold((0.0, f64::NEG_INFINITY), |best, x| if x.1 > best.1 { x } else { best });
        assert!((p - 0.59).abs() < 0.01 && (v + 11.657).abs() < 0.01, "{p} {v}");
        assert!((start_value(0.05) + 82.1).abs() < 0.1);
    }
}
