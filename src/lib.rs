//! pgrad: policy-gradient reinforcement learning as Sutton & Barto's chapter 13 writes it
//! (REINFORCE with and without baseline, one-step actor-critic, actor-critic with eligibility
//! traces; softmax and Gaussian policies) and as Stable-Baselines3 runs A2C and PPO, on
//! Gymnasium-exact classic control (CartPole, Acrobot, MountainCar, MountainCarContinuous,
//! Pendulum) and the book's short corridor, with Burn modules trained by automatic
//! differentiation. Every run is reproducible bit for bit from its config and seed.
//!
//! # As a library: your own environment
//!
//! Implement [`Environment`] for a type, [`register`] it, make a config from `pgrad train`'s
//! settings ([`TrainSettings`], typed, with the command line's defaults) and [`train`]: the run
//! folder is the one the command line
//! writes (`config.json`, `episodes.csv`, `summary.json`, the checkpoints, the TensorBoard log),
//! and [`resume`], [`train_batch`] (lanes) and [`evaluate`] work on it as on pgrad's own
//! environments. `examples/custom_env.rs` is a complete program (`cargo run --release --example
//! custom_env`); in short:
//!
//! ```no_run
//! use pgrad::{Action, ActionSpace, Environment, EvalOptions, Session, Transition};
//!
//! /// Walk right from cell 0 to cell 4; every step costs 1.
//! struct Walk(usize);
//!
//! impl Environment for Walk {
//!     const NAME: &'static str = "walk";
//!     const MAX_STEPS: usize = 50;
//!     fn new() -> Self {
//!         Walk(0)
//!     }
//!     fn observation_space() -> (Vec<f32>, Vec<f32>) {
//!         (vec![0.0], vec![4.0])
//!     }
//!     fn action_space() -> ActionSpace {
//!         ActionSpace::Discrete(2)
//!     }
//!     fn reset(&mut self, _seed: u64) -> Vec<f32> {
//!         self.0 = 0;
//!         vec![0.0]
//!     }
//!     fn step(&mut self, action: Action) -> Transition {
//!         self.0 = if action == Action::Discrete(1) { self.0 + 1 } else { self.0.saturating_sub(1) };
//!         Transition { observation: vec![self.0 as f32], reward: -1.0, terminated: self.0 == 4, truncated: false }
//!     }
//! }
//!
//! fn main() -> anyhow::Result<()> {
//!     let walk = pgrad::register::<Walk>()?;
//!     let settings = pgrad::TrainSettings {
//!         algo: pgrad::Algo::Ppo,
//!         timesteps: Some(20_000),
//!         seed: 1,
//!         ..pgrad::TrainSettings::new(walk)
//!     };
//!     let cfg = settings.config()?;
//!     let out = std::path::Path::new("runs/walk");
//!     pgrad::train(&cfg, out, true, Session::default())?;
//!     let ev = pgrad::evaluate(out, &EvalOptions::default())?;
//!     println!("greedy return {:.1}", ev.mean);
//!     Ok(())
//! }
//! ```
//!
//! A config or checkpoint of a registered environment names it by [`Environment::NAME`]; it
//! reads back only in a program that has registered the same environment. The `pgrad` command
//! knows only its own environments and says so in one line.
//!
//! The items re-exported here are the library's promise. The modules behind them are pgrad's
//! own machinery (public for its binary and tests, and hidden from these docs): they may change
//! between versions.
//!
//! Layers import downward only: `env` and `param` know nothing of each other or of learning;
//! `learn` sees both through the `Env`, `Policy` and `Value` traits; `train` and `evaluate` are
//! built on top, and the command line (the binary's `cli` module) on the library.

#[doc(hidden)]
pub mod backend;
#[doc(hidden)]
pub mod bench;
#[doc(hidden)]
pub mod choices;
#[doc(hidden)]
pub mod compare;
#[doc(hidden)]
pub mod config;
#[doc(hidden)]
pub mod env;
#[doc(hidden)]
pub mod error;
#[doc(hidden)]
pub mod evaluate;
#[doc(hidden)]
pub mod kernels;
#[doc(hidden)]
pub mod learn;
#[doc(hidden)]
pub mod markdown;
#[doc(hidden)]
pub mod param;
#[doc(hidden)]
pub mod plot;
#[doc(hidden)]
pub mod progress;
#[doc(hidden)]
pub mod render;
#[doc(hidden)]
pub mod report;
#[doc(hidden)]
pub mod rng;
#[doc(hidden)]
pub mod run;
#[doc(hidden)]
pub mod stats;
#[doc(hidden)]
pub mod stop;
#[doc(hidden)]
pub mod sweep;
#[doc(hidden)]
pub mod table;
#[doc(hidden)]
pub mod train;

pub use backend::Backend;
pub use config::{Algo, ParamKind, RunConfig, TrainSettings};
pub use env::custom::{register, Environment, RegisterError, Transition};
pub use env::{Action, ActionSpace, EnvKind};
pub use evaluate::{evaluate, EvalOptions, Evaluation};
pub use learn::Schedule;
pub use param::Hidden;
pub use run::record::Summary;
pub use run::{Cadence, Outputs};
pub use train::{describe, resume, train, train_batch, Session};
