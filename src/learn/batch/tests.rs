//! The contract of vectorised seeds: every lane's episode records equal, bit for bit, those of
//! the same seed trained alone — for both learners, both parameterisations and both backends,
//! also when another lane diverges, and on flex with episodes longer than 256 steps.

use super::*;
use crate::backend::{in_pool, Backend};
use crate::config::{Algo, ParamKind, RunConfig};
use crate::env::EnvKind;
use crate::learn::{Agent, Learner, OptimizerKind, UpdateMode};
use crate::param::{AnyPolicy, AnyValue};
use crate::rng::{self, Stream};

/// The initial modules of `seed`; `corrupt` makes the run diverge within its first episodes.
fn initial(cfg: &RunConfig, seed: u64, corrupt: bool, device: &Device) -> (AnyPolicy, AnyValue) {
    let spec = cfg.model_spec();
    let mut init = rng::stream(seed, Stream::Init, 0);
    let policy = spec.policy(Some(&mut init), device);
    let value = spec.value(Some(&mut init), device);
    if !corrupt {
        return (policy, value);
    }
    // MLP: a value off by 1e36, δ ≈ −1e36 drives the networks to overflow within a few episodes.
    // Linear (whose SGD would recover): an infinite weight, δ is NaN at once. Built from host
    // data, so these are fresh parameters, not a graph hanging off the old ones.
    let value = match value {
        AnyValue::Mlp(mut m) => {
            m.l2.bias = Some(burn::module::Param::from_data(
                TensorData::new(vec![1e36f32], [1]),
                device,
            ));
            AnyValue::Mlp(m)
        }
        AnyValue::Fourier(f) => {
            let mut w = vec![0.0f32; f.basis.dim()];
            w[0] = f32::INFINITY;
            AnyValue::Fourier(crate::param::FourierValue::from_w(w, f.basis.clone(), device))
        }
    };
    (policy, value)
}

/// What `pgrad train` records per episode (wall clock aside), as text so that NaN equals NaN.
fn record(stats: &EpisodeStats) -> String {
    format!("{stats:?}")
}

fn solo(cfg: &RunConfig, seed: u64, corrupt: bool) -> Vec<String> {
    let device = cfg.backend.train_device();
    let (policy, value) = initial(cfg, seed, corrupt, &device);
    let mut agent = Agent::new(policy, value, OptimizerKind::Sgd, cfg.alpha_theta, cfg.alpha_w, &device);
    let mut learner: Box<dyn Learner<AnyPolicy, AnyValue>> = match cfg.algo {
        Algo::Reinforce => Box::new(cfg.reinforce()),
        Algo::ActorCritic => Box::new(cfg.actor_critic()),
    };
    let mut env = cfg.env.make(cfg.max_steps);
    let mut out = Vec::new();
    for e in 0..cfg.episodes {
        let mut rng = rng::stream(seed, Stream::Episode, e as u64);
        let stats = learner.episode(&mut agent, env.as_mut(), &mut rng);
        out.push(record(&stats));
        if stats.diverged || !agent.is_finite() {
            break;
        }
    }
    out
}

fn batched(cfg: &RunConfig, seeds: &[u64], corrupt: Option<usize>) -> Vec<Vec<String>> {
    let device = cfg.backend.train_device();
    let (policies, values): (Vec<_>, Vec<_>) = seeds
        .iter()
        .enumerate()
        .map(|(i, &s)| initial(cfg, s, corrupt == Some(i), &device))
        .unzip();
    let mut agent = BatchAgent::new(&policies, &values, cfg.alpha_theta, cfg.alpha_w, &device);
    let lanes = seeds
        .iter()
        .enumerate()
        .map(|(i, &s)| Lane::new(i, s, 0, cfg.env.make(cfg.max_steps)))
        .collect();
    let mut learner: Box<dyn BatchLearner> = match cfg.algo {
        Algo::Reinforce => Box::new(BatchReinforce(cfg.reinforce())),
        Algo::ActorCritic => Box::new(BatchActorCritic(cfg.actor_critic())),
    };
    let mut out = vec![Vec::new(); seeds.len()];
    lockstep(
        learner.as_mut(),
        &mut agent,
        lanes,
        |lane, stats, snapshot, position| {
            out[lane.id].push(record(stats));
            if stats.diverged || !snapshot.lane(position).finite || lane.episode == cfg.episodes {
                Next::Leave
            } else {
                Next::Continue
            }
        },
    );
    out
}

/// Lane 1 of 4 diverges; every lane equals its solo run, and the others run to the end.
fn check(cfg: RunConfig) {
    for backend in [Backend::Ndarray, Backend::Flex] {
        let cfg = RunConfig { backend, ..cfg.clone() };
        let seeds = [11u64, 12, 13, 14];
        let (lanes, alone) = in_pool(|| {
            let lanes = batched(&cfg, &seeds, Some(1));
            let alone: Vec<Vec<String>> = seeds.iter().enumerate().map(|(i, &s)| solo(&cfg, s, i == 1)).collect();
            (lanes, alone)
        });
        for (i, seed) in seeds.iter().enumerate() {
            assert_eq!(
                lanes[i], alone[i],
                "{backend:?} seed {seed}: the vectorised run differs from the run alone"
            );
            if i == 1 {
                assert!(
                    lanes[i].len() < cfg.episodes,
                    "seed {seed} must diverge: {:?}",
                    lanes[i]
                );
            } else {
                assert_eq!(lanes[i].len(), cfg.episodes, "seed {seed} must run every episode");
            }
        }
        assert_ne!(lanes[0], lanes[2], "different seeds must differ");
    }
}

fn config(algo: Algo, param: ParamKind) -> RunConfig {
    RunConfig {
        algo,
        policy: param,
        value: param,
        hidden: 32,
        alpha_theta: 2f64.powi(-8),
        alpha_w: 2f64.powi(-8),
        episodes: 12,
        ..crate::run::checkpoint::tests_config()
    }
}

#[test]
fn vectorised_actor_critic_mlp_equals_solo_runs() {
    check(config(Algo::ActorCritic, ParamKind::Mlp));
}

#[test]
fn vectorised_actor_critic_linear_equals_solo_runs() {
    check(RunConfig {
        confidence_threshold: Some(0.9),
        alpha_theta: 0.05,
        alpha_w: 0.01,
        ..config(Algo::ActorCritic, ParamKind::Linear)
    });
}

#[test]
fn vectorised_reinforce_mlp_episode_updates_equal_solo_runs() {
    check(RunConfig {
        update: UpdateMode::Episode,
        truncation: crate::learn::Truncation::Bootstrap,
        max_steps: 40,
        ..config(Algo::Reinforce, ParamKind::Mlp)
    });
}

#[test]
fn vectorised_reinforce_linear_step_updates_equal_solo_runs() {
    check(RunConfig {
        alpha_theta: 0.05,
        alpha_w: 0.01,
        ..config(Algo::Reinforce, ParamKind::Linear)
    });
}

#[test]
fn vectorised_reinforce_on_flex_equals_solo_runs_past_256_steps() {
    // Acrobot's early episodes run to the 500-step cap: batches pad to 500 rows, and so must the
    // solo run, or flex's kernel for [rows, 128]·[128, 1] differs between the two.
    let cfg = RunConfig {
        env: EnvKind::Acrobot,
        max_steps: 500,
        update: UpdateMode::Episode,
        episodes: 3,
        backend: Backend::Flex,
        ..config(Algo::Reinforce, ParamKind::Mlp)
    };
    assert_eq!(cfg.reinforce().pad_to, Some(500));
    let seeds = [1u64, 2, 3];
    let lanes = batched(&cfg, &seeds, None);
    for (i, &seed) in seeds.iter().enumerate() {
        assert_eq!(lanes[i], solo(&cfg, seed, false), "seed {seed}");
    }
    assert!(
        lanes.iter().flatten().any(|r| r.contains("length: 500")),
        "an episode must pass 256 steps"
    );
}
