//! The best-of-sweep bias (Patterson et al. 2024): the configuration with the best mean over a
//! sweep's seeds is chosen on the same noise it is then scored with, so its score is biased
//! upward. Resampling seeds within each configuration and choosing again shows how often each
//! configuration would have won; fresh seeds (`pgrad sweep --confirm K`) give the honest score.

use crate::config::run_name;
use crate::stats::{group_by, mean};
use crate::table::collect_runs;
use anyhow::Result;
use rand::rngs::StdRng;
use rand::RngExt;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// Resampled sweeps.
pub const RESAMPLES: usize = 1000;
/// A configuration that wins at least this share of the resampled sweeps is listed.
pub const LISTED: f64 = 0.05;
use crate::sweep::CONFIRM_FOLDER;

/// One configuration of a sweep.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Candidate {
    /// Its run folders' name without the seed (`M15__at0.01__aw0.001`).
    pub name: String,
    /// The mean over its seeds of each run's mean return.
    pub mean: f64,
    pub seeds: usize,
    /// The share of resampled sweeps it wins.
    pub wins: f64,
}

/// A sweep's selection.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Selection {
    pub sweep: PathBuf,
    /// Every configuration, best mean first (the first is the one the sweep selects).
    pub candidates: Vec<Candidate>,
    /// The selected configuration's mean on fresh seeds, and how many, where the sweep has them.
    pub confirmed: Option<(f64, usize)>,
}

/// The configuration whose scores have the best mean, and that mean (first on ties).
fn best(means: impl Iterator<Item = f64>) -> usize {
    means
        .enumerate()
        .fold(
            (0, f64::NEG_INFINITY),
            |(bi, bm), (i, m)| if m > bm { (i, m) } else { (bi, bm) },
        )
        .0
}

/// How often each configuration of `scores` (per configuration, its seeds' scores) wins when
/// each configuration's seeds are resampled with replacement, `resamples` times.
pub fn win_shares(scores: &[Vec<f64>], resamples: usize, rng: &mut StdRng) -> Vec<f64> {
    let mut wins = vec![0usize; scores.len()];
    for _ in 0..resamples {
        let means = scores
            .iter()
            .map(|s| (0..s.len()).map(|_| s[rng.random_range(0..s.len())]).sum::<f64>() / s.len() as f64);
        wins[best(means)] += 1;
    }
    wins.iter().map(|&w| w as f64 / resamples as f64).collect()
}

fn without_seed(name: &str) -> String {
    name.rsplit_once("__s").map_or(name, |(head, _)| head).to_string()
}

/// The selection of the sweep in `dir`, scoring each run by its mean return (as its table).
pub fn select(dir: &Path, resamples: usize, rng: &mut StdRng) -> Result<Selection> {
    let (runs, _) = collect_runs(&[dir.to_path_buf()])?;
    let groups = group_by(runs, |r| r.config.without_seed());
    if groups.len() < 2 {
        crate::bail_usage!(
            "{} holds one configuration: there is no selection to resample",
            dir.display()
        );
    }
    let scores: Vec<Vec<f64>> = groups
        .iter()
        .map(|(_, g)| g.iter().map(|r| r.summary.mean_return).collect())
        .collect();
    let shares = win_shares(&scores, resamples, rng);
    let mut candidates: Vec<Candidate> = groups
        .iter()
        .zip(&scores)
        .zip(shares)
        .map(|(((_, g), s), wins)| Candidate {
            name: without_seed(&run_name(&g[0].config)),
            mean: mean(s),
            seeds: s.len(),
            wins,
        })
        .collect();
    let selected = best(candidates.iter().map(|c| c.mean));
    let chosen = groups[selected].0.clone();
    candidates.sort_by(|a, b| b.mean.total_cmp(&a.mean));
    let confirm = dir.join(CONFIRM_FOLDER);
    let confirmed = if confirm.is_dir() {
        let (fresh, _) = collect_runs(&[confirm])?;
        let mine: Vec<f64> = fresh
            .iter()
            .filter(|r| r.config.without_seed() == chosen)
            .map(|r| r.summary.mean_return)
            .collect();
        (!mine.is_empty()).then(|| (mean(&mine), mine.len()))
    } else {
        None
    };
    Ok(Selection {
        sweep: dir.to_path_buf(),
        candidates,
        confirmed,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::{stream, Stream};

    /// A clear winner wins nearly every resampled sweep; two equal configurations split them;
    /// one far behind never wins.
    #[test]
    fn resampled_selection_finds_the_known_winner() {
        let mut rng = stream(0, Stream::Bootstrap, 9);
        let clear = vec![
            vec![10.0, 11.0, 9.0, 10.5],
            vec![1.0, 2.0, 1.5, 0.5],
            vec![3.0, 2.0, 4.0, 3.0],
        ];
        let shares = win_shares(&clear, RESAMPLES, &mut rng);
        assert_eq!(shares, vec![1.0, 0.0, 0.0]);
        let tied = vec![
            vec![1.0, 3.0, 2.0, 2.0, 1.0, 3.0],
            vec![3.0, 1.0, 2.0, 1.0, 2.0, 3.0],
            vec![0.0; 6],
        ];
        let shares = win_shares(&tied, RESAMPLES, &mut rng);
        assert!(shares[0] > 0.3 && shares[1] > 0.3 && shares[2] == 0.0, "{shares:?}");
        assert!((shares.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        assert_eq!(without_seed("M15__at0.01__aw0.001__s3"), "M15__at0.01__aw0.001");
    }
}
