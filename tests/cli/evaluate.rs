use crate::common::*;
use pgrad::evaluate::{evaluate, EvalOptions};

fn opts(episodes: usize, greedy: bool) -> EvalOptions {
    EvalOptions {
        episodes,
        greedy,
        seed: 0,
        max_steps: None,
        backend: pgrad::backend::Backend::Ndarray,
    }
}

#[test]
fn shipped_cartpole_checkpoint_balances_greedily() {
    let ev = evaluate(&repo("models/cartpole-reinforce-linear.pgrad"), &opts(20, true)).expect("evaluates");
    assert!(ev.mean >= 195.0, "mean {} over 20 greedy episodes", ev.mean);
    assert_eq!(ev.returns.len(), 20);
}

#[test]
fn evaluate_reads_a_run_folder_and_writes_a_csv() {
    let tmp = pgrad::run::fsio::ScratchDir::new().expect("tempdir");
    let dir = tmp.path().join("run");
    assert!(run(&[
        "train",
        "--quiet",
        "--episodes",
        "20",
        "--out",
        dir.to_str().expect("utf-8")
    ])
    .status
    .success());
    let csv = tmp.path().join("eval.csv");
    let o = run(&[
        "evaluate",
        dir.to_str().expect("utf-8"),
        "--episodes",
        "7",
        "--stochastic",
        "--csv",
        csv.to_str().expect("utf-8"),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stdout(&o).contains("7 stochastic episodes on cartpole"),
        "{}",
        stdout(&o)
    );
    let text = std::fs::read_to_string(&csv).expect("csv");
    assert_eq!(text.lines().count(), 8);
    assert!(text.starts_with("episode,return,length\n"));
}

#[test]
fn evaluate_rejects_bad_checkpoints_with_one_line() {
    let tmp = pgrad::run::fsio::ScratchDir::new().expect("tempdir");
    let shipped = std::fs::read(repo("models/cartpole-reinforce-linear.pgrad")).expect("model");
    let write = |name: &str, bytes: &[u8]| {
        let p = tmp.path().join(name);
        std::fs::write(&p, bytes).expect("write");
        p.to_str().expect("utf-8").to_string()
    };
    let mut flipped = shipped.clone();
    let mid = flipped.len() / 2;
    flipped[mid] ^= 1;
    let cases = [
        (
            tmp.path().join("missing.pgrad").to_str().expect("utf-8").to_string(),
            "no checkpoint",
        ),
        (write("empty.pgrad", b""), "not a pgrad checkpoint"),
        (write("config.json", b"{not json"), "not a pgrad checkpoint"),
        (
            write("truncated.pgrad", &shipped[..shipped.len() - 10]),
            "truncated or corrupt",
        ),
        (write("flipped.pgrad", &flipped), "truncated or corrupt"),
        (tmp.path().to_str().expect("utf-8").to_string(), "no checkpoint"),
    ];
    for (path, mentions) in cases {
        assert_input_error(&run(&["evaluate", &path, "--episodes", "2"]), mentions);
    }
    assert_input_error(
        &run(&["evaluate", &write("ok.pgrad", &shipped), "--episodes", "0"]),
        "episodes",
    );
}

#[test]
fn stochastic_evaluation_does_not_depend_on_the_backend_it_loads_on() {
    // π is evaluated from the checkpoint's host copy, as the learners act.
    for model in ["models/acrobot-ac-linear.pgrad", "models/cartpole-reinforce-mlp.pgrad"] {
        let on = |backend| {
            evaluate(
                &repo(model),
                &EvalOptions {
                    backend,
                    ..opts(5, false)
                },
            )
            .expect("evaluates")
            .returns
        };
        assert_eq!(
            on(pgrad::backend::Backend::Ndarray),
            on(pgrad::backend::Backend::Flex),
            "{model}"
        );
    }
}
