//! Every run's TensorBoard log (`tb/`): its records as scalars at their environment steps, read
//! back with pgrad's own decoder (scripts/check_tensorboard.py reads them with TensorBoard's);
//! off with `--no-tensorboard`, without changing the records; one file per session of a run,
//! each episode and update logged once.

use crate::common::*;
use std::path::Path;

const A2C: [&str; 8] = [
    "--algo",
    "a2c",
    "--envs",
    "4",
    "--timesteps",
    "3000",
    "--max-steps",
    "500",
];

fn has_log(dir: &Path) -> bool {
    tensorboard_log(dir).files > 0
}

#[test]
fn a_run_logs_its_records_and_without_the_log_its_records_are_the_same() {
    let tmp = pgrad::run::fsio::ScratchDir::new().expect("tempdir");
    for (name, args) in [
        (
            "reinforce",
            &["--episodes", "60", "--param", "mlp", "--hidden", "16"][..],
        ),
        ("a2c", &A2C[..]),
        ("ppo", &["--algo", "ppo", "--n-steps", "256", "--timesteps", "2048"][..]),
    ] {
        let on = tmp.path().join(format!("{name}_on"));
        let off = tmp.path().join(format!("{name}_off"));
        assert!(train_into(&on, args).status.success(), "{name}");
        let o = train_into(&off, &[args, &["--no-tensorboard"]].concat());
        assert!(o.status.success(), "{name}: {}", stderr(&o));
        assert_log_matches_records(&on);
        assert_eq!(tensorboard_log(&on).files, 1, "{name}");
        assert!(!off.join("tb").exists(), "{name}: --no-tensorboard writes no tb/");
        assert_eq!(
            episodes_without_wall_clock(&on),
            episodes_without_wall_clock(&off),
            "{name}"
        );
        if name != "reinforce" {
            assert_eq!(
                csv_without_wall_clock(&on.join("updates.csv")),
                csv_without_wall_clock(&off.join("updates.csv")),
                "{name}"
            );
            assert!(!tensorboard_log(&on).updates.is_empty(), "{name} logs its updates");
        }
    }
    // Trained again with --force: the old run's log goes with its records.
    let dir = tmp.path().join("a2c_on");
    let mut shorter = A2C;
    shorter[5] = "1000";
    let o = train_into(&dir, &[&shorter[..], &["--force"]].concat());
    assert!(o.status.success(), "{}", stderr(&o));
    assert_log_matches_records(&dir);
    assert_eq!(tensorboard_log(&dir).files, 1);
}

/// Paused and resumed (twice): a file per session, together the records of the run once each.
#[test]
fn a_resumed_run_logs_into_a_new_file_and_its_steps_do_not_go_back() {
    let tmp = pgrad::run::fsio::ScratchDir::new().expect("tempdir");
    let dir = tmp.path().join("run");
    let o = train_into(&dir, &["--episodes", "90", "--pause-after", "30"]);
    assert_eq!(o.status.code(), Some(130), "{}", stderr(&o));
    let resume = [
        "train",
        "--quiet",
        "--resume",
        dir.to_str().expect("utf-8"),
        "--pause-after",
        "30",
    ];
    assert_eq!(run(&resume).status.code(), Some(130));
    assert!(run(&resume).status.success());
    assert_eq!(episode_rows(&dir), 90);
    assert_eq!(tensorboard_log(&dir).files, 3);
    assert_log_matches_records(&dir);
}

/// A sweep passes the choice to its runs, in threads and in worker processes alike.
#[test]
fn a_sweep_passes_no_tensorboard_to_its_runs() {
    let tmp = pgrad::run::fsio::ScratchDir::new().expect("tempdir");
    for jobs in ["1", "2"] {
        for off in [false, true] {
            let sw = tmp.path().join(format!("sweep_{jobs}_{off}"));
            let mut args = vec![
                "sweep",
                "--quiet",
                "--episodes",
                "8",
                "--alpha-theta",
                "0.01,2^-6",
                "--jobs",
                jobs,
                "--out",
                sw.to_str().expect("utf-8"),
            ];
            if off {
                args.push("--no-tensorboard");
            }
            let o = run(&args);
            assert!(o.status.success(), "{}", stderr(&o));
            let runs = run_dirs(&sw);
            assert_eq!(runs.len(), 2);
            for r in runs {
                assert_eq!(has_log(&r), !off, "{} (jobs {jobs})", r.display());
                if !off {
                    assert_log_matches_records(&r);
                }
            }
        }
    }
}

/// A log that cannot be written fails the run in one line, and leaves no half-made run.
#[test]
fn an_unwritable_log_is_a_one_line_failure_that_leaves_nothing() {
    let tmp = pgrad::run::fsio::ScratchDir::new().expect("tempdir");
    let dir = tmp.path().join("run");
    std::fs::create_dir_all(&dir).expect("mkdir");
    std::fs::write(dir.join("tb"), b"not a folder").expect("write");
    assert_failure(&train_into(&dir, &["--episodes", "5"]), "TensorBoard log");
    let left: Vec<_> = std::fs::read_dir(&dir)
        .expect("dir")
        .map(|e| e.expect("entry").file_name())
        .collect();
    assert_eq!(left, vec![std::ffi::OsString::from("tb")], "only what was there before");
}
