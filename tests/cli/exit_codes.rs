//! Exit codes, as the README's table gives them: 0 done, 1 the work failed (I/O, a failed run, a
//! failed check), 2 bad input or configuration, 130 interrupted. Each is one line on stderr.

use crate::common::*;
use pgrad::run::fsio::ScratchDir;

#[test]
fn each_exit_code_means_one_kind_of_outcome() {
    let tmp = ScratchDir::new().expect("tempdir");
    let run_dir = tmp.path().join("run");
    let dir = run_dir.to_str().expect("utf-8");

    // 0: done.
    let o = run(&["train", "--quiet", "--out", dir, "--episodes", "3"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));

    // 2: bad input or configuration, nothing done (hostile.rs has a case for each rule).
    assert_input_error(&run(&["train", "--out", dir, "--episodes", "3"]), "already holds a run");
    assert_input_error(&run(&["sweep", "--jobs", "0", "--out", dir]), "--jobs");

    // 1: an I/O failure while working: the evaluation ran, its CSV cannot be written.
    assert_failure(
        &run(&[
            "evaluate",
            dir,
            "--episodes",
            "2",
            "--csv",
            "/proc/pgrad-no-such-dir/e.csv",
        ]),
        "cannot write",
    );
    // 1: a table whose output folder cannot be made, a run folder that cannot be made.
    assert_failure(
        &run(&["table", dir, "--out", "/proc/pgrad-no-such-dir"]),
        "cannot create",
    );
    assert_failure(
        &run(&["train", "--out", "/proc/pgrad-no-such-dir"]),
        "cannot create run folder",
    );
    // 1: a figure or an animation into a folder that is not there: one line naming the file.
    for (verb, file) in [("plot", "curve.png"), ("render", "episode.gif")] {
        let out = format!("/proc/pgrad-no-such-dir/{file}");
        assert_failure(&run(&[verb, dir, "--out", &out]), &format!("cannot write {out}"));
    }

    // 1: a sweep with a failed run (a file stands where its run folder must go).
    let sweep = tmp.path().join("sweep");
    let sweep_flags = ["sweep", "--quiet", "--episodes", "2", "--seeds", "0..2", "--jobs", "1"];
    let first = run(&[&sweep_flags[..], &["--out", sweep.to_str().expect("utf-8")]].concat());
    assert_eq!(first.status.code(), Some(0), "{}", stderr(&first));
    let blocked = run_dirs(&sweep)[1].clone();
    std::fs::remove_dir_all(&blocked).expect("remove a run");
    std::fs::write(&blocked, b"not a folder").expect("block it");
    // The failed run is named on its own line as it fails, then the sweep's error.
    let o = run(&[&sweep_flags[..], &["--out", sweep.to_str().expect("utf-8")]].concat());
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.lines().any(|l| l.contains("FAILED") && l.contains("not a folder")),
        "{err}"
    );
    let last = err.trim_end().lines().last().unwrap_or_default();
    assert!(last.starts_with("error: 1 runs failed"), "{err}");

    // 130: interrupted (here by --pause-after, exactly as Ctrl-C), resumable.
    let paused = tmp.path().join("paused");
    let o = run(&[
        "train",
        "--quiet",
        "--out",
        paused.to_str().expect("utf-8"),
        "--episodes",
        "5",
        "--pause-after",
        "2",
    ]);
    assert_eq!(o.status.code(), Some(130), "{}", stderr(&o));
}

/// The first errors a new user meets say what to do, on one line: clap's tip of the flag meant,
/// a sweep folder given for a run, a count's bound; a budget that is not a whole number of
/// rollouts is run, with a note of the steps it takes.
#[test]
fn a_new_users_errors_say_what_to_do() {
    let tmp = ScratchDir::new().expect("tempdir");
    assert_input_error(
        &run(&["train", "--timestep", "5"]),
        "a similar argument exists: '--timesteps'",
    );
    assert_input_error(
        &run(&["evaluate", "x", "--episodes", "0"]),
        "must be a whole number ≥ 1",
    );
    let sweep = tmp.path().join("sweep");
    let sw = sweep.to_str().expect("utf-8");
    let o = run(&["sweep", "--quiet", "--episodes", "2", "--jobs", "1", "--out", sw]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_input_error(&run(&["evaluate", sw]), "is a sweep folder: its runs are under");
    let dir = tmp.path().join("ppo");
    let o = run(&[
        "train",
        "--quiet",
        "--algo",
        "ppo",
        "--timesteps",
        "100",
        "--n-steps",
        "64",
        "--envs",
        "2",
        "--out",
        dir.to_str().expect("utf-8"),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_eq!(
        stderr(&o).trim(),
        "note: --timesteps 100 takes 128 steps: a rollout is n_steps × envs = 64 × 2 steps, and the last one is finished"
    );
    assert_eq!(summary(&dir).total_steps, 128);
}
