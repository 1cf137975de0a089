//! Progress on stderr: an indicatif bar on a terminal; nothing when stderr is a file or pipe or
//! with `--quiet`. Messages (divergence) are printed in every case but `--quiet`.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

pub struct Progress {
    bar: Option<ProgressBar>,
    quiet: bool,
}

impl Progress {
    /// A bar of `total` `unit`s (episodes, or environment steps).
    pub fn new(total: u64, unit: &str, quiet: bool) -> Self {
        let bar = (!quiet).then(|| {
            let bar = ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::stderr());
            let template = format!("{{bar:30}} {{pos}}/{{len}} {unit}  {{msg}}  [{{elapsed_precise}}]");
            let style = ProgressStyle::with_template(&template).unwrap_or_else(|_| ProgressStyle::default_bar());
            bar.set_style(style);
            bar
        });
        let bar = bar.filter(|b| !b.is_hidden());
        Progress { bar, quiet }
    }

    /// After an episode: the bar at `position` (episodes or steps done).
    pub fn episode(&self, position: u64, ret: f64, trailing: Option<f64>, steps: u64, seconds: f64) {
        if let Some(bar) = &self.bar {
            let last100 = trailing.map_or("-".to_string(), |m| format!("{m:.1}"));
            let sps = steps as f64 / seconds.max(1e-9);
            bar.set_position(position);
            bar.set_message(format!("return {ret:.0}  last-100 {last100}  {sps:.0} steps/s"));
        }
    }

    /// A line that survives the bar (indicatif's own println is silent when the bar is hidden).
    pub fn println(&self, line: &str) {
        if self.quiet {
            return;
        }
        match &self.bar {
            Some(bar) => bar.suspend(|| eprintln!("{line}")),
            None => eprintln!("{line}"),
        }
    }

    pub fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}
