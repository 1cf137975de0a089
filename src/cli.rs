//! Command-line definitions; turns flags into configs.

use pgrad::backend::Backend;
use pgrad::config::{parse_step_size, Algo, ParamKind, PolicyFeatures, RunConfig};
use pgrad::env::EnvKind;
use pgrad::learn::{OptimizerKind, Truncation, UpdateMode};
use std::path::PathBuf;

#[derive(clap::Parser, Debug)]
#[command(
    name = "pgrad",
    version,
    about = "Policy-gradient RL (REINFORCE with baseline, one-step actor-critic) on CartPole and Acrobot, with Burn"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(clap::Subcommand, Debug)]
pub enum Command {
    /// Train one run (defaults: the study's best CartPole setting, linear REINFORCE with baseline).
    Train(TrainArgs),
    /// Run a saved policy without learning and report its returns.
    Evaluate(EvaluateArgs),
    /// Replay recorded Gymnasium transitions one step at a time and compare the physics.
    VerifyEnv(VerifyArgs),
}

#[derive(clap::Args, Debug, Clone)]
pub struct TrainArgs {
    #[arg(long, value_enum, default_value_t = EnvKind::Cartpole)]
    pub env: EnvKind,
    #[arg(long, value_enum, default_value_t = Algo::Reinforce)]
    pub algo: Algo,
    /// Parameterisation of both policy and value.
    #[arg(long, value_enum, default_value_t = ParamKind::Linear)]
    pub param: ParamKind,
    /// Policy parameterisation (overrides --param).
    #[arg(long, value_enum)]
    pub policy: Option<ParamKind>,
    /// Value parameterisation (overrides --param).
    #[arg(long, value_enum)]
    pub value: Option<ParamKind>,
    /// Hidden units of the MLPs [default: 128 for REINFORCE; 64 (CartPole) / 100 (Acrobot) for actor-critic].
    #[arg(long)]
    pub hidden: Option<usize>,
    /// Fourier order M of the linear value.
    #[arg(long, default_value_t = 15)]
    pub fourier_order: usize,
    /// Features of the linear policy.
    #[arg(long, value_enum, default_value_t = PolicyFeatures::Obs)]
    pub policy_features: PolicyFeatures,
    /// Policy step size α_θ (e.g. 0.01, 1e-3, 2^-12).
    #[arg(long, value_parser = parse_step_size, default_value = "0.01", allow_negative_numbers = true)]
    pub alpha_theta: f64,
    /// Value step size α_w.
    #[arg(long, value_parser = parse_step_size, default_value = "0.001", allow_negative_numbers = true)]
    pub alpha_w: f64,
    /// Discount γ in [0, 1].
    #[arg(long, default_value_t = 0.99, allow_negative_numbers = true)]
    pub gamma: f64,
    #[arg(long, default_value_t = 500, allow_negative_numbers = true)]
    pub episodes: usize,
    #[arg(long, default_value_t = 0, allow_negative_numbers = true)]
    pub seed: u64,
    /// Episode cap (a time limit: truncation, not termination) [default: 200 CartPole, 500 Acrobot].
    #[arg(long)]
    pub max_steps: Option<usize>,
    /// REINFORCE: sequential per-step updates (the pseudo-code) or one batched update per episode.
    #[arg(long, value_enum, default_value_t = UpdateMode::Step)]
    pub update: UpdateMode,
    /// REINFORCE: bootstrap the return of a time-limited episode with v̂(S_T), or use the plain
    /// Monte-Carlo return as the study did.
    #[arg(long, value_enum, default_value_t = Truncation::Ignore)]
    pub truncation: Truncation,
    /// REINFORCE: drop Algorithm 1's γ^t factor from the θ update.
    #[arg(long)]
    pub no_gamma_t: bool,
    #[arg(long, value_enum, default_value_t = OptimizerKind::Sgd)]
    pub optimizer: OptimizerKind,
    /// Act greedily when max_a π(a|s) ≥ p (the study's exploration experiment); p in (0, 1].
    #[arg(long, allow_negative_numbers = true)]
    pub confidence_threshold: Option<f64>,
    #[arg(long, value_enum, default_value_t = Backend::Ndarray)]
    pub backend: Backend,
    /// Run folder [default: runs/<env>__<algo>__<param>__s<seed>].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Replace a run already in the output folder.
    #[arg(long)]
    pub force: bool,
    /// No progress output.
    #[arg(long)]
    pub quiet: bool,
}

impl TrainArgs {
    pub fn config(&self) -> RunConfig {
        RunConfig {
            env: self.env,
            max_steps: self
                .max_steps
                .unwrap_or_else(|| self.env.default_max_steps()),
            algo: self.algo,
            policy: self.policy.unwrap_or(self.param),
            value: self.value.unwrap_or(self.param),
            hidden: self
                .hidden
                .unwrap_or_else(|| RunConfig::default_hidden(self.algo, self.env)),
            fourier_order: self.fourier_order,
            policy_features: self.policy_features,
            alpha_theta: self.alpha_theta,
            alpha_w: self.alpha_w,
            gamma: self.gamma,
            update: self.update,
            truncation: self.truncation,
            gamma_t: !self.no_gamma_t,
            optimizer: self.optimizer,
            confidence_threshold: self.confidence_threshold,
            episodes: self.episodes,
            seed: self.seed,
            backend: self.backend,
        }
    }
}

#[derive(clap::Args, Debug)]
pub struct EvaluateArgs {
    /// A run folder (its checkpoint.pgrad) or a .pgrad checkpoint file.
    pub path: PathBuf,
    #[arg(long, default_value_t = 100, allow_negative_numbers = true)]
    pub episodes: usize,
    /// Act with the most probable action (the default).
    #[arg(long, conflicts_with = "stochastic")]
    pub greedy: bool,
    /// Sample actions from π.
    #[arg(long)]
    pub stochastic: bool,
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Episode cap [default: the one the policy was trained with].
    #[arg(long)]
    pub max_steps: Option<usize>,
    /// Also write per-episode returns to this CSV file.
    #[arg(long)]
    pub csv: Option<PathBuf>,
    #[arg(long, value_enum, default_value_t = Backend::Ndarray)]
    pub backend: Backend,
}

#[derive(clap::Args, Debug)]
pub struct VerifyArgs {
    #[arg(long, value_enum)]
    pub env: EnvKind,
    /// CSV of recorded transitions (see scripts/record_gym.py).
    pub file: PathBuf,
    /// Largest accepted absolute state error.
    #[arg(long, default_value_t = 1e-9, allow_negative_numbers = true)]
    pub tolerance: f64,
}
