//! Generalised advantage estimation (Schulman et al. 2016), as Stable-Baselines3's rollout
//! buffer computes it, for one environment's n steps of a rollout:
//!
//! δ_t = R_{t+1} + γ·V(S_{t+1})·[not done] − V(S_t),  Â_t = δ_t + γλ·[not done]·Â_{t+1},
//!
//! and the value targets Â_t + V(S_t). A termination cuts the sum. A truncation (a time limit, not
//! a terminal state) cuts it too, but its reward gets γ·V(terminal observation) added first, as
//! SB3 does, so the cut episode is bootstrapped. λ = 1 gives n-step returns, λ = 0 one-step TD.

/// How a rollout step ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StepEnd {
    /// The episode goes on: S_{t+1} is the next step's state.
    Continues,
    /// A terminal state: its value is 0.
    Terminated,
    /// A time limit: the episode was cut at a state whose value is `terminal_value` (V of the
    /// terminal observation, not of the reset one the environment moved on to).
    Truncated { terminal_value: f64 },
}

/// One environment's step of a rollout: R_{t+1}, V(S_t) and how it ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RolloutStep {
    pub reward: f64,
    pub value: f64,
    pub end: StepEnd,
}

/// The advantages Â_t of `steps`, with V(S_n) = `last_value` after the last one (the state the
/// next rollout starts from).
pub fn advantages(steps: &[RolloutStep], last_value: f64, gamma: f64, lambda: f64) -> Vec<f64> {
    let mut out = vec![0.0; steps.len()];
    let mut next_advantage = 0.0;
    let mut next_value = last_value;
    for (t, step) in steps.iter().enumerate().rev() {
        let (reward, going_on) = match step.end {
            StepEnd::Continues => (step.reward, 1.0),
            StepEnd::Terminated => (step.reward, 0.0),
            StepEnd::Truncated { terminal_value } => (step.reward + gamma * terminal_value, 0.0),
        };
        let delta = reward + gamma * next_value * going_on - step.value;
        next_advantage = delta + gamma * lambda * going_on * next_advantage;
        out[t] = next_advantage;
        next_value = step.value;
    }
    out
}

/// The value targets Â_t + V(S_t).
pub fn value_targets(steps: &[RolloutStep], advantages: &[f64]) -> Vec<f64> {
    steps.iter().zip(advantages).map(|(s, a)| a + s.value).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Five steps: a termination after step 1, a truncation after step 3 (V(terminal) = 4),
    /// and the rollout cut after step 4 with V(S_5) = 10.
    fn rollout() -> (Vec<RolloutStep>, f64) {
        let step = |reward, value, end| RolloutStep { reward, value, end };
        (
            vec![
                step(1.0, 0.5, StepEnd::Continues),
                step(2.0, 1.5, StepEnd::Terminated),
                step(0.5, 2.0, StepEnd::Continues),
                step(1.0, 3.0, StepEnd::Truncated { terminal_value: 4.0 }),
                step(-1.0, 6.0, StepEnd::Continues),
            ],
            10.0,
        )
    }

    #[test]
    fn gae_by_hand_with_a_termination_and_a_truncation() {
        let (steps, last) = rollout();
        let (g, l) = (0.9, 0.8);
        let a = advantages(&steps, last, g, l);
        // Backwards: δ4 = −1 + 0.9·10 − 6 = 2;  Â4 = 2.
        // δ3 = (1 + 0.9·4) − 3 = 1.6 (cut);  Â3 = 1.6.
        // δ2 = 0.5 + 0.9·3 − 2 = 1.2;  Â2 = 1.2 + 0.72·1.6 = 2.352.
        // δ1 = 2 − 1.5 = 0.5 (terminal);  Â1 = 0.5.
        // δ0 = 1 + 0.9·1.5 − 0.5 = 1.85;  Â0 = 1.85 + 0.72·0.5 = 2.21.
        let expected = [2.21, 0.5, 2.352, 1.6, 2.0];
        for (x, e) in a.iter().zip(expected) {
            assert!((x - e).abs() < 1e-12, "{a:?}");
        }
        let targets = value_targets(&steps, &a);
        assert!((targets[4] - 8.0).abs() < 1e-12 && (targets[1] - 2.0).abs() < 1e-12);
    }

    /// λ = 1: Â_t + V(S_t) is the discounted return to the episode's end or the rollout's,
    /// bootstrapped there (n-step returns); λ = 0: Â_t is the one-step TD error.
    #[test]
    fn lambda_one_is_n_step_returns_and_lambda_zero_one_step_td() {
        let (steps, last) = rollout();
        let g = 0.9;
        let returns = value_targets(&steps, &advantages(&steps, last, g, 1.0));
        let expected = [
            1.0 + g * 2.0,
            2.0,
            0.5 + g * (1.0 + g * 4.0),
            1.0 + g * 4.0,
            -1.0 + g * 10.0,
        ];
        for (x, e) in returns.iter().zip(expected) {
            assert!((x - e).abs() < 1e-12, "{returns:?}");
        }
        let td = advantages(&steps, last, g, 0.0);
        let next_values = [1.5, 0.0, 3.0, 0.0, 10.0];
        let rewards = [1.0, 2.0, 0.5, 1.0 + g * 4.0, -1.0];
        for t in 0..5 {
            let delta = rewards[t] + g * next_values[t] - steps[t].value;
            assert!((td[t] - delta).abs() < 1e-12, "step {t}: {td:?}");
        }
    }
}
