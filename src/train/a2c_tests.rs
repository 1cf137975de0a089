//! A2C through the run loop: lanes (K runs × N environments) equal runs alone, file for file, and
//! a short seeded run learns.

use super::*;
use crate::backend::Backend;
use crate::config::{Algo, Given, ParamKind, Rollout, Schedule};
use crate::learn::OptimizerKind;
use crate::param::Hidden;
use crate::run::fsio::ScratchDir;
use crate::run::record::{read_episodes, read_updates};
use crate::run::UPDATES_FILE;

/// A small A2C: 4 CartPole copies, rollouts of 5 steps, a 40-step cap, networks 16x16.
fn a2c(timesteps: u64) -> Given {
    Given {
        algo: Algo::A2c,
        policy: ParamKind::Mlp,
        value: Some(ParamKind::Mlp),
        hidden: Some(Hidden(vec![16, 16])),
        max_steps: 40,
        alpha_theta: 7e-4,
        alpha_w: None,
        optimizer: OptimizerKind::Rmsprop,
        episodes: None,
        timesteps: Some(timesteps),
        envs: Some(4),
        n_steps: Some(5),
        update: None,
        truncation: None,
        gamma_t: None,
        fourier_order: None,
        policy_features: None,
        ..crate::config::test_given(ParamKind::Mlp, ParamKind::Mlp)
    }
}

/// A session that prints nothing.
pub(super) fn quiet() -> Session {
    Session {
        quiet: true,
        ..Session::default()
    }
}

/// A quiet session that stops as Ctrl-C would after `n` episodes of its own.
pub(super) fn pausing(n: usize) -> Session {
    Session {
        pause_after: Some(n),
        ..quiet()
    }
}

/// A run's records as they depend on its config and seed: its rows without the wall clock, and
/// the bits of its final parameters.
pub(super) fn records(dir: &Path) -> (Vec<String>, Vec<String>, Vec<u32>) {
    let episodes = read_episodes(&dir.join(EPISODES_FILE))
        .expect("episodes")
        .into_iter()
        .map(|r| format!("{:?}", crate::run::record::EpisodeRow { wall_seconds: 0.0, ..r }))
        .collect();
    let updates = read_updates(&dir.join(UPDATES_FILE))
        .expect("updates")
        .into_iter()
        .map(|r| format!("{:?}", crate::run::record::UpdateRow { wall_seconds: 0.0, ..r }))
        .collect();
    let device = Backend::Ndarray.device();
    let loaded = checkpoint::load(&dir.join(CHECKPOINT_FILE), &device).expect("checkpoint");
    struct Bits(Vec<u32>);
    impl burn::module::ModuleVisitor for Bits {
        fn visit_float<const D: usize>(&mut self, p: &burn::module::Param<burn::prelude::Tensor<D>>) {
            self.0.extend(p.val().into_data().iter::<f32>().map(f32::to_bits));
        }
    }
    let mut bits = Bits(Vec::new());
    loaded.policy.visit(&mut bits);
    loaded.value.visit(&mut bits);
    (episodes, updates, bits.0)
}

/// The first place two runs' records differ, for a short message.
pub(super) fn first_difference(
    a: &(Vec<String>, Vec<String>, Vec<u32>),
    b: &(Vec<String>, Vec<String>, Vec<u32>),
) -> String {
    let first = |x: &[String], y: &[String], what: &str| {
        x.iter()
            .zip(y)
            .position(|(p, q)| p != q)
            .map(|i| format!("{what} row {i}: {} vs {}", x[i], y[i]))
            .or_else(|| (x.len() != y.len()).then(|| format!("{what}: {} vs {} rows", x.len(), y.len())))
    };
    first(&a.1, &b.1, "updates")
        .or_else(|| first(&a.0, &b.0, "episodes"))
        .unwrap_or_else(|| "the final parameters".into())
}

/// Three lanes of `base`: seeds 1 and 2, and seed 3 with its own learning rate `rate`, γ 0.9 and
/// budget `timesteps`.
pub(super) fn three_lanes(base: &RunConfig, rate: f64, timesteps: u64) -> Vec<RunConfig> {
    vec![
        RunConfig {
            seed: 1,
            ..base.clone()
        },
        RunConfig {
            seed: 2,
            ..base.clone()
        },
        RunConfig {
            seed: 3,
            alpha_theta: rate,
            gamma: 0.9,
            timesteps: Some(timesteps),
            ..base.clone()
        }
        .with_alpha_w(rate),
    ]
}

/// Train `cfgs` as the lanes of one batch and each alone, in `scratch`: each lane's records must
/// equal its run alone's (`what` names the case in a failure). Returns the folders of the runs
/// alone.
pub(super) fn lanes_equal_runs_alone(cfgs: &[RunConfig], scratch: &ScratchDir, what: &str) -> Vec<PathBuf> {
    let batch: Vec<PathBuf> = (0..cfgs.len())
        .map(|i| scratch.path().join(format!("batch{i}")))
        .collect();
    for r in train_batch(cfgs, &batch, Outputs::default()) {
        r.expect("trains");
    }
    let solos: Vec<PathBuf> = (0..cfgs.len())
        .map(|i| scratch.path().join(format!("solo{i}")))
        .collect();
    for (i, (cfg, solo)) in cfgs.iter().zip(&solos).enumerate() {
        train(cfg, solo, false, quiet()).expect("trains");
        let (together, alone) = (records(&batch[i]), records(solo));
        assert!(!alone.0.is_empty() && !alone.1.is_empty());
        assert!(
            together == alone,
            "{what}: lane {i} differs from its run alone: {}",
            first_difference(&together, &alone)
        );
    }
    assert_ne!(records(&batch[0]).1, records(&batch[1]).1, "seeds must differ");
    solos
}

/// Three lanes, one with its own learning rate, γ and budget, with a linear schedule: each
/// lane's episodes, updates and final parameters equal those of its run alone, on both backends,
/// and normalised (each lane with its own statistics).
#[test]
fn lanes_of_a2c_equal_runs_alone() {
    for (backend, normalize) in [
        (Backend::Ndarray, false),
        (Backend::Flex, false),
        (Backend::Ndarray, true),
    ] {
        let base = Given {
            backend,
            normalize: Some(normalize),
            // A cap a random policy often reaches: rollouts hold truncations to bootstrap.
            max_steps: 15,
            lr_schedule: Some(Schedule::Linear),
            ent_coef: Some(0.01),
            ..a2c(1200)
        }
        .resolve()
        .expect("valid");
        let cfgs = three_lanes(&base, 2e-3, 800);
        let scratch = ScratchDir::new().expect("scratch");
        let what = format!("{backend:?} (normalised: {normalize})");
        let solos = lanes_equal_runs_alone(&cfgs, &scratch, &what);
        for (i, (cfg, solo)) in cfgs.iter().zip(&solos).enumerate() {
            assert!(
                records(solo).0.iter().any(|r| r.contains("truncated: 1")),
                "lane {i}: a time limit must cut an episode, so its bootstrap is tested"
            );
            let steps = read_updates(&solo.join(UPDATES_FILE))
                .expect("updates")
                .last()
                .expect("one")
                .timesteps;
            assert_eq!(steps, cfg.timesteps.expect("a budget"), "the budget is spent exactly");
        }
    }
}

/// The zoo's CartPole-v1 setting (8 environments, a 500-step cap, SB3's defaults), cut to 20,000
/// steps: the last 100 episodes' mean return is several times the first 100's.
#[test]
fn a2c_learns_cartpole() {
    let cfg = Given {
        envs: Some(8),
        max_steps: 500,
        hidden: None,
        seed: 0,
        ..a2c(20_000)
    }
    .resolve()
    .expect("valid");
    let scratch = ScratchDir::new().expect("scratch");
    let summary = train(&cfg, scratch.path(), true, quiet()).expect("trains");
    let rows = read_episodes(&scratch.path().join(EPISODES_FILE)).expect("episodes");
    let first100 = rows[..100].iter().map(|r| r.episode_return).sum::<f64>() / 100.0;
    assert!(first100 < 40.0, "the first episodes are a random policy's: {first100}");
    assert!(
        summary.last100_mean > 100.0,
        "A2C must learn: last-100 mean {} (first 100: {first100})",
        summary.last100_mean
    );
    assert_eq!(summary.total_steps, 20_000);
    assert_eq!(summary.updates, Some(500));
}

/// A normalised run records the environment's returns (CartPole's: its lengths), learns from
/// normalised ones, and saves statistics that have merged every observation it was shown (the
/// first N and one per step) and every step's discounted return.
#[test]
fn a_normalized_run_keeps_raw_returns_and_saves_its_statistics() {
    let (timesteps, envs) = (400, 4);
    let cfg = Given {
        normalize: Some(true),
        ..a2c(timesteps)
    }
    .resolve()
    .expect("valid");
    let scratch = ScratchDir::new().expect("scratch");
    train(&cfg, scratch.path(), true, quiet()).expect("trains");
    let rows = read_episodes(&scratch.path().join(EPISODES_FILE)).expect("episodes");
    assert!(rows.len() > 10);
    assert!(rows.iter().all(|r| r.episode_return == r.length as f64));
    let device = Backend::Ndarray.device();
    let loaded = checkpoint::load(&scratch.path().join(CHECKPOINT_FILE), &device).expect("checkpoint");
    let stats = loaded
        .meta
        .normalization
        .expect("a normalised run saves its statistics");
    let prior = 1e-4;
    assert_eq!(stats.obs.count, prior + (envs + timesteps) as f64);
    assert_eq!(stats.ret.count, prior + timesteps as f64);
    // CartPole's observations start near 0 and its returns grow: the statistics moved.
    assert!(stats.ret.var[0] > 1.0 && stats.obs.var.iter().all(|&v| v != 1.0));

    // The same run without normalisation saves none, and learns otherwise.
    let plain = RunConfig {
        algo: crate::config::Algorithm::A2c(Rollout {
            normalize: false,
            ..cfg.rollout().expect("a2c").clone()
        }),
        ..cfg.clone()
    };
    let other = scratch.path().join("plain");
    train(&plain, &other, false, quiet()).expect("trains");
    let loaded = checkpoint::load(&other.join(CHECKPOINT_FILE), &device).expect("checkpoint");
    assert!(loaded.meta.normalization.is_none());
    assert_ne!(records(&other).1, records(scratch.path()).1);
}

/// Paused twice between rollouts and resumed, a run's episodes, updates and final parameters
/// equal those of the run never paused: the environments mid-episode, the episodes in progress,
/// the normalisation, the optimiser's moments and the schedule all go on where they stopped.
#[test]
fn paused_and_resumed_a2c_runs_equal_straight_runs() {
    for normalize in [false, true] {
        let cfg = Given {
            max_steps: 15,
            normalize: Some(normalize),
            lr_schedule: Some(Schedule::Linear),
            ..a2c(1000)
        }
        .resolve()
        .expect("valid");
        let scratch = ScratchDir::new().expect("scratch");
        let straight = scratch.path().join("straight");
        train(&cfg, &straight, false, quiet()).expect("trains");
        let paused = scratch.path().join("paused");
        let first = train(&cfg, &paused, false, pausing(9)).expect("trains");
        assert_eq!(first.status, RunStatus::Interrupted);
        assert!(first.episodes >= 9 && first.total_steps < 1000 && first.total_steps.is_multiple_of(20));
        let second = resume(&paused, pausing(13)).expect("resumes");
        assert_eq!(second.status, RunStatus::Interrupted);
        assert!(second.episodes >= first.episodes + 13 && second.total_steps > first.total_steps);
        let last = resume(&paused, quiet()).expect("resumes");
        assert_eq!(last.status, RunStatus::Complete);
        let (a, b) = (records(&paused), records(&straight));
        assert!(a == b, "normalised: {normalize}: {}", first_difference(&a, &b));
        assert_eq!(last.updates, Some(50));
    }
}

/// On Pendulum, a2c's Gaussian takes Stable-Baselines3's state-independent ln σ by default: after
/// training (alone and as lanes, equal), the output layer's ln σ weights are still exactly 0, so
/// ln σ is its bias, which has moved from its initial 0.
#[test]
fn a_state_independent_log_std_is_one_parameter_that_learns() {
    let base = Given {
        env: crate::env::EnvKind::Pendulum,
        distribution: crate::param::Distribution::Gaussian,
        max_steps: 50,
        ent_coef: Some(0.01),
        ..a2c(600)
    }
    .resolve()
    .expect("valid");
    assert_eq!(base.log_std, crate::param::LogStd::Parameter);
    let cfgs: Vec<RunConfig> = (1..3).map(|seed| RunConfig { seed, ..base.clone() }).collect();
    let scratch = ScratchDir::new().expect("scratch");
    let device = Backend::Ndarray.device();
    for solo in lanes_equal_runs_alone(&cfgs, &scratch, "pendulum") {
        let loaded = checkpoint::load(&solo.join(CHECKPOINT_FILE), &device).expect("checkpoint");
        let AnyPolicy::Mlp(net) = loaded.policy else {
            panic!("a network policy")
        };
        let last = net.layers.last().expect("layers");
        let w: Vec<f32> = last.weight.val().into_data().iter::<f32>().collect();
        let b: Vec<f32> = last
            .bias
            .as_ref()
            .expect("bias")
            .val()
            .into_data()
            .iter::<f32>()
            .collect();
        assert!(w.chunks(2).all(|row| row[1] == 0.0), "the ln σ weights stay 0");
        assert!(w.chunks(2).any(|row| row[0] != 0.0), "μ's weights are the network's");
        assert!(b[1] != 0.0, "ln σ learns");
    }
}
