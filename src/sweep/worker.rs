//! Sweep work items in child processes (the hidden `pgrad sweep-worker` command).
//!
//! The parent writes one [`Order`] as JSON to a child's stdin; the child runs it exactly as the
//! parent would ([`crate::sweep::execute`], so the run folders are the same bits) and prints one
//! `Outcome` line per run. Children get their own process group, so a terminal's Ctrl-C
//! reaches only the parent, which forwards SIGINT once to each child: each finishes its episode,
//! writes its checkpoint and reports itself interrupted, as a run in a thread would.

use super::{execute, Work};
use crate::config::RunConfig;
use crate::run::record::Summary;
use crate::run::Outputs;
use anyhow::{anyhow, Context, Result};
use serde::{Deserialize, Serialize};
use std::io::{Read, Write};
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Mutex;
use std::time::Duration;

/// One work item of a sweep in `out`.
#[derive(Serialize, Deserialize)]
pub struct Order {
    pub out: PathBuf,
    pub work: Work,
    pub outputs: Outputs,
}

/// What became of one run of an order.
#[derive(Serialize, Deserialize)]
struct Outcome {
    config: RunConfig,
    summary: Option<Summary>,
    error: Option<String>,
}

/// `pgrad sweep-worker`: run the order on stdin, report on stdout.
pub fn serve() -> Result<()> {
    let mut text = String::new();
    std::io::stdin()
        .read_to_string(&mut text)
        .context("sweep-worker: cannot read its order")?;
    let order: Order = serde_json::from_str(&text).context("sweep-worker: not a work order")?;
    crate::stop::install_handler();
    let mut stdout = std::io::stdout().lock();
    for (config, result) in execute(&order.work, &order.out, order.outputs) {
        let (summary, error) = match result {
            Ok(s) => (Some(s), None),
            Err(e) => (None, Some(format!("{e:#}"))),
        };
        let line = serde_json::to_string(&Outcome { config, summary, error })?;
        writeln!(stdout, "{line}")?;
    }
    Ok(())
}

fn configs(item: &Work) -> Vec<RunConfig> {
    match item {
        Work::Solo(cfg) | Work::Resume(cfg) => vec![cfg.clone()],
        Work::Batch(cfgs) => cfgs.clone(),
    }
}

/// The running children of one sweep, so that a stop request reaches each of them.
#[derive(Default)]
pub struct Children {
    /// (pid, SIGINT already forwarded)
    pids: Mutex<Vec<(u32, bool)>>,
    closed: AtomicBool,
}

impl Children {
    /// Run `item` in a child process: each of its runs and what became of it.
    pub fn run(&self, item: &Work, out: &Path, outputs: Outputs) -> Vec<(RunConfig, Result<Summary>)> {
        match self.try_run(item, out, outputs) {
            Ok(results) => results,
            Err(e) => configs(item).into_iter().map(|c| (c, Err(anyhow!("{e:#}")))).collect(),
        }
    }

    fn try_run(&self, item: &Work, out: &Path, outputs: Outputs) -> Result<Vec<(RunConfig, Result<Summary>)>> {
        let exe = std::env::current_exe().context("cannot find the pgrad executable for a sweep worker")?;
        let order = serde_json::to_string(&Order {
            out: out.to_path_buf(),
            work: item.clone(),
            outputs,
        })?;
        let mut child = Command::new(exe)
            .arg("sweep-worker")
            .process_group(0)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .context("cannot start a sweep worker")?;
        let pid = child.id();
        self.pids.lock().expect("lock").push((pid, false));
        let written = child.stdin.take().expect("piped").write_all(order.as_bytes());
        let mut text = String::new();
        let read = child.stdout.take().expect("piped").read_to_string(&mut text);
        // Unregistered before it is reaped, so its pid can never be signalled after reuse.
        self.pids.lock().expect("lock").retain(|(p, _)| *p != pid);
        let status = child.wait().context("lost a sweep worker")?;
        written.context("cannot send a sweep worker its order")?;
        read.context("cannot read a sweep worker's report")?;
        let mut results = Vec::new();
        for line in text.lines() {
            let o: Outcome = serde_json::from_str(line).context("a sweep worker's report is garbled")?;
            let result = match o.summary {
                Some(s) => Ok(s),
                None => Err(anyhow!(o.error.unwrap_or_else(|| "no summary".into()))),
            };
            results.push((o.config, result));
        }
        for cfg in configs(item) {
            if !results.iter().any(|(c, _)| *c == cfg) {
                results.push((
                    cfg,
                    Err(anyhow!("its sweep worker stopped ({status}) before reporting it")),
                ));
            }
        }
        Ok(results)
    }

    /// Until [`Children::close`]: once this process is asked to stop, send SIGINT to every
    /// child, once each (also to children started after the request).
    pub fn forward_stop(&self) {
        while !self.closed.load(Ordering::SeqCst) {
            if crate::stop::requested() {
                for (pid, sent) in self.pids.lock().expect("lock").iter_mut() {
                    if !*sent {
                        // SAFETY: kill(2) has no memory effects; the pid is a child not yet reaped.
                        unsafe { libc::kill(*pid as libc::pid_t, libc::SIGINT) };
                        *sent = true;
                    }
                }
            }
            std::thread::sleep(Duration::from_millis(10));
        }
    }

    pub fn close(&self) {
        self.closed.store(true, Ordering::SeqCst);
    }
}
