//! `pgrad`: parse and dispatch. Errors become one line on stderr and a non-zero exit code:
//! 2 for bad input, 1 for a check that ran and failed.

mod cli;

use anyhow::{bail, Context, Result};
use clap::Parser;
use cli::{Cli, Command, EvaluateArgs, TrainArgs, VerifyArgs};
use pgrad::env::verify;
use pgrad::evaluate::{evaluate, EvalOptions};
use pgrad::run::fsio::write_atomic;
use pgrad::train::{describe, train, Reporting};
use std::path::PathBuf;
use std::process::ExitCode;

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        // --help and --version print in full; usage errors become one line.
        Err(e) if !e.use_stderr() => e.exit(),
        Err(e) => {
            eprintln!("{}", first_paragraph(&e.to_string()));
            return ExitCode::from(2);
        }
    };
    let result = match cli.command {
        Command::Train(args) => cmd_train(&args),
        Command::Evaluate(args) => cmd_evaluate(&args),
        Command::VerifyEnv(args) => cmd_verify(&args),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {}", one_line(&e));
            ExitCode::from(2)
        }
    }
}

/// The text before the first blank line, as one line (clap adds usage and tips after it).
fn first_paragraph(text: &str) -> String {
    let para: Vec<&str> = text
        .lines()
        .take_while(|l| !l.trim().is_empty())
        .map(str::trim)
        .collect();
    para.join(" ")
}

/// "outer context: inner cause: root cause", without repeating a cause the context already says.
fn one_line(e: &anyhow::Error) -> String {
    let mut parts: Vec<String> = Vec::new();
    for cause in e.chain() {
        let s = cause.to_string();
        if !parts.iter().any(|p| p.contains(&s)) {
            parts.push(s);
        }
    }
    parts.join(": ").replace('\n', " ")
}

fn cmd_train(args: &TrainArgs) -> Result<ExitCode> {
    let cfg = args.config();
    cfg.validate()?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("runs").join(cfg.default_run_name()));
    let summary = train(&cfg, &out, args.force, Reporting { quiet: args.quiet })?;
    println!("{}", describe(&summary, &out));
    Ok(ExitCode::SUCCESS)
}

fn cmd_evaluate(args: &EvaluateArgs) -> Result<ExitCode> {
    if args.episodes == 0 {
        bail!("--episodes must be at least 1");
    }
    let opts = EvalOptions {
        episodes: args.episodes,
        greedy: !args.stochastic,
        seed: args.seed,
        max_steps: args.max_steps,
        backend: args.backend,
    };
    let ev = evaluate(&args.path, &opts)?;
    if let Some(csv_path) = &args.csv {
        let mut text = String::from("episode,return,length\n");
        for (i, (r, l)) in ev.returns.iter().zip(&ev.lengths).enumerate() {
            text.push_str(&format!("{},{r},{l}\n", i + 1));
        }
        write_atomic(csv_path, text.as_bytes())
            .with_context(|| format!("cannot write {}", csv_path.display()))?;
    }
    println!(
        "{}: {} {} episodes on {} (cap {}): return {:.2} ± {:.2}; {} (threshold {})",
        ev.checkpoint.display(),
        args.episodes,
        if opts.greedy { "greedy" } else { "stochastic" },
        ev.env,
        ev.max_steps,
        ev.mean,
        ev.std,
        if ev.solved() { "solved" } else { "not solved" },
        ev.solved_threshold
    );
    Ok(ExitCode::SUCCESS)
}

fn cmd_verify(args: &VerifyArgs) -> Result<ExitCode> {
    if !(args.tolerance >= 0.0) {
        bail!("--tolerance must be a number ≥ 0");
    }
    let rows = verify::read_rows(args.env, &args.file)?;
    let report = verify::replay(args.env, &rows, args.tolerance);
    let names = args.env.state_names();
    let errors: Vec<String> = names
        .iter()
        .zip(&report.max_abs_error)
        .map(|(n, e)| format!("{n} {e:.3e}"))
        .collect();
    println!(
        "{}: {} transitions replayed ({} successor states compared); largest |error|: {}",
        args.file.display(),
        report.transitions,
        report.state_comparisons,
        errors.join(", ")
    );
    match &report.first_mismatch {
        None => {
            println!(
                "OK: every state within {:e}, every reward and terminated flag equal",
                args.tolerance
            );
            Ok(ExitCode::SUCCESS)
        }
        Some(m) => {
            eprintln!("MISMATCH at episode {} step {}: {}", m.episode, m.t, m.what);
            Ok(ExitCode::from(1))
        }
    }
}
