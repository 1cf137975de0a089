//! The probability of improvement P(X > Y) (Agarwal et al. 2021): the chance that a run of X
//! on a task scores above a run of Y on it, averaged over tasks.

/// P(X > Y) on one task: the Mann–Whitney U of X over Y divided by n_x·n_y (a tie counts ½);
/// ½ when both hold the same runs, as rliable has it.
pub fn on_task(x: &[f64], y: &[f64]) -> f64 {
    if x == y {
        return 0.5;
    }
    let u: f64 = x
        .iter()
        .map(|a| {
            y.iter()
                .map(|b| {
                    if a > b {
                        1.0
                    } else if a == b {
                        0.5
                    } else {
                        0.0
                    }
                })
                .sum::<f64>()
        })
        .sum();
    u / (x.len() * y.len()) as f64
}

/// P(X > Y): the mean over tasks of [`on_task`] (`x[task]` and `y[task]` are the same task's).
pub fn probability_of_improvement(x: &[Vec<f64>], y: &[Vec<f64>]) -> f64 {
    let per_task: Vec<f64> = x.iter().zip(y).map(|(a, b)| on_task(a, b)).collect();
    crate::stats::mean(&per_task)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rliables_own_case_and_ties() {
        // rliable's x = [[1,2],[2,2],[1,1],[2,1]] and y = [[1,1],[2,2],[3,3]] (runs × tasks).
        let x = vec![vec![1.0, 2.0, 1.0, 2.0], vec![2.0, 2.0, 1.0, 1.0]];
        let y = vec![vec![1.0, 2.0, 3.0], vec![1.0, 2.0, 3.0]];
        assert!((probability_of_improvement(&x, &y) - 1.0 / 3.0).abs() < 1e-15);
        assert!((probability_of_improvement(&y, &x) - 2.0 / 3.0).abs() < 1e-15);
        // All tied: ½; all above: 1.
        assert_eq!(on_task(&[1.0, 1.0], &[1.0]), 0.5);
        assert_eq!(on_task(&[3.0, 4.0], &[1.0, 2.0]), 1.0);
        assert_eq!(on_task(&[2.0], &[1.0, 2.0, 3.0]), 0.5);
        assert_eq!(on_task(&[0.5, 0.25], &[0.5, 0.25]), 0.5, "the same runs");
    }
}
