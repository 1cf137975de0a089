//! What a sweep still has to do: skip finished runs, resume interrupted ones, and batch the
//! fresh runs whose parameters share one shape.

use super::grid::run_name;
use crate::config::RunConfig;
use crate::run::record::RunStatus;
use crate::run::CONFIG_FILE;
use anyhow::{bail, Result};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Largest batch `--vectorise` accepts.
pub const MAX_VECTORISE: usize = 1024;

/// Why batches of `k` runs cannot be, if they cannot.
pub fn check_vectorise(k: usize) -> Result<()> {
    if k == 0 || k > MAX_VECTORISE {
        bail!("--vectorise must be between 1 and {MAX_VECTORISE}, got {k}");
    }
    Ok(())
}

fn same_config(dir: &Path, cfg: &RunConfig) -> bool {
    std::fs::read_to_string(dir.join(CONFIG_FILE))
        .ok()
        .and_then(|t| serde_json::from_str::<RunConfig>(&t).ok())
        .is_some_and(|c| &c == cfg)
}

/// A finished run (complete or diverged) with the same config is not run again.
fn is_finished(dir: &Path, cfg: &RunConfig) -> bool {
    same_config(dir, cfg) && matches!(crate::run::status(dir), Some(RunStatus::Complete | RunStatus::Diverged))
}

/// An interrupted run with the same config is resumed, not restarted.
fn is_interrupted(dir: &Path, cfg: &RunConfig) -> bool {
    same_config(dir, cfg) && crate::run::status(dir) == Some(RunStatus::Interrupted)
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

/// The work for the unfinished runs of `runs`; fresh runs of one batch key are batched
/// `vectorise` at a time, in grid order. Also the number of finished runs skipped.
pub(super) fn plan(runs: Vec<RunConfig>, out: &Path, vectorise: usize) -> (Vec<Work>, usize) {
    let mut work = Vec::new();
    let mut skipped = 0;
    // Batches keep the grid's order: a configuration's batch goes where its first seed was.
    let mut open: Vec<(String, usize)> = Vec::new();
    for cfg in runs {
        let dir = out.join("runs").join(run_name(&cfg));
        if is_finished(&dir, &cfg) {
            skipped += 1;
        } else if is_interrupted(&dir, &cfg) {
            work.push(Work::Resume(cfg));
        } else if vectorise <= 1 {
            work.push(Work::Solo(cfg));
        } else {
            let key = cfg.batch_key();
            match open.iter().position(|(k, _)| *k == key) {
                Some(p) => {
                    let i = open[p].1;
                    let Work::Batch(batch) = &mut work[i] else {
                        unreachable!("open batches index batches")
                    };
                    batch.push(cfg);
                    if batch.len() == vectorise {
                        open.remove(p);
                    }
                }
                None => {
                    open.push((key, work.len()));
                    work.push(Work::Batch(vec![cfg]));
                }
            }
        }
    }
    (work, skipped)
}
