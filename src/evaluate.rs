//! Run a saved policy without learning.

use crate::backend::{in_pool, Backend};
use crate::env::EnvKind;
use crate::learn::rollout::{rollout, Actor};
use crate::learn::Behaviour;
use crate::rng::{self, Stream};
use crate::run::checkpoint;
use crate::stats::mean_std;
use anyhow::{Context, Result};
use std::path::{Path, PathBuf};

/// How [`evaluate`] runs a saved policy.
#[derive(Clone, Debug)]
pub struct EvalOptions {
    /// Episodes to run.
    pub episodes: usize,
    /// Take the most probable action (the mean of a Gaussian) instead of sampling π.
    pub greedy: bool,
    /// The seed of the evaluation episodes' own streams (not the training run's).
    pub seed: u64,
    /// Episode cap; the one the policy was trained with when `None`.
    pub max_steps: Option<usize>,
    /// The Burn backend to run the policy on.
    pub backend: Backend,
}

impl Default for EvalOptions {
    /// `pgrad evaluate`'s defaults: 20 greedy episodes, seed 0, the training cap, ndarray.
    fn default() -> Self {
        EvalOptions {
            episodes: 20,
            greedy: true,
            seed: 0,
            max_steps: None,
            backend: Backend::default(),
        }
    }
}

/// What [`evaluate`] saw.
#[derive(Clone, Debug)]
pub struct Evaluation {
    /// The environment the checkpoint was trained on.
    pub env: EnvKind,
    /// The episode cap used.
    pub max_steps: usize,
    /// Each episode's return and length, in order.
    pub returns: Vec<f64>,
    pub lengths: Vec<usize>,
    /// The mean and population standard deviation of the returns.
    pub mean: f64,
    pub std: f64,
    /// The environment's solved threshold under `max_steps`.
    pub solved_threshold: f64,
    /// The checkpoint file evaluated.
    pub checkpoint: PathBuf,
}

impl Evaluation {
    /// The mean return reached the solved threshold.
    pub fn solved(&self) -> bool {
        self.mean >= self.solved_threshold
    }

    /// `episode,return,length`, one row per episode, written whole or not at all.
    pub fn write_csv(&self, path: &Path) -> Result<()> {
        let mut text = String::from("episode,return,length\n");
        for (i, (r, l)) in self.returns.iter().zip(&self.lengths).enumerate() {
            text.push_str(&format!("{},{r},{l}\n", i + 1));
        }
        crate::run::fsio::write_atomic(path, text.as_bytes())
            .with_context(|| format!("cannot write {}", path.display()))
    }
}

/// The checkpoint file `path` names: a `.pgrad` file, or a run folder's last checkpoint.
pub fn checkpoint_file(path: &Path) -> Result<PathBuf> {
    let file = if path.is_dir() {
        path.join(crate::run::CHECKPOINT_FILE)
    } else {
        path.to_path_buf()
    };
    if !file.exists() && path.join(crate::run::SWEEP_FILE).exists() {
        crate::bail_usage!(
            "{} is a sweep folder: its runs are under {} (give one of them, or a .pgrad file)",
            path.display(),
            path.join("runs").display()
        );
    }
    if !file.exists() {
        crate::bail_usage!(
            "no checkpoint at {} (give a run folder or a .pgrad file)",
            file.display()
        );
    }
    Ok(file)
}

/// Run the policy saved at `path` (a `.pgrad` file or a run folder, whose `checkpoint.pgrad` is
/// used) without learning. A checkpoint of a registered environment reads only in a program
/// that has registered it.
pub fn evaluate(path: &Path, opts: &EvalOptions) -> Result<Evaluation> {
    let file = checkpoint_file(path)?;
    let opts = opts.clone();
    in_pool(move || {
        let device = opts.backend.device();
        let loaded = checkpoint::load(&file, &device)?;
        let cfg = &loaded.meta.config;
        let max_steps = opts.max_steps.unwrap_or(cfg.max_steps);
        let mut env = cfg.env.make(max_steps);
        let spec = &loaded.meta.model;
        if spec.obs_dim != env.observation_dim() || spec.n_actions != env.n_actions() {
            crate::bail_usage!("{} was saved for another environment", file.display());
        }
        let behaviour = Behaviour {
            confidence_threshold: None,
            greedy: opts.greedy,
        };
        let mut actor = Actor::new(&loaded.policy, spec.distribution).normalized(loaded.meta.normalization.as_ref());
        let mut returns = Vec::with_capacity(opts.episodes);
        let mut lengths = Vec::with_capacity(opts.episodes);
        for e in 0..opts.episodes {
            let mut rng = rng::stream(opts.seed, Stream::Evaluation, e as u64);
            env.reset(&mut rng);
            returns.push(rollout(env.as_mut(), &mut actor, behaviour, &mut rng, |_, _, _, _| {}));
            lengths.push(env.elapsed_steps());
        }
        let (mean, std) = mean_std(&returns);
        Ok(Evaluation {
            env: cfg.env,
            max_steps,
            returns,
            lengths,
            mean,
            std,
            solved_threshold: cfg.env.solved_threshold(max_steps),
            checkpoint: file.clone(),
        })
    })
    .with_context(|| format!("cannot evaluate {}", path.display()))
}
