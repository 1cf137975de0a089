//! pgrad as a library on an environment defined here, outside the crate: registered, trained by
//! every learner into the usual run folder, reproducible, resumed, batched as lanes and
//! evaluated through the library; the `pgrad` command refuses its checkpoint in one line.

use crate::common::*;
use pgrad::{
    Action, ActionSpace, Algo, Environment, EvalOptions, Hidden, ParamKind, Session, TrainSettings, Transition,
};

/// Cells 0..=4 on a line, from cell 0 or 1 (by the seed) to cell 4; −1 a step.
struct Line(usize);

impl Environment for Line {
    const NAME: &'static str = "test-line";
    const MAX_STEPS: usize = 40;
    fn new() -> Self {
        Line(0)
    }
    fn observation_space() -> (Vec<f32>, Vec<f32>) {
        (vec![0.0, -1.0], vec![1.0, 1.0])
    }
    fn action_space() -> ActionSpace {
        ActionSpace::Discrete(2)
    }
    fn solved_threshold(_: usize) -> f64 {
        -4.0
    }
    fn reset(&mut self, seed: u64) -> Vec<f32> {
        self.0 = (seed % 2) as usize;
        self.observation()
    }
    fn step(&mut self, action: Action) -> Transition {
        self.0 = if action == Action::Discrete(1) {
            self.0 + 1
        } else {
            self.0.saturating_sub(1)
        };
        Transition {
            observation: self.observation(),
            reward: -1.0,
            terminated: self.0 == 4,
            truncated: false,
        }
    }
}

impl Line {
    fn observation(&self) -> Vec<f32> {
        vec![self.0 as f32 / 4.0, if self.0.is_multiple_of(2) { 1.0 } else { -1.0 }]
    }
}

/// A point on [−1, 1] pushed by a real action (clipped to [−1, 1] where applied), from a start
/// drawn from the seed; −|x| a step, 20 steps.
struct Point {
    x: f32,
}

impl Environment for Point {
    const NAME: &'static str = "test-point";
    const MAX_STEPS: usize = 20;
    fn new() -> Self {
        Point { x: 0.0 }
    }
    fn observation_space() -> (Vec<f32>, Vec<f32>) {
        (vec![-1.0], vec![1.0])
    }
    fn action_space() -> ActionSpace {
        ActionSpace::Interval { low: -1.0, high: 1.0 }
    }
    fn reset(&mut self, seed: u64) -> Vec<f32> {
        self.x = (seed % 1000) as f32 / 500.0 - 1.0;
        vec![self.x]
    }
    fn step(&mut self, action: Action) -> Transition {
        let Action::Continuous(u) = action else {
            panic!("a real action")
        };
        self.x = (self.x + 0.25 * u.clamp(-1.0, 1.0)).clamp(-1.0, 1.0);
        Transition {
            observation: vec![self.x],
            reward: -(self.x.abs() as f64),
            terminated: false,
            truncated: false,
        }
    }
}

/// A real action: a Gaussian policy (SB3's state-independent ln σ under PPO) learns to hold
/// the point near 0; every episode is cut by the cap, a truncation.
#[test]
fn a_registered_environment_with_a_real_action_trains_a_gaussian_policy() {
    let tmp = pgrad::run::fsio::ScratchDir::new().expect("tempdir");
    let point = pgrad::register::<Point>().expect("registers");
    let cfg = config(&TrainSettings {
        algo: Algo::Ppo,
        n_steps: Some(512),
        timesteps: Some(16384),
        learning_rate: Some((1e-3, pgrad::Schedule::Constant)),
        ..TrainSettings::new(point)
    });
    let dir = tmp.path().join("point");
    let quiet = Session {
        quiet: true,
        ..Session::default()
    };
    pgrad::train(&cfg, &dir, false, quiet).expect("trains");
    let rows = pgrad::run::record::read_episodes(&dir.join("episodes.csv")).expect("episodes");
    assert!(rows
        .iter()
        .all(|r| r.truncated == 1 && r.terminated == 0 && r.length == 20));
    assert!(
        rows.iter().all(|r| r.non_greedy_fraction.is_none()),
        "no greedy fraction for a real action"
    );
    let ev = pgrad::evaluate(&dir, &EvalOptions::default()).expect("evaluates");
    // From a start uniform on [−1, 1] the best return is about −1.2, doing nothing about −10.
    assert!(ev.mean > -2.5, "greedy mean {}", ev.mean);
}

/// An environment that only has a name: registration refuses it before it could run.
macro_rules! named {
    ($ty:ident, $name:literal) => {
        struct $ty;

        impl Environment for $ty {
            const NAME: &'static str = $name;
            const MAX_STEPS: usize = 1;
            fn new() -> Self {
                $ty
            }
            fn observation_space() -> (Vec<f32>, Vec<f32>) {
                (vec![0.0], vec![1.0])
            }
            fn action_space() -> ActionSpace {
                ActionSpace::Discrete(2)
            }
            fn reset(&mut self, _: u64) -> Vec<f32> {
                vec![0.0]
            }
            fn step(&mut self, _: Action) -> Transition {
                unreachable!("never registered")
            }
        }
    };
}

// Another type claiming the line's name, and one claiming pgrad's own CartPole's.
named!(Impostor, "test-line");
named!(Cartpole, "cartpole");

fn line() -> pgrad::EnvKind {
    pgrad::register::<Line>().expect("registers")
}

fn config(settings: &TrainSettings) -> pgrad::RunConfig {
    settings.config().expect("a config")
}

/// Each learner's settings on the line.
fn learners() -> [TrainSettings; 4] {
    let line = TrainSettings::new(line());
    let networks = TrainSettings {
        param: Some(ParamKind::Mlp),
        hidden: Some(Hidden::one(16)),
        alpha_theta: Some(2f64.powi(-7)),
        alpha_w: Some(2f64.powi(-6)),
        episodes: Some(150),
        ..line.clone()
    };
    [
        networks.clone(),
        TrainSettings {
            algo: Algo::ActorCritic,
            ..networks
        },
        TrainSettings {
            algo: Algo::A2c,
            envs: Some(4),
            timesteps: Some(8000),
            ..line.clone()
        },
        TrainSettings {
            algo: Algo::Ppo,
            n_steps: Some(256),
            batch_size: Some(64),
            timesteps: Some(6144),
            ..line
        },
    ]
}

#[test]
fn registration_checks_names_and_spaces() {
    assert_eq!(line(), line(), "the same type twice is the same environment");
    let taken = pgrad::register::<Impostor>().expect_err("a taken name");
    assert!(taken.to_string().contains("already taken"), "{taken}");
    let builtin = pgrad::register::<Cartpole>().expect_err("pgrad's own name");
    assert!(builtin.to_string().contains("already taken"), "{builtin}");
    let ppo_only = TrainSettings {
        batch_size: Some(64),
        ..TrainSettings::new(line())
    };
    let e = ppo_only.config().expect_err("a setting of ppo");
    assert_eq!(
        e.to_string(),
        "--batch-size does not apply to reinforce: it is a setting of ppo"
    );
    let cfg = config(&TrainSettings::new(line()));
    assert_eq!((cfg.env.name(), cfg.max_steps), ("test-line", 40));
    let back = pgrad::RunConfig::from_json(&serde_json::to_string(&cfg).expect("json")).expect("reads back");
    assert_eq!(back, cfg);
}

/// Each learner learns the line (greedy: the optimum from both starts) and writes the usual
/// run folder; the same config and seed give the same records.
#[test]
fn every_learner_trains_on_a_registered_environment_and_learns_it() {
    let tmp = pgrad::run::fsio::ScratchDir::new().expect("tempdir");
    for (i, flags) in learners().iter().enumerate() {
        let cfg = config(flags);
        let (a, b) = (tmp.path().join(format!("{i}a")), tmp.path().join(format!("{i}b")));
        let quiet = Session {
            quiet: true,
            ..Session::default()
        };
        let summary = pgrad::train(&cfg, &a, false, quiet).expect("trains");
        pgrad::train(&cfg, &b, false, quiet).expect("trains");
        assert_eq!(
            episodes_without_wall_clock(&a),
            episodes_without_wall_clock(&b),
            "{flags:?}"
        );
        for f in [
            "config.json",
            "episodes.csv",
            "summary.json",
            "checkpoint.pgrad",
            "best.pgrad",
        ] {
            assert!(a.join(f).exists(), "{flags:?}: {f} ({summary:?})");
        }
        assert_log_matches_records(&a);
        assert!(summary.solved_at_episode.is_some(), "{flags:?}: {summary:?}");
        let ev = pgrad::evaluate(&a, &EvalOptions::default()).expect("evaluates");
        assert!(
            ev.lengths.iter().all(|&l| l <= 4) && ev.mean >= -3.6,
            "{flags:?}: greedy lengths {:?}",
            ev.lengths
        );
    }
}

/// Paused and resumed equals straight; two seeds as lanes equal each alone; the command line
/// refuses the checkpoint in one line.
#[test]
fn a_registered_environment_resumes_runs_as_lanes_and_is_refused_by_the_command() {
    let tmp = pgrad::run::fsio::ScratchDir::new().expect("tempdir");
    let [reinforce, _, _, ppo] = learners();
    for flags in [reinforce, ppo] {
        let cfg = config(&flags);
        let straight = tmp.path().join("straight");
        let paused = tmp.path().join("paused");
        let quiet = Session {
            quiet: true,
            ..Session::default()
        };
        pgrad::train(&cfg, &straight, true, quiet).expect("trains");
        let pausing = Session {
            pause_after: Some(20),
            ..quiet
        };
        pgrad::train(&cfg, &paused, true, pausing).expect("trains");
        let s = pgrad::resume(&paused, quiet).expect("resumes");
        assert_eq!(s.status, pgrad::run::record::RunStatus::Complete);
        assert_eq!(
            episodes_without_wall_clock(&paused),
            episodes_without_wall_clock(&straight),
            "{flags:?}"
        );

        let seeds = [1, 2].map(|seed| config(&TrainSettings { seed, ..flags.clone() }));
        let lanes = [tmp.path().join("lane1"), tmp.path().join("lane2")];
        for r in pgrad::train_batch(&seeds, &lanes, pgrad::Outputs::default()) {
            r.expect("a lane trains");
        }
        for (cfg, lane) in seeds.iter().zip(&lanes) {
            let alone = tmp.path().join("alone");
            pgrad::train(cfg, &alone, true, quiet).expect("trains");
            assert_eq!(
                episodes_without_wall_clock(lane),
                episodes_without_wall_clock(&alone),
                "{flags:?}"
            );
        }
    }
    let o = run(&["evaluate", tmp.path().join("straight").to_str().expect("utf-8")]);
    assert_input_error(&o, "pgrad::register");
    let o = run(&["table", tmp.path().join("straight").to_str().expect("utf-8")]);
    assert_input_error(&o, "pgrad::register");
}
