//! What a run leaves on disk: its folder, records and checkpoints.
//!
//! A run folder holds `config.json` (written first), `episodes.csv` (a row per episode, written
//! in whole rows, all of them by each checkpoint), `summary.json` (its `status` says running,
//! complete, diverged or interrupted) and the checkpoints `checkpoint.pgrad` (last) and
//! `best.pgrad` (best 100-episode mean); a rollout algorithm's run also `updates.csv` (a row per
//! update); and, unless turned off, a TensorBoard log in `tb/`.

pub mod board;
pub mod checkpoint;
pub mod fsio;
pub mod record;
mod recorder;
pub mod tensorboard;

pub use recorder::{Cadence, Counts, Kept, Outputs, Recorded, Recorder};

pub const CONFIG_FILE: &str = "config.json";
pub const EPISODES_FILE: &str = "episodes.csv";
pub const SUMMARY_FILE: &str = "summary.json";
pub const CHECKPOINT_FILE: &str = "checkpoint.pgrad";
pub const BEST_CHECKPOINT_FILE: &str = "best.pgrad";
pub const UPDATES_FILE: &str = "updates.csv";
/// What a sweep's folder holds at its top (its runs are under `runs/`).
pub const SWEEP_FILE: &str = "sweep.json";
/// Everything a run writes into its folder.
pub const RUN_FILES: [&str; 6] = [
    CONFIG_FILE,
    EPISODES_FILE,
    SUMMARY_FILE,
    CHECKPOINT_FILE,
    BEST_CHECKPOINT_FILE,
    UPDATES_FILE,
];

use crate::config::RunConfig;
use crate::error::Usage;
use anyhow::{Context, Result};
use record::{read_episodes, RunStatus, Summary};
use std::path::{Path, PathBuf};

/// Make `out` ready for a new run: created, and emptied of an old run's files with `force`
/// (without it, a folder holding a run is an error: finished results are never overwritten).
pub fn prepare_run_dir(out: &Path, force: bool) -> Result<()> {
    if out.exists() && !out.is_dir() {
        crate::bail_usage!("output path {} exists and is not a folder", out.display());
    }
    if out.join(CONFIG_FILE).exists() || out.join(EPISODES_FILE).exists() {
        if !force {
            let resumable = matches!(status(out), Some(RunStatus::Interrupted | RunStatus::Running));
            crate::bail_usage!(
                "{} already holds a run; choose another --out or pass --force to replace it{}",
                out.display(),
                if resumable {
                    format!(" (or continue it: pgrad train --resume {})", out.display())
                } else {
                    String::new()
                }
            );
        }
        remove_run_files(out);
    }
    std::fs::create_dir_all(out).with_context(|| format!("cannot create run folder {}", out.display()))?;
    Ok(())
}

/// A run that failed before its first episode (e.g. the init filter found no draw) leaves no
/// half-made run folder behind.
pub fn remove_if_unstarted(out: &Path) {
    if read_episodes(&out.join(EPISODES_FILE)).map_or(true, |rows| rows.is_empty()) {
        remove_run_files(out);
        let _ = std::fs::remove_dir(out);
    }
}

/// A run's files, its TensorBoard log included (nothing else in its folder).
fn remove_run_files(out: &Path) {
    for f in RUN_FILES {
        let _ = std::fs::remove_file(out.join(f));
    }
    board::remove_event_files(out);
}

/// The status a run folder's summary records, if it has one.
pub fn status(dir: &Path) -> Option<RunStatus> {
    let text = std::fs::read_to_string(dir.join(SUMMARY_FILE)).ok()?;
    serde_json::from_str::<Summary>(&text).ok().map(|s| s.status)
}

/// The summary a run folder holds, if it can be read.
pub fn read_summary(dir: &Path) -> Option<Summary> {
    let text = std::fs::read_to_string(dir.join(SUMMARY_FILE)).ok()?;
    serde_json::from_str(&text).ok()
}

/// The config a run folder was trained with.
pub fn read_config(dir: &Path) -> Result<RunConfig> {
    let path = dir.join(CONFIG_FILE);
    let text = std::fs::read_to_string(&path).with_context(|| Usage(format!("{} holds no run", dir.display())))?;
    RunConfig::from_json(&text).map_err(|e| {
        // A custom environment's run, read where that environment is not registered.
        let foreign = serde_json::from_str(&text)
            .ok()
            .and_then(|v| crate::env::foreign_env(&v));
        let message = match foreign {
            Some(name) => format!("{}: {}", path.display(), crate::env::unknown_env(&name)),
            None => format!("{} is not a pgrad config: {e}", path.display()),
        };
        anyhow::Error::new(Usage(message))
    })
}

/// `dirs` as one comma-separated list, for messages.
pub fn list_dirs(dirs: &[PathBuf]) -> String {
    dirs.iter()
        .map(|d| d.display().to_string())
        .collect::<Vec<_>>()
        .join(", ")
}

/// The run folders (those with a `config.json`) named by `dirs`: a run folder itself, a sweep
/// folder (its `runs/`), or a folder of run folders; in order, children sorted by name.
pub fn run_dirs(dirs: &[PathBuf]) -> Result<Vec<PathBuf>> {
    let mut out = Vec::new();
    for d in dirs {
        if !d.is_dir() {
            crate::bail_usage!("{} is not a folder", d.display());
        }
        if d.join(CONFIG_FILE).exists() {
            out.push(d.clone());
            continue;
        }
        let parent = if d.join("runs").is_dir() {
            d.join("runs")
        } else {
            d.clone()
        };
        let mut children: Vec<PathBuf> = std::fs::read_dir(&parent)
            .with_context(|| format!("cannot list {}", parent.display()))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.join(CONFIG_FILE).exists())
            .collect();
        children.sort();
        out.extend(children);
    }
    Ok(out)
}
