//! Performance profiles (Agarwal et al. 2021, after Dolan & Moré): at each threshold τ, the
//! fraction of runs whose score exceeds τ, over all tasks pooled; the average-score profile takes
//! each task's mean run instead.

use super::aggregate::task_means;

/// Which scores a profile counts.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ProfileKind {
    /// Every run of every task.
    Runs,
    /// Each task's mean over its runs.
    Average,
}

impl ProfileKind {
    pub const ALL: [ProfileKind; 2] = [ProfileKind::Runs, ProfileKind::Average];

    /// Its name in `performance_profile.csv`.
    pub fn name(self) -> &'static str {
        match self {
            ProfileKind::Runs => "runs",
            ProfileKind::Average => "average",
        }
    }
}

/// The profile of `scores` at each τ (strictly above τ), appended to `out`.
pub fn profile(kind: ProfileKind, scores: &[Vec<f64>], tau: &[f64], out: &mut Vec<f64>) {
    let counted: Vec<f64> = match kind {
        ProfileKind::Runs => scores.iter().flatten().copied().collect(),
        ProfileKind::Average => task_means(scores),
    };
    let n = counted.len() as f64;
    out.extend(
        tau.iter()
            .map(|&t| counted.iter().filter(|&&s| s > t).count() as f64 / n),
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fractions_strictly_above_each_threshold() {
        let scores = vec![vec![0.0, 0.5, 1.0], vec![0.5, 0.5, 0.5]];
        let mut runs = Vec::new();
        profile(ProfileKind::Runs, &scores, &[-1.0, 0.0, 0.5, 0.99], &mut runs);
        assert_eq!(runs, vec![1.0, 5.0 / 6.0, 1.0 / 6.0, 1.0 / 6.0]);
        let mut average = Vec::new();
        // Task means 0.5 and 0.5.
        profile(ProfileKind::Average, &scores, &[0.4, 0.5], &mut average);
        assert_eq!(average, vec![1.0, 0.0]);
    }
}
