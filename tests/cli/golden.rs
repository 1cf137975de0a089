//! Golden records: digests of short runs, committed under `tests/golden/`, that every change to
//! the arithmetic of a learner, an optimiser, a parameterisation or an environment must move.
//!
//! Each run is made by the binary from its flags (so config resolution and the profiles are in
//! the net too), then reduced to three FNV-1a 64 digests: `episodes.csv` without its wall-clock
//! column, the numbers of `summary.json` (no timings, no version), and the bits of the final
//! checkpoint's parameters and optimiser moments. The bits depend on the CPU's matmul kernels
//! (matrixmultiply's for ndarray, gemm's for flex, both chosen by CPU feature at run time), so
//! the digests are kept per kernel: `tests/golden/<kernel>/<group>.txt`. On a kernel with no
//! digests each test says in the test output that it checked nothing, and how to make them.
//!
//! `PGRAD_BLESS=1 cargo test --release golden` rewrites the digests of this machine's kernel.
//! Only a commit that says which records change, and why, may do that.

use crate::common::*;
use pgrad::learn::OptimizerState;
use pgrad::run::checkpoint;
use pgrad::run::fsio::ScratchDir;
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};

/// One golden run: a name and the `train` flags after `--quiet --out DIR`.
type Case = (&'static str, &'static [&'static str]);

const REINFORCE: &[Case] = &[
    ("reinforce-linear-step-sgd", &["--episodes", "30"]),
    (
        "reinforce-linear-episode-sgd",
        &["--episodes", "30", "--update", "episode"],
    ),
    (
        "reinforce-linear-no-baseline",
        &["--episodes", "30", "--baseline", "none"],
    ),
    (
        "reinforce-linear-policy-bias-mlp-value",
        &[
            "--episodes",
            "25",
            "--value",
            "mlp",
            "--policy-features",
            "obs+bias",
            "--hidden",
            "32",
        ],
    ),
    (
        "reinforce-linear-threshold-coupled",
        &[
            "--episodes",
            "30",
            "--confidence-threshold",
            "0.6",
            "--fourier-basis",
            "coupled",
            "--fourier-order",
            "3",
        ],
    ),
    (
        "reinforce-mlp-step-adam",
        &[
            "--episodes",
            "30",
            "--param",
            "mlp",
            "--optimizer",
            "adam",
            "--alpha-theta",
            "1e-3",
        ],
    ),
    (
        "reinforce-mlp-episode-sgd-bootstrap",
        &[
            "--episodes",
            "30",
            "--param",
            "mlp",
            "--update",
            "episode",
            "--truncation",
            "bootstrap",
            "--no-gamma-t",
            "--max-steps",
            "25",
            "--gamma",
            "0.95",
        ],
    ),
    (
        "reinforce-mlp-episode-adam-no-baseline",
        &[
            "--episodes",
            "30",
            "--param",
            "mlp",
            "--baseline",
            "none",
            "--update",
            "episode",
            "--optimizer",
            "adam",
            "--alpha-theta",
            "1e-3",
        ],
    ),
];

const ACTOR_CRITIC: &[Case] = &[
    (
        "actor-critic-linear-acrobot",
        &[
            "--env",
            "acrobot",
            "--algo",
            "actor-critic",
            "--param",
            "linear",
            "--episodes",
            "3",
        ],
    ),
    (
        "actor-critic-mlp-adam",
        &[
            "--algo",
            "actor-critic",
            "--param",
            "mlp",
            "--optimizer",
            "adam",
            "--alpha-theta",
            "1e-3",
            "--alpha-w",
            "1e-3",
            "--episodes",
            "30",
        ],
    ),
    (
        "actor-critic-mlp-sgd",
        &[
            "--algo",
            "actor-critic",
            "--param",
            "mlp",
            "--alpha-theta",
            "2^-12",
            "--alpha-w",
            "2^-8",
            "--episodes",
            "30",
        ],
    ),
    (
        "traces-linear-mountain-car",
        &[
            "--env",
            "mountain-car",
            "--algo",
            "actor-critic",
            "--param",
            "linear",
            "--policy-features",
            "fourier",
            "--fourier-basis",
            "coupled",
            "--fourier-order",
            "3",
            "--lambda-theta",
            "0.9",
            "--lambda-w",
            "0.9",
            "--alpha-theta",
            "0.01",
            "--alpha-w",
            "0.01",
            "--episodes",
            "3",
        ],
    ),
    (
        "traces-mlp-sgd",
        &[
            "--algo",
            "actor-critic",
            "--param",
            "mlp",
            "--lambda-theta",
            "0.5",
            "--lambda-w",
            "0.8",
            "--episodes",
            "30",
        ],
    ),
    (
        "traces-mixed-adam-acrobot-state",
        &[
            "--env",
            "acrobot",
            "--algo",
            "actor-critic",
            "--policy",
            "mlp",
            "--value",
            "linear",
            "--value-input",
            "state",
            "--fourier-order",
            "3",
            "--optimizer",
            "adam",
            "--alpha-theta",
            "1e-3",
            "--lambda-theta",
            "0.7",
            "--lambda-w",
            "0.7",
            "--episodes",
            "2",
        ],
    ),
];

const GAUSSIAN: &[Case] = &[
    (
        "gaussian-actor-critic-linear-pendulum",
        &[
            "--env",
            "pendulum",
            "--algo",
            "actor-critic",
            "--param",
            "linear",
            "--policy-features",
            "fourier",
            "--fourier-basis",
            "coupled",
            "--value-input",
            "state",
            "--fourier-order",
            "3",
            "--alpha-theta",
            "0.001",
            "--alpha-w",
            "0.03",
            "--gamma",
            "0.95",
            "--episodes",
            "5",
        ],
    ),
    (
        "gaussian-reinforce-mlp-mountain-car-continuous",
        &[
            "--env",
            "mountain-car-continuous",
            "--param",
            "mlp",
            "--hidden",
            "16",
            "--alpha-theta",
            "1e-4",
            "--episodes",
            "2",
        ],
    ),
    (
        "gaussian-traces-mlp-adam-pendulum",
        &[
            "--env",
            "pendulum",
            "--algo",
            "actor-critic",
            "--param",
            "mlp",
            "--hidden",
            "32",
            "--optimizer",
            "adam",
            "--alpha-theta",
            "1e-3",
            "--alpha-w",
            "1e-3",
            "--lambda-theta",
            "0.5",
            "--lambda-w",
            "0.5",
            "--episodes",
            "3",
        ],
    ),
];

const STUDY_AND_BOOK: &[Case] = &[
    ("study-reinforce-linear", &["--profile", "study", "--episodes", "30"]),
    (
        "study-reinforce-mlp",
        &["--profile", "study", "--param", "mlp", "--episodes", "30"],
    ),
    (
        "study-actor-critic-linear-threshold",
        &[
            "--profile",
            "study",
            "--algo",
            "actor-critic",
            "--confidence-threshold",
            "0.8",
            "--episodes",
            "30",
        ],
    ),
    (
        "study-actor-critic-mlp-acrobot-init-filter",
        &[
            "--profile",
            "study",
            "--env",
            "acrobot",
            "--algo",
            "actor-critic",
            "--param",
            "mlp",
            "--init-filter",
            "2",
            "--episodes",
            "2",
        ],
    ),
    (
        "book-short-corridor",
        &[
            "--env",
            "short-corridor",
            "--baseline",
            "none",
            "--initial-theta",
            "1.47,-1.47",
            "--pi-floor",
            "0.05",
            "--alpha-theta",
            "2^-12",
            "--episodes",
            "50",
        ],
    ),
];

/// The algorithms shaped by rollouts: their updates.csv is in the digest too.
const ROLLOUTS: &[Case] = &[
    (
        "a2c-cartpole-rmsprop",
        &[
            "--algo",
            "a2c",
            "--envs",
            "4",
            "--max-steps",
            "500",
            "--timesteps",
            "3000",
        ],
    ),
    (
        "a2c-acrobot-normalize-adam-linear-rate",
        &[
            "--algo",
            "a2c",
            "--env",
            "acrobot",
            "--envs",
            "4",
            "--max-steps",
            "40",
            "--normalize",
            "--normalize-advantage",
            "--optimizer",
            "adam",
            "--learning-rate",
            "lin_0.001",
            "--gae-lambda",
            "0.9",
            "--ent-coef",
            "0.01",
            "--n-steps",
            "8",
            "--timesteps",
            "2000",
        ],
    ),
    (
        "a2c-pendulum-log-std-parameter",
        &[
            "--algo",
            "a2c",
            "--env",
            "pendulum",
            "--envs",
            "2",
            "--timesteps",
            "2000",
        ],
    ),
    (
        "a2c-flex-cartpole",
        &[
            "--backend",
            "flex",
            "--algo",
            "a2c",
            "--envs",
            "2",
            "--timesteps",
            "2000",
        ],
    ),
    (
        "ppo-cartpole-zoo-linear-schedules",
        &[
            "--algo",
            "ppo",
            "--envs",
            "8",
            "--max-steps",
            "500",
            "--n-steps",
            "32",
            "--batch-size",
            "256",
            "--gae-lambda",
            "0.8",
            "--gamma",
            "0.98",
            "--n-epochs",
            "20",
            "--learning-rate",
            "lin_0.001",
            "--clip-range",
            "lin_0.2",
            "--timesteps",
            "2048",
        ],
    ),
    (
        "ppo-acrobot-normalize-short-minibatch",
        &[
            "--algo",
            "ppo",
            "--env",
            "acrobot",
            "--envs",
            "2",
            "--max-steps",
            "30",
            "--normalize",
            "--n-steps",
            "20",
            "--batch-size",
            "16",
            "--n-epochs",
            "3",
            "--timesteps",
            "800",
        ],
    ),
    (
        "ppo-pendulum-value-clip-target-kl-entropy",
        &[
            "--algo",
            "ppo",
            "--env",
            "pendulum",
            "--envs",
            "2",
            "--n-steps",
            "64",
            "--batch-size",
            "32",
            "--n-epochs",
            "4",
            "--clip-range-vf",
            "0.5",
            "--target-kl",
            "0.002",
            "--ent-coef",
            "0.01",
            "--normalize-advantage",
            "false",
            "--timesteps",
            "1024",
        ],
    ),
    (
        "ppo-flex-cartpole",
        &[
            "--backend",
            "flex",
            "--algo",
            "ppo",
            "--envs",
            "2",
            "--n-steps",
            "64",
            "--batch-size",
            "32",
            "--n-epochs",
            "2",
            "--timesteps",
            "1024",
        ],
    ),
];

const FLEX: &[Case] = &[
    (
        "flex-reinforce-mlp-adam",
        &[
            "--backend",
            "flex",
            "--param",
            "mlp",
            "--optimizer",
            "adam",
            "--alpha-theta",
            "1e-3",
            "--episodes",
            "20",
        ],
    ),
    (
        "flex-reinforce-linear-episode-acrobot",
        &[
            "--backend",
            "flex",
            "--env",
            "acrobot",
            "--update",
            "episode",
            "--episodes",
            "3",
        ],
    ),
    (
        "flex-traces-linear",
        &[
            "--backend",
            "flex",
            "--algo",
            "actor-critic",
            "--lambda-theta",
            "0.9",
            "--lambda-w",
            "0.5",
            "--episodes",
            "20",
        ],
    ),
    (
        "flex-gaussian-actor-critic-mlp",
        &[
            "--backend",
            "flex",
            "--env",
            "pendulum",
            "--algo",
            "actor-critic",
            "--param",
            "mlp",
            "--hidden",
            "16",
            "--alpha-theta",
            "1e-3",
            "--episodes",
            "3",
        ],
    ),
];

/// Vectorised sweeps whose batches mix configurations (step sizes and seeds): the flags after
/// `sweep --quiet --out DIR`. Every run of each is a golden run named `<sweep>/<run folder>`.
const BATCHES: &[Case] = &[
    (
        "batch-reinforce-linear-step",
        &[
            "--alpha-theta",
            "0.01,0.001",
            "--alpha-w",
            "0.001,0.02",
            "--seeds",
            "0..2",
            "--episodes",
            "20",
            "--vectorise",
            "8",
            "--jobs",
            "1",
        ],
    ),
    (
        "batch-actor-critic-mlp-adam",
        &[
            "--algo",
            "actor-critic",
            "--param",
            "mlp",
            "--optimizer",
            "adam",
            "--alpha-theta",
            "1e-3,3e-4",
            "--alpha-w",
            "1e-3",
            "--seeds",
            "0..2",
            "--episodes",
            "15",
            "--vectorise",
            "4",
            "--jobs",
            "1",
        ],
    ),
    (
        "batch-a2c-normalize",
        &[
            "--algo",
            "a2c",
            "--envs",
            "2",
            "--normalize",
            "--alpha-theta",
            "7e-4,1e-3",
            "--seeds",
            "0..2",
            "--timesteps",
            "1500",
            "--vectorise",
            "4",
            "--jobs",
            "1",
        ],
    ),
    (
        "batch-ppo-schedules",
        &[
            "--algo",
            "ppo",
            "--envs",
            "2",
            "--n-steps",
            "32",
            "--batch-size",
            "24",
            "--n-epochs",
            "2",
            "--clip-range",
            "lin_0.2",
            "--alpha-theta",
            "3e-4,1e-3",
            "--seeds",
            "0..2",
            "--timesteps",
            "640",
            "--vectorise",
            "4",
            "--jobs",
            "1",
        ],
    ),
    (
        "batch-flex-reinforce-mlp-episode",
        &[
            "--backend",
            "flex",
            "--param",
            "mlp",
            "--update",
            "episode",
            "--alpha-theta",
            "2^-8,2^-10",
            "--seeds",
            "0..2",
            "--episodes",
            "15",
            "--vectorise",
            "4",
            "--jobs",
            "1",
        ],
    ),
];

#[test]
fn golden_reinforce() {
    check("reinforce", &train_all(REINFORCE));
}

#[test]
fn golden_actor_critic() {
    check("actor-critic", &train_all(ACTOR_CRITIC));
}

#[test]
fn golden_gaussian() {
    check("gaussian", &train_all(GAUSSIAN));
}

#[test]
fn golden_study_and_book() {
    check("study-and-book", &train_all(STUDY_AND_BOOK));
}

#[test]
fn golden_rollouts() {
    check("rollouts", &train_all(ROLLOUTS));
}

#[test]
fn golden_flex() {
    check("flex", &train_all(FLEX));
}

#[test]
fn golden_vectorised_batches() {
    let tmp = ScratchDir::new().expect("tempdir");
    let mut digests = Vec::new();
    for (name, flags) in BATCHES {
        let out = tmp.path().join(name);
        let mut args = vec!["sweep", "--quiet", "--out", out.to_str().expect("utf-8")];
        args.extend_from_slice(flags);
        let o = run(&args);
        assert!(o.status.success(), "sweep {name}: {}", stderr(&o));
        let runs = run_dirs(&out);
        assert!(runs.len() >= 4, "sweep {name} made {} runs", runs.len());
        for dir in runs {
            let run = dir.file_name().expect("a run folder").to_string_lossy().into_owned();
            digests.push((format!("{name}/{run}"), digest(&dir)));
        }
    }
    check("vectorised-batches", &digests);
}

/// Each case trained alone into a scratch folder, with its digest.
fn train_all(cases: &[Case]) -> Vec<(String, String)> {
    let tmp = ScratchDir::new().expect("tempdir");
    cases
        .iter()
        .map(|(name, flags)| {
            let dir = tmp.path().join(name);
            let o = train_into(&dir, flags);
            assert!(o.status.success(), "golden run {name} failed: {}", stderr(&o));
            (name.to_string(), digest(&dir))
        })
        .collect()
}

/// `episodes=… summary=… params=…` of one run folder, and ` updates=…` where it has an
/// `updates.csv` (a rollout algorithm's).
fn digest(dir: &Path) -> String {
    let mut digest = format!(
        "episodes={:016x} summary={:016x} params={:016x}",
        checkpoint::fnv1a(episodes_without_wall_clock(dir).as_bytes()),
        checkpoint::fnv1a(summary_numbers(dir).as_bytes()),
        checkpoint::fnv1a(&parameter_bits(&dir.join("checkpoint.pgrad"))),
    );
    if dir.join("updates.csv").exists() {
        let _ = write!(
            digest,
            " updates={:016x}",
            checkpoint::fnv1a(csv_without_wall_clock(&dir.join("updates.csv")).as_bytes())
        );
    }
    digest
}

/// What `summary.json` says that depends only on config and seed, one `key=value` per line in a
/// fixed order (serde_json prints an f64 as its shortest round-trip decimal, so equal text is
/// equal bits).
fn summary_numbers(dir: &Path) -> String {
    const KEYS: &[&str] = &[
        "status",
        "episodes",
        "mean_return",
        "std_return",
        "last100_mean",
        "solved_threshold",
        "solved_at_episode",
        "best100_mean",
        "best100_episode",
        "diverged_at_episode",
        "alpha_theta",
        "alpha_w",
        "total_steps",
        "init_draws",
        "init_filter_steps",
        "vectorised",
    ];
    let text = std::fs::read_to_string(dir.join("summary.json")).expect("summary.json");
    let json: serde_json::Value = serde_json::from_str(&text).expect("summary.json parses");
    KEYS.iter().fold(String::new(), |mut s, k| {
        let _ = writeln!(s, "{k}={}", json.get(*k).unwrap_or(&serde_json::Value::Null));
        s
    })
}

/// The bits of every float of a checkpoint's policy and value, then of Adam's step count and
/// moments where it has them, in the modules' own order.
fn parameter_bits(path: &Path) -> Vec<u8> {
    struct Bits(Vec<u8>);
    impl burn::module::ModuleVisitor for Bits {
        fn visit_float<const D: usize>(&mut self, p: &burn::module::Param<burn::prelude::Tensor<D>>) {
            let data = p.val().into_data();
            self.0
                .extend(data.shape().iter().flat_map(|d| (*d as u64).to_le_bytes()));
            self.0
                .extend(data.iter::<f32>().flat_map(|x| x.to_bits().to_le_bytes()));
        }
    }
    use burn::module::Module;
    let loaded = checkpoint::load(path, &pgrad::backend::Backend::Ndarray.device()).expect("checkpoint loads");
    let mut bits = Bits(Vec::new());
    loaded.policy.visit(&mut bits);
    loaded.value.visit(&mut bits);
    if let Some(OptimizerState::Adam { steps, m, v }) = &loaded.optimizers {
        bits.0.extend(steps.to_le_bytes());
        for (policy, value) in [m, v] {
            policy.visit(&mut bits);
            value.visit(&mut bits);
        }
    }
    bits.0
}

/// The kernels this CPU's matmuls dispatch to: the x86 features matrixmultiply (ndarray) and
/// gemm (flex) choose by, or the architecture elsewhere, and matrixmultiply's test switch.
fn kernel() -> String {
    let mut key = std::env::consts::ARCH.to_string();
    #[cfg(target_arch = "x86_64")]
    {
        let features = [
            ("avx512f", std::is_x86_feature_detected!("avx512f")),
            ("avx2", std::is_x86_feature_detected!("avx2")),
            ("fma", std::is_x86_feature_detected!("fma")),
            ("avx", std::is_x86_feature_detected!("avx")),
        ];
        for (name, present) in features {
            if present {
                key.push('-');
                key.push_str(name);
            }
        }
    }
    if let Some(forced) = std::env::var_os("MMTEST_FEATURE") {
        key.push_str("-mmtest-");
        key.push_str(&forced.to_string_lossy());
    }
    key
}

fn digest_file(group: &str) -> PathBuf {
    repo("tests/golden").join(kernel()).join(format!("{group}.txt"))
}

/// Compare `runs` with the committed digests of `group` (or, with `PGRAD_BLESS=1`, write them),
/// naming every run that differs, is new, or is gone.
fn check(group: &str, runs: &[(String, String)]) {
    let file = digest_file(group);
    if std::env::var_os("PGRAD_BLESS").is_some_and(|v| v == "1") {
        let mut text = format!(
            "# Golden digests of the {group} runs on CPU kernel {} (tests/cli/golden.rs).\n\
             # Rewritten by PGRAD_BLESS=1 cargo test --release golden: only in a commit that says which records change and why.\n",
            kernel()
        );
        for (name, d) in runs {
            let _ = writeln!(text, "{name} {d}");
        }
        std::fs::create_dir_all(file.parent().expect("a folder")).expect("tests/golden");
        std::fs::write(&file, text).expect("digests written");
        return;
    }
    let Ok(text) = std::fs::read_to_string(&file) else {
        // Straight to the test output (the harness captures only print! and eprint!).
        let _ = writeln!(
            std::io::stderr(),
            "\ngolden {group}: NOTHING CHECKED: no digests for this CPU's matmul kernel {} ({} is missing). \
             On a checkout whose records are known good, PGRAD_BLESS=1 cargo test --release golden writes them.",
            kernel(),
            file.display()
        );
        return;
    };
    let committed: Vec<(&str, &str)> = text
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .filter_map(|l| l.split_once(' '))
        .collect();
    let mut problems = Vec::new();
    for (name, d) in runs {
        match committed.iter().find(|(n, _)| n == name) {
            None => problems.push(format!("{name}: new run with no committed digest")),
            Some((_, want)) if want != d => {
                let parts = want
                    .split(' ')
                    .zip(d.split(' '))
                    .filter(|(a, b)| a != b)
                    .map(|(a, _)| a.split('=').next().unwrap_or(a))
                    .collect::<Vec<_>>()
                    .join(", ");
                problems.push(format!("{name}: {parts} differ (committed {want}, now {d})"));
            }
            Some(_) => {}
        }
    }
    for (name, _) in &committed {
        if !runs.iter().any(|(n, _)| n == name) {
            problems.push(format!("{name}: committed but no longer run"));
        }
    }
    assert!(
        problems.is_empty(),
        "golden records of {group} moved ({}):\n  {}",
        file.display(),
        problems.join("\n  ")
    );
}
