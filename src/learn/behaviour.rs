//! How an action is drawn from π(·|s): sampling, optionally greedy once π is confident.

use serde::{Deserialize, Serialize};

#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Behaviour {
    /// The study's exploration experiment: act greedily when max_a π(a|s) ≥ p, else sample.
    pub confidence_threshold: Option<f64>,
    /// Always act greedily (evaluation).
    pub greedy: bool,
}

/// The first action of largest probability.
pub fn argmax(probs: &[f32]) -> usize {
    let mut best = 0;
    for (a, &p) in probs.iter().enumerate() {
        if p > probs[best] {
            best = a;
        }
    }
    best
}

/// The action was not among the most probable ones (ties all count as greedy).
pub fn is_non_greedy(probs: &[f32], action: usize) -> bool {
    probs.iter().any(|&p| p > probs[action])
}

/// Inverse-CDF sampling with one uniform u ∈ [0, 1).
pub fn sample(probs: &[f32], u: f64) -> usize {
    let mut cumulative = 0.0f64;
    for (a, &p) in probs.iter().enumerate() {
        cumulative += p as f64;
        if u < cumulative {
            return a;
        }
    }
    // u fell past the rounded total: the last action with any mass.
    probs.iter().rposition(|&p| p > 0.0).unwrap_or(probs.len() - 1)
}

impl Behaviour {
    /// The action for probabilities `probs` and one uniform `u`. Every step consumes exactly one
    /// uniform, greedy or not, so the random stream stays aligned across behaviours.
    pub fn choose(&self, probs: &[f32], u: f64) -> usize {
        let greedy = self.greedy
            || self
                .confidence_threshold
                .is_some_and(|p| probs.iter().fold(0.0f32, |m, &q| m.max(q)) as f64 >= p);
        if greedy {
            argmax(probs)
        } else {
            sample(probs, u)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sampling_inverts_the_cdf() {
        let p = [0.2, 0.5, 0.3];
        assert_eq!(sample(&p, 0.0), 0);
        assert_eq!(sample(&p, 0.19), 0);
        assert_eq!(sample(&p, 0.2001), 1);
        assert_eq!(sample(&p, 0.69), 1);
        assert_eq!(sample(&p, 0.71), 2);
        assert_eq!(sample(&p, 0.9999999), 2);
        assert_eq!(sample(&[0.5, 0.5, 0.0], 0.99999999999), 1);
    }

    #[test]
    fn threshold_rule_acts_greedily_only_when_confident() {
        let b = Behaviour {
            confidence_threshold: Some(0.8),
            greedy: false,
        };
        // max π = 0.85 ≥ 0.8: greedy even when u would sample action 1.
        assert_eq!(b.choose(&[0.85, 0.15], 0.95), 0);
        // max π = 0.7 < 0.8: sample.
        assert_eq!(b.choose(&[0.7, 0.3], 0.95), 1);
        assert_eq!(b.choose(&[0.7, 0.3], 0.1), 0);
        // exactly at the threshold counts as confident
        assert_eq!(b.choose(&[0.2, 0.8], 0.0), 1);
    }

    #[test]
    fn non_greedy_counts_actions_below_the_max() {
        assert!(is_non_greedy(&[0.6, 0.4], 1));
        assert!(!is_non_greedy(&[0.6, 0.4], 0));
        assert!(!is_non_greedy(&[0.5, 0.5], 1));
        assert_eq!(argmax(&[0.1, 0.45, 0.45]), 1);
    }
}
