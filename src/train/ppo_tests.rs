//! PPO through the run loop: lanes equal runs alone, the early stop, the schedules, the
//! advantage normalisation of a minibatch of one, resume, and a short seeded run that learns.

use super::a2c_tests::{first_difference, lanes_equal_runs_alone, pausing, quiet, records, three_lanes};
use super::*;
use crate::backend::Backend;
use crate::config::{Algo, Given, ParamKind, Schedule};
use crate::learn::{OptimizerKind, OptimizerState};
use crate::param::Hidden;
use crate::run::fsio::ScratchDir;
use crate::run::record::{read_episodes, read_updates, UpdateRow};
use crate::run::UPDATES_FILE;

/// A small PPO: 4 CartPole copies, rollouts of 16 steps (64 samples) in minibatches of 24 (the
/// third one short), 3 epochs, a 15-step cap (rollouts hold truncations), networks 16x16.
fn ppo(timesteps: u64) -> Given {
    Given {
        algo: Algo::Ppo,
        policy: ParamKind::Mlp,
        value: Some(ParamKind::Mlp),
        hidden: Some(Hidden(vec![16, 16])),
        max_steps: 15,
        alpha_theta: 1e-3,
        alpha_w: None,
        optimizer: OptimizerKind::Adam,
        episodes: None,
        timesteps: Some(timesteps),
        envs: Some(4),
        n_steps: Some(16),
        batch_size: Some(24),
        n_epochs: Some(3),
        update: None,
        truncation: None,
        gamma_t: None,
        fourier_order: None,
        policy_features: None,
        ..crate::config::test_given(ParamKind::Mlp, ParamKind::Mlp)
    }
}

fn updates(dir: &Path) -> Vec<UpdateRow> {
    read_updates(&dir.join(UPDATES_FILE)).expect("updates")
}

/// The optimiser's step count in a run's checkpoint: its gradient steps.
fn gradient_steps(dir: &Path) -> u64 {
    let loaded = checkpoint::load(&dir.join(CHECKPOINT_FILE), &Backend::Ndarray.device()).expect("checkpoint");
    match loaded.optimizers {
        Some(OptimizerState::Adam { steps, .. }) => steps,
        _ => panic!("PPO steps by Adam"),
    }
}

/// Three lanes, one with its own learning rate, γ and budget; linear schedules of the rate and
/// of ε, value clipping, an entropy bonus and an early stop that some updates reach: each lane's
/// episodes, updates and final parameters equal its run alone's, on both backends, and normalised.
#[test]
fn lanes_of_ppo_equal_runs_alone() {
    for (backend, normalize) in [
        (Backend::Ndarray, false),
        (Backend::Flex, false),
        (Backend::Ndarray, true),
    ] {
        let base = Given {
            backend,
            normalize: Some(normalize),
            lr_schedule: Some(Schedule::Linear),
            clip_schedule: Some(Schedule::Linear),
            clip_range_vf: Some(0.2),
            target_kl: Some(2e-5),
            ent_coef: Some(0.01),
            ..ppo(1280)
        }
        .resolve()
        .expect("valid");
        let cfgs = three_lanes(&base, 3e-3, 768);
        let scratch = ScratchDir::new().expect("scratch");
        let what = format!("{backend:?} (normalised: {normalize})");
        let solos = lanes_equal_runs_alone(&cfgs, &scratch, &what);
        for (i, (cfg, solo)) in cfgs.iter().zip(&solos).enumerate() {
            assert!(records(solo).0.iter().any(|r| r.contains("truncated: 1")), "lane {i}");
            let rows = updates(solo);
            assert_eq!(rows.last().expect("one").timesteps, cfg.timesteps.expect("a budget"));
            // 3 epochs of 3 minibatches is 9 steps an update; the early stop takes fewer.
            let steps = gradient_steps(solo);
            assert!(
                steps < 9 * rows.len() as u64,
                "{what}, lane {i}: the early stop must act ({steps} steps)"
            );
            assert!(
                steps > rows.len() as u64,
                "{what}, lane {i}: and not at every first step"
            );
        }
    }
}

/// With a target_kl no minibatch after the first can meet (r = 1 at the first step, so its
/// approx_kl is 0), every update makes exactly one gradient step; without one, every epoch's
/// every minibatch is a step.
#[test]
fn target_kl_stops_an_updates_training() {
    let scratch = ScratchDir::new().expect("scratch");
    let stopped = scratch.path().join("stopped");
    let cfg = Given {
        target_kl: Some(1e-9),
        ..ppo(640)
    }
    .resolve()
    .expect("valid");
    train(&cfg, &stopped, false, quiet()).expect("trains");
    let rows = updates(&stopped);
    assert_eq!(rows.len(), 10);
    assert_eq!(gradient_steps(&stopped), 10, "one step per rollout");
    assert!(rows.iter().all(|r| r.approx_kl.is_some_and(|kl| kl > 1.5e-9)));

    let full = scratch.path().join("full");
    let cfg = ppo(640).resolve().expect("valid");
    train(&cfg, &full, false, quiet()).expect("trains");
    assert_eq!(
        gradient_steps(&full),
        10 * 3 * 3,
        "3 epochs of 3 minibatches per rollout"
    );
}

/// Linear schedules as SB3 counts progress, after each rollout: the first update takes
/// (1 − 64/640) of the initial rate and ε, the last 0; a constant ε stays.
#[test]
fn linear_schedules_at_their_first_and_last_updates() {
    let scratch = ScratchDir::new().expect("scratch");
    let cfg = Given {
        lr_schedule: Some(Schedule::Linear),
        clip_range: Some(0.3),
        clip_schedule: Some(Schedule::Linear),
        ..ppo(640)
    }
    .resolve()
    .expect("valid");
    train(&cfg, scratch.path(), true, quiet()).expect("trains");
    let rows = updates(scratch.path());
    let (first, last) = (&rows[0], rows.last().expect("rows"));
    assert_eq!(first.learning_rate, 1e-3 * (1.0 - 64.0 / 640.0));
    assert_eq!(first.clip_range, Some(0.3 * (1.0 - 64.0 / 640.0)));
    assert_eq!((last.learning_rate, last.clip_range), (0.0, Some(0.0)));

    let constant = scratch.path().join("constant");
    train(&ppo(640).resolve().expect("valid"), &constant, false, quiet()).expect("trains");
    assert!(updates(&constant)
        .iter()
        .all(|r| r.clip_range == Some(0.2) && r.learning_rate == 1e-3));
}

/// Minibatches of one sample are not normalised (their std is 0/0): with batch size 1 a run with
/// advantage normalisation is the run without it, bit for bit, and finite.
#[test]
fn advantage_normalisation_skips_a_minibatch_of_one() {
    let scratch = ScratchDir::new().expect("scratch");
    let run = |normalize_advantage: bool, name: &str| {
        let cfg = Given {
            batch_size: Some(1),
            n_epochs: Some(1),
            normalize_advantage: Some(normalize_advantage),
            ..ppo(128)
        }
        .resolve()
        .expect("valid");
        let dir = scratch.path().join(name);
        let summary = train(&cfg, &dir, false, quiet()).expect("trains");
        assert_eq!(summary.status, RunStatus::Complete);
        records(&dir)
    };
    let (on, off) = (run(true, "on"), run(false, "off"));
    assert!(on == off, "{}", first_difference(&on, &off));
    assert!(on.2.iter().all(|&b| f32::from_bits(b).is_finite()));
    // With minibatches of several samples normalisation changes the run.
    let cfg = Given {
        normalize_advantage: Some(false),
        ..ppo(128)
    };
    let dir = scratch.path().join("raw");
    train(&cfg.resolve().expect("valid"), &dir, false, quiet()).expect("trains");
    let normalised = scratch.path().join("normalised");
    train(&ppo(128).resolve().expect("valid"), &normalised, false, quiet()).expect("trains");
    assert_ne!(records(&dir).2, records(&normalised).2);
}

/// Paused between rollouts and resumed, a normalised run equals the run never paused: the
/// minibatches of each rollout come from its own stream, whatever the session.
#[test]
fn paused_and_resumed_ppo_runs_equal_straight_runs() {
    let cfg = Given {
        normalize: Some(true),
        lr_schedule: Some(Schedule::Linear),
        ..ppo(1024)
    }
    .resolve()
    .expect("valid");
    let scratch = ScratchDir::new().expect("scratch");
    let straight = scratch.path().join("straight");
    train(&cfg, &straight, false, quiet()).expect("trains");
    let paused = scratch.path().join("paused");
    let first = train(&cfg, &paused, false, pausing(12)).expect("trains");
    assert_eq!(first.status, RunStatus::Interrupted);
    assert!(first.total_steps < 1024 && first.total_steps.is_multiple_of(64));
    let last = resume(&paused, quiet()).expect("resumes");
    assert_eq!(last.status, RunStatus::Complete);
    let (a, b) = (records(&paused), records(&straight));
    assert!(a == b, "{}", first_difference(&a, &b));
    assert_eq!(gradient_steps(&paused), gradient_steps(&straight));
}

/// The zoo's CartPole-v1 setting (8 environments, n_steps 32, batch 256, λ 0.8, γ 0.98, 20
/// epochs, linear rate from 1e-3 and ε from 0.2, a 500-step cap, 64x64 tanh), cut to 25,600
/// steps: the last 100 episodes' mean return is several times the first 100's.
#[test]
fn ppo_learns_cartpole() {
    let cfg = Given {
        envs: Some(8),
        n_steps: Some(32),
        batch_size: Some(256),
        n_epochs: Some(20),
        gae_lambda: Some(0.8),
        gamma: 0.98,
        alpha_theta: 1e-3,
        lr_schedule: Some(Schedule::Linear),
        clip_schedule: Some(Schedule::Linear),
        max_steps: 500,
        hidden: None,
        seed: 0,
        ..ppo(25_600)
    }
    .resolve()
    .expect("valid");
    let scratch = ScratchDir::new().expect("scratch");
    let summary = train(&cfg, scratch.path(), true, quiet()).expect("trains");
    let rows = read_episodes(&scratch.path().join(EPISODES_FILE)).expect("episodes");
    let first100 = rows[..100].iter().map(|r| r.episode_return).sum::<f64>() / 100.0;
    assert!(first100 < 40.0, "the first episodes are a random policy's: {first100}");
    assert!(
        summary.last100_mean > 150.0,
        "PPO must learn: last-100 mean {} (first 100: {first100})",
        summary.last100_mean
    );
    assert_eq!(summary.updates, Some(100));
}
