//! `pgrad sweep`: a grid of runs, in parallel, each in its own one-thread pool.
//!
//! With `--jobs` above 1 each work item runs in a child process ([`crate::workers`]): Burn's
//! autodiff graph registry is one mutex-guarded map per process, and two training threads
//! sharing it ran 1.6–1.7× faster than one instead of 2× (two processes: 2×).
//!
//! A run's result depends only on its config and seed: inside a sweep it writes exactly the
//! `episodes.csv` it writes alone. Runs are ordered deterministically, so `--shard K/N` slices are
//! disjoint and together cover the grid, and a re-run skips every run whose folder is finished.

use crate::config::{parse_step_size, ParamKind, RunConfig};
use crate::run::fsio::write_json_atomic;
use crate::run::record::{RunStatus, Summary};
use crate::run::{CONFIG_FILE, SUMMARY_FILE};
use crate::train::{self, Session};
use anyhow::{bail, Context, Result};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

/// Largest number of runs one sweep may expand to.
pub const MAX_SWEEP_RUNS: usize = 10_000;

/// The axes of a sweep. Empty `hidden` means the base config's.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Grid {
    #[serde(default, deserialize_with = "step_sizes")]
    pub alpha_theta: Vec<f64>,
    #[serde(default, deserialize_with = "step_sizes")]
    pub alpha_w: Vec<f64>,
    #[serde(default)]
    pub fourier_order: Vec<usize>,
    #[serde(default)]
    pub hidden: Vec<usize>,
    #[serde(default, deserialize_with = "seed_list")]
    pub seeds: Vec<u64>,
}

#[derive(Deserialize)]
#[serde(untagged)]
enum NumberOrText {
    Number(f64),
    Text(String),
}

fn step_sizes<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Vec<f64>, D::Error> {
    let raw: Vec<NumberOrText> = Vec::deserialize(d)?;
    raw.into_iter()
        .map(|v| match v {
            NumberOrText::Number(x) => parse_step_size(&x.to_string()),
            NumberOrText::Text(s) => parse_step_size(&s),
        })
        .collect::<Result<_, _>>()
        .map_err(serde::de::Error::custom)
}

fn seed_list<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Vec<u64>, D::Error> {
    #[derive(Deserialize)]
    #[serde(untagged)]
    enum Seeds {
        List(Vec<u64>),
        Text(String),
    }
    match Seeds::deserialize(d)? {
        Seeds::List(v) => Ok(v),
        Seeds::Text(s) => parse_seeds(&s).map_err(serde::de::Error::custom),
    }
}

/// `0..5` (0 to 4), `3`, or comma-separated mixtures such as `0..3,7`.
pub fn parse_seeds(s: &str) -> Result<Vec<u64>, String> {
    let mut seeds = Vec::new();
    for part in s.split(',').map(str::trim).filter(|p| !p.is_empty()) {
        let bad = || format!("cannot read seeds {s:?}: use integers and ranges like 0..5");
        match part.split_once("..") {
            Some((a, b)) => {
                let (a, b): (u64, u64) = (
                    a.trim().parse().map_err(|_| bad())?,
                    b.trim().parse().map_err(|_| bad())?,
                );
                if b <= a {
                    return Err(format!("seed range {part:?} is empty (the end is exclusive)"));
                }
                if b - a > MAX_SWEEP_RUNS as u64 {
                    return Err(format!("seed range {part:?} has more than {MAX_SWEEP_RUNS} seeds"));
                }
                seeds.extend(a..b);
            }
            None => seeds.push(part.parse().map_err(|_| bad())?),
        }
    }
    if seeds.is_empty() {
        return Err("no seeds given".into());
    }
    Ok(seeds)
}

/// The K-th (1-based) of N slices.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    pub k: usize,
    pub n: usize,
}

pub fn parse_shard(s: &str) -> Result<Shard, String> {
    let (k, n) = s
        .split_once('/')
        .ok_or_else(|| format!("cannot read shard {s:?}: use K/N, e.g. 2/4"))?;
    let (k, n): (usize, usize) = (
        k.trim()
            .parse()
            .map_err(|_| format!("cannot read shard {s:?}: K must be an integer"))?,
        n.trim()
            .parse()
            .map_err(|_| format!("cannot read shard {s:?}: N must be an integer"))?,
    );
    if n == 0 || k == 0 || k > n {
        return Err(format!("shard {s:?}: need 1 ≤ K ≤ N"));
    }
    Ok(Shard { k, n })
}

/// Read a grid file (TOML, or JSON when it ends in .json).
pub fn read_grid(path: &Path) -> Result<Grid> {
    let text = std::fs::read_to_string(path).with_context(|| format!("cannot read grid file {}", path.display()))?;
    let grid = if path.extension().is_some_and(|e| e == "json") {
        serde_json::from_str(&text).with_context(|| format!("grid file {}", path.display()))?
    } else {
        toml::from_str(&text).with_context(|| format!("grid file {}", path.display()))?
    };
    Ok(grid)
}

/// What `sweep.json` records: the base config and the grid, fully resolved.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Sweep {
    pub base: RunConfig,
    pub grid: Grid,
}

impl Sweep {
    /// Every (config, seed), in a fixed order: M, then α_θ, α_w, hidden, and seed innermost.
    pub fn runs(&self) -> Vec<RunConfig> {
        let hidden = if self.grid.hidden.is_empty() {
            vec![self.base.hidden]
        } else {
            self.grid.hidden.clone()
        };
        let mut runs = Vec::new();
        for &m in &self.grid.fourier_order {
            for &at in &self.grid.alpha_theta {
                for &aw in &self.grid.alpha_w {
                    for &h in &hidden {
                        for &seed in &self.grid.seeds {
                            runs.push(RunConfig {
                                fourier_order: m,
                                alpha_theta: at,
                                alpha_w: aw,
                                hidden: h,
                                seed,
                                ..self.base.clone()
                            });
                        }
                    }
                }
            }
        }
        runs
    }

    pub fn validate(&self) -> Result<()> {
        let n = self.grid.fourier_order.len()
            * self.grid.alpha_theta.len()
            * self.grid.alpha_w.len()
            * self.grid.hidden.len().max(1)
            * self.grid.seeds.len();
        if n == 0 {
            bail!("the grid expands to no run (an axis is empty)");
        }
        if n > MAX_SWEEP_RUNS {
            bail!("the grid expands to {n} runs, more than the limit of {MAX_SWEEP_RUNS}");
        }
        let mut names = std::collections::HashSet::new();
        for cfg in self.runs() {
            cfg.validate()?;
            let name = run_name(&cfg);
            if !names.insert(name.clone()) {
                bail!("the grid holds the run {name} twice: a value is repeated on one of its axes");
            }
        }
        Ok(())
    }
}

/// The folder name of a run inside a sweep: the grid values that matter for it, and the seed.
pub fn run_name(cfg: &RunConfig) -> String {
    let mut parts = Vec::new();
    if cfg.value == ParamKind::Linear {
        parts.push(format!("M{}", cfg.fourier_order));
    }
    parts.push(format!("at{}", cfg.alpha_theta));
    parts.push(format!("aw{}", cfg.alpha_w));
    if cfg.policy == ParamKind::Mlp || cfg.value == ParamKind::Mlp {
        parts.push(format!("h{}", cfg.hidden));
    }
    parts.push(format!("s{}", cfg.seed));
    parts.join("__")
}

/// The status a run folder's summary records, if it has one.
pub fn run_status(dir: &Path) -> Option<RunStatus> {
    let text = std::fs::read_to_string(dir.join(SUMMARY_FILE)).ok()?;
    serde_json::from_str::<Summary>(&text).ok().map(|s| s.status)
}

fn same_config(dir: &Path, cfg: &RunConfig) -> bool {
    std::fs::read_to_string(dir.join(CONFIG_FILE))
        .ok()
        .and_then(|t| serde_json::from_str::<RunConfig>(&t).ok())
        .is_some_and(|c| &c == cfg)
}

/// A finished run (complete or diverged) with the same config is not run again.
fn is_finished(dir: &Path, cfg: &RunConfig) -> bool {
    same_config(dir, cfg) && matches!(run_status(dir), Some(RunStatus::Complete | RunStatus::Diverged))
}

/// An interrupted run with the same config is resumed, not restarted.
fn is_interrupted(dir: &Path, cfg: &RunConfig) -> bool {
    same_config(dir, cfg) && run_status(dir) == Some(RunStatus::Interrupted)
}

pub struct SweepOutcome {
    pub ran: usize,
    pub skipped: usize,
    pub failed: Vec<(PathBuf, String)>,
}

/// What one worker does next.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub enum Work {
    /// A fresh run alone.
    Solo(RunConfig),
    /// An interrupted run, continued where it stopped (always alone).
    Resume(RunConfig),
    /// Fresh runs of one configuration (seeds differ) as one vectorised batch.
    Batch(Vec<RunConfig>),
}

/// The work for the unfinished runs of `runs`; seeds of one configuration are batched `vectorise`
/// at a time. Also the number of finished runs skipped.
fn plan(runs: Vec<RunConfig>, out: &Path, vectorise: usize) -> (Vec<Work>, usize) {
    let mut work = Vec::new();
    let mut skipped = 0;
    // Batches keep the grid's order: a configuration's batch goes where its first seed was.
    let mut open: Vec<(String, usize)> = Vec::new();
    for cfg in runs {
        let dir = out.join("runs").join(run_name(&cfg));
        if is_finished(&dir, &cfg) {
            skipped += 1;
        } else if is_interrupted(&dir, &cfg) {
            work.push(Work::Resume(cfg));
        } else if vectorise <= 1 {
            work.push(Work::Solo(cfg));
        } else {
            let key = crate::vectorise::batch_key(&cfg);
            match open.iter().position(|(k, _)| *k == key) {
                Some(p) => {
                    let i = open[p].1;
                    let Work::Batch(batch) = &mut work[i] else {
                        unreachable!("open batches index batches")
                    };
                    batch.push(cfg);
                    if batch.len() == vectorise {
                        open.remove(p);
                    }
                }
                None => {
                    open.push((key, work.len()));
                    work.push(Work::Batch(vec![cfg]));
                }
            }
        }
    }
    (work, skipped)
}

/// Run `sweep` (or one shard of it) into `out`, `jobs` work items at a time; with `vectorise` K > 1,
/// the seeds of each configuration train K at a time as one batched model. With `jobs` > 1 the
/// items run in children started as `<this executable> sweep-worker`: call it from `pgrad`.
pub fn run_sweep(
    sweep: &Sweep,
    out: &Path,
    jobs: usize,
    shard: Option<Shard>,
    vectorise: usize,
    quiet: bool,
) -> Result<SweepOutcome> {
    sweep.validate()?;
    crate::vectorise::check(&sweep.base, vectorise)?;
    if out.exists() && !out.is_dir() {
        bail!("output path {} exists and is not a folder", out.display());
    }
    let record = out.join("sweep.json");
    if let Ok(text) = std::fs::read_to_string(&record) {
        let old: Sweep =
            serde_json::from_str(&text).with_context(|| format!("{} is not a sweep record", record.display()))?;
        if &old != sweep {
            bail!("{} holds a different sweep; choose another --out", out.display());
        }
    }
    std::fs::create_dir_all(out.join("runs"))
        .with_context(|| format!("cannot create sweep folder {}", out.display()))?;
    write_json_atomic(&record, sweep).with_context(|| format!("cannot write {}", record.display()))?;

    let mine: Vec<RunConfig> = sweep
        .runs()
        .into_iter()
        .enumerate()
        .filter(|(i, _)| shard.is_none_or(|s| i % s.n == s.k - 1))
        .map(|(_, cfg)| cfg)
        .collect();
    let total = mine.len();
    let (work, skipped) = plan(mine, out, vectorise);
    let next = AtomicUsize::new(0);
    let done = AtomicUsize::new(skipped);
    let failed = Mutex::new(Vec::new());
    let started = Instant::now();
    let in_children = jobs > 1 && work.len() > 1;
    let children = crate::workers::Children::default();
    let report = |cfg: &RunConfig, result: Result<Summary>, seconds: f64| {
        let n = done.fetch_add(1, Ordering::SeqCst) + 1;
        match result {
            Ok(s) => {
                if !quiet {
                    let tail = match (s.status, s.diverged_at_episode) {
                        (_, Some(e)) => format!("DIVERGED at episode {e}"),
                        (RunStatus::Interrupted, _) => format!("interrupted after episode {}", s.episodes),
                        _ => format!("mean {:.2}, last-100 {:.2}", s.mean_return, s.last100_mean),
                    };
                    eprintln!("[{n}/{total}] {}: {tail} ({seconds:.1} s)", run_name(cfg));
                }
            }
            Err(e) => {
                eprintln!("[{n}/{total}] {}: FAILED: {e:#}", run_name(cfg));
                let dir = out.join("runs").join(run_name(cfg));
                failed.lock().expect("lock").push((dir, format!("{e:#}")));
            }
        }
    };
    std::thread::scope(|scope| {
        if in_children {
            scope.spawn(|| children.forward_stop());
        }
        let workers: Vec<_> = (0..jobs.clamp(1, work.len().max(1)))
            .map(|_| {
                scope.spawn(|| loop {
                    let i = next.fetch_add(1, Ordering::SeqCst);
                    let Some(item) = work.get(i) else { break };
                    if train::STOP.load(Ordering::SeqCst) {
                        break;
                    }
                    let t0 = Instant::now();
                    let results = if in_children {
                        children.run(item, out)
                    } else {
                        execute(item, out)
                    };
                    let seconds = t0.elapsed().as_secs_f64();
                    for (cfg, result) in results {
                        report(&cfg, result, seconds);
                    }
                })
            })
            .collect();
        for w in workers {
            let _ = w.join();
        }
        children.close();
    });
    if !quiet {
        eprintln!(
            "sweep: {total} runs ({skipped} already finished) in {:.1} s",
            started.elapsed().as_secs_f64()
        );
    }
    Ok(SweepOutcome {
        ran: total - skipped,
        skipped,
        failed: failed.into_inner().expect("lock"),
    })
}

/// Run one work item in this process: each of its runs and what became of it.
pub fn execute(item: &Work, out: &Path) -> Vec<(RunConfig, Result<Summary>)> {
    let session = Session {
        quiet: true,
        pause_after: None,
    };
    let dir = |cfg: &RunConfig| out.join("runs").join(run_name(cfg));
    match item {
        Work::Solo(cfg) => vec![(cfg.clone(), train::train(cfg, &dir(cfg), true, session))],
        Work::Resume(cfg) => vec![(cfg.clone(), train::resume(&dir(cfg), session))],
        Work::Batch(cfgs) => {
            let dirs: Vec<PathBuf> = cfgs.iter().map(dir).collect();
            let results = crate::vectorise::train_group(cfgs, &dirs);
            cfgs.iter().cloned().zip(results).collect()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seeds_parse_as_lists_and_exclusive_ranges() {
        assert_eq!(parse_seeds("0..5"), Ok(vec![0, 1, 2, 3, 4]));
        assert_eq!(parse_seeds("0..2,7, 9"), Ok(vec![0, 1, 7, 9]));
        assert!(parse_seeds("5..5").is_err());
        assert!(parse_seeds("a").is_err());
        assert!(parse_seeds("").is_err());
    }

    #[test]
    fn shards_are_disjoint_and_cover_the_grid() {
        assert!(parse_shard("3/2").is_err() && parse_shard("0/2").is_err() && parse_shard("1/0").is_err());
        let base = crate::run::checkpoint::tests_config();
        let sweep = Sweep {
            base,
            grid: Grid {
                alpha_theta: vec![0.1, 0.2, 0.3],
                alpha_w: vec![0.01, 0.02],
                fourier_order: vec![5, 15],
                hidden: vec![],
                seeds: vec![0, 1],
            },
        };
        let all: Vec<String> = sweep.runs().iter().map(run_name).collect();
        assert_eq!(all.len(), 24);
        let unique: std::collections::BTreeSet<_> = all.iter().collect();
        assert_eq!(unique.len(), 24, "run names must be distinct");
        for n in 1..=5 {
            let mut seen = Vec::new();
            for k in 1..=n {
                let s = Shard { k, n };
                seen.extend(
                    all.iter()
                        .enumerate()
                        .filter(|(i, _)| i % s.n == s.k - 1)
                        .map(|(_, r)| r.clone()),
                );
            }
            seen.sort();
            let mut expected = all.clone();
            expected.sort();
            assert_eq!(seen, expected, "n={n}");
        }
    }

    #[test]
    fn grid_files_accept_powers_and_seed_ranges() {
        let g: Grid =
            toml::from_str("alpha_theta = [0.01, \"2^-12\"]\nseeds = \"0..3\"\nfourier_order = [5]\n").expect("toml");
        assert_eq!(g.alpha_theta, vec![0.01, 1.0 / 4096.0]);
        assert_eq!(g.seeds, vec![0, 1, 2]);
        assert!(toml::from_str::<Grid>("alpha = [1]").is_err());
        assert!(toml::from_str::<Grid>("alpha_w = [-1]").is_err());
    }
}
