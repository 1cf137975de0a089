//! Non-parametric tolerance intervals (as Patterson et al.'s library computes them): from the
//! order statistics of n run scores, an interval that holds a fraction β of the runs of this
//! method and task with confidence 1 − α. It says where a next seed will land, which an interval
//! of the mean does not.

use statrs::distribution::{Binomial, DiscreteCDF};

/// The 0-based order statistics (i, j) whose values bound the interval for n runs: y =
/// binom.ppf(1 − α, n, β), ν = n − y, then (⌊ν/2⌋, n − ⌊ν/2⌋ − 1); for small n it is (0, n − 1),
/// the sample's range.
pub fn order_statistics(n: usize, alpha: f64, beta: f64) -> (usize, usize) {
    let binomial = Binomial::new(beta, n as u64).expect("β in [0, 1]");
    let y = binomial.inverse_cdf(1.0 - alpha) as usize;
    let half = (n - y.min(n)) / 2;
    (half, n - half - 1)
}

/// The interval [s_(i), s_(j)] of `scores` (α = 0.05, β = 0.9 in the report).
pub fn tolerance_interval(scores: &[f64], alpha: f64, beta: f64) -> (f64, f64) {
    let mut sorted = scores.to_vec();
    sorted.sort_by(f64::total_cmp);
    let (i, j) = order_statistics(sorted.len(), alpha, beta);
    (sorted[i], sorted[j])
}

#[cfg(test)]
mod tests {
    use super::*;

    /// scipy: binom.ppf(0.95, n, 0.9) = 10 (n = 10), 29 (n = 30), 48 (n = 50), 95 (n = 100),
    /// 187 (n = 200).
    #[test]
    fn order_statistics_for_10_50_100_runs() {
        assert_eq!(order_statistics(10, 0.05, 0.9), (0, 9));
        assert_eq!(order_statistics(30, 0.05, 0.9), (0, 29));
        assert_eq!(order_statistics(50, 0.05, 0.9), (1, 48));
        assert_eq!(order_statistics(100, 0.05, 0.9), (2, 97));
        assert_eq!(order_statistics(200, 0.05, 0.9), (6, 193));
        let scores: Vec<f64> = (0..50).rev().map(f64::from).collect();
        assert_eq!(tolerance_interval(&scores, 0.05, 0.9), (1.0, 48.0));
    }
}
