//! The paragraph a finished run prints.

use crate::config::RunConfig;
use crate::run::record::{RunStatus, Summary};
use std::path::Path;

/// The end-of-run paragraph.
pub fn describe(summary: &Summary, cfg: &RunConfig, out: &Path) -> String {
    let source = crate::env::gym::threshold_source(cfg.env, cfg.max_steps);
    let solved = match summary.solved_at_episode {
        Some(e) => format!(
            "solved at episode {e} (last-100 mean ≥ {}, {source})",
            summary.solved_threshold
        ),
        None => format!(
            "not solved (threshold: last-100 mean ≥ {}, {source})",
            summary.solved_threshold
        ),
    };
    let status = match (summary.status, summary.diverged_at_episode) {
        (RunStatus::Diverged, Some(e)) => format!(" DIVERGED at episode {e}."),
        (RunStatus::Interrupted, _) if summary.updates.is_some() => format!(
            " INTERRUPTED after {} steps; continue with `pgrad train --resume {}`.",
            summary.total_steps,
            out.display()
        ),
        (RunStatus::Interrupted, _) => format!(
            " INTERRUPTED after episode {}; continue with `pgrad train --resume {}`.",
            summary.episodes,
            out.display()
        ),
        _ => String::new(),
    };
    format!(
        "{} episodes: return {:.2} ± {:.2} (mean ± std over all episodes), last-100 mean {:.2}; {}.{} \
         {} steps in {:.1} s ({:.0} steps/s). Run folder: {}",
        summary.episodes,
        summary.mean_return,
        summary.std_return,
        summary.last100_mean,
        solved,
        status,
        summary.total_steps,
        summary.wall_seconds,
        summary.steps_per_second,
        out.display()
    )
}
