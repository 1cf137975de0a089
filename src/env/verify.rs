//! One-step replay of recorded Gymnasium transitions.
//!
//! Each row of the file is the raw state before `action`; pgrad sets its environment to that
//! state, takes the action, and compares the result with the next row of the same episode. One
//! step at a time, so Acrobot's chaos cannot amplify rounding differences.

use super::{Action, ActionSpace, EnvKind};
use std::path::Path;

#[derive(Debug, thiserror::Error)]
pub enum VerifyError {
    #[error("cannot read {path}: {source}")]
    Io { path: String, source: std::io::Error },
    #[error("{path}: {message}")]
    Csv { path: String, message: String },
    #[error("{path}: missing column `{column}` (a {env} file needs: {needed})")]
    MissingColumn {
        path: String,
        column: String,
        env: EnvKind,
        needed: String,
    },
    #[error("{path}: line {line}: column `{column}`: cannot read {value:?} as {expected}")]
    Parse {
        path: String,
        line: u64,
        column: String,
        value: String,
        expected: &'static str,
    },
    #[error("{path}: line {line}: action {action} is not one of {env}'s actions (0..{n})")]
    UnknownAction {
        path: String,
        line: u64,
        action: i64,
        env: EnvKind,
        n: usize,
    },
    #[error("{path}: no transitions (the file has a header but no rows)")]
    Empty { path: String },
}

/// One recorded transition.
#[derive(Clone, Debug)]
pub struct Row {
    pub episode: i64,
    pub t: i64,
    pub state: Vec<f64>,
    pub action: Action,
    pub reward: f64,
    pub terminated: bool,
}

/// The first transition pgrad does not reproduce.
#[derive(Clone, Debug, PartialEq)]
pub struct Mismatch {
    pub episode: i64,
    pub t: i64,
    pub what: String,
}

#[derive(Clone, Debug)]
pub struct Report {
    pub env: EnvKind,
    pub transitions: usize,
    /// Transitions whose successor state was in the file (and so was compared).
    pub state_comparisons: usize,
    /// Largest |pgrad − Gymnasium| per state variable.
    pub max_abs_error: Vec<f64>,
    /// Largest |pgrad − Gymnasium| of a reward.
    pub max_reward_error: f64,
    pub first_mismatch: Option<Mismatch>,
}

impl Report {
    pub fn passed(&self) -> bool {
        self.first_mismatch.is_none()
    }
}

fn required_columns(env: EnvKind) -> Vec<&'static str> {
    let mut cols = vec!["episode", "t"];
    cols.extend_from_slice(env.state_names());
    cols.extend_from_slice(&["action", "reward", "terminated"]);
    cols
}

fn parse_bool(s: &str) -> Option<bool> {
    match s.trim() {
        "0" | "false" | "False" => Some(false),
        "1" | "true" | "True" => Some(true),
        _ => None,
    }
}

/// Read a recorded-transition CSV (header row; extra columns ignored; any column order).
pub fn read_rows(env: EnvKind, path: &Path) -> Result<Vec<Row>, VerifyError> {
    let p = path.display().to_string();
    let file = std::fs::File::open(path).map_err(|source| VerifyError::Io {
        path: p.clone(),
        source,
    })?;
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(true)
        .trim(csv::Trim::All)
        .from_reader(file);
    let csv_err = |e: csv::Error| VerifyError::Csv {
        path: p.clone(),
        message: e.to_string(),
    };
    let headers = reader.headers().map_err(csv_err)?.clone();
    let needed = required_columns(env);
    let index: Vec<usize> = needed
        .iter()
        .map(|c| {
            headers
                .iter()
                .position(|h| h == *c)
                .ok_or_else(|| VerifyError::MissingColumn {
                    path: p.clone(),
                    column: c.to_string(),
                    env,
                    needed: needed.join(","),
                })
        })
        .collect::<Result<_, _>>()?;
    let space = env.action_space();
    let mut rows = Vec::new();
    for record in reader.records() {
        let record = record.map_err(csv_err)?;
        let line = record.position().map_or(0, |pos| pos.line());
        let field = |k: usize| record.get(index[k]).unwrap_or("");
        let bad = |k: usize, expected| VerifyError::Parse {
            path: p.clone(),
            line,
            column: needed[k].to_string(),
            value: field(k).to_string(),
            expected,
        };
        let int = |k: usize| field(k).parse::<i64>().map_err(|_| bad(k, "an integer"));
        let num = |k: usize| field(k).parse::<f64>().map_err(|_| bad(k, "a number"));
        let n_state = env.state_names().len();
        let state = (2..2 + n_state).map(num).collect::<Result<Vec<_>, _>>()?;
        let action = match space {
            ActionSpace::Discrete(n) => {
                let action = int(2 + n_state)?;
                if action < 0 || action as usize >= n {
                    return Err(VerifyError::UnknownAction {
                        path: p.clone(),
                        line,
                        action,
                        env,
                        n,
                    });
                }
                Action::Discrete(action as usize)
            }
            // Gymnasium received a float32; its exact value is in the file.
            ActionSpace::Interval { .. } => Action::Continuous(num(2 + n_state)? as f32),
        };
        let reward = num(3 + n_state)?;
        let terminated = parse_bool(field(4 + n_state)).ok_or_else(|| bad(4 + n_state, "0/1 or true/false"))?;
        rows.push(Row {
            episode: int(0)?,
            t: int(1)?,
            state,
            action,
            reward,
            terminated,
        });
    }
    if rows.is_empty() {
        return Err(VerifyError::Empty { path: p });
    }
    Ok(rows)
}

/// Replay every row one step and compare with the recording.
pub fn replay(env_kind: EnvKind, rows: &[Row], tolerance: f64) -> Report {
    // A cap no recording reaches, so truncation never stands in for the recorded flags.
    let mut env = env_kind.make(usize::MAX);
    let names = env_kind.state_names();
    let mut report = Report {
        env: env_kind,
        transitions: 0,
        state_comparisons: 0,
        max_abs_error: vec![0.0; names.len()],
        max_reward_error: 0.0,
        first_mismatch: None,
    };
    let fail = |report: &mut Report, row: &Row, what: String| {
        if report.first_mismatch.is_none() {
            report.first_mismatch = Some(Mismatch {
                episode: row.episode,
                t: row.t,
                what,
            });
        }
    };
    for (i, row) in rows.iter().enumerate() {
        env.set_state(&row.state);
        let step = env.step(row.action);
        report.transitions += 1;
        // Rewards to the states' tolerance (NaN never matches).
        let reward_error = (step.reward - row.reward).abs();
        report.max_reward_error = report.max_reward_error.max(if reward_error.is_nan() {
            f64::INFINITY
        } else {
            reward_error
        });
        // A NaN error fails too, which `reward_error > tolerance` would let pass.
        #[allow(clippy::neg_cmp_op_on_partial_ord)]
        let failed = !(reward_error <= tolerance);
        if failed {
            fail(
                &mut report,
                row,
                format!("reward {} but Gymnasium gave {}", step.reward, row.reward),
            );
        }
        if step.terminated != row.terminated {
            fail(
                &mut report,
                row,
                format!("terminated={} but Gymnasium gave {}", step.terminated, row.terminated),
            );
        }
        let Some(next) = rows.get(i + 1).filter(|n| n.episode == row.episode && n.t == row.t + 1) else {
            continue;
        };
        report.state_comparisons += 1;
        for (k, (ours, theirs)) in env.state().iter().zip(&next.state).enumerate() {
            let err = (ours - theirs).abs();
            // NaN compares false: count it as the worst possible error.
            let err = if err.is_nan() { f64::INFINITY } else { err };
            report.max_abs_error[k] = report.max_abs_error[k].max(err);
            if err > tolerance {
                fail(
                    &mut report,
                    row,
                    format!(
                        "{} = {ours} but Gymnasium gave {theirs} (|error| {err:.3e} > {tolerance:e})",
                        names[k]
                    ),
                );
            }
        }
    }
    report
}
