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
