use crate::common::*;
use pgrad::run::record::{read_episodes, Summary};

#[test]
fn same_config_and_seed_give_identical_records_and_checkpoint_bytes() {
    let tmp = pgrad::run::fsio::ScratchDir::new().expect("tempdir");
    let cases: [&[&str]; 4] = [
        &["--episodes", "40"],
        &[
            "--episodes",
            "15",
            "--param",
            "mlp",
            "--update",
            "episode",
            "--optimizer",
            "adam",
            "--alpha-theta",
            "1e-3",
        ],
        &[
            "--episodes",
            "10",
            "--algo",
            "actor-critic",
            "--param",
            "mlp",
            "--alpha-theta",
            "2^-12",
            "--alpha-w",
            "2^-12",
        ],
        &[
            "--episodes",
            "3",
            "--env",
            "acrobot",
            "--algo",
            "actor-critic",
            "--alpha-theta",
            "3e-3",
            "--alpha-w",
            "3e-3",
            "--fourier-order",
            "4",
        ],
    ];
    for (i, extra) in cases.iter().enumerate() {
        let a = tmp.path().join(format!("a{i}"));
        let b = tmp.path().join(format!("b{i}"));
        for d in [&a, &b] {
            let o = train_into(d, extra);
            assert!(o.status.success(), "{extra:?}: {}", stderr(&o));
        }
        assert_eq!(
            episodes_without_wall_clock(&a),
            episodes_without_wall_clock(&b),
            "{extra:?}"
        );
        assert_eq!(
            std::fs::read(a.join("config.json")).expect("config"),
            std::fs::read(b.join("config.json")).expect("config")
        );
        // The checkpoints too, byte for byte (Burn's parameter ids are random unless pgrad
        // numbers them); the Adam case's include the optimiser's moments.
        for file in ["checkpoint.pgrad", "best.pgrad"] {
            let (fa, fb) = (std::fs::read(a.join(file)), std::fs::read(b.join(file)));
            assert_eq!(fa.is_ok(), fb.is_ok(), "{extra:?}: {file}");
            if let (Ok(fa), Ok(fb)) = (fa, fb) {
                assert!(fa == fb, "{extra:?}: {file} differs between two identical runs");
            }
        }
        assert!(a.join("checkpoint.pgrad").exists());
        // and another seed gives another run
        let c = tmp.path().join(format!("c{i}"));
        let mut other = extra.to_vec();
        other.extend_from_slice(&["--seed", "1"]);
        assert!(train_into(&c, &other).status.success());
        assert_ne!(
            episodes_without_wall_clock(&a),
            episodes_without_wall_clock(&c),
            "{extra:?}"
        );
    }
}

#[test]
fn a_run_folder_holds_config_records_summary_and_checkpoints() {
    let tmp = pgrad::run::fsio::ScratchDir::new().expect("tempdir");
    let dir = tmp.path().join("run");
    let o = train_into(&dir, &["--episodes", "120", "--seed", "3"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("120 episodes"), "{}", stdout(&o));
    let cfg: pgrad::config::RunConfig =
        serde_json::from_str(&std::fs::read_to_string(dir.join("config.json")).expect("config"))
            .expect("config parses");
    assert_eq!(
        (cfg.episodes, cfg.seed, cfg.max_steps, cfg.fourier_order(), cfg.hidden()),
        (Some(120), 3, 200, Some(15), None),
        "a linear run's config.json has no hidden size"
    );
    let rows = read_episodes(&dir.join("episodes.csv")).expect("episodes");
    assert_eq!(rows.len(), 120);
    let mut steps = 0;
    for (i, r) in rows.iter().enumerate() {
        steps += r.length as u64;
        assert_eq!(r.episode, i + 1);
        assert_eq!(r.cumulative_steps, steps);
        // CartPole: +1 per step; an episode ends by termination or at the 200-step cap (both
        // flags set, as in Gymnasium, when the pole falls on the last allowed step)
        assert_eq!(r.episode_return, r.length as f64);
        assert!(r.terminated + r.truncated >= 1);
        assert_eq!(r.truncated == 1, r.length == 200);
        assert!(r.non_greedy_fraction.is_some_and(|f| (0.0..=1.0).contains(&f)));
    }
    let s: Summary = serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).expect("summary"))
        .expect("summary parses");
    assert_eq!(s.episodes, 120);
    assert_eq!(s.total_steps, steps);
    let mean = rows.iter().map(|r| r.episode_return).sum::<f64>() / 120.0;
    assert!((s.mean_return - mean).abs() < 1e-9);
    let last100 = rows[20..].iter().map(|r| r.episode_return).sum::<f64>() / 100.0;
    assert!((s.last100_mean - last100).abs() < 1e-9);
    assert!(dir.join("checkpoint.pgrad").exists() && dir.join("best.pgrad").exists());
    // an existing run is not overwritten without --force
    let again = train_into(&dir, &["--episodes", "5"]);
    assert_input_error(&again, "already holds a run");
    assert!(train_into(&dir, &["--episodes", "5", "--force"]).status.success());
    assert_eq!(read_episodes(&dir.join("episodes.csv")).expect("episodes").len(), 5);
}

#[test]
fn default_training_learns_cartpole_in_300_episodes() {
    let tmp = pgrad::run::fsio::ScratchDir::new().expect("tempdir");
    let dir = tmp.path().join("run");
    let o = train_into(&dir, &["--episodes", "300"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let s: Summary =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).expect("summary")).expect("summary");
    assert!(s.last100_mean >= 150.0, "last-100 mean {} < 150", s.last100_mean);
    // and a random policy's return (~22) is far below: the learner learned
    let first10: f64 = read_episodes(&dir.join("episodes.csv")).expect("rows")[..10]
        .iter()
        .map(|r| r.episode_return)
        .sum::<f64>()
        / 10.0;
    assert!(first10 < 60.0, "first episodes already good? {first10}");
}

#[test]
fn bad_training_flags_are_one_line_errors() {
    let tmp = pgrad::run::fsio::ScratchDir::new().expect("tempdir");
    let out = tmp.path().join("never");
    let o = out.to_str().expect("utf-8");
    let cases: [(&[&str], &str); 8] = [
        (&["train", "--episodes", "0", "--out", o], "episodes"),
        (&["train", "--alpha-theta", "nan", "--out", o], "alpha-theta"),
        (&["train", "--alpha-w", "-1", "--out", o], "alpha-w"),
        (&["train", "--gamma", "1.5", "--out", o], "gamma"),
        (&["train", "--fourier-order", "0", "--out", o], "fourier-order"),
        (&["train", "--param", "mlp", "--hidden", "0", "--out", o], "hidden"),
        (&["train", "--env", "mountaincar", "--out", o], "mountaincar"),
        (
            &["train", "--confidence-threshold", "1.5", "--out", o],
            "confidence-threshold",
        ),
    ];
    for (args, mentions) in cases {
        assert_input_error(&run(args), mentions);
        assert!(!out.exists(), "{args:?} wrote {}", out.display());
    }
}

#[test]
fn init_filter_redraws_deterministically_and_reports_the_draws() {
    let tmp = pgrad::run::fsio::ScratchDir::new().expect("tempdir");
    let args = ["--env", "acrobot", "--param", "mlp", "--episodes", "2", "--seed", "0"];
    let draws = |dir: &std::path::Path| -> (Option<usize>, Option<u64>) {
        let s: Summary = serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).expect("summary"))
            .expect("summary");
        (s.init_draws, s.init_filter_steps)
    };
    let (a, b, plain) = (tmp.path().join("a"), tmp.path().join("b"), tmp.path().join("plain"));
    for d in [&a, &b] {
        let mut v = args.to_vec();
        v.extend(["--init-filter", "3"]);
        assert!(train_into(d, &v).status.success());
    }
    assert!(train_into(&plain, &args).status.success());
    // Seed 0's first MLP draw never reaches Acrobot's goal in 3 episodes: it is re-drawn.
    let (n, steps) = draws(&a);
    assert!(n.is_some_and(|n| n > 1), "{n:?}");
    // every failed draw ran 3 full 500-step episodes
    assert!(
        steps.is_some_and(|s| s > 3 * 500 * (n.unwrap_or(1) as u64 - 1)),
        "{steps:?}"
    );
    assert_eq!(draws(&a), draws(&b));
    assert_eq!(episodes_without_wall_clock(&a), episodes_without_wall_clock(&b));
    assert_ne!(episodes_without_wall_clock(&a), episodes_without_wall_clock(&plain));
    assert_eq!(draws(&plain), (None, None));
    let mut v = args.to_vec();
    v.extend(["--init-filter", "3", "--init-filter-tries", "1"]);
    // A run that failed (no draw passed): a failure of the work, exit 1, and no run folder left.
    assert_failure(&train_into(&tmp.path().join("c"), &v), "--init-filter-tries");
    assert!(
        !tmp.path().join("c").exists(),
        "a run that failed before its first episode leaves nothing"
    );
}

/// A study choice is recorded in config.json and changes the records; a book run's config.json
/// has no "study" entry, and a choice that does not apply to the algorithm is left out.
#[test]
fn study_choices_are_recorded_and_change_the_run() {
    let tmp = pgrad::run::fsio::ScratchDir::new().expect("tempdir");
    let (book, study, other) = (
        tmp.path().join("book"),
        tmp.path().join("study"),
        tmp.path().join("other"),
    );
    assert!(train_into(&book, &["--episodes", "20"]).status.success());
    assert!(train_into(&study, &["--episodes", "20", "--study", "shifted-return"])
        .status
        .success());
    assert!(train_into(&other, &["--episodes", "20", "--study", "flipped-critic"])
        .status
        .success());
    let config = |d: &std::path::Path| std::fs::read_to_string(d.join("config.json")).expect("config");
    assert!(!config(&book).contains("\"study\""), "{}", config(&book));
    assert!(
        config(&study).contains("\"shifted_return\": true"),
        "{}",
        config(&study)
    );
    // flipped-critic is actor-critic's: a REINFORCE run leaves it out and equals the book run.
    assert!(!config(&other).contains("\"study\""), "{}", config(&other));
    assert_eq!(episodes_without_wall_clock(&other), episodes_without_wall_clock(&book));
    assert_ne!(episodes_without_wall_clock(&study), episodes_without_wall_clock(&book));
    let (ac, cosine) = (tmp.path().join("ac"), tmp.path().join("cosine"));
    let ac_args = ["--episodes", "20", "--algo", "actor-critic", "--alpha-theta", "0.05"];
    assert!(train_into(&ac, &ac_args).status.success());
    assert!(train_into(&cosine, &[&ac_args[..], &["--study", "cosine-lr"]].concat())
        .status
        .success());
    assert!(config(&cosine).contains("\"cosine_lr\": true"), "{}", config(&cosine));
    assert_ne!(episodes_without_wall_clock(&cosine), episodes_without_wall_clock(&ac));
}

/// `--profile study` resolves to the study's choices for the learner, Adam for networks, hidden
/// 64 for actor-critic and M = 5 / 3; explicit flags and `--without` win; `--profile book` is
/// the default, record for record.
#[test]
fn the_study_profile_resolves_and_flags_win() {
    let tmp = pgrad::run::fsio::ScratchDir::new().expect("tempdir");
    let config = |d: &std::path::Path| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(d.join("config.json")).expect("config")).expect("json")
    };
    let ac = tmp.path().join("ac");
    let o = train_into(
        &ac,
        &[
            "--episodes",
            "2",
            "--algo",
            "actor-critic",
            "--param",
            "mlp",
            "--env",
            "acrobot",
            "--profile",
            "study",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let c = config(&ac);
    assert_eq!(
        (
            c["optimizer"].as_str(),
            c["policy"]["hidden"].as_u64(),
            c["value"]["hidden"].as_u64()
        ),
        (Some("adam"), Some(64), Some(64))
    );
    assert_eq!(c["study"]["cosine_lr"], true);
    assert_eq!(c["study"]["flipped_critic"], true);
    assert_eq!(c["study"]["shifted_return"], false, "REINFORCE's choice is left out");
    let linear = tmp.path().join("linear");
    let o = train_into(
        &linear,
        &[
            "--episodes",
            "2",
            "--profile",
            "study",
            "--without",
            "logit-ascent",
            "--optimizer",
            "adam",
            "--fourier-order",
            "7",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let c = config(&linear);
    assert_eq!(
        (c["optimizer"].as_str(), c["value"]["fourier"]["order"].as_u64()),
        (Some("adam"), Some(7))
    );
    assert_eq!(c["study"]["logit_ascent"], false);
    assert_eq!(c["study"]["study_fourier"], true);
    let (book, plain) = (tmp.path().join("book"), tmp.path().join("plain"));
    assert!(train_into(&book, &["--episodes", "20", "--profile", "book"])
        .status
        .success());
    assert!(train_into(&plain, &["--episodes", "20"]).status.success());
    assert_eq!(config(&book), config(&plain));
    assert_eq!(episodes_without_wall_clock(&book), episodes_without_wall_clock(&plain));
}

/// The command: the short corridor, REINFORCE without baseline. No value anywhere in the
/// run's files, and from the book's start (π(right) ≈ 0.05, v ≈ −82) it learns.
#[test]
fn reinforce_without_baseline_on_the_short_corridor_has_no_value_and_learns() {
    let tmp = pgrad::run::fsio::ScratchDir::new().expect("tempdir");
    let dir = tmp.path().join("sc");
    let args = [
        "--env",
        "short-corridor",
        "--algo",
        "reinforce",
        "--baseline",
        "none",
        "--alpha-theta",
        "2^-12",
        "--initial-theta",
        "1.47,-1.47",
        "--pi-floor",
        "0.05",
        "--episodes",
        "400",
    ];
    let o = train_into(&dir, &args);
    assert!(o.status.success(), "{}", stderr(&o));
    let config = std::fs::read_to_string(dir.join("config.json")).expect("config.json");
    assert!(!config.contains("\"value\"") && !config.contains("alpha_w"), "{config}");
    assert!(config.contains("\"gamma\": 1.0"), "the book's γ = 1: {config}");
    let csv = std::fs::read_to_string(dir.join("episodes.csv")).expect("episodes.csv");
    assert!(!csv.lines().next().expect("header").contains("value_loss"), "{csv}");
    let s = summary(&dir);
    assert_eq!(s.alpha_w, None);
    let rows = read_episodes(&dir.join("episodes.csv")).expect("rows");
    let mean = mean_return;
    let (first, last) = (mean(&rows[..20]), mean(&rows[300..]));
    assert!(first < -40.0 && last > -20.0, "first 20: {first}, last 100: {last}");
    // The checkpoint (an empty value record) loads and acts.
    let ev = run(&[
        "evaluate",
        dir.to_str().expect("utf-8"),
        "--stochastic",
        "--episodes",
        "5",
    ]);
    assert!(ev.status.success(), "{}", stderr(&ev));
}

/// `--lambda-theta 0 --lambda-w 0` is one-step actor-critic, record for record; with traces
/// (λ = 0.9) linear actor-critic learns Acrobot within 30 episodes, and the traces change the run.
#[test]
fn traced_actor_critic_at_zero_is_one_step_and_with_traces_learns() {
    let tmp = pgrad::run::fsio::ScratchDir::new().expect("tempdir");
    let base = [
        "--env",
        "acrobot",
        "--algo",
        "actor-critic",
        "--alpha-theta",
        "3e-3",
        "--alpha-w",
        "3e-3",
        "--fourier-order",
        "10",
        "--episodes",
        "30",
    ];
    let with = |name: &str, extra: &[&str]| {
        let dir = tmp.path().join(name);
        let o = train_into(&dir, &[&base[..], extra].concat());
        assert!(o.status.success(), "{}", stderr(&o));
        dir
    };
    let one_step = with("one-step", &[]);
    let zero = with("zero", &["--lambda-theta", "0", "--lambda-w", "0"]);
    assert_eq!(
        episodes_without_wall_clock(&one_step),
        episodes_without_wall_clock(&zero)
    );
    let traced = with("traced", &["--lambda-theta", "0.9", "--lambda-w", "0.9"]);
    assert_ne!(
        episodes_without_wall_clock(&one_step),
        episodes_without_wall_clock(&traced)
    );
    let config = std::fs::read_to_string(traced.join("config.json")).expect("config.json");
    assert!(config.contains("\"lambda_theta\": 0.9"), "{config}");
    let rows = read_episodes(&traced.join("episodes.csv")).expect("rows");
    let last10 = rows[20..].iter().map(|r| r.episode_return).sum::<f64>() / 10.0;
    assert!(rows[0].episode_return == -500.0 && last10 > -120.0, "last 10: {last10}");
}

/// The MountainCar preset's settings for 80 episodes: from −200 (the first episodes never reach
/// the flag) to a last-20 mean above −160, the policy on Fourier features of the state.
#[test]
fn mountain_car_preset_learns_to_reach_the_flag() {
    let tmp = pgrad::run::fsio::ScratchDir::new().expect("tempdir");
    let dir = tmp.path().join("mc");
    let rows = train_preset(
        &dir,
        "--env mountain-car --algo actor-critic --param linear --policy-features fourier --fourier-basis coupled --fourier-order 7 --alpha-theta 0.003 --alpha-w 0.01 --lambda-theta 0.9 --lambda-w 0.9 --gamma 1 --episodes 80",
    );
    let mean = mean_return;
    let (first, last) = (mean(&rows[..10]), mean(&rows[60..]));
    assert!(first < -190.0 && last > -160.0, "first 10: {first}, last 20: {last}");
    assert!(
        rows[60..].iter().filter(|r| r.terminated == 1).count() >= 15,
        "most episodes reach the flag"
    );
}

/// The MountainCarContinuous preset (a Gaussian policy on Fourier features, S&B §13.7): its
/// first episodes spend the 999 steps without reaching the flag, and it ends with a last-100
/// mean at Gymnasium's threshold of 90. The action is real, so episodes.csv has no non-greedy
/// column, and the greedy policy (μ) reaches the flag too.
#[test]
fn mountain_car_continuous_preset_learns_a_gaussian_policy() {
    let tmp = pgrad::run::fsio::ScratchDir::new().expect("tempdir");
    let dir = tmp.path().join("mcc");
    let rows = train_preset(
        &dir,
        "--env mountain-car-continuous --algo actor-critic --param linear --distribution gaussian --policy-features fourier --fourier-basis coupled --fourier-order 3 --alpha-theta 0.0003 --alpha-w 0.03 --lambda-theta 0.9 --lambda-w 0.9 --gamma 0.999 --episodes 200",
    );
    let csv = std::fs::read_to_string(dir.join("episodes.csv")).expect("episodes.csv");
    assert!(!csv.lines().next().unwrap_or("").contains("non_greedy"), "{csv:.200}");
    let mean = mean_return;
    assert!(rows[0].length == 999 && rows[0].truncated == 1, "{:?}", rows[0]);
    let last100 = mean(&rows[100..]);
    assert!(last100 >= 90.0, "last 100: {last100}");
    let e = run(&["evaluate", dir.to_str().expect("utf-8"), "--episodes", "10"]);
    assert!(e.status.success(), "{}", stderr(&e));
    let out = String::from_utf8_lossy(&e.stdout).to_string();
    let greedy: f64 = out
        .split("return ")
        .nth(1)
        .and_then(|r| r.split(' ').next())
        .and_then(|m| m.parse().ok())
        .unwrap_or_else(|| panic!("no mean return in {out}"));
    assert!(greedy >= 90.0, "greedy mean {greedy}: {out}");
}

/// The Pendulum preset's settings for 300 of its 600 episodes: from the random policy's
/// ≈ −1150 to swinging up and balancing (the preset, seed 0, measured: first 20 −1150.1,
/// episodes 251–300 −201.7).
#[test]
fn pendulum_preset_learns_the_swing_up() {
    let tmp = pgrad::run::fsio::ScratchDir::new().expect("tempdir");
    let dir = tmp.path().join("pendulum");
    let rows = train_preset(
        &dir,
        "--env pendulum --algo actor-critic --param linear --distribution gaussian --policy-features fourier --fourier-basis coupled --value-input state --fourier-order 7 --alpha-theta 0.001 --alpha-w 0.03 --gamma 0.95 --episodes 300",
    );
    let mean = mean_return;
    let (first, last) = (mean(&rows[..20]), mean(&rows[250..]));
    assert!(first < -900.0 && last > -400.0, "first 20: {first}, last 50: {last}");
    assert!(
        rows.iter().all(|r| r.truncated == 1 && r.terminated == 0),
        "Pendulum never terminates"
    );
}

/// Train a preset's command (flags as one line, as the README gives them) into `dir`; its rows.
fn train_preset(dir: &std::path::Path, flags: &str) -> Vec<pgrad::run::record::EpisodeRow> {
    let args: Vec<&str> = flags.split_whitespace().collect();
    let o = train_into(dir, &args);
    assert!(o.status.success(), "{}", stderr(&o));
    read_episodes(&dir.join("episodes.csv")).expect("rows")
}

/// The mean return of `rows`.
fn mean_return(rows: &[pgrad::run::record::EpisodeRow]) -> f64 {
    rows.iter().map(|e| e.episode_return).sum::<f64>() / rows.len() as f64
}

/// Networks as Stable-Baselines3 builds them: several hidden layers, tanh, orthogonal init. The
/// config records them (one layer stays a bare number), the checkpoint evaluates, and a sweep's
/// hidden axis tells `64` from `64x64`.
#[test]
fn deeper_tanh_networks_with_orthogonal_init_train_and_are_recorded() {
    let tmp = pgrad::run::fsio::ScratchDir::new().expect("tempdir");
    let dir = tmp.path().join("deep");
    let o = train_into(
        &dir,
        &[
            "--param",
            "mlp",
            "--hidden",
            "16x8",
            "--activation",
            "tanh",
            "--init",
            "orthogonal",
            "--episodes",
            "3",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let config: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("config.json")).expect("config")).expect("json");
    let mut config = config;
    config["value"].as_object_mut().expect("a value").remove("alpha_w");
    for section in ["policy", "value"] {
        assert_eq!(
            config[section],
            serde_json::json!({"kind": "mlp", "hidden": [16, 8], "activation": "tanh", "init": "orthogonal"}),
            "{section}"
        );
    }
    let ev = run(&["evaluate", dir.to_str().expect("utf-8"), "--episodes", "2"]);
    assert!(ev.status.success(), "{}", stderr(&ev));
    let plain = tmp.path().join("plain");
    assert!(
        train_into(&plain, &["--param", "mlp", "--hidden", "16", "--episodes", "1"])
            .status
            .success()
    );
    let config = std::fs::read_to_string(plain.join("config.json")).expect("config");
    assert!(
        config.contains("\"hidden\": 16") && !config.contains("activation") && !config.contains("\"init\""),
        "{config}"
    );
    let sweep = tmp.path().join("sweep");
    let o = run(&[
        "sweep",
        "--quiet",
        "--param",
        "mlp",
        "--hidden",
        "8,8x4",
        "--episodes",
        "1",
        "--out",
        sweep.to_str().expect("utf-8"),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let names: Vec<String> = run_dirs(&sweep)
        .iter()
        .map(|d| d.file_name().expect("name").to_string_lossy().into_owned())
        .collect();
    assert!(
        names.iter().any(|n| n.contains("__h8__")) && names.iter().any(|n| n.contains("__h8x4__")),
        "{names:?}"
    );
}

/// An A2C run from the command line: its files, the budget spent exactly (rollouts of n × N),
/// one updates.csv row per update, episodes tagged with their environment, a checkpoint that
/// evaluates, and curves against environment steps.
#[test]
fn an_a2c_run_records_its_rollouts_and_evaluates() {
    let tmp = pgrad::run::fsio::ScratchDir::new().expect("tempdir");
    let dir = tmp.path().join("a2c");
    let o = train_into(
        &dir,
        &["--algo", "a2c", "--envs", "4", "--n-steps", "8", "--timesteps", "3000"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    // 3000 steps in rollouts of 8 × 4 = 32: 94 rollouts, 3008 steps (the last one is finished).
    let s = summary(&dir);
    assert_eq!((s.total_steps, s.updates), (3008, Some(94)));
    let updates = pgrad::run::record::read_updates(&dir.join("updates.csv")).expect("updates.csv");
    assert_eq!(updates.len(), 94);
    assert_eq!(updates.last().map(|u| u.timesteps), Some(3008));
    assert!(updates.iter().all(|u| u.learning_rate == 7e-4 && u.grad_norm.is_some()));
    let rows = read_episodes(&dir.join("episodes.csv")).expect("episodes");
    assert_eq!(rows.len(), s.episodes);
    assert!(rows.iter().all(|r| r.env.is_some_and(|e| e < 4)));
    assert!(rows.windows(2).all(|w| w[0].cumulative_steps <= w[1].cumulative_steps));
    let cfg: pgrad::config::RunConfig =
        serde_json::from_str(&std::fs::read_to_string(dir.join("config.json")).expect("config")).expect("parses");
    assert_eq!((cfg.episodes, cfg.timesteps, cfg.gamma), (None, Some(3000), 0.99));
    assert_eq!(cfg.hidden().map(|h| h.to_string()), Some("64x64".into()));
    let d = dir.to_str().expect("utf-8");
    let e = run(&["evaluate", d, "--episodes", "3"]);
    assert!(
        e.status.success() && stdout(&e).contains("3 greedy episodes"),
        "{}",
        stderr(&e)
    );
    let png = tmp.path().join("steps.png");
    let p = run(&["plot", d, "--x", "steps", "--out", png.to_str().expect("utf-8")]);
    assert!(p.status.success() && png.exists(), "{}", stderr(&p));
    let on_steps = |kind: &str| {
        let png = tmp.path().join(format!("{kind}_steps.png"));
        let args = [
            "plot",
            d,
            "--x",
            "steps",
            "--kind",
            kind,
            "--out",
            png.to_str().expect("utf-8"),
        ];
        (run(&args), png)
    };
    let (losses, png) = on_steps("losses");
    assert!(losses.status.success() && png.exists(), "{}", stderr(&losses));
    assert_input_error(&on_steps("exploration").0, "--x steps");
    let resume = run(&["train", "--resume", d]);
    assert_input_error(&resume, "complete: nothing to resume");
}

/// An episodic run on a budget of environment steps (`--timesteps`, for comparisons with the
/// rollout algorithms) ends with the episode in which its steps reach the budget, and is the run
/// of that many episodes, record for record; so also for actor-critic, paused and resumed.
#[test]
fn an_episodic_run_on_a_step_budget_is_the_run_of_its_episodes() {
    let tmp = pgrad::run::fsio::ScratchDir::new().expect("tempdir");
    for (algo, budget) in [("reinforce", "3000"), ("actor-critic", "2500")] {
        let steps = tmp.path().join(format!("{algo}-steps"));
        let o = train_into(&steps, &["--algo", algo, "--timesteps", budget]);
        assert!(o.status.success(), "{}", stderr(&o));
        let s = summary(&steps);
        let budget: u64 = budget.parse().expect("a number");
        let rows = read_episodes(&steps.join("episodes.csv")).expect("episodes");
        assert!(s.total_steps >= budget, "{algo}: {} steps", s.total_steps);
        assert!(
            rows[rows.len() - 2].cumulative_steps < budget,
            "{algo}: the last episode is the one that reached it"
        );
        let episodes = tmp.path().join(format!("{algo}-episodes"));
        let n = s.episodes.to_string();
        let o = train_into(&episodes, &["--algo", algo, "--episodes", &n]);
        assert!(o.status.success(), "{}", stderr(&o));
        assert_eq!(
            episodes_without_wall_clock(&steps),
            episodes_without_wall_clock(&episodes),
            "{algo}"
        );

        let paused = tmp.path().join(format!("{algo}-paused"));
        let o = run(&[
            "train",
            "--quiet",
            "--out",
            paused.to_str().expect("utf-8"),
            "--algo",
            algo,
            "--timesteps",
            &budget.to_string(),
            "--pause-after",
            "7",
        ]);
        assert_eq!(o.status.code(), Some(130), "{}", stderr(&o));
        let o = run(&["train", "--quiet", "--resume", paused.to_str().expect("utf-8")]);
        assert!(o.status.success(), "{}", stderr(&o));
        assert_eq!(
            episodes_without_wall_clock(&steps),
            episodes_without_wall_clock(&paused),
            "{algo} resumed"
        );
    }
}

/// A Gymnasium ID names the task: it sets that version's cap and threshold, is written in
/// config.json and names the default run folder; the same environment by its short name and the
/// same cap gives the same records.
#[test]
fn a_gymnasium_id_names_the_task() {
    let tmp = pgrad::run::fsio::ScratchDir::new().expect("tempdir");
    let o = pgrad()
        .current_dir(tmp.path())
        .args(["train", "--quiet", "--env", "CartPole-v1", "--episodes", "3"])
        .output()
        .expect("runs");
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(
        stdout(&o).contains("threshold: last-100 mean ≥ 475, Gymnasium's CartPole-v1 reward_threshold"),
        "{}",
        stdout(&o)
    );
    let dir = tmp.path().join("runs/CartPole-v1__reinforce__linear__s0");
    let config = std::fs::read_to_string(dir.join("config.json")).expect("config");
    assert!(
        config.contains("\"gym_id\": \"CartPole-v1\"") && config.contains("\"max_steps\": 500"),
        "{config}"
    );
    assert_eq!(summary(&dir).solved_threshold, 475.0);
    let short = tmp.path().join("short");
    let o = train_into(&short, &["--env", "cartpole", "--max-steps", "500", "--episodes", "3"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_eq!(episodes_without_wall_clock(&dir), episodes_without_wall_clock(&short));
    assert!(!std::fs::read_to_string(short.join("config.json"))
        .expect("config")
        .contains("gym_id"));
    let v0 = tmp.path().join("v0");
    assert_eq!(
        train_into(&v0, &["--env", "CartPole-v0", "--episodes", "2"])
            .status
            .code(),
        Some(0)
    );
    assert_eq!(summary(&v0).solved_threshold, 195.0);
    assert_input_error(
        &run(&["train", "--env", "Cartpole-v1"]),
        "invalid value 'Cartpole-v1' for '--env <ENV>'",
    );
}
