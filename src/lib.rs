//! pgrad: policy-gradient reinforcement learning as Sutton & Barto's chapter 13 writes it
//! (REINFORCE with and without baseline, one-step actor-critic, actor-critic with eligibility
//! traces; softmax and Gaussian policies) on Gymnasium-exact classic control (CartPole, Acrobot,
//! MountainCar, MountainCarContinuous, Pendulum) and the book's short corridor, with Burn modules
//! trained by automatic differentiation.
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
pub mod error;
pub mod evaluate;
pub mod learn;
pub mod markdown;
pub mod param;
pub mod plot;
pub mod progress;
pub mod render;
pub mod report;
pub mod rng;
pub mod run;
pub mod stats;
pub mod stop;
pub mod sweep;
pub mod table;
pub mod train;
