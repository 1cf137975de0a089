//! Gymnasium's task IDs for the environments pgrad runs natively: each version's episode cap and
//! reward threshold as Gymnasium's registry gives them (`gymnasium.spec(id)`, Gymnasium 1.4.0).
//! An ID names a task: an environment and the cap it is run under.

use super::EnvKind;
use serde::{Deserialize, Serialize};

/// A Gymnasium ID pgrad runs natively.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum GymId {
    #[serde(rename = "CartPole-v0")]
    CartPoleV0,
    #[serde(rename = "CartPole-v1")]
    CartPoleV1,
    #[serde(rename = "Acrobot-v1")]
    AcrobotV1,
    #[serde(rename = "MountainCar-v0")]
    MountainCarV0,
    #[serde(rename = "MountainCarContinuous-v0")]
    MountainCarContinuousV0,
    #[serde(rename = "Pendulum-v1")]
    PendulumV1,
}

/// One entry of Gymnasium's registry.
pub struct Registration {
    pub id: GymId,
    pub name: &'static str,
    pub env: EnvKind,
    pub max_episode_steps: usize,
    /// None where Gymnasium registers none (Pendulum-v1).
    pub reward_threshold: Option<f64>,
}

pub const REGISTRY: &[Registration] = &[
    Registration {
        id: GymId::CartPoleV0,
        name: "CartPole-v0",
        env: EnvKind::Cartpole,
        max_episode_steps: 200,
        reward_threshold: Some(195.0),
    },
    Registration {
        id: GymId::CartPoleV1,
        name: "CartPole-v1",
        env: EnvKind::Cartpole,
        max_episode_steps: 500,
        reward_threshold: Some(475.0),
    },
    Registration {
        id: GymId::AcrobotV1,
        name: "Acrobot-v1",
        env: EnvKind::Acrobot,
        max_episode_steps: 500,
        reward_threshold: Some(-100.0),
    },
    Registration {
        id: GymId::MountainCarV0,
        name: "MountainCar-v0",
        env: EnvKind::MountainCar,
        max_episode_steps: 200,
        reward_threshold: Some(-110.0),
    },
    Registration {
        id: GymId::MountainCarContinuousV0,
        name: "MountainCarContinuous-v0",
        env: EnvKind::MountainCarContinuous,
        max_episode_steps: 999,
        reward_threshold: Some(90.0),
    },
    Registration {
        id: GymId::PendulumV1,
        name: "Pendulum-v1",
        env: EnvKind::Pendulum,
        max_episode_steps: 200,
        reward_threshold: None,
    },
];

impl GymId {
    pub fn registration(self) -> &'static Registration {
        REGISTRY.iter().find(|r| r.id == self).expect("every ID is registered")
    }

    pub fn from_name(name: &str) -> Option<GymId> {
        REGISTRY.iter().find(|r| r.name == name).map(|r| r.id)
    }

    pub fn name(self) -> &'static str {
        self.registration().name
    }

    pub fn env(self) -> EnvKind {
        self.registration().env
    }

    /// The version of `env` whose cap is `max_steps`, if Gymnasium registers one.
    pub fn with_cap(env: EnvKind, max_steps: usize) -> Option<GymId> {
        REGISTRY
            .iter()
            .find(|r| r.env == env && r.max_episode_steps == max_steps)
            .map(|r| r.id)
    }
}

/// What `--env` names: one of pgrad's environments, by its short name or by a Gymnasium ID (which
/// also sets the cap).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Task {
    pub env: EnvKind,
    pub gym_id: Option<GymId>,
}

impl From<EnvKind> for Task {
    fn from(env: EnvKind) -> Task {
        Task { env, gym_id: None }
    }
}

impl From<GymId> for Task {
    fn from(id: GymId) -> Task {
        Task {
            env: id.env(),
            gym_id: Some(id),
        }
    }
}

impl Task {
    /// A short name (`cartpole`, or a registered environment's) or a Gymnasium ID (`CartPole-v1`).
    pub fn from_name(name: &str) -> Option<Task> {
        GymId::from_name(name)
            .map(Task::from)
            .or_else(|| EnvKind::from_name(name).map(Task::from))
    }

    /// Its name as given: the ID, or the short name.
    pub fn name(self) -> &'static str {
        self.gym_id.map_or(self.env.name(), GymId::name)
    }

    /// The cap: the version's, or the environment's default.
    pub fn default_max_steps(self) -> usize {
        self.gym_id
            .map_or(self.env.default_max_steps(), |id| id.registration().max_episode_steps)
    }

    /// Every name `--env` takes for pgrad's own environments: each short name, then its IDs.
    pub fn names() -> Vec<&'static str> {
        <EnvKind as crate::choices::Choices>::ALL
            .iter()
            .flat_map(|&env| {
                std::iter::once(env.name()).chain(REGISTRY.iter().filter(move |r| r.env == env).map(|r| r.name))
            })
            .collect()
    }
}

/// Where the solved threshold of `env` under a cap of `max_steps` comes from, for the line that
/// prints it.
pub fn threshold_source(env: EnvKind, max_steps: usize) -> String {
    let threshold = env.solved_threshold(max_steps);
    let versions = || REGISTRY.iter().filter(move |r| r.env == env);
    if let Some(r) = versions().find(|r| r.reward_threshold == Some(threshold)) {
        return format!("Gymnasium's {} reward_threshold", r.name);
    }
    let own = env.spec().threshold_source;
    match versions().next() {
        Some(r) if r.reward_threshold.is_none() => format!("{own}: {} has none in Gymnasium's registry", r.name),
        _ => own.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each ID reads back, names its environment, and its cap and threshold are Gymnasium's; the
    /// threshold pgrad judges a run by under that cap is the registry's where it has one.
    #[test]
    fn ids_are_gymnasiums() {
        for r in REGISTRY {
            let task = Task::from_name(r.name).expect("an ID reads");
            assert_eq!((task.env, task.gym_id), (r.env, Some(r.id)));
            assert_eq!(task.default_max_steps(), r.max_episode_steps);
            assert_eq!(GymId::with_cap(r.env, r.max_episode_steps), Some(r.id));
            let id: GymId = serde_json::from_value(serde_json::json!(r.name)).expect("serde name");
            assert_eq!(id, r.id);
            if let Some(threshold) = r.reward_threshold {
                assert_eq!(r.env.solved_threshold(r.max_episode_steps), threshold, "{}", r.name);
            }
        }
        assert_eq!(Task::from_name("CartPole-v1").map(|t| t.default_max_steps()), Some(500));
        assert_eq!(Task::from_name("CartPole-v0").map(|t| t.default_max_steps()), Some(200));
        assert_eq!(Task::from_name("cartpole").map(|t| t.gym_id), Some(None));
        assert_eq!(Task::from_name("Cartpole-v1"), None);
        assert_eq!(Task::names().len(), 12);
        for (env, cap, source) in [
            (EnvKind::Cartpole, 500, "Gymnasium's CartPole-v1 reward_threshold"),
            (EnvKind::Cartpole, 200, "Gymnasium's CartPole-v0 reward_threshold"),
            (EnvKind::Cartpole, 1000, "97.5 % of the cap, as CartPole-v0's"),
            (EnvKind::Acrobot, 1000, "Gymnasium's Acrobot-v1 reward_threshold"),
            (
                EnvKind::Pendulum,
                200,
                "pgrad's: Pendulum-v1 has none in Gymnasium's registry",
            ),
        ] {
            assert_eq!(threshold_source(env, cap), source);
        }
    }
}
