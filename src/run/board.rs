//! A run's TensorBoard log, `tb/` in its folder: the rows of `episodes.csv` and `updates.csv`
//! as scalars against environment steps, under the names Stable-Baselines3 gives them where
//! the meaning is the same, and the config once as text.
//!
//! Every session of a run writes its own event file (TensorBoard joins a folder's files in name
//! order). A session resumed after a kill re-runs, bit for bit, the episodes after the last
//! checkpoint that the killed session may have logged already: a row is logged only if the
//! earlier files lack it, so none is logged twice and the steps never go back. Records are
//! flushed at least every second, at checkpoints and at the end.

use super::record::{EpisodeRow, UpdateRow};
use super::tensorboard::{read_events, EventWriter, What};
use crate::config::RunConfig;
use std::collections::VecDeque;
use std::io;
use std::path::Path;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

/// How long records may wait in the buffer: a flush per record costs a vectorised sweep of short
/// episodes time (BENCHMARKS.md).
const FLUSH_EVERY: Duration = Duration::from_secs(1);

/// The folder of a run's event files.
pub const TB_DIR: &str = "tb";
/// The first part of every event file's name.
pub const EVENT_FILE_PREFIX: &str = "events.out.tfevents.";

/// SB3's window for `rollout/ep_rew_mean` and `rollout/ep_len_mean` (its `stats_window_size`).
const WINDOW: usize = 100;

/// Per episode: the mean return and length of the last 100 episodes (SB3's meaning).
pub const EP_REW_MEAN: &str = "rollout/ep_rew_mean";
pub const EP_LEN_MEAN: &str = "rollout/ep_len_mean";
/// Per episode: the row of `episodes.csv`.
pub const RETURN: &str = "episode/return";
pub const LENGTH: &str = "episode/length";
pub const POLICY_LOSS: &str = "episode/policy_loss";
pub const VALUE_LOSS: &str = "episode/value_loss";
pub const NON_GREEDY_FRACTION: &str = "episode/non_greedy_fraction";
/// The run's wall seconds (per episode, and per update).
pub const WALL_SECONDS: &str = "time/wall_seconds";
/// Per update, the row of `updates.csv`, as SB3 names it: its A2C says `policy_loss`, its PPO
/// `policy_gradient_loss`; `entropy_loss` is −entropy, as SB3 logs it.
pub const TRAIN_VALUE_LOSS: &str = "train/value_loss";
pub const ENTROPY_LOSS: &str = "train/entropy_loss";
pub const EXPLAINED_VARIANCE: &str = "train/explained_variance";
pub const LEARNING_RATE: &str = "train/learning_rate";
pub const GRAD_NORM: &str = "train/grad_norm";
pub const CLIP_RANGE: &str = "train/clip_range";
pub const APPROX_KL: &str = "train/approx_kl";
pub const CLIP_FRACTION: &str = "train/clip_fraction";
/// Per update: environment steps per wall second, over the run so far.
pub const FPS: &str = "time/fps";
/// The resolved config, once, as text.
pub const CONFIG: &str = "config";

/// One session's event file, and what the run's earlier files already hold.
pub struct Board {
    writer: EventWriter,
    policy_loss: &'static str,
    returns: VecDeque<f64>,
    lengths: VecDeque<usize>,
    /// Episodes and updates the folder's earlier event files already log.
    logged_episodes: usize,
    logged_updates: usize,
    flushed: Instant,
}

fn now() -> f64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64())
}

impl Board {
    /// A new event file in `run`'s `tb/`; the config is logged unless an earlier file holds it.
    pub fn open(run: &Path, cfg: &RunConfig) -> io::Result<Self> {
        let dir = run.join(TB_DIR);
        let (logged_episodes, logged_updates, has_config) = logged(&dir);
        let writer = EventWriter::create(&dir, now())?;
        let mut board = Board {
            writer,
            // Episodic algorithms log no updates; their tag is never written.
            policy_loss: cfg.algo_kind().describe().updates.map_or("", |u| u.policy_loss_tag),
            returns: VecDeque::with_capacity(WINDOW + 1),
            lengths: VecDeque::with_capacity(WINDOW + 1),
            logged_episodes,
            logged_updates,
            flushed: Instant::now(),
        };
        if !has_config {
            let json = serde_json::to_string_pretty(cfg).map_err(io::Error::other)?;
            // Indented four spaces: a markdown code block, which the text plugin shows as is.
            let text: String = json.lines().map(|l| format!("    {l}\n")).collect();
            board.writer.text(0, now(), CONFIG, &text)?;
        }
        Ok(board)
    }

    /// Log the rows of a resumed run's earlier sessions that its earlier files lack (all of them
    /// for a run that had no log), in step order, and take its episodes into the windows.
    pub fn earlier(&mut self, episodes: &[EpisodeRow], updates: &[UpdateRow]) -> io::Result<()> {
        let mut updates = updates.iter().peekable();
        for row in episodes {
            // An update comes after the episodes that ended in its rollout.
            while let Some(u) = updates.next_if(|u| u.timesteps < row.cumulative_steps) {
                self.update(u)?;
            }
            self.episode(row)?;
        }
        for u in updates {
            self.update(u)?;
        }
        self.flush()
    }

    pub fn episode(&mut self, row: &EpisodeRow) -> io::Result<()> {
        self.returns.push_back(row.episode_return);
        self.lengths.push_back(row.length);
        if self.returns.len() > WINDOW {
            self.returns.pop_front();
            self.lengths.pop_front();
        }
        if row.episode <= self.logged_episodes {
            return Ok(());
        }
        let n = self.returns.len() as f64;
        let mut values = vec![
            (EP_REW_MEAN, self.returns.iter().sum::<f64>() / n),
            (EP_LEN_MEAN, self.lengths.iter().sum::<usize>() as f64 / n),
            (RETURN, row.episode_return),
            (LENGTH, row.length as f64),
            (POLICY_LOSS, row.policy_loss),
        ];
        values.extend(row.value_loss.map(|v| (VALUE_LOSS, v)));
        values.extend(row.non_greedy_fraction.map(|f| (NON_GREEDY_FRACTION, f)));
        values.push((WALL_SECONDS, row.wall_seconds));
        self.writer.scalars(row.cumulative_steps, now(), &values)?;
        self.flush_if_due()
    }

    pub fn update(&mut self, row: &UpdateRow) -> io::Result<()> {
        if row.update <= self.logged_updates {
            return Ok(());
        }
        let mut values = vec![
            (self.policy_loss, row.policy_loss),
            (TRAIN_VALUE_LOSS, row.value_loss),
            (ENTROPY_LOSS, -row.entropy),
            (EXPLAINED_VARIANCE, row.explained_variance),
            (LEARNING_RATE, row.learning_rate),
        ];
        values.extend(row.grad_norm.map(|g| (GRAD_NORM, g)));
        values.extend(row.clip_range.map(|c| (CLIP_RANGE, c)));
        values.extend(row.approx_kl.map(|k| (APPROX_KL, k)));
        values.extend(row.clip_fraction.map(|c| (CLIP_FRACTION, c)));
        values.push((FPS, row.timesteps as f64 / row.wall_seconds.max(1e-3)));
        values.push((WALL_SECONDS, row.wall_seconds));
        self.writer.scalars(row.timesteps, now(), &values)?;
        self.flush_if_due()
    }

    fn flush_if_due(&mut self) -> io::Result<()> {
        if self.flushed.elapsed() >= FLUSH_EVERY {
            self.flush()?;
        }
        Ok(())
    }

    /// Write out what is buffered (at checkpoints and at the end of a session).
    pub fn flush(&mut self) -> io::Result<()> {
        self.flushed = Instant::now();
        self.writer.flush()
    }
}

/// The event files in `dir` (a run's `tb/`), in name order: TensorBoard's order.
pub fn event_files(dir: &Path) -> Vec<std::path::PathBuf> {
    let mut files: Vec<_> = std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.file_name()
                .is_some_and(|n| n.to_string_lossy().starts_with(EVENT_FILE_PREFIX))
        })
        .collect();
    files.sort();
    files
}

/// How many episodes and updates the event files in `dir` log, and whether they hold the config.
/// A file that cannot be read counts for nothing (TensorBoard stops reading it there too).
fn logged(dir: &Path) -> (usize, usize, bool) {
    let (mut episodes, mut updates, mut config) = (0, 0, false);
    for path in event_files(dir) {
        for event in read_events(&path).unwrap_or_default() {
            let Some(What::Summary(s)) = event.what else { continue };
            let has = |tag: &str| s.value.iter().any(|v| v.tag == tag);
            episodes += has(RETURN) as usize;
            updates += has(TRAIN_VALUE_LOSS) as usize;
            config |= has(CONFIG);
        }
    }
    (episodes, updates, config)
}

/// Remove a run folder's event files (and `tb/` if that empties it): a run trained again from
/// its start logs afresh.
pub fn remove_event_files(run: &Path) {
    let dir = run.join(TB_DIR);
    for path in event_files(&dir) {
        let _ = std::fs::remove_file(path);
    }
    let _ = std::fs::remove_dir(dir);
}
