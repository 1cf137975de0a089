//! The run loop: episodes, records, progress, divergence, checkpoints, interruption and resume.

use crate::backend::in_pool;
use crate::config::{Algo, RunConfig};
use crate::init_filter::InitReport;
use crate::learn::{Agent, EpisodeStats, Learner, Timing};
use crate::param::{AnyPolicy, AnyValue, HostPolicy, HostValue, ModelSpec};
use crate::rng::{self, Stream};
use crate::run::checkpoint::{self, CheckpointMeta, OptimizerState};
use crate::run::fsio::{write_atomic, write_json_atomic};
use crate::run::record::{mean_std, read_episodes, trailing_mean, EpisodeLog, EpisodeRow, RunStatus, Summary};
use crate::run::{BEST_CHECKPOINT_FILE, CHECKPOINT_FILE, CONFIG_FILE, EPISODES_FILE, RUN_FILES, SUMMARY_FILE};
use anyhow::{bail, Context, Result};
use burn::module::Module;
use burn::prelude::Device;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// Set by SIGINT/SIGTERM: every run stops after its current episode and is marked interrupted.
pub static STOP: AtomicBool = AtomicBool::new(false);

/// Route Ctrl-C and SIGTERM to [`STOP`] (once per process; later calls do nothing).
pub fn install_interrupt_handler() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let _ = ctrlc::set_handler(|| STOP.store(true, Ordering::SeqCst));
    });
}

/// How this session of a run behaves (nothing here changes its results).
#[derive(Clone, Copy, Debug, Default)]
pub struct Session {
    /// Nothing on stderr but errors.
    pub quiet: bool,
    /// Stop after this many episodes of this session, exactly as if interrupted (for schedulers
    /// that grant time slots; continue with `--resume`).
    pub pause_after: Option<usize>,
}

/// Train `cfg` into the run folder `out` (created; must not hold another run unless `force`).
pub fn train(cfg: &RunConfig, out: &Path, force: bool, session: Session) -> Result<Summary> {
    cfg.validate()?;
    prepare_run_dir(out, force)?;
    write_json_atomic(&out.join(CONFIG_FILE), cfg)
        .with_context(|| format!("cannot write {}", out.join(CONFIG_FILE).display()))?;
    let cfg = cfg.clone();
    let dir = out.to_path_buf();
    let result = in_pool(move || run(&cfg, &dir, session, false));
    if result.is_err() {
        remove_if_unstarted(out);
    }
    result
}

/// A run that failed before its first episode (e.g. the init filter found no draw) leaves no
/// half-made run folder behind.
pub(crate) fn remove_if_unstarted(out: &Path) {
    if read_episodes(&out.join(EPISODES_FILE)).map_or(true, |rows| rows.is_empty()) {
        for f in RUN_FILES {
            let _ = std::fs::remove_file(out.join(f));
        }
        let _ = std::fs::remove_dir(out);
    }
}

/// Continue the interrupted run in `out` exactly where it stopped: the records and parameters
/// of the resumed run equal those of a run that was never interrupted.
pub fn resume(out: &Path, session: Session) -> Result<Summary> {
    let text = std::fs::read_to_string(out.join(CONFIG_FILE))
        .with_context(|| format!("{} holds no run to resume", out.display()))?;
    let cfg: RunConfig = serde_json::from_str(&text)
        .with_context(|| format!("{} is not a pgrad config", out.join(CONFIG_FILE).display()))?;
    cfg.validate()?;
    match crate::sweep::run_status(out) {
        Some(RunStatus::Interrupted) => {}
        Some(RunStatus::Complete) => bail!("{} is complete: nothing to resume", out.display()),
        Some(RunStatus::Diverged) => bail!("{} diverged: resuming would diverge again", out.display()),
        Some(RunStatus::Running) | None => {
            bail!(
                "{} was not interrupted cleanly (no interrupted checkpoint); train it again with --force",
                out.display()
            )
        }
    }
    let out = out.to_path_buf();
    in_pool(move || run(&cfg, &out, session, true))
}

pub(crate) fn prepare_run_dir(out: &Path, force: bool) -> Result<()> {
    if out.exists() && !out.is_dir() {
        bail!("output path {} exists and is not a folder", out.display());
    }
    if out.join(CONFIG_FILE).exists() || out.join(EPISODES_FILE).exists() {
        if !force {
            bail!(
                "{} already holds a run; choose another --out or pass --force to replace it",
                out.display()
            );
        }
        for f in RUN_FILES {
            let _ = std::fs::remove_file(out.join(f));
        }
    }
    std::fs::create_dir_all(out).with_context(|| format!("cannot create run folder {}", out.display()))?;
    Ok(())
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
    /// Record one episode's return; true when the 100-episode mean reached a new best.
    fn push(&mut self, ret: f64, steps: usize, threshold: f64) -> bool {
        self.returns.push(ret);
        self.total_steps += steps as u64;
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
            last100_mean: tail.iter().sum::<f64>() / tail.len().max(1) as f64,
            solved_threshold: cfg.env.solved_threshold(cfg.max_steps),
            solved_at_episode: self.solved_at,
            best100_mean: self.best.map(|b| b.0),
            best100_episode: self.best.map(|b| b.1),
            diverged_at_episode: diverged_at,
            alpha_theta: cfg.alpha_theta,
            alpha_w: cfg.alpha_w,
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
        }
    }
}

/// One run's files while it trains: `episodes.csv` (a flushed row per episode), `summary.json`,
/// `checkpoint.pgrad` (the last finite parameters) and `best.pgrad`. Solo and vectorised runs
/// record through it, so their folders are the same.
pub(crate) struct Recorder {
    cfg: RunConfig,
    spec: ModelSpec,
    out: PathBuf,
    threshold: f64,
    progress: Progress,
    log: EpisodeLog,
    init: Option<InitReport>,
    /// The parameters after the last finite episode, so divergence never loses them; encoded
    /// only when a file needs them (encoding every episode cost ~12% of a short-episode run).
    last_good: Kept,
    /// The parameters at the best 100-episode mean so far, if it improved in this session:
    /// `best.pgrad` is written when the run ends (writing it at every improvement cost ~20% of a
    /// short-episode run).
    best: Option<Kept>,
    diverged_at: Option<usize>,
    started: Instant,
}

/// A run's parameters at the end of an episode.
#[derive(Clone)]
pub(crate) enum Kept {
    /// A checkpoint file's bytes (a resumed run's starting point).
    Encoded(Vec<u8>),
    Modules {
        policy: AnyPolicy,
        value: AnyValue,
        optimizers: OptimizerState,
        episodes: usize,
    },
    /// A vectorised run's parameters, copied out of its batch (plain SGD: no optimiser state).
    Host {
        policy: HostPolicy,
        value: HostValue,
        episodes: usize,
    },
}

/// What became of a run after an episode.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Recorded {
    Continue,
    /// A NaN or infinity: the run is over, its last finite parameters kept.
    Diverged,
}

impl Recorder {
    /// Start a run's records in `out` (its config is already written): `earlier` holds the rows
    /// of a resumed run's previous sessions (empty for a fresh run), written again first.
    pub(crate) fn create(
        cfg: &RunConfig,
        out: &Path,
        init: Option<InitReport>,
        initial: Kept,
        started: Instant,
        earlier: &[EpisodeRow],
    ) -> Result<Self> {
        let path = out.join(EPISODES_FILE);
        let log = EpisodeLog::create(&path).with_context(|| format!("cannot write {}", path.display()))?;
        let mut recorder = Recorder {
            cfg: cfg.clone(),
            spec: cfg.model_spec(),
            out: out.to_path_buf(),
            threshold: cfg.env.solved_threshold(cfg.max_steps),
            progress: Progress::default(),
            log,
            init,
            last_good: initial,
            best: None,
            diverged_at: None,
            started,
        };
        for r in earlier {
            recorder
                .log
                .append(r)
                .with_context(|| format!("cannot write {}", path.display()))?;
            recorder.progress.push(r.episode_return, r.length, recorder.threshold);
        }
        recorder.progress.wall_before = earlier.last().map_or(0.0, |r| r.wall_seconds);
        recorder.write_summary(RunStatus::Running, Timing::default(), None)?;
        Ok(recorder)
    }

    /// Episodes recorded so far.
    pub(crate) fn episodes(&self) -> usize {
        self.progress.returns.len()
    }

    fn wall(&self) -> f64 {
        self.progress.wall_before + self.started.elapsed().as_secs_f64()
    }

    /// The checkpoint bytes of kept parameters.
    fn bytes(&self, kept: &Kept) -> Result<Vec<u8>> {
        match kept {
            Kept::Encoded(bytes) => Ok(bytes.clone()),
            Kept::Modules {
                policy,
                value,
                optimizers,
                episodes,
            } => {
                let meta = CheckpointMeta::new(&self.cfg, &self.spec, *episodes);
                Ok(checkpoint::encode(&meta, policy, value, Some(optimizers))?)
            }
            Kept::Host {
                policy,
                value,
                episodes,
            } => {
                let meta = CheckpointMeta::new(&self.cfg, &self.spec, *episodes);
                let device = self.cfg.backend.device();
                let sgd = Agent::<AnyPolicy, AnyValue>::sgd_state()?;
                Ok(checkpoint::encode(
                    &meta,
                    &policy.to_module(&device),
                    &value.to_module(&device),
                    Some(&sgd),
                )?)
            }
        }
    }

    /// Record one finished episode. `finite`: every parameter is finite after it; `keep` gives
    /// the parameters (and optimiser state) after `episodes` episodes (called only if finite).
    pub(crate) fn episode(
        &mut self,
        stats: &EpisodeStats,
        finite: bool,
        keep: impl FnOnce(usize) -> Result<Kept>,
    ) -> Result<Recorded> {
        let improved = self.progress.push(stats.episode_return, stats.length, self.threshold);
        let episode = self.episodes();
        let path = self.out.join(EPISODES_FILE);
        self.log
            .append(&EpisodeRow::new(episode, stats, self.progress.total_steps, self.wall()))
            .with_context(|| format!("cannot write {}", path.display()))?;
        if stats.diverged || !finite {
            self.diverged_at = Some(episode);
            return Ok(Recorded::Diverged);
        }
        self.last_good = keep(episode)?;
        if improved {
            self.best = Some(self.last_good.clone());
        }
        Ok(Recorded::Continue)
    }

    fn write_summary(&self, status: RunStatus, timing: Timing, vectorised: Option<usize>) -> Result<Summary> {
        let mut summary = self
            .progress
            .summary(&self.cfg, status, self.diverged_at, &self.init, self.wall());
        summary.seconds_acting = timing.act.as_secs_f64();
        summary.seconds_forward_backward = timing.forward_backward.as_secs_f64();
        summary.seconds_optimizer = timing.optimizer.as_secs_f64();
        summary.vectorised = vectorised;
        write_json_atomic(&self.out.join(SUMMARY_FILE), &summary).context("cannot write summary.json")?;
        Ok(summary)
    }

    /// Write the final checkpoint and summary. `interrupted`: stopped by a signal or a pause
    /// before its last episode; `vectorised`: the size of the batch it trained in.
    pub(crate) fn finish(self, interrupted: bool, timing: Timing, vectorised: Option<usize>) -> Result<Summary> {
        write_atomic(&self.out.join(CHECKPOINT_FILE), &self.bytes(&self.last_good)?)
            .context("cannot write the checkpoint")?;
        if let Some(best) = &self.best {
            write_atomic(&self.out.join(BEST_CHECKPOINT_FILE), &self.bytes(best)?)
                .context("cannot write the best checkpoint")?;
        }
        let status = match (self.diverged_at, interrupted) {
            (Some(_), _) => RunStatus::Diverged,
            (None, true) => RunStatus::Interrupted,
            (None, false) => RunStatus::Complete,
        };
        self.write_summary(status, timing, vectorised)
    }

    /// The line printed when the run diverges.
    pub(crate) fn divergence_message(&self) -> String {
        format!(
            "run diverged at episode {} (NaN or infinite values) with alpha_theta={} alpha_w={}; the last good parameters are kept",
            self.diverged_at.unwrap_or(0),
            self.cfg.alpha_theta,
            self.cfg.alpha_w
        )
    }
}

fn run(cfg: &RunConfig, out: &Path, session: Session, resuming: bool) -> Result<Summary> {
    let started = Instant::now();
    let device = cfg.backend.train_device();
    let spec = cfg.model_spec();
    let (mut agent, mut recorder) = if resuming {
        resume_state(cfg, out, &device, started)?
    } else {
        let (policy, value, init) = crate::init_filter::initial_modules(cfg, &spec, &device)?;
        let agent = Agent::new(policy, value, cfg.optimizer, cfg.alpha_theta, cfg.alpha_w, &device);
        let initial = Kept::Modules {
            policy: agent.policy().clone(),
            value: agent.value().clone(),
            optimizers: agent.optimizer_state()?,
            episodes: 0,
        };
        let recorder = Recorder::create(cfg, out, init, initial, started, &[])?;
        (agent, recorder)
    };

    let mut learner: Box<dyn Learner<AnyPolicy, AnyValue>> = match cfg.algo {
        Algo::Reinforce => Box::new(cfg.reinforce()),
        Algo::ActorCritic => Box::new(cfg.actor_critic()),
    };
    let mut env = cfg.env.make(cfg.max_steps);
    let bar = crate::progress::Progress::new(cfg.episodes as u64, session.quiet);
    let mut interrupted = false;
    let first = recorder.episodes();
    for e in first..cfg.episodes {
        if STOP.load(Ordering::SeqCst) || session.pause_after.is_some_and(|n| e - first >= n) {
            interrupted = true;
            break;
        }
        let mut episode_rng = rng::stream(cfg.seed, Stream::Episode, e as u64);
        let stats: EpisodeStats = learner.episode(&mut agent, env.as_mut(), &mut episode_rng);
        let finite = agent.is_finite();
        let recorded = recorder.episode(&stats, finite, |episodes| {
            Ok(Kept::Modules {
                policy: agent.policy().clone(),
                value: agent.value().clone(),
                optimizers: agent.optimizer_state()?,
                episodes,
            })
        })?;
        if recorded == Recorded::Diverged {
            bar.println(&recorder.divergence_message());
            break;
        }
        bar.episode(
            e + 1,
            stats.episode_return,
            trailing_mean(&recorder.progress.returns, 100),
            recorder.progress.total_steps,
            recorder.wall(),
        );
    }
    bar.finish();
    recorder.finish(interrupted, agent.timing, None)
}

/// The agent and records of an interrupted run, exactly as they were at its checkpoint.
fn resume_state(
    cfg: &RunConfig,
    out: &Path,
    device: &Device,
    started: Instant,
) -> Result<(Agent<AnyPolicy, AnyValue>, Recorder)> {
    // Parameters, optimiser state and episode counter from the interrupted checkpoint; the
    // records up to that episode; every later episode draws from its own (seed, episode) stream.
    let checkpoint_path = out.join(CHECKPOINT_FILE);
    let episodes_path = out.join(EPISODES_FILE);
    let initial =
        std::fs::read(&checkpoint_path).with_context(|| format!("cannot read {}", checkpoint_path.display()))?;
    let loaded = checkpoint::load(&checkpoint_path, device)?;
    let done = loaded.meta.episodes_trained;
    let mut rows = read_episodes(&episodes_path).with_context(|| format!("cannot read {}", episodes_path.display()))?;
    if rows.len() < done {
        bail!(
            "{} has {} rows but the checkpoint is at episode {done}",
            episodes_path.display(),
            rows.len()
        );
    }
    rows.truncate(done);
    let previous: Option<Summary> = std::fs::read_to_string(out.join(SUMMARY_FILE))
        .ok()
        .and_then(|t| serde_json::from_str(&t).ok());
    let init = previous
        .and_then(|s| s.init_draws.zip(s.init_filter_steps))
        .map(|(draws, steps)| InitReport { draws, steps });
    let recorder = Recorder::create(cfg, out, init, Kept::Encoded(initial), started, &rows)?;
    let mut agent = Agent::new(
        loaded.policy.train(),
        loaded.value.train(),
        cfg.optimizer,
        cfg.alpha_theta,
        cfg.alpha_w,
        device,
    );
    if let Some(state) = loaded.optimizers {
        // Burn restores optimiser state on its default device: make that the run's backend.
        std::env::set_var("BURN_DEVICE", cfg.backend.name());
        agent.restore_optimizers(state)?;
    }
    Ok((agent, recorder))
}

/// The end-of-run paragraph.
pub fn describe(summary: &Summary, out: &Path) -> String {
    let solved = match summary.solved_at_episode {
        Some(e) => format!("solved at episode {e} (last-100 mean ≥ {})", summary.solved_threshold),
        None => format!("not solved (threshold: last-100 mean ≥ {})", summary.solved_threshold),
    };
    let status = match (summary.status, summary.diverged_at_episode) {
        (RunStatus::Diverged, Some(e)) => format!(" DIVERGED at episode {e}."),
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The `running` summary written before the first episode (all that a killed run leaves)
    /// has a mean of no episodes, which JSON writes as `null`: it must read back.
    #[test]
    fn the_summary_of_no_episodes_reads_back() {
        let cfg = crate::run::checkpoint::tests_config();
        let summary = Progress::default().summary(&cfg, RunStatus::Running, None, &None, 0.0);
        let text = serde_json::to_string(&summary).expect("serialises");
        assert!(text.contains("\"mean_return\":null"), "{text}");
        let back: Summary = serde_json::from_str(&text).expect("reads back");
        assert!(back.mean_return.is_nan() && back.std_return.is_nan());
        assert_eq!(back.status, RunStatus::Running);
    }
}
