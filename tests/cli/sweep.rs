use crate::common::*;

fn sweep(out: &std::path::Path, extra: &[&str]) -> std::process::Output {
    let mut args = vec![
        "sweep",
        "--quiet",
        "--episodes",
        "12",
        "--alpha-theta",
        "0.01,2^-6",
        "--seeds",
        "0..2",
        "--out",
        out.to_str().expect("utf-8"),
    ];
    args.extend_from_slice(extra);
    run(&args)
}

#[test]
fn a_run_inside_a_parallel_sweep_equals_the_same_run_alone() {
    let tmp = pgrad::run::fsio::ScratchDir::new().expect("tempdir");
    let sw = tmp.path().join("sweep");
    let o = sweep(
        &sw,
        &[
            "--jobs",
            "2",
            "--algo",
            "actor-critic",
            "--param",
            "mlp",
            "--hidden",
            "16",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(sw.join("table.csv").exists() && sw.join("table.md").exists() && sw.join("sweep.json").exists());
    assert!(
        stdout(&o).contains("4 runs in the table (4 run now, 0 already finished)"),
        "{}",
        stdout(&o)
    );
    let alone = tmp.path().join("alone");
    let o = run(&[
        "train",
        "--quiet",
        "--episodes",
        "12",
        "--algo",
        "actor-critic",
        "--param",
        "mlp",
        "--hidden",
        "16",
        "--alpha-theta",
        "2^-6",
        "--seed",
        "1",
        "--out",
        alone.to_str().expect("utf-8"),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let inside = sw.join("runs").join(format!("at{}__aw0.001__h16__s1", 2f64.powi(-6)));
    assert_eq!(
        episodes_without_wall_clock(&inside),
        episodes_without_wall_clock(&alone)
    );
    // Running the sweep again skips every finished run and leaves its records alone.
    let before = std::fs::read(inside.join("episodes.csv")).expect("csv");
    let o = sweep(
        &sw,
        &[
            "--jobs",
            "2",
            "--algo",
            "actor-critic",
            "--param",
            "mlp",
            "--hidden",
            "16",
        ],
    );
    assert!(stdout(&o).contains("(0 run now, 4 already finished)"), "{}", stdout(&o));
    assert_eq!(before, std::fs::read(inside.join("episodes.csv")).expect("csv"));
    // A different sweep in the same folder is refused.
    assert_input_error(&sweep(&sw, &["--jobs", "2"]), "different sweep");
}

#[test]
fn shards_merge_into_the_table_of_the_whole_sweep() {
    let tmp = pgrad::run::fsio::ScratchDir::new().expect("tempdir");
    let (whole, a, b) = (tmp.path().join("whole"), tmp.path().join("a"), tmp.path().join("b"));
    assert!(sweep(&whole, &["--jobs", "1"]).status.success());
    assert!(sweep(&a, &["--shard", "1/2"]).status.success());
    assert!(sweep(&b, &["--shard", "2/2"]).status.success());
    let count = |d: &std::path::Path| std::fs::read_dir(d.join("runs")).expect("runs").count();
    assert_eq!((count(&a), count(&b)), (2, 2));
    let merged = tmp.path().join("merged");
    let o = run(&[
        "table",
        a.to_str().expect("utf-8"),
        b.to_str().expect("utf-8"),
        "--out",
        merged.to_str().expect("utf-8"),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stdout(&o).contains("4 finished runs in 2 configurations"),
        "{}",
        stdout(&o)
    );
    assert_eq!(
        std::fs::read_to_string(merged.join("table.csv")).expect("t"),
        std::fs::read_to_string(whole.join("table.csv")).expect("t")
    );
}

#[test]
fn bad_sweeps_and_tables_are_one_line_errors() {
    let tmp = pgrad::run::fsio::ScratchDir::new().expect("tempdir");
    let out = tmp.path().join("s");
    let o = out.to_str().expect("utf-8");
    assert_input_error(&run(&["sweep", "--shard", "3/2", "--out", o]), "shard");
    assert_input_error(
        &run(&[
            "sweep",
            "--seeds",
            "0..5000",
            "--alpha-theta",
            "0.1,0.2,0.3",
            "--out",
            o,
        ]),
        "limit of 10000",
    );
    assert_input_error(&run(&["sweep", "--seeds", "4..2", "--out", o]), "empty");
    assert_input_error(&run(&["sweep", "--jobs", "0", "--out", o]), "jobs");
    assert_input_error(&run(&["sweep", "--alpha-w", "0.1,-2", "--out", o]), "alpha-w");
    assert!(!out.exists());
    let grid = tmp.path().join("grid.toml");
    std::fs::write(&grid, "alpha_theta = [0.1]\nlearning_rate = [1]\n").expect("write");
    assert_input_error(
        &run(&["sweep", "--grid", grid.to_str().expect("utf-8"), "--out", o]),
        "learning_rate",
    );
    let empty = tmp.path().join("empty");
    std::fs::create_dir(&empty).expect("dir");
    assert_input_error(&run(&["table", empty.to_str().expect("utf-8")]), "no finished runs");
    assert_input_error(
        &run(&["table", tmp.path().join("nope").to_str().expect("utf-8")]),
        "not a folder",
    );
}

#[test]
fn grid_files_drive_a_sweep() {
    let tmp = pgrad::run::fsio::ScratchDir::new().expect("tempdir");
    let grid = tmp.path().join("grid.json");
    std::fs::write(
        &grid,
        r#"{"alpha_theta": ["2^-7"], "fourier_order": [3, 5], "seeds": "0..1"}"#,
    )
    .expect("write");
    let out = tmp.path().join("s");
    let o = run(&[
        "sweep",
        "--quiet",
        "--episodes",
        "5",
        "--grid",
        grid.to_str().expect("utf-8"),
        "--out",
        out.to_str().expect("utf-8"),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let names: Vec<String> = std::fs::read_dir(out.join("runs"))
        .expect("runs")
        .map(|e| e.expect("e").file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names.len(), 2, "{names:?}");
    assert!(
        names.iter().any(|n| n.starts_with("M3__at0.0078125__aw0.001__s0")),
        "{names:?}"
    );
    let record = std::fs::read_to_string(out.join("sweep.json")).expect("sweep.json");
    assert!(
        record.contains("0.0078125") && record.contains("\"fourier_order\""),
        "{record}"
    );
}

#[test]
fn plots_are_written_as_png_and_svg() {
    let tmp = pgrad::run::fsio::ScratchDir::new().expect("tempdir");
    let sw = tmp.path().join("sweep");
    assert!(sweep(&sw, &[]).status.success());
    for (kind, file) in [("curves", "c.png"), ("exploration", "e.svg"), ("losses", "l.png")] {
        let out = tmp.path().join(file);
        let o = run(&[
            "plot",
            sw.to_str().expect("utf-8"),
            "--kind",
            kind,
            "--smooth",
            "3",
            "--out",
            out.to_str().expect("utf-8"),
        ]);
        assert!(o.status.success(), "{kind}: {}", stderr(&o));
        let bytes = std::fs::read(&out).expect("plot");
        if file.ends_with(".png") {
            assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
            assert!(bytes.len() > 10_000, "{kind}: suspiciously small PNG");
        } else {
            let text = String::from_utf8(bytes).expect("svg text");
            assert!(
                text.contains("<svg") && text.contains("fraction of non-greedy actions"),
                "{kind}"
            );
        }
    }
    assert_input_error(
        &run(&[
            "plot",
            sw.to_str().expect("utf-8"),
            "--out",
            tmp.path().join("x.jpg").to_str().expect("utf-8"),
        ]),
        ".png or .svg",
    );
    // no half-written file is left behind
    assert!(std::fs::read_dir(tmp.path()).expect("dir").all(|e| !e
        .expect("e")
        .file_name()
        .to_string_lossy()
        .contains(".tmp")));
}

/// The scheduler variables of `--shard auto` that a test sets or clears.
const SCHEDULER_VARS: [&str; 8] = [
    "SLURM_ARRAY_TASK_ID",
    "SLURM_ARRAY_TASK_MIN",
    "SLURM_ARRAY_TASK_MAX",
    "SLURM_ARRAY_TASK_COUNT",
    "SLURM_ARRAY_TASK_STEP",
    "JOB_COMPLETION_INDEX",
    "PGRAD_SHARDS",
    "PGRAD_SHARD",
];

/// `pgrad ARGS` with exactly the scheduler variables `vars` set.
fn with_scheduler(args: &[&str], vars: &[(&str, &str)]) -> std::process::Command {
    let mut cmd = pgrad();
    cmd.args(args);
    for v in SCHEDULER_VARS {
        cmd.env_remove(v);
    }
    cmd.envs(vars.iter().copied());
    cmd
}

/// Three shards of one sweep, started at once as separate processes into one shared folder,
/// each finding its K/N its own way (a Slurm array from 1, a Kubernetes Indexed Job, the generic
/// variable): the folder's table equals one process's sweep of the whole grid.
#[test]
fn three_concurrent_shards_into_one_folder_give_the_table_of_one_machine() {
    let tmp = pgrad::run::fsio::ScratchDir::new().expect("tempdir");
    let (whole, shared) = (tmp.path().join("whole"), tmp.path().join("shared"));
    let grid = [
        "sweep",
        "--quiet",
        "--episodes",
        "40",
        "--alpha-theta",
        "0.01,0.02,2^-6",
        "--alpha-w",
        "0.001,0.01",
        "--seeds",
        "0..2",
        "--jobs",
        "1",
    ];
    let o = run(&[&grid[..], &["--out", whole.to_str().expect("utf-8")]].concat());
    assert!(o.status.success(), "{}", stderr(&o));
    let shard_args: Vec<&str> = [
        &grid[..],
        &["--out", shared.to_str().expect("utf-8"), "--shard", "auto"],
    ]
    .concat();
    let schedulers: [&[(&str, &str)]; 3] = [
        &[
            ("SLURM_ARRAY_TASK_ID", "1"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
            ("SLURM_ARRAY_TASK_MAX", "3"),
        ],
        &[("JOB_COMPLETION_INDEX", "1"), ("PGRAD_SHARDS", "3")],
        &[("PGRAD_SHARD", "3/3")],
    ];
    let children: Vec<_> = schedulers
        .iter()
        .map(|vars| {
            with_scheduler(&shard_args, vars)
                .stdout(std::process::Stdio::null())
                .stderr(std::process::Stdio::piped())
                .spawn()
                .expect("spawn")
        })
        .collect();
    let mut logs = Vec::new();
    for child in children {
        let out = child.wait_with_output().expect("wait");
        let log = String::from_utf8_lossy(&out.stderr).into_owned();
        assert!(out.status.success(), "{log}");
        logs.push(log);
    }
    for (k, log) in logs.iter().enumerate() {
        assert!(log.contains(&format!("sweep: shard {}/3 (", k + 1)), "{log}");
        let record = std::fs::read_to_string(shared.join("shards").join(format!("{}-of-3.json", k + 1)))
            .expect("each shard records itself");
        assert!(record.contains(&format!("\"shard\": \"{}/3\"", k + 1)), "{record}");
    }
    assert_eq!(run_dirs(&shared).len(), 12, "the three slices cover the grid");
    let record = std::fs::read_to_string(shared.join("sweep.json")).expect("sweep.json");
    assert!(record.contains("\"shards\": 3"), "{record}");
    let merged = tmp.path().join("merged");
    let o = run(&[
        "table",
        shared.to_str().expect("utf-8"),
        "--out",
        merged.to_str().expect("utf-8"),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        std::fs::read_to_string(merged.join("table.md")).expect("table"),
        std::fs::read_to_string(whole.join("table.md")).expect("table")
    );
    // A shard of another grid, or of another split of this one, is refused.
    let other: Vec<&str> = shard_args
        .iter()
        .map(|a| if *a == "0.01,0.02,2^-6" { "0.01,0.02" } else { a })
        .collect();
    let o = with_scheduler(&other, &[("PGRAD_SHARD", "1/3")])
        .output()
        .expect("runs");
    assert_input_error(&o, "different sweep");
    let o = with_scheduler(&shard_args, &[("PGRAD_SHARD", "1/4")])
        .output()
        .expect("runs");
    assert_input_error(&o, "split into 3 shards");
}

/// `--shard auto` with no scheduler's variables, or garbled ones, is one line and no work.
#[test]
fn shard_auto_without_a_scheduler_is_an_error_never_the_whole_grid() {
    let tmp = pgrad::run::fsio::ScratchDir::new().expect("tempdir");
    let out = tmp.path().join("s");
    let o = out.to_str().expect("utf-8");
    let auto = ["sweep", "--episodes", "3", "--out", o, "--shard", "auto"];
    let cases: [(&[(&str, &str)], &str); 4] = [
        (&[], "no scheduler"),
        (&[("SLURM_ARRAY_TASK_ID", "2")], "SLURM_ARRAY_TASK_MIN"),
        (&[("JOB_COMPLETION_INDEX", "0")], "--shards"),
        (&[("PGRAD_SHARD", "two/3")], "PGRAD_SHARD"),
    ];
    for (vars, mentions) in cases {
        let result = with_scheduler(&auto, vars).output().expect("runs");
        assert_input_error(&result, mentions);
        assert!(!out.exists(), "nothing is written: {vars:?}");
    }
    assert_input_error(
        &with_scheduler(&["sweep", "--out", o, "--shards", "3"], &[])
            .output()
            .expect("runs"),
        "--shards",
    );
}
