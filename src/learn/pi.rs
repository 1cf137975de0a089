//! π(·|s) at one state, as an agent acts from it: a softmax's probabilities or a Gaussian's
//! μ and σ. How an action is drawn from it, its ln π, and whether it was greedy.

use super::behaviour::{is_non_greedy, Behaviour};
use super::score::acting_probs;
use crate::env::Action;
use crate::param::{softmax, softmax_of_exps, Distribution, FEW_ACTIONS};
use rand::rngs::StdRng;
use rand::RngExt;

#[derive(Clone, Debug, PartialEq)]
pub enum Pi {
    /// π(a|s) of every discrete action.
    Softmax(Vec<f32>),
    /// N(μ, σ²) over one real action.
    Gaussian { mu: f64, sigma: f64 },
}

impl Pi {
    /// π from the policy's outputs at one state (the softmax's floored at ε where a floor is set).
    pub fn of(distribution: Distribution, outputs: &[f32], floor: Option<f64>) -> Pi {
        match distribution {
            Distribution::Softmax => Pi::Softmax(acting_probs(softmax(outputs), floor)),
            Distribution::Gaussian => Pi::Gaussian {
                mu: outputs[0] as f64,
                sigma: (outputs[1] as f64).exp(),
            },
        }
    }

    /// A ~ π, or the greedy action (the argmax; μ for a Gaussian). A softmax consumes one uniform
    /// per step and a Gaussian two (Box–Muller), greedy or not, so a run's stream stays aligned
    /// across behaviours. The Gaussian's draw is rounded to float32, the action's type in
    /// Gymnasium: that rounded action is the one applied, recorded and scored.
    pub fn choose(&self, behaviour: &Behaviour, rng: &mut StdRng) -> Action {
        match self {
            Pi::Softmax(probs) => Action::Discrete(behaviour.choose(probs, rng.random::<f64>())),
            Pi::Gaussian { mu, sigma } => {
                let (u1, u2) = (rng.random::<f64>(), rng.random::<f64>());
                if behaviour.greedy {
                    return Action::Continuous(*mu as f32);
                }
                // 1 − u1 ∈ (0, 1]: the logarithm is finite.
                let z = (-2.0 * (1.0 - u1).ln()).sqrt() * (std::f64::consts::TAU * u2).cos();
                Action::Continuous((mu + sigma * z) as f32)
            }
        }
    }

    /// ln π(a|s): a probability's logarithm, or the log density of the Gaussian.
    pub fn log_prob(&self, action: Action) -> f64 {
        match self {
            Pi::Softmax(probs) => (probs[action.index()] as f64).ln(),
            Pi::Gaussian { mu, sigma } => {
                let z = (action.value() as f64 - mu) / sigma;
                -0.5 * z * z - sigma.ln() - 0.5 * (std::f64::consts::TAU).ln()
            }
        }
    }

    /// H(π(·|s)): −Σ π ln π, or ½ ln(2πe σ²).
    pub fn entropy(&self) -> f64 {
        match self {
            Pi::Softmax(probs) => -probs
                .iter()
                .filter(|&&p| p > 0.0)
                .map(|&p| p as f64 * (p as f64).ln())
                .sum::<f64>(),
            Pi::Gaussian { sigma, .. } => 0.5 * (std::f64::consts::TAU * std::f64::consts::E).ln() + sigma.ln(),
        }
    }

    /// ln π(a|s) and H(π(·|s)) together, the same bits as [`Pi::log_prob`] and [`Pi::entropy`]: a
    /// softmax's ln π(a|s) is the one its entropy takes anyway.
    pub fn log_prob_and_entropy(&self, action: Action) -> (f64, f64) {
        match self {
            Pi::Softmax(probs) => softmax_log_prob_and_entropy(probs, action.index()),
            Pi::Gaussian { .. } => (self.log_prob(action), self.entropy()),
        }
    }

    /// Whether the action was not a most probable one; none for a real action, where every
    /// sample differs from μ with probability 1 and the count would say nothing.
    pub fn is_non_greedy(&self, action: Action) -> Option<bool> {
        match self {
            Pi::Softmax(probs) => Some(is_non_greedy(probs, action.index())),
            Pi::Gaussian { .. } => None,
        }
    }

    pub fn is_finite(&self) -> bool {
        match self {
            Pi::Softmax(probs) => probs.iter().all(|p| p.is_finite()),
            Pi::Gaussian { mu, sigma } => mu.is_finite() && sigma.is_finite(),
        }
    }

    /// π(A|S) for a softmax, or the density N(a; μ, σ²).
    pub fn density(&self, action: Action) -> f64 {
        match self {
            Pi::Softmax(probs) => probs[action.index()] as f64,
            Pi::Gaussian { .. } => self.log_prob(action).exp(),
        }
    }
}

/// [`Pi::log_prob_and_entropy`] of an unfloored softmax of at most [`FEW_ACTIONS`] actions, from
/// its terms e^{z − max z} and their sum (`param::softmax_exps`), with π on the stack: an update
/// asks this of every sample.
pub fn log_prob_and_entropy_of_exps(e: &[f64], sum: f64, action: Action) -> (f64, f64) {
    let mut probs = [0.0f32; FEW_ACTIONS];
    let probs = &mut probs[..e.len()];
    softmax_of_exps(e, sum, probs);
    softmax_log_prob_and_entropy(probs, action.index())
}

/// ln p_a and −Σ p ln p (over p > 0) of a softmax's probabilities.
fn softmax_log_prob_and_entropy(probs: &[f32], a: usize) -> (f64, f64) {
    let log_prob = (probs[a] as f64).ln();
    let sum = probs
        .iter()
        .enumerate()
        .filter(|&(_, &p)| p > 0.0)
        .map(|(j, &p)| p as f64 * if j == a { log_prob } else { (p as f64).ln() })
        .sum::<f64>();
    (log_prob, -sum)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    /// The Gaussian's draws have its mean and spread, its greedy action is μ, and its log
    /// density is the normal one.
    #[test]
    fn gaussian_draws_have_its_moments_and_log_density() {
        let pi = Pi::of(Distribution::Gaussian, &[0.5, 0.2f32.ln()], None);
        let mut rng = StdRng::seed_from_u64(3);
        let b = Behaviour::default();
        let n = 20_000;
        let draws: Vec<f64> = (0..n).map(|_| pi.choose(&b, &mut rng).value() as f64).collect();
        let mean = draws.iter().sum::<f64>() / n as f64;
        let var = draws.iter().map(|a| (a - mean).powi(2)).sum::<f64>() / n as f64;
        // Standard errors: 0.2/√n ≈ 0.0014 for the mean, ≈ 0.0003 for the variance 0.04.
        assert!((mean - 0.5).abs() < 0.006, "mean {mean}");
        assert!((var - 0.04).abs() < 0.0015, "variance {var}");
        let greedy = Behaviour { greedy: true, ..b };
        assert_eq!(pi.choose(&greedy, &mut rng), Action::Continuous(0.5));
        // N(0.7; 0.5, 0.2²) = exp(−½) / (0.2 √(2π)).
        let expected = (-0.5f64).exp() / (0.2 * std::f64::consts::TAU.sqrt());
        let got = pi.density(Action::Continuous(0.7));
        assert!((got - expected).abs() < 1e-5 * expected, "{got} vs {expected}");
        assert_eq!(pi.is_non_greedy(Action::Continuous(0.7)), None);
    }

    /// ln π and H together are the bits of each alone, for every action, with a zero
    /// probability among them, and for a Gaussian.
    #[test]
    fn log_prob_and_entropy_are_each_alones_bits() {
        let pis = [
            Pi::Softmax(vec![0.3, 0.0, 0.7]),
            Pi::Softmax(vec![1e-30, 1.0 - 1e-7, 1e-7]),
            Pi::Softmax(vec![0.25; 4]),
        ];
        for pi in &pis {
            let Pi::Softmax(probs) = pi else { unreachable!() };
            for a in 0..probs.len() {
                let action = Action::Discrete(a);
                let (log_prob, entropy) = pi.log_prob_and_entropy(action);
                assert_eq!(log_prob.to_bits(), pi.log_prob(action).to_bits(), "{pi:?} {a}");
                assert_eq!(entropy.to_bits(), pi.entropy().to_bits(), "{pi:?} {a}");
            }
        }
        // From a softmax's terms, π on the stack: the bits of π's own.
        let logits: Vec<f32> = (0..8).map(|j| (j as f32 * 0.7).sin() * 3.0).collect();
        for n in [1, 2, 3, FEW_ACTIONS] {
            let pi = Pi::of(Distribution::Softmax, &logits[..n], None);
            let mut e = vec![0.0; n];
            let sum = crate::param::softmax_exps(&logits[..n], &mut e);
            for a in 0..n {
                let action = Action::Discrete(a);
                let (lp, h) = log_prob_and_entropy_of_exps(&e, sum, action);
                assert_eq!(
                    (lp.to_bits(), h.to_bits()),
                    (pi.log_prob(action).to_bits(), pi.entropy().to_bits())
                );
            }
        }
        let gaussian = Pi::Gaussian { mu: 0.2, sigma: 0.7 };
        let action = Action::Continuous(0.5);
        let (log_prob, entropy) = gaussian.log_prob_and_entropy(action);
        assert_eq!(
            (log_prob.to_bits(), entropy.to_bits()),
            (gaussian.log_prob(action).to_bits(), gaussian.entropy().to_bits())
        );
    }

    /// Greedy or not, a Gaussian step takes two uniforms and a softmax step one.
    #[test]
    fn each_step_consumes_a_fixed_number_of_uniforms() {
        let gaussian = Pi::Gaussian { mu: 0.0, sigma: 1.0 };
        let softmax = Pi::Softmax(vec![0.5, 0.5]);
        for greedy in [false, true] {
            let b = Behaviour {
                confidence_threshold: None,
                greedy,
            };
            let (mut a, mut reference) = (StdRng::seed_from_u64(5), StdRng::seed_from_u64(5));
            gaussian.choose(&b, &mut a);
            softmax.choose(&b, &mut a);
            for _ in 0..3 {
                reference.random::<f64>();
            }
            assert_eq!(a.random::<u64>(), reference.random::<u64>(), "greedy {greedy}");
        }
    }
}
