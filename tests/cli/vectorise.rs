//! `sweep --vectorise K`: the same run folders, records and tables as a plain sweep.

use crate::common::*;
use std::path::Path;

fn sweep(out: &Path, extra: &[&str]) -> std::process::Output {
    let mut args = vec!["sweep", "--quiet", "--out", out.to_str().expect("utf-8")];
    args.extend_from_slice(extra);
    run(&args)
}

/// Every run of `a` has the records of the same run in `b`; both tables are the same.
fn assert_same_runs(a: &Path, b: &Path) {
    let (da, db) = (run_dirs(a), run_dirs(b));
    assert_eq!(
        da.iter().map(|d| d.file_name()).collect::<Vec<_>>(),
        db.iter().map(|d| d.file_name()).collect::<Vec<_>>()
    );
    for (x, y) in da.iter().zip(&db) {
        assert_eq!(
            episodes_without_wall_clock(x),
            episodes_without_wall_clock(y),
            "{}",
            x.display()
        );
        let (sx, sy) = (summary(x), summary(y));
        assert_eq!(
            (
                sx.status,
                sx.episodes,
                sx.mean_return,
                sx.best100_mean,
                sx.diverged_at_episode
            ),
            (
                sy.status,
                sy.episodes,
                sy.mean_return,
                sy.best100_mean,
                sy.diverged_at_episode
            )
        );
        assert_eq!(
            stdout(&run(&[
                "evaluate",
                x.join("checkpoint.pgrad").to_str().expect("utf-8"),
                "--episodes",
                "3"
            ]))
            .split_once(':')
            .map(|p| p.1.to_string()),
            stdout(&run(&[
                "evaluate",
                y.join("checkpoint.pgrad").to_str().expect("utf-8"),
                "--episodes",
                "3"
            ]))
            .split_once(':')
            .map(|p| p.1.to_string()),
            "the checkpoints of {} act differently",
            x.display()
        );
        let bytes = |d: &Path| std::fs::read(d.join("checkpoint.pgrad")).expect("a checkpoint");
        assert!(bytes(x) == bytes(y), "the checkpoints of {} differ", x.display());
    }
    assert_eq!(
        std::fs::read_to_string(a.join("table.csv")).expect("table"),
        std::fs::read_to_string(b.join("table.csv")).expect("table")
    );
}

#[test]
fn a_vectorised_sweep_writes_the_records_of_a_plain_sweep() {
    let tmp = pgrad::run::fsio::ScratchDir::new().expect("tempdir");
    // Actor-critic, linear, two step sizes × three seeds: one parameter shape, so batches of 2 in
    // grid order, the middle one mixing the two step sizes.
    let grid = [
        "--algo",
        "actor-critic",
        "--episodes",
        "15",
        "--alpha-theta",
        "0.01,2^-4",
        "--seeds",
        "0..3",
    ];
    let plain = tmp.path().join("plain");
    let o = sweep(&plain, &[&grid[..], &["--jobs", "2"]].concat());
    assert!(o.status.success(), "{}", stderr(&o));
    let vec = tmp.path().join("vec");
    let o = sweep(&vec, &[&grid[..], &["--jobs", "2", "--vectorise", "2"]].concat());
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("6 runs in the table (6 run now"), "{}", stdout(&o));
    assert_same_runs(&vec, &plain);
    let sizes: Vec<Option<usize>> = run_dirs(&vec).iter().map(|d| summary(d).vectorised).collect();
    assert_eq!(sizes, vec![Some(2); 6], "{sizes:?}");
    // Finished runs are skipped, vectorised or not.
    let o = sweep(&vec, &[&grid[..], &["--vectorise", "3"]].concat());
    assert!(stdout(&o).contains("(0 run now, 6 already finished)"), "{}", stdout(&o));
}

#[test]
fn vectorised_reinforce_mlp_on_flex_equals_the_runs_alone() {
    let tmp = pgrad::run::fsio::ScratchDir::new().expect("tempdir");
    let settings = [
        "--param",
        "mlp",
        "--hidden",
        "32",
        "--update",
        "episode",
        "--truncation",
        "bootstrap",
        "--max-steps",
        "60",
        "--episodes",
        "10",
        "--backend",
        "flex",
        "--alpha-theta",
        "2^-8",
        "--alpha-w",
        "2^-8",
    ];
    let vec = tmp.path().join("vec");
    let o = sweep(
        &vec,
        &[&settings[..], &["--seeds", "0..3", "--vectorise", "3", "--jobs", "1"]].concat(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    for (seed, dir) in run_dirs(&vec).iter().enumerate() {
        let alone = tmp.path().join(format!("alone{seed}"));
        let o = train_into(&alone, &[&settings[..], &["--seed", &seed.to_string()]].concat());
        assert!(o.status.success(), "{}", stderr(&o));
        assert_eq!(
            episodes_without_wall_clock(dir),
            episodes_without_wall_clock(&alone),
            "seed {seed}"
        );
        assert_eq!(summary(dir).vectorised, Some(3));
    }
}

#[test]
fn vectorise_refuses_what_it_cannot_batch() {
    let tmp = pgrad::run::fsio::ScratchDir::new().expect("tempdir");
    let out = tmp.path().join("s");
    assert_input_error(&sweep(&out, &["--vectorise", "0"]), "--vectorise must be between 1");
    assert_input_error(&sweep(&out, &["--vectorise", "1025"]), "--vectorise must be between 1");
    assert_input_error(&sweep(&out, &["--vectorise", "-3"]), "vectorise");
    assert!(!out.exists(), "nothing is written for a refused sweep");
}

/// Plain SGD (actor-critic) and Adam (REINFORCE per step, whose lanes wait for the longest
/// episode, its moments saved per lane and resumed alone).
#[test]
fn an_interrupted_vectorised_sweep_resumes_to_the_records_of_runs_alone() {
    let sgd: &[&str] = &[
        "--algo",
        "actor-critic",
        "--param",
        "mlp",
        "--hidden",
        "16",
        "--alpha-theta",
        "2^-8",
        "--alpha-w",
        "2^-8",
        "--episodes",
        "400",
    ];
    let adam: &[&str] = &[
        "--optimizer",
        "adam",
        "--alpha-theta",
        "2^-7",
        "--alpha-w",
        "2^-6",
        "--fourier-order",
        "5",
        "--episodes",
        "400",
    ];
    for settings in [sgd, adam] {
        interrupt_and_resume(settings);
    }
}

fn interrupt_and_resume(settings: &[&str]) {
    let tmp = pgrad::run::fsio::ScratchDir::new().expect("tempdir");
    let sw = tmp.path().join("sweep");
    let mut child = pgrad()
        .args(["sweep", "--quiet", "--seeds", "0..3", "--vectorise", "3", "--out"])
        .arg(&sw)
        .args(settings)
        .stdout(std::process::Stdio::null())
        .spawn()
        .expect("spawn");
    let rows = episode_rows;
    let first = || {
        std::fs::read_dir(sw.join("runs"))
            .ok()
            .and_then(|mut d| d.next())
            .map(|e| e.expect("entry").path())
    };
    let t0 = std::time::Instant::now();
    while first().is_none_or(|d| rows(&d) < 20) && t0.elapsed().as_secs() < 60 {
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    // SIGINT, as Ctrl-C sends it: every run finishes its episode and leaves the batch.
    // SAFETY: kill(2) takes plain integers; the child is still ours (not yet waited for).
    unsafe { libc::kill(child.id() as i32, libc::SIGINT) };
    assert_eq!(child.wait().expect("wait").code(), Some(130));
    for dir in run_dirs(&sw) {
        let s = summary(&dir);
        assert_eq!(
            s.status,
            pgrad::run::record::RunStatus::Interrupted,
            "{}",
            dir.display()
        );
        assert!(s.episodes < 400);
        assert_eq!(rows(&dir), s.episodes, "every row on disk is whole");
    }
    // The same sweep again resumes each run alone, to the records of the runs never interrupted.
    let o = sweep(&sw, &[settings, &["--seeds", "0..3", "--vectorise", "3"]].concat());
    assert!(stdout(&o).contains("(3 run now, 0 already finished)"), "{}", stdout(&o));
    for (seed, dir) in run_dirs(&sw).iter().enumerate() {
        assert_eq!(summary(dir).status, pgrad::run::record::RunStatus::Complete);
        let alone = tmp.path().join(format!("alone{seed}"));
        assert!(train_into(&alone, &[settings, &["--seed", &seed.to_string()]].concat())
            .status
            .success());
        assert_eq!(
            episodes_without_wall_clock(dir),
            episodes_without_wall_clock(&alone),
            "seed {seed}"
        );
    }
}
