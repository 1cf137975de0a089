use crate::common::*;

#[test]
fn reproduce_quick_regenerates_every_table_and_figure() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let results = tmp.path().join("results");
    let o = std::process::Command::new("bash")
        .arg(repo("scripts/reproduce.sh"))
        .arg("--quick")
        .env("PGRAD", env!("CARGO_BIN_EXE_pgrad"))
        .env("RESULTS_DIR", &results)
        .env("WORK_DIR", tmp.path().join("work"))
        .env("JOBS", "2")
        .output()
        .expect("bash runs");
    assert!(o.status.success(), "{}", stderr(&o));
    for table in [
        "table1",
        "table2",
        "fig03_cartpole_reinforce_mlp",
        "fig08_cartpole_ac",
        "fig11_acrobot_reinforce_mlp",
        "fig14_acrobot_ac",
        "acrobot_presets",
        "acrobot_init_filter",
    ] {
        let md = std::fs::read_to_string(results.join(format!("{table}.md"))).unwrap_or_else(|_| panic!("{table}.md"));
        assert!(md.contains("| Mean Sum Rewards"), "{table}: {md}");
    }
    // Table 1 is the study's full 3 × 3 × 3 grid.
    assert_eq!(
        std::fs::read_to_string(results.join("table1.csv"))
            .expect("csv")
            .lines()
            .count(),
        28
    );
    for fig in 3..=16 {
        let found = std::fs::read_dir(&results).expect("dir").any(|e| {
            let n = e.expect("entry").file_name().to_string_lossy().into_owned();
            n.starts_with(&format!("fig{fig:02}")) && n.ends_with(".png")
        });
        assert!(found, "no figure {fig}");
    }
    assert!(std::fs::read_to_string(results.join("RUN.md"))
        .expect("RUN.md")
        .contains("wall time"));
}
