//! What a sweep still has to do: skip finished runs, resume interrupted ones, and batch the
//! fresh runs whose parameters share one shape.

use crate::config::{run_name, RunConfig};
use crate::run::record::RunStatus;
use crate::run::CONFIG_FILE;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Largest batch `--vectorise` accepts.
pub const MAX_VECTORISE: usize = 1024;

/// How a sweep batches its fresh runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Vectorise {
    /// Up to K runs of one parameter shape per batch, in grid order (1: every run alone).
    Fixed(usize),
    /// As few batches as keep every job busy: the runs of one shape dealt round-robin into
    /// `jobs` batches (so each batch holds a like mix of the grid's settings).
    Auto,
}

/// `--vectorise K` (1 to 1024) or `--vectorise auto`.
pub fn parse_vectorise(s: &str) -> Result<Vectorise, String> {
    if s.trim() == "auto" {
        return Ok(Vectorise::Auto);
    }
    match s.trim().parse::<usize>() {
        Ok(k) if (1..=MAX_VECTORISE).contains(&k) => Ok(Vectorise::Fixed(k)),
        _ => Err(format!(
            "--vectorise must be between 1 and {MAX_VECTORISE}, or auto, got {s}"
        )),
    }
}

fn same_config(dir: &Path, cfg: &RunConfig) -> bool {
    std::fs::read_to_string(dir.join(CONFIG_FILE))
        .ok()
        .and_then(|t| RunConfig::from_json(&t).ok())
        .is_some_and(|c| &c == cfg)
}

/// A finished run (complete or diverged) with the same config is not run again.
fn is_finished(dir: &Path, cfg: &RunConfig) -> bool {
    same_config(dir, cfg) && matches!(crate::run::status(dir), Some(RunStatus::Complete | RunStatus::Diverged))
}

/// An interrupted run with the same config is resumed, not restarted: one stopped cleanly
/// (`interrupted`), or one killed outright (still `running`: its last periodic checkpoint).
fn is_interrupted(dir: &Path, cfg: &RunConfig) -> bool {
    same_config(dir, cfg)
        && matches!(
            crate::run::status(dir),
            Some(RunStatus::Interrupted | RunStatus::Running)
        )
}

/// What one worker does next.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub enum Work {
    /// A fresh run alone.
    Solo(RunConfig),
    /// An interrupted run, continued where it stopped (always alone).
    Resume(RunConfig),
    /// Fresh runs whose parameters share one shape (see [`RunConfig::batch_key`]) as one batch.
    Batch(Vec<RunConfig>),
}

/// The work for the unfinished runs of `runs`, for `jobs` workers: interrupted runs resume alone,
/// fresh runs are batched by parameter shape as `vectorise` says. Also the number of finished
/// runs skipped.
pub(super) fn plan(runs: Vec<RunConfig>, out: &Path, vectorise: Vectorise, jobs: usize) -> (Vec<Work>, usize) {
    let mut work = Vec::new();
    let mut skipped = 0;
    // Fresh runs by batch key, keys in the order of their first run.
    let mut fresh: Vec<(RunConfig, Vec<RunConfig>)> = Vec::new();
    for cfg in runs {
        let dir = out.join("runs").join(run_name(&cfg));
        if is_finished(&dir, &cfg) {
            skipped += 1;
        } else if is_interrupted(&dir, &cfg) {
            work.push(Work::Resume(cfg));
        } else if vectorise == Vectorise::Fixed(1) {
            work.push(Work::Solo(cfg));
        } else {
            let key = cfg.batch_key();
            match fresh.iter_mut().find(|(k, _)| *k == key) {
                Some((_, group)) => group.push(cfg),
                None => fresh.push((key, vec![cfg])),
            }
        }
    }
    for (_, group) in fresh {
        match vectorise {
            Vectorise::Fixed(k) => work.extend(group.chunks(k).map(|c| Work::Batch(c.to_vec()))),
            Vectorise::Auto => {
                let batches = jobs.max(1).max(group.len().div_ceil(MAX_VECTORISE)).min(group.len());
                let mut dealt = vec![Vec::new(); batches];
                for (i, cfg) in group.into_iter().enumerate() {
                    dealt[i % batches].push(cfg);
                }
                work.extend(dealt.into_iter().map(Work::Batch));
            }
        }
    }
    (work, skipped)
}
