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

#[derive(Clone, Debug)]
pub struct EvalOptions {
    pub episodes: usize,
    pub greedy: bool,
    pub seed: u64,
    /// Episode cap; the one the policy was trained with when `None`.
    pub max_steps: Option<usize>,
    pub backend: Backend,
}

#[derive(Clone, Debug)]
pub struct Evaluation {
    pub env: EnvKind,
    pub max_steps: usize,
    pub returns: Vec<f64>,
    pub lengths: Vec<usize>,
    pub mean: f64,
    pub std: f64,
    pub solved_threshold: f64,
    pub checkpoint: PathBuf,
}

impl Evaluation {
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
    if !file.exists() {
        crate::bail_usage!(
            "no checkpoint at {} (give a run folder or a .pgrad file)",
            file.display()
        );
    }
    Ok(file)
}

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
