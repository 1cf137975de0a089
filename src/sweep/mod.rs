//! `pgrad sweep`: a grid of runs, in parallel, each in its own one-thread pool.
//!
//! With `--jobs` above 1 each work item runs in a child process ([`worker`]): Burn's
//! autodiff graph registry is one mutex-guarded map per process, which two training threads
//! contend for (two processes do not: BENCHMARKS.md, "Figures behind the code").
//!
//! A run's result depends only on its config and seed: inside a sweep it writes exactly the
//! `episodes.csv` it writes alone. Runs are ordered deterministically, so `--shard K/N` slices are
//! disjoint and together cover the grid, and a re-run skips every run whose folder is finished.

mod grid;
mod plan;
mod shard;
pub mod worker;

pub use crate::config::run_name;
pub use grid::{parse_seeds, read_grid, Grid};
pub use plan::{parse_vectorise, Vectorise, Work, MAX_VECTORISE};
pub use shard::{from_scheduler, parse_shard, parse_shard_arg, Shard, ShardArg};

use crate::bail_usage;
use crate::config::{check_fourier_order, check_hidden, RunConfig};
use crate::error::Usage;
use crate::param::Hidden;
use crate::run::fsio::{create_json_once, write_json_atomic};
use crate::run::record::{RunStatus, Summary};
use crate::run::Outputs;
use crate::train::{self, Session};
use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

/// The folder inside a sweep's where `--confirm K` puts the selected configuration's fresh seeds.
pub const CONFIRM_FOLDER: &str = "confirm";

/// Largest number of runs one sweep may expand to.
pub const MAX_SWEEP_RUNS: usize = 10_000;

/// What `sweep.json` records: the base config and the grid, fully resolved.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Sweep {
    #[serde(deserialize_with = "crate::config::read")]
    pub base: RunConfig,
    pub grid: Grid,
}

impl Sweep {
    /// `sweeps/<env>__<algo>__<param>`: the run name of the base config without its seed.
    pub fn default_folder(&self) -> PathBuf {
        let name = self.base.default_run_name();
        PathBuf::from("sweeps").join(name.rsplit_once("__s").map_or(name.as_str(), |(head, _)| head))
    }

    /// Every (config, seed), in a fixed order: M, then α_θ, α_w, hidden, and seed innermost. A
    /// grid value sets nothing in a run it does not apply to.
    pub fn runs(&self) -> Vec<RunConfig> {
        let hidden: Vec<Option<&Hidden>> = if self.grid.hidden.is_empty() {
            vec![None]
        } else {
            self.grid.hidden.iter().map(Some).collect()
        };
        let mut runs = Vec::new();
        for &m in &self.grid.fourier_order {
            for (at, aw) in self.grid.step_sizes() {
                for &h in &hidden {
                    for &seed in &self.grid.seeds {
                        // One learning rate steps the value too.
                        let aw = if self.base.algo_kind().describe().one_learning_rate() {
                            at
                        } else {
                            aw
                        };
                        let cfg = RunConfig {
                            alpha_theta: at,
                            seed,
                            ..self.base.clone()
                        }
                        .with_fourier_order(m)
                        .with_alpha_w(aw);
                        runs.push(match h {
                            Some(h) => cfg.with_hidden(h),
                            None => cfg,
                        });
                    }
                }
            }
        }
        runs
    }

    /// The sweep that re-runs the configuration `best` (one of this sweep's, without its seed) on
    /// `k` fresh seeds, those after the grid's (`pgrad sweep --confirm K`, into [`CONFIRM_FOLDER`]).
    pub fn confirmation(&self, best: &RunConfig, k: usize) -> Sweep {
        let next = self.grid.seeds.iter().max().map_or(0, |s| s + 1);
        Sweep {
            base: best.clone(),
            grid: Grid {
                alpha_theta: vec![best.alpha_theta],
                alpha_w: vec![best.alpha_w().unwrap_or(1.0)],
                fourier_order: vec![best.fourier_order().unwrap_or(crate::config::DEFAULT_FOURIER_ORDER)],
                hidden: best.hidden().into_iter().collect(),
                seeds: (next..next + k as u64).collect(),
                paired: false,
            },
        }
    }

    pub fn validate(&self) -> Result<()> {
        if self.grid.paired && self.grid.alpha_theta.len() != self.grid.alpha_w.len() {
            bail_usage!(
                "--paired needs as many α_w as α_θ values, got {} and {}",
                self.grid.alpha_w.len(),
                self.grid.alpha_theta.len()
            );
        }
        let n = self.grid.fourier_order.len()
            * self.grid.step_sizes().len()
            * self.grid.hidden.len().max(1)
            * self.grid.seeds.len();
        if n == 0 {
            bail_usage!("the grid expands to no run (an axis is empty)");
        }
        if n > MAX_SWEEP_RUNS {
            bail_usage!("the grid expands to {n} runs, more than the limit of {MAX_SWEEP_RUNS}");
        }
        if !self.base.has_value() && self.grid.alpha_w.len() > 1 {
            bail_usage!("--alpha-w has nothing to set without a baseline: give one value or none");
        }
        // Out of range is an error also where the value does not apply.
        for &h in self.grid.hidden.iter().flat_map(|h| &h.0) {
            check_hidden(h)?;
        }
        for &m in &self.grid.fourier_order {
            check_fourier_order(m)?;
        }
        let mut names = std::collections::HashSet::new();
        for cfg in self.runs() {
            cfg.validate()?;
            let name = run_name(&cfg);
            if !names.insert(name.clone()) {
                bail_usage!("the grid holds the run {name} twice: a value is repeated on one of its axes");
            }
        }
        Ok(())
    }
}

/// `sweep.json`: the sweep, and how many shards share its folder (absent for one machine).
#[derive(Serialize, Deserialize)]
struct SweepRecord {
    #[serde(flatten)]
    sweep: Sweep,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    shards: Option<usize>,
}

/// What one shard records of itself in `shards/K-of-N.json` (a shared `sweep.json` cannot hold
/// every shard's K without a read-modify-write race between machines).
#[derive(Serialize)]
struct ShardRecord {
    shard: String,
    /// Where K/N came from (`--shard K/N`, or the scheduler's variables).
    source: String,
    host: String,
    pid: u32,
    started_unix: u64,
}

/// Join the sweep in `out`: the first process to come creates `sweep.json` (once, atomically),
/// every later one, on this machine or another sharing the folder, checks it and is refused
/// when its sweep differs, or when it splits the grid into another number of shards (their
/// slices would overlap). A shard then records itself in `shards/`.
fn claim(out: &Path, sweep: &Sweep, shard: Option<(Shard, String)>) -> Result<()> {
    let record = out.join(crate::run::SWEEP_FILE);
    let mine = SweepRecord {
        sweep: sweep.clone(),
        shards: shard.as_ref().map(|(s, _)| s.n),
    };
    let created = create_json_once(&record, &mine).with_context(|| format!("cannot write {}", record.display()))?;
    if !created {
        let text = std::fs::read_to_string(&record).with_context(|| format!("cannot read {}", record.display()))?;
        let theirs: SweepRecord = serde_json::from_str(&text)
            .with_context(|| Usage(format!("{} is not a sweep record", record.display())))?;
        if &theirs.sweep != sweep {
            bail_usage!("{} holds a different sweep; choose another --out", out.display());
        }
        if let (Some(n), Some((s, _))) = (theirs.shards, &shard) {
            if n != s.n {
                bail_usage!(
                    "{} is split into {n} shards; shard {s} of another split would overlap theirs",
                    out.display()
                );
            }
        }
    }
    if let Some((s, source)) = shard {
        let dir = out.join("shards");
        std::fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
        let me = ShardRecord {
            shard: s.to_string(),
            source,
            host: crate::run::fsio::host_name(),
            pid: std::process::id(),
            started_unix: std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map_or(0, |d| d.as_secs()),
        };
        let path = dir.join(format!("{}-of-{}.json", s.k, s.n));
        write_json_atomic(&path, &me).with_context(|| format!("cannot write {}", path.display()))?;
    }
    Ok(())
}

pub struct SweepOutcome {
    pub ran: usize,
    pub skipped: usize,
    pub failed: Vec<(PathBuf, String)>,
}

/// Run `sweep`, or the slice `shard` of it (with where that K/N came from, printed and recorded;
/// see `claim`), into `out`, `jobs` work items at a time; with `vectorise` K > 1,
/// the fresh runs whose parameters share one shape train K at a time as one batch. With `jobs` > 1 the
/// items run in children started as `<this executable> sweep-worker`: call it from `pgrad`.
pub fn run_sweep(
    sweep: &Sweep,
    out: &Path,
    jobs: usize,
    shard: Option<(Shard, String)>,
    vectorise: Vectorise,
    quiet: bool,
    outputs: Outputs,
) -> Result<SweepOutcome> {
    sweep.validate()?;
    if out.exists() && !out.is_dir() {
        bail_usage!("output path {} exists and is not a folder", out.display());
    }
    std::fs::create_dir_all(out.join("runs"))
        .with_context(|| format!("cannot create sweep folder {}", out.display()))?;
    let slice = shard.as_ref().map(|(s, _)| *s);
    let said = shard.as_ref().map(|(s, source)| format!("sweep: shard {s} ({source})"));
    claim(out, sweep, shard)?;
    // Printed even when quiet: a cluster task's log should say which slice it ran.
    if let Some(line) = said {
        eprintln!("{line}");
    }

    let mine: Vec<RunConfig> = sweep
        .runs()
        .into_iter()
        .enumerate()
        .filter(|(i, _)| slice.is_none_or(|s| i % s.n == s.k - 1))
        .map(|(_, cfg)| cfg)
        .collect();
    let total = mine.len();
    let (work, skipped) = plan::plan(mine, out, vectorise, jobs);
    let next = AtomicUsize::new(0);
    let done = AtomicUsize::new(skipped);
    let failed = Mutex::new(Vec::new());
    let started = Instant::now();
    let in_children = jobs > 1 && work.len() > 1;
    let children = worker::Children::default();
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
                    if crate::stop::requested() {
                        break;
                    }
                    let t0 = Instant::now();
                    let results = if in_children {
                        children.run(item, out, outputs)
                    } else {
                        execute(item, out, outputs)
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
pub fn execute(item: &Work, out: &Path, outputs: Outputs) -> Vec<(RunConfig, Result<Summary>)> {
    let session = Session {
        quiet: true,
        pause_after: None,
        outputs,
    };
    let dir = |cfg: &RunConfig| out.join("runs").join(run_name(cfg));
    match item {
        Work::Solo(cfg) => vec![(cfg.clone(), train::train(cfg, &dir(cfg), true, session))],
        Work::Resume(cfg) => vec![(cfg.clone(), train::resume(&dir(cfg), session))],
        Work::Batch(cfgs) => {
            let dirs: Vec<PathBuf> = cfgs.iter().map(dir).collect();
            let results = train::train_batch(cfgs, &dirs, outputs);
            cfgs.iter().cloned().zip(results).collect()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::ParamKind;

    /// A `sweep.json` written before configs had sections (its base in the flat layout, with
    /// settings that do not apply) reads as the sweep today's flags give, and is written back in
    /// sections.
    #[test]
    fn a_sweep_record_with_a_flat_base_reads_back() {
        let given = crate::config::Given {
            hidden: Some(Hidden::one(64)),
            ..crate::config::test_given(ParamKind::Linear, ParamKind::Linear)
        };
        let grid = Grid {
            alpha_theta: vec![0.1, 0.2],
            alpha_w: vec![0.01],
            fourier_order: vec![3, 5],
            seeds: vec![0, 1],
            ..Grid::default()
        };
        let old = serde_json::json!({
            "base": serde_json::to_value(&given).expect("json"),
            "grid": serde_json::to_value(&grid).expect("json"),
            "shards": 2,
        });
        assert!(old["base"]["algo"].is_string() && old["base"]["hidden"] == 64);
        let read: SweepRecord = serde_json::from_value(old).expect("an old sweep.json reads");
        let today = Sweep {
            base: given.resolve().expect("valid"),
            grid,
        };
        assert_eq!((&read.sweep, read.shards), (&today, Some(2)));
        assert_eq!(read.sweep.runs().len(), 8);
        let again = serde_json::to_string(&read).expect("json");
        let back: SweepRecord = serde_json::from_str(&again).expect("reads");
        assert_eq!(back.sweep, today);
        assert!(
            again.contains("\"features\":\"obs+bias\"") && !again.contains("64"),
            "{again}"
        );
    }
}
