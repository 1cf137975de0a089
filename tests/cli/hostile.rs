//! Hostile input: every case is one line on stderr, exit code 2, no backtrace, nothing written.
//! Adding a case is one line in the table.

use crate::common::*;

#[test]
fn every_bad_input_is_one_clear_line_and_writes_nothing() {
    let tmp = pgrad::run::fsio::ScratchDir::new().expect("tempdir");
    let t = |name: &str| tmp.path().join(name).to_str().expect("utf-8").to_string();
    let write = |name: &str, bytes: &[u8]| {
        std::fs::write(tmp.path().join(name), bytes).expect("write");
        t(name)
    };
    let never = t("never");
    let a_file = write("a_file", b"x");
    let empty = write("empty.pgrad", b"");
    let model = std::fs::read(repo("models/cartpole-reinforce-linear.pgrad")).expect("model");
    let truncated = write("truncated.pgrad", &model[..model.len() - 1]);
    let not_json = write("config.json", b"{not json");
    let bad_toml = write("bad.toml", b"alpha_theta = [0.1");
    let header = "episode,t,x,x_dot,theta,theta_dot,action,reward,terminated\n";
    let bad_action = write("a7.csv", format!("{header}0,0,0,0,0,0,7,1,0\n").as_bytes());
    let wrong_header = write("wh.csv", b"a,b,c\n1,2,3\n");
    let no_runs = t("no_runs");
    std::fs::create_dir(&no_runs).expect("dir");
    let run_without_checkpoint = t("bare_run");
    std::fs::create_dir(&run_without_checkpoint).expect("dir");
    let (png, mp4, gif) = (t("p.png"), t("r.mp4"), t("r.gif"));
    let ckpt = repo("models/cartpole-reinforce-linear.pgrad")
        .to_str()
        .expect("utf-8")
        .to_string();
    // A finished run (outside the watched folder) for `table --reference` and `--baseline`.
    let runs = pgrad::run::fsio::ScratchDir::new().expect("tempdir");
    let finished = runs.path().join("run").to_str().expect("utf-8").to_string();
    let trained = run(&["train", "--quiet", "--out", &finished, "--episodes", "2"]);
    assert!(trained.status.success(), "{}", stderr(&trained));
    let no_match = write(
        "no_match.csv",
        b"fourier_order,alpha_theta,alpha_w,mean_return\n15,0.5,0.001,20\n",
    );
    let no_rows = write("no_rows.csv", b"alpha_theta,alpha_w,mean_return\n");
    let wrong_columns = write("wrong.csv", b"a,b\n1,2\n");
    let table_out = t("table_out");

    let o = never.as_str();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["frobnicate"], "unrecognized subcommand"),
        (vec!["train", "--bogus"], "unexpected argument"),
        (vec!["train", "--out", o, "--env", "mountaincar"], "mountaincar"),
        (vec!["train", "--out", o, "--algo", "trpo"], "trpo"),
        (vec!["train", "--out", o, "--param", "tabular"], "tabular"),
        (vec!["train", "--out", o, "--episodes", "0"], "--episodes"),
        (vec!["train", "--out", o, "--algo", "a2c", "--envs", "0"], "--envs"),
        (
            vec!["train", "--out", o, "--algo", "a2c", "--n-steps", "0"],
            "--n-steps",
        ),
        (
            vec!["train", "--out", o, "--algo", "a2c", "--timesteps", "0"],
            "--timesteps",
        ),
        (
            vec!["train", "--out", o, "--algo", "a2c", "--timesteps", "1.5"],
            "--timesteps",
        ),
        (
            vec!["train", "--out", o, "--algo", "a2c", "--episodes", "10"],
            "--episodes",
        ),
        (
            vec!["train", "--out", o, "--algo", "a2c", "--alpha-theta", "0.01"],
            "--learning-rate",
        ),
        (
            vec!["train", "--out", o, "--algo", "a2c", "--alpha-w", "0.01"],
            "--alpha-w",
        ),
        (
            vec!["train", "--out", o, "--algo", "a2c", "--learning-rate", "lin_x"],
            "--learning-rate",
        ),
        (
            vec!["train", "--out", o, "--algo", "a2c", "--gae-lambda", "1.5"],
            "--gae-lambda",
        ),
        (
            vec!["train", "--out", o, "--algo", "a2c", "--max-grad-norm", "0"],
            "--max-grad-norm",
        ),
        (
            vec!["train", "--out", o, "--algo", "a2c", "--ent-coef", "-1"],
            "--ent-coef",
        ),
        (
            vec!["train", "--out", o, "--algo", "a2c", "--lambda-w", "0.5"],
            "--lambda-w",
        ),
        (
            vec!["train", "--out", o, "--algo", "a2c", "--baseline", "none"],
            "--baseline",
        ),
        (
            vec!["train", "--out", o, "--algo", "ppo", "--batch-size", "0"],
            "--batch-size",
        ),
        (
            vec!["train", "--out", o, "--algo", "ppo", "--n-epochs", "0"],
            "--n-epochs",
        ),
        (
            vec!["train", "--out", o, "--algo", "ppo", "--clip-range", "-0.2"],
            "--clip-range",
        ),
        (
            vec!["train", "--out", o, "--algo", "ppo", "--clip-range", "lin_x"],
            "--clip-range",
        ),
        (
            vec!["train", "--out", o, "--algo", "ppo", "--clip-range-vf", "nan"],
            "--clip-range-vf",
        ),
        (
            vec!["train", "--out", o, "--algo", "ppo", "--target-kl", "0"],
            "--target-kl",
        ),
        (
            vec!["train", "--out", o, "--algo", "ppo", "--normalize-advantage", "maybe"],
            "--normalize-advantage",
        ),
        (
            vec!["train", "--out", o, "--algo", "ppo", "--episodes", "10"],
            "--episodes",
        ),
        (
            vec!["train", "--out", o, "--algo", "a2c", "--target-kl", "0.01"],
            "--target-kl",
        ),
        (
            vec!["train", "--out", o, "--algo", "a2c", "--n-epochs", "4"],
            "--n-epochs",
        ),
        (vec!["train", "--out", o, "--batch-size", "64"], "--batch-size"),
        (
            vec!["train", "--out", o, "--timesteps", "1000", "--episodes", "5"],
            "--timesteps",
        ),
        (
            vec![
                "train",
                "--out",
                o,
                "--timesteps",
                "1000",
                "--profile",
                "study",
                "--algo",
                "actor-critic",
            ],
            "cosine-lr",
        ),
        (vec!["train", "--out", o, "--n-steps", "5"], "--n-steps"),
        (
            vec!["train", "--out", o, "--algo", "actor-critic", "--envs", "4"],
            "--envs",
        ),
        (vec!["train", "--out", o, "--episodes", "-5"], "--episodes"),
        (vec!["train", "--out", o, "--alpha-theta", "nan"], "--alpha-theta"),
        (vec!["train", "--out", o, "--alpha-theta", "inf"], "--alpha-theta"),
        (vec!["train", "--out", o, "--alpha-theta", "-0.1"], "--alpha-theta"),
        (vec!["train", "--out", o, "--alpha-theta", "0"], "--alpha-theta"),
        (vec!["train", "--out", o, "--alpha-theta", "2^x"], "--alpha-theta"),
        (vec!["train", "--out", o, "--alpha-w", "NaN"], "--alpha-w"),
        (vec!["train", "--out", o, "--alpha-w", "0"], "--alpha-w"),
        (vec!["train", "--out", o, "--gamma", "1.5"], "--gamma"),
        (vec!["train", "--out", o, "--gamma", "-0.1"], "--gamma"),
        (vec!["train", "--out", o, "--fourier-order", "0"], "--fourier-order"),
        (
            vec!["train", "--out", o, "--param", "mlp", "--hidden", "0x4"],
            "--hidden",
        ),
        (
            vec!["train", "--out", o, "--param", "mlp", "--hidden", "4x"],
            "joined by x",
        ),
        (
            vec!["train", "--out", o, "--param", "mlp", "--hidden", "64x9999"],
            "between 1 and 4096",
        ),
        (
            vec!["train", "--out", o, "--activation", "tanh"],
            "--activation must be left at its default without a network",
        ),
        (
            vec!["train", "--out", o, "--init", "orthogonal"],
            "--init must be left at its default without a network",
        ),
        (vec!["train", "--out", o, "--activation", "sigmoid"], "sigmoid"),
        (
            vec![
                "train",
                "--out",
                o,
                "--param",
                "mlp",
                "--init",
                "orthogonal",
                "--study",
                "torch-init",
            ],
            "without torch-init when --init is given",
        ),
        (
            vec!["train", "--out", o, "--fourier-order", "100000"],
            "between 1 and 128",
        ),
        (
            vec![
                "train",
                "--out",
                o,
                "--fourier-basis",
                "coupled",
                "--fourier-order",
                "30",
            ],
            "coupled features",
        ),
        (vec!["train", "--out", o, "--param", "mlp", "--hidden", "0"], "--hidden"),
        (vec!["train", "--out", o, "--study", "bogus"], "--study"),
        (
            vec![
                "train",
                "--out",
                o,
                "--study",
                "shifted-return",
                "--truncation",
                "bootstrap",
            ],
            "shifted-return",
        ),
        // Out of range is an error even where the setting does not apply.
        (vec!["train", "--out", o, "--hidden", "0"], "--hidden"),
        (
            vec!["train", "--out", o, "--param", "mlp", "--fourier-order", "0"],
            "--fourier-order",
        ),
        (
            vec!["train", "--out", o, "--confidence-threshold", "0"],
            "--confidence-threshold",
        ),
        (
            vec!["train", "--out", o, "--confidence-threshold", "1.5"],
            "--confidence-threshold",
        ),
        (vec!["train", "--out", o, "--seed", "abc"], "--seed"),
        (vec!["train", "--out", o, "--seed", "1.5"], "--seed"),
        // Without a baseline there is no value: no critic, no --value, no bootstrap from v̂.
        (
            vec!["train", "--out", o, "--baseline", "none", "--algo", "actor-critic"],
            "--baseline",
        ),
        (
            vec!["train", "--out", o, "--baseline", "none", "--value", "mlp"],
            "--value",
        ),
        (
            vec!["train", "--out", o, "--baseline", "none", "--truncation", "bootstrap"],
            "--truncation",
        ),
        (vec!["train", "--out", o, "--baseline", "zero"], "--baseline"),
        (
            vec!["sweep", "--out", o, "--baseline", "none", "--alpha-w", "0.1,0.2"],
            "--alpha-w",
        ),
        (vec!["train", "--out", o, "--pi-floor", "0.5"], "--pi-floor"),
        (vec!["train", "--out", o, "--pi-floor", "0"], "--pi-floor"),
        (vec!["train", "--out", o, "--initial-theta", "1,2,3"], "--initial-theta"),
        (
            vec!["train", "--out", o, "--param", "mlp", "--initial-theta", "1,2"],
            "--initial-theta",
        ),
        (vec!["train", "--out", o, "--initial-theta", "1,x"], "--initial-theta"),
        // On Fourier features θ has the basis's length (M = 2 over MountainCar: 3 × 5).
        (
            vec![
                "train",
                "--out",
                o,
                "--env",
                "mountain-car",
                "--policy-features",
                "fourier",
                "--fourier-order",
                "2",
                "--initial-theta",
                "1,2,3,4,5,6",
            ],
            "--initial-theta",
        ),
        (vec!["plot", o, "--out", o, "--hline", "low"], "--hline"),
        (
            vec!["train", "--out", o, "--checkpoint-every", "0"],
            "--checkpoint-every",
        ),
        (
            vec!["sweep", "--out", o, "--checkpoint-minutes", "-1"],
            "--checkpoint-minutes",
        ),
        (
            vec!["train", "--out", o, "--checkpoint-minutes", "NaN"],
            "--checkpoint-minutes",
        ),
        // A distribution of the other kind of action, and discrete-only flags on a Gaussian.
        (
            vec!["train", "--out", o, "--distribution", "gaussian"],
            "--distribution",
        ),
        (vec!["train", "--out", o, "--log-std", "parameter"], "--log-std"),
        (
            vec![
                "train",
                "--out",
                o,
                "--env",
                "pendulum",
                "--param",
                "linear",
                "--log-std",
                "parameter",
            ],
            "--log-std",
        ),
        (
            vec!["sweep", "--out", o, "--env", "pendulum", "--distribution", "softmax"],
            "--distribution",
        ),
        (
            vec![
                "train",
                "--out",
                o,
                "--env",
                "pendulum",
                "--confidence-threshold",
                "0.9",
            ],
            "--confidence-threshold",
        ),
        (
            vec![
                "train",
                "--out",
                o,
                "--env",
                "mountain-car-continuous",
                "--pi-floor",
                "0.05",
            ],
            "--pi-floor",
        ),
        (
            vec!["train", "--out", o, "--env", "pendulum", "--study", "logit-ascent"],
            "--study",
        ),
        (
            vec!["train", "--out", o, "--env", "pendulum", "--initial-theta", "1,2,3"],
            "--initial-theta",
        ),
        (
            vec!["train", "--out", o, "--algo", "actor-critic", "--lambda-theta", "1.5"],
            "--lambda-theta",
        ),
        (
            vec!["train", "--out", o, "--algo", "actor-critic", "--lambda-w", "-0.1"],
            "--lambda-w",
        ),
        (vec!["train", "--out", o, "--lambda-w", "2"], "--lambda-w"),
        (vec!["train", "--out", o, "--lambda-theta", "half"], "--lambda-theta"),
        (vec!["train", "--out", o, "--max-steps", "0"], "--max-steps"),
        (vec!["train", "--out", o, "--init-filter", "0"], "--init-filter"),
        (
            vec!["train", "--out", o, "--param", "mlp", "--value-input", "state"],
            "--value-input must be left at its default without a Fourier basis",
        ),
        (
            vec![
                "train",
                "--out",
                o,
                "--study",
                "study-fourier",
                "--fourier-basis",
                "coupled",
            ],
            "without study-fourier unless the basis is the uncoupled one",
        ),
        (
            vec!["train", "--out", o, "--param", "mlp", "--fourier-basis", "coupled"],
            "--fourier-basis must be left at its default without a Fourier basis",
        ),
        (
            vec![
                "train",
                "--out",
                o,
                "--value",
                "mlp",
                "--policy-features",
                "obs",
                "--fourier-basis",
                "coupled",
            ],
            "--fourier-basis",
        ),
        (vec!["train", "--out", &a_file], "not a folder"),
        (vec!["train", "--resume", o], "no run to resume"),
        (vec!["sweep", "--out", o, "--shard", "3/2"], "shard"),
        (vec!["sweep", "--out", o, "--shard", "half"], "shard"),
        (
            vec!["sweep", "--out", o, "--seeds", "0..9000", "--alpha-theta", "0.1,0.2"],
            "limit of 10000",
        ),
        (vec!["sweep", "--out", o, "--seeds", "5..5"], "empty"),
        (vec!["sweep", "--out", o, "--seeds", "0,1,0"], "twice"),
        (vec!["sweep", "--out", o, "--alpha-w", "0.01,2^-2,0.25"], "twice"),
        (vec!["sweep", "--out", o, "--grid", o], "cannot read grid file"),
        (vec!["sweep", "--out", o, "--grid", &bad_toml], "grid file"),
        (vec!["sweep", "--out", o, "--jobs", "0"], "--jobs"),
        (vec!["evaluate", o], "no checkpoint"),
        (vec!["evaluate", &empty], "not a pgrad checkpoint"),
        (vec!["evaluate", &truncated], "truncated or corrupt"),
        (vec!["evaluate", &not_json], "not a pgrad checkpoint"),
        (vec!["evaluate", &run_without_checkpoint], "no checkpoint"),
        (vec!["evaluate", &ckpt, "--episodes", "0"], "--episodes"),
        (vec!["verify-env", "--env", "cartpole", o], "cannot read"),
        (vec!["verify-env", "--env", "cartpole", &wrong_header], "missing column"),
        (vec!["verify-env", "--env", "cartpole", &bad_action], "action 7"),
        (
            vec!["verify-env", "--env", "cartpole", &bad_action, "--tolerance", "-1"],
            "--tolerance",
        ),
        (vec!["table", &no_runs], "no finished runs"),
        (
            vec!["table", &finished, "--reference", o, "--out", &table_out],
            "cannot read",
        ),
        (
            vec!["table", &finished, "--reference", &no_match, "--out", &table_out],
            "no run matches",
        ),
        (
            vec!["table", &finished, "--reference", &no_rows, "--out", &table_out],
            "has no rows",
        ),
        (
            vec!["table", &finished, "--reference", &wrong_columns, "--out", &table_out],
            "not a reference table",
        ),
        (
            vec!["table", &finished, "--baseline", &no_runs, "--out", &table_out],
            "no finished runs",
        ),
        (
            vec![
                "sweep",
                "--out",
                o,
                "--alpha-theta",
                "0.1,0.2",
                "--alpha-w",
                "0.01",
                "--paired",
            ],
            "--paired needs",
        ),
        (vec!["table", o], "not a folder"),
        (vec!["plot", &no_runs, "--out", &png], "no runs"),
        (vec!["plot", &no_runs, "--out", &png, "--smooth", "0"], "--smooth"),
        (vec!["render", &ckpt, "--out", &mp4], ".gif or .svg"),
        (vec!["render", &ckpt, "--out", &gif, "--fps", "0"], "--fps"),
        (vec!["render", &ckpt, "--out", &gif, "--max-steps", "0"], "--max-steps"),
        (vec!["evaluate", &ckpt, "--max-steps", "0"], "--max-steps"),
        (
            vec!["sweep", "--out", o, "--shard", "auto", "--shards", "0"],
            "--shards",
        ),
        (
            vec!["sweep", "--out", o, "--shards", "2"],
            "--shards goes with --shard auto",
        ),
        (vec!["train", "--out", o, "--pause-after", "0"], "--pause-after"),
        (vec!["bench", "--seeds", "1"], "--seeds"),
        (vec!["bench", "--repeats", "0"], "--repeats"),
    ];
    assert!(cases.len() >= 40);
    let before: Vec<String> = entries(tmp.path());
    for (args, mentions) in &cases {
        let out = run(args);
        assert_input_error(&out, mentions);
        assert_eq!(entries(tmp.path()), before, "{args:?} wrote into the folder");
    }
}

fn entries(dir: &std::path::Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .expect("dir")
        .map(|e| e.expect("e").file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}
