//! The run loop: episodes, records, progress, divergence, checkpoints, interruption and resume.

use crate::backend::in_pool;
use crate::config::{Algo, RunConfig};
use crate::init_filter::InitReport;
use crate::learn::{Agent, EpisodeStats, Learner};
use crate::param::{AnyPolicy, AnyValue};
use crate::rng::{self, Stream};
use crate::run::checkpoint::{self, CheckpointMeta};
use crate::run::fsio::{write_atomic, write_json_atomic};
use crate::run::record::{mean_std, read_episodes, trailing_mean, EpisodeLog, EpisodeRow, RunStatus, Summary};
use crate::run::{BEST_CHECKPOINT_FILE, CHECKPOINT_FILE, CONFIG_FILE, EPISODES_FILE, RUN_FILES, SUMMARY_FILE};
use anyhow::{bail, Context, Result};
use burn::module::Module;
use std::path::Path;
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
    if result.is_err() && read_episodes(&out.join(EPISODES_FILE)).map_or(true, |rows| rows.is_empty()) {
        // Failed before its first episode (e.g. the init filter found no draw): leave no
        // half-made run folder behind.
        for f in RUN_FILES {
            let _ = std::fs::remove_file(out.join(f));
        }
        let _ = std::fs::remove_dir(out);
    }
    result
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

fn prepare_run_dir(out: &Path, force: bool) -> Result<()> {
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
        }
    }
}

fn run(cfg: &RunConfig, out: &Path, session: Session, resuming: bool) -> Result<Summary> {
    let started = Instant::now();
    let device = cfg.backend.train_device();
    let spec = cfg.model_spec();
    let threshold = cfg.env.solved_threshold(cfg.max_steps);
    let episodes_path = out.join(EPISODES_FILE);
    let summary_path = out.join(SUMMARY_FILE);
    let mut progress = Progress::default();

    let (mut agent, init, mut log) = if resuming {
        // Parameters, optimiser state and episode counter from the interrupted checkpoint; the
        // records up to that episode; every later episode draws from its own (seed, episode) stream.
        let loaded = checkpoint::load(&out.join(CHECKPOINT_FILE), &device)?;
        let done = loaded.meta.episodes_trained;
        let mut rows =
            read_episodes(&episodes_path).with_context(|| format!("cannot read {}", episodes_path.display()))?;
        if rows.len() < done {
            bail!(
                "{} has {} rows but the checkpoint is at episode {done}",
                episodes_path.display(),
                rows.len()
            );
        }
        rows.truncate(done);
        let mut log =
            EpisodeLog::create(&episodes_path).with_context(|| format!("cannot write {}", episodes_path.display()))?;
        for r in &rows {
            log.append(r)?;
            progress.push(r.episode_return, r.length, threshold);
        }
        progress.wall_before = rows.last().map_or(0.0, |r| r.wall_seconds);
        let previous: Option<Summary> = std::fs::read_to_string(&summary_path)
            .ok()
            .and_then(|t| serde_json::from_str(&t).ok());
        let init = previous
            .and_then(|s| s.init_draws.zip(s.init_filter_steps))
            .map(|(draws, steps)| InitReport { draws, steps });
        let mut agent = Agent::new(
            loaded.policy.train(),
            loaded.value.train(),
            cfg.optimizer,
            cfg.alpha_theta,
            cfg.alpha_w,
            &device,
        );
        if let Some(state) = loaded.optimizers {
            // Burn restores optimiser state on its default device: make that the run's backend.
            std::env::set_var("BURN_DEVICE", cfg.backend.name());
            agent.restore_optimizers(state)?;
        }
        (agent, init, log)
    } else {
        let (policy, value, init) = crate::init_filter::initial_modules(cfg, &spec, &device)?;
        let agent = Agent::new(policy, value, cfg.optimizer, cfg.alpha_theta, cfg.alpha_w, &device);
        let log =
            EpisodeLog::create(&episodes_path).with_context(|| format!("cannot write {}", episodes_path.display()))?;
        (agent, init, log)
    };
    let wall = |p: &Progress| p.wall_before + started.elapsed().as_secs_f64();
    write_json_atomic(
        &summary_path,
        &progress.summary(cfg, RunStatus::Running, None, &init, wall(&progress)),
    )
    .context("cannot write summary.json")?;

    let mut learner: Box<dyn Learner<AnyPolicy, AnyValue>> = match cfg.algo {
        Algo::Reinforce => Box::new(cfg.reinforce()),
        Algo::ActorCritic => Box::new(cfg.actor_critic()),
    };
    let mut env = cfg.env.make(cfg.max_steps);
    let bar = crate::progress::Progress::new(cfg.episodes as u64, session.quiet);
    let encode = |agent: &Agent<AnyPolicy, AnyValue>, episodes: usize| -> Result<Vec<u8>> {
        let meta = CheckpointMeta::new(cfg, &spec, episodes);
        Ok(checkpoint::encode(
            &meta,
            agent.policy(),
            agent.value(),
            Some(&agent.optimizer_state()?),
        )?)
    };
    // The parameters after the last finite episode, encoded, so divergence never loses them.
    let mut last_good = encode(&agent, progress.returns.len())?;
    let mut diverged_at = None;
    let mut interrupted = false;

    let first = progress.returns.len();
    for e in first..cfg.episodes {
        if STOP.load(Ordering::SeqCst) || session.pause_after.is_some_and(|n| e - first >= n) {
            interrupted = true;
            break;
        }
        let mut episode_rng = rng::stream(cfg.seed, Stream::Episode, e as u64);
        let stats: EpisodeStats = learner.episode(&mut agent, env.as_mut(), &mut episode_rng);
        let improved = progress.push(stats.episode_return, stats.length, threshold);
        let episode = e + 1;
        log.append(&EpisodeRow::new(episode, &stats, progress.total_steps, wall(&progress)))
            .with_context(|| format!("cannot write {}", episodes_path.display()))?;
        if stats.diverged || !agent.is_finite() {
            diverged_at = Some(episode);
            bar.println(&format!(
                "run diverged at episode {episode} (NaN or infinite values) with alpha_theta={} alpha_w={}; the last good parameters are kept",
                cfg.alpha_theta, cfg.alpha_w
            ));
            break;
        }
        last_good = encode(&agent, episode)?;
        if improved {
            write_atomic(&out.join(BEST_CHECKPOINT_FILE), &last_good).context("cannot write the best checkpoint")?;
        }
        bar.episode(
            episode,
            stats.episode_return,
            trailing_mean(&progress.returns, 100),
            progress.total_steps,
            wall(&progress),
        );
    }
    bar.finish();
    write_atomic(&out.join(CHECKPOINT_FILE), &last_good).context("cannot write the checkpoint")?;
    let status = match (diverged_at, interrupted) {
        (Some(_), _) => RunStatus::Diverged,
        (None, true) => RunStatus::Interrupted,
        (None, false) => RunStatus::Complete,
    };
    let mut summary = progress.summary(cfg, status, diverged_at, &init, wall(&progress));
    summary.seconds_acting = agent.timing.act.as_secs_f64();
    summary.seconds_forward_backward = agent.timing.forward_backward.as_secs_f64();
    summary.seconds_optimizer = agent.timing.optimizer.as_secs_f64();
    write_json_atomic(&summary_path, &summary).context("cannot write summary.json")?;
    Ok(summary)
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
