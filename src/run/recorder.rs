//! One run's records while it trains: `episodes.csv`, `summary.json` and the checkpoints.

use super::board::{Board, TB_DIR};
use super::checkpoint::{self, CheckpointMeta, RolloutResume};
use super::fsio::{write_atomic, write_json_atomic};
use super::record::{EpisodeRow, InitReport, RowLog, RunStatus, Summary, UpdateRow};
use super::{BEST_CHECKPOINT_FILE, CHECKPOINT_FILE, EPISODES_FILE, SUMMARY_FILE, UPDATES_FILE};
use crate::config::RunConfig;
use crate::env::Normalization;
use crate::learn::{EpisodeStats, LaneParams, OptimizerState, Timing, UpdateStats};
use crate::param::ModelSpec;
use crate::stats::{mean, mean_std, trailing_mean};
use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// When a run writes a resumable checkpoint while it trains (besides at its end), so that a run
/// killed outright (SIGKILL, a lost node) loses at most that much: every `every` episodes, and
/// at least every `seconds` of wall time. Never changes a run's results.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Cadence {
    /// Every this many episodes (a rollout run's: environment steps).
    pub every: Option<usize>,
    /// At least every this many seconds of wall time.
    pub seconds: f64,
}

impl Default for Cadence {
    /// Every 5 minutes.
    fn default() -> Self {
        Cadence {
            every: None,
            seconds: 300.0,
        }
    }
}

/// What a run writes besides its records (none of it changes its results): periodic
/// checkpoints, and a TensorBoard log in `tb/` (on by default).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Outputs {
    /// When to write periodic checkpoints.
    pub checkpoints: Cadence,
    /// Write the TensorBoard log.
    pub tensorboard: bool,
}

impl Default for Outputs {
    fn default() -> Self {
        Outputs {
            checkpoints: Cadence::default(),
            tensorboard: true,
        }
    }
}

/// What the loop accumulates; rebuilt from `episodes.csv` on resume.
#[derive(Default)]
struct Progress {
    returns: Vec<f64>,
    total_steps: u64,
    solved_at: Option<usize>,
    best: Option<(f64, usize)>,
    /// Wall seconds of earlier sessions of this run.
    wall_before: f64,
}

impl Progress {
    /// Record one episode's return, and its length or the run's steps when it ended; true when
    /// the 100-episode mean reached a new best.
    fn push(&mut self, ret: f64, steps: usize, ended_at_step: Option<u64>, threshold: f64) -> bool {
        self.returns.push(ret);
        self.total_steps = ended_at_step.unwrap_or(self.total_steps + steps as u64);
        let episode = self.returns.len();
        let Some(m) = trailing_mean(&self.returns, 100) else {
            return false;
        };
        if self.solved_at.is_none() && m >= threshold {
            self.solved_at = Some(episode);
        }
        let improved = self.best.is_none_or(|(b, _)| m > b);
        if improved {
            self.best = Some((m, episode));
        }
        improved
    }

    fn summary(
        &self,
        cfg: &RunConfig,
        status: RunStatus,
        diverged_at: Option<usize>,
        init: &Option<InitReport>,
        wall: f64,
    ) -> Summary {
        let (mean_return, std_return) = mean_std(&self.returns);
        let tail = &self.returns[self.returns.len().saturating_sub(100)..];
        Summary {
            status,
            episodes: self.returns.len(),
            mean_return,
            std_return,
            // NaN before the first episode, as the summary's doc says (it was 0 then).
            last100_mean: mean(tail),
            solved_threshold: cfg.env.solved_threshold(cfg.max_steps),
            solved_at_episode: self.solved_at,
            best100_mean: self.best.map(|b| b.0),
            best100_episode: self.best.map(|b| b.1),
            diverged_at_episode: diverged_at,
            alpha_theta: cfg.alpha_theta,
            alpha_w: cfg.alpha_w(),
            total_steps: self.total_steps,
            wall_seconds: wall,
            steps_per_second: self.total_steps as f64 / wall.max(1e-9),
            pgrad_version: env!("CARGO_PKG_VERSION").into(),
            init_draws: init.as_ref().map(|r| r.draws),
            init_filter_steps: init.as_ref().map(|r| r.steps),
            seconds_acting: 0.0,
            seconds_forward_backward: 0.0,
            seconds_optimizer: 0.0,
            vectorised: None,
            updates: None,
            checkpoint_episode: None,
        }
    }
}

/// One run's files while it trains: `episodes.csv` (a row per episode), `summary.json`,
/// `checkpoint.pgrad` (the last finite parameters) and `best.pgrad`. Solo and vectorised runs
/// record through it, so their folders are the same.
pub struct Recorder {
    cfg: RunConfig,
    spec: ModelSpec,
    out: PathBuf,
    threshold: f64,
    progress: Progress,
    log: RowLog,
    /// A rollout algorithm's `updates.csv`, and the updates recorded.
    updates: Option<(RowLog, usize)>,
    /// The TensorBoard log, unless turned off.
    board: Option<Board>,
    init: Option<InitReport>,
    /// The parameters after the last finite episode, so divergence never loses them; encoded
    /// only when a file needs them (encoding every episode is a large share of a short-episode run).
    last_good: Kept,
    /// The parameters at the best 100-episode mean so far, if it improved since `best.pgrad` was
    /// last written: it is written at the next periodic checkpoint or when the run ends (not at
    /// every improvement, which early in a run is every episode).
    best: Option<Kept>,
    diverged_at: Option<usize>,
    started: Instant,
    cadence: Cadence,
    /// When the last periodic checkpoint was written (or the run started).
    last_checkpoint: Instant,
}

/// A run's parameters at the end of an episode.
#[derive(Clone)]
// Moved a few times per episode at most; a Box would buy nothing measurable.
#[allow(clippy::large_enum_variant)]
pub enum Kept {
    /// A checkpoint file's bytes (a resumed run's starting point).
    Encoded(Vec<u8>),
    /// Parameters from the agent, after `episodes` episodes, a normalised run's statistics then,
    /// and what a rollout run needs to resume from them.
    Params {
        params: LaneParams,
        episodes: usize,
        normalization: Option<Normalization>,
        resume: Option<RolloutResume>,
    },
}

/// Where a run is when its parameters are kept.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Counts {
    pub episodes: usize,
    /// A rollout run's updates (0 for the others).
    pub updates: usize,
}

/// What became of a run after an episode.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Recorded {
    Continue,
    /// A NaN or infinity: the run is over, its last finite parameters kept.
    Diverged,
}

impl Recorder {
    /// Start a run's records in `out` (its config is already written): `earlier` holds the rows
    /// of a resumed run's previous sessions (empty for a fresh run), its episodes and a rollout
    /// run's updates, written again first.
    pub fn create(
        cfg: &RunConfig,
        out: &Path,
        init: Option<InitReport>,
        initial: Kept,
        started: Instant,
        earlier: (&[EpisodeRow], &[UpdateRow]),
        outputs: Outputs,
    ) -> Result<Self> {
        let (earlier, earlier_updates) = earlier;
        let log = RowLog::create(&out.join(EPISODES_FILE), earlier)?;
        let updates = match cfg.rollout() {
            Some(_) => Some((
                RowLog::create(&out.join(UPDATES_FILE), earlier_updates)?,
                earlier_updates.len(),
            )),
            None => None,
        };
        let board = match outputs.tensorboard {
            true => Some(Board::open(out, cfg).with_context(|| board_error(out))?),
            false => None,
        };
        let mut recorder = Recorder {
            cfg: cfg.clone(),
            spec: cfg.model_spec(),
            out: out.to_path_buf(),
            threshold: cfg.env.solved_threshold(cfg.max_steps),
            progress: Progress::default(),
            log,
            updates,
            board,
            init,
            last_good: initial,
            best: None,
            diverged_at: None,
            started,
            cadence: outputs.checkpoints,
            last_checkpoint: Instant::now(),
        };
        let rollout = cfg.rollout().is_some();
        for r in earlier {
            let ended_at = rollout.then_some(r.cumulative_steps);
            recorder
                .progress
                .push(r.episode_return, r.length, ended_at, recorder.threshold);
        }
        // A rollout run stops after an update, later than its last episode.
        if let (Some(_), Some(last)) = (&recorder.updates, earlier_updates.last()) {
            recorder.progress.total_steps = last.timesteps;
        }
        if let Some(board) = &mut recorder.board {
            board
                .earlier(earlier, earlier_updates)
                .with_context(|| board_error(out))?;
        }
        recorder.progress.wall_before = earlier
            .last()
            .map(|r| r.wall_seconds)
            .into_iter()
            .chain(earlier_updates.last().map(|r| r.wall_seconds))
            .fold(0.0, f64::max);
        recorder.write_summary(RunStatus::Running, Timing::default(), None)?;
        Ok(recorder)
    }

    /// Episodes recorded so far.
    pub fn episodes(&self) -> usize {
        self.progress.returns.len()
    }

    /// The mean return of the last 100 episodes, once there are 100.
    pub fn last100(&self) -> Option<f64> {
        trailing_mean(&self.progress.returns, 100)
    }

    pub fn total_steps(&self) -> u64 {
        self.progress.total_steps
    }

    /// Wall seconds of this run so far, over all its sessions.
    pub fn wall(&self) -> f64 {
        self.progress.wall_before + self.started.elapsed().as_secs_f64()
    }

    /// The checkpoint bytes of kept parameters.
    fn bytes(&self, kept: &Kept) -> Result<Vec<u8>> {
        let (params, episodes, normalization, resume) = match kept {
            Kept::Encoded(bytes) => return Ok(bytes.clone()),
            Kept::Params {
                params,
                episodes,
                normalization,
                resume,
            } => (params, *episodes, normalization, resume.as_ref()),
        };
        let meta = CheckpointMeta::new(&self.cfg, &self.spec, episodes).with_normalization(normalization.clone());
        Ok(match params {
            LaneParams::Modules {
                policy,
                value,
                optimizers,
            } => checkpoint::encode(&meta, policy, value, Some(optimizers), resume)?,
            LaneParams::Host { policy, value, adam } => {
                let device = self.cfg.backend.device();
                let optimizers = match adam {
                    None => OptimizerState::sgd()?,
                    Some(a) => OptimizerState::Adam {
                        steps: a.steps,
                        m: (a.m.0.to_module(&device), a.m.1.to_module(&device)),
                        v: (a.v.0.to_module(&device), a.v.1.to_module(&device)),
                    },
                };
                checkpoint::encode(
                    &meta,
                    &policy.to_module(&device),
                    &value.to_module(&device),
                    Some(&optimizers),
                    resume,
                )?
            }
        })
    }

    /// Record one finished episode. `finite`: every parameter is finite after it; `keep` gives
    /// the parameters (and optimiser state) after `episodes` episodes (called only if finite).
    pub fn episode(
        &mut self,
        stats: &EpisodeStats,
        finite: bool,
        keep: impl FnOnce(Counts) -> Result<Kept>,
    ) -> Result<Recorded> {
        let improved = self
            .progress
            .push(stats.episode_return, stats.length, stats.ended_at_step, self.threshold);
        let episode = self.episodes();
        let row = EpisodeRow::new(
            episode,
            stats,
            self.progress.total_steps,
            self.wall(),
            self.cfg.study.fraction_over_t_minus_1,
        );
        self.log.append(&row)?;
        if let Some(board) = &mut self.board {
            board.episode(&row).with_context(|| board_error(&self.out))?;
        }
        if stats.diverged || !finite {
            self.diverged_at = Some(episode);
            return Ok(Recorded::Diverged);
        }
        self.last_good = keep(self.counts())?;
        if improved {
            self.best = Some(self.last_good.clone());
        }
        // A rollout run's checkpoints are made between rollouts, after its updates.
        let due = self.cadence.every.is_some_and(|n| episode.is_multiple_of(n))
            || self.last_checkpoint.elapsed().as_secs_f64() >= self.cadence.seconds;
        if due && self.updates.is_none() && self.cfg.episodes.is_none_or(|total| episode < total) {
            self.checkpoint(episode)?;
        }
        Ok(Recorded::Continue)
    }

    /// Every row so far into `episodes.csv` and `updates.csv`, and every record into the
    /// TensorBoard log: before a checkpoint counts them, and at the end.
    fn flush_logs(&mut self) -> Result<()> {
        self.log.flush()?;
        if let Some((log, _)) = &mut self.updates {
            log.flush()?;
        }
        self.flush_board()
    }

    fn flush_board(&mut self) -> Result<()> {
        match &mut self.board {
            Some(board) => board.flush().with_context(|| board_error(&self.out)),
            None => Ok(()),
        }
    }

    /// Episodes and updates recorded so far.
    fn counts(&self) -> Counts {
        Counts {
            episodes: self.episodes(),
            updates: self.updates.as_ref().map_or(0, |(_, made)| *made),
        }
    }

    /// Record one update of a rollout algorithm, made when the run had taken `timesteps`
    /// environment steps (after the episodes that ended in its rollout). A periodic checkpoint
    /// falls due here, every `--checkpoint-every` environment steps or by wall time: `keep` gives
    /// the parameters and the state to resume from (called only then; none if a parameter is not
    /// finite, which the next episode's record reports).
    pub fn update(
        &mut self,
        timesteps: u64,
        update: &UpdateStats,
        keep: impl FnOnce(Counts) -> Result<Option<Kept>>,
    ) -> Result<Recorded> {
        let before = self.progress.total_steps;
        self.progress.total_steps = timesteps;
        let wall = self.wall();
        let (log, made) = self.updates.as_mut().expect("a rollout run records its updates");
        *made += 1;
        let row = UpdateRow::new(*made, timesteps, update, wall);
        log.append(&row)?;
        self.log.flush_if_due()?;
        if let Some(board) = &mut self.board {
            board.update(&row).with_context(|| board_error(&self.out))?;
        }
        if update.diverged {
            self.diverged_at = Some(self.episodes());
            return Ok(Recorded::Diverged);
        }
        let due = self
            .cadence
            .every
            .is_some_and(|n| timesteps / n as u64 > before / n as u64)
            || self.last_checkpoint.elapsed().as_secs_f64() >= self.cadence.seconds;
        if due && self.cfg.timesteps.is_some_and(|total| timesteps < total) {
            if let Some(kept) = keep(self.counts())? {
                self.last_good = kept;
                self.checkpoint(self.episodes())?;
            }
        }
        Ok(Recorded::Continue)
    }

    /// The parameters at the end of a rollout run's last update in this session, kept as its
    /// final ones (`keep` is called only if they are finite).
    pub fn keep_final(&mut self, finite: bool, keep: impl FnOnce(Counts) -> Result<Kept>) -> Result<()> {
        if finite && self.diverged_at.is_none() {
            self.last_good = keep(self.counts())?;
        }
        Ok(())
    }

    /// A periodic checkpoint after `episode`: `checkpoint.pgrad` (and `best.pgrad` if the best
    /// moved), each written whole, then a `running` summary saying where it is. The rows after
    /// it in `episodes.csv` are what a resume drops.
    fn checkpoint(&mut self, episode: usize) -> Result<()> {
        self.flush_logs()?;
        self.save_parameters()?;
        let mut summary = self
            .progress
            .summary(&self.cfg, RunStatus::Running, None, &self.init, self.wall());
        summary.checkpoint_episode = Some(episode);
        write_json_atomic(&self.out.join(SUMMARY_FILE), &summary).context("cannot write summary.json")?;
        self.last_checkpoint = Instant::now();
        Ok(())
    }

    fn write_summary(&self, status: RunStatus, timing: Timing, vectorised: Option<usize>) -> Result<Summary> {
        let mut summary = self
            .progress
            .summary(&self.cfg, status, self.diverged_at, &self.init, self.wall());
        summary.seconds_acting = timing.act.as_secs_f64();
        summary.seconds_forward_backward = timing.forward_backward.as_secs_f64();
        summary.seconds_optimizer = timing.optimizer.as_secs_f64();
        summary.vectorised = vectorised;
        summary.updates = self.updates.as_ref().map(|(_, made)| *made);
        write_json_atomic(&self.out.join(SUMMARY_FILE), &summary).context("cannot write summary.json")?;
        Ok(summary)
    }

    /// Write the final checkpoint and summary. `interrupted`: stopped by a signal or a pause
    /// before its last episode; `vectorised`: the size of the batch it trained in.
    pub fn finish(mut self, interrupted: bool, timing: Timing, vectorised: Option<usize>) -> Result<Summary> {
        self.flush_logs()?;
        self.save_parameters()?;
        let status = match (self.diverged_at, interrupted) {
            (Some(_), _) => RunStatus::Diverged,
            (None, true) => RunStatus::Interrupted,
            (None, false) => RunStatus::Complete,
        };
        self.write_summary(status, timing, vectorised)
    }

    /// `checkpoint.pgrad` (the last finite parameters), and `best.pgrad` if the best moved in this
    /// session since it was last written.
    fn save_parameters(&mut self) -> Result<()> {
        write_atomic(&self.out.join(CHECKPOINT_FILE), &self.bytes(&self.last_good)?)
            .context("cannot write the checkpoint")?;
        if let Some(best) = self.best.take() {
            write_atomic(&self.out.join(BEST_CHECKPOINT_FILE), &self.bytes(&best)?)
                .context("cannot write the best checkpoint")?;
        }
        Ok(())
    }

    /// The line printed when the run diverges.
    pub fn divergence_message(&self) -> String {
        format!(
            "run diverged at episode {} (NaN or infinite values) with alpha_theta={}{}; the last good parameters are kept",
            self.diverged_at.unwrap_or(0),
            self.cfg.alpha_theta,
            self.cfg.alpha_w().map(|a| format!(" alpha_w={a}")).unwrap_or_default()
        )
    }
}

fn board_error(out: &Path) -> String {
    format!("cannot write the TensorBoard log in {}", out.join(TB_DIR).display())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The `running` summary written before the first episode (all that a killed run leaves)
    /// has a mean of no episodes, which JSON writes as `null`: it must read back.
    #[test]
    fn the_summary_of_no_episodes_reads_back() {
        let cfg = super::super::checkpoint::tests_config();
        let summary = Progress::default().summary(&cfg, RunStatus::Running, None, &None, 0.0);
        let text = serde_json::to_string(&summary).expect("serialises");
        assert!(text.contains("\"mean_return\":null"), "{text}");
        let back: Summary = serde_json::from_str(&text).expect("reads back");
        assert!(back.mean_return.is_nan() && back.std_return.is_nan());
        assert_eq!(back.status, RunStatus::Running);
    }
}
