//! The four aggregates of Agarwal et al. (2021) over a method's scores, as rliable computes
//! them. A method's scores are one list of run scores per task (`scores[task][run]`), normalised.

use crate::stats::{mean, median};

/// An aggregate of a score matrix.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Metric {
    /// The interquartile mean: all runs of all tasks pooled, ⌊N/4⌋ cut from each end
    /// (`scipy.stats.trim_mean(scores, 0.25, axis=None)`).
    Iqm,
    /// The median over tasks of the per-task mean.
    Median,
    /// The mean over tasks of the per-task mean.
    Mean,
    /// γ − mean(min(score, γ)), pooled, γ = 1: how far the runs fall short of the target.
    OptimalityGap,
}

impl Metric {
    pub const ALL: [Metric; 4] = [Metric::Iqm, Metric::Median, Metric::Mean, Metric::OptimalityGap];

    /// Its name in `aggregates.csv`.
    pub fn name(self) -> &'static str {
        match self {
            Metric::Iqm => "iqm",
            Metric::Median => "median",
            Metric::Mean => "mean",
            Metric::OptimalityGap => "optimality_gap",
        }
    }

    /// Its name in a heading.
    pub fn title(self) -> &'static str {
        match self {
            Metric::Iqm => "IQM",
            Metric::Median => "Median",
            Metric::Mean => "Mean",
            Metric::OptimalityGap => "Optimality gap",
        }
    }

    /// The aggregate of `scores`; `pooled` is scratch space for the pooled runs.
    pub fn of(self, scores: &[Vec<f64>], pooled: &mut Vec<f64>) -> f64 {
        match self {
            Metric::Iqm => {
                pool(scores, pooled);
                interquartile_mean(pooled)
            }
            Metric::Median => median(task_means(scores)).unwrap_or(f64::NAN),
            Metric::Mean => mean(&task_means(scores)),
            Metric::OptimalityGap => {
                pool(scores, pooled);
                optimality_gap(pooled, 1.0)
            }
        }
    }
}

fn pool(scores: &[Vec<f64>], pooled: &mut Vec<f64>) {
    pooled.clear();
    pooled.extend(scores.iter().flatten());
}

/// The mean of each task's runs.
pub fn task_means(scores: &[Vec<f64>]) -> Vec<f64> {
    scores.iter().map(|runs| mean(runs)).collect()
}

/// The mean of the values left after cutting ⌊N/4⌋ from each end of the sorted values (none
/// cut for N < 4); sorts `values` in place.
pub fn interquartile_mean(values: &mut [f64]) -> f64 {
    values.sort_by(f64::total_cmp);
    let cut = values.len() / 4;
    mean(&values[cut..values.len() - cut])
}

/// γ − mean(min(x, γ)).
pub fn optimality_gap(values: &[f64], gamma: f64) -> f64 {
    gamma - values.iter().map(|&x| x.min(gamma)).sum::<f64>() / values.len() as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    /// rliable's runs × tasks matrices, here task-major.
    fn by_task(runs_by_tasks: &[&[f64]]) -> Vec<Vec<f64>> {
        (0..runs_by_tasks[0].len())
            .map(|t| runs_by_tasks.iter().map(|run| run[t]).collect())
            .collect()
    }

    fn all(scores: &[Vec<f64>]) -> [f64; 4] {
        let mut scratch = Vec::new();
        Metric::ALL.map(|m| m.of(scores, &mut scratch))
    }

    #[test]
    fn rliables_own_cases() {
        let x = by_task(&[&[1.0, 2.0], &[2.0, 2.0], &[1.0, 1.0], &[2.0, 1.0]]);
        let [iqm, median, mean, _] = all(&x);
        assert_eq!((iqm, median, mean), (1.5, 1.5, 1.5));
        let y = by_task(&[&[1.0, 1.0], &[2.0, 2.0], &[3.0, 3.0]]);
        let [iqm, median, mean, _] = all(&y);
        assert_eq!((iqm, median, mean), (2.0, 2.0, 2.0));
    }

    /// With N ≥ 4 the quarter at each end is cut: 12 values, 3 off each end; ties are kept
    /// as values (the sorted order is cut by position, not by value).
    #[test]
    fn iqm_cuts_a_quarter_from_each_end() {
        let scores = vec![
            vec![10.0, 0.0, 1.0, 2.0, 3.0, -9.0],
            vec![4.0, 5.0, 6.0, 7.0, 100.0, 8.0],
        ];
        // Sorted: −9 0 1 | 2 3 4 5 6 7 | 8 10 100.
        assert_eq!(all(&scores)[0], (2.0 + 3.0 + 4.0 + 5.0 + 6.0 + 7.0) / 6.0);
        let mut tied = vec![1.0, 1.0, 1.0, 1.0, 5.0, 5.0, 9.0];
        // 7 values, ⌊7/4⌋ = 1 off each end: 1 1 1 5 5.
        assert_eq!(interquartile_mean(&mut tied), 13.0 / 5.0);
        let mut three = vec![3.0, 1.0, 2.0];
        assert_eq!(interquartile_mean(&mut three), 2.0, "nothing cut below 4 values");
    }

    #[test]
    fn median_and_mean_are_over_the_task_means() {
        // Task means 1, 2, 6: unequal run counts weigh each task once.
        let scores = vec![vec![1.0], vec![1.0, 3.0], vec![6.0, 6.0, 6.0]];
        let [_, median, mean, gap] = all(&scores);
        assert_eq!((median, mean), (2.0, 3.0));
        // Pooled: min(x, 1) = 1 for all six runs.
        assert_eq!(gap, 0.0);
        let short = vec![vec![0.25, 0.5, 1.5]];
        assert_eq!(all(&short)[3], 1.0 - (0.25 + 0.5 + 1.0) / 3.0);
    }
}
