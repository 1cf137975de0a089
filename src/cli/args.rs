//! Command-line definitions: clap's structs and their value parsers (turning them into configs is `to_config.rs`'s).

// The doc comments here are `--help` text, where `<env>` is a placeholder, not HTML.
#![allow(rustdoc::invalid_html_tags)]

use clap::builder::RangedU64ValueParser;
use pgrad::backend::Backend;
use pgrad::config::flags::{at_least, choice, heading, non_negative, task_choice};
use pgrad::config::{parse_step_size, TrainSettings};
use pgrad::env::Task;
use pgrad::param::Hidden;
use pgrad::sweep::{parse_seeds, parse_shard_arg, parse_vectorise, ShardArg, Vectorise};
use std::path::PathBuf;

#[derive(clap::Parser, Debug)]
#[command(
    name = "pgrad",
    version,
    about = "Policy-gradient RL: REINFORCE and actor-critic (with eligibility traces) as Sutton & Barto's chapter 13 writes them, A2C and PPO as Stable-Baselines3 runs them; softmax and Gaussian policies, linear or neural, on Gymnasium-exact classic control, with Burn"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(clap::Subcommand, Debug)]
pub enum Command {
    /// Train one run (defaults: the study's best CartPole setting, linear REINFORCE with baseline).
    Train(TrainArgs),
    /// Train a grid of step sizes, Fourier orders, hidden sizes and seeds in parallel, and tabulate.
    Sweep(SweepArgs),
    /// Tabulate the runs found in sweep or run folders (e.g. the shards of one sweep).
    Table(TableArgs),
    /// Draw learning curves, the exploration plot or loss curves from run or sweep folders.
    Plot(PlotArgs),
    /// Run a saved policy without learning and report its returns.
    Evaluate(EvaluateArgs),
    /// Compare methods with IQM, median, mean and optimality gap (stratified bootstrap CIs),
    /// probability of improvement, performance profiles, tolerance intervals and Welch's tests.
    Report(ReportArgs),
    /// Watch a saved policy: one episode as an animated GIF (or an SVG strip of frames).
    Render(RenderArgs),
    /// Replay recorded Gymnasium transitions one step at a time and compare the physics.
    VerifyEnv(VerifyArgs),
    /// Measure training speed (env steps/s, time per step, peak memory) on fixed workloads.
    Bench(BenchArgs),
    /// One work item of a parallel sweep, ordered as JSON on stdin (started by `pgrad sweep`).
    #[command(hide = true)]
    SweepWorker,
    /// Print the name of the matmul kernels this binary runs on this CPU (the golden records'
    /// folder under tests/golden/).
    #[command(hide = true)]
    Kernel,
}

#[derive(clap::Args, Debug)]
pub struct BenchArgs {
    /// Episodes per training run.
    #[arg(long, default_value_t = 300, value_parser = at_least(1), allow_negative_numbers = true)]
    pub episodes: usize,
    /// Runs per workload and backend (the median is reported); at least 3 for a stable median.
    #[arg(long, default_value_t = 3, value_parser = at_least(1), allow_negative_numbers = true)]
    pub repeats: usize,
    /// Backends to measure, comma-separated.
    #[arg(long, value_parser = choice::<Backend>(), value_delimiter = ',', default_value = "ndarray,flex")]
    pub backend: Vec<Backend>,
    /// Print JSON instead of a markdown table.
    #[arg(long)]
    pub json: bool,
    /// What to measure: `solo` (one run per workload, time split per step), `vectorised` (one seed
    /// against --seeds seeds, batched and separate), or both.
    #[arg(long, value_enum, value_delimiter = ',', default_value = "solo,vectorised")]
    pub suite: Vec<Suite>,
    /// Seeds of the vectorised suite.
    #[arg(long, default_value_t = 16, value_parser = RangedU64ValueParser::<usize>::new().range(2..=pgrad::sweep::MAX_VECTORISE as u64), allow_negative_numbers = true)]
    pub seeds: usize,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Suite {
    Solo,
    Vectorised,
}

/// Everything about a run that a sweep does not vary: the library's typed settings (their
/// docs are the flags' help), and the terminal's.
#[derive(clap::Args, Debug, Clone)]
pub struct SettingsArgs {
    #[command(flatten)]
    pub train: TrainSettings,
    /// No progress output.
    #[arg(long, help_heading = heading::OUTPUTS)]
    pub quiet: bool,
}

/// What a run writes besides its records: resumable checkpoints while it trains, and its
/// TensorBoard log (none of this changes results).
#[derive(clap::Args, Debug, Clone)]
pub struct OutputArgs {
    /// Also write a resumable checkpoint every N episodes, or for a2c and ppo every N environment
    /// steps
    /// (a run killed outright resumes from its last one) [default: only by wall time].
    #[arg(long, value_parser = at_least(1), allow_negative_numbers = true, help_heading = heading::OUTPUTS)]
    pub checkpoint_every: Option<usize>,
    /// Write a resumable checkpoint at least every M minutes of a run's wall time (0 = after
    /// every episode, or for a2c and ppo every update).
    #[arg(long, default_value_t = 5.0, value_parser = non_negative, allow_negative_numbers = true, help_heading = heading::OUTPUTS)]
    pub checkpoint_minutes: f64,
    /// Write no TensorBoard log (by default each run logs into tb/ in its folder).
    #[arg(long, help_heading = heading::OUTPUTS)]
    pub no_tensorboard: bool,
}

#[derive(clap::Args, Debug, Clone)]
pub struct TrainArgs {
    #[command(flatten)]
    pub settings: SettingsArgs,
    #[command(flatten)]
    pub run: RunArgs,
    #[command(flatten)]
    pub outputs: OutputArgs,
    /// Run folder [default: runs/<env>__<algo>__<param>__s<seed>].
    #[arg(long, help_heading = heading::OUTPUTS)]
    pub out: Option<PathBuf>,
    /// Replace a run already in the output folder.
    #[arg(long, help_heading = heading::OUTPUTS)]
    pub force: bool,
    /// Continue the interrupted run in this folder (its own config.json is used; other run
    /// settings on the command line are ignored).
    #[arg(long, conflicts_with_all = ["out", "force"], help_heading = heading::OUTPUTS)]
    pub resume: Option<PathBuf>,
    /// Stop after N episodes of this session exactly as Ctrl-C would (exit 130; continue with
    /// --resume): for schedulers that grant time slots. a2c and ppo stop at the end of the rollout in
    /// which the N-th episode ended.
    #[arg(long, value_parser = at_least(1), allow_negative_numbers = true, help_heading = heading::OUTPUTS)]
    pub pause_after: Option<usize>,
}

/// The settings of one run that a sweep makes a grid of.
#[derive(clap::Args, Debug, Clone)]
pub struct RunArgs {
    /// Hidden units of the MLPs, layer by layer: 128, or 64x64 for two layers [default: 128 for
    /// REINFORCE; 64 (CartPole) / 100 (Acrobot) for actor-critic].
    #[arg(long, value_parser = Hidden::parse, allow_negative_numbers = true, help_heading = heading::MODULES)]
    pub hidden: Option<Hidden>,
    /// Fourier order M of the linear value [default: 15; with --profile study, 5 for REINFORCE
    /// and 3 for actor-critic].
    #[arg(long, allow_negative_numbers = true, help_heading = heading::MODULES)]
    pub fourier_order: Option<usize>,
    /// Policy step size α_θ (e.g. 0.01, 1e-3, 2^-12) [default: 0.01; a2c, ppo: see --learning-rate].
    #[arg(long, value_parser = parse_step_size, allow_negative_numbers = true, help_heading = heading::ALGORITHM)]
    pub alpha_theta: Option<f64>,
    /// Value step size α_w [default: 0.001].
    #[arg(long, value_parser = parse_step_size, allow_negative_numbers = true, help_heading = heading::ALGORITHM)]
    pub alpha_w: Option<f64>,
    /// The run's seed: every random number it draws comes from streams seeded by it.
    #[arg(long, default_value_t = 0, allow_negative_numbers = true, help_heading = heading::TASK)]
    pub seed: u64,
}

#[derive(clap::Args, Debug, Clone)]
pub struct SweepArgs {
    #[command(flatten)]
    pub settings: SettingsArgs,
    /// Policy step sizes, comma-separated (e.g. 0.0001,0.001,0.01 or 2^-12,2^-14).
    #[arg(long, value_delimiter = ',', value_parser = parse_step_size, allow_negative_numbers = true)]
    pub alpha_theta: Vec<f64>,
    /// Value step sizes, comma-separated.
    #[arg(long, value_delimiter = ',', value_parser = parse_step_size, allow_negative_numbers = true)]
    pub alpha_w: Vec<f64>,
    /// Pair the i-th --alpha-theta with the i-th --alpha-w (the study's network grids) instead
    /// of running every combination.
    #[arg(long)]
    pub paired: bool,
    /// Fourier orders M, comma-separated.
    #[arg(long, value_delimiter = ',', allow_negative_numbers = true)]
    pub fourier_order: Vec<usize>,
    /// Hidden sizes, comma-separated; 64x64 is two layers (so 64,64x64 is two configurations).
    #[arg(long, value_delimiter = ',', value_parser = Hidden::parse, allow_negative_numbers = true)]
    pub hidden: Vec<Hidden>,
    /// Seeds: a list and/or ranges, e.g. 0..5 (0 to 4) or 0,3,7 [default: 0].
    #[arg(long, value_parser = seed_list)]
    pub seeds: Option<SeedList>,
    /// A TOML or JSON file with any of alpha_theta, alpha_w, fourier_order, hidden, seeds (lists);
    /// flags given on the command line take precedence.
    #[arg(long)]
    pub grid: Option<PathBuf>,
    /// Runs at once [default: the number of cores].
    #[arg(long, value_parser = at_least(1), allow_negative_numbers = true)]
    pub jobs: Option<usize>,
    /// Run only the K-th of N deterministic slices of the grid, e.g. 2/4.
    /// With `auto`: the slice of this scheduler task, from Slurm's SLURM_ARRAY_TASK_* variables,
    /// a Kubernetes Indexed Job's JOB_COMPLETION_INDEX (with --shards N or PGRAD_SHARDS), or
    /// PGRAD_SHARD=K/N; with none of them, an error.
    #[arg(long, value_parser = parse_shard_arg)]
    pub shard: Option<ShardArg>,
    /// The number of shards, for `--shard auto` where the scheduler does not say it (a Kubernetes
    /// Indexed Job: its `completions`); checked against the scheduler's count where it does.
    #[arg(long, value_parser = at_least(1), allow_negative_numbers = true)]
    pub shards: Option<usize>,
    /// Train up to K fresh runs whose parameters share one shape as one batched model, or `auto`
    /// (each shape's runs dealt into --jobs batches); every run's records equal those of the run
    /// alone. 1 = off.
    #[arg(long, value_parser = parse_vectorise, default_value = "1", allow_negative_numbers = true)]
    pub vectorise: Vectorise,
    /// Sweep folder [default: sweeps/<env>__<algo>__<param>].
    #[arg(long)]
    pub out: Option<PathBuf>,
    #[command(flatten)]
    pub outputs: OutputArgs,
    /// Then re-run the selected configuration (the best mean return) on K fresh seeds into
    /// <out>/confirm, and print its score beside the sweep's: the best-of-sweep bias.
    #[arg(long, value_parser = at_least(1), allow_negative_numbers = true)]
    pub confirm: Option<usize>,
}

/// One `--seeds` value (clap would read an `Option<Vec<_>>` as repeated values).
#[derive(Clone, Debug)]
pub struct SeedList(pub Vec<u64>);

fn seed_list(s: &str) -> Result<SeedList, String> {
    parse_seeds(s).map(SeedList)
}

#[derive(clap::Args, Debug)]
pub struct TableArgs {
    /// Sweep folders, run folders, or folders holding run folders.
    #[arg(required = true)]
    pub dirs: Vec<PathBuf>,
    /// Write table.csv and table.md into this folder.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// A reference table (CSV: alpha_theta, alpha_w, mean_return, and optionally fourier_order,
    /// hidden, std_return), e.g. the study's Table 1: each of its rows beside pgrad's row of the
    /// same configuration, and whether it lies within 3 standard deviations of pgrad's mean over
    /// seeds (printed, and written as comparison.csv and comparison.md with --out).
    #[arg(long)]
    pub reference: Option<PathBuf>,
    /// A run or sweep folder of one configuration: every configuration of the table against it
    /// (printed, and written as ablation.md with --out), e.g. the study's profile against the
    /// same runs with one of its choices off.
    #[arg(long)]
    pub baseline: Option<PathBuf>,
}

#[derive(clap::Args, Debug)]
pub struct PlotArgs {
    /// Run or sweep folders; runs that differ only by seed are drawn as one mean line.
    #[arg(required = true)]
    pub dirs: Vec<PathBuf>,
    /// What to draw: learning curves, the study's exploration plot, or the updates' losses.
    #[arg(long, value_parser = choice::<pgrad::plot::Kind>(), default_value = "curves")]
    pub kind: pgrad::plot::Kind,
    /// Output file: .png or .svg.
    #[arg(long)]
    pub out: PathBuf,
    /// Trailing moving average over W episodes (1 = raw).
    #[arg(long, default_value_t = 1, value_parser = at_least(1), allow_negative_numbers = true)]
    pub smooth: usize,
    /// Band across seeds: ±1 std, a 95% bootstrap confidence interval of the mean, or none.
    #[arg(long, value_parser = choice::<pgrad::plot::Band>(), default_value = "std")]
    pub band: pgrad::plot::Band,
    /// Figure title [default: from the runs].
    #[arg(long)]
    pub title: Option<String>,
    /// A horizontal reference line on the return axis, VALUE or VALUE=LABEL (e.g.
    /// "-11.6=v*(s0)"); repeatable. Curves only.
    #[arg(long, value_parser = pgrad::plot::parse_hline, allow_hyphen_values = true)]
    pub hline: Vec<(f64, String)>,
    /// The x axis: episodes, or the runs' environment steps (over all their environments; runs
    /// compared on one budget). Curves and losses.
    #[arg(long, value_parser = choice::<pgrad::plot::Axis>(), default_value = "episodes")]
    pub x: pgrad::plot::Axis,
}

#[derive(clap::Args, Debug)]
pub struct EvaluateArgs {
    /// A run folder (its checkpoint.pgrad) or a .pgrad checkpoint file.
    pub path: PathBuf,
    /// Episodes to run.
    #[arg(long, default_value_t = 100, value_parser = at_least(1), allow_negative_numbers = true)]
    pub episodes: usize,
    /// Act with the most probable action, μ for a Gaussian (the default).
    #[arg(long, conflicts_with = "stochastic")]
    pub greedy: bool,
    /// Sample actions from π.
    #[arg(long)]
    pub stochastic: bool,
    /// The seed of the episodes' starts (and of the actions drawn with --stochastic).
    #[arg(long, default_value_t = 0, allow_negative_numbers = true)]
    pub seed: u64,
    /// Episode cap [default: the one the policy was trained with].
    #[arg(long, value_parser = at_least(1), allow_negative_numbers = true)]
    pub max_steps: Option<usize>,
    /// Also write per-episode returns to this CSV file.
    #[arg(long)]
    pub csv: Option<PathBuf>,
    /// The Burn backend the policy runs on.
    #[arg(long, value_parser = choice::<Backend>(), default_value = "ndarray")]
    pub backend: Backend,
}

/// A fraction in (0, 1).
fn fraction(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(x) if x > 0.0 && x < 1.0 => Ok(x),
        _ => Err(format!("must be a number in (0, 1), got {s:?}")),
    }
}

/// A finite number.
fn finite(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(x) if x.is_finite() => Ok(x),
        _ => Err(format!("must be a finite number, got {s:?}")),
    }
}

/// `none`, `table`, or a CSV file `task,low,high`.
fn parse_normalize(s: &str) -> Result<pgrad::report::Normalize, String> {
    Ok(match s {
        "none" => pgrad::report::Normalize::None,
        "table" => pgrad::report::Normalize::Table,
        path => pgrad::report::Normalize::File(PathBuf::from(path)),
    })
}

#[derive(clap::Args, Debug)]
pub struct ReportArgs {
    /// A method: a name and its run folders, sweep folders or subsets of a sweep's runs
    /// (NAME=DIR[,DIR…]); repeatable. Its runs on one task must differ only in their seed.
    #[arg(long = "method", value_parser = pgrad::report::parse_method)]
    pub methods: Vec<(String, Vec<PathBuf>)>,
    /// A run's score: its mean return over all training episodes, over the last 100, or an
    /// evaluation of its checkpoint.
    #[arg(long, value_parser = choice::<pgrad::report::ScoreKind>(), default_value = "mean")]
    pub score: pgrad::report::ScoreKind,
    /// `--score eval`: evaluation episodes per run.
    #[arg(long, default_value_t = 100, value_parser = at_least(1), allow_negative_numbers = true)]
    pub eval_episodes: usize,
    /// `--score eval`: sample actions from π (greedy by default).
    #[arg(long)]
    pub stochastic: bool,
    /// `--score eval`: the final checkpoint or the best one.
    #[arg(long, value_parser = choice::<pgrad::report::CheckpointKind>(), default_value = "final")]
    pub checkpoint: pgrad::report::CheckpointKind,
    /// `--score eval`: the seed of the evaluation episodes.
    #[arg(long, default_value_t = 0, allow_negative_numbers = true)]
    pub eval_seed: u64,
    /// Per-task normalisation: none, pgrad's table (a random policy's return to the solved
    /// threshold), or a CSV file with columns task,low,high.
    #[arg(long, value_parser = parse_normalize, default_value = "table")]
    pub normalize: pgrad::report::Normalize,
    /// Bootstrap replications of the aggregates and the probabilities of improvement.
    #[arg(long, default_value_t = 50_000, value_parser = at_least(100), allow_negative_numbers = true)]
    pub reps: usize,
    /// Bootstrap replications of the performance profiles and the sample-efficiency curves.
    #[arg(long, default_value_t = 2_000, value_parser = at_least(100), allow_negative_numbers = true)]
    pub curve_reps: usize,
    /// The intervals' confidence.
    #[arg(long, default_value_t = 0.95, value_parser = fraction, allow_negative_numbers = true)]
    pub confidence: f64,
    /// The seed of every bootstrap stream.
    #[arg(long, default_value_t = 0, allow_negative_numbers = true)]
    pub seed: u64,
    /// Thresholds of the performance profiles, comma-separated [default: 0 to 1 by 0.02].
    #[arg(long, value_delimiter = ',', value_parser = finite, allow_negative_numbers = true)]
    pub tau: Vec<f64>,
    /// Points of the sample-efficiency curves.
    #[arg(long, default_value_t = 20, value_parser = at_least(1), allow_negative_numbers = true)]
    pub points: usize,
    /// What the sample-efficiency curves' x counts [default: steps where every run had a budget
    /// of environment steps (--timesteps), else episodes].
    #[arg(long, value_parser = choice::<pgrad::report::Axis>())]
    pub x: Option<pgrad::report::Axis>,
    /// The difference Welch's power analysis asks seeds for, in the score's units [default:
    /// each pair's observed difference].
    #[arg(long, value_parser = finite, allow_negative_numbers = true)]
    pub epsilon: Option<f64>,
    /// A sweep whose best configuration's selection to resample (the best-of-sweep bias);
    /// repeatable.
    #[arg(long = "sweep")]
    pub sweeps: Vec<PathBuf>,
    /// Output folder [default: reports/<method>__<method>…].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print pgrad's normalisation table (every environment at its default cap) and exit.
    #[arg(long)]
    pub normalization_table: bool,
}

#[derive(clap::Args, Debug)]
pub struct RenderArgs {
    /// A run folder (its checkpoint.pgrad) or a .pgrad checkpoint file.
    pub path: PathBuf,
    /// Output: .gif (every step a frame) or .svg (a strip of up to 12 frames).
    #[arg(long)]
    pub out: PathBuf,
    /// Act with the most probable action, μ for a Gaussian (the default).
    #[arg(long, conflicts_with = "stochastic")]
    pub greedy: bool,
    /// Sample actions from π.
    #[arg(long)]
    pub stochastic: bool,
    /// The seed of the episodes' starts (and of the actions drawn with --stochastic).
    #[arg(long, default_value_t = 0, allow_negative_numbers = true)]
    pub seed: u64,
    /// Episode cap [default: the one the policy was trained with].
    #[arg(long, value_parser = at_least(1), allow_negative_numbers = true)]
    pub max_steps: Option<usize>,
    /// GIF frames per second.
    #[arg(long, default_value_t = 30, value_parser = RangedU64ValueParser::<u32>::new().range(1..=100), allow_negative_numbers = true)]
    pub fps: u32,
    /// Also write the episode (states, actions, rewards, π(a|s)) in verify-env's columns.
    #[arg(long)]
    pub csv: Option<PathBuf>,
    /// The Burn backend the policy runs on.
    #[arg(long, value_parser = choice::<Backend>(), default_value = "ndarray")]
    pub backend: Backend,
}

#[derive(clap::Args, Debug)]
pub struct VerifyArgs {
    /// The environment whose physics to compare with the recorded transitions (a short name or
    /// a Gymnasium ID).
    #[arg(long, value_parser = task_choice())]
    pub env: Task,
    /// CSV of recorded transitions (see scripts/record_gym.py).
    pub file: PathBuf,
    /// Largest accepted absolute state error.
    #[arg(long, default_value_t = 1e-9, value_parser = non_negative, allow_negative_numbers = true)]
    pub tolerance: f64,
}
