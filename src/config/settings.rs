//! The settings that tell runs apart, once: table captions and "other settings", plot legends
//! and the run-folder names of a sweep all read this list, in its order.

use super::RunConfig;

/// One setting of a run and where it shows.
pub struct Setting {
    /// Its name in a table's caption or "other settings" column (`None`: not shown there; M,
    /// the step sizes and hidden are columns of their own).
    pub table: Option<&'static str>,
    /// Its prefix in a plot legend (`None`: not in legends).
    pub legend: Option<&'static str>,
    /// In the legend even of a single configuration.
    pub always: bool,
    /// Its prefix in a run's folder name inside a sweep (`None`: not in names).
    pub folder: Option<&'static str>,
    /// The value as tables and legends show it; `None` where it does not apply.
    pub shown: fn(&RunConfig) -> Option<String>,
    /// The value in a folder name; `None` where it does not apply.
    pub in_folder: fn(&RunConfig) -> Option<String>,
}

impl Setting {
    /// Its name in words: the table's, else the legend's prefix without its `=` (empty for the
    /// environment and the algorithm, whose values name themselves).
    pub fn name(&self) -> &'static str {
        self.table.or(self.legend).unwrap_or("").trim_end_matches('=').trim()
    }
}

const NONE: fn(&RunConfig) -> Option<String> = |_| None;

/// One optimiser steps θ and w at one learning rate (SB3's algorithms): no α_θ and α_w of their own.
fn one_learning_rate(c: &RunConfig) -> bool {
    c.algo_kind().describe().one_learning_rate()
}

fn lower<T: std::fmt::Debug>(v: T) -> Option<String> {
    Some(format!("{v:?}").to_lowercase())
}

/// Every setting, in the order tables, legends and folder names list them.
pub const SETTINGS: &[Setting] = &[
    Setting {
        table: None,
        legend: Some(""),
        always: true,
        folder: None,
        shown: |c| Some(c.env.to_string()),
        in_folder: NONE,
    },
    Setting {
        table: None,
        legend: Some(""),
        always: true,
        folder: None,
        shown: |c| Some(c.algo_kind().name().to_string()),
        in_folder: NONE,
    },
    Setting {
        table: None,
        legend: Some("policy "),
        always: true,
        folder: None,
        shown: |c| Some(c.policy_kind().name().to_string()),
        in_folder: NONE,
    },
    Setting {
        table: None,
        legend: Some("value "),
        always: true,
        folder: None,
        shown: |c| Some(c.value_kind().map_or("none", |v| v.name()).to_string()),
        in_folder: NONE,
    },
    Setting {
        table: None,
        legend: Some("M="),
        always: false,
        folder: Some("M"),
        shown: |c| c.fourier_order().map(|m| m.to_string()),
        in_folder: |c| c.fourier_order().map(|m| m.to_string()),
    },
    Setting {
        table: None,
        legend: Some("α_θ="),
        always: true,
        folder: Some("at"),
        shown: |c| (!one_learning_rate(c)).then(|| step_size(c.alpha_theta)),
        in_folder: |c| Some(c.alpha_theta.to_string()),
    },
    Setting {
        table: None,
        legend: Some("α_w="),
        always: true,
        folder: Some("aw"),
        shown: |c| c.alpha_w().filter(|_| !one_learning_rate(c)).map(step_size),
        in_folder: |c| c.alpha_w().map(|a| a.to_string()),
    },
    Setting {
        table: None,
        legend: Some("learning_rate="),
        always: true,
        folder: None,
        // The one learning rate of θ and w, as the zoo writes it: 0.0007, or lin_0.0007.
        shown: |c| {
            let schedule = c.rollout().map(|r| r.lr_schedule).unwrap_or_default();
            one_learning_rate(c).then(|| match schedule {
                crate::learn::Schedule::Constant => c.alpha_theta.to_string(),
                crate::learn::Schedule::Linear => format!("lin_{}", c.alpha_theta),
            })
        },
        in_folder: NONE,
    },
    Setting {
        table: None,
        legend: Some("hidden "),
        always: false,
        folder: Some("h"),
        shown: |c| c.hidden().map(|h| h.to_string()),
        in_folder: |c| c.hidden().map(|h| h.to_string()),
    },
    Setting {
        table: Some("activation"),
        legend: Some(""),
        always: false,
        folder: None,
        // Shown where it is not ReLU, so the study's tables read as before.
        shown: |c| {
            c.network()
                .filter(|n| !n.activation.is_relu())
                .and_then(|n| lower(n.activation))
        },
        in_folder: NONE,
    },
    Setting {
        table: Some("init"),
        legend: Some("init "),
        always: false,
        folder: None,
        shown: |c| c.network().filter(|n| !n.init.is_xavier()).and_then(|n| lower(n.init)),
        in_folder: NONE,
    },
    Setting {
        table: Some("episodes"),
        legend: None,
        always: false,
        folder: None,
        shown: |c| c.episodes.map(|e| e.to_string()),
        in_folder: NONE,
    },
    Setting {
        table: Some("timesteps"),
        legend: None,
        always: false,
        folder: None,
        shown: |c| c.timesteps.map(|t| t.to_string()),
        in_folder: NONE,
    },
    Setting {
        table: Some("envs"),
        legend: Some("envs="),
        always: false,
        folder: None,
        shown: |c| c.rollout().map(|r| r.envs.to_string()),
        in_folder: NONE,
    },
    Setting {
        table: Some("n_steps"),
        legend: Some("n_steps="),
        always: false,
        folder: None,
        shown: |c| c.rollout().map(|r| r.n_steps.to_string()),
        in_folder: NONE,
    },
    Setting {
        table: Some("gae λ"),
        legend: Some("gae_lambda="),
        always: false,
        folder: None,
        shown: |c| c.rollout().map(|r| r.gae_lambda.to_string()),
        in_folder: NONE,
    },
    Setting {
        table: Some("ent_coef"),
        legend: Some("ent_coef="),
        always: false,
        folder: None,
        shown: |c| c.rollout().map(|r| r.ent_coef.to_string()),
        in_folder: NONE,
    },
    Setting {
        table: Some("vf_coef"),
        legend: None,
        always: false,
        folder: None,
        shown: |c| c.rollout().map(|r| r.vf_coef.to_string()),
        in_folder: NONE,
    },
    Setting {
        table: Some("max_grad_norm"),
        legend: None,
        always: false,
        folder: None,
        shown: |c| c.rollout().map(|r| r.max_grad_norm.to_string()),
        in_folder: NONE,
    },
    Setting {
        table: Some("advantages"),
        legend: None,
        always: false,
        folder: None,
        shown: |c| {
            c.rollout()
                .map(|r| if r.normalize_advantage { "normalised" } else { "raw" }.to_string())
        },
        in_folder: NONE,
    },
    Setting {
        table: Some("normalisation"),
        legend: None,
        always: false,
        folder: None,
        // Shown only when on, so the files of runs before it read as they did.
        shown: |c| c.rollout().filter(|r| r.normalize).map(|_| "VecNormalize".to_string()),
        in_folder: NONE,
    },
    Setting {
        table: Some("lr schedule"),
        legend: None,
        always: false,
        folder: None,
        shown: |c| c.rollout().and_then(|r| lower(r.lr_schedule)),
        in_folder: NONE,
    },
    Setting {
        table: Some("batch_size"),
        legend: Some("batch_size="),
        always: false,
        folder: None,
        shown: |c| c.algo.ppo().map(|p| p.batch_size.to_string()),
        in_folder: NONE,
    },
    Setting {
        table: Some("n_epochs"),
        legend: Some("n_epochs="),
        always: false,
        folder: None,
        shown: |c| c.algo.ppo().map(|p| p.n_epochs.to_string()),
        in_folder: NONE,
    },
    Setting {
        table: Some("clip_range"),
        legend: Some("clip_range="),
        always: false,
        folder: None,
        // As the zoo writes it: 0.2, or lin_0.2 for a linear schedule.
        shown: |c| {
            c.algo.ppo().map(|p| match p.clip_schedule {
                crate::learn::Schedule::Constant => p.clip_range.to_string(),
                crate::learn::Schedule::Linear => format!("lin_{}", p.clip_range),
            })
        },
        in_folder: NONE,
    },
    Setting {
        table: Some("clip_range_vf"),
        legend: None,
        always: false,
        folder: None,
        shown: |c| c.algo.ppo().and_then(|p| p.clip_range_vf).map(|v| v.to_string()),
        in_folder: NONE,
    },
    Setting {
        table: Some("target_kl"),
        legend: None,
        always: false,
        folder: None,
        shown: |c| c.algo.ppo().and_then(|p| p.target_kl).map(|v| v.to_string()),
        in_folder: NONE,
    },
    Setting {
        table: Some("cap"),
        legend: None,
        always: false,
        folder: None,
        shown: |c| Some(c.max_steps.to_string()),
        in_folder: NONE,
    },
    Setting {
        table: Some("γ"),
        legend: Some("γ="),
        always: false,
        folder: None,
        shown: |c| Some(c.gamma.to_string()),
        in_folder: NONE,
    },
    Setting {
        table: Some("update"),
        legend: Some("update "),
        always: false,
        folder: None,
        shown: |c| c.reinforce().and_then(|r| lower(r.update)),
        in_folder: NONE,
    },
    Setting {
        table: Some("truncation"),
        legend: Some("truncation "),
        always: false,
        folder: None,
        shown: |c| c.reinforce().and_then(|r| lower(r.truncation)),
        in_folder: NONE,
    },
    Setting {
        table: Some("γ^t"),
        legend: None,
        always: false,
        folder: None,
        shown: |c| c.reinforce().map(|r| if r.gamma_t { "on" } else { "off" }.to_string()),
        in_folder: NONE,
    },
    Setting {
        table: Some("λ_θ"),
        legend: Some("λ_θ="),
        always: false,
        folder: None,
        shown: |c| c.lambdas().map(|(l, _)| l.to_string()),
        in_folder: NONE,
    },
    Setting {
        table: Some("λ_w"),
        legend: Some("λ_w="),
        always: false,
        folder: None,
        shown: |c| c.lambdas().map(|(_, l)| l.to_string()),
        in_folder: NONE,
    },
    Setting {
        table: Some("optimizer"),
        legend: Some(""),
        always: false,
        folder: None,
        shown: |c| lower(c.optimizer),
        in_folder: NONE,
    },
    Setting {
        table: Some("basis"),
        legend: None,
        always: false,
        folder: None,
        shown: |c| c.fourier().and_then(|f| lower(f.coupling)),
        in_folder: NONE,
    },
    Setting {
        table: Some("value input"),
        legend: None,
        always: false,
        folder: None,
        shown: |c| c.fourier().and_then(|f| lower(f.input)),
        in_folder: NONE,
    },
    Setting {
        table: Some("π"),
        legend: Some("π "),
        always: false,
        folder: None,
        shown: |c| (!c.distribution.is_softmax()).then(|| "gaussian".to_string()),
        in_folder: NONE,
    },
    Setting {
        table: Some("ln σ"),
        legend: None,
        always: false,
        folder: None,
        // Shown only for the parameter, so the files of runs before it read as they did.
        shown: |c| (!c.log_std.is_output()).then(|| "parameter".to_string()),
        in_folder: NONE,
    },
    Setting {
        table: Some("policy features"),
        legend: None,
        always: false,
        folder: None,
        shown: |c| c.policy_features().and_then(lower),
        in_folder: NONE,
    },
    Setting {
        table: Some("θ₀"),
        legend: Some("θ₀ "),
        always: false,
        folder: None,
        shown: |c| {
            c.initial_theta()
                .map(|t| t.iter().map(|x| x.to_string()).collect::<Vec<_>>().join(","))
        },
        in_folder: NONE,
    },
    Setting {
        table: Some("π floor"),
        legend: Some("π floor "),
        always: false,
        folder: None,
        shown: |c| c.pi_floor.map(|e| e.to_string()),
        in_folder: NONE,
    },
    Setting {
        table: Some("threshold"),
        legend: Some("threshold "),
        always: false,
        folder: None,
        shown: |c| Some(c.confidence_threshold.map_or("none".into(), |p| p.to_string())),
        in_folder: NONE,
    },
    Setting {
        table: Some("study"),
        legend: Some("study "),
        always: false,
        folder: None,
        shown: |c| (!c.study.is_book()).then(|| c.study.names().join("+")),
        in_folder: NONE,
    },
    Setting {
        table: Some("backend"),
        legend: None,
        always: false,
        folder: None,
        shown: |c| Some(c.backend.name().to_string()),
        in_folder: NONE,
    },
    Setting {
        table: None,
        legend: None,
        always: false,
        folder: Some("s"),
        shown: |c| Some(c.seed.to_string()),
        in_folder: |c| Some(c.seed.to_string()),
    },
];

/// The folder name of a run inside a sweep: the settings of the grid that apply to it, and the
/// seed (`M15__at0.01__aw0.001__s0`).
pub fn run_name(cfg: &RunConfig) -> String {
    SETTINGS
        .iter()
        .filter_map(|s| Some(format!("{}{}", s.folder?, (s.in_folder)(cfg)?)))
        .collect::<Vec<_>>()
        .join("__")
}

/// `2^-12` for powers of two below one, the plain number otherwise.
pub fn step_size(x: f64) -> String {
    let e = x.log2();
    if x < 1.0 && (e - e.round()).abs() < 1e-12 && e.round() <= -5.0 {
        format!("2^{}", e.round() as i64)
    } else {
        format!("{x}")
    }
}
