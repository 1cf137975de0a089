//! A report's files: the CSVs other tools read (their columns fixed), `report.json` (the
//! options and anchors it was made with), `report.md`, and its figures.

use super::aggregate::Metric;
use super::selection::LISTED;
use super::{Report, ScoreKind};
use crate::markdown::{column, table};
use crate::run::fsio::{write_atomic, write_json_atomic};
use anyhow::{Context, Result};
use serde::Serialize;
use std::fmt::Write as _;
use std::path::Path;

/// The CSV of `rows` (a header from their fields), written whole or not at all.
fn write_csv<R: Serialize>(path: &Path, rows: &[R], header: &[&str]) -> Result<()> {
    let mut w = csv::WriterBuilder::new()
        .has_headers(!rows.is_empty())
        .from_writer(Vec::new());
    if rows.is_empty() {
        w.write_record(header)?;
    }
    for r in rows {
        w.serialize(r)?;
    }
    let bytes = w.into_inner().map_err(|e| anyhow::anyhow!("{e}"))?;
    write_atomic(path, &bytes).with_context(|| format!("cannot write {}", path.display()))
}

/// What `report.json` records.
#[derive(Serialize)]
struct Record<'a> {
    pgrad_version: &'static str,
    options: &'a super::ReportOptions,
    anchors: &'a [super::TaskAnchors],
    warnings: Vec<String>,
    /// Each method's settings on each task, resolved (the config its runs share, seed 0), so a
    /// report stands on its own.
    methods: Vec<MethodRecord<'a>>,
}

#[derive(Serialize)]
struct MethodRecord<'a> {
    name: &'a str,
    tasks: Vec<TaskRecord<'a>>,
}

#[derive(Serialize)]
struct TaskRecord<'a> {
    task: &'static str,
    runs: usize,
    config: &'a crate::config::RunConfig,
}

/// A config's settings as tables and legends show them, on one line.
fn settings_line(c: &crate::config::RunConfig) -> String {
    crate::config::SETTINGS
        .iter()
        .filter(|s| s.table.is_some() || s.legend.is_some())
        .filter_map(|s| {
            let value = (s.shown)(c)?;
            let name = s.name();
            Some(if name.is_empty() {
                value
            } else {
                format!("{name} {value}")
            })
        })
        .collect::<Vec<_>>()
        .join(", ")
}

fn interval(estimate: f64, lower: f64, upper: f64) -> String {
    format!("{estimate:.3} [{lower:.3}, {upper:.3}]")
}

/// `report.md`: every table of the report, readable.
pub fn markdown(report: &Report) -> String {
    let o = &report.options;
    let mut md = String::from("# Report\n\n");
    for warning in report.warnings() {
        let _ = writeln!(md, "> **Warning:** {warning}.\n");
    }
    let score = match o.score {
        ScoreKind::Mean => "the mean return over all training episodes".to_string(),
        ScoreKind::Last100 => "the mean return of the last 100 training episodes".to_string(),
        ScoreKind::Eval => format!(
            "the mean return of {} {} evaluation episodes of each run's {} checkpoint (seed {})",
            o.eval_episodes,
            if o.stochastic { "stochastic" } else { "greedy" },
            match o.checkpoint {
                super::CheckpointKind::Final => "final",
                super::CheckpointKind::Best => "best",
            },
            o.eval_seed
        ),
    };
    let _ = writeln!(
        md,
        "Each run is scored by {score}, normalised per task as (score − low)/(high − low). Intervals are \
         {:.0} % stratified-bootstrap percentile intervals ({} replications; {} for profiles and curves; seed {}).\n",
        o.confidence * 100.0,
        o.reps,
        o.curve_reps,
        o.seed
    );
    let x = match report.x() {
        crate::plot::Axis::Episodes => "training episodes",
        crate::plot::Axis::Steps => "environment steps",
    };
    let _ = writeln!(md, "The sample-efficiency curves are drawn against {x}.\n");
    for m in &report.methods {
        let runs: usize = m.tasks.iter().map(|t| t.runs.len()).sum();
        let tasks: Vec<String> = m
            .tasks
            .iter()
            .map(|t| format!("{} ({} runs)", t.config.task_name(), t.runs.len()))
            .collect();
        let _ = writeln!(md, "- **{}**: {runs} runs: {}", m.name, tasks.join(", "));
        for t in &m.tasks {
            let _ = writeln!(md, "  - {}: {}", t.config.task_name(), settings_line(&t.config));
        }
        if !m.unfinished.is_empty() {
            let _ = writeln!(md, "  ({} unfinished run folders left out)", m.unfinished.len());
        }
    }
    md.push_str("\n## Normalisation\n\n");
    md.push_str(&table(
        &[
            column("task", |a: &&super::TaskAnchors| a.task.clone()),
            column("cap", |a: &&super::TaskAnchors| a.max_steps.to_string()),
            column("low", |a: &&super::TaskAnchors| format!("{:.2}", a.anchors.low)),
            column("high", |a: &&super::TaskAnchors| format!("{:.2}", a.anchors.high)),
        ],
        &report.anchors.iter().collect::<Vec<_>>(),
    ));
    md.push_str("\n## Aggregates (normalised)\n\n");
    let names: Vec<&str> = report.methods.iter().map(|m| m.name.as_str()).collect();
    let mut columns = vec![column("method", |n: &&str| n.to_string())];
    for metric in Metric::ALL {
        columns.push(column(metric.title(), move |n: &&str| {
            report
                .aggregates
                .iter()
                .find(|a| a.method == *n && a.metric == metric.name())
                .map_or("–".into(), |a| interval(a.estimate, a.lower, a.upper))
        }));
    }
    md.push_str(&table(&columns, &names));
    if !report.improvement.is_empty() {
        md.push_str("\n## Probability of improvement P(X > Y)\n\n");
        md.push_str(&table(
            &[
                column("X", |r: &&super::ImprovementRow| r.x.clone()),
                column("Y", |r: &&super::ImprovementRow| r.y.clone()),
                column("P(X > Y)", |r: &&super::ImprovementRow| {
                    interval(r.estimate, r.lower, r.upper)
                }),
            ],
            &report.improvement.iter().collect::<Vec<_>>(),
        ));
    }
    md.push_str("\n## Tolerance intervals (90 % of runs, 95 % confidence; raw scores)\n\n");
    md.push_str(&table(
        &[
            column("method", |r: &&super::ToleranceRow| r.method.clone()),
            column("task", |r: &&super::ToleranceRow| r.task.clone()),
            column("runs", |r: &&super::ToleranceRow| r.n.to_string()),
            column("interval", |r: &&super::ToleranceRow| {
                format!("[{:.2}, {:.2}]", r.lower, r.upper)
            }),
        ],
        &report.tolerance.iter().collect::<Vec<_>>(),
    ));
    if !report.welch.is_empty() {
        md.push_str(
            "\n## Welch's t-tests (raw scores; seeds needed to detect the difference at α 0.05, power 0.8)\n\n",
        );
        md.push_str(&table(
            &[
                column("task", |r: &&super::WelchRow| r.task.clone()),
                column("X", |r: &&super::WelchRow| r.x.clone()),
                column("Y", |r: &&super::WelchRow| r.y.clone()),
                column("mean X", |r: &&super::WelchRow| format!("{:.2}", r.mean_x)),
                column("mean Y", |r: &&super::WelchRow| format!("{:.2}", r.mean_y)),
                column("t", |r: &&super::WelchRow| {
                    r.t.map_or("no spread".into(), |t| format!("{t:.3}"))
                }),
                column("dof", |r: &&super::WelchRow| {
                    r.dof.map_or("–".into(), |d| format!("{d:.1}"))
                }),
                column("p", |r: &&super::WelchRow| {
                    r.p.map_or("–".into(), |p| format!("{p:.4}"))
                }),
                column("seeds needed", |r: &&super::WelchRow| match (r.seeds_needed, r.t) {
                    (Some(n), _) => n.to_string(),
                    (None, Some(_)) => "> 10000".into(),
                    (None, None) => "–".into(),
                }),
            ],
            &report.welch.iter().collect::<Vec<_>>(),
        ));
    }
    for s in &report.selections {
        let _ = writeln!(
            md,
            "\n## Best of sweep: {}\n\nThe sweep selects **{}** (mean {:.2} over {} seeds). Configurations that win at least {:.0} % \
             of {} sweeps with their seeds resampled:\n",
            s.sweep.display(),
            s.candidates[0].name,
            s.candidates[0].mean,
            s.candidates[0].seeds,
            LISTED * 100.0,
            super::selection::RESAMPLES
        );
        let listed: Vec<&super::selection::Candidate> = s.candidates.iter().filter(|c| c.wins >= LISTED).collect();
        md.push_str(&table(
            &[
                column("configuration", |c: &&super::selection::Candidate| c.name.clone()),
                column("mean", |c: &&super::selection::Candidate| format!("{:.2}", c.mean)),
                column("seeds", |c: &&super::selection::Candidate| c.seeds.to_string()),
                column("wins", |c: &&super::selection::Candidate| {
                    format!("{:.1} %", 100.0 * c.wins)
                }),
            ],
            &listed,
        ));
        match s.confirmed {
            Some((mean, n)) => {
                let _ = writeln!(
                    md,
                    "\nOn {n} fresh seeds it scores {mean:.2}: the best-of-sweep bias (the sweep's score minus the fresh one) is {:+.2}.",
                    s.candidates[0].mean - mean
                );
            }
            None => md.push_str("\nNo fresh seeds yet: `pgrad sweep … --confirm K` runs them.\n"),
        }
    }
    let figures = if report.methods.len() > 1 {
        "aggregates.png, performance_profile.png, probability_of_improvement.png, sample_efficiency.png"
    } else {
        "aggregates.png, performance_profile.png, sample_efficiency.png"
    };
    let _ = writeln!(
        md,
        "\nFiles: scores.csv, aggregates.csv, probability_of_improvement.csv, performance_profile.csv, \
         sample_efficiency.csv, tolerance.csv, welch.csv, report.json; figures {figures}."
    );
    md.push_str("\n## Figures\n\n");
    for figure in figures.split(", ") {
        let _ = writeln!(
            md,
            "![{}]({figure})\n",
            figure.trim_end_matches(".png").replace('_', " ")
        );
    }
    md
}

/// Every file of `report` in `out` (made if missing).
pub fn write_report(report: &Report, out: &Path) -> Result<()> {
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let csv = |name: &str| out.join(name);
    write_csv(
        &csv("scores.csv"),
        &report.scores,
        &["method", "task", "run", "seed", "score", "normalized"],
    )?;
    write_csv(
        &csv("aggregates.csv"),
        &report.aggregates,
        &["method", "metric", "estimate", "lower", "upper"],
    )?;
    write_csv(
        &csv("probability_of_improvement.csv"),
        &report.improvement,
        &["x", "y", "estimate", "lower", "upper"],
    )?;
    write_csv(
        &csv("performance_profile.csv"),
        &report.profiles,
        &["method", "kind", "tau", "fraction", "lower", "upper"],
    )?;
    write_csv(
        &csv("sample_efficiency.csv"),
        &report.efficiency,
        &["method", "x", "iqm", "lower", "upper"],
    )?;
    write_csv(
        &csv("tolerance.csv"),
        &report.tolerance,
        &["method", "task", "n", "lower", "upper"],
    )?;
    write_csv(
        &csv("welch.csv"),
        &report.welch,
        &["task", "x", "y", "mean_x", "mean_y", "t", "dof", "p", "seeds_needed"],
    )?;
    let record = Record {
        pgrad_version: env!("CARGO_PKG_VERSION"),
        options: &report.options,
        anchors: &report.anchors,
        warnings: report.warnings(),
        methods: report
            .methods
            .iter()
            .map(|m| MethodRecord {
                name: &m.name,
                tasks: m
                    .tasks
                    .iter()
                    .map(|t| TaskRecord {
                        task: t.config.task_name(),
                        runs: t.runs.len(),
                        config: &t.config,
                    })
                    .collect(),
            })
            .collect(),
    };
    write_json_atomic(&out.join("report.json"), &record).context("cannot write report.json")?;
    super::figures::draw_all(report, out)?;
    write_atomic(&out.join("report.md"), markdown(report).as_bytes()).context("cannot write report.md")
}
