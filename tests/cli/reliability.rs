use crate::common::*;
use pgrad::run::record::RunStatus;
use std::path::Path;

fn resume(dir: &Path, extra: &[&str]) -> std::process::Output {
    let mut args = vec!["train", "--quiet", "--resume", dir.to_str().expect("utf-8")];
    args.extend_from_slice(extra);
    run(&args)
}

#[test]
fn paused_and_resumed_runs_equal_straight_runs() {
    let tmp = pgrad::run::fsio::ScratchDir::new().expect("tempdir");
    let cases: [&[&str]; 3] = [
        &["--episodes", "60"],
        // The study's cosine cycle runs on over the steps of earlier sessions.
        &[
            "--episodes",
            "30",
            "--algo",
            "actor-critic",
            "--study",
            "cosine-lr",
            "--alpha-theta",
            "0.05",
        ],
        &[
            "--episodes",
            "40",
            "--param",
            "mlp",
            "--update",
            "episode",
            "--optimizer",
            "adam",
            "--alpha-theta",
            "3e-3",
            "--alpha-w",
            "1e-2",
        ],
    ];
    for (i, cfg) in cases.iter().enumerate() {
        let straight = tmp.path().join(format!("straight{i}"));
        assert!(train_into(&straight, cfg).status.success());
        let paused = tmp.path().join(format!("paused{i}"));
        let mut first = cfg.to_vec();
        first.extend(["--pause-after", "7"]);
        let o = train_into(&paused, &first);
        assert_eq!(o.status.code(), Some(130), "{}", stderr(&o));
        assert!(stdout(&o).contains("INTERRUPTED after episode 7"), "{}", stdout(&o));
        assert_eq!(summary(&paused).status, RunStatus::Interrupted);
        assert_eq!(summary(&paused).episodes, 7);
        // a second slice, then the rest
        assert_eq!(resume(&paused, &["--pause-after", "11"]).status.code(), Some(130));
        assert_eq!(summary(&paused).episodes, 18);
        let o = resume(&paused, &[]);
        assert!(o.status.success(), "{}", stderr(&o));
        assert_eq!(
            episodes_without_wall_clock(&paused),
            episodes_without_wall_clock(&straight),
            "{cfg:?}"
        );
        let (a, b) = (summary(&paused), summary(&straight));
        assert_eq!(
            (a.status, a.episodes, a.mean_return, a.last100_mean, a.total_steps),
            (b.status, b.episodes, b.mean_return, b.last100_mean, b.total_steps)
        );
        assert_input_error(&resume(&paused, &[]), "complete");
    }
    assert_input_error(&resume(&tmp.path().join("nothing"), &[]), "no run to resume");
}

#[test]
fn ctrl_c_finishes_the_episode_marks_the_run_and_resume_completes_it() {
    let tmp = pgrad::run::fsio::ScratchDir::new().expect("tempdir");
    let cfg = [
        "--episodes",
        "3000",
        "--param",
        "mlp",
        "--update",
        "episode",
        "--optimizer",
        "adam",
        "--alpha-theta",
        "3e-3",
        "--alpha-w",
        "1e-2",
        "--seed",
        "2",
    ];
    let dir = tmp.path().join("run");
    let mut child = pgrad()
        .args(["train", "--quiet", "--out", dir.to_str().expect("utf-8")])
        .args(cfg)
        .stdout(std::process::Stdio::null())
        .spawn()
        .expect("spawn");
    let rows = || episode_rows(&dir);
    let t0 = std::time::Instant::now();
    while rows() < 20 && t0.elapsed().as_secs() < 60 {
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    // SIGINT, as Ctrl-C sends it.
    // SAFETY: kill(2) takes plain integers; the child is still ours (not yet waited for).
    unsafe { libc::kill(child.id() as i32, libc::SIGINT) };
    let status = child.wait().expect("wait");
    assert_eq!(status.code(), Some(130));
    let s = summary(&dir);
    assert_eq!(s.status, RunStatus::Interrupted);
    assert!(s.episodes >= 20 && s.episodes < 3000, "{}", s.episodes);
    // every row on disk is whole, and there is one per episode the checkpoint holds
    assert_eq!(rows(), s.episodes);
    assert!(resume(&dir, &[]).status.success());
    let straight = tmp.path().join("straight");
    assert!(train_into(&straight, &cfg).status.success());
    assert_eq!(
        episodes_without_wall_clock(&dir),
        episodes_without_wall_clock(&straight)
    );
}

#[test]
fn a_diverging_run_stops_keeps_finite_parameters_and_says_so() {
    let tmp = pgrad::run::fsio::ScratchDir::new().expect("tempdir");
    let dir = tmp.path().join("run");
    let o = train_into(
        &dir,
        &[
            "--param",
            "mlp",
            "--alpha-theta",
            "1e4",
            "--alpha-w",
            "1e4",
            "--episodes",
            "200",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("DIVERGED at episode"), "{}", stdout(&o));
    let s = summary(&dir);
    assert_eq!(s.status, RunStatus::Diverged);
    let at = s.diverged_at_episode.expect("diverged_at_episode");
    assert!(at < 200 && s.episodes == at);
    assert_eq!((s.alpha_theta, s.alpha_w), (1e4, Some(1e4)));
    // the kept checkpoint is the last finite one: it loads and acts
    let ev = pgrad::evaluate::evaluate(
        &dir,
        &pgrad::evaluate::EvalOptions {
            episodes: 2,
            greedy: true,
            seed: 0,
            max_steps: None,
            backend: pgrad::backend::Backend::Ndarray,
        },
    )
    .expect("evaluates");
    assert!(ev.mean.is_finite());
    // inside a sweep, the diverging configuration does not stop the others
    let sw = tmp.path().join("sweep");
    let o = run(&[
        "sweep",
        "--quiet",
        "--param",
        "mlp",
        "--alpha-theta",
        "1e4,1e-3",
        "--alpha-w",
        "1e4",
        "--episodes",
        "30",
        "--out",
        sw.to_str().expect("utf-8"),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let table = std::fs::read_to_string(sw.join("table.md")).expect("table");
    assert!(table.contains("| 1/1 ("), "{table}");
    assert_eq!(
        std::fs::read_to_string(sw.join("table.csv"))
            .expect("csv")
            .lines()
            .count(),
        3
    );
}

#[test]
fn a_sweep_resumes_its_interrupted_runs() {
    let tmp = pgrad::run::fsio::ScratchDir::new().expect("tempdir");
    let sw = tmp.path().join("sweep");
    let args = [
        "sweep",
        "--quiet",
        "--episodes",
        "30",
        "--alpha-theta",
        "0.01,0.001",
        "--out",
        sw.to_str().expect("utf-8"),
    ];
    assert!(run(&args).status.success());
    let one = sw.join("runs").join("M15__at0.001__aw0.001__s0");
    let finished = episodes_without_wall_clock(&one);
    // the same run, interrupted after 9 episodes
    let o = train_into(
        &one,
        &[
            "--episodes",
            "30",
            "--alpha-theta",
            "0.001",
            "--force",
            "--pause-after",
            "9",
        ],
    );
    assert_eq!(o.status.code(), Some(130), "{}", stderr(&o));
    let o = run(&args);
    assert!(stdout(&o).contains("(1 run now, 1 already finished)"), "{}", stdout(&o));
    assert_eq!(summary(&one).status, RunStatus::Complete);
    assert_eq!(episodes_without_wall_clock(&one), finished);
}

#[test]
fn ctrl_c_reaches_every_run_of_a_parallel_sweep_and_the_sweep_resumes_them() {
    // --jobs 2 runs each work item in a child process: the parent forwards the stop.
    let tmp = pgrad::run::fsio::ScratchDir::new().expect("tempdir");
    let sw = tmp.path().join("sweep");
    let cfg = [
        "--episodes",
        "3000",
        "--param",
        "mlp",
        "--update",
        "episode",
        "--optimizer",
        "adam",
        "--alpha-w",
        "1e-2",
    ];
    let mut child = pgrad()
        .args(["sweep", "--quiet", "--jobs", "2", "--alpha-theta", "3e-3,1e-3", "--out"])
        .arg(&sw)
        .args(cfg)
        .stdout(std::process::Stdio::null())
        .spawn()
        .expect("spawn");
    let rows = episode_rows;
    let t0 = std::time::Instant::now();
    while (run_dirs(&sw).len() < 2 || run_dirs(&sw).iter().any(|d| rows(d) < 20)) && t0.elapsed().as_secs() < 60 {
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    // SAFETY: kill(2) takes plain integers; the child is still ours (not yet waited for).
    unsafe { libc::kill(child.id() as i32, libc::SIGINT) };
    assert_eq!(child.wait().expect("wait").code(), Some(130));
    let dirs = run_dirs(&sw);
    assert_eq!(dirs.len(), 2);
    for dir in &dirs {
        let s = summary(dir);
        assert_eq!(s.status, RunStatus::Interrupted, "{}", dir.display());
        assert_eq!(rows(dir), s.episodes, "every row on disk is whole");
    }
    let o = run(&[
        &[
            "sweep",
            "--quiet",
            "--alpha-theta",
            "3e-3,1e-3",
            "--out",
            sw.to_str().expect("utf-8"),
        ][..],
        &cfg,
    ]
    .concat());
    assert!(stdout(&o).contains("(2 run now, 0 already finished)"), "{}", stdout(&o));
    for (dir, alpha_theta) in dirs.iter().zip(["1e-3", "3e-3"]) {
        let alone = tmp.path().join(format!("alone{alpha_theta}"));
        assert!(
            train_into(&alone, &[&cfg[..], &["--alpha-theta", alpha_theta]].concat())
                .status
                .success()
        );
        assert_eq!(
            episodes_without_wall_clock(dir),
            episodes_without_wall_clock(&alone),
            "{}",
            dir.display()
        );
    }
}

/// A run paused by an earlier pgrad, whose checkpoint holds Burn's own Adam state (before Adam
/// kept its state per lane), resumes to the records of a straight run of today's pgrad.
#[test]
fn an_adam_checkpoint_of_burns_optimizer_resumes_exactly() {
    let tmp = pgrad::run::fsio::ScratchDir::new().expect("tempdir");
    let paused = tmp.path().join("paused");
    std::fs::create_dir(&paused).expect("mkdir");
    let saved = repo("tests/data/adam-run-before-lane-adam");
    for f in ["checkpoint.pgrad", "config.json", "episodes.csv", "summary.json"] {
        std::fs::copy(saved.join(f), paused.join(f)).expect("copy");
    }
    assert_eq!(summary(&paused).episodes, 7);
    let o = resume(&paused, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let straight = tmp.path().join("straight");
    let settings = [
        "--param",
        "mlp",
        "--hidden",
        "16",
        "--update",
        "episode",
        "--optimizer",
        "adam",
        "--alpha-theta",
        "3e-3",
        "--alpha-w",
        "1e-2",
        "--episodes",
        "30",
    ];
    assert!(train_into(&straight, &settings).status.success());
    assert_eq!(
        episodes_without_wall_clock(&paused),
        episodes_without_wall_clock(&straight)
    );
    assert_eq!(summary(&paused).episodes, 30);
}
