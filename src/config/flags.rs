//! The value parsers of pgrad's flags (clap's), shared by the library's [`super::TrainSettings`]
//! and the command line's own arguments: one home for each flag's accepted form and range.

use super::{parse_step_size, Schedule};
use crate::choices::Choices;
use crate::env::Task;
use clap::builder::{PossibleValuesParser, TypedValueParser};

/// `--algo`'s long help: each algorithm's line of the registry.
pub fn algorithms_help() -> String {
    let lines: Vec<String> = super::registry::DESCRIPTIONS
        .iter()
        .map(|d| format!("  {}: {}", d.name, d.summary))
        .collect();
    format!("The algorithm:\n{}", lines.join("\n"))
}

/// A whole number of at least `min`, checked by clap: the one home of a flag's lower bound.
pub fn at_least(min: usize) -> impl TypedValueParser<Value = usize> {
    move |s: &str| match s.trim().parse::<usize>() {
        Ok(n) if n >= min => Ok(n),
        _ => Err(format!("must be a whole number ≥ {min}")),
    }
}

/// A number ≥ 0 (not NaN).
pub fn non_negative(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(x) if x >= 0.0 && x.is_finite() => Ok(x),
        _ => Err(format!("must be a number ≥ 0, got {s:?}")),
    }
}

/// A flag that takes one of a setting's names (those `config.json` uses).
pub fn choice<T: Choices + Send + Sync>() -> impl TypedValueParser<Value = T> {
    // Names made once per flag at start-up; clap keeps them for the process.
    let names: Vec<&'static str> = T::ALL
        .iter()
        .map(|v| &*Box::leak(v.choice_name().into_boxed_str()))
        .collect();
    PossibleValuesParser::new(names).map(|name| {
        *T::ALL
            .iter()
            .find(|v| v.choice_name() == name)
            .expect("clap accepts only the listed names")
    })
}

/// `--env`: one of pgrad's environments by its short name or its Gymnasium ID.
pub fn task_choice() -> impl TypedValueParser<Value = Task> {
    PossibleValuesParser::new(Task::names())
        .map(|name| Task::from_name(&name).expect("clap accepts only the listed names"))
}

/// A count written as an integer or in the zoo's style, 5e5 or 1e6.
pub fn parse_count(s: &str) -> Result<u64, String> {
    let x: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("cannot read {s:?} as a count (e.g. 500000 or 5e5)"))?;
    if !(x.is_finite() && x >= 0.0 && x.fract() == 0.0 && x <= u64::MAX as f64) {
        return Err(format!("{s:?} is not a whole number ≥ 0"));
    }
    Ok(x as u64)
}

/// A quantity and its schedule over the run: 0.0007 (constant) or lin_0.0007 (linear to 0).
pub fn parse_schedule(s: &str) -> Result<(f64, Schedule), String> {
    let (schedule, value) = match s.trim().strip_prefix("lin_") {
        Some(rest) => (Schedule::Linear, rest),
        None => (Schedule::Constant, s.trim()),
    };
    Ok((parse_step_size(value)?, schedule))
}

/// The headings `--help` groups the flags under, in the order they first appear.
pub mod heading {
    pub const TASK: &str = "The task and budget";
    pub const ALGORITHM: &str = "The algorithm";
    pub const MODULES: &str = "The policy and the value";
    pub const REINFORCE: &str = "REINFORCE";
    pub const ACTOR_CRITIC: &str = "Actor-critic";
    pub const ROLLOUT: &str = "A2C and PPO (Stable-Baselines3's names)";
    pub const PPO: &str = "PPO";
    pub const ACTING: &str = "Acting and initialisation";
    pub const OUTPUTS: &str = "Outputs";
}
