//! `.pgrad` checkpoints: one self-describing file holding the run's config, the model spec and
//! the policy and value parameters in Burn's burnpack format.
//!
//! Layout: the magic `PGRADCK1`, then sections `[u16 name length][name][u64 length][bytes]`
//! (`meta.json`, `policy.bpk`, `value.bpk`, the optimiser's, and for an interrupted rollout run
//! `rollout.msgpack`), then `END!` and the FNV-1a 64 checksum of everything before it. A truncated or altered file fails the checksum instead of loading half a model.

use crate::config::RunConfig;
use crate::env::{Normalization, VecEnvState};
use crate::learn::{OptimizerState, RolloutState};
use crate::param::{AnyPolicy, AnyValue, ModelSpec};
use burn::module::{Module, ModuleMapper, Param, ParamId};
use burn::prelude::{Device, Tensor};
use burn::store::ModuleRecord;
use burn::tensor::Bytes;
use serde::{Deserialize, Serialize};
use std::path::Path;

const MAGIC: &[u8; 8] = b"PGRADCK1";
const TRAILER: &[u8; 4] = b"END!";

#[derive(Debug, thiserror::Error)]
pub enum CheckpointError {
    #[error("cannot read {path}: {source}")]
    Io { path: String, source: std::io::Error },
    #[error("{path} is not a pgrad checkpoint (no PGRADCK1 header)")]
    NotACheckpoint { path: String },
    #[error("{path}: {detail}")]
    ForeignEnv { path: String, detail: String },
    #[error("{path} is truncated or corrupt ({detail})")]
    Corrupt { path: String, detail: String },
    #[error("{path}: the saved parameters do not fit the model it describes: {detail}")]
    Mismatch { path: String, detail: String },
}

/// What a checkpoint says about itself.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CheckpointMeta {
    pub format: String,
    pub pgrad_version: String,
    #[serde(deserialize_with = "crate::config::read")]
    pub config: RunConfig,
    pub model: ModelSpec,
    /// Training episodes behind these parameters.
    pub episodes_trained: usize,
    /// A normalised run's statistics (`--normalize`), which its policy's observations pass
    /// through.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub normalization: Option<Normalization>,
}

impl CheckpointMeta {
    pub fn new(config: &RunConfig, model: &ModelSpec, episodes_trained: usize) -> Self {
        CheckpointMeta {
            format: "pgrad-checkpoint-1".into(),
            pgrad_version: env!("CARGO_PKG_VERSION").into(),
            config: config.clone(),
            model: model.clone(),
            episodes_trained,
            normalization: None,
        }
    }

    pub fn with_normalization(mut self, normalization: Option<Normalization>) -> Self {
        self.normalization = normalization;
        self
    }
}

/// What a rollout run needs beyond its parameters to go on exactly where it stopped: the
/// environments mid-episode, the learner's episodes in progress and where the run is. Saved as
/// MessagePack, whose floats are exact.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RolloutResume {
    pub timesteps: u64,
    pub updates: usize,
    pub lane: RolloutState,
    pub vector: VecEnvState,
}

/// FNV-1a 64: the checkpoint's checksum (and the golden records' digest).
pub fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf29ce484222325u64, |h, &b| {
        (h ^ b as u64).wrapping_mul(0x100000001b3)
    })
}

/// Section `name`: the burnpack bytes of `m`. Each parameter is saved under an id made from the
/// section's name and the parameter's place in the module: Burn draws ids at random, so two runs
/// of the same config and seed would otherwise write different bytes. (A loaded module's
/// parameters are matched by name, and an optimiser's moments by place.)
fn module_section<M: Module>(name: &'static str, m: &M) -> std::io::Result<(&'static str, Vec<u8>)> {
    let bytes = m
        .clone()
        .map(&mut IdsByPlace {
            base: fnv1a(name.as_bytes()) << 16,
            place: 0,
        })
        .into_record()
        .into_bytes()
        .map_err(|e| std::io::Error::other(format!("{e:?}")))?;
    Ok((name, bytes.to_vec()))
}

/// Gives the parameters the ids `base + place`, in the module's order.
struct IdsByPlace {
    base: u64,
    place: u64,
}

impl ModuleMapper for IdsByPlace {
    fn map_float<const D: usize>(&mut self, param: Param<Tensor<D>>) -> Param<Tensor<D>> {
        let (_, tensor, mapper) = param.consume();
        self.place += 1;
        Param::from_mapped_value(ParamId::from(self.base.wrapping_add(self.place)), tensor, mapper)
    }
}

/// The `adam.json` section: Adam's updates so far (its moments are modules of their own).
#[derive(Serialize, Deserialize)]
struct AdamSteps {
    steps: u64,
}

/// The checkpoint file's bytes for these modules (and, to resume training, their optimisers and
/// a rollout run's state).
pub fn encode(
    meta: &CheckpointMeta,
    policy: &AnyPolicy,
    value: &AnyValue,
    optimizers: Option<&OptimizerState>,
    rollout: Option<&RolloutResume>,
) -> std::io::Result<Vec<u8>> {
    let meta_json = serde_json::to_vec_pretty(meta).map_err(std::io::Error::other)?;
    let mut out = MAGIC.to_vec();
    let mut sections = vec![
        ("meta.json", meta_json),
        module_section("policy.bpk", policy)?,
        module_section("value.bpk", value)?,
    ];
    match optimizers {
        None => {}
        Some(OptimizerState::Burn { policy, value }) => {
            sections.push(("optimizer_policy.bpk", policy.clone()));
            sections.push(("optimizer_value.bpk", value.clone()));
        }
        Some(OptimizerState::Adam { steps, m, v }) => {
            let steps = serde_json::to_vec(&AdamSteps { steps: *steps }).map_err(std::io::Error::other)?;
            sections.push(("adam.json", steps));
            sections.push(module_section("adam_m_policy.bpk", &m.0)?);
            sections.push(module_section("adam_m_value.bpk", &m.1)?);
            sections.push(module_section("adam_v_policy.bpk", &v.0)?);
            sections.push(module_section("adam_v_value.bpk", &v.1)?);
        }
    }
    if let Some(rollout) = rollout {
        sections.push((
            "rollout.msgpack",
            rmp_serde::to_vec_named(rollout).map_err(std::io::Error::other)?,
        ));
    }
    for (name, data) in sections {
        out.extend_from_slice(&(name.len() as u16).to_le_bytes());
        out.extend_from_slice(name.as_bytes());
        out.extend_from_slice(&(data.len() as u64).to_le_bytes());
        out.extend_from_slice(&data);
    }
    out.extend_from_slice(TRAILER);
    let sum = fnv1a(&out);
    out.extend_from_slice(&sum.to_le_bytes());
    Ok(out)
}

/// The sections of a checkpoint file, checked whole.
fn sections(path: &str, bytes: &[u8]) -> Result<Vec<(String, Vec<u8>)>, CheckpointError> {
    let corrupt = |detail: &str| CheckpointError::Corrupt {
        path: path.into(),
        detail: detail.into(),
    };
    if bytes.len() < MAGIC.len() || &bytes[..MAGIC.len()] != MAGIC {
        return Err(CheckpointError::NotACheckpoint { path: path.into() });
    }
    if bytes.len() < MAGIC.len() + TRAILER.len() + 8 {
        return Err(corrupt("too short"));
    }
    let (body, sum) = bytes.split_at(bytes.len() - 8);
    if &body[body.len() - TRAILER.len()..] != TRAILER
        || fnv1a(body) != u64::from_le_bytes(sum.try_into().expect("8 bytes"))
    {
        return Err(corrupt("checksum mismatch"));
    }
    let mut rest = &body[MAGIC.len()..body.len() - TRAILER.len()];
    let mut out = Vec::new();
    while !rest.is_empty() {
        let name_len = u16::from_le_bytes(
            take(&mut rest, 2)
                .ok_or_else(|| corrupt("cut section"))?
                .try_into()
                .expect("2 bytes"),
        ) as usize;
        let name =
            String::from_utf8_lossy(take(&mut rest, name_len).ok_or_else(|| corrupt("cut section"))?).into_owned();
        let len = u64::from_le_bytes(
            take(&mut rest, 8)
                .ok_or_else(|| corrupt("cut section"))?
                .try_into()
                .expect("8 bytes"),
        );
        let len = usize::try_from(len).map_err(|_| corrupt("section too large"))?;
        out.push((
            name,
            take(&mut rest, len)
                .ok_or_else(|| corrupt("section runs past the end"))?
                .to_vec(),
        ));
    }
    Ok(out)
}

/// The first `n` bytes of `rest`, advancing it.
fn take<'a>(rest: &mut &'a [u8], n: usize) -> Option<&'a [u8]> {
    if rest.len() < n {
        return None;
    }
    let (head, tail) = rest.split_at(n);
    *rest = tail;
    Some(head)
}

/// A checkpoint read back: its description and the modules on `device`.
pub struct Loaded {
    pub meta: CheckpointMeta,
    pub policy: AnyPolicy,
    pub value: AnyValue,
    pub optimizers: Option<OptimizerState>,
    /// An interrupted rollout run's state.
    pub rollout: Option<RolloutResume>,
}

pub fn load(path: &Path, device: &Device) -> Result<Loaded, CheckpointError> {
    let p = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|source| CheckpointError::Io {
        path: p.clone(),
        source,
    })?;
    let sections = sections(&p, &bytes)?;
    let get = |name: &str| {
        sections
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, d)| d.clone())
            .ok_or_else(|| CheckpointError::Corrupt {
                path: p.clone(),
                detail: format!("no {name} section"),
            })
    };
    let meta_bytes = get("meta.json")?;
    let meta: CheckpointMeta = serde_json::from_slice(&meta_bytes).map_err(|e| {
        let value: Option<serde_json::Value> = serde_json::from_slice(&meta_bytes).ok();
        match value.as_ref().and_then(|v| crate::env::foreign_env(v.get("config")?)) {
            Some(name) => CheckpointError::ForeignEnv {
                path: p.clone(),
                detail: crate::env::unknown_env(&name),
            },
            None => CheckpointError::Corrupt {
                path: p.clone(),
                detail: format!("meta.json: {e}"),
            },
        }
    })?;
    let mismatch = |e: burn::store::RecordError| CheckpointError::Mismatch {
        path: p.clone(),
        detail: format!("{e:?}"),
    };
    let record = |name: &str| -> Result<ModuleRecord, CheckpointError> {
        ModuleRecord::from_bytes(Bytes::from_bytes_vec(get(name)?)).map_err(mismatch)
    };
    let policy = meta
        .model
        .policy(None, device)
        .try_load_record(record("policy.bpk")?)
        .map_err(mismatch)?;
    let value = meta
        .model
        .value(None, device)
        .try_load_record(record("value.bpk")?)
        .map_err(mismatch)?;
    let optimizers = if let Ok(steps) = get("adam.json") {
        let steps: AdamSteps = serde_json::from_slice(&steps).map_err(|e| CheckpointError::Corrupt {
            path: p.clone(),
            detail: format!("adam.json: {e}"),
        })?;
        let policy_like = |name: &str| -> Result<AnyPolicy, CheckpointError> {
            meta.model
                .policy(None, device)
                .try_load_record(record(name)?)
                .map_err(mismatch)
        };
        let value_like = |name: &str| -> Result<AnyValue, CheckpointError> {
            meta.model
                .value(None, device)
                .try_load_record(record(name)?)
                .map_err(mismatch)
        };
        Some(OptimizerState::Adam {
            steps: steps.steps,
            m: (policy_like("adam_m_policy.bpk")?, value_like("adam_m_value.bpk")?),
            v: (policy_like("adam_v_policy.bpk")?, value_like("adam_v_value.bpk")?),
        })
    } else {
        match (get("optimizer_policy.bpk"), get("optimizer_value.bpk")) {
            (Ok(policy), Ok(value)) => Some(OptimizerState::Burn { policy, value }),
            _ => None,
        }
    };
    let rollout = match get("rollout.msgpack") {
        Ok(bytes) => Some(rmp_serde::from_slice(&bytes).map_err(|e| CheckpointError::Corrupt {
            path: p.clone(),
            detail: format!("rollout.msgpack: {e}"),
        })?),
        Err(_) => None,
    };
    Ok(Loaded {
        meta,
        policy,
        value,
        optimizers,
        rollout,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fnv1a_matches_the_reference_vectors() {
        assert_eq!(fnv1a(b""), 0xcbf29ce484222325);
        assert_eq!(fnv1a(b"a"), 0xaf63dc4c8601ec8c);
        assert_eq!(fnv1a(b"foobar"), 0x85944171f73967e8);
    }

    /// Every checkpoint shipped in `models/` loads and writes back to its own bytes, every
    /// section: the parameter names, their numbered ids, the model spec and the config hold.
    /// (Configs in the flat layout of older files: `tests/data/adam-run-before-lane-adam`.)
    #[test]
    fn shipped_models_encode_back_to_their_own_bytes() {
        let models = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("models");
        let mut checked = 0;
        for entry in std::fs::read_dir(&models).expect("models/") {
            let path = entry.expect("entry").path();
            if path.extension().is_none_or(|e| e != "pgrad") {
                continue;
            }
            let name = path.display().to_string();
            let loaded = load(&path, &crate::backend::Backend::Ndarray.device()).expect("loads");
            let again = encode(
                &loaded.meta,
                &loaded.policy,
                &loaded.value,
                loaded.optimizers.as_ref(),
                loaded.rollout.as_ref(),
            )
            .expect("encodes");
            let file = std::fs::read(&path).expect("reads");
            let (before, after) = (
                sections(&name, &file).expect("file"),
                sections(&name, &again).expect("again"),
            );
            assert_eq!(
                before.iter().map(|s| &s.0).collect::<Vec<_>>(),
                after.iter().map(|s| &s.0).collect::<Vec<_>>()
            );
            for ((section, a), (_, b)) in before.iter().zip(&after) {
                assert!(a == b, "{name}: {section}");
            }
            assert!(file == again, "{name}");
            checked += 1;
        }
        assert!(checked >= 8, "{checked} models");
    }
}

/// A small valid config for tests.
#[cfg(test)]
pub(crate) fn tests_config() -> RunConfig {
    roundtrip::config(crate::config::ParamKind::Linear, crate::config::ParamKind::Linear)
}

#[cfg(test)]
mod roundtrip {
    use super::*;
    use crate::backend::Backend;
    use crate::config::ParamKind;
    use crate::learn::OptimizerKind;
    use crate::param::{host, rows_tensor, Policy, Value};
    use burn::tensor::activation::softmax;

    pub(crate) fn config(policy: ParamKind, value: ParamKind) -> RunConfig {
        crate::config::test_config(policy, value)
    }

    fn outputs(policy: &AnyPolicy, value: &AnyValue, device: &Device) -> Vec<u32> {
        let mut bits = Vec::new();
        for obs in [[0.01f32, -0.2, 0.03, 0.4], [1.5, 2.0, -0.15, -3.0]] {
            let (mut pp, mut vp) = (Vec::new(), Vec::new());
            policy.features(&obs, &mut pp);
            value.features(&obs, &mut vp);
            let probs = host(softmax(policy.outputs(rows_tensor(&pp, 1, pp.len(), device)), 1));
            let v = host(value.value(rows_tensor(&vp, 1, vp.len(), device)));
            bits.extend(probs.iter().chain(&v).map(|x| x.to_bits()));
        }
        bits
    }

    #[test]
    fn save_then_load_gives_bit_identical_probabilities_and_values() {
        let dir = crate::run::fsio::ScratchDir::new().expect("tempdir");
        for (p, v) in [
            (ParamKind::Mlp, ParamKind::Mlp),
            (ParamKind::Linear, ParamKind::Linear),
            (ParamKind::Linear, ParamKind::Mlp),
        ] {
            let cfg = config(p, v);
            let spec = cfg.model_spec();
            let train_dev = Backend::Ndarray.train_device();
            let mut rng = crate::rng::stream(cfg.seed, crate::rng::Stream::Init, 0);
            let policy = spec.policy(Some(&mut rng), &train_dev);
            let value = spec.value(Some(&mut rng), &train_dev);
            // Make the linear parts non-zero so the test means something.
            let mut agent = crate::learn::Agent::one(
                policy,
                value,
                cfg.policy_form(),
                OptimizerKind::Sgd,
                0.1,
                0.1,
                &train_dev,
            );
            let mut lane = crate::learn::Lane::new(0, 1, 0, cfg.env.make(200), cfg.gamma, cfg.behaviour());
            crate::learn::lanes::episode(cfg.learner().as_mut(), &mut agent, &mut lane);
            let (policy, value) = agent.modules().expect("a run alone");
            let path = dir.path().join("c.pgrad");
            let bytes = encode(&CheckpointMeta::new(&cfg, &spec, 1), policy, value, None, None).expect("encode");
            std::fs::write(&path, &bytes).expect("write");
            let plain = Backend::Ndarray.device();
            let loaded = load(&path, &plain).expect("load");
            assert_eq!(loaded.meta.config, cfg);
            let before = outputs(&policy.valid(), &value.valid(), &plain);
            assert_eq!(before, outputs(&loaded.policy, &loaded.value, &plain), "{p:?}/{v:?}");
        }
    }

    #[test]
    fn damaged_files_are_refused_with_a_reason() {
        let dir = crate::run::fsio::ScratchDir::new().expect("tempdir");
        let cfg = config(ParamKind::Mlp, ParamKind::Linear);
        let spec = cfg.model_spec();
        let dev = Backend::Ndarray.device();
        let mut rng = crate::rng::stream(0, crate::rng::Stream::Init, 0);
        let bytes = encode(
            &CheckpointMeta::new(&cfg, &spec, 0),
            &spec.policy(Some(&mut rng), &dev),
            &spec.value(None, &dev),
            None,
            None,
        )
        .expect("encode");
        let path = dir.path().join("c.pgrad");
        let try_load = |b: &[u8]| {
            std::fs::write(&path, b).expect("write");
            load(&path, &dev).err().map(|e| e.to_string()).unwrap_or_default()
        };
        assert!(try_load(&bytes[..bytes.len() / 2]).contains("truncated or corrupt"));
        let mut flipped = bytes.clone();
        flipped[bytes.len() / 2] ^= 0x40;
        assert!(try_load(&flipped).contains("truncated or corrupt"));
        assert!(try_load(b"").contains("not a pgrad checkpoint"));
        assert!(try_load(b"{\"json\": true}").contains("not a pgrad checkpoint"));
        assert!(load(&dir.path().join("missing.pgrad"), &dev).is_err());
    }

    #[test]
    fn parameters_that_do_not_fit_their_spec_are_refused() {
        // A well-formed file whose meta describes another parameterisation (hidden 16 vs 8) or
        // another environment (Acrobot's 6 inputs vs CartPole's 4).
        let dir = crate::run::fsio::ScratchDir::new().expect("tempdir");
        let dev = Backend::Ndarray.device();
        let small = config(ParamKind::Mlp, ParamKind::Mlp).with_hidden(&crate::param::Hidden::one(8));
        let mut rng = crate::rng::stream(0, crate::rng::Stream::Init, 0);
        let spec8 = small.model_spec();
        let (p8, v8) = (spec8.policy(Some(&mut rng), &dev), spec8.value(Some(&mut rng), &dev));
        let big = config(ParamKind::Mlp, ParamKind::Mlp);
        let acrobot = RunConfig {
            env: crate::env::EnvKind::Acrobot,
            max_steps: 500,
            ..small.clone()
        };
        for (cfg, mentions) in [(&big, "do not fit"), (&acrobot, "do not fit")] {
            let path = dir.path().join("c.pgrad");
            std::fs::write(
                &path,
                encode(&CheckpointMeta::new(cfg, &cfg.model_spec(), 0), &p8, &v8, None, None).expect("encode"),
            )
            .expect("write");
            let err = load(&path, &dev).err().map(|e| e.to_string()).unwrap_or_default();
            assert!(err.contains(mentions), "{err}");
        }
    }
}
