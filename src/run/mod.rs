//! What a run leaves on disk: its folder, records and checkpoints.
//!
//! A run folder holds `config.json` (written first), `episodes.csv` (a row per episode, flushed as
//! it goes), `summary.json` (its `status` says running, complete, diverged or interrupted) and the
//! checkpoints `checkpoint.pgrad` (last) and `best.pgrad` (best 100-episode mean).

pub mod checkpoint;
pub mod fsio;
pub mod record;

pub const CONFIG_FILE: &str = "config.json";
pub const EPISODES_FILE: &str = "episodes.csv";
pub const SUMMARY_FILE: &str = "summary.json";
pub const CHECKPOINT_FILE: &str = "checkpoint.pgrad";
pub const BEST_CHECKPOINT_FILE: &str = "best.pgrad";
/// Everything a run writes into its folder.
pub const RUN_FILES: [&str; 5] = [
    CONFIG_FILE,
    EPISODES_FILE,
    SUMMARY_FILE,
    CHECKPOINT_FILE,
    BEST_CHECKPOINT_FILE,
];

use anyhow::{bail, Context, Result};
use std::path::PathBuf;

/// The run folders (those with a `config.json`) named by `dirs`: a run folder itself, a sweep
/// folder (its `runs/`), or a folder of run folders; in order, children sorted by name.
pub fn run_dirs(dirs: &[PathBuf]) -> Result<Vec<PathBuf>> {
    let mut out = Vec::new();
    for d in dirs {
        if !d.is_dir() {
            bail!("{} is not a folder", d.display());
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
