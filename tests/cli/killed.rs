//! Runs killed outright (SIGKILL: no handler runs, nothing is flushed but what was written)
//! resume from their last periodic checkpoint to the records of runs never killed: a run alone,
//! a vectorised batch, and a sweep worker. The kill points are drawn at random each time; a
//! failure names them.

use crate::common::*;
use pgrad::run::record::RunStatus;
use std::path::Path;
use std::process::{Child, Stdio};
use std::time::{Duration, Instant};

/// A run with per-episode updates of a network, a few seconds long.
const RUN: [&str; 8] = [
    "--param",
    "mlp",
    "--alpha-theta",
    "2^-9",
    "--alpha-w",
    "2^-8",
    "--episodes",
    "120",
];

/// `n` kill points in `lo..hi` (episode rows on disk), from the clock.
fn kill_points(n: usize, lo: usize, hi: usize) -> Vec<usize> {
    let mut x = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(7, |d| d.as_nanos() as u64)
        | 1;
    (0..n)
        .map(|_| {
            // xorshift64
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            lo + (x % (hi - lo) as u64) as usize
        })
        .collect()
}

/// Wait until some run folder under `dirs()` has at least `rows` episode rows, then SIGKILL
/// `pid`.
fn kill_at(pid: u32, rows: usize, dirs: impl Fn() -> Vec<std::path::PathBuf>) {
    let t0 = Instant::now();
    while !dirs().iter().any(|d| episode_rows(d) >= rows) && t0.elapsed() < Duration::from_secs(60) {
        std::thread::sleep(Duration::from_millis(1));
    }
    // SAFETY: kill(2) has no memory effects; the pid is our child, not yet reaped.
    unsafe { libc::kill(pid as i32, libc::SIGKILL) };
}

/// SIGKILL a worker process of the sweep `sweep_pid` while it trains a run of `sweep`, once that
/// run has at least `rows` episode rows. The worker is stopped (SIGSTOP) before its run is
/// checked, so the run it is killed in cannot have finished between the check and the kill.
fn kill_training_worker(sweep_pid: u32, rows: usize, sweep: &Path) {
    let t0 = Instant::now();
    loop {
        assert!(t0.elapsed() < Duration::from_secs(60), "no worker reached {rows} rows");
        for pid in children(sweep_pid) {
            let Some(run) = open_run(pid, sweep) else { continue };
            if episode_rows(&run) < rows {
                continue;
            }
            // SAFETY: kill(2) has no memory effects; pid is a child of our child.
            unsafe { libc::kill(pid as i32, libc::SIGSTOP) };
            let training =
                open_run(pid, sweep).as_ref() == Some(&run) && summary_status(&run) != Some(RunStatus::Complete);
            // SAFETY: as above; SIGKILL ends a stopped process too.
            unsafe { libc::kill(pid as i32, if training { libc::SIGKILL } else { libc::SIGCONT }) };
            if training {
                return;
            }
        }
        std::thread::sleep(Duration::from_millis(1));
    }
}

/// The child processes of `pid` (spawned from its worker threads: each thread lists its own).
fn children(pid: u32) -> Vec<u32> {
    let Ok(tasks) = std::fs::read_dir(format!("/proc/{pid}/task")) else {
        return Vec::new();
    };
    tasks
        .flatten()
        .map(|t| std::fs::read_to_string(t.path().join("children")).unwrap_or_default())
        .flat_map(|kids| {
            kids.split_whitespace()
                .filter_map(|p| p.parse().ok())
                .collect::<Vec<_>>()
        })
        .collect()
}

/// The run folder under `sweep` whose `episodes.csv` process `pid` holds open: the run it trains.
fn open_run(pid: u32, sweep: &Path) -> Option<std::path::PathBuf> {
    // The links name the file's canonical path.
    let sweep = std::fs::canonicalize(sweep).ok()?;
    std::fs::read_dir(format!("/proc/{pid}/fd"))
        .ok()?
        .flatten()
        .filter_map(|fd| std::fs::read_link(fd.path()).ok())
        .find(|target| target.starts_with(&sweep) && target.ends_with("episodes.csv"))
        .and_then(|target| target.parent().map(Path::to_path_buf))
}

/// A run's status, if its summary is readable.
fn summary_status(dir: &Path) -> Option<RunStatus> {
    let text = std::fs::read_to_string(dir.join("summary.json")).ok()?;
    serde_json::from_str::<pgrad::run::record::Summary>(&text)
        .ok()
        .map(|s| s.status)
}

fn reap(mut child: Child) {
    let status = child.wait().expect("wait");
    assert_eq!(
        std::os::unix::process::ExitStatusExt::signal(&status),
        Some(libc::SIGKILL),
        "the child was killed, not finished: {status}"
    );
}

/// What must match between two runs: every episode row but its wall clock, and the summary
/// but its timings.
fn records(dir: &Path) -> (String, String) {
    let s = summary(dir);
    let summary = format!(
        "{:?} {} {} {} {} {:?} {:?} {}",
        s.status,
        s.episodes,
        s.mean_return,
        s.std_return,
        s.last100_mean,
        s.solved_at_episode,
        s.best100_episode,
        s.total_steps
    );
    (episodes_without_wall_clock(dir), summary)
}

/// Train `args` into `dir` with `--checkpoint-every every`, SIGKILL it once `dir` has `at`
/// episode rows, and return its summary and rows then (after checking that it says `running`);
/// then resume it to the end.
fn kill_and_resume(dir: &Path, args: &[&str], every: &str, at: usize) -> (pgrad::run::record::Summary, usize) {
    let child = pgrad()
        .args(["train", "--quiet", "--checkpoint-every", every, "--out"])
        .arg(dir)
        .args(args)
        .stdout(Stdio::null())
        .spawn()
        .expect("spawn");
    kill_at(child.id(), at, || vec![dir.to_path_buf()]);
    reap(child);
    let (killed, rows) = (summary(dir), episode_rows(dir));
    assert_eq!(killed.status, RunStatus::Running, "killed at {at}");
    let o = run(&["train", "--quiet", "--resume", dir.to_str().expect("utf-8")]);
    assert!(o.status.success(), "killed at {at}: {}", stderr(&o));
    (killed, rows)
}

#[test]
fn a_run_killed_by_sigkill_resumes_from_its_last_periodic_checkpoint_exactly() {
    let tmp = pgrad::run::fsio::ScratchDir::new().expect("tempdir");
    let straight = tmp.path().join("straight");
    assert!(train_into(&straight, &RUN).status.success());
    let points = kill_points(3, 3, 110);
    for (i, &at) in points.iter().enumerate() {
        let dir = tmp.path().join(format!("killed{i}"));
        let (killed, rows) = kill_and_resume(&dir, &RUN, "7", at);
        let checkpoint = killed.checkpoint_episode.unwrap_or(0);
        assert!(
            checkpoint <= rows && checkpoint % 7 == 0,
            "killed at {at}: the checkpoint at {checkpoint} is a periodic one before the last row"
        );
        assert_eq!(records(&dir), records(&straight), "killed at {at} (points {points:?})");
        // The episodes re-run after the checkpoint are in the killed session's log already.
        assert_log_matches_records(&dir);
    }
}

/// An A2C run, 8 normalised environments, checkpointed every 2,000 environment steps: killed
/// outright anywhere, it resumes from its last checkpoint (between rollouts, its environments
/// mid-episode) to the episodes, updates and summary of the run never killed.
#[test]
fn a_killed_a2c_run_resumes_from_its_last_periodic_checkpoint_exactly() {
    let a2c = [
        "--algo",
        "a2c",
        "--normalize",
        "--envs",
        "8",
        "--timesteps",
        "60000",
        "--max-steps",
        "500",
    ];
    let updates = |dir: &Path| {
        let rows = pgrad::run::record::read_updates(&dir.join("updates.csv")).expect("updates");
        rows.into_iter()
            .map(|r| format!("{:?}", pgrad::run::record::UpdateRow { wall_seconds: 0.0, ..r }))
            .collect::<Vec<_>>()
    };
    let tmp = pgrad::run::fsio::ScratchDir::new().expect("tempdir");
    let straight = tmp.path().join("straight");
    assert!(train_into(&straight, &a2c).status.success());
    let total = episode_rows(&straight);
    // In its second half, well after its first checkpoints.
    let points = kill_points(2, total / 2, total - 20);
    for (i, &at) in points.iter().enumerate() {
        let dir = tmp.path().join(format!("killed{i}"));
        let (killed, _) = kill_and_resume(&dir, &a2c, "2000", at);
        assert!(
            killed.checkpoint_episode.is_some(),
            "killed at {at}: resumed from a checkpoint"
        );
        assert_eq!(records(&dir), records(&straight), "killed at {at} (points {points:?})");
        assert_eq!(updates(&dir), updates(&straight), "killed at {at} (points {points:?})");
        assert_log_matches_records(&dir);
    }
}

/// Killed after its last episode's checkpoint but before its final summary (the summary still
/// says `running`): resuming trains nothing more and completes it with the same records.
#[test]
fn a_run_killed_while_writing_its_end_completes_on_resume() {
    let tmp = pgrad::run::fsio::ScratchDir::new().expect("tempdir");
    let dir = tmp.path().join("run");
    assert!(train_into(&dir, &RUN).status.success());
    let finished = records(&dir);
    let path = dir.join("summary.json");
    let text = std::fs::read_to_string(&path).expect("summary");
    std::fs::write(&path, text.replace("\"complete\"", "\"running\"")).expect("write");
    assert_eq!(summary(&dir).status, RunStatus::Running);
    let o = run(&["train", "--quiet", "--resume", dir.to_str().expect("utf-8")]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(records(&dir), finished);
}

/// A vectorised batch (in this process) and a sweep worker (a child process) killed by SIGKILL:
/// running the sweep again resumes their runs, and each equals its run alone.
#[test]
fn a_killed_batch_and_a_killed_sweep_worker_resume_when_the_sweep_runs_again() {
    let tmp = pgrad::run::fsio::ScratchDir::new().expect("tempdir");
    let seeds = ["0", "1", "2"];
    let alone: Vec<(String, String)> = seeds
        .iter()
        .map(|s| {
            let dir = tmp.path().join(format!("alone{s}"));
            assert!(train_into(&dir, &[&RUN[..], &["--seed", s]].concat()).status.success());
            records(&dir)
        })
        .collect();
    let points = kill_points(2, 3, 100);
    for (i, (case, jobs, vectorise)) in [("batch", "1", "3"), ("worker", "2", "1")].into_iter().enumerate() {
        let sw = tmp.path().join(format!("sweep-{case}"));
        let sweep: Vec<&str> = [
            &["sweep", "--quiet", "--checkpoint-every", "5", "--seeds", "0..3"][..],
            &[
                "--jobs",
                jobs,
                "--vectorise",
                vectorise,
                "--out",
                sw.to_str().expect("utf-8"),
            ],
            &RUN,
        ]
        .concat();
        let at = points[i];
        let child = pgrad()
            .args(&sweep)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("spawn");
        if jobs == "1" {
            kill_at(child.id(), at, || run_dirs(&sw));
            reap(child);
        } else {
            kill_training_worker(child.id(), at, &sw);
            // The parent reports the worker's runs as failed and finishes the others.
            let out = child.wait_with_output().expect("wait");
            assert!(!out.status.success(), "a sweep whose worker died cannot succeed");
        }
        let killed: Vec<_> = run_dirs(&sw)
            .into_iter()
            .filter(|d| summary(d).status == RunStatus::Running)
            .collect();
        assert!(
            !killed.is_empty(),
            "{}: killed at {at}, some run was left running",
            case
        );
        let o = run(&sweep);
        assert!(o.status.success(), "{}: {}", case, stderr(&o));
        for (seed, expected) in seeds.iter().zip(&alone) {
            let dir = sw
                .join("runs")
                .join(format!("at0.001953125__aw0.00390625__h128__s{seed}"));
            assert_eq!(
                &records(&dir),
                expected,
                "{}: seed {seed}, killed at {at} ({points:?})",
                case
            );
        }
    }
}
