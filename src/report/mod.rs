//! `pgrad report`: methods compared with the statistics the field now expects (Agarwal et al.
//! 2021, rliable; Patterson et al. 2024; Colas et al. 2018), from pgrad's own run folders.
//!
//! Each method's runs are scored (`--score`), normalised per task, and summarised by the four
//! aggregates with stratified-bootstrap intervals, the probability of improvement of every pair,
//! performance profiles, sample-efficiency curves, tolerance intervals and Welch's tests. Every
//! bootstrap draws from its own stream of the report's seed, so a report is reproducible.

pub mod aggregate;
pub mod efficiency;
mod figures;
pub mod improvement;
pub mod methods;
pub mod normalize;
pub mod profile;
pub mod selection;
pub mod tolerance;
pub mod warnings;
pub mod welch;
mod write;

pub use methods::parse_method;
pub use write::write_report;

use crate::backend::Backend;
use crate::choices::Choices;
use crate::env::EnvKind;
use crate::evaluate::{evaluate, EvalOptions};
use crate::rng::{self, Stream};
use crate::stats::bootstrap::{self, Interval};
use crate::table::RunResult;
use aggregate::Metric;
use anyhow::Result;
use methods::Method;
use normalize::Anchors;
use profile::ProfileKind;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// What a run's score is.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ScoreKind {
    /// The mean return over all training episodes (the study's "Mean Sum Rewards"): the area
    /// under the learning curve.
    #[default]
    Mean,
    /// The mean return of the last 100 training episodes.
    Last100,
    /// The mean return of an evaluation of a checkpoint (as `pgrad evaluate` runs it).
    Eval,
}

impl Choices for ScoreKind {
    const ALL: &'static [Self] = &[ScoreKind::Mean, ScoreKind::Last100, ScoreKind::Eval];
}

/// Which checkpoint `--score eval` evaluates.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum CheckpointKind {
    /// `checkpoint.pgrad`: the run's last parameters.
    #[default]
    Final,
    /// `best.pgrad`: the parameters at the run's best 100-episode mean.
    Best,
}

impl Choices for CheckpointKind {
    const ALL: &'static [Self] = &[CheckpointKind::Final, CheckpointKind::Best];
}

pub use crate::plot::Axis;

/// How scores are normalised per task.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Normalize {
    /// Raw returns.
    None,
    /// pgrad's anchors ([`normalize::table_anchors`]).
    #[default]
    Table,
    /// A CSV file `task,low,high`.
    File(PathBuf),
}

/// Everything a report was made with: saved as `report.json` beside its outputs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ReportOptions {
    /// (name, folders), in the order given.
    pub methods: Vec<(String, Vec<PathBuf>)>,
    pub score: ScoreKind,
    /// `--score eval`: episodes, greedy or not, which checkpoint, and the evaluation seed.
    pub eval_episodes: usize,
    pub stochastic: bool,
    pub checkpoint: CheckpointKind,
    pub eval_seed: u64,
    pub normalize: Normalize,
    /// Bootstrap replications of the aggregates and the probabilities of improvement.
    pub reps: usize,
    /// Bootstrap replications of the profiles and the curves (rliable's 2,000).
    pub curve_reps: usize,
    pub confidence: f64,
    /// The seed of every bootstrap stream.
    pub seed: u64,
    /// The thresholds of the performance profiles (normalised scores).
    pub tau: Vec<f64>,
    /// Points of the sample-efficiency curves, and what their x counts (`None`: environment
    /// steps where every run had a budget of steps, else episodes; a report's own options hold
    /// the axis it used).
    pub points: usize,
    pub x: Option<Axis>,
    /// The difference Welch's power analysis asks for, in the score's units (none: each pair's
    /// observed difference).
    pub epsilon: Option<f64>,
    /// Sweeps whose best configuration's selection is resampled.
    pub sweeps: Vec<PathBuf>,
}

impl ReportOptions {
    /// The defaults for these methods: rliable's 50,000 replications (2,000 for profiles and
    /// curves), 95 % intervals, τ from 0 to 1 by 0.02, 20 curve points.
    pub fn new(methods: Vec<(String, Vec<PathBuf>)>) -> Self {
        ReportOptions {
            methods,
            score: ScoreKind::Mean,
            eval_episodes: 100,
            stochastic: false,
            checkpoint: CheckpointKind::Final,
            eval_seed: 0,
            normalize: Normalize::Table,
            reps: 50_000,
            curve_reps: 2_000,
            confidence: 0.95,
            seed: 0,
            tau: (0..=50).map(|i| i as f64 / 50.0).collect(),
            points: 20,
            x: None,
            epsilon: None,
            sweeps: Vec::new(),
        }
    }
}

/// A task's anchors as a report used them.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TaskAnchors {
    pub task: String,
    pub max_steps: usize,
    #[serde(flatten)]
    pub anchors: Anchors,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ScoreRow {
    pub method: String,
    pub task: String,
    pub run: String,
    pub seed: u64,
    pub score: f64,
    pub normalized: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AggregateRow {
    pub method: String,
    pub metric: &'static str,
    pub estimate: f64,
    pub lower: f64,
    pub upper: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ImprovementRow {
    pub x: String,
    pub y: String,
    pub estimate: f64,
    pub lower: f64,
    pub upper: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ProfileRow {
    pub method: String,
    pub kind: &'static str,
    pub tau: f64,
    pub fraction: f64,
    pub lower: f64,
    pub upper: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct EfficiencyRow {
    pub method: String,
    pub x: u64,
    pub iqm: f64,
    pub lower: f64,
    pub upper: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ToleranceRow {
    pub method: String,
    pub task: String,
    pub n: usize,
    pub lower: f64,
    pub upper: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct WelchRow {
    pub task: String,
    pub x: String,
    pub y: String,
    pub mean_x: f64,
    pub mean_y: f64,
    /// None (an empty cell) where neither method's runs spread: no test to make.
    pub t: Option<f64>,
    pub dof: Option<f64>,
    pub p: Option<f64>,
    pub seeds_needed: Option<usize>,
}

/// Everything a report computed.
#[derive(Clone, Debug)]
pub struct Report {
    pub options: ReportOptions,
    pub methods: Vec<Method>,
    pub anchors: Vec<TaskAnchors>,
    pub scores: Vec<ScoreRow>,
    pub aggregates: Vec<AggregateRow>,
    pub improvement: Vec<ImprovementRow>,
    pub profiles: Vec<ProfileRow>,
    pub efficiency: Vec<EfficiencyRow>,
    pub tolerance: Vec<ToleranceRow>,
    pub welch: Vec<WelchRow>,
    pub selections: Vec<selection::Selection>,
}

/// The interval of a tolerance interval (Patterson et al.): 90 % of runs, 95 % confidence.
const TOLERANCE_ALPHA: f64 = 0.05;
const TOLERANCE_BETA: f64 = 0.9;
/// Welch's power analysis (Colas et al.): α 0.05, power 0.8, up to 10,000 seeds.
const POWER_ALPHA: f64 = 0.05;
const POWER_BETA: f64 = 0.2;
const MAX_SEEDS: usize = 10_000;

/// The bootstrap stream of statistic `what` (`index` tells its method or pair apart).
fn bootstrap_stream(seed: u64, what: u64, index: usize) -> rand::rngs::StdRng {
    rng::stream(seed, Stream::Bootstrap, (what << 32) | index as u64)
}

/// The score of one run, as `options` asks.
fn score_of(options: &ReportOptions, run: &RunResult) -> Result<f64> {
    Ok(match options.score {
        ScoreKind::Mean => run.summary.mean_return,
        ScoreKind::Last100 => run.summary.last100_mean,
        ScoreKind::Eval => {
            let file = match options.checkpoint {
                CheckpointKind::Final => crate::run::CHECKPOINT_FILE,
                CheckpointKind::Best => crate::run::BEST_CHECKPOINT_FILE,
            };
            if options.checkpoint == CheckpointKind::Best && !run.dir.join(file).exists() {
                crate::bail_usage!(
                    "{} has no {file}: a run writes its best checkpoint once it has 100 episodes (use --checkpoint final)",
                    run.dir.display()
                );
            }
            let opts = EvalOptions {
                episodes: options.eval_episodes,
                greedy: !options.stochastic,
                seed: options.eval_seed,
                max_steps: None,
                backend: Backend::Ndarray,
            };
            evaluate(&run.dir.join(file), &opts)?.mean
        }
    })
}

/// The anchors of every (task, cap) the methods hold.
fn anchors(options: &ReportOptions, methods: &[Method]) -> Result<Vec<TaskAnchors>> {
    let mut keys: Vec<(EnvKind, usize)> = Vec::new();
    for t in methods.iter().flat_map(|m| &m.tasks) {
        if !keys.contains(&(t.env, t.config.max_steps)) {
            keys.push((t.env, t.config.max_steps));
        }
    }
    let from_file = match &options.normalize {
        Normalize::File(path) => normalize::read_anchors(path)?,
        _ => Vec::new(),
    };
    keys.into_iter()
        .map(|(env, max_steps)| {
            let anchors = match &options.normalize {
                Normalize::None => Anchors { low: 0.0, high: 1.0 },
                Normalize::Table => normalize::table_anchors(env, max_steps),
                Normalize::File(path) => match from_file.iter().find(|(task, _)| task == env.name()) {
                    Some((_, a)) => *a,
                    None => crate::bail_usage!("{} has no row for task {env}", path.display()),
                },
            };
            if !(anchors.low.is_finite() && anchors.high.is_finite() && anchors.high != anchors.low) {
                crate::bail_usage!(
                    "{env} at cap {max_steps} cannot be normalised: low {} and high {} (a random policy's return and the solved threshold) must differ; give --normalize none or a FILE",
                    anchors.low,
                    anchors.high
                );
            }
            Ok(TaskAnchors {
                task: env.name().to_string(),
                max_steps,
                anchors,
            })
        })
        .collect()
}

/// The report these options ask for.
pub fn report(options: &ReportOptions) -> Result<Report> {
    if options.methods.is_empty() {
        crate::bail_usage!("a report needs at least one --method NAME=DIR[,DIR…]");
    }
    let mut methods = Vec::new();
    for (name, dirs) in &options.methods {
        if methods.iter().any(|m: &Method| &m.name == name) {
            crate::bail_usage!("method {name} is given twice");
        }
        methods.push(methods::gather(name, dirs, &mut |r| score_of(options, r))?);
    }
    if methods.len() > 1 {
        methods::check_same_tasks(&methods)?;
    }
    let anchors = anchors(options, &methods)?;
    let anchor = |t: &methods::Task| {
        anchors
            .iter()
            .find(|a| a.task == t.env.name() && a.max_steps == t.config.max_steps)
            .map_or(Anchors { low: 0.0, high: 1.0 }, |a| a.anchors)
    };
    // Normalised scores: [method][task][run].
    let normalized: Vec<Vec<Vec<f64>>> = methods
        .iter()
        .map(|m| {
            m.tasks
                .iter()
                .map(|t| t.runs.iter().map(|r| anchor(t).normalize(r.score)).collect())
                .collect()
        })
        .collect();
    let mut scores = Vec::new();
    for (m, norm) in methods.iter().zip(&normalized) {
        for (t, n) in m.tasks.iter().zip(norm) {
            for (r, &v) in t.runs.iter().zip(n) {
                scores.push(ScoreRow {
                    method: m.name.clone(),
                    task: t.env.name().into(),
                    run: methods::run_name(&r.dir),
                    seed: r.seed,
                    score: r.score,
                    normalized: v,
                });
            }
        }
    }
    let (seed, confidence) = (options.seed, options.confidence);
    let mut aggregates = Vec::new();
    for (i, (m, norm)) in methods.iter().zip(&normalized).enumerate() {
        let mut pooled = Vec::new();
        let mut rng = bootstrap_stream(seed, 1, i);
        let intervals = bootstrap::stratified(norm, options.reps, confidence, &mut rng, |s, out| {
            out.extend(Metric::ALL.iter().map(|metric| metric.of(s, &mut pooled)));
        });
        for (metric, ci) in Metric::ALL.iter().zip(intervals) {
            aggregates.push(AggregateRow {
                method: m.name.clone(),
                metric: metric.name(),
                estimate: ci.estimate,
                lower: ci.lower,
                upper: ci.upper,
            });
        }
    }
    let mut improvement = Vec::new();
    for i in 0..methods.len() {
        for j in i + 1..methods.len() {
            let mut rng = bootstrap_stream(seed, 2, i * methods.len() + j);
            let ci = bootstrap::stratified_pair(
                &normalized[i],
                &normalized[j],
                options.reps,
                confidence,
                &mut rng,
                |x, y, out| out.push(improvement::probability_of_improvement(x, y)),
            )[0];
            let row = |x: &Method, y: &Method, ci: Interval| ImprovementRow {
                x: x.name.clone(),
                y: y.name.clone(),
                estimate: ci.estimate,
                lower: ci.lower,
                upper: ci.upper,
            };
            improvement.push(row(&methods[i], &methods[j], ci));
            // P(Y > X) = 1 − P(X > Y) on every replicate (a tie counts ½ either way).
            let mirrored = Interval {
                estimate: 1.0 - ci.estimate,
                lower: 1.0 - ci.upper,
                upper: 1.0 - ci.lower,
            };
            improvement.push(row(&methods[j], &methods[i], mirrored));
        }
    }
    let mut profiles = Vec::new();
    for (i, (m, norm)) in methods.iter().zip(&normalized).enumerate() {
        for (k, kind) in ProfileKind::ALL.iter().enumerate() {
            let mut rng = bootstrap_stream(seed, 3, 2 * i + k);
            let intervals = bootstrap::stratified(norm, options.curve_reps, confidence, &mut rng, |s, out| {
                profile::profile(*kind, s, &options.tau, out)
            });
            for (tau, ci) in options.tau.iter().zip(intervals) {
                profiles.push(ProfileRow {
                    method: m.name.clone(),
                    kind: kind.name(),
                    tau: *tau,
                    fraction: ci.estimate,
                    lower: ci.lower,
                    upper: ci.upper,
                });
            }
        }
    }
    // Methods run on one budget of steps are compared along it: their episodes are not alike.
    let on_steps = methods
        .iter()
        .flat_map(|m| &m.tasks)
        .all(|t| t.config.timesteps.is_some());
    let x = options.x.unwrap_or(if on_steps { Axis::Steps } else { Axis::Episodes });
    let mut efficiency_rows = Vec::new();
    for (i, m) in methods.iter().enumerate() {
        let mut rng = bootstrap_stream(seed, 4, i);
        let curve = efficiency::curve(m, &anchor, x, options.points, options.curve_reps, confidence, &mut rng);
        efficiency_rows.extend(curve.into_iter().map(|(x, ci)| EfficiencyRow {
            method: m.name.clone(),
            x,
            iqm: ci.estimate,
            lower: ci.lower,
            upper: ci.upper,
        }));
    }
    let mut tolerance_rows = Vec::new();
    for m in &methods {
        for t in &m.tasks {
            let raw: Vec<f64> = t.runs.iter().map(|r| r.score).collect();
            let (lower, upper) = tolerance::tolerance_interval(&raw, TOLERANCE_ALPHA, TOLERANCE_BETA);
            tolerance_rows.push(ToleranceRow {
                method: m.name.clone(),
                task: t.env.name().into(),
                n: raw.len(),
                lower,
                upper,
            });
        }
    }
    let mut welch_rows = Vec::new();
    for (ti, task) in methods[0].tasks.iter().enumerate() {
        for i in 0..methods.len() {
            for j in i + 1..methods.len() {
                let raw = |m: &Method| -> Vec<f64> { m.tasks[ti].runs.iter().map(|r| r.score).collect() };
                let (x, y) = (raw(&methods[i]), raw(&methods[j]));
                let w = welch::welch(&x, &y);
                let (mean_x, mean_y) = (crate::stats::mean(&x), crate::stats::mean(&y));
                let epsilon = options.epsilon.unwrap_or((mean_x - mean_y).abs());
                let (sx, sy) = (crate::stats::sample_std(&x), crate::stats::sample_std(&y));
                welch_rows.push(WelchRow {
                    task: task.env.name().into(),
                    x: methods[i].name.clone(),
                    y: methods[j].name.clone(),
                    mean_x,
                    mean_y,
                    t: w.map(|w| w.t),
                    dof: w.map(|w| w.dof),
                    p: w.map(|w| w.p),
                    seeds_needed: welch::seeds_needed(sx, sy, epsilon, POWER_ALPHA, POWER_BETA, MAX_SEEDS),
                });
            }
        }
    }
    let selections = options
        .sweeps
        .iter()
        .enumerate()
        .map(|(i, dir)| selection::select(dir, selection::RESAMPLES, &mut bootstrap_stream(seed, 5, i)))
        .collect::<Result<Vec<_>>>()?;
    Ok(Report {
        options: ReportOptions {
            x: Some(x),
            ..options.clone()
        },
        methods,
        anchors,
        scores,
        aggregates,
        improvement,
        profiles,
        efficiency: efficiency_rows,
        tolerance: tolerance_rows,
        welch: welch_rows,
        selections,
    })
}
