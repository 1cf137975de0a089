//! `pgrad bench`: train fixed workloads in child processes and report env steps per second,
//! where each step's time goes, and peak memory. Numbers, not assertions: no test times anything.

use crate::backend::Backend;
use crate::run::record::Summary;
use anyhow::{bail, Context, Result};
use serde::Serialize;
use std::path::Path;

/// A named training command (CartPole, 200-step cap).
pub struct Workload {
    pub name: &'static str,
    pub args: &'static [&'static str],
}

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
];

#[derive(Clone, Debug, Serialize)]
pub struct BenchRow {
    pub workload: String,
    pub backend: String,
    pub episodes: usize,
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
    let exe = std::env::current_exe().context("cannot find the pgrad binary")?;
    let child = std::process::Command::new(exe)
        .arg("train")
        .args(args)
        .args(["--quiet", "--force", "--out"])
        .arg(out)
        .stdout(std::process::Stdio::null())
        .spawn()
        .context("cannot start pgrad train")?;
    let mut status = 0;
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    // wait4 reports this child's own peak RSS (getrusage(RUSAGE_CHILDREN) would mix children).
    let pid = unsafe { libc::wait4(child.id() as libc::pid_t, &mut status, 0, &mut usage) };
    if pid < 0 || !libc::WIFEXITED(status) || libc::WEXITSTATUS(status) != 0 {
        bail!("pgrad train {} failed", args.join(" "));
    }
    let text = std::fs::read_to_string(out.join(crate::run::SUMMARY_FILE)).context("benchmark run wrote no summary")?;
    Ok((serde_json::from_str(&text)?, usage.ru_maxrss))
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
                let mut args: Vec<&str> = w.args.to_vec();
                args.extend(["--episodes", &episodes_text, "--backend", backend.name()]);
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
                episodes,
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
