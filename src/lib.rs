//! pgrad: policy-gradient reinforcement learning (REINFORCE with baseline, one-step actor-critic)
//! on Gymnasium-exact CartPole and Acrobot, with Burn modules trained by automatic differentiation.
//!
//! Layers import downward only: `env` and `param` know nothing of each other or of learning;
//! `learn` sees both through the [`env::Env`], [`param::Policy`] and [`param::Value`] traits; `train`,
//! `evaluate` and the CLI are built on top.

pub mod backend;
pub mod bench;
pub mod choices;
pub mod compare;
pub mod config;
pub mod env;
pub mod evaluate;
pub mod learn;
pub mod param;
pub mod plot;
pub mod progress;
pub mod render;
pub mod rng;
pub mod run;
pub mod stop;
pub mod sweep;
pub mod table;
pub mod train;
