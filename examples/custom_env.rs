//! pgrad on an environment of your own: a corridor of 8 cells, defined here, outside pgrad.
//!
//! The agent starts in one of the first three cells (drawn from the episode's seed) and steps
//! left or right (a wall stops it at cell 0); every step costs −1 and the episode terminates at
//! cell 7. The optimal policy always steps right: it reaches the goal in 7 − start ≤ 7 steps,
//! while a random walk needs about 40. This trains REINFORCE with baseline on it, checks that
//! greedy evaluation of the saved checkpoint is optimal, and leaves the usual run folder.
//!
//! ```text
//! cargo run --release --example custom_env [RUN_DIR [ALGO]]
//! ```
//!
//! ALGO is `reinforce` (the default), `actor-critic`, `a2c` or `ppo`; any other of `pgrad
//! train`'s settings is a field of [`pgrad::TrainSettings`] below.
//!
//! ```text
//! ```

use pgrad::{
    Action, ActionSpace, Algo, Environment, EvalOptions, Hidden, ParamKind, Session, TrainSettings, Transition,
};
use std::path::PathBuf;
use std::process::ExitCode;

const CELLS: usize = 8;
const GOAL: usize = CELLS - 1;

struct Corridor {
    position: usize,
}

impl Corridor {
    fn observation(&self) -> Vec<f32> {
        vec![self.position as f32 / GOAL as f32]
    }
}

impl Environment for Corridor {
    const NAME: &'static str = "corridor";
    const MAX_STEPS: usize = 100;

    fn new() -> Self {
        Corridor { position: 0 }
    }

    fn observation_space() -> (Vec<f32>, Vec<f32>) {
        (vec![0.0], vec![1.0])
    }

    fn action_space() -> ActionSpace {
        ActionSpace::Discrete(2)
    }

    /// Every episode at its optimum would average −6; within half a step of it.
    fn solved_threshold(_max_steps: usize) -> f64 {
        -6.5
    }

    fn reset(&mut self, seed: u64) -> Vec<f32> {
        self.position = (seed % 3) as usize;
        self.observation()
    }

    fn step(&mut self, action: Action) -> Transition {
        self.position = match action {
            Action::Discrete(0) => self.position.saturating_sub(1),
            _ => self.position + 1,
        };
        Transition {
            observation: self.observation(),
            reward: -1.0,
            terminated: self.position == GOAL,
            truncated: false,
        }
    }
}

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("custom_env: {e:#}");
            ExitCode::FAILURE
        }
    }
}

fn run() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let out = args
        .first()
        .map_or_else(|| PathBuf::from("runs/corridor__reinforce"), PathBuf::from);
    let corridor = pgrad::register::<Corridor>()?;
    let defaults = TrainSettings::new(corridor);
    // The episodic learners' networks of 16 units.
    let networks = TrainSettings {
        param: Some(ParamKind::Mlp),
        hidden: Some(Hidden::one(16)),
        alpha_w: Some(2f64.powi(-6)),
        episodes: Some(300),
        ..defaults.clone()
    };
    let settings = match args.get(1).map(String::as_str) {
        // REINFORCE with baseline.
        None | Some("reinforce") => TrainSettings {
            alpha_theta: Some(2f64.powi(-8)),
            ..networks
        },
        Some("actor-critic") => TrainSettings {
            algo: Algo::ActorCritic,
            alpha_theta: Some(2f64.powi(-7)),
            ..networks
        },
        Some("a2c") => TrainSettings {
            algo: Algo::A2c,
            envs: Some(4),
            timesteps: Some(8000),
            ..defaults
        },
        Some("ppo") => TrainSettings {
            algo: Algo::Ppo,
            n_steps: Some(256),
            batch_size: Some(64),
            timesteps: Some(6144),
            ..defaults
        },
        Some(other) => anyhow::bail!("ALGO is reinforce, actor-critic, a2c or ppo, not {other}"),
    };
    let cfg = settings.config()?;
    let summary = pgrad::train(&cfg, &out, true, Session::default())?;
    println!("{}", pgrad::describe(&summary, &cfg, &out));

    let ev = pgrad::evaluate(&out, &EvalOptions::default())?;
    println!(
        "greedy evaluation of {}: {} episodes, return {:.2} (lengths {:?})",
        ev.checkpoint.display(),
        ev.returns.len(),
        ev.mean,
        ev.lengths
    );
    // The greedy policy is a function of the cell: one step left anywhere would loop (or stand
    // at the wall) until the cap of 100, so episodes of at most 7 steps are optimal ones.
    let optimal = ev.lengths.iter().all(|&l| l <= GOAL) && ev.solved();
    if !optimal {
        anyhow::bail!("the greedy policy is not optimal: lengths {:?}", ev.lengths);
    }
    println!("learned: the greedy policy walks straight to the goal from every start");
    Ok(())
}
