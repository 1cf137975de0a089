//! `pgrad report`: the files other tools read, reproducibility by seed, and one-line errors on
//! bad input.

use crate::common::*;
use std::path::Path;

/// A sweep of `seeds` seeds of 8 episodes into `out`, with extra flags.
fn seeds(out: &Path, seeds: &str, extra: &[&str]) {
    let mut args = vec!["sweep", "--quiet", "--episodes", "8", "--seeds", seeds, "--out"];
    let out = out.to_str().expect("utf-8");
    args.push(out);
    args.extend_from_slice(extra);
    let o = run(&args);
    assert!(o.status.success(), "{}", stderr(&o));
}

fn method(name: &str, dirs: &[&Path]) -> String {
    let dirs: Vec<&str> = dirs.iter().map(|d| d.to_str().expect("utf-8")).collect();
    format!("{name}={}", dirs.join(","))
}

#[test]
fn a_report_writes_its_files_with_their_columns_and_repeats_by_seed() {
    let tmp = pgrad::run::fsio::ScratchDir::new().expect("tempdir");
    let t = tmp.path();
    let (lin, mlp, alin, amlp) = (t.join("lin"), t.join("mlp"), t.join("alin"), t.join("amlp"));
    seeds(&lin, "0..4", &[]);
    seeds(
        &mlp,
        "0..4",
        &["--param", "mlp", "--alpha-theta", "2^-8", "--alpha-w", "2^-8"],
    );
    seeds(&alin, "0..4", &["--env", "acrobot", "--max-steps", "200"]);
    seeds(
        &amlp,
        "0..4",
        &["--env", "acrobot", "--max-steps", "200", "--param", "mlp"],
    );
    let (linear, network) = (method("linear", &[&lin, &alin]), method("mlp", &[&mlp, &amlp]));
    let report = |out: &Path, seed: &str| {
        let o = run(&[
            "report",
            "--method",
            &linear,
            "--method",
            &network,
            "--reps",
            "2000",
            "--seed",
            seed,
            "--out",
            out.to_str().expect("utf-8"),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        assert!(stdout(&o).contains("P(linear > mlp) = "), "{}", stdout(&o));
    };
    let (a, b, c) = (t.join("a"), t.join("b"), t.join("c"));
    report(&a, "0");
    report(&b, "0");
    report(&c, "1");
    let heads = [
        ("scores.csv", "method,task,run,seed,score,normalized", 16),
        ("aggregates.csv", "method,metric,estimate,lower,upper", 8),
        ("probability_of_improvement.csv", "x,y,estimate,lower,upper", 2),
        (
            "performance_profile.csv",
            "method,kind,tau,fraction,lower,upper",
            2 * 2 * 51,
        ),
        ("sample_efficiency.csv", "method,x,iqm,lower,upper", 2 * 8),
        ("tolerance.csv", "method,task,n,lower,upper", 4),
        ("welch.csv", "task,x,y,mean_x,mean_y,t,dof,p,seeds_needed", 2),
    ];
    for (file, head, rows) in heads {
        let text = std::fs::read_to_string(a.join(file)).expect(file);
        let mut lines = text.lines();
        assert_eq!(lines.next(), Some(head), "{file}");
        assert_eq!(lines.count(), rows, "{file}");
        assert_eq!(
            text,
            std::fs::read_to_string(b.join(file)).expect(file),
            "{file}: same seed"
        );
    }
    let aggregates = |d: &Path| std::fs::read_to_string(d.join("aggregates.csv")).expect("aggregates");
    let bootstrapped = |d: &Path| -> String {
        ["aggregates.csv", "performance_profile.csv", "sample_efficiency.csv"]
            .map(|f| std::fs::read_to_string(d.join(f)).expect(f))
            .concat()
    };
    assert_ne!(
        bootstrapped(&a),
        bootstrapped(&c),
        "another bootstrap seed moves the intervals"
    );
    assert!(!bootstrapped(&a).contains("NaN"));
    // The point estimates do not depend on the bootstrap: IQM, median, mean and gap agree.
    let estimates = |d: &Path| -> Vec<String> {
        aggregates(d)
            .lines()
            .skip(1)
            .map(|l| l.split(',').take(3).collect::<Vec<_>>().join(","))
            .collect()
    };
    assert_eq!(estimates(&a), estimates(&c));
    // P(Y > X) = 1 − P(X > Y).
    let poi = std::fs::read_to_string(a.join("probability_of_improvement.csv")).expect("poi");
    let p: Vec<f64> = poi
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(2).expect("estimate").parse().expect("number"))
        .collect();
    assert!((p[0] + p[1] - 1.0).abs() < 1e-12, "{p:?}");
    for f in [
        "report.md",
        "report.json",
        "aggregates.png",
        "performance_profile.png",
        "probability_of_improvement.png",
        "sample_efficiency.png",
    ] {
        assert!(a.join(f).exists(), "{f}");
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(a.join("report.json")).expect("json")).expect("parses");
    assert_eq!(json["options"]["reps"], 2000);
    assert_eq!(json["anchors"][0]["task"], "cartpole");

    // The other scores, a normalisation file, and curves over environment steps.
    let anchors = t.join("anchors.csv");
    std::fs::write(&anchors, "task,low,high\ncartpole,0,200\nacrobot,-200,0\n").expect("write");
    let other = |out: &Path, extra: &[&str]| -> String {
        let mut args = vec![
            "report", "--method", &linear, "--method", &network, "--reps", "200", "--out",
        ];
        args.push(out.to_str().expect("utf-8"));
        args.extend_from_slice(extra);
        let o = run(&args);
        assert!(o.status.success(), "{extra:?}: {}", stderr(&o));
        std::fs::read_to_string(out.join("scores.csv")).expect("scores")
    };
    let column = |csv: &str, i: usize| -> Vec<f64> {
        csv.lines()
            .skip(1)
            .map(|l| l.split(',').nth(i).expect("column").parse().expect("number"))
            .collect()
    };
    let mean_scores = column(
        &other(&t.join("d"), &["--normalize", anchors.to_str().expect("utf-8")]),
        4,
    );
    let file_scores = std::fs::read_to_string(t.join("d/scores.csv")).expect("scores");
    for line in file_scores.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let (score, normalized): (f64, f64) = (f[4].parse().expect("score"), f[5].parse().expect("normalized"));
        let expected = if f[1] == "cartpole" {
            score / 200.0
        } else {
            (score + 200.0) / 200.0
        };
        assert!((normalized - expected).abs() < 1e-12, "{line}");
    }
    let eval = other(&t.join("e"), &["--score", "eval", "--eval-episodes", "3"]);
    assert_eq!(column(&eval, 4).len(), mean_scores.len());
    assert_ne!(column(&eval, 4), mean_scores, "an evaluation is not the training mean");
    assert_eq!(eval, other(&t.join("e2"), &["--score", "eval", "--eval-episodes", "3"]));
    // 8-episode runs have no best checkpoint (it is written from 100 episodes on).
    let best = run(&[
        "report",
        "--method",
        &linear,
        "--score",
        "eval",
        "--checkpoint",
        "best",
        "--out",
        t.join("f").to_str().expect("utf-8"),
    ]);
    assert_input_error(&best, "once it has 100 episodes");
    other(&t.join("s"), &["--x", "steps", "--points", "5"]);
    let curve = std::fs::read_to_string(t.join("s/sample_efficiency.csv")).expect("curve");
    let xs: Vec<u64> = curve
        .lines()
        .skip(1)
        .take(5)
        .map(|l| l.split(',').nth(1).expect("x").parse().expect("x"))
        .collect();
    assert!(xs.windows(2).all(|w| w[0] < w[1]) && xs[4] > 100, "steps: {xs:?}");
}

fn report_of(t: &Path, methods: &[String]) -> std::process::Output {
    let mut args = vec!["report".to_string(), "--reps".into(), "200".into(), "--out".into()];
    args.push(t.join("out").to_str().expect("utf-8").into());
    for m in methods {
        args.push("--method".into());
        args.push(m.clone());
    }
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    run(&args)
}

#[test]
fn bad_input_to_a_report_is_a_one_line_error() {
    let tmp = pgrad::run::fsio::ScratchDir::new().expect("tempdir");
    let t = tmp.path();
    let (two, other, acrobot, one, empty) = (
        t.join("two"),
        t.join("other"),
        t.join("acrobot"),
        t.join("one"),
        t.join("empty"),
    );
    seeds(&two, "0..2", &[]);
    seeds(&other, "0..2", &["--alpha-theta", "0.02"]);
    seeds(&acrobot, "0..2", &["--env", "acrobot", "--max-steps", "100"]);
    // Acrobot at cap 100: a random policy scores −100, and so does the solved threshold.
    assert_input_error(&report_of(t, &[method("a", &[&acrobot])]), "cannot be normalised");
    seeds(&one, "0", &[]);
    std::fs::create_dir(&empty).expect("mkdir");
    let report = |methods: &[String]| report_of(t, methods);
    assert_input_error(&report(&[]), "at least one --method");
    assert_input_error(&report(&[method("a", &[&empty])]), "no finished runs");
    assert_input_error(&report(&[method("a", &[&one])]), "at least 2 seeds");
    assert_input_error(&report(&[method("a", &[&two, &other])]), "α_θ 0.01 vs 0.02");
    assert_input_error(
        &report(&[method("a", &[&two]), method("b", &[&acrobot])]),
        "different tasks",
    );
    assert_input_error(&report(&[method("a", &[&two]), method("a", &[&other])]), "given twice");
    assert_input_error(&run(&["report", "--method", "nameless"]), "NAME=DIR");
    // A score that is not finite (a summary whose mean return is null).
    let runs = run_dirs(&two);
    let summary = runs[0].join("summary.json");
    let text = std::fs::read_to_string(&summary).expect("summary");
    let mut json: serde_json::Value = serde_json::from_str(&text).expect("json");
    json["mean_return"] = serde_json::Value::Null;
    std::fs::write(&summary, json.to_string()).expect("write");
    assert_input_error(&report(&[method("a", &[&two])]), "not finite");
}

/// A report says where its statistics mean little (fewer than 5 runs of a method on a task, a
/// single task) at the top of report.md, in report.json and on stderr, and not where they are
/// enough; it records each method's resolved settings and embeds its figures.
#[test]
fn a_report_warns_of_too_few_runs_and_stands_on_its_own() {
    let tmp = pgrad::run::fsio::ScratchDir::new().expect("tempdir");
    let t = tmp.path();
    let (few, many, acro) = (t.join("few"), t.join("many"), t.join("acro"));
    seeds(&few, "0..3", &[]);
    seeds(&many, "0..5", &["--alpha-theta", "0.02"]);
    seeds(&acro, "0..5", &["--env", "acrobot", "--max-steps", "200"]);
    let out = t.join("r1");
    let o = report_of(&out, &[method("few", &[&few]), method("many", &[&many])]);
    assert!(o.status.success(), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(
        err.contains("warning: few has 3 runs on cartpole") && !err.contains("many has"),
        "{err}"
    );
    assert!(err.contains("warning: one task"), "{err}");
    // report_of writes into the folder's out/.
    let out = out.join("out");
    let md = std::fs::read_to_string(out.join("report.md")).expect("report.md");
    assert!(
        md.starts_with("# Report\n\n> **Warning:** few has 3 runs on cartpole"),
        "{md}"
    );
    assert!(
        md.contains("  - cartpole: cartpole, reinforce, policy linear, value linear, M 15, α_θ 0.02"),
        "{md}"
    );
    assert!(md.contains("![aggregates](aggregates.png)"), "{md}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).expect("json")).expect("reads");
    assert_eq!(json["warnings"].as_array().map(Vec::len), Some(2));
    assert_eq!(json["methods"][1]["tasks"][0]["config"]["alpha_theta"], 0.02);
    // Five runs on each of two tasks: nothing to warn of.
    let both = method("many", &[&many, &acro]);
    let o = report_of(&t.join("r2"), &[both.clone(), both.replace("many=", "again=")]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!stderr(&o).contains("warning"), "{}", stderr(&o));
}
