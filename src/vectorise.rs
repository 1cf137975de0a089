//! `sweep --vectorise K`: the seeds of one configuration trained in lock-step as one batched
//! model ([`crate::learn::batch`]), each into its own run folder.
//!
//! A run inside a batch writes the same `episodes.csv` (wall clock aside), `summary.json` and
//! checkpoints as the same seed trained alone, and an interrupted one resumes alone with
//! `train --resume`: nothing but speed depends on the batch.

use crate::backend::in_pool;
use crate::config::{Algo, RunConfig};
use crate::learn::batch::{lockstep, BatchActorCritic, BatchAgent, BatchLearner, BatchReinforce, Lane, Next};
use crate::learn::{Agent, OptimizerKind};
use crate::param::{AnyPolicy, AnyValue};
use crate::run::fsio::write_json_atomic;
use crate::run::record::Summary;
use crate::run::CONFIG_FILE;
use crate::train::{prepare_run_dir, remove_if_unstarted, Kept, Recorded, Recorder, STOP};
use anyhow::{bail, Context, Result};
use burn::prelude::Device;
use std::path::{Path, PathBuf};
use std::sync::atomic::Ordering;
use std::time::Instant;

/// Largest batch `--vectorise` accepts.
pub const MAX_VECTORISE: usize = 1024;

/// Why `cfg` cannot be trained in a batch of `k`, if it cannot.
pub fn check(cfg: &RunConfig, k: usize) -> Result<()> {
    if k == 0 || k > MAX_VECTORISE {
        bail!("--vectorise must be between 1 and {MAX_VECTORISE}, got {k}");
    }
    if k > 1 && cfg.optimizer != OptimizerKind::Sgd {
        bail!("--vectorise needs --optimizer sgd: Adam's step counter is per tensor, not per run");
    }
    Ok(())
}

/// The part of a config a batch shares: everything but the seed.
pub fn batch_key(cfg: &RunConfig) -> String {
    serde_json::to_string(&RunConfig { seed: 0, ..cfg.clone() }).unwrap_or_default()
}

/// Train `cfgs` (equal but for their seeds) into `dirs` (replacing what they hold), one result per
/// run in the same order.
pub fn train_group(cfgs: &[RunConfig], dirs: &[PathBuf]) -> Vec<Result<Summary>> {
    in_pool(|| group(cfgs, dirs))
}

/// Validate, write the config, draw the initial parameters and open the records of one run.
fn start(cfg: &RunConfig, dir: &Path, device: &Device, started: Instant) -> Result<(AnyPolicy, AnyValue, Recorder)> {
    cfg.validate()?;
    prepare_run_dir(dir, true)?;
    write_json_atomic(&dir.join(CONFIG_FILE), cfg)
        .with_context(|| format!("cannot write {}", dir.join(CONFIG_FILE).display()))?;
    let spec = cfg.model_spec();
    let (policy, value, init) = crate::init_filter::initial_modules(cfg, &spec, device)?;
    let initial = Kept::Modules {
        policy: policy.clone(),
        value: value.clone(),
        optimizers: Agent::<AnyPolicy, AnyValue>::sgd_state()?,
        episodes: 0,
    };
    let recorder = Recorder::create(cfg, dir, init, initial, started, &[])?;
    Ok((policy, value, recorder))
}

fn group(cfgs: &[RunConfig], dirs: &[PathBuf]) -> Vec<Result<Summary>> {
    let started = Instant::now();
    let mut results: Vec<Option<Result<Summary>>> = (0..cfgs.len()).map(|_| None).collect();
    let Some(first) = cfgs.first() else {
        return Vec::new();
    };
    if let Some(other) = cfgs.iter().find(|c| batch_key(c) != batch_key(first)) {
        let e = anyhow::anyhow!(
            "a batch holds one configuration; seed {} differs in more than its seed",
            other.seed
        );
        return cfgs.iter().map(|_| Err(anyhow::anyhow!("{e}"))).collect();
    }
    let device = first.backend.train_device();
    let (mut policies, mut values, mut lanes) = (Vec::new(), Vec::new(), Vec::new());
    let mut recorders: Vec<Option<Recorder>> = (0..cfgs.len()).map(|_| None).collect();
    for (i, (cfg, dir)) in cfgs.iter().zip(dirs).enumerate() {
        match start(cfg, dir, &device, started) {
            Ok((policy, value, recorder)) => {
                policies.push(policy);
                values.push(value);
                lanes.push(Lane::new(i, cfg.seed, 0, cfg.env.make(cfg.max_steps)));
                recorders[i] = Some(recorder);
            }
            Err(e) => {
                remove_if_unstarted(dir);
                results[i] = Some(Err(e));
            }
        }
    }
    if !lanes.is_empty() {
        let k = lanes.len();
        let mut agent = BatchAgent::new(&policies, &values, first.alpha_theta, first.alpha_w, &device);
        drop((policies, values));
        let mut learner: Box<dyn BatchLearner> = match first.algo {
            Algo::Reinforce => Box::new(BatchReinforce(first.reinforce())),
            Algo::ActorCritic => Box::new(BatchActorCritic(first.actor_critic())),
        };
        lockstep(
            learner.as_mut(),
            &mut agent,
            lanes,
            |lane, stats, snapshot, position| {
                let id = lane.id;
                let recorder = recorders[id].as_mut().expect("a lane has its recorder until it leaves");
                let params = snapshot.lane(position);
                let recorded = recorder.episode(stats, params.finite, |episodes| {
                    Ok(Kept::Host {
                        policy: params.policy,
                        value: params.value,
                        episodes,
                    })
                });
                let interrupted = match recorded {
                    Err(e) => {
                        results[id] = Some(Err(e));
                        recorders[id] = None;
                        return Next::Leave;
                    }
                    Ok(Recorded::Diverged) => false,
                    Ok(Recorded::Continue) if lane.episode == first.episodes => false,
                    Ok(Recorded::Continue) if STOP.load(Ordering::SeqCst) => true,
                    Ok(Recorded::Continue) => return Next::Continue,
                };
                let recorder = recorders[id].take().expect("present");
                results[id] = Some(recorder.finish(interrupted, snapshot.timing(), Some(k)));
                Next::Leave
            },
        );
    }
    results
        .into_iter()
        .map(|r| r.unwrap_or_else(|| Err(anyhow::anyhow!("the run did not finish"))))
        .collect()
}
