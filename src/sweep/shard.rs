//! Shards of a sweep: `--shard K/N`, or `--shard auto` from a scheduler's own variables.
//!
//! Run i of the grid (in its fixed order) belongs to shard (i mod N) + 1, so the shards are
//! disjoint and together cover the grid, whichever machines run them.

use serde::{Deserialize, Serialize};

/// The K-th (1-based) of N slices.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    pub k: usize,
    pub n: usize,
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.k, self.n)
    }
}

/// What `--shard` was given.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ShardArg {
    Fixed(Shard),
    /// Read the scheduler's variables ([`from_scheduler`]).
    Auto,
}

pub fn parse_shard(s: &str) -> Result<Shard, String> {
    let (k, n) = s
        .split_once('/')
        .ok_or_else(|| format!("cannot read shard {s:?}: use K/N, e.g. 2/4"))?;
    let (k, n): (usize, usize) = (
        k.trim()
            .parse()
            .map_err(|_| format!("cannot read shard {s:?}: K must be an integer"))?,
        n.trim()
            .parse()
            .map_err(|_| format!("cannot read shard {s:?}: N must be an integer"))?,
    );
    if n == 0 || k == 0 || k > n {
        return Err(format!("shard {s:?}: need 1 ≤ K ≤ N"));
    }
    Ok(Shard { k, n })
}

/// `--shard K/N` or `--shard auto`.
pub fn parse_shard_arg(s: &str) -> Result<ShardArg, String> {
    if s.trim() == "auto" {
        Ok(ShardArg::Auto)
    } else {
        parse_shard(s).map(ShardArg::Fixed)
    }
}

/// The shard a scheduler's task is, from its environment (`var` reads one variable), and the
/// variables it came from, for the log and the shard's record:
/// - a Slurm job array: `SLURM_ARRAY_TASK_ID`, its `SLURM_ARRAY_TASK_MIN` and either
///   `SLURM_ARRAY_TASK_COUNT` or `SLURM_ARRAY_TASK_MAX` (with `SLURM_ARRAY_TASK_STEP`, default
///   1), so `--array=0-7`, `--array=1-8` and `--array=10-24:2` all work; an array of uneven ids
///   (`--array=1,3,7`) is refused, as its task index cannot be known;
/// - a Kubernetes Indexed Job: `JOB_COMPLETION_INDEX` (0-based), the count from `shards`
///   (`--shards N`) or `PGRAD_SHARDS`;
/// - otherwise `PGRAD_SHARD=K/N`.
///
/// `shards`, where given, must agree with the scheduler's count.
pub fn from_scheduler(var: impl Fn(&str) -> Option<String>, shards: Option<usize>) -> Result<(Shard, String), String> {
    let int = |name: &str| -> Result<Option<i64>, String> {
        match var(name) {
            None => Ok(None),
            Some(v) => v
                .trim()
                .parse::<i64>()
                .map(Some)
                .map_err(|_| format!("--shard auto: {name}={v:?} is not an integer")),
        }
    };
    let agree = |shard: Shard, source: String| -> Result<(Shard, String), String> {
        match shards {
            Some(n) if n != shard.n => Err(format!(
                "--shard auto: --shards {n} disagrees with the {} shards of {source}",
                shard.n
            )),
            _ => Ok((shard, source)),
        }
    };
    if let Some(id) = int("SLURM_ARRAY_TASK_ID")? {
        let min = int("SLURM_ARRAY_TASK_MIN")?
            .ok_or("--shard auto: SLURM_ARRAY_TASK_ID is set but SLURM_ARRAY_TASK_MIN is not")?;
        let step = int("SLURM_ARRAY_TASK_STEP")?.unwrap_or(1);
        if step < 1 {
            return Err(format!("--shard auto: SLURM_ARRAY_TASK_STEP={step} must be at least 1"));
        }
        let (count, max) = (int("SLURM_ARRAY_TASK_COUNT")?, int("SLURM_ARRAY_TASK_MAX")?);
        let span = max.map(|max| (max - min) / step + 1);
        let count = match (count, span) {
            (Some(c), Some(s)) if c != s => {
                return Err(format!(
                    "--shard auto: the Slurm array's {c} tasks are not evenly spaced from {min} to {} (give --array=A-B or A-B:S)",
                    max.unwrap_or(min)
                ))
            }
            (Some(c), _) => c,
            (None, Some(s)) => s,
            (None, None) => {
                return Err(
                    "--shard auto: SLURM_ARRAY_TASK_ID is set but neither SLURM_ARRAY_TASK_COUNT nor SLURM_ARRAY_TASK_MAX is"
                        .into(),
                )
            }
        };
        let offset = id - min;
        if count < 1 || offset < 0 || offset % step != 0 || offset / step >= count {
            return Err(format!(
                "--shard auto: SLURM_ARRAY_TASK_ID={id} is not a task of the array from {min} in steps of {step} with {count} tasks"
            ));
        }
        let shard = Shard {
            k: (offset / step) as usize + 1,
            n: count as usize,
        };
        let source = format!("SLURM_ARRAY_TASK_ID={id} of the array from {min}, step {step}, {count} tasks");
        return agree(shard, source);
    }
    if let Some(index) = int("JOB_COMPLETION_INDEX")? {
        let from_env = int("PGRAD_SHARDS")?;
        let n = match (shards, from_env) {
            (Some(n), Some(e)) if n as i64 != e => {
                return Err(format!("--shard auto: --shards {n} disagrees with PGRAD_SHARDS={e}"))
            }
            (Some(n), _) => n as i64,
            (None, Some(e)) => e,
            (None, None) => {
                return Err(
                    "--shard auto: JOB_COMPLETION_INDEX is set but the number of shards is not: give --shards N or PGRAD_SHARDS"
                        .into(),
                )
            }
        };
        if n < 1 || index < 0 || index >= n {
            return Err(format!(
                "--shard auto: JOB_COMPLETION_INDEX={index} is not an index of {n} completions (0 … {})",
                n - 1
            ));
        }
        let shard = Shard {
            k: index as usize + 1,
            n: n as usize,
        };
        return agree(shard, format!("JOB_COMPLETION_INDEX={index} of {n} completions"));
    }
    if let Some(v) = var("PGRAD_SHARD") {
        let shard = parse_shard(&v).map_err(|e| format!("--shard auto: PGRAD_SHARD: {e}"))?;
        return agree(shard, format!("PGRAD_SHARD={v}"));
    }
    Err("--shard auto found no scheduler's task: set SLURM_ARRAY_TASK_ID (a Slurm job array), JOB_COMPLETION_INDEX (a Kubernetes Indexed Job) or PGRAD_SHARD=K/N".into())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn env<'a>(vars: &'a [(&'a str, &'a str)]) -> impl Fn(&str) -> Option<String> + 'a {
        move |name| vars.iter().find(|(k, _)| *k == name).map(|(_, v)| v.to_string())
    }

    fn shard(vars: &[(&str, &str)], shards: Option<usize>) -> Result<Shard, String> {
        from_scheduler(env(vars), shards).map(|(s, _)| s)
    }

    #[test]
    fn slurm_arrays_from_any_base_and_step() {
        let task = |id, min, count| {
            shard(
                &[
                    ("SLURM_ARRAY_TASK_ID", id),
                    ("SLURM_ARRAY_TASK_MIN", min),
                    ("SLURM_ARRAY_TASK_COUNT", count),
                ],
                None,
            )
        };
        // --array=0-7: task 0 is shard 1, task 7 shard 8.
        assert_eq!(task("0", "0", "8"), Ok(Shard { k: 1, n: 8 }));
        assert_eq!(task("7", "0", "8"), Ok(Shard { k: 8, n: 8 }));
        // --array=1-8: the same shards.
        assert_eq!(task("1", "1", "8"), Ok(Shard { k: 1, n: 8 }));
        assert_eq!(task("8", "1", "8"), Ok(Shard { k: 8, n: 8 }));
        // --array=100-103
        assert_eq!(task("102", "100", "4"), Ok(Shard { k: 3, n: 4 }));
        // MAX instead of COUNT, and a step: --array=10-24:2 is 10, 12, …, 24.
        let stepped = |id| {
            shard(
                &[
                    ("SLURM_ARRAY_TASK_ID", id),
                    ("SLURM_ARRAY_TASK_MIN", "10"),
                    ("SLURM_ARRAY_TASK_MAX", "24"),
                    ("SLURM_ARRAY_TASK_STEP", "2"),
                ],
                None,
            )
        };
        assert_eq!(stepped("10"), Ok(Shard { k: 1, n: 8 }));
        assert_eq!(stepped("24"), Ok(Shard { k: 8, n: 8 }));
        assert!(stepped("11").is_err(), "not a task of the stepped array");
        // An id outside the array, or past its end.
        assert!(task("0", "1", "8").is_err());
        assert!(task("9", "1", "8").is_err());
        // Uneven ids (--array=1,3,7): COUNT 3 but MAX − MIN + 1 = 7.
        let uneven = shard(
            &[
                ("SLURM_ARRAY_TASK_ID", "3"),
                ("SLURM_ARRAY_TASK_MIN", "1"),
                ("SLURM_ARRAY_TASK_MAX", "7"),
                ("SLURM_ARRAY_TASK_COUNT", "3"),
            ],
            None,
        );
        assert!(uneven.is_err_and(|e| e.contains("evenly spaced")));
        // Missing or garbled values.
        assert!(shard(&[("SLURM_ARRAY_TASK_ID", "3")], None).is_err_and(|e| e.contains("SLURM_ARRAY_TASK_MIN")));
        assert!(
            shard(&[("SLURM_ARRAY_TASK_ID", "3"), ("SLURM_ARRAY_TASK_MIN", "0")], None)
                .is_err_and(|e| e.contains("SLURM_ARRAY_TASK_COUNT"))
        );
        assert!(task("three", "0", "8").is_err_and(|e| e.contains("not an integer")));
        // --shards must agree with the array.
        assert!(shard(
            &[
                ("SLURM_ARRAY_TASK_ID", "0"),
                ("SLURM_ARRAY_TASK_MIN", "0"),
                ("SLURM_ARRAY_TASK_COUNT", "8")
            ],
            Some(4)
        )
        .is_err());
    }

    #[test]
    fn kubernetes_indexed_jobs_take_their_count_from_a_flag_or_a_variable() {
        assert_eq!(
            shard(&[("JOB_COMPLETION_INDEX", "0")], Some(3)),
            Ok(Shard { k: 1, n: 3 })
        );
        assert_eq!(
            shard(&[("JOB_COMPLETION_INDEX", "2"), ("PGRAD_SHARDS", "3")], None),
            Ok(Shard { k: 3, n: 3 })
        );
        assert!(
            shard(&[("JOB_COMPLETION_INDEX", "3")], Some(3)).is_err(),
            "0-based: 3 of 3 is past the end"
        );
        assert!(shard(&[("JOB_COMPLETION_INDEX", "0")], None).is_err_and(|e| e.contains("--shards")));
        assert!(shard(&[("JOB_COMPLETION_INDEX", "1"), ("PGRAD_SHARDS", "4")], Some(3)).is_err());
        assert!(shard(&[("JOB_COMPLETION_INDEX", "-1")], Some(3)).is_err());
    }

    #[test]
    fn a_generic_variable_and_none_at_all() {
        assert_eq!(shard(&[("PGRAD_SHARD", "2/5")], None), Ok(Shard { k: 2, n: 5 }));
        assert!(shard(&[("PGRAD_SHARD", "6/5")], None).is_err());
        assert!(shard(&[("PGRAD_SHARD", "2/5")], Some(4)).is_err());
        // Nothing set: an error, never the whole grid.
        let none = shard(&[], None);
        assert!(none.is_err_and(|e| e.contains("SLURM_ARRAY_TASK_ID") && e.contains("PGRAD_SHARD")));
        // Slurm first, then Kubernetes, then the generic variable.
        let (s, source) = from_scheduler(
            env(&[
                ("PGRAD_SHARD", "1/2"),
                ("SLURM_ARRAY_TASK_ID", "1"),
                ("SLURM_ARRAY_TASK_MIN", "0"),
                ("SLURM_ARRAY_TASK_COUNT", "2"),
            ]),
            None,
        )
        .expect("slurm");
        assert_eq!((s, source.starts_with("SLURM")), (Shard { k: 2, n: 2 }, true));
    }
}
