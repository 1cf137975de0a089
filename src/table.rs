//! Tables of runs: one row per configuration, aggregated over seeds (the study's Tables 1 and 2,
//! with the spread across seeds the study could not show).

use crate::bail_usage;
use crate::config::{step_size, ParamKind, RunConfig, SETTINGS};
use crate::markdown::{self, column, Column};
use crate::param::Hidden;
use crate::run::fsio::write_atomic;
use crate::run::record::{RunStatus, Summary};
use crate::run::{read_config, SUMMARY_FILE};
use crate::stats::{group_by, mean, median, sample_std};
use anyhow::{Context, Result};
use serde::Serialize;
use std::path::{Path, PathBuf};

/// A finished run: its config and summary.
#[derive(Clone, Debug)]
pub struct RunResult {
    pub dir: PathBuf,
    pub config: RunConfig,
    pub summary: Summary,
}

fn read_run(dir: &Path) -> Result<Option<RunResult>> {
    let config = read_config(dir)?;
    let Ok(text) = std::fs::read_to_string(dir.join(SUMMARY_FILE)) else {
        return Ok(None);
    };
    let summary: Summary = serde_json::from_str(&text)
        .with_context(|| crate::error::Usage(format!("{} is not a pgrad summary", dir.join(SUMMARY_FILE).display())))?;
    Ok(
        matches!(summary.status, RunStatus::Complete | RunStatus::Diverged).then(|| RunResult {
            dir: dir.to_path_buf(),
            config,
            summary,
        }),
    )
}

/// The run folders in `dirs`: a run folder itself, a sweep folder (its `runs/`), or a folder of
/// run folders. Returns the finished runs and the folders of unfinished ones.
pub fn collect_runs(dirs: &[PathBuf]) -> Result<(Vec<RunResult>, Vec<PathBuf>)> {
    let candidates = crate::run::run_dirs(dirs)?;
    let mut finished = Vec::new();
    let mut unfinished = Vec::new();
    for dir in candidates {
        match read_run(&dir)? {
            Some(r) => finished.push(r),
            None => unfinished.push(dir),
        }
    }
    if finished.is_empty() {
        bail_usage!("no finished runs in {}", crate::run::list_dirs(dirs));
    }
    Ok((finished, unfinished))
}

/// One configuration over its seeds.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TableRow {
    /// The config with seed 0: what the seeds share.
    #[serde(skip)]
    pub config: RunConfig,
    pub env: String,
    pub algo: String,
    pub policy: String,
    pub value: String,
    pub fourier_order: Option<usize>,
    #[serde(serialize_with = "crate::param::serialize_written")]
    pub hidden: Option<Hidden>,
    pub alpha_theta: f64,
    /// None without a value.
    pub alpha_w: Option<f64>,
    pub seeds: usize,
    /// Mean over seeds of each run's mean return per episode (the study's "Mean Sum Rewards").
    pub mean_return: f64,
    /// Sample standard deviation across seeds of those means (0 for one seed).
    pub mean_return_std: f64,
    /// The lowest and highest of the runs' mean returns.
    #[serde(skip)]
    pub mean_return_min: f64,
    #[serde(skip)]
    pub mean_return_max: f64,
    /// Mean over seeds of each run's standard deviation of the return (the study's "Std Sum Rewards").
    pub std_return: f64,
    pub last100_mean: f64,
    pub last100_std: f64,
    pub solved_fraction: f64,
    /// Median over the seeds that solved of the episode they solved at.
    pub median_solved_at: Option<f64>,
    pub diverged: usize,
    /// The episodes at which the diverged seeds stopped, `;`-separated.
    pub diverged_at: String,
    /// With the initialisation filter: parameter draws per seed, `;`-separated.
    pub init_draws: String,
}

/// The settings outside the table's own columns, for telling merged tables' rows apart.
fn other_settings(c: &RunConfig) -> Vec<(&'static str, String)> {
    SETTINGS
        .iter()
        .filter_map(|s| Some((s.table?, (s.shown)(c).unwrap_or_else(|| "–".into()))))
        .collect()
}

/// Group runs by config (all but the seed), best mean return first.
pub fn aggregate(runs: &[RunResult]) -> Vec<TableRow> {
    let mut rows: Vec<TableRow> = group_by(runs, |r| r.config.without_seed())
        .into_iter()
        .map(|(config, g)| {
            let means: Vec<f64> = g.iter().map(|r| r.summary.mean_return).collect();
            let stds: Vec<f64> = g.iter().map(|r| r.summary.std_return).collect();
            let last: Vec<f64> = g.iter().map(|r| r.summary.last100_mean).collect();
            let solved: Vec<f64> = g
                .iter()
                .filter_map(|r| r.summary.solved_at_episode.map(|e| e as f64))
                .collect();
            TableRow {
                env: config.env.to_string(),
                algo: config.algo_kind().name().into(),
                policy: config.policy_kind().name().into(),
                value: config.value_kind().map_or("none", |v| v.name()).into(),
                // M is the value's column (a Fourier policy's basis shows in its settings).
                fourier_order: config
                    .fourier_order()
                    .filter(|_| config.value_kind() == Some(ParamKind::Linear)),
                hidden: config.hidden(),
                alpha_theta: config.alpha_theta,
                alpha_w: config.alpha_w(),
                seeds: g.len(),
                mean_return: mean(&means),
                mean_return_std: sample_std(&means),
                mean_return_min: means.iter().copied().fold(f64::INFINITY, f64::min),
                mean_return_max: means.iter().copied().fold(f64::NEG_INFINITY, f64::max),
                std_return: mean(&stds),
                last100_mean: mean(&last),
                last100_std: sample_std(&last),
                solved_fraction: solved.len() as f64 / g.len() as f64,
                median_solved_at: median(solved),
                diverged: g.iter().filter(|r| r.summary.diverged_at_episode.is_some()).count(),
                diverged_at: g
                    .iter()
                    .filter_map(|r| r.summary.diverged_at_episode.map(|e| e.to_string()))
                    .collect::<Vec<_>>()
                    .join(";"),
                init_draws: g
                    .iter()
                    .filter_map(|r| r.summary.init_draws.map(|d| d.to_string()))
                    .collect::<Vec<_>>()
                    .join(";"),
                config,
            }
        })
        .collect();
    rows.sort_by(|a, b| b.mean_return.total_cmp(&a.mean_return));
    rows
}

/// The columns that name a configuration of one sweep: M, the step sizes, hidden.
pub(crate) struct Key {
    pub fourier_order: Option<usize>,
    pub alpha_theta: f64,
    pub alpha_w: Option<f64>,
    pub hidden: Option<Hidden>,
}

impl Key {
    pub(crate) fn of(r: &TableRow) -> Self {
        Key {
            fourier_order: r.fourier_order,
            alpha_theta: r.alpha_theta,
            alpha_w: r.alpha_w,
            hidden: r.hidden.clone(),
        }
    }

    /// Its columns for rows of `R` (M and hidden only where some row has them), each row's key
    /// given by `key`; with `one_learning_rate` (every row an SB3 algorithm's, θ and w stepped
    /// at one rate) that rate as `learning_rate` instead of α_θ and α_w.
    pub(crate) fn columns<'a, R>(
        show_m: bool,
        show_h: bool,
        one_learning_rate: bool,
        key: impl Fn(&R) -> Key + Copy + 'a,
    ) -> Vec<Column<'a, R>> {
        let mut columns = Vec::new();
        if show_m {
            columns.push(column("M", move |r: &R| {
                key(r).fourier_order.map_or("–".into(), |m| m.to_string())
            }));
        }
        if one_learning_rate {
            columns.push(column("learning_rate", move |r: &R| step_size(key(r).alpha_theta)));
        } else {
            columns.push(column("α_θ", move |r: &R| step_size(key(r).alpha_theta)));
            columns.push(column("α_w", move |r: &R| {
                key(r).alpha_w.map_or("—".into(), step_size)
            }));
        }
        if show_h {
            columns.push(column("hidden", move |r: &R| {
                key(r).hidden.map_or("–".into(), |h| h.to_string())
            }));
        }
        columns
    }
}

/// The table as markdown; columns that are the same on every row are named in the caption.
pub fn markdown(rows: &[TableRow]) -> String {
    let differs = |f: &dyn Fn(&TableRow) -> String| rows.iter().any(|r| f(r) != f(&rows[0]));
    let show_env = differs(&|r| r.env.clone());
    let show_algo = differs(&|r| r.algo.clone());
    let show_param = differs(&|r| format!("{}/{}", r.policy, r.value));
    let show_m = rows.iter().any(|r| r.fourier_order.is_some());
    let show_h = rows.iter().any(|r| r.hidden.is_some());
    let others: Vec<Vec<(&str, String)>> = rows.iter().map(|r| other_settings(&r.config)).collect();
    let varying: Vec<usize> = (0..others[0].len())
        .filter(|&k| others.iter().any(|o| o[k].1 != others[0][k].1))
        .collect();
    let show_draws = rows.iter().any(|r| !r.init_draws.is_empty());
    let mut out = String::new();
    let r0 = &rows[0];
    let mut caption = Vec::new();
    if !show_env {
        caption.push(r0.env.clone());
    }
    if !show_algo {
        caption.push(r0.algo.clone());
    }
    if !show_param {
        caption.push(format!("policy {} / value {}", r0.policy, r0.value));
    }
    for (k, (name, value)) in others[0].iter().enumerate() {
        // A setting that applies to no row (e.g. the study's choices of book runs) goes unsaid.
        if !varying.contains(&k) && value != "–" {
            caption.push(format!("{name} {value}"));
        }
    }
    out.push_str(&format!(
        "{}; sorted by mean return. Mean/Std Sum Rewards are over all episodes of a run, then averaged over seeds.\n\n",
        caption.join(", ")
    ));
    let mut columns = vec![
        column("Mean Sum Rewards (± std over seeds)", |r: &TableRow| {
            format!("{:.2} ± {:.2}", r.mean_return, r.mean_return_std)
        }),
        column("Std Sum Rewards", |r: &TableRow| format!("{:.2}", r.std_return)),
    ];
    if show_env {
        columns.push(column("env", |r: &TableRow| r.env.clone()));
    }
    if show_algo {
        columns.push(column("algorithm", |r: &TableRow| r.algo.clone()));
    }
    if show_param {
        columns.push(column("policy/value", |r: &TableRow| {
            format!("{}/{}", r.policy, r.value)
        }));
    }
    let one_learning_rate = rows.iter().all(|r| r.config.algo_kind().describe().one_learning_rate());
    columns.extend(Key::columns(show_m, show_h, one_learning_rate, Key::of));
    columns.extend([
        column("last-100 mean", |r: &TableRow| {
            format!("{:.2} ± {:.2}", r.last100_mean, r.last100_std)
        }),
        column("solved", |r: &TableRow| format!("{:.0}%", 100.0 * r.solved_fraction)),
        column("median solved at", |r: &TableRow| {
            r.median_solved_at.map_or("–".into(), |e| format!("{e}"))
        }),
        column("diverged (at episode)", |r: &TableRow| {
            if r.diverged == 0 {
                "–".into()
            } else {
                format!("{}/{} ({})", r.diverged, r.seeds, r.diverged_at)
            }
        }),
        column("seeds", |r: &TableRow| r.seeds.to_string()),
    ]);
    if show_draws {
        columns.push(column("init draws per seed", |r: &TableRow| {
            if r.init_draws.is_empty() {
                "–".into()
            } else {
                r.init_draws.replace(';', ", ")
            }
        }));
    }
    if !varying.is_empty() {
        columns.push(column("other settings", |r: &TableRow| {
            let o = other_settings(&r.config);
            varying
                .iter()
                .map(|&k| format!("{} {}", o[k].0, o[k].1))
                .collect::<Vec<_>>()
                .join(", ")
        }));
    }
    out.push_str(&markdown::table(&columns, rows));
    out
}

/// Write `table.csv` and `table.md` into `dir`.
pub fn write_tables(rows: &[TableRow], dir: &Path) -> Result<()> {
    let mut w = csv::Writer::from_writer(Vec::new());
    for r in rows {
        w.serialize(r).context("cannot encode the table")?;
    }
    let bytes = w.into_inner().context("cannot encode the table")?;
    write_atomic(&dir.join("table.csv"), &bytes)
        .with_context(|| format!("cannot write {}", dir.join("table.csv").display()))?;
    write_atomic(&dir.join("table.md"), markdown(rows).as_bytes())
        .with_context(|| format!("cannot write {}", dir.join("table.md").display()))?;
    Ok(())
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::run::record::RunStatus;

    pub(crate) fn run(
        at: f64,
        seed: u64,
        mean: f64,
        std: f64,
        last: f64,
        solved: Option<usize>,
        diverged: Option<usize>,
    ) -> RunResult {
        let config = RunConfig {
            alpha_theta: at,
            seed,
            ..crate::run::checkpoint::tests_config()
        };
        RunResult {
            dir: PathBuf::from(format!("r{at}_{seed}")),
            config,
            summary: Summary {
                status: if diverged.is_some() {
                    RunStatus::Diverged
                } else {
                    RunStatus::Complete
                },
                episodes: 300,
                mean_return: mean,
                std_return: std,
                last100_mean: last,
                solved_threshold: 195.0,
                solved_at_episode: solved,
                best100_mean: None,
                best100_episode: None,
                diverged_at_episode: diverged,
                alpha_theta: at,
                alpha_w: Some(0.001),
                total_steps: 0,
                wall_seconds: 1.0,
                steps_per_second: 1.0,
                pgrad_version: "test".into(),
                init_draws: None,
                init_filter_steps: None,
                seconds_acting: 0.0,
                seconds_forward_backward: 0.0,
                seconds_optimizer: 0.0,
                vectorised: None,
                updates: None,
                checkpoint_episode: None,
            },
        }
    }

    #[test]
    fn aggregation_over_seeds_gives_exact_numbers() {
        let runs = vec![
            run(0.01, 0, 100.0, 10.0, 150.0, Some(200), None),
            run(0.01, 1, 120.0, 20.0, 190.0, Some(180), None),
            run(0.01, 2, 140.0, 30.0, 200.0, None, None),
            run(0.1, 0, 150.0, 5.0, 199.0, Some(120), None),
            run(0.1, 1, 30.0, 7.0, 9.0, None, Some(44)),
        ];
        let rows = aggregate(&runs);
        assert_eq!(rows.len(), 2);
        // best mean first: (150 + 30) / 2 = 90 < (100 + 120 + 140) / 3 = 120
        let a = &rows[0];
        assert_eq!((a.alpha_theta, a.seeds), (0.01, 3));
        assert_eq!(a.mean_return, 120.0);
        assert_eq!(a.mean_return_std, 20.0); // sample std of 100, 120, 140
        assert_eq!(a.std_return, 20.0);
        assert_eq!(a.last100_mean, 180.0);
        assert!((a.last100_std - 700f64.sqrt()).abs() < 1e-12); // deviations −30, 10, 20
        assert!((a.solved_fraction - 2.0 / 3.0).abs() < 1e-15);
        assert_eq!(a.median_solved_at, Some(190.0));
        assert_eq!(a.diverged, 0);
        let b = &rows[1];
        assert_eq!(
            (
                b.mean_return,
                b.std_return,
                b.solved_fraction,
                b.median_solved_at,
                b.diverged
            ),
            (90.0, 6.0, 0.5, Some(120.0), 1)
        );
        assert_eq!(b.mean_return_std, 7200f64.sqrt()); // deviations ±60, n − 1 = 1
        let md = markdown(&rows);
        assert!(md.contains("| 120.00 ± 20.00 | 20.00 | 4 | 0.01 | 0.001 |"), "{md}");
        assert!(md.contains("| 1/2 (44) | 2 |"), "{md}");
        assert_eq!(b.diverged_at, "44");
    }

    #[test]
    fn powers_of_two_print_as_powers() {
        assert_eq!(step_size(2f64.powi(-12)), "2^-12");
        assert_eq!(step_size(0.01), "0.01");
        assert_eq!(step_size(0.5), "0.5");
    }
}
