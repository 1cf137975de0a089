//! `pgrad`: parse and dispatch. Errors become one line on stderr and an exit code (the README's
//! table): 0 done, 1 the work failed (an I/O error, a failed run, a failed check), 2 bad input or
//! configuration (nothing was done), 130 interrupted.

/// mimalloc: every update makes many small allocations (Burn's per-op bookkeeping, ndarray's
/// per-matrix views in a batched product), which it serves faster than glibc's malloc
/// (BENCHMARKS.md), and no result changes.
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

use anyhow::{Context, Result};
use clap::Parser;
use pgrad::bail_usage;
mod cli;

use cli::{
    BenchArgs, Cli, Command, EvaluateArgs, PlotArgs, RenderArgs, ReportArgs, SweepArgs, TableArgs, TrainArgs,
    VerifyArgs,
};
use pgrad::config::ConfigError;
use pgrad::env::verify;
use pgrad::error::{usage, Usage};
use pgrad::evaluate::{evaluate, EvalOptions};
use pgrad::run::checkpoint::CheckpointError;
use pgrad::run::fsio::write_atomic;
use pgrad::sweep::ShardArg;
use pgrad::train::{describe, train, Session};
use pgrad::{plot, sweep, table};
use std::path::PathBuf;
use std::process::ExitCode;

fn main() -> ExitCode {
    tune_the_process();
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        // --help and --version print in full; usage errors become one line.
        Err(e) if !e.use_stderr() => e.exit(),
        Err(e) => {
            eprintln!("{}", usage_line(&e.to_string()));
            return ExitCode::from(2);
        }
    };
    let result = match cli.command {
        Command::Train(args) => cmd_train(&args),
        Command::Sweep(args) => cmd_sweep(&args),
        Command::Table(args) => cmd_table(&args),
        Command::Plot(args) => cmd_plot(&args),
        Command::Evaluate(args) => cmd_evaluate(&args),
        Command::Report(args) => cmd_report(&args),
        Command::Render(args) => cmd_render(&args),
        Command::VerifyEnv(args) => cmd_verify(&args),
        Command::Bench(args) => cmd_bench(&args),
        Command::SweepWorker => pgrad::sweep::worker::serve().map(|()| ExitCode::SUCCESS),
        Command::Kernel => {
            println!("{}", pgrad::backend::cpu_kernel());
            Ok(ExitCode::SUCCESS)
        }
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {}", one_line(&e));
            ExitCode::from(if is_usage(&e) { 2 } else { 1 })
        }
    }
}

/// matrixmultiply splits a product over every physical core, so on two cores each of an update's
/// products woke a second thread and waited for it (in `sched_yield` and futex wake-ups), and a sweep's
/// `--jobs` already fills the cores. One thread changes no bit of any result (each output element
/// is computed the same way); `MATMUL_NUM_THREADS` overrides.
/// Measured in BENCHMARKS.md ("Matrix-product threads").
fn tune_the_process() {
    if std::env::var_os("MATMUL_NUM_THREADS").is_none() {
        // Read once, at the first product; no other thread exists yet.
        std::env::set_var("MATMUL_NUM_THREADS", "1");
    }
}

/// Bad input or configuration, as the library's error types say it: a [`Usage`] error, a config
/// out of range, a file given to replay or evaluate that is not what it should be. Anything else
/// (I/O, a run that failed) is a failure of the work.
fn is_usage(e: &anyhow::Error) -> bool {
    fn has<T: std::error::Error + Send + Sync + 'static>(e: &anyhow::Error) -> Option<&T> {
        e.downcast_ref::<T>()
            .or_else(|| e.chain().find_map(|c| c.downcast_ref::<T>()))
    }
    has::<Usage>(e).is_some()
        || has::<ConfigError>(e).is_some()
        || has::<verify::VerifyError>(e).is_some()
        || has::<CheckpointError>(e).is_some_and(|c| !matches!(c, CheckpointError::Io { .. }))
}

/// clap's error as one line: the text before its first blank line, and its tips ("a similar
/// argument exists: '--timesteps'"); the usage it adds after them is left out.
fn usage_line(text: &str) -> String {
    let head: Vec<&str> = text
        .lines()
        .take_while(|l| !l.trim().is_empty())
        .map(str::trim)
        .collect();
    let tips: Vec<&str> = text.lines().map(str::trim).filter(|l| l.starts_with("tip:")).collect();
    match tips.is_empty() {
        true => head.join(" "),
        false => format!("{} ({})", head.join(" "), tips.join("; ")),
    }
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

/// 130 (128 + SIGINT) when Ctrl-C or SIGTERM stopped the work, as shells expect.
fn exit_code() -> ExitCode {
    if pgrad::stop::requested() {
        ExitCode::from(130)
    } else {
        ExitCode::SUCCESS
    }
}

fn cmd_train(args: &TrainArgs) -> Result<ExitCode> {
    let session = Session {
        quiet: args.settings.quiet,
        pause_after: args.pause_after,
        outputs: args.outputs.outputs(),
    };
    pgrad::stop::install_handler();
    let (summary, out) = match &args.resume {
        Some(dir) => (pgrad::train::resume(dir, session)?, dir.clone()),
        None => {
            args.settings.check().map_err(usage)?;
            let cfg = args.config()?;
            // Only a budget the user gave: the default's overrun is SB3's own (100352 for 100000).
            let given = args.settings.train.timesteps.is_some();
            if let (Some((asked, taken)), Some(r), true) = (cfg.rollout_overrun(), cfg.rollout(), given) {
                eprintln!(
                    "note: --timesteps {asked} takes {taken} steps: a rollout is n_steps × envs = {} × {} steps, and the last one is finished",
                    r.n_steps, r.envs
                );
            }
            let out = args
                .out
                .clone()
                .unwrap_or_else(|| PathBuf::from("runs").join(cfg.default_run_name()));
            (train(&cfg, &out, args.force, session)?, out)
        }
    };
    println!("{}", describe(&summary, &pgrad::run::read_config(&out)?, &out));
    if summary.status == pgrad::run::record::RunStatus::Interrupted {
        return Ok(ExitCode::from(130));
    }
    Ok(exit_code())
}

fn cmd_sweep(args: &SweepArgs) -> Result<ExitCode> {
    args.settings.check().map_err(usage)?;
    let file = args.grid.as_deref().map(sweep::read_grid).transpose()?;
    let sweep = args.sweep(file)?;
    let out = args.out.clone().unwrap_or_else(|| sweep.default_folder());
    let jobs = args
        .jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let shard = match (args.shard, args.shards) {
        (None, Some(_)) => bail_usage!("--shards goes with --shard auto"),
        (None, None) => None,
        (Some(ShardArg::Fixed(s)), shards) => {
            if let Some(n) = shards.filter(|&n| n != s.n) {
                bail_usage!("--shards {n} disagrees with --shard {s}");
            }
            Some((s, format!("--shard {s}")))
        }
        (Some(ShardArg::Auto), shards) => {
            Some(sweep::from_scheduler(|name| std::env::var(name).ok(), shards).map_err(usage)?)
        }
    };
    pgrad::stop::install_handler();
    let outputs = args.outputs.outputs();
    let outcome = sweep::run_sweep(&sweep, &out, jobs, shard, args.vectorise, args.settings.quiet, outputs)?;
    let stopped = pgrad::stop::requested();
    let (runs, unfinished) = match table::collect_runs(std::slice::from_ref(&out)) {
        Ok(found) => found,
        // Interrupted before any run finished: nothing to tabulate yet, and that is no error.
        Err(_) if stopped => {
            println!("interrupted before any run finished: run the same sweep again to resume it");
            return Ok(exit_code());
        }
        Err(_) if !outcome.failed.is_empty() => return Err(runs_failed(&outcome.failed)),
        Err(e) => return Err(e),
    };
    let rows = table::aggregate(&runs);
    table::write_tables(&rows, &out)?;
    println!("{}", table::markdown(&rows));
    println!(
        "{} runs in the table ({} run now, {} already finished); table.csv and table.md in {}",
        runs.len(),
        outcome.ran,
        outcome.skipped,
        out.display()
    );
    if !unfinished.is_empty() {
        println!(
            "{} unfinished run folders left out (another shard may still be running them)",
            unfinished.len()
        );
    }
    if !outcome.failed.is_empty() {
        return Err(runs_failed(&outcome.failed));
    }
    if pgrad::stop::requested() {
        println!("interrupted: run the same sweep again to resume it");
        return Ok(exit_code());
    }
    if let (Some(k), Some(best)) = (args.confirm, rows.first()) {
        confirm(&sweep, best, k, &out, jobs, args, outputs)?;
    }
    Ok(exit_code())
}

/// `--confirm K`: the sweep's selected configuration (the best mean return) on K fresh seeds,
/// beside the sweep's own score of it; the gap is the best-of-sweep bias.
fn confirm(
    sweep: &pgrad::sweep::Sweep,
    best: &table::TableRow,
    k: usize,
    out: &std::path::Path,
    jobs: usize,
    args: &SweepArgs,
    outputs: pgrad::run::Outputs,
) -> Result<()> {
    let fresh = sweep.confirmation(&best.config, k);
    let folder = out.join(pgrad::sweep::CONFIRM_FOLDER);
    sweep::run_sweep(
        &fresh,
        &folder,
        jobs,
        None,
        args.vectorise,
        args.settings.quiet,
        outputs,
    )?;
    if pgrad::stop::requested() {
        println!("interrupted: run the same sweep again to finish its confirmation");
        return Ok(());
    }
    let (runs, _) = table::collect_runs(std::slice::from_ref(&folder))?;
    let rows = table::aggregate(&runs);
    table::write_tables(&rows, &folder)?;
    if let Some(confirmed) = rows.first() {
        println!(
            "selected {}: mean return {:.2} over the sweep's {} seeds, {:.2} over {} fresh seeds (in {}): best-of-sweep bias {:+.2} (the sweep's score minus the fresh one)",
            pgrad::config::run_name(&best.config).rsplit_once("__s").map_or("", |(head, _)| head),
            best.mean_return,
            best.seeds,
            confirmed.mean_return,
            confirmed.seeds,
            folder.display(),
            best.mean_return - confirmed.mean_return
        );
    }
    Ok(())
}

/// A sweep's runs that failed: a failure of the work (exit 1), not of its input.
fn runs_failed(failed: &[(PathBuf, String)]) -> anyhow::Error {
    anyhow::anyhow!(
        "{} runs failed, first: {}: {}",
        failed.len(),
        failed[0].0.display(),
        failed[0].1
    )
}

fn cmd_table(args: &TableArgs) -> Result<ExitCode> {
    let (runs, unfinished) = table::collect_runs(&args.dirs)?;
    let rows = table::aggregate(&runs);
    // A reference or baseline that cannot be read or matched is an error before anything is
    // written.
    let extras = pgrad::compare::Extras::new(&rows, args.reference.as_deref(), args.baseline.as_deref())?;
    if let Some(out) = &args.out {
        std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
        table::write_tables(&rows, out)?;
        extras.write(out)?;
    }
    println!("{}", table::markdown(&rows));
    extras.print();
    println!("{} finished runs in {} configurations", runs.len(), rows.len());
    if !unfinished.is_empty() {
        println!("{} unfinished run folders left out", unfinished.len());
    }
    Ok(ExitCode::SUCCESS)
}

fn cmd_plot(args: &PlotArgs) -> Result<ExitCode> {
    let groups = plot::load_groups(&args.dirs)?;
    let opts = plot::PlotOptions {
        kind: args.kind,
        x: args.x,
        smooth: args.smooth,
        band: args.band,
        title: args.title.clone(),
        hlines: args.hline.clone(),
    };
    plot::plot(&groups, &opts, &args.out)?;
    println!(
        "{}: {} configurations, {} runs",
        args.out.display(),
        groups.len(),
        groups.iter().map(|g| g.runs.len()).sum::<usize>()
    );
    Ok(ExitCode::SUCCESS)
}

fn cmd_evaluate(args: &EvaluateArgs) -> Result<ExitCode> {
    let opts = EvalOptions {
        episodes: args.episodes,
        greedy: !args.stochastic,
        seed: args.seed,
        max_steps: args.max_steps,
        backend: args.backend,
    };
    let ev = evaluate(&args.path, &opts)?;
    if let Some(csv_path) = &args.csv {
        ev.write_csv(csv_path)?;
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

fn cmd_report(args: &ReportArgs) -> Result<ExitCode> {
    if args.normalization_table {
        print!("{}", pgrad::report::normalize::markdown_table());
        return Ok(ExitCode::SUCCESS);
    }
    let options = args.options();
    let report = pgrad::report::report(&options)?;
    let out = args.out.clone().unwrap_or_else(|| {
        let names: Vec<&str> = options.methods.iter().map(|(n, _)| n.as_str()).collect();
        PathBuf::from("reports").join(names.join("__"))
    });
    for warning in report.warnings() {
        eprintln!("warning: {warning}");
    }
    pgrad::report::write_report(&report, &out)?;
    for a in report.aggregates.iter().filter(|a| a.metric == "iqm") {
        println!("{}: IQM {:.3} [{:.3}, {:.3}]", a.method, a.estimate, a.lower, a.upper);
    }
    for p in &report.improvement {
        if report.methods.iter().position(|m| m.name == p.x) < report.methods.iter().position(|m| m.name == p.y) {
            println!(
                "P({} > {}) = {:.3} [{:.3}, {:.3}]",
                p.x, p.y, p.estimate, p.lower, p.upper
            );
        }
    }
    println!("report.md, CSVs and figures in {}", out.display());
    Ok(ExitCode::SUCCESS)
}

fn cmd_render(args: &RenderArgs) -> Result<ExitCode> {
    let opts = pgrad::render::RenderOptions {
        greedy: !args.stochastic,
        seed: args.seed,
        max_steps: args.max_steps,
        backend: args.backend,
    };
    let ep = pgrad::render::record_episode(&args.path, &opts)?;
    let frames = pgrad::render::render(&ep, &args.out, args.fps)?;
    if let Some(csv_path) = &args.csv {
        write_atomic(csv_path, pgrad::render::episode_csv(&ep).as_bytes())
            .with_context(|| format!("cannot write {}", csv_path.display()))?;
    }
    println!(
        "{}: {} frames of one {} episode on {} ({} steps, return {:.2}, {})",
        args.out.display(),
        frames,
        if opts.greedy { "greedy" } else { "stochastic" },
        ep.env,
        ep.actions.len(),
        ep.rewards.iter().sum::<f64>(),
        if ep.terminated { "terminated" } else { "truncated" }
    );
    Ok(ExitCode::SUCCESS)
}

fn cmd_bench(args: &BenchArgs) -> Result<ExitCode> {
    if args.backend.is_empty() {
        bail_usage!("--backend needs at least one backend");
    }
    let solo = if args.suite.contains(&cli::Suite::Solo) {
        pgrad::bench::bench(args.episodes, args.repeats, &args.backend, !args.json)?
    } else {
        Vec::new()
    };
    let vectorised = if args.suite.contains(&cli::Suite::Vectorised) {
        pgrad::bench::bench_vectorised(args.episodes, args.repeats, args.seeds, &args.backend, !args.json)?
    } else {
        Vec::new()
    };
    if args.json {
        let all = serde_json::json!({ "solo": solo, "vectorised": vectorised });
        println!("{}", serde_json::to_string_pretty(&all)?);
    } else {
        if !solo.is_empty() {
            println!("{}", pgrad::bench::markdown(&solo));
        }
        if !vectorised.is_empty() {
            println!("{}", pgrad::bench::markdown_vectorised(&vectorised));
        }
    }
    Ok(ExitCode::SUCCESS)
}

fn cmd_verify(args: &VerifyArgs) -> Result<ExitCode> {
    let env = args.env.env;
    let rows = verify::read_rows(env, &args.file)?;
    let report = verify::replay(env, &rows, args.tolerance);
    let names = env.state_names();
    let errors: Vec<String> = names
        .iter()
        .zip(&report.max_abs_error)
        .map(|(n, e)| format!("{n} {e:.3e}"))
        .chain(std::iter::once(format!("reward {:.3e}", report.max_reward_error)))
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
                "OK: every state and reward within {:e}, every terminated flag equal",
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
