//! The run loop over lanes: a run alone is a batch of one. Episodes, records, progress,
//! divergence, checkpoints, interruption and resume.

mod describe;
mod init_filter;

use crate::backend::in_pool;
use crate::bail_usage;
use crate::config::{Budget, RunConfig};
use crate::env::VecEnv;
use crate::learn::{lockstep, Agent, Event, Lane, LaneParams, Next, OptimizerState, RolloutState, SB3_ADAM_EPSILON};
use crate::param::{AnyPolicy, AnyValue};
use crate::run::checkpoint::{self, RolloutResume};
use crate::run::fsio::write_json_atomic;
use crate::run::record::{read_episode_prefix, read_update_prefix, InitReport, RunStatus, Summary};
use crate::run::{
    prepare_run_dir, read_config, read_summary, remove_if_unstarted, Counts, Kept, Outputs, Recorded, Recorder,
    CHECKPOINT_FILE, CONFIG_FILE, EPISODES_FILE, UPDATES_FILE,
};
use anyhow::{bail, Context, Result};
use burn::module::Module;
use burn::prelude::Device;
pub use describe::describe;
use std::path::{Path, PathBuf};
use std::time::Instant;

pub use init_filter::initial_modules;

/// How this session of a run behaves (nothing here changes its results).
#[derive(Clone, Copy, Debug, Default)]
pub struct Session {
    /// Nothing on stderr but errors.
    pub quiet: bool,
    /// Stop after this many episodes of this session, exactly as if interrupted (for schedulers
    /// that grant time slots; continue with `--resume`).
    pub pause_after: Option<usize>,
    /// Periodic checkpoints, and the TensorBoard log.
    pub outputs: Outputs,
}

/// Train `cfg` into the run folder `out` (created; must not hold another run unless `force`).
pub fn train(cfg: &RunConfig, out: &Path, force: bool, session: Session) -> Result<Summary> {
    cfg.validate()?;
    prepare_run_dir(out, force)?;
    let cfg = cfg.clone();
    let dir = out.to_path_buf();
    let mut results = in_pool(move || {
        let started = Instant::now();
        let device = cfg.backend.train_device();
        let prepared = fresh(&cfg, &dir, &device, started, session.outputs);
        train_lanes(vec![prepared], session, false)
    });
    let result = results
        .pop()
        .unwrap_or_else(|| Err(anyhow::anyhow!("the run did not start")));
    if result.is_err() {
        remove_if_unstarted(out);
    }
    result
}

/// Continue the interrupted run in `out` exactly where it stopped: the records and parameters
/// of the resumed run equal those of a run that was never interrupted. A run killed outright
/// (its summary still says `running`) continues from its last periodic checkpoint, the rows
/// after it dropped; one killed before its first checkpoint starts again from its config.
pub fn resume(out: &Path, session: Session) -> Result<Summary> {
    let cfg = read_config(out).with_context(|| format!("{} holds no run to resume", out.display()))?;
    cfg.validate()?;
    let killed = match crate::run::status(out) {
        Some(RunStatus::Interrupted) => false,
        Some(RunStatus::Running) => true,
        Some(RunStatus::Complete) => bail_usage!("{} is complete: nothing to resume", out.display()),
        Some(RunStatus::Diverged) => bail_usage!("{} diverged: resuming would diverge again", out.display()),
        None => bail_usage!(
            "{} has no readable summary.json: train it again with --force",
            out.display()
        ),
    };
    let from_start = killed && !out.join(CHECKPOINT_FILE).exists();
    if from_start {
        prepare_run_dir(out, true)?;
    }
    let out = out.to_path_buf();
    let mut results = in_pool(move || {
        let started = Instant::now();
        let device = cfg.backend.train_device();
        let prepared = if from_start {
            fresh(&cfg, &out, &device, started, session.outputs)
        } else {
            resumed(&cfg, &out, &device, started, session.outputs)
        };
        train_lanes(vec![prepared], session, false)
    });
    results
        .pop()
        .unwrap_or_else(|| Err(anyhow::anyhow!("the run did not start")))
}

/// Train fresh runs `cfgs` into `dirs` (replacing what they hold) as the lanes of one batch, one
/// result per run in the same order. Their parameters must have one shape (see
/// [`RunConfig::batch_key`]); each lane's records equal those of its run alone.
pub fn train_batch(cfgs: &[RunConfig], dirs: &[PathBuf], outputs: Outputs) -> Vec<Result<Summary>> {
    in_pool(|| {
        let started = Instant::now();
        let Some(first) = cfgs.first() else {
            return Vec::new();
        };
        if let Some(other) = cfgs.iter().find(|c| c.batch_key() != first.batch_key()) {
            let e = format!(
                "one batch holds runs of one parameter shape; seed {} differs in more than its step sizes, γ, threshold and seed",
                other.seed
            );
            return cfgs.iter().map(|_| Err(crate::error::usage(&e))).collect();
        }
        let device = first.backend.train_device();
        let prepared = cfgs
            .iter()
            .zip(dirs)
            .map(|(cfg, dir)| {
                cfg.validate()?;
                prepare_run_dir(dir, true)?;
                fresh(cfg, dir, &device, started, outputs).inspect_err(|_| remove_if_unstarted(dir))
            })
            .collect();
        let quiet = Session {
            quiet: true,
            pause_after: None,
            outputs,
        };
        train_lanes(prepared, quiet, true)
    })
}

/// A run ready to train: its config, initial parameters and open records.
struct Prepared {
    cfg: RunConfig,
    policy: AnyPolicy,
    value: AnyValue,
    /// Optimiser state to restore (a resumed run).
    optimizers: Option<OptimizerState>,
    /// The N environments of a rollout run, reset into their first episodes (or as a resumed
    /// run left them), and a resumed rollout run's learner state.
    vector: Option<VecEnv>,
    rollout_state: Option<RolloutState>,
    recorder: Recorder,
}

/// The environments of a rollout run, as it starts.
fn vector_of(cfg: &RunConfig) -> Option<VecEnv> {
    let rollout = cfg.rollout()?;
    let envs = (0..rollout.envs).map(|_| cfg.env.make(cfg.max_steps)).collect();
    let vector = VecEnv::new(envs, cfg.seed);
    Some(if rollout.normalize {
        vector.normalized(cfg.gamma)
    } else {
        vector
    })
}

/// Write the config, draw the initial parameters and open the records of a new run.
fn fresh(cfg: &RunConfig, dir: &Path, device: &Device, started: Instant, outputs: Outputs) -> Result<Prepared> {
    write_json_atomic(&dir.join(CONFIG_FILE), cfg)
        .with_context(|| format!("cannot write {}", dir.join(CONFIG_FILE).display()))?;
    let spec = cfg.model_spec();
    let (policy, value, init) = initial_modules(cfg, &spec, device)?;
    let optimizers = OptimizerState::fresh(cfg.optimizer, &policy, &value)?;
    let vector = vector_of(cfg);
    let initial = Kept::Params {
        params: crate::learn::LaneParams::Modules {
            policy: policy.clone(),
            value: value.clone(),
            optimizers,
        },
        episodes: 0,
        normalization: vector.as_ref().and_then(VecEnv::normalization).cloned(),
        resume: None,
    };
    let recorder = Recorder::create(cfg, dir, init, initial, started, (&[], &[]), outputs)?;
    Ok(Prepared {
        cfg: cfg.clone(),
        policy,
        value,
        optimizers: None,
        vector,
        rollout_state: None,
        recorder,
    })
}

/// The parameters, optimiser state and records of an interrupted run, exactly as they were at
/// its checkpoint; every later episode draws from its own (seed, episode) stream, and a rollout
/// run's environments and episodes in progress are as they were.
fn resumed(cfg: &RunConfig, out: &Path, device: &Device, started: Instant, outputs: Outputs) -> Result<Prepared> {
    let checkpoint_path = out.join(CHECKPOINT_FILE);
    let episodes_path = out.join(EPISODES_FILE);
    let initial =
        std::fs::read(&checkpoint_path).with_context(|| format!("cannot read {}", checkpoint_path.display()))?;
    let loaded = checkpoint::load(&checkpoint_path, device)?;
    let done = loaded.meta.episodes_trained;
    // A kill can cut the last row short: only the checkpoint's rows are read.
    let rows = read_episode_prefix(&episodes_path, done)
        .with_context(|| format!("cannot read {}", episodes_path.display()))?;
    if rows.len() < done {
        bail!(
            "{} has {} rows but the checkpoint is at episode {done}",
            episodes_path.display(),
            rows.len()
        );
    }
    let init = read_summary(out)
        .and_then(|s| s.init_draws.zip(s.init_filter_steps))
        .map(|(draws, steps)| InitReport { draws, steps });
    let (mut vector, mut rollout_state, mut updates) = (None, None, Vec::new());
    if let Some(rollout) = cfg.rollout() {
        let Some(resume) = loaded.rollout else {
            bail_usage!(
                "{} holds no rollout state to resume from: train it again with --force",
                checkpoint_path.display()
            );
        };
        let updates_path = out.join(UPDATES_FILE);
        updates = read_update_prefix(&updates_path, resume.updates)
            .with_context(|| format!("cannot read {}", updates_path.display()))?;
        if updates.len() < resume.updates {
            bail!(
                "{} has {} rows but the checkpoint is at update {}",
                updates_path.display(),
                updates.len(),
                resume.updates
            );
        }
        let envs = (0..rollout.envs).map(|_| cfg.env.make(cfg.max_steps)).collect();
        vector = Some(
            VecEnv::restore(envs, cfg.seed, resume.vector)
                .map_err(|e| anyhow::anyhow!("{}: {e}", checkpoint_path.display()))?,
        );
        rollout_state = Some(resume.lane);
    }
    let recorder = Recorder::create(
        cfg,
        out,
        init,
        Kept::Encoded(initial),
        started,
        (&rows, &updates),
        outputs,
    )?;
    Ok(Prepared {
        cfg: cfg.clone(),
        policy: loaded.policy.train(),
        value: loaded.value.train(),
        optimizers: loaded.optimizers,
        vector,
        rollout_state,
        recorder,
    })
}

/// Train prepared runs as the lanes of one batch (one run: a run alone, with a progress bar
/// unless quiet), one result per run in order. The summaries of a `batch`'s runs record its size.
fn train_lanes(prepared: Vec<Result<Prepared>>, session: Session, batch: bool) -> Vec<Result<Summary>> {
    let n = prepared.len();
    let mut results: Vec<Option<Result<Summary>>> = (0..n).map(|_| None).collect();
    let mut cfgs: Vec<Option<RunConfig>> = vec![None; n];
    let mut recorders: Vec<Option<Recorder>> = (0..n).map(|_| None).collect();
    let (mut policies, mut values, mut alpha_theta, mut alpha_w) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut lanes = Vec::new();
    // A resumed run's optimiser state (a resumed run trains alone).
    let mut restore = None;
    for (i, p) in prepared.into_iter().enumerate() {
        let p = match p {
            Ok(p) => p,
            Err(e) => {
                results[i] = Some(Err(e));
                continue;
            }
        };
        let cfg = &p.cfg;
        let spent = match cfg.budget() {
            Budget::Episodes(total) => p.recorder.episodes() >= total,
            // A rollout run's last update may have been written but not its end.
            Budget::Timesteps(total) => cfg.rollout().is_none() && p.recorder.total_steps() >= total,
        };
        if spent {
            // Killed while it wrote its last files: every episode is done, only the end is left.
            results[i] = Some(p.recorder.finish(false, Default::default(), None));
            continue;
        }
        let cosine_period = cfg.study.cosine_lr.then_some(cfg.episodes.unwrap_or_default() as u64);
        let mut lane = Lane::new(
            i,
            cfg.seed,
            p.recorder.episodes(),
            cfg.env.make(cfg.max_steps),
            cfg.gamma,
            cfg.behaviour(),
        )
        .with_steps(p.recorder.total_steps(), cosine_period);
        if let Some(vector) = p.vector {
            lane = lane.with_vector(vector, cfg.timesteps.unwrap_or_default());
        }
        if let Some(state) = p.rollout_state {
            lane = lane.with_rollout_state(state);
        }
        lanes.push(lane);
        policies.push(p.policy);
        values.push(p.value);
        alpha_theta.push(cfg.alpha_theta);
        // Without a value its optimiser has nothing to step.
        alpha_w.push(cfg.alpha_w().unwrap_or(0.0));
        restore = p.optimizers;
        recorders[i] = Some(p.recorder);
        cfgs[i] = Some(p.cfg);
    }
    let Some(cfg) = lanes.first().and_then(|l| cfgs[l.id].clone()) else {
        return finished(results);
    };
    let device = cfg.backend.train_device();
    let mut agent = Agent::new(
        policies,
        values,
        cfg.policy_form(),
        cfg.optimizer,
        alpha_theta,
        alpha_w,
        &device,
    )
    .with_study(cfg.study.code());
    if let Some(rollout) = cfg.rollout() {
        // Stable-Baselines3's optimiser: its Adam ε, the gradient norm clipped.
        agent = agent.with_rollout_optimizer(cfg.optimizer, SB3_ADAM_EPSILON, Some(rollout.max_grad_norm));
    }
    if let Some(state) = restore {
        if let Err(e) = agent.restore_optimizers(cfg.optimizer, state) {
            for lane in &lanes {
                results[lane.id] = Some(Err(anyhow::anyhow!("{e:#}")));
            }
            return finished(results);
        }
    }
    let vectorised = batch.then_some(lanes.len());
    let quiet = session.quiet || lanes.len() > 1;
    let bar = match cfg.budget() {
        Budget::Episodes(total) => crate::progress::Progress::new(total as u64, "episodes", quiet),
        Budget::Timesteps(total) => crate::progress::Progress::new(total, "steps", quiet),
    };
    // Each lane's episodes before this session, and whether to stop after `done` of this one.
    let mut before = vec![0; n];
    for lane in &lanes {
        before[lane.id] = lane.episode;
    }
    let stop = |done: usize| crate::stop::requested() || session.pause_after.is_some_and(|n| done >= n);
    let lanes = if stop(0) {
        // Asked to stop before the first episode: nothing is trained.
        for lane in &lanes {
            let recorder = recorders[lane.id].take().expect("present");
            results[lane.id] = Some(recorder.finish(true, agent.timing, vectorised));
        }
        Vec::new()
    } else {
        lanes
    };
    lockstep(
        cfg.learner().as_mut(),
        &mut agent,
        lanes,
        |lane, event, snapshot, position| {
            let id = lane.id;
            let recorder = recorders[id].as_mut().expect("a lane has its recorder until it leaves");
            let budget = cfgs[id].as_ref().expect("live").budget();
            let recorded = match event {
                Event::Episode(stats) => {
                    snapshot
                        .lane(position)
                        .map_err(anyhow::Error::from)
                        .and_then(|(params, finite)| {
                            recorder.episode(stats, finite, |at| Ok(kept(lane, params, at, false)))
                        })
                }
                Event::Update(update) => recorder.update(lane.steps, update, |at| {
                    let (params, finite) = snapshot.lane(position)?;
                    Ok(finite.then(|| kept(lane, params, at, true)))
                }),
            };
            let interrupted = match recorded {
                Err(e) => {
                    results[id] = Some(Err(e));
                    recorders[id] = None;
                    return Next::Leave;
                }
                Ok(Recorded::Diverged) => {
                    bar.println(&recorder.divergence_message());
                    false
                }
                Ok(Recorded::Continue) => match (event, budget) {
                    (Event::Episode(stats), Budget::Episodes(total)) => {
                        bar.episode(
                            lane.episode as u64,
                            stats.episode_return,
                            recorder.last100(),
                            recorder.total_steps(),
                            recorder.wall(),
                        );
                        if lane.episode == total {
                            false
                        } else if stop(lane.episode - before[id]) {
                            true
                        } else {
                            return Next::Continue;
                        }
                    }
                    (Event::Episode(stats), Budget::Timesteps(total)) => {
                        let rollout = lane.vector.is_some();
                        bar.episode(
                            if rollout { lane.steps } else { recorder.total_steps() },
                            stats.episode_return,
                            recorder.last100(),
                            recorder.total_steps(),
                            recorder.wall(),
                        );
                        // A rollout run ends after an update; an episodic one after the episode
                        // in which its steps reach the budget.
                        if rollout {
                            return Next::Continue;
                        } else if recorder.total_steps() >= total {
                            false
                        } else if stop(lane.episode - before[id]) {
                            true
                        } else {
                            return Next::Continue;
                        }
                    }
                    // A rollout run ends after the update that spends its budget, with the
                    // parameters of that update.
                    (Event::Update(_), Budget::Timesteps(total)) => {
                        // A pause counts this session's episodes, and stops between rollouts.
                        let interrupted = if lane.steps >= total {
                            false
                        } else if stop(lane.episode - before[id]) {
                            true
                        } else {
                            return Next::Continue;
                        };
                        // An interrupted run keeps what it needs to resume.
                        let finals =
                            snapshot
                                .lane(position)
                                .map_err(anyhow::Error::from)
                                .and_then(|(params, finite)| {
                                    recorder.keep_final(finite, |at| Ok(kept(lane, params, at, interrupted)))
                                });
                        if let Err(e) = finals {
                            results[id] = Some(Err(e));
                            recorders[id] = None;
                            return Next::Leave;
                        }
                        interrupted
                    }
                    (Event::Update(_), Budget::Episodes(_)) => return Next::Continue,
                },
            };
            let recorder = recorders[id].take().expect("present");
            results[id] = Some(recorder.finish(interrupted, snapshot.timing(), vectorised));
            Next::Leave
        },
    );
    bar.finish();
    finished(results)
}

/// A lane's parameters as its records keep them, with a normalised lane's statistics and, to
/// `resume` from them (a rollout lane between rollouts), its environments and episodes.
fn kept(lane: &Lane, params: LaneParams, at: Counts, resume: bool) -> Kept {
    Kept::Params {
        params,
        episodes: at.episodes,
        normalization: lane.vector.as_ref().and_then(VecEnv::normalization).cloned(),
        resume: resume.then(|| RolloutResume {
            timesteps: lane.steps,
            updates: at.updates,
            lane: lane.rollout_state().expect("a rollout lane keeps its state").clone(),
            vector: lane.vector.as_ref().expect("a rollout lane has its vector").state(),
        }),
    }
}

fn finished(results: Vec<Option<Result<Summary>>>) -> Vec<Result<Summary>> {
    results
        .into_iter()
        .map(|r| r.unwrap_or_else(|| Err(anyhow::anyhow!("the run did not finish"))))
        .collect()
}

#[cfg(test)]
mod a2c_tests;
#[cfg(test)]
mod ppo_tests;
#[cfg(test)]
mod tests;
