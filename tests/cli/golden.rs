//! Golden records: digests of short runs, committed under `tests/golden/`, that every change to
//! the arithmetic of a learner, an optimiser, a parameterisation or an environment must move.
//!
//! Each run is made by the binary from its flags (so config resolution and the profiles are in
//! the net too), then reduced to FNV-1a 64 digests: `episodes.csv` without its wall-clock column,
//! the numbers of `summary.json` (no timings, no version), the bits of the final checkpoint's
//! parameters and optimiser moments, and `updates.csv` where the run has one. Beside the digests
//! (`<group>.txt`, the gate) the rows themselves are committed (`<group>.rows`), so that a run
//! that moved is reported with the first episode or update that differs and both its values.
//!
//! The bits depend on the matmul kernels the binary dispatches to on the CPU (`pgrad kernel`,
//! `pgrad::backend::cpu_kernel`): an AVX-512 CPU runs the same kernels as one with AVX2 and FMA,
//! so the two share `tests/golden/x86_64-avx2-fma-avx/`. On a kernel with no digests each test
//! says in the test output that it checked nothing, and fails under `CI=true`.
//!
//! `PGRAD_BLESS=1 cargo test --release golden` rewrites the digests of this machine's kernel, and
//! with `PGRAD_GOLDEN_CPU=MODEL` those of the CPU model that `qemu-x86_64 -cpu MODEL` emulates.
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
    // The early stop fires on many rollouts here, at approx_kl just past 1.5 × target_kl on
    // some of them, so the factor itself is in the net (1.4 moves this record; the case above
    // never reaches its threshold).
    (
        "ppo-pendulum-target-kl-early-stop",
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
            "16",
            "--n-epochs",
            "10",
            "--target-kl",
            "0.001",
            "--timesteps",
            "2048",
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
    let mut records = Vec::new();
    for (name, flags) in BATCHES {
        let out = tmp.path().join(name);
        let mut args = vec!["sweep", "--quiet", "--out", out.to_str().expect("utf-8")];
        args.extend_from_slice(flags);
        let o = golden_run(&args);
        assert!(o.status.success(), "sweep {name}: {}", stderr(&o));
        let runs = run_dirs(&out);
        assert!(runs.len() >= 4, "sweep {name} made {} runs", runs.len());
        for dir in runs {
            let run = dir.file_name().expect("a run folder").to_string_lossy().into_owned();
            records.push(Record::of(format!("{name}/{run}"), &dir));
        }
    }
    check("vectorised-batches", &records);
}

/// Each case trained alone into a scratch folder, with its record.
fn train_all(cases: &[Case]) -> Vec<Record> {
    let tmp = ScratchDir::new().expect("tempdir");
    cases
        .iter()
        .map(|(name, flags)| {
            let dir = tmp.path().join(name);
            let mut args = vec!["train", "--quiet", "--out", dir.to_str().expect("utf-8")];
            args.extend_from_slice(flags);
            let o = golden_run(&args);
            assert!(o.status.success(), "golden run {name} failed: {}", stderr(&o));
            Record::of(name.to_string(), &dir)
        })
        .collect()
}

/// The binary with `args`; with `PGRAD_GOLDEN_CPU=MODEL`, under `qemu-x86_64 -cpu MODEL`, so that
/// this machine runs (and blesses) the kernel of a CPU it is not, e.g. `Haswell` (AVX2 and FMA
/// without AVX-512), `SandyBridge` (AVX alone) or `Nehalem` (neither).
fn golden_command() -> std::process::Command {
    match std::env::var("PGRAD_GOLDEN_CPU") {
        Ok(model) if !model.is_empty() => {
            let mut qemu = std::process::Command::new("qemu-x86_64");
            qemu.args(["-cpu", &model, env!("CARGO_BIN_EXE_pgrad")]);
            qemu
        }
        _ => pgrad(),
    }
}

fn golden_run(args: &[&str]) -> std::process::Output {
    golden_command()
        .args(args)
        .output()
        .expect("pgrad runs (PGRAD_GOLDEN_CPU needs qemu-x86_64, Debian's qemu-user)")
}

/// One golden run: its digests (the gate) and its rows (`episodes.csv`, and `updates.csv` where
/// it has one, without the wall clock), which say where a run that moved first drifted.
struct Record {
    name: String,
    digest: String,
    rows: Rows,
}

#[derive(Default, PartialEq)]
struct Rows {
    episodes: String,
    updates: String,
}

impl Record {
    fn of(name: String, dir: &Path) -> Record {
        let updates = dir.join("updates.csv");
        let rows = Rows {
            episodes: episodes_without_wall_clock(dir),
            updates: if updates.exists() {
                csv_without_wall_clock(&updates)
            } else {
                String::new()
            },
        };
        Record {
            digest: digest(dir, &rows),
            name,
            rows,
        }
    }
}

/// `episodes=… summary=… params=…` of one run folder, and ` updates=…` where it has an
/// `updates.csv` (a rollout algorithm's).
fn digest(dir: &Path, rows: &Rows) -> String {
    let mut digest = format!(
        "episodes={:016x} summary={:016x} params={:016x}",
        checkpoint::fnv1a(rows.episodes.as_bytes()),
        checkpoint::fnv1a(summary_numbers(dir).as_bytes()),
        checkpoint::fnv1a(&parameter_bits(&dir.join("checkpoint.pgrad"))),
    );
    if !rows.updates.is_empty() {
        let _ = write!(digest, " updates={:016x}", checkpoint::fnv1a(rows.updates.as_bytes()));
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

/// The kernel the golden runs go through, as the binary names it (`pgrad kernel`, under qemu
/// with `PGRAD_GOLDEN_CPU`): see `pgrad::backend::cpu_kernel`.
fn kernel() -> &'static str {
    static KERNEL: std::sync::OnceLock<String> = std::sync::OnceLock::new();
    KERNEL.get_or_init(|| {
        let o = golden_command().arg("kernel").output().expect("pgrad kernel runs");
        assert!(o.status.success(), "pgrad kernel: {}", stderr(&o));
        stdout(&o).trim().to_string()
    })
}

fn digest_file(group: &str) -> PathBuf {
    repo("tests/golden").join(kernel()).join(format!("{group}.txt"))
}

/// The committed rows of a group, beside its digests: `== RUN FILE` and then the file's rows.
fn rows_file(group: &str) -> PathBuf {
    repo("tests/golden").join(kernel()).join(format!("{group}.rows"))
}

fn write_rows(records: &[Record]) -> String {
    let mut text = String::new();
    for r in records {
        for (file, rows) in [("episodes.csv", &r.rows.episodes), ("updates.csv", &r.rows.updates)] {
            if !rows.is_empty() {
                let _ = writeln!(text, "== {} {file}\n{rows}", r.name);
            }
        }
    }
    text
}

fn read_rows(text: &str) -> Vec<(String, Rows)> {
    let mut runs: Vec<(String, Rows)> = Vec::new();
    let mut current: Option<&mut String> = None;
    for line in text.lines() {
        if let Some(head) = line.strip_prefix("== ") {
            let (name, file) = head.rsplit_once(' ').expect("== RUN FILE");
            if runs.last().is_none_or(|(n, _)| n != name) {
                runs.push((name.to_string(), Rows::default()));
            }
            let rows = &mut runs.last_mut().expect("a run").1;
            current = Some(if file == "updates.csv" {
                &mut rows.updates
            } else {
                &mut rows.episodes
            });
        } else if let Some(text) = current.as_deref_mut() {
            if !text.is_empty() {
                text.push('\n');
            }
            text.push_str(line);
        }
    }
    runs
}

/// Where `now` first leaves `committed`: the file, the row's first field (its episode or update
/// number) and every column whose value differs, with both values.
fn drift(committed: &Rows, now: &Rows) -> String {
    for (file, want, got) in [
        ("episodes.csv", &committed.episodes, &now.episodes),
        ("updates.csv", &committed.updates, &now.updates),
    ] {
        let (mut want_lines, mut got_lines) = (want.lines(), got.lines());
        let header: Vec<&str> = want.lines().next().unwrap_or("").split(',').collect();
        loop {
            match (want_lines.next(), got_lines.next()) {
                (None, None) => break,
                (Some(w), Some(g)) if w == g => continue,
                (Some(w), Some(g)) => {
                    let kind = if file == "updates.csv" { "update" } else { "episode" };
                    let number = w.split(',').next().unwrap_or("?");
                    let columns = header
                        .iter()
                        .zip(w.split(',').zip(g.split(',')))
                        .filter(|(_, (a, b))| a != b)
                        .map(|(c, (a, b))| format!("{c} {a} → {b}"))
                        .collect::<Vec<_>>()
                        .join(", ");
                    return format!("first drift at {kind} {number} of {file}: {columns}");
                }
                (Some(w), None) => return format!("{file} now ends before its committed row `{w}`"),
                (None, Some(g)) => return format!("{file} now goes on past its committed rows with `{g}`"),
            }
        }
    }
    "every row of episodes.csv and updates.csv is as committed: only the summary or the final checkpoint's bits differ"
        .to_string()
}

/// Compare `runs` with the committed digests of `group` (or, with `PGRAD_BLESS=1`, write them and
/// their rows), naming every run that differs, is new, or is gone, and where each drifted first.
fn check(group: &str, runs: &[Record]) {
    let file = digest_file(group);
    if std::env::var_os("PGRAD_BLESS").is_some_and(|v| v == "1") {
        let mut text = format!(
            "# Golden digests of the {group} runs on CPU kernel {} (tests/cli/golden.rs).\n\
             # Rewritten by PGRAD_BLESS=1 cargo test --release golden: only in a commit that says which records change and why.\n",
            kernel()
        );
        for r in runs {
            let _ = writeln!(text, "{} {}", r.name, r.digest);
        }
        std::fs::create_dir_all(file.parent().expect("a folder")).expect("tests/golden");
        std::fs::write(&file, text).expect("digests written");
        std::fs::write(rows_file(group), write_rows(runs)).expect("rows written");
        return;
    }
    let Ok(text) = std::fs::read_to_string(&file) else {
        let message = format!(
            "golden {group}: NOTHING CHECKED: no digests for this CPU's matmul kernel {} ({} is missing). \
             On a checkout whose records are known good, PGRAD_BLESS=1 cargo test --release golden writes them \
             (PGRAD_GOLDEN_CPU=MODEL makes another CPU's under qemu-x86_64).",
            kernel(),
            file.display()
        );
        // CI must check records: a kernel with none there is a hole in the net, not a pass.
        assert!(std::env::var_os("CI").is_none_or(|v| v != "true"), "{message}");
        // Straight to the test output (the harness captures only print! and eprint!).
        let _ = writeln!(std::io::stderr(), "\n{message}");
        return;
    };
    let committed: Vec<(&str, &str)> = text
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .filter_map(|l| l.split_once(' '))
        .collect();
    let committed_rows = std::fs::read_to_string(rows_file(group))
        .map(|t| read_rows(&t))
        .unwrap_or_default();
    let mut problems = Vec::new();
    for r in runs {
        match committed.iter().find(|(n, _)| *n == r.name) {
            None => problems.push(format!("{}: new run with no committed digest", r.name)),
            Some((_, want)) if *want != r.digest => {
                let parts = want
                    .split(' ')
                    .zip(r.digest.split(' '))
                    .filter(|(a, b)| a != b)
                    .map(|(a, _)| a.split('=').next().unwrap_or(a))
                    .collect::<Vec<_>>()
                    .join(", ");
                let whereabouts = match committed_rows.iter().find(|(n, _)| *n == r.name) {
                    Some((_, rows)) => drift(rows, &r.rows),
                    None => "no committed rows to say where it drifted".to_string(),
                };
                problems.push(format!(
                    "{}: {parts} differ (committed {want}, now {}); {whereabouts}",
                    r.name, r.digest
                ));
            }
            Some(_) => {}
        }
    }
    for (name, _) in &committed {
        if !runs.iter().any(|r| r.name == *name) {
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
