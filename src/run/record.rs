//! Episode rows (`episodes.csv`) and the run summary (`summary.json`).

use super::fsio::write_atomic;
use crate::learn::{EpisodeStats, UpdateStats};
use serde::{Deserialize, Serialize};
use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// One row of `episodes.csv`. Everything but `wall_seconds` depends only on config and seed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EpisodeRow {
    /// 1-based.
    pub episode: usize,
    #[serde(rename = "return")]
    pub episode_return: f64,
    pub length: usize,
    pub terminated: u8,
    pub truncated: u8,
    pub policy_loss: f64,
    /// Absent (no column) without a value.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub value_loss: Option<f64>,
    /// Absent (no column) for a real action: not applicable.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub non_greedy_fraction: Option<f64>,
    /// The environment it ran in, of a rollout run's N (no column otherwise).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub env: Option<usize>,
    /// The run's environment steps when it ended (over all its environments).
    pub cumulative_steps: u64,
    pub wall_seconds: f64,
}

impl EpisodeRow {
    /// The row of episode `episode`; `over_t_minus_1`: the study's non-greedy fraction, over the
    /// last step index T − 1 instead of the T actions.
    pub fn new(
        episode: usize,
        s: &EpisodeStats,
        cumulative_steps: u64,
        wall_seconds: f64,
        over_t_minus_1: bool,
    ) -> Self {
        let non_greedy_fraction = if over_t_minus_1 {
            s.non_greedy_fraction
                .map(|_| s.non_greedy as f64 / s.length.saturating_sub(1).max(1) as f64)
        } else {
            s.non_greedy_fraction
        };
        EpisodeRow {
            episode,
            episode_return: s.episode_return,
            length: s.length,
            terminated: s.terminated as u8,
            truncated: s.truncated as u8,
            policy_loss: s.policy_loss,
            value_loss: s.value_loss,
            non_greedy_fraction,
            env: s.env,
            cumulative_steps,
            // Millisecond resolution is plenty and keeps the file readable.
            wall_seconds: (wall_seconds * 1000.0).round() / 1000.0,
        }
    }
}

/// How long rows may wait in memory before they are written: a write per row costs an A2C run
/// time, alone or in a batch (BENCHMARKS.md), and writes 1 ms apart cost no more than 10 ms
/// apart; rows reach the file as good as live (for a reader, and for the tests that stop a run
/// at a row count).
const WRITE_EVERY: Duration = Duration::from_millis(1);

/// Pending bytes past which rows are written whatever the time.
const WRITE_PAST: usize = 1 << 16;

/// A CSV file of records (`episodes.csv`, `updates.csv`), written in whole rows, several at a
/// time: with the first row to come 1 ms or more after the last write (or 64 KiB of rows), at a
/// rollout run's update, whenever [`RowLog::flush`] asks (every checkpoint, the end of the run)
/// and when it is dropped (csv's writer flushes then: a run that ends by an error keeps its
/// rows). A row that comes within 1 ms of the last write waits in memory for the next row or
/// update that comes later than that, a checkpoint or the end. A killed run leaves whole rows,
/// at least those its last checkpoint counts (a resume drops the rest).
pub struct RowLog {
    path: PathBuf,
    writer: csv::Writer<WholeRows>,
    written: Instant,
}

impl RowLog {
    /// The log at `path`, starting with `earlier` (a resumed run's rows, none for a fresh run):
    /// those go into a file beside it that is renamed over it, so a kill while they are written
    /// leaves the old file, which still holds every row the checkpoint counts. Every error names
    /// the file.
    pub fn create<R: Serialize>(path: &Path, earlier: &[R]) -> std::io::Result<Self> {
        let start = || -> std::io::Result<File> {
            let mut start = csv::Writer::from_writer(Vec::new());
            for row in earlier {
                start.serialize(row).map_err(std::io::Error::other)?;
            }
            write_atomic(path, &start.into_inner().map_err(|e| e.into_error())?)?;
            OpenOptions::new().append(true).open(path)
        };
        let file = start().map_err(|e| cannot_write(path, e))?;
        // The header is a fresh file's first row, with its first record.
        let writer = csv::WriterBuilder::new()
            .has_headers(earlier.is_empty())
            .from_writer(WholeRows { file, rows: Vec::new() });
        Ok(RowLog {
            path: path.to_path_buf(),
            writer,
            written: Instant::now(),
        })
    }

    pub fn append(&mut self, row: &impl Serialize) -> std::io::Result<()> {
        if let Err(e) = self.writer.serialize(row) {
            return Err(cannot_write(&self.path, std::io::Error::other(e)));
        }
        if self.writer.get_ref().rows.len() >= WRITE_PAST {
            return self.flush();
        }
        self.flush_if_due()
    }

    /// Write the rows waiting, if the last write is [`WRITE_EVERY`] old: a rollout run's episodes
    /// come in a burst before its update, which writes them.
    pub fn flush_if_due(&mut self) -> std::io::Result<()> {
        if self.written.elapsed() >= WRITE_EVERY {
            self.flush()?;
        }
        Ok(())
    }

    /// Write every row appended so far, in one write of whole rows.
    pub fn flush(&mut self) -> std::io::Result<()> {
        self.written = Instant::now();
        self.writer.flush().map_err(|e| cannot_write(&self.path, e))
    }
}

fn cannot_write(path: &Path, e: std::io::Error) -> std::io::Error {
    std::io::Error::new(e.kind(), format!("cannot write {}: {e}", path.display()))
}

/// The file under the CSV writer: what the writer hands on (a row, or part of one when its own
/// buffer fills) waits in `rows`, and goes to the file only at a flush, which comes between rows.
struct WholeRows {
    file: File,
    rows: Vec<u8>,
}

impl Write for WholeRows {
    fn write(&mut self, bytes: &[u8]) -> std::io::Result<usize> {
        self.rows.extend_from_slice(bytes);
        Ok(bytes.len())
    }

    fn flush(&mut self) -> std::io::Result<()> {
        if !self.rows.is_empty() {
            self.file.write_all(&self.rows)?;
            self.rows.clear();
        }
        Ok(())
    }
}

/// One row of `updates.csv`: a rollout algorithm's update.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct UpdateRow {
    /// 1-based.
    pub update: usize,
    /// The run's environment steps when it was made.
    pub timesteps: u64,
    pub policy_loss: f64,
    pub value_loss: f64,
    pub entropy: f64,
    pub explained_variance: f64,
    /// Before clipping; empty without clipping or in a step that did not move.
    pub grad_norm: Option<f64>,
    pub learning_rate: f64,
    /// PPO's ε at this update, its approx_kl (mean over the last epoch's minibatches) and clip
    /// fraction; columns absent for A2C.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub clip_range: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub approx_kl: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub clip_fraction: Option<f64>,
    pub wall_seconds: f64,
}

impl UpdateRow {
    pub fn new(update: usize, timesteps: u64, u: &UpdateStats, wall_seconds: f64) -> Self {
        UpdateRow {
            update,
            timesteps,
            policy_loss: u.policy_loss,
            value_loss: u.value_loss,
            entropy: u.entropy,
            explained_variance: u.explained_variance,
            grad_norm: u.grad_norm,
            learning_rate: u.learning_rate,
            clip_range: u.clipping.map(|c| c.clip_range),
            approx_kl: u.clipping.map(|c| c.approx_kl),
            clip_fraction: u.clipping.map(|c| c.clip_fraction),
            wall_seconds: (wall_seconds * 1000.0).round() / 1000.0,
        }
    }
}

pub fn read_updates(path: &Path) -> Result<Vec<UpdateRow>, csv::Error> {
    csv::Reader::from_path(path)?.deserialize().collect()
}

/// The first `n` rows of `updates.csv` (fewer if it has fewer), whatever follows them.
pub fn read_update_prefix(path: &Path, n: usize) -> Result<Vec<UpdateRow>, csv::Error> {
    csv::Reader::from_path(path)?.deserialize().take(n).collect()
}

pub fn read_episodes(path: &Path) -> Result<Vec<EpisodeRow>, csv::Error> {
    csv::Reader::from_path(path)?.deserialize().collect()
}

/// The first `n` rows of `episodes.csv` (fewer if it has fewer), whatever follows them (the
/// row a killed run was writing may be cut short).
pub fn read_episode_prefix(path: &Path, n: usize) -> Result<Vec<EpisodeRow>, csv::Error> {
    csv::Reader::from_path(path)?.deserialize().take(n).collect()
}

/// What the initialisation filter did, for `summary.json` and tables.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct InitReport {
    /// Parameter draws made; 1 means the first draw (the unfiltered run's) was kept.
    pub draws: usize,
    /// Environment steps spent in the filter's evaluation episodes.
    pub steps: u64,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RunStatus {
    Running,
    Complete,
    Diverged,
    Interrupted,
}

/// What a run's `summary.json` holds (README: "What a run folder holds").
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// Running, complete, diverged or interrupted.
    pub status: RunStatus,
    /// Episodes recorded.
    pub episodes: usize,
    /// NaN (JSON `null`) before the first episode, as in a `running` summary.
    #[serde(deserialize_with = "nan_if_null")]
    pub mean_return: f64,
    /// The population standard deviation of the returns.
    #[serde(deserialize_with = "nan_if_null")]
    pub std_return: f64,
    /// NaN before the first episode; ±∞ (also `null`) are possible once a diverging Gaussian's
    /// returns overflow their squares.
    #[serde(deserialize_with = "nan_if_null")]
    pub last100_mean: f64,
    /// The environment's solved threshold under the run's cap.
    pub solved_threshold: f64,
    /// First episode (1-based) at which the mean of the last 100 episodes reached the threshold.
    pub solved_at_episode: Option<usize>,
    /// The best mean of 100 consecutive episodes, and the episode that ended them.
    pub best100_mean: Option<f64>,
    pub best100_episode: Option<usize>,
    /// The episode in which a NaN or infinity appeared.
    pub diverged_at_episode: Option<usize>,
    /// The policy's step size (a rollout run's learning rate).
    pub alpha_theta: f64,
    /// None without a value.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub alpha_w: Option<f64>,
    /// Environment steps, over all its sessions and environments.
    pub total_steps: u64,
    /// Wall seconds over all its sessions, and steps per wall second.
    pub wall_seconds: f64,
    pub steps_per_second: f64,
    /// The pgrad that wrote it.
    pub pgrad_version: String,
    /// With `--init-filter`: parameter draws made (1 = the first was kept) and the environment
    /// steps its evaluation episodes took.
    #[serde(default)]
    pub init_draws: Option<usize>,
    #[serde(default)]
    pub init_filter_steps: Option<u64>,
    /// Wall seconds (this session) spent acting, in loss forward + backward passes, and in the
    /// optimiser; the rest of `wall_seconds` is the environment, bookkeeping and files.
    #[serde(default)]
    pub seconds_acting: f64,
    #[serde(default)]
    pub seconds_forward_backward: f64,
    #[serde(default)]
    pub seconds_optimizer: f64,
    /// Trained inside a vectorised batch of this many runs (`sweep --vectorise`); the seconds
    /// above are then the whole batch's, and `wall_seconds` the batch's time until this run left.
    #[serde(default)]
    pub vectorised: Option<usize>,
    /// A rollout run's updates (absent for the episodic algorithms).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub updates: Option<usize>,
    /// A `running` run's last periodic checkpoint: the episodes it holds (absent once the run
    /// ends, and before its first).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub checkpoint_episode: Option<usize>,
}

/// JSON has no NaN (serde_json writes `null`): read `null` back as NaN, so that every summary
/// pgrad writes can be read again (a killed run's `running` summary has a mean of no episodes).
fn nan_if_null<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The study divided the non-greedy count by the last step index T − 1, not by T.
    #[test]
    fn the_non_greedy_fraction_over_t_or_over_t_minus_1() {
        let stats = EpisodeStats {
            length: 3,
            non_greedy: 2,
            non_greedy_fraction: Some(2.0 / 3.0),
            ..EpisodeStats::default()
        };
        assert_eq!(
            EpisodeRow::new(1, &stats, 3, 0.0, false).non_greedy_fraction,
            Some(2.0 / 3.0)
        );
        assert_eq!(EpisodeRow::new(1, &stats, 3, 0.0, true).non_greedy_fraction, Some(1.0));
        let one = EpisodeStats {
            length: 1,
            non_greedy: 1,
            non_greedy_fraction: Some(1.0),
            ..EpisodeStats::default()
        };
        assert_eq!(EpisodeRow::new(1, &one, 1, 0.0, true).non_greedy_fraction, Some(1.0));
    }

    /// A log started with earlier rows holds the bytes of one written row by row from empty (one
    /// header), and its rows reach the file when it is flushed, not before a millisecond has
    /// passed (the rows in between wait in memory).
    #[test]
    fn a_log_started_with_earlier_rows_is_one_file_and_rows_wait_for_a_flush() {
        let tmp = super::super::fsio::ScratchDir::new().expect("tempdir");
        let row = |e: usize| EpisodeRow::new(e, &EpisodeStats::default(), 10 * e as u64, 0.5, false);
        let (whole, resumed) = (tmp.path().join("whole.csv"), tmp.path().join("resumed.csv"));
        let mut log = RowLog::create::<EpisodeRow>(&whole, &[]).expect("create");
        for e in 1..=5 {
            log.append(&row(e)).expect("append");
        }
        drop(log);
        std::fs::write(&resumed, "stale contents\n").expect("write");
        let mut log = RowLog::create(&resumed, &[row(1), row(2), row(3)]).expect("create");
        let on_disk = std::fs::read_to_string(&resumed).expect("read");
        assert_eq!(
            on_disk.lines().count(),
            4,
            "the header and the earlier rows, at once: {on_disk}"
        );
        log.written = Instant::now() + Duration::from_secs(3600);
        for e in 4..=5 {
            log.append(&row(e)).expect("append");
        }
        assert_eq!(std::fs::read_to_string(&resumed).expect("read"), on_disk, "not yet due");
        log.flush().expect("flush");
        assert_eq!(
            std::fs::read(&resumed).expect("read"),
            std::fs::read(&whole).expect("read")
        );
    }
}
