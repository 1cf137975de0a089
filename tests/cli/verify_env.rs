use crate::common::*;
use pgrad::env::{verify, EnvKind};

#[test]
fn pgrad_physics_equals_gymnasium_on_recorded_trajectories() {
    for (env, file) in [
        (EnvKind::Cartpole, "tests/data/gym_cartpole_v1.csv"),
        (EnvKind::Acrobot, "tests/data/gym_acrobot_v1.csv"),
        (EnvKind::MountainCar, "tests/data/gym_mountaincar_v0.csv"),
        (
            EnvKind::MountainCarContinuous,
            "tests/data/gym_mountaincarcontinuous_v0.csv",
        ),
        (EnvKind::Pendulum, "tests/data/gym_pendulum_v1.csv"),
    ] {
        let rows = verify::read_rows(env, &repo(file)).expect("readable");
        let report = verify::replay(env, &rows, 1e-9);
        assert!(report.passed(), "{env}: {:?}", report.first_mismatch);
        assert!(report.transitions > 900 && report.state_comparisons > 900);
        // The recordings include terminal transitions, so the terminal test is exercised.
        // Pendulum never terminates; the others' recordings end at their goals too.
        let terminal = rows.iter().filter(|r| r.terminated).count();
        assert!(
            env == EnvKind::Pendulum || terminal >= 2,
            "{env}: too few terminal rows"
        );
        assert!(report.max_reward_error <= 1e-9);
        assert!(report.max_abs_error.iter().all(|&e| e <= 1e-9));
    }
}

#[test]
fn verify_env_command_passes_on_the_committed_files() {
    for (env, file) in [
        ("cartpole", "tests/data/gym_cartpole_v1.csv"),
        ("acrobot", "tests/data/gym_acrobot_v1.csv"),
        ("mountain-car", "tests/data/gym_mountaincar_v0.csv"),
        ("mountain-car-continuous", "tests/data/gym_mountaincarcontinuous_v0.csv"),
        ("pendulum", "tests/data/gym_pendulum_v1.csv"),
    ] {
        let o = run(&["verify-env", "--env", env, repo(file).to_str().expect("utf-8")]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        assert!(stdout(&o).contains("OK"), "{}", stdout(&o));
    }
}

#[test]
fn verify_env_fails_on_a_perturbed_file() {
    let dir = pgrad::run::fsio::ScratchDir::new().expect("tempdir");
    let text = std::fs::read_to_string(repo("tests/data/gym_acrobot_v1.csv")).expect("data");
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    // Nudge theta2 of one mid-episode row by 1e-6: its predecessor's successor no longer matches.
    let mut fields: Vec<String> = lines[40].split(',').map(String::from).collect();
    let t2: f64 = fields[3].parse().expect("number");
    fields[3] = format!("{}", t2 + 1e-6);
    let (episode, t) = (fields[0].clone(), fields[1].parse::<i64>().expect("t") - 1);
    lines[40] = fields.join(",");
    let path = dir.path().join("perturbed.csv");
    std::fs::write(&path, lines.join("\n") + "\n").expect("write");
    let o = run(&["verify-env", "--env", "acrobot", path.to_str().expect("utf-8")]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains(&format!("episode {episode} step {t}")),
        "{}",
        stderr(&o)
    );
    assert!(stderr(&o).contains("theta2"), "{}", stderr(&o));
    // A flipped terminated flag is caught too.
    let text = std::fs::read_to_string(repo("tests/data/gym_cartpole_v1.csv")).expect("data");
    let flipped = text.replacen(",1.0,1\n", ",1.0,0\n", 1);
    std::fs::write(&path, flipped).expect("write");
    let o = run(&["verify-env", "--env", "cartpole", path.to_str().expect("utf-8")]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("terminated"), "{}", stderr(&o));
}

#[test]
fn verify_env_rejects_bad_files_with_one_line() {
    let dir = pgrad::run::fsio::ScratchDir::new().expect("tempdir");
    let write = |name: &str, text: &str| {
        let p = dir.path().join(name);
        std::fs::write(&p, text).expect("write");
        p.to_str().expect("utf-8").to_string()
    };
    let header = "episode,t,x,x_dot,theta,theta_dot,action,reward,terminated\n";
    let cases = [
        (
            dir.path().join("missing.csv").to_str().expect("utf-8").to_string(),
            "cannot read",
        ),
        (write("empty.csv", ""), "missing column"),
        (write("header_only.csv", header), "no transitions"),
        (
            write(
                "wrong_header.csv",
                "episode,t,theta1,theta2,theta1_dot,theta2_dot,action,reward,terminated\n0,0,0,0,0,0,0,-1,0\n",
            ),
            "missing column `x`",
        ),
        (
            write("action7.csv", &format!("{header}0,0,0.01,0.02,0.03,0.04,7,1.0,0\n")),
            "action 7",
        ),
        (
            write("nan_text.csv", &format!("{header}0,0,zero,0.02,0.03,0.04,1,1.0,0\n")),
            "column `x`",
        ),
        (
            write(
                "bad_flag.csv",
                &format!("{header}0,0,0.01,0.02,0.03,0.04,1,1.0,maybe\n"),
            ),
            "terminated",
        ),
        (write("short_row.csv", &format!("{header}0,0,0.01\n")), "fields"),
    ];
    for (path, mentions) in cases {
        let o = run(&["verify-env", "--env", "cartpole", &path]);
        assert_input_error(&o, mentions);
    }
}

#[test]
fn verify_env_accepts_any_column_order_extra_columns_and_word_flags() {
    let dir = pgrad::run::fsio::ScratchDir::new().expect("tempdir");
    let text = std::fs::read_to_string(repo("tests/data/gym_cartpole_v1.csv")).expect("data");
    let mut out = String::new();
    for (i, line) in text.lines().enumerate() {
        let f: Vec<&str> = line.split(',').collect();
        let flag = match (i, f[8]) {
            (0, h) => h.to_string(),
            (_, "1") => "True".into(),
            (_, _) => "false".into(),
        };
        // reversed order of the state columns, the flag first, and an extra column
        out.push_str(&format!(
            "{flag},{},{},{},{},{},{},{},{},{}\n",
            if i == 0 { "note" } else { "x" },
            f[5],
            f[4],
            f[3],
            f[2],
            f[1],
            f[0],
            f[6],
            f[7]
        ));
    }
    let path = dir.path().join("reordered.csv");
    std::fs::write(&path, out).expect("write");
    let o = run(&["verify-env", "--env", "cartpole", path.to_str().expect("utf-8")]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
}
