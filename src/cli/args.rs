//! Command-line definitions: clap's structs and their value parsers (turning them into configs is `to_config.rs`'s).

// The doc comments here are `--help` text, where `<env>` is a placeholder, not HTML.
#![allow(rustdoc::invalid_html_tags)]

use clap::builder::{PossibleValuesParser, RangedU64ValueParser, TypedValueParser};
use pgrad::backend::Backend;
use pgrad::choices::Choices;
use pgrad::config::{
    parse_step_size, Algo, Baseline, ParamKind, PolicyFeatures, Profile, Schedule, StudyChoice, ValueInput,
};
use pgrad::env::EnvKind;
use pgrad::learn::{OptimizerKind, Truncation, UpdateMode};
use pgrad::param::{Activation, Distribution, FourierKind, Hidden, Init, LogStd};
use pgrad::sweep::{parse_seeds, parse_shard_arg, parse_vectorise, ShardArg, Vectorise};
use std::path::PathBuf;

/// `--algo`'s long help: each algorithm's line of the registry.
fn algorithms_help() -> String {
    let lines: Vec<String> = pgrad::config::registry::DESCRIPTIONS
        .iter()
        .map(|d| format!("  {}: {}", d.name, d.summary))
        .collect();
    format!("The algorithm:\n{}", lines.join("\n"))
}

/// A count of at least `min`, checked by clap: the one home of a flag's range.
fn at_least(min: u64) -> RangedU64ValueParser<usize> {
    RangedU64ValueParser::new().range(min..)
}

/// A number ≥ 0 (not NaN).
fn non_negative(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(x) if x >= 0.0 && x.is_finite() => Ok(x),
        _ => Err(format!("must be a number ≥ 0, got {s:?}")),
    }
}

/// A flag that takes one of a setting's names (those `config.json` uses).
fn choice<T: Choices + Send + Sync>() -> impl TypedValueParser<Value = T> {
    // Names made once per flag at start-up; clap keeps them for the process.
    let names: Vec<&'static str> = T::ALL
        .iter()
        .map(|v| &*Box::leak(v.choice_name().into_boxed_str()))
        .collect();
    PossibleValuesParser::new(names).map(|name| {
        *T::ALL
            .iter()
            .find(|v| v.choice_name() == name)
            .expect("clap accepts only the listed names")
    })
}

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

/// Everything about a run that a sweep does not vary.
#[derive(clap::Args, Debug, Clone)]
pub struct SettingsArgs {
    #[arg(long, value_parser = choice::<EnvKind>(), default_value = "cartpole")]
    pub env: EnvKind,
    /// The algorithm (what each is: `--help`).
    #[arg(long, value_parser = choice::<Algo>(), default_value = "reinforce", long_help = algorithms_help())]
    pub algo: Algo,
    /// Parameterisation of both policy and value [default: linear; mlp for a2c and ppo].
    #[arg(long, value_parser = choice::<ParamKind>())]
    pub param: Option<ParamKind>,
    /// Policy parameterisation (overrides --param).
    #[arg(long, value_parser = choice::<ParamKind>())]
    pub policy: Option<ParamKind>,
    /// What π is over the actions: a softmax over discrete actions or a Gaussian over a real one
    /// (S&B §13.7: μ and ln σ as the policy's two outputs) [default: the environment's kind].
    #[arg(long, value_parser = choice::<Distribution>())]
    pub distribution: Option<Distribution>,
    /// A Gaussian network's ln σ: its second output, ln σ(s, θ), or one parameter initialised at
    /// 0, whatever the state (Stable-Baselines3's log_std) [default: parameter for a2c and ppo,
    /// output for the others].
    #[arg(long, value_parser = choice::<LogStd>())]
    pub log_std: Option<LogStd>,
    /// Value parameterisation (overrides --param).
    #[arg(long, value_parser = choice::<ParamKind>())]
    pub value: Option<ParamKind>,
    /// REINFORCE: with the learned value as baseline (Algorithm 1), or none (the box before it:
    /// no value module, no α_w, no value loss).
    #[arg(long, value_parser = choice::<Baseline>(), default_value = "value")]
    pub baseline: Baseline,
    /// Features of the linear policy.
    #[arg(long, value_parser = choice::<PolicyFeatures>(), default_value = "obs")]
    pub policy_features: PolicyFeatures,
    /// θ of the linear policy at the start, comma-separated, row-major [action, feature]
    /// [default: 0] (the book's short-corridor figures: 1.47,-1.47, π(right) ≈ 0.05).
    #[arg(long, value_delimiter = ',', allow_negative_numbers = true)]
    pub initial_theta: Option<Vec<f64>>,
    /// Fourier basis of the linear value: the study's uncoupled one, or the full coupled basis
    /// with per-feature step sizes α/‖c‖.
    #[arg(long, value_parser = choice::<FourierKind>(), default_value = "uncoupled")]
    pub fourier_basis: FourierKind,
    /// What the Fourier basis reads: the observation, or the raw state (Acrobot: the two angles
    /// and velocities instead of cos/sin pairs).
    #[arg(long, value_parser = choice::<ValueInput>(), default_value = "obs")]
    pub value_input: ValueInput,
    /// Discount γ in [0, 1] [default: 0.99; 1 on the short corridor, as in the book; 0.99 for
    /// a2c and ppo everywhere, as Stable-Baselines3].
    #[arg(long, allow_negative_numbers = true)]
    pub gamma: Option<f64>,
    /// The budget of reinforce and actor-critic, in episodes [default: 500, unless --timesteps].
    #[arg(long, allow_negative_numbers = true)]
    pub episodes: Option<usize>,
    /// The budget of a2c and ppo, in environment steps over all its environments (the last rollout is
    /// finished) [default: 100000]; reinforce and actor-critic take it instead of --episodes (the
    /// episode in which the run's steps reach it is finished).
    #[arg(long, value_parser = parse_count, allow_negative_numbers = true)]
    pub timesteps: Option<u64>,
    /// a2c, ppo: environments stepped in lock-step, each with its own reset stream [default: 1].
    #[arg(long, allow_negative_numbers = true)]
    pub envs: Option<usize>,
    /// a2c, ppo: steps of each environment per rollout [default: 5; 2048 for ppo].
    #[arg(long, allow_negative_numbers = true)]
    pub n_steps: Option<usize>,
    /// a2c, ppo: GAE's λ in [0, 1] (1: n-step returns; 0: one-step TD) [default: 1; 0.95 for
    /// ppo].
    #[arg(long, allow_negative_numbers = true)]
    pub gae_lambda: Option<f64>,
    /// a2c, ppo: the entropy bonus's weight [default: 0].
    #[arg(long, allow_negative_numbers = true)]
    pub ent_coef: Option<f64>,
    /// a2c, ppo: the value loss's weight [default: 0.5].
    #[arg(long, allow_negative_numbers = true)]
    pub vf_coef: Option<f64>,
    /// a2c, ppo: clip each gradient step's global norm (policy and value together) at this
    /// [default: 0.5].
    #[arg(long, allow_negative_numbers = true)]
    pub max_grad_norm: Option<f64>,
    /// a2c, ppo: normalise the advantages over each update's batch (PPO's: each minibatch of
    /// more than one sample); `--normalize-advantage false` turns it off [default: off for a2c,
    /// on for ppo].
    #[arg(long, num_args = 0..=1, default_missing_value = "true", value_parser = clap::value_parser!(bool))]
    pub normalize_advantage: Option<bool>,
    /// a2c, ppo: normalise observations (running mean and variance, clipped at ±10) and rewards (by
    /// the running standard deviation of the discounted return, clipped at ±10) as
    /// Stable-Baselines3's VecNormalize does; the statistics are saved with the checkpoint.
    #[arg(long)]
    pub normalize: bool,
    /// a2c, ppo: the learning rate of its one optimiser, constant (0.0007) or linear to 0 over
    /// the budget as the zoo writes it (lin_0.0007) [default: 0.0007 for a2c, 0.0003 for ppo].
    #[arg(long, value_parser = parse_schedule, allow_negative_numbers = true)]
    pub learning_rate: Option<(f64, Schedule)>,
    /// ppo: samples per gradient step; each epoch's last minibatch may be short [default: 64].
    #[arg(long, allow_negative_numbers = true)]
    pub batch_size: Option<usize>,
    /// ppo: passes over each rollout [default: 10].
    #[arg(long, allow_negative_numbers = true)]
    pub n_epochs: Option<usize>,
    /// ppo: ε of the clipped surrogate, constant (0.2) or linear to 0 over the budget (lin_0.2)
    /// [default: 0.2].
    #[arg(long, value_parser = parse_schedule, allow_negative_numbers = true)]
    pub clip_range: Option<(f64, Schedule)>,
    /// ppo: clip each value prediction to ± this around the rollout's [default: no clipping].
    #[arg(long, allow_negative_numbers = true)]
    pub clip_range_vf: Option<f64>,
    /// ppo: stop training on a rollout once a minibatch's approx_kl exceeds 1.5 × this, checked
    /// before each step [default: no limit].
    #[arg(long, allow_negative_numbers = true)]
    pub target_kl: Option<f64>,
    /// Episode cap (a time limit: truncation, not termination) [default: the environment's: 200
    /// CartPole, 500 Acrobot, 1000 short corridor, 200 MountainCar, 999 MountainCarContinuous,
    /// 200 Pendulum].
    #[arg(long, allow_negative_numbers = true)]
    pub max_steps: Option<usize>,
    /// REINFORCE: sequential per-step updates (the pseudo-code) or one batched update per episode.
    #[arg(long, value_parser = choice::<UpdateMode>(), default_value = "step")]
    pub update: UpdateMode,
    /// REINFORCE: bootstrap the return of a time-limited episode with v̂(S_T), or use the plain
    /// Monte-Carlo return as the study did.
    #[arg(long, value_parser = choice::<Truncation>(), default_value = "ignore")]
    pub truncation: Truncation,
    /// REINFORCE: drop Algorithm 1's γ^t factor from the θ update.
    #[arg(long)]
    pub no_gamma_t: bool,
    /// Actor-critic: decay λ^θ of the policy's eligibility trace, in [0, 1] [default: 0, one-step].
    #[arg(long, allow_negative_numbers = true)]
    pub lambda_theta: Option<f64>,
    /// Actor-critic: decay λ^w of the value's eligibility trace, in [0, 1] [default: 0, one-step].
    #[arg(long, allow_negative_numbers = true)]
    pub lambda_w: Option<f64>,
    /// [default: sgd; with --profile study, adam for networks; rmsprop for a2c; adam for ppo]
    #[arg(long, value_parser = choice::<OptimizerKind>())]
    pub optimizer: Option<OptimizerKind>,
    /// The networks' nonlinearity after each hidden layer [default: relu; tanh for a2c and ppo].
    #[arg(long, value_parser = choice::<Activation>())]
    pub activation: Option<Activation>,
    /// How the networks' layers start: Xavier-uniform with zero biases, or orthogonal with zero
    /// biases and Stable-Baselines3's gains (√2 hidden, 0.01 the policy's output, 1 the value's)
    /// [default: xavier; orthogonal for a2c and ppo].
    #[arg(long, value_parser = choice::<Init>())]
    pub init: Option<Init>,
    /// Floor π at ε for acting and in ∇ln π, as the book's authors' short-corridor code does
    /// (0.05 there); ε in (0, 1/actions).
    #[arg(long, allow_negative_numbers = true)]
    pub pi_floor: Option<f64>,
    /// Act greedily when max_a π(a|s) ≥ p (the study's exploration experiment); p in (0, 1].
    #[arg(long, allow_negative_numbers = true)]
    pub confidence_threshold: Option<f64>,
    /// Re-draw the initial parameters while all of K evaluation episodes return the environment's
    /// minimum (the study's Acrobot practice); the draws are reported.
    #[arg(long, allow_negative_numbers = true)]
    pub init_filter: Option<usize>,
    /// Draws the initialisation filter may make before the run fails.
    #[arg(long, default_value_t = 20, allow_negative_numbers = true)]
    pub init_filter_tries: usize,
    #[arg(long, value_parser = choice::<Backend>(), default_value = "ndarray")]
    pub backend: Backend,
    /// The study's own implementation choices to make, comma-separated (each off by default: the
    /// book): shifted-return, flipped-critic, logit-ascent, cosine-lr, torch-init, study-fourier,
    /// fraction-over-t-minus1.
    #[arg(long, value_parser = choice::<StudyChoice>(), value_delimiter = ',')]
    pub study: Vec<StudyChoice>,
    /// Defaults as the book's boxes (`book`) or as the study's code ran (`study`: every study
    /// choice that applies, Adam for networks, actor-critic hidden 64, M = 5 for REINFORCE and 3
    /// for actor-critic); flags given win.
    #[arg(long, value_parser = choice::<Profile>(), default_value = "book")]
    pub profile: Profile,
    /// Study choices to leave off under --profile study, comma-separated (to measure each alone).
    #[arg(long, value_parser = choice::<StudyChoice>(), value_delimiter = ',')]
    pub without: Vec<StudyChoice>,
    /// No progress output.
    #[arg(long)]
    pub quiet: bool,
}

/// A count written as an integer or in the zoo's style, 5e5 or 1e6.
fn parse_count(s: &str) -> Result<u64, String> {
    let x: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("cannot read {s:?} as a count (e.g. 500000 or 5e5)"))?;
    if !(x.is_finite() && x >= 0.0 && x.fract() == 0.0 && x <= u64::MAX as f64) {
        return Err(format!("{s:?} is not a whole number ≥ 0"));
    }
    Ok(x as u64)
}

/// A quantity and its schedule over the run: 0.0007 (constant) or lin_0.0007 (linear to 0).
fn parse_schedule(s: &str) -> Result<(f64, Schedule), String> {
    let (schedule, value) = match s.trim().strip_prefix("lin_") {
        Some(rest) => (Schedule::Linear, rest),
        None => (Schedule::Constant, s.trim()),
    };
    Ok((parse_step_size(value)?, schedule))
}

/// What a run writes besides its records: resumable checkpoints while it trains, and its
/// TensorBoard log (none of this changes results).
#[derive(clap::Args, Debug, Clone)]
pub struct OutputArgs {
    /// Also write a resumable checkpoint every N episodes, or for a2c and ppo every N environment
    /// steps
    /// (a run killed outright resumes from its last one) [default: only by wall time].
    #[arg(long, value_parser = at_least(1), allow_negative_numbers = true)]
    pub checkpoint_every: Option<usize>,
    /// Write a resumable checkpoint at least every M minutes of a run's wall time (0 = after
    /// every episode, or for a2c and ppo every update).
    #[arg(long, default_value_t = 5.0, value_parser = non_negative, allow_negative_numbers = true)]
    pub checkpoint_minutes: f64,
    /// Write no TensorBoard log (by default each run logs into tb/ in its folder).
    #[arg(long)]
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
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Replace a run already in the output folder.
    #[arg(long)]
    pub force: bool,
    /// Continue the interrupted run in this folder (its own config.json is used; other run
    /// settings on the command line are ignored).
    #[arg(long, conflicts_with_all = ["out", "force"])]
    pub resume: Option<PathBuf>,
    /// Stop after N episodes of this session exactly as Ctrl-C would (exit 130; continue with
    /// --resume): for schedulers that grant time slots. a2c and ppo stop at the end of the rollout in
    /// which the N-th episode ended.
    #[arg(long, value_parser = at_least(1), allow_negative_numbers = true)]
    pub pause_after: Option<usize>,
}

/// The settings of one run that a sweep makes a grid of.
#[derive(clap::Args, Debug, Clone)]
pub struct RunArgs {
    /// Hidden units of the MLPs, layer by layer: 128, or 64x64 for two layers [default: 128 for
    /// REINFORCE; 64 (CartPole) / 100 (Acrobot) for actor-critic].
    #[arg(long, value_parser = Hidden::parse, allow_negative_numbers = true)]
    pub hidden: Option<Hidden>,
    /// Fourier order M of the linear value [default: 15; with --profile study, 5 for REINFORCE
    /// and 3 for actor-critic].
    #[arg(long, allow_negative_numbers = true)]
    pub fourier_order: Option<usize>,
    /// Policy step size α_θ (e.g. 0.01, 1e-3, 2^-12) [default: 0.01; a2c, ppo: see --learning-rate].
    #[arg(long, value_parser = parse_step_size, allow_negative_numbers = true)]
    pub alpha_theta: Option<f64>,
    /// Value step size α_w [default: 0.001].
    #[arg(long, value_parser = parse_step_size, allow_negative_numbers = true)]
    pub alpha_w: Option<f64>,
    #[arg(long, default_value_t = 0, allow_negative_numbers = true)]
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
    #[arg(long, default_value_t = 100, value_parser = at_least(1), allow_negative_numbers = true)]
    pub episodes: usize,
    /// Act with the most probable action, μ for a Gaussian (the default).
    #[arg(long, conflicts_with = "stochastic")]
    pub greedy: bool,
    /// Sample actions from π.
    #[arg(long)]
    pub stochastic: bool,
    #[arg(long, default_value_t = 0, allow_negative_numbers = true)]
    pub seed: u64,
    /// Episode cap [default: the one the policy was trained with].
    #[arg(long, value_parser = at_least(1), allow_negative_numbers = true)]
    pub max_steps: Option<usize>,
    /// Also write per-episode returns to this CSV file.
    #[arg(long)]
    pub csv: Option<PathBuf>,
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
    /// What the sample-efficiency curves' x counts.
    #[arg(long, value_parser = choice::<pgrad::report::Axis>(), default_value = "episodes")]
    pub x: pgrad::report::Axis,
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
    #[arg(long, value_parser = choice::<Backend>(), default_value = "ndarray")]
    pub backend: Backend,
}

#[derive(clap::Args, Debug)]
pub struct VerifyArgs {
    #[arg(long, value_parser = choice::<EnvKind>())]
    pub env: EnvKind,
    /// CSV of recorded transitions (see scripts/record_gym.py).
    pub file: PathBuf,
    /// Largest accepted absolute state error.
    #[arg(long, default_value_t = 1e-9, value_parser = non_negative, allow_negative_numbers = true)]
    pub tolerance: f64,
}
