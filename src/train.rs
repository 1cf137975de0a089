//! The run loop: episodes, records, progress, divergence, checkpoints.

use crate::backend::in_pool;
use crate::config::{Algo, RunConfig};
use crate::learn::{Agent, EpisodeStats, Learner};
use crate::param::{AnyPolicy, AnyValue};
use crate::rng::{self, Stream};
use crate::run::checkpoint::{self, CheckpointMeta};
use crate::run::fsio::{write_atomic, write_json_atomic};
use crate::run::record::{mean_std, trailing_mean, EpisodeLog, EpisodeRow, RunStatus, Summary};
use crate::run::{BEST_CHECKPOINT_FILE, CHECKPOINT_FILE, CONFIG_FILE, EPISODES_FILE, SUMMARY_FILE};
use anyhow::{bail, Context, Result};
use std::path::Path;
use std::time::Instant;

/// How a run reports progress while it trains.
#[derive(Clone, Copy, Debug, Default)]
pub struct Reporting {
    /// Nothing on stderr but errors.
    pub quiet: bool,
}

/// Train `cfg` into the run folder `out` (created; must not hold another run unless `force`).
pub fn train(cfg: &RunConfig, out: &Path, force: bool, reporting: Reporting) -> Result<Summary> {
    cfg.validate()?;
    prepare_run_dir(out, force)?;
    write_json_atomic(&out.join(CONFIG_FILE), cfg)
        .with_context(|| format!("cannot write {}", out.join(CONFIG_FILE).display()))?;
    let cfg = cfg.clone();
    let out = out.to_path_buf();
    in_pool(move || run(&cfg, &out, reporting))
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
        for f in [
            CONFIG_FILE,
            EPISODES_FILE,
            SUMMARY_FILE,
            CHECKPOINT_FILE,
            BEST_CHECKPOINT_FILE,
        ] {
            let _ = std::fs::remove_file(out.join(f));
        }
    }
    std::fs::create_dir_all(out).with_context(|| format!("cannot create run folder {}", out.display()))?;
    Ok(())
}

fn run(cfg: &RunConfig, out: &Path, reporting: Reporting) -> Result<Summary> {
    let started = Instant::now();
    let device = cfg.backend.train_device();
    let spec = cfg.model_spec();
    let (policy, value, init) = crate::init_filter::initial_modules(cfg, &spec, &device)?;
    let mut agent = Agent::new(policy, value, cfg.optimizer, cfg.alpha_theta, cfg.alpha_w, &device);
    let mut learner: Box<dyn Learner<AnyPolicy, AnyValue>> = match cfg.algo {
        Algo::Reinforce => Box::new(cfg.reinforce()),
        Algo::ActorCritic => Box::new(cfg.actor_critic()),
    };
    let mut env = cfg.env.make(cfg.max_steps);
    let threshold = cfg.env.solved_threshold(cfg.max_steps);

    let episodes_path = out.join(EPISODES_FILE);
    let mut log =
        EpisodeLog::create(&episodes_path).with_context(|| format!("cannot write {}", episodes_path.display()))?;
    let progress = crate::progress::Progress::new(cfg.episodes as u64, reporting.quiet);

    let mut returns = Vec::with_capacity(cfg.episodes);
    let mut total_steps = 0u64;
    let mut solved_at = None;
    let mut best: Option<(f64, usize)> = None;
    let mut diverged_at = None;
    // The parameters after the last finite episode, encoded, so divergence never loses them.
    let mut last_good = checkpoint::encode(&CheckpointMeta::new(cfg, &spec, 0), agent.policy(), agent.value())?;

    for e in 0..cfg.episodes {
        let mut episode_rng = rng::stream(cfg.seed, Stream::Episode, e as u64);
        let stats: EpisodeStats = learner.episode(&mut agent, env.as_mut(), &mut episode_rng);
        total_steps += stats.length as u64;
        returns.push(stats.episode_return);
        let episode = e + 1;
        log.append(&EpisodeRow::new(
            episode,
            &stats,
            total_steps,
            started.elapsed().as_secs_f64(),
        ))
        .with_context(|| format!("cannot write {}", episodes_path.display()))?;
        if stats.diverged || !agent.is_finite() {
            diverged_at = Some(episode);
            progress.println(&format!(
                "run diverged at episode {episode} (NaN or infinite values) with alpha_theta={} alpha_w={}; the last good parameters are kept",
                cfg.alpha_theta, cfg.alpha_w
            ));
            break;
        }
        let meta = || CheckpointMeta::new(cfg, &spec, episode);
        last_good = checkpoint::encode(&meta(), agent.policy(), agent.value())?;
        let trailing = trailing_mean(&returns, 100);
        if let Some(m) = trailing {
            if solved_at.is_none() && m >= threshold {
                solved_at = Some(episode);
            }
            if best.is_none_or(|(b, _)| m > b) {
                best = Some((m, episode));
                write_atomic(&out.join(BEST_CHECKPOINT_FILE), &last_good)
                    .context("cannot write the best checkpoint")?;
            }
        }
        progress.episode(
            episode,
            stats.episode_return,
            trailing,
            total_steps,
            started.elapsed().as_secs_f64(),
        );
    }
    progress.finish();
    write_atomic(&out.join(CHECKPOINT_FILE), &last_good).context("cannot write the checkpoint")?;

    let (mean_return, std_return) = mean_std(&returns);
    let wall = started.elapsed().as_secs_f64();
    let tail = &returns[returns.len().saturating_sub(100)..];
    let summary = Summary {
        status: if diverged_at.is_some() {
            RunStatus::Diverged
        } else {
            RunStatus::Complete
        },
        episodes: returns.len(),
        mean_return,
        std_return,
        last100_mean: tail.iter().sum::<f64>() / tail.len().max(1) as f64,
        solved_threshold: threshold,
        solved_at_episode: solved_at,
        best100_mean: best.map(|b| b.0),
        best100_episode: best.map(|b| b.1),
        diverged_at_episode: diverged_at,
        alpha_theta: cfg.alpha_theta,
        alpha_w: cfg.alpha_w,
        total_steps,
        wall_seconds: wall,
        steps_per_second: total_steps as f64 / wall.max(1e-9),
        pgrad_version: env!("CARGO_PKG_VERSION").into(),
        init_draws: init.as_ref().map(|r| r.draws),
        init_filter_steps: init.as_ref().map(|r| r.steps),
    };
    write_json_atomic(&out.join(SUMMARY_FILE), &summary).context("cannot write summary.json")?;
    Ok(summary)
}

/// The end-of-run paragraph.
pub fn describe(summary: &Summary, out: &Path) -> String {
    let solved = match summary.solved_at_episode {
        Some(e) => format!("solved at episode {e} (last-100 mean ≥ {})", summary.solved_threshold),
        None => format!("not solved (threshold: last-100 mean ≥ {})", summary.solved_threshold),
    };
    let diverged = match summary.diverged_at_episode {
        Some(e) => format!(" DIVERGED at episode {e}."),
        None => String::new(),
    };
    format!(
        "{} episodes: return {:.2} ± {:.2} (mean ± std over all episodes), last-100 mean {:.2}; {}.{} \
         {} steps in {:.1} s ({:.0} steps/s). Run folder: {}",
        summary.episodes,
        summary.mean_return,
        summary.std_return,
        summary.last100_mean,
        solved,
        diverged,
        summary.total_steps,
        summary.wall_seconds,
        summary.steps_per_second,
        out.display()
    )
}
