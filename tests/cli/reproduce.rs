use crate::common::*;

#[test]
fn reproduce_quick_regenerates_every_table_and_figure() {
    let tmp = pgrad::run::fsio::ScratchDir::new().expect("tempdir");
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
    let (book, study) = (results.join("book"), results.join("study"));
    let read =
        |path: std::path::PathBuf| std::fs::read_to_string(&path).unwrap_or_else(|_| panic!("{}", path.display()));
    for table in [
        "table1",
        "table2",
        "fig03_cartpole_reinforce_mlp",
        "fig08_cartpole_ac",
        "fig11_acrobot_reinforce_mlp",
        "fig14_acrobot_ac",
        "acrobot_presets",
        "acrobot_init_filter",
        "mountaincarcontinuous_preset_gaussian",
        "mountaincarcontinuous_search",
        "pendulum_presets",
        "pendulum_search",
    ] {
        let md = read(book.join(format!("{table}.md")));
        assert!(md.contains("| Mean Sum Rewards"), "{table}: {md}");
    }
    for table in [
        "table1",
        "table2",
        "fig03_cartpole_reinforce_mlp",
        "fig08_cartpole_ac",
        "fig11_acrobot_reinforce_mlp",
        "fig14_acrobot_ac",
    ] {
        let md = read(study.join(format!("{table}.md")));
        assert!(md.contains(", study "), "{table} is not under the profile: {md}");
    }
    // The study's conclusions by `pgrad report`, in both parts: Table 1's best rows and the bias
    // of its selection (confirmed on fresh seeds), linear against network, REINFORCE against
    // actor-critic.
    for dir in [&book, &study] {
        let best = read(dir.join("report_table1_best_rows/report.md"));
        assert!(
            best.contains("## Best of sweep: table1") && best.contains("fresh seeds it scores"),
            "{best}"
        );
        for (report, methods) in [
            ("report_linear_vs_network", "linear,network"),
            ("report_reinforce_vs_actor_critic", "reinforce,actor-critic"),
        ] {
            let poi = read(dir.join(report).join("probability_of_improvement.csv"));
            assert!(
                poi.lines().nth(1).is_some_and(|l| l.starts_with(methods)),
                "{report}: {poi}"
            );
            let scores = read(dir.join(report).join("scores.csv"));
            assert!(
                scores.contains(",cartpole,") && scores.contains(",acrobot,"),
                "{report}"
            );
        }
    }
    // A2C on the zoo's settings: each seed's greedy evaluation, and curves against steps.
    let rollouts = results.join("rollouts");
    for task in ["a2c_cartpole_v1", "a2c_acrobot_v1", "a2c_acrobot_v1_normalize"] {
        let greedy = read(rollouts.join(format!("{task}_greedy.md")));
        assert_eq!(greedy.matches("| at0.0007__aw0.0007__h64x64__s").count(), 2, "{greedy}");
        assert!(read(rollouts.join(format!("{task}.md"))).contains("envs "), "{task}");
        assert!(rollouts.join(format!("{task}.png")).exists(), "{task}");
    }
    // The family on one budget per task: each method's table and greedy evaluations, each task's
    // curves, and the report over the three tasks.
    let family = results.join("family");
    for task in ["cartpole", "acrobot", "mountaincar"] {
        for method in ["reinforce", "ac_traces", "a2c", "ppo"] {
            assert!(
                read(family.join(format!("{task}_{method}.md"))).contains("timesteps "),
                "{task} {method}"
            );
            assert!(
                family.join(format!("{task}_{method}_greedy.md")).exists(),
                "{task} {method}"
            );
        }
        assert!(family.join(format!("{task}.png")).exists(), "{task}");
    }
    let scores = read(family.join("report").join("scores.csv"));
    for method in ["reinforce", "ac-traces", "a2c", "ppo"] {
        for task in ["cartpole", "acrobot", "mountain-car"] {
            assert!(
                scores.contains(&format!("{method},{task},")),
                "{method} on {task}: {scores}"
            );
        }
    }
    // PPO on the zoo's settings, the same way.
    for (task, lr) in [
        ("ppo_cartpole_v1", "0.001"),
        ("ppo_acrobot_v1", "0.0003"),
        ("ppo_mountaincar_v0", "0.0003"),
        ("ppo_pendulum_v1", "0.001"),
    ] {
        let greedy = read(rollouts.join(format!("{task}_greedy.md")));
        let run = format!("| at{lr}__aw{lr}__h64x64__s");
        assert_eq!(greedy.matches(&run).count(), 2, "{greedy}");
        assert!(
            read(rollouts.join(format!("{task}.md"))).contains("n_epochs "),
            "{task}"
        );
        assert!(rollouts.join(format!("{task}.png")).exists(), "{task}");
    }
    // Tables 1 and 2 are the study's full grids, and every one of its numbers has a row beside it.
    for (table, rows) in [("table1", 27), ("table2", 8)] {
        for dir in [&book, &study] {
            assert_eq!(
                read(dir.join(format!("{table}.csv"))).lines().count(),
                rows + 1,
                "{table}"
            );
        }
        let md = read(study.join(format!("{table}_vs_study.md")));
        assert!(
            md.contains(&format!(
                " of the {rows} numbers of {table} lie within 3 standard deviations"
            )),
            "{md}"
        );
    }
    for ablation in [
        "ablation_table1_m5",
        "ablation_table1_m15",
        "ablation_cartpole_reinforce_mlp",
        "ablation_cartpole_ac_mlp",
    ] {
        let md = read(study.join(format!("{ablation}.md")));
        assert!(
            md.contains("| the baseline |") && md.contains("without ") && md.contains("the book"),
            "{ablation}: {md}"
        );
    }
    for fig in 3..=16 {
        for dir in [&book, &study] {
            let found = std::fs::read_dir(dir).expect("dir").any(|e| {
                let n = e.expect("entry").file_name().to_string_lossy().into_owned();
                n.starts_with(&format!("fig{fig:02}")) && n.ends_with(".png")
            });
            assert!(found, "no figure {fig} in {}", dir.display());
        }
    }
    assert!(read(results.join("RUN.md")).contains("wall time"));
}
