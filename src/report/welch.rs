//! Welch's t-test of two methods on one task, and the seeds a difference needs (Colas et al.
//! 2018, "How Many Random Seeds?"), from the runs' own spread.

use crate::stats::{mean, sample_std};
use statrs::distribution::{ContinuousCDF, StudentsT};

/// Welch's two-sided test of equal means.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Welch {
    pub mean_x: f64,
    pub mean_y: f64,
    pub t: f64,
    /// The Welch–Satterthwaite degrees of freedom.
    pub dof: f64,
    /// Two-sided.
    pub p: f64,
}

fn students_t(dof: f64) -> Option<StudentsT> {
    StudentsT::new(0.0, 1.0, dof).ok()
}

/// The test; `None` with fewer than two runs on a side or no spread at all.
pub fn welch(x: &[f64], y: &[f64]) -> Option<Welch> {
    if x.len() < 2 || y.len() < 2 {
        return None;
    }
    let (vx, vy) = (
        sample_std(x).powi(2) / x.len() as f64,
        sample_std(y).powi(2) / y.len() as f64,
    );
    let se = (vx + vy).sqrt();
    if se == 0.0 {
        return None;
    }
    let t = (mean(x) - mean(y)) / se;
    let dof = (vx + vy).powi(2) / (vx * vx / (x.len() - 1) as f64 + vy * vy / (y.len() - 1) as f64);
    let p = 2.0 * (1.0 - students_t(dof)?.cdf(t.abs()));
    Some(Welch {
        mean_x: mean(x),
        mean_y: mean(y),
        t,
        dof,
        p,
    })
}

/// The smallest number of seeds per method, up to `max_n`, at which Welch's one-sided test at
/// level α detects a true difference ε with power 1 − β_max, for pilot standard deviations s_x
/// and s_y: ν = (s_x² + s_y²)²(n − 1)/(s_x⁴ + s_y⁴), t_ε = ε/√((s_x² + s_y²)/n), and the type-II
/// error T_ν.cdf(t_{1−α,ν} − t_ε) ≤ β_max.
pub fn seeds_needed(s_x: f64, s_y: f64, epsilon: f64, alpha: f64, beta_max: f64, max_n: usize) -> Option<usize> {
    let (vx, vy) = (s_x * s_x, s_y * s_y);
    if epsilon <= 0.0 || vx + vy == 0.0 {
        return None;
    }
    (2..=max_n).find(|&n| {
        let nu = (vx + vy).powi(2) * (n - 1) as f64 / (vx * vx + vy * vy);
        let t_eps = epsilon / ((vx + vy) / n as f64).sqrt();
        students_t(nu).is_some_and(|t| t.cdf(t.inverse_cdf(1.0 - alpha) - t_eps) <= beta_max)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Against the formulas by hand (sample variances 0.875 and 0.75767, n = 5 and 6) and
    /// scipy's `ttest_ind(x, y, equal_var=False)`: t 3.8562832047057722, dof 8.36923965605697,
    /// p 0.004437328137069842.
    #[test]
    fn welchs_t_and_degrees_of_freedom_by_hand() {
        let x = [10.2, 11.5, 9.8, 12.1, 10.9];
        let y = [8.1, 9.0, 9.9, 7.5, 8.8, 9.4];
        let w = welch(&x, &y).expect("a test");
        let (vx, vy): (f64, f64) = (3.5 / 4.0 / 5.0, (3.788333333333333 / 5.0) / 6.0);
        let t = (10.9 - 8.783333333333333) / (vx + vy).sqrt();
        let dof = (vx + vy) * (vx + vy) / (vx * vx / 4.0 + vy * vy / 5.0);
        assert!((w.t - t).abs() < 1e-9, "{} vs {t}", w.t);
        assert!((w.dof - dof).abs() < 1e-9, "{} vs {dof}", w.dof);
        assert!((w.t - 3.8562832047057722).abs() < 1e-12);
        assert!((w.dof - 8.36923965605697).abs() < 1e-9);
        assert!((w.p - 0.004437328137069842).abs() < 1e-9, "{}", w.p);
        assert!(welch(&[1.0], &y).is_none() && welch(&[2.0, 2.0], &[2.0, 2.0]).is_none());
    }

    /// Power grows with n: a difference of one pilot standard deviation needs about 13 seeds
    /// per method (one-sided α 0.05, power 0.8; the normal approximation gives 2·(1.645 +
    /// 0.842)² ≈ 12.4), half of one about 4 times as many.
    #[test]
    fn seeds_needed_for_a_difference() {
        let one = seeds_needed(1.0, 1.0, 1.0, 0.05, 0.2, 10_000).expect("found");
        assert!((13..=14).contains(&one), "{one}");
        let half = seeds_needed(1.0, 1.0, 0.5, 0.05, 0.2, 10_000).expect("found");
        assert!((4 * one - 8..=4 * one + 2).contains(&half), "{half} vs {one}");
        assert_eq!(seeds_needed(1.0, 1.0, 1e-6, 0.05, 0.2, 100), None);
    }
}
