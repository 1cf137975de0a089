//! `pgrad bench`: train fixed workloads in child processes and report env steps per second,
//! where each step's time goes, and peak memory. Numbers, not assertions: no test times anything.

use crate::backend::Backend;
use crate::run::record::Summary;
use anyhow::{bail, Context, Result};
use serde::Serialize;
use std::path::Path;

/// A named training command (CartPole, 200-step cap, unless its arguments say otherwise). One
/// with a `--timesteps` budget of its own (a rollout algorithm) keeps it: `--episodes` is not
/// added to it.
pub struct Workload {
    pub name: &'static str,
    pub args: &'static [&'static str],
}

impl Workload {
    fn takes_episodes(&self) -> bool {
        !self.args.contains(&"--timesteps")
    }

    /// Its arguments with the bench's `--episodes` where it takes episodes, and the backend.
    fn args_with<'a>(&'a self, episodes: &'a str, backend: Backend) -> Vec<&'a str> {
        let mut args: Vec<&str> = self.args.to_vec();
        if self.takes_episodes() {
            args.extend(["--episodes", episodes]);
        }
        args.extend(["--backend", backend.name()]);
        args
    }
}

/// The zoo's A2C CartPole-v1 run, cut to 1e5 of its 5e5 steps.
const A2C_CARTPOLE: &[&str] = &[
    "--algo",
    "a2c",
    "--envs",
    "8",
    "--max-steps",
    "500",
    "--timesteps",
    "1e5",
];

/// The zoo's PPO CartPole-v1 run, cut to 2e4 of its 1e5 steps.
const PPO_CARTPOLE: &[&str] = &[
    "--algo",
    "ppo",
    "--envs",
    "8",
    "--max-steps",
    "500",
    "--n-steps",
    "32",
    "--batch-size",
    "256",
    "--gae-lambda",
    "0.8",
    "--gamma",
    "0.98",
    "--n-epochs",
    "20",
    "--learning-rate",
    "lin_0.001",
    "--clip-range",
    "lin_0.2",
    "--timesteps",
    "2e4",
];

pub const WORKLOADS: &[Workload] = &[
    Workload {
        name: "actor-critic, MLP 64",
        args: &[
            "--algo",
            "actor-critic",
            "--param",
            "mlp",
            "--alpha-theta",
            "2^-12",
            "--alpha-w",
            "2^-12",
        ],
    },
    Workload {
        name: "REINFORCE, MLP 128, --update episode",
        args: &[
            "--param",
            "mlp",
            "--update",
            "episode",
            "--alpha-theta",
            "2^-12",
            "--alpha-w",
            "2^-9",
        ],
    },
    Workload {
        name: "REINFORCE, MLP 128, --update step",
        args: &["--param", "mlp", "--alpha-theta", "2^-12", "--alpha-w", "2^-9"],
    },
    Workload {
        name: "REINFORCE, linear M=15, --update step",
        args: &[],
    },
    Workload {
        name: "REINFORCE, linear M=15, --update episode",
        args: &["--update", "episode"],
    },
    Workload {
        name: "actor-critic, linear M=5",
        args: &[
            "--algo",
            "actor-critic",
            "--fourier-order",
            "5",
            "--alpha-theta",
            "0.03",
            "--alpha-w",
            "0.01",
        ],
    },
    Workload {
        name: "actor-critic with traces λ=0.9, linear M=5",
        args: &[
            "--algo",
            "actor-critic",
            "--fourier-order",
            "5",
            "--alpha-theta",
            "0.03",
            "--alpha-w",
            "0.01",
            "--lambda-theta",
            "0.9",
            "--lambda-w",
            "0.9",
        ],
    },
    Workload {
        name: "Gaussian actor-critic, Pendulum, linear coupled M=7",
        args: &[
            "--env",
            "pendulum",
            "--algo",
            "actor-critic",
            "--policy-features",
            "fourier",
            "--fourier-basis",
            "coupled",
            "--value-input",
            "state",
            "--fourier-order",
            "7",
            "--alpha-theta",
            "0.001",
            "--alpha-w",
            "0.03",
            "--gamma",
            "0.95",
        ],
    },
    Workload {
        name: "A2C, MLP 64x64 tanh, 8 envs, CartPole-v1 (cap 500), 1e5 steps",
        args: A2C_CARTPOLE,
    },
    Workload {
        name: "PPO, MLP 64x64 tanh, 8 envs, CartPole-v1 zoo, 2e4 steps",
        args: PPO_CARTPOLE,
    },
];

#[derive(Clone, Debug, Serialize)]
pub struct BenchRow {
    pub workload: String,
    pub backend: String,
    /// The bench's episodes per run (none for a workload with its own `--timesteps`).
    pub episodes: Option<usize>,
    pub repeats: usize,
    /// Median over repeats of env steps / training wall seconds.
    pub steps_per_second: f64,
    pub steps_per_second_min: f64,
    pub steps_per_second_max: f64,
    /// Per env step, from the median repeat.
    pub us_act: f64,
    pub us_forward_backward: f64,
    pub us_optimizer: f64,
    pub us_other: f64,
    /// Largest peak resident set over the repeats, MB.
    pub peak_rss_mb: f64,
}

/// Run `pgrad train ARGS` as a child; its summary and its peak RSS in KB.
fn run_child(args: &[&str], out: &Path) -> Result<(Summary, i64)> {
    let mut all = vec!["train"];
    all.extend_from_slice(args);
    all.push("--force");
    let (_, rss) = run_pgrad(&all, out)?;
    let text = std::fs::read_to_string(out.join(crate::run::SUMMARY_FILE)).context("benchmark run wrote no summary")?;
    Ok((serde_json::from_str(&text)?, rss))
}

/// Run `pgrad ARGS --quiet --out OUT` as a child: its wall seconds and peak RSS in KB.
fn run_pgrad(args: &[&str], out: &Path) -> Result<(f64, i64)> {
    let exe = std::env::current_exe().context("cannot find the pgrad binary")?;
    let t0 = std::time::Instant::now();
    let child = std::process::Command::new(exe)
        .args(args)
        .args(["--quiet", "--out"])
        .arg(out)
        .stdout(std::process::Stdio::null())
        .spawn()
        .context("cannot start pgrad")?;
    let mut status = 0;
    // SAFETY: rusage is a plain C struct of integers, for which all-zero bytes are a valid value.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    // wait4 reports this child's own peak RSS (getrusage(RUSAGE_CHILDREN) would mix children).
    // SAFETY: both pointers are to live locals of the types wait4 writes; the pid is our child,
    // not yet reaped (Child::wait is never called on it).
    let pid = unsafe { libc::wait4(child.id() as libc::pid_t, &mut status, 0, &mut usage) };
    let seconds = t0.elapsed().as_secs_f64();
    if pid < 0 || !libc::WIFEXITED(status) || libc::WEXITSTATUS(status) != 0 {
        bail!("pgrad {} failed", args.join(" "));
    }
    Ok((seconds, usage.ru_maxrss))
}

pub fn bench(episodes: usize, repeats: usize, backends: &[Backend], progress: bool) -> Result<Vec<BenchRow>> {
    let tmp = std::env::temp_dir().join(format!("pgrad-bench-{}", std::process::id()));
    std::fs::create_dir_all(&tmp).context("cannot create a temporary folder")?;
    let episodes_text = episodes.to_string();
    let mut rows = Vec::new();
    for w in WORKLOADS {
        for &backend in backends {
            let mut runs = Vec::new();
            for r in 0..repeats {
                let args = w.args_with(&episodes_text, backend);
                let (s, rss_kb) = run_child(&args, &tmp.join(format!("run{r}")))?;
                runs.push((s, rss_kb));
            }
            runs.sort_by(|a, b| a.0.steps_per_second.total_cmp(&b.0.steps_per_second));
            let (median, _) = &runs[runs.len() / 2];
            let per_step = |secs: f64| 1e6 * secs / median.total_steps.max(1) as f64;
            let accounted = median.seconds_acting + median.seconds_forward_backward + median.seconds_optimizer;
            let row = BenchRow {
                workload: w.name.into(),
                backend: backend.name().into(),
                episodes: w.takes_episodes().then_some(episodes),
                repeats,
                steps_per_second: median.steps_per_second,
                steps_per_second_min: runs[0].0.steps_per_second,
                steps_per_second_max: runs[runs.len() - 1].0.steps_per_second,
                us_act: per_step(median.seconds_acting),
                us_forward_backward: per_step(median.seconds_forward_backward),
                us_optimizer: per_step(median.seconds_optimizer),
                us_other: per_step((median.wall_seconds - accounted).max(0.0)),
                peak_rss_mb: runs.iter().map(|r| r.1).max().unwrap_or(0) as f64 / 1024.0,
            };
            if progress {
                eprintln!(
                    "{} [{}]: {:.0} steps/s",
                    row.workload, row.backend, row.steps_per_second
                );
            }
            rows.push(row);
        }
    }
    let _ = std::fs::remove_dir_all(&tmp);
    Ok(rows)
}

pub fn markdown(rows: &[BenchRow]) -> String {
    let mut out = String::from(
        "| workload | backend | env steps/s (median; min–max) | µs/step act | µs/step forward+backward | µs/step optimiser | µs/step other | peak RSS MB |\n|---|---|---|---|---|---|---|---|\n",
    );
    for r in rows {
        out.push_str(&format!(
            "| {} | {} | {:.0} ({:.0}–{:.0}) | {:.1} | {:.1} | {:.1} | {:.1} | {:.1} |\n",
            r.workload,
            r.backend,
            r.steps_per_second,
            r.steps_per_second_min,
            r.steps_per_second_max,
            r.us_act,
            r.us_forward_backward,
            r.us_optimizer,
            r.us_other,
            r.peak_rss_mb
        ));
    }
    out
}

/// The vectorised-seeds workloads (CartPole, 200-step cap).
pub const VECTORISED_WORKLOADS: &[Workload] = &[
    Workload {
        name: "actor-critic, MLP 64",
        args: WORKLOADS[0].args,
    },
    Workload {
        name: "actor-critic, linear M=15",
        args: &["--algo", "actor-critic"],
    },
    Workload {
        name: "REINFORCE, MLP 128, --update episode",
        args: WORKLOADS[1].args,
    },
    Workload {
        name: "A2C, MLP 64x64 tanh, 8 envs, CartPole-v1 (cap 500), 1e5 steps",
        args: A2C_CARTPOLE,
    },
    Workload {
        name: "PPO, MLP 64x64 tanh, 8 envs, CartPole-v1 zoo, 2e4 steps",
        args: PPO_CARTPOLE,
    },
];

/// Wall seconds (whole processes, medians over repeats) of one seed and of N seeds run four ways.
#[derive(Clone, Debug, Serialize)]
pub struct VectorisedRow {
    pub workload: String,
    pub backend: String,
    /// The bench's episodes per run (none for a workload with its own `--timesteps`).
    pub episodes: Option<usize>,
    pub seeds: usize,
    pub repeats: usize,
    /// One seed, `pgrad train`.
    pub one_seed_s: f64,
    /// N seeds as one batch on one core: `sweep --vectorise N --jobs 1`.
    pub vectorised_s: f64,
    /// N seeds one after another on one core: `sweep --jobs 1`.
    pub separate_one_core_s: f64,
    /// N separate runs on every core: `sweep --jobs C`.
    pub separate_all_cores_s: f64,
    /// N seeds in C batches on every core: `sweep --vectorise ⌈N/C⌉ --jobs C`.
    pub vectorised_all_cores_s: f64,
    pub cores: usize,
    pub peak_rss_mb_vectorised: f64,
}

/// The median of the repeats (never empty: --repeats is at least 1).
fn median(xs: Vec<f64>) -> f64 {
    crate::stats::median(xs).unwrap_or(f64::NAN)
}

pub fn bench_vectorised(
    episodes: usize,
    repeats: usize,
    seeds: usize,
    backends: &[Backend],
    progress: bool,
) -> Result<Vec<VectorisedRow>> {
    let tmp = std::env::temp_dir().join(format!("pgrad-bench-vec-{}", std::process::id()));
    std::fs::create_dir_all(&tmp).context("cannot create a temporary folder")?;
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let (episodes_text, seeds_text, k_text) = (episodes.to_string(), format!("0..{seeds}"), seeds.to_string());
    let (cores_text, per_core) = (cores.to_string(), seeds.div_ceil(cores).to_string());
    let mut rows = Vec::new();
    for w in VECTORISED_WORKLOADS {
        for &backend in backends {
            let mut times: [Vec<f64>; 5] = Default::default();
            let mut rss = 0;
            for r in 0..repeats {
                let base = w.args_with(&episodes_text, backend);
                let with = |head: &[&str], tail: &[&str]| -> Vec<String> {
                    head.iter().chain(&base).chain(tail).map(|s| s.to_string()).collect()
                };
                let commands = [
                    with(&["train"], &["--force"]),
                    with(
                        &["sweep"],
                        &["--seeds", &seeds_text, "--vectorise", &k_text, "--jobs", "1"],
                    ),
                    with(&["sweep"], &["--seeds", &seeds_text, "--jobs", "1"]),
                    with(&["sweep"], &["--seeds", &seeds_text, "--jobs", &cores_text]),
                    with(
                        &["sweep"],
                        &["--seeds", &seeds_text, "--vectorise", &per_core, "--jobs", &cores_text],
                    ),
                ];
                for (i, c) in commands.iter().enumerate() {
                    let out = tmp.join(format!("r{r}c{i}"));
                    let args: Vec<&str> = c.iter().map(String::as_str).collect();
                    let (seconds, kb) = run_pgrad(&args, &out)?;
                    let _ = std::fs::remove_dir_all(&out);
                    times[i].push(seconds);
                    if i == 1 {
                        rss = rss.max(kb);
                    }
                }
            }
            let [one, vec1, sep1, sep_all, vec_all] = times.map(median);
            let row = VectorisedRow {
                workload: w.name.into(),
                backend: backend.name().into(),
                episodes: w.takes_episodes().then_some(episodes),
                seeds,
                repeats,
                one_seed_s: one,
                vectorised_s: vec1,
                separate_one_core_s: sep1,
                separate_all_cores_s: sep_all,
                vectorised_all_cores_s: vec_all,
                cores,
                peak_rss_mb_vectorised: rss as f64 / 1024.0,
            };
            if progress {
                eprintln!(
                    "{} [{}]: {seeds} seeds vectorised {:.2} s = {:.1}× one seed",
                    row.workload,
                    row.backend,
                    row.vectorised_s,
                    row.vectorised_s / row.one_seed_s
                );
            }
            rows.push(row);
        }
    }
    let _ = std::fs::remove_dir_all(&tmp);
    Ok(rows)
}

pub fn markdown_vectorised(rows: &[VectorisedRow]) -> String {
    let Some(first) = rows.first() else {
        return String::new();
    };
    let (n, c) = (first.seeds, first.cores);
    let mut out = format!(
        "| workload | backend | 1 seed s | {n} seeds vectorised, 1 core: s (× 1 seed) | {n} separate, 1 core: s | {n} separate, {c} cores: s | {n} vectorised in {c} batches, {c} cores: s | peak RSS MB (vectorised) |\n|---|---|---|---|---|---|---|---|\n"
    );
    for r in rows {
        out.push_str(&format!(
            "| {} | {} | {:.2} | {:.2} ({:.1}×) | {:.2} | {:.2} | {:.2} | {:.1} |\n",
            r.workload,
            r.backend,
            r.one_seed_s,
            r.vectorised_s,
            r.vectorised_s / r.one_seed_s,
            r.separate_one_core_s,
            r.separate_all_cores_s,
            r.vectorised_all_cores_s,
            r.peak_rss_mb_vectorised
        ));
    }
    out
}
