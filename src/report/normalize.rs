//! Per-task normalisation, (s − low)/(high − low): low is a uniform-random policy's mean return,
//! measured here by pgrad itself; high is the task's documented "solved" return (Gymnasium's
//! reward thresholds; CartPole's is 97.5 % of its cap, Pendulum's pgrad's), or, for the short
//! corridor, the best possible: v*(s₀) = −(6 + 4√2) ≈ −11.66 at π(right) = 2 − √2 (S&B Example
//! 13.1). A normalised score of 1 is a solved task, 0 is chance.

use crate::env::{Action, ActionSpace, EnvKind};
use crate::rng::{self, Stream};
use crate::stats::mean;
use anyhow::{Context, Result};
use rand::RngExt;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The random policy behind each `low` runs at least this many episodes and this many steps
/// (the short corridor's range is 0.34 wide: a million steps put its `low` within about 0.04).
pub const RANDOM_EPISODES: usize = 1000;
pub const RANDOM_STEPS: u64 = 1_000_000;

/// A task's two anchors.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Anchors {
    pub low: f64,
    pub high: f64,
}

impl Anchors {
    pub fn normalize(&self, score: f64) -> f64 {
        (score - self.low) / (self.high - self.low)
    }
}

/// The mean return of the uniform-random policy (each discrete action equally likely; a real
/// action uniform on its interval) on `env` capped at `max_steps`, over at least
/// [`RANDOM_EPISODES`] episodes and [`RANDOM_STEPS`] steps, episode `i` on evaluation stream `i`
/// of seed 0.
pub fn random_return(env: EnvKind, max_steps: usize) -> f64 {
    let mut e = env.make(max_steps);
    let (mut returns, mut steps) = (Vec::new(), 0u64);
    while returns.len() < RANDOM_EPISODES || steps < RANDOM_STEPS {
        let mut rng = rng::stream(0, Stream::Evaluation, returns.len() as u64);
        e.reset(&mut rng);
        let mut ret = 0.0;
        loop {
            let action = match env.action_space() {
                ActionSpace::Discrete(n) => Action::Discrete(rng.random_range(0..n)),
                ActionSpace::Interval { low, high } => Action::Continuous(rng.random_range(low..=high)),
            };
            let step = e.step(action);
            ret += step.reward;
            steps += 1;
            if step.terminated || step.truncated {
                break;
            }
        }
        returns.push(ret);
    }
    mean(&returns)
}

/// pgrad's table: the random policy's return and the solved threshold of `env` at its cap.
pub fn table_anchors(env: EnvKind, max_steps: usize) -> Anchors {
    let high = match env {
        // A uniform policy is nearly optimal there (−12 against −11.66): its "solved" mark of
        // −13 lies below chance, so the optimum is the anchor.
        EnvKind::ShortCorridor => -(6.0 + 4.0 * std::f64::consts::SQRT_2),
        _ => env.solved_threshold(max_steps),
    };
    Anchors {
        low: random_return(env, max_steps),
        high,
    }
}

/// pgrad's table at every environment's default cap, as markdown (`pgrad report
/// --normalization-table`; the README's table).
pub fn markdown_table() -> String {
    use crate::choices::Choices;
    let rows: Vec<(EnvKind, usize, Anchors)> = EnvKind::ALL
        .iter()
        .map(|&env| {
            (
                env,
                env.default_max_steps(),
                table_anchors(env, env.default_max_steps()),
            )
        })
        .collect();
    crate::markdown::table(
        &[
            crate::markdown::column("task", |r: &(EnvKind, usize, Anchors)| r.0.name().to_string()),
            crate::markdown::column("cap", |r: &(EnvKind, usize, Anchors)| r.1.to_string()),
            crate::markdown::column("low: random policy", |r: &(EnvKind, usize, Anchors)| {
                format!("{:.2}", r.2.low)
            }),
            crate::markdown::column("high: solved (short corridor: v*)", |r: &(EnvKind, usize, Anchors)| {
                format!("{:.2}", r.2.high)
            }),
        ],
        &rows,
    )
}

/// One row of a `--normalize FILE`.
#[derive(Deserialize)]
struct FileRow {
    task: String,
    low: f64,
    high: f64,
}

/// The anchors a CSV file `task,low,high` gives, by task name.
pub fn read_anchors(path: &Path) -> Result<Vec<(String, Anchors)>> {
    let usage = || {
        crate::error::Usage(format!(
            "{} is not a normalisation table (task,low,high)",
            path.display()
        ))
    };
    let mut reader = csv::Reader::from_path(path).with_context(usage)?;
    let rows: Vec<FileRow> = reader.deserialize().collect::<Result<_, _>>().with_context(usage)?;
    for r in &rows {
        if !(r.low.is_finite() && r.high.is_finite() && r.high != r.low) {
            crate::bail_usage!(
                "{}: task {} needs finite low and high that differ, got {} and {}",
                path.display(),
                r.task,
                r.low,
                r.high
            );
        }
    }
    Ok(rows
        .into_iter()
        .map(|r| {
            (
                r.task,
                Anchors {
                    low: r.low,
                    high: r.high,
                },
            )
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A random CartPole episode lasts about 22 steps (Gymnasium's figure); a random policy
    /// almost never solves Acrobot within its cap; the measurement is reproducible.
    #[test]
    fn the_random_policy_scores_as_chance() {
        let cartpole = random_return(EnvKind::Cartpole, 200);
        assert!((20.0..25.0).contains(&cartpole), "{cartpole}");
        assert_eq!(cartpole, random_return(EnvKind::Cartpole, 200));
        let acrobot = random_return(EnvKind::Acrobot, 500);
        assert!((-500.0..-450.0).contains(&acrobot), "{acrobot}");
        // The short corridor's uniform policy: v(s₀) = −12 exactly (sampled, within 0.05).
        let corridor = table_anchors(EnvKind::ShortCorridor, 1000);
        assert!(
            (corridor.low + 12.0).abs() < 0.05 && corridor.low < corridor.high,
            "{corridor:?}"
        );
        let a = Anchors { low: 20.0, high: 195.0 };
        assert_eq!((a.normalize(20.0), a.normalize(195.0)), (0.0, 1.0));
    }
}
