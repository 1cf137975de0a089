//! Turning flags into configs: the flags as typed settings ([`pgrad::config::TrainSettings`], whose
//! `config` applies the defaults that depend on other settings), and the grid of a sweep.

use super::args::{OutputArgs, ReportArgs, RunArgs, SettingsArgs, SweepArgs, TrainArgs};
use pgrad::config::{ConfigError, RunConfig, TrainSettings};
use pgrad::sweep::{Grid, Sweep};

impl SettingsArgs {
    /// These flags as typed settings, with `run`'s where given (a sweep's come from its grid).
    pub fn typed(&self, run: Option<&RunArgs>) -> TrainSettings {
        TrainSettings {
            hidden: run.and_then(|r| r.hidden.clone()),
            fourier_order: run.and_then(|r| r.fourier_order),
            alpha_theta: run.and_then(|r| r.alpha_theta),
            alpha_w: run.and_then(|r| r.alpha_w),
            seed: run.map_or(0, |r| r.seed),
            ..self.train.clone()
        }
    }

    /// A flag that cannot go with the others, as one line.
    pub fn check(&self) -> Result<(), String> {
        self.typed(None).check()
    }
}

impl OutputArgs {
    pub fn outputs(&self) -> pgrad::run::Outputs {
        pgrad::run::Outputs {
            checkpoints: pgrad::run::Cadence {
                every: self.checkpoint_every,
                seconds: self.checkpoint_minutes * 60.0,
            },
            tensorboard: !self.no_tensorboard,
        }
    }
}

impl TrainArgs {
    pub fn config(&self) -> Result<RunConfig, ConfigError> {
        self.settings.typed(Some(&self.run)).config()
    }
}

impl SweepArgs {
    /// The sweep these flags ask for: the grid, and the base config of everything else (its
    /// grid settings are the grid's first values).
    pub fn sweep(&self, file: Option<Grid>) -> Result<Sweep, ConfigError> {
        let grid = self.grid(file);
        let first = |v: &Vec<f64>| v.first().copied().unwrap_or(f64::NAN);
        let one_rate = self.settings.train.algo.describe().one_learning_rate();
        let base = self.settings.typed(None).config_at(
            Some(first(&grid.alpha_theta)),
            (!one_rate || !self.alpha_w.is_empty()).then(|| first(&grid.alpha_w)),
            grid.fourier_order.first().copied(),
            grid.hidden.first().cloned(),
            0,
        )?;
        Ok(Sweep { base, grid })
    }

    /// The grid from the flags, falling back to the grid file, then to the train defaults.
    pub fn grid(&self, file: Option<Grid>) -> Grid {
        let file = file.unwrap_or_default();
        let pick = |flag: &Vec<f64>, from_file: Vec<f64>, default: f64| {
            if !flag.is_empty() {
                flag.clone()
            } else if !from_file.is_empty() {
                from_file
            } else {
                vec![default]
            }
        };
        // With one learning rate, α_θ is it (α_w follows it).
        let described = self.settings.train.algo.describe();
        let alpha_theta = match (described.default_learning_rate(), self.settings.train.learning_rate) {
            (Some(_), Some((lr, _))) => lr,
            (Some(lr), None) => lr,
            (None, _) => 0.01,
        };
        Grid {
            alpha_theta: pick(&self.alpha_theta, file.alpha_theta, alpha_theta),
            alpha_w: pick(&self.alpha_w, file.alpha_w, 0.001),
            fourier_order: if !self.fourier_order.is_empty() {
                self.fourier_order.clone()
            } else if !file.fourier_order.is_empty() {
                file.fourier_order
            } else {
                vec![self.settings.typed(None).profile_defaults().fourier_order]
            },
            hidden: if !self.hidden.is_empty() {
                self.hidden.clone()
            } else {
                file.hidden
            },
            seeds: self
                .seeds
                .clone()
                .map(|s| s.0)
                .unwrap_or(if file.seeds.is_empty() { vec![0] } else { file.seeds }),
            paired: self.paired || file.paired,
        }
    }
}

impl ReportArgs {
    pub fn options(&self) -> pgrad::report::ReportOptions {
        let defaults = pgrad::report::ReportOptions::new(self.methods.clone());
        pgrad::report::ReportOptions {
            score: self.score,
            eval_episodes: self.eval_episodes,
            stochastic: self.stochastic,
            checkpoint: self.checkpoint,
            eval_seed: self.eval_seed,
            normalize: self.normalize.clone(),
            reps: self.reps,
            curve_reps: self.curve_reps,
            confidence: self.confidence,
            seed: self.seed,
            tau: if self.tau.is_empty() {
                defaults.tau.clone()
            } else {
                self.tau.clone()
            },
            points: self.points,
            x: self.x,
            epsilon: self.epsilon,
            sweeps: self.sweeps.clone(),
            ..defaults
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct Train {
        #[command(flatten)]
        args: TrainArgs,
    }

    /// The library's defaults are the command line's: `TrainSettings::new` equals `train`'s flags
    /// left out, on every environment.
    #[test]
    fn typed_settings_default_as_the_flags_do() {
        use pgrad::choices::Choices;
        for &env in pgrad::env::EnvKind::ALL {
            let parsed = Train::try_parse_from(["train", "--env", env.choice_name().as_str()]).expect("parses");
            let typed = parsed.args.settings.typed(Some(&parsed.args.run));
            assert_eq!(typed, TrainSettings::new(env), "{env:?}");
            assert_eq!(typed.config(), TrainSettings::new(env).config(), "{env:?}");
        }
    }

    /// Every flag of every command says what it is in `--help`, and `train`'s and `sweep`'s
    /// settings sit under headings.
    #[test]
    fn every_flag_has_a_line_of_help() {
        use clap::CommandFactory;
        let cli = super::super::args::Cli::command();
        let silent: Vec<String> = cli
            .get_subcommands()
            .filter(|c| !c.is_hide_set())
            .flat_map(|c| {
                c.get_arguments()
                    .filter(|a| a.get_id() != "help" && a.get_help().is_none())
                    .map(|a| format!("{} {}", c.get_name(), a.get_id()))
            })
            .collect();
        assert!(silent.is_empty(), "flags with no help: {silent:?}");
        for name in ["train", "sweep"] {
            let command = cli.find_subcommand(name).expect("a command");
            for flag in [
                "env",
                "algo",
                "seed",
                "optimizer",
                "backend",
                "n-steps",
                "clip-range",
                "lambda-w",
            ] {
                let Some(arg) = command.get_arguments().find(|a| a.get_long() == Some(flag)) else {
                    assert!(name == "sweep" && flag == "seed", "{name} --{flag}");
                    continue;
                };
                assert!(arg.get_help_heading().is_some(), "{name} --{flag} has no heading");
            }
        }
    }
}
