use std::path::{Path, PathBuf};
use std::process::{Command, Output};

pub fn pgrad() -> Command {
    Command::new(env!("CARGO_BIN_EXE_pgrad"))
}

pub fn repo(path: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(path)
}

pub fn run(args: &[&str]) -> Output {
    pgrad().args(args).output().expect("pgrad runs")
}

pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Bad input: exit code 2, exactly one line on stderr naming the problem, no panic or backtrace.
pub fn assert_input_error(o: &Output, mentions: &str) {
    assert_one_line_error(o, 2, mentions);
}

/// A failure of the work (I/O, a failed run): exit code 1, one line on stderr naming it, no panic.
pub fn assert_failure(o: &Output, mentions: &str) {
    assert_one_line_error(o, 1, mentions);
}

fn assert_one_line_error(o: &Output, code: i32, mentions: &str) {
    let err = stderr(o);
    assert_eq!(
        o.status.code(),
        Some(code),
        "expected exit {code}, got {:?}; stderr: {err}",
        o.status.code()
    );
    assert!(
        !err.contains("panicked") && !err.contains("backtrace") && !err.contains("RUST_BACKTRACE"),
        "panic: {err}"
    );
    let lines: Vec<&str> = err.lines().filter(|l| !l.trim().is_empty()).collect();
    assert_eq!(lines.len(), 1, "not one line: {err}");
    assert!(
        err.to_lowercase().contains(&mentions.to_lowercase()),
        "stderr does not mention {mentions:?}: {err}"
    );
}

/// episodes.csv without its wall-clock column.
pub fn episodes_without_wall_clock(dir: &Path) -> String {
    csv_without_wall_clock(&dir.join("episodes.csv"))
}

/// A record file (`episodes.csv`, `updates.csv`) without its last column, the wall clock.
pub fn csv_without_wall_clock(path: &Path) -> String {
    let text = std::fs::read_to_string(path).expect("a record file");
    text.lines()
        .map(|l| l.rsplit_once(',').map_or(l, |(head, _)| head).to_string())
        .collect::<Vec<_>>()
        .join("\n")
}

/// `pgrad train --quiet --out DIR EXTRA…`.
pub fn train_into(dir: &Path, extra: &[&str]) -> Output {
    let mut args = vec!["train", "--quiet", "--out", dir.to_str().expect("utf-8")];
    args.extend_from_slice(extra);
    run(&args)
}

/// A run folder's summary.json.
pub fn summary(dir: &Path) -> pgrad::run::record::Summary {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).expect("summary")).expect("summary parses")
}

/// The run folders of a sweep folder, sorted (none while it has no `runs/` yet).
pub fn run_dirs(sweep: &Path) -> Vec<PathBuf> {
    let mut dirs: Vec<_> = std::fs::read_dir(sweep.join("runs"))
        .map(|d| d.map(|e| e.expect("entry").path()).collect())
        .unwrap_or_default();
    dirs.sort();
    dirs
}

/// Whole rows in a run folder's `episodes.csv` so far (0 before it exists).
pub fn episode_rows(dir: &Path) -> usize {
    std::fs::read_to_string(dir.join("episodes.csv")).map_or(0, |t| t.lines().count().saturating_sub(1))
}
