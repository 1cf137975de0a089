//! What makes a report's statistics weak, said where a reader sees it first.

use super::{Axis, Report};

/// Runs per method and task below which a report warns that its statistics mean little.
pub const FEW_RUNS: usize = 5;

impl Report {
    /// The curves' x axis this report used.
    pub fn x(&self) -> Axis {
        self.options.x.unwrap_or(Axis::Episodes)
    }

    /// What makes this report's statistics weak: too few runs of a method on a task, or a single
    /// task (report.md's top, report.json and stderr say them).
    pub fn warnings(&self) -> Vec<String> {
        let mut warnings = Vec::new();
        for m in &self.methods {
            for t in m.tasks.iter().filter(|t| t.runs.len() < FEW_RUNS) {
                warnings.push(format!(
                    "{} has {} run{} on {}: with fewer than {FEW_RUNS} runs per task the bootstrap intervals are too narrow to trust (rliable's stratified bootstrap needs runs to resample), and P(X > Y) can come out 0 or 1 with an interval of width 0",
                    m.name,
                    t.runs.len(),
                    if t.runs.len() == 1 { "" } else { "s" },
                    t.config.task_name()
                ));
            }
        }
        let tasks = self.methods.first().map_or(0, |m| m.tasks.len());
        if tasks == 1 {
            warnings.push(
                "one task: IQM, median and mean are of that task's runs alone, not aggregates across tasks; the optimality gap and the profiles say nothing beyond it"
                    .to_string(),
            );
        }
        warnings
    }
}
