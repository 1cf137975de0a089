//! The methods a report compares, from their run folders: a method's tasks are the environments
//! of its runs, and its runs on a task must differ in their seed alone.

use crate::bail_usage;
use crate::choices::Choices;
use crate::config::{RunConfig, SETTINGS};
use crate::env::EnvKind;
use crate::run::record::read_episodes;
use crate::stats::group_by;
use crate::table::{collect_runs, RunResult};
use anyhow::{Context, Result};
use std::path::{Path, PathBuf};

/// One run of a method on a task.
#[derive(Clone, Debug)]
pub struct Run {
    pub dir: PathBuf,
    pub seed: u64,
    /// The run's score (`--score`), in the task's units.
    pub score: f64,
    /// Every training episode's return and the environment steps after it.
    pub returns: Vec<f64>,
    pub cumulative_steps: Vec<u64>,
}

/// A method's runs on one task.
#[derive(Clone, Debug)]
pub struct Task {
    pub env: EnvKind,
    /// What the runs share (the config with seed 0).
    pub config: RunConfig,
    pub runs: Vec<Run>,
}

/// A method: a name and its runs, task by task (in pgrad's order of environments).
#[derive(Clone, Debug)]
pub struct Method {
    pub name: String,
    pub tasks: Vec<Task>,
    /// Run folders found that had not finished (left out).
    pub unfinished: Vec<PathBuf>,
}

/// `NAME=DIR[,DIR…]`.
pub fn parse_method(s: &str) -> Result<(String, Vec<PathBuf>), String> {
    let (name, dirs) = s
        .split_once('=')
        .ok_or_else(|| format!("a method is NAME=DIR[,DIR…], got {s:?}"))?;
    let name = name.trim();
    if name.is_empty() || name.contains(',') {
        return Err(format!("a method needs a name without commas, got {s:?}"));
    }
    let dirs: Vec<PathBuf> = dirs.split(',').filter(|d| !d.is_empty()).map(PathBuf::from).collect();
    if dirs.is_empty() {
        return Err(format!("method {name} names no folder"));
    }
    Ok((name.to_string(), dirs))
}

/// What sets `b`'s config apart from `a`'s, by the settings tables and legends show.
fn differences(a: &RunConfig, b: &RunConfig) -> String {
    let named: Vec<String> = SETTINGS
        .iter()
        .filter_map(|s| {
            let (x, y) = ((s.shown)(a), (s.shown)(b));
            let label = s.name();
            (x != y).then(|| {
                let show = |v: Option<String>| v.unwrap_or_else(|| "–".into());
                format!("{label} {} vs {}", show(x), show(y)).trim().to_string()
            })
        })
        .collect();
    if named.is_empty() {
        "their configs".into()
    } else {
        named.join(", ")
    }
}

/// The method `name` from the runs in `dirs`, each scored by `score`.
pub fn gather(name: &str, dirs: &[PathBuf], score: &mut dyn FnMut(&RunResult) -> Result<f64>) -> Result<Method> {
    let (runs, unfinished) = collect_runs(dirs).with_context(|| crate::error::Usage(format!("method {name}")))?;
    let mut tasks = Vec::new();
    for (env, group) in group_by(runs, |r| r.config.env) {
        let first = group[0].config.without_seed();
        if let Some(other) = group.iter().find(|r| r.config.without_seed() != first) {
            bail_usage!(
                "method {name} on {env}: {} and {} differ in more than their seed ({}); give each configuration as its own method",
                group[0].dir.display(),
                other.dir.display(),
                differences(&group[0].config, &other.config)
            );
        }
        if group.len() < 2 {
            bail_usage!(
                "method {name} has 1 run on {env} ({}): a report needs at least 2 seeds per method and task",
                group[0].dir.display()
            );
        }
        let mut seen = Vec::new();
        let mut task_runs = Vec::new();
        for r in &group {
            if seen.contains(&r.config.seed) {
                bail_usage!(
                    "method {name} holds seed {} on {env} twice ({})",
                    r.config.seed,
                    r.dir.display()
                );
            }
            seen.push(r.config.seed);
            let s = score(r)?;
            if !s.is_finite() {
                bail_usage!("method {name}: the score of {} is not finite ({s})", r.dir.display());
            }
            let rows = read_episodes(&r.dir.join(crate::run::EPISODES_FILE))
                .with_context(|| format!("cannot read the episodes of {}", r.dir.display()))?;
            task_runs.push(Run {
                dir: r.dir.clone(),
                seed: r.config.seed,
                score: s,
                returns: rows.iter().map(|row| row.episode_return).collect(),
                cumulative_steps: rows.iter().map(|row| row.cumulative_steps).collect(),
            });
        }
        tasks.push(Task {
            env,
            config: first,
            runs: task_runs,
        });
    }
    tasks.sort_by_key(|t| EnvKind::ALL.iter().position(|e| *e == t.env));
    Ok(Method {
        name: name.to_string(),
        tasks,
        unfinished,
    })
}

/// Every method must be on the same tasks for the comparisons across methods.
pub fn check_same_tasks(methods: &[Method]) -> Result<()> {
    let tasks = |m: &Method| m.tasks.iter().map(|t| t.env.name()).collect::<Vec<_>>();
    if let Some(other) = methods.iter().find(|m| tasks(m) != tasks(&methods[0])) {
        bail_usage!(
            "methods {} and {} are on different tasks ({} vs {}): comparisons need every method on the same tasks",
            methods[0].name,
            other.name,
            tasks(&methods[0]).join(", "),
            tasks(other).join(", ")
        );
    }
    Ok(())
}

/// A run folder's name, for `scores.csv`.
pub fn run_name(dir: &Path) -> String {
    dir.file_name()
        .map_or_else(|| dir.display().to_string(), |n| n.to_string_lossy().into_owned())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn methods_parse_as_name_and_folders() {
        assert_eq!(
            parse_method("linear=a,b/c"),
            Ok(("linear".into(), vec![PathBuf::from("a"), PathBuf::from("b/c")]))
        );
        for bad in ["linear", "=a", "x=", "a,b=c"] {
            assert!(parse_method(bad).is_err(), "{bad}");
        }
    }
}
