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

/// What a run folder's TensorBoard log holds, its event files read in name order (as
/// TensorBoard reads them).
#[derive(Debug, Default)]
pub struct Logged {
    pub files: usize,
    /// (step, return, length) of each episode event.
    pub episodes: Vec<(i64, f32, f32)>,
    /// (step, value loss, learning rate) of each update event.
    pub updates: Vec<(i64, f32, f32)>,
    /// The step of every summary, in order.
    pub steps: Vec<i64>,
    /// The config text summaries.
    pub configs: Vec<String>,
}

pub fn tensorboard_log(dir: &Path) -> Logged {
    use pgrad::run::board;
    use pgrad::run::tensorboard::{read_events, Kind, What};
    let files = board::event_files(&dir.join(board::TB_DIR));
    let mut logged = Logged {
        files: files.len(),
        ..Logged::default()
    };
    for path in files {
        for event in read_events(&path).expect("an event file reads back") {
            let Some(What::Summary(s)) = event.what else { continue };
            logged.steps.push(event.step);
            let scalar = |tag: &str| {
                s.value.iter().find(|v| v.tag == tag).map(|v| match &v.kind {
                    Some(Kind::SimpleValue(x)) => *x,
                    other => panic!("{tag} is not a scalar: {other:?}"),
                })
            };
            if let (Some(r), Some(l)) = (scalar(board::RETURN), scalar(board::LENGTH)) {
                logged.episodes.push((event.step, r, l));
            }
            if let (Some(v), Some(lr)) = (scalar(board::TRAIN_VALUE_LOSS), scalar(board::LEARNING_RATE)) {
                logged.updates.push((event.step, v, lr));
            }
            for v in &s.value {
                if let (board::CONFIG, Some(Kind::Tensor(t))) = (v.tag.as_str(), &v.kind) {
                    logged
                        .configs
                        .push(t.string_val.iter().map(|b| String::from_utf8_lossy(b)).collect());
                }
            }
        }
    }
    logged
}

/// A run's TensorBoard log holds each row of its `episodes.csv` (and `updates.csv`) once, in
/// order, at its environment step, as f32; its steps never go back; the config once.
pub fn assert_log_matches_records(dir: &Path) {
    let logged = tensorboard_log(dir);
    let episodes = pgrad::run::record::read_episodes(&dir.join("episodes.csv")).expect("episodes");
    let want: Vec<_> = episodes
        .iter()
        .map(|r| (r.cumulative_steps as i64, r.episode_return as f32, r.length as f32))
        .collect();
    assert_eq!(logged.episodes, want, "{}: episodes", dir.display());
    let updates = pgrad::run::record::read_updates(&dir.join("updates.csv")).unwrap_or_default();
    let want: Vec<_> = updates
        .iter()
        .map(|r| (r.timesteps as i64, r.value_loss as f32, r.learning_rate as f32))
        .collect();
    assert_eq!(logged.updates, want, "{}: updates", dir.display());
    assert!(
        logged.steps.windows(2).all(|w| w[0] <= w[1]),
        "{}: the steps go back",
        dir.display()
    );
    assert_eq!(logged.configs.len(), 1, "{}: the config once", dir.display());
    let config = std::fs::read_to_string(dir.join("config.json")).expect("config");
    let config: serde_json::Value = serde_json::from_str(&config).expect("json");
    let text: String = logged.configs[0].lines().map(|l| l.trim_start()).collect();
    let shown: serde_json::Value = serde_json::from_str(&text).expect("the config text is its JSON");
    assert_eq!(shown, config, "{}: the config text", dir.display());
}
