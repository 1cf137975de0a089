//! `pgrad render`: one episode of a saved policy as an animated GIF (or an SVG strip of frames),
//! drawn from the environment's own state, so what is drawn is what was simulated.

use crate::backend::{in_pool, Backend};
use crate::env::{Acrobot, EnvKind};
use crate::evaluate::checkpoint_file;
use crate::learn::rollout::{rollout, Actor};
use crate::learn::Behaviour;
use crate::rng::{self, Stream};
use crate::run::checkpoint;
use crate::run::fsio::write_atomic;
use anyhow::{anyhow, bail, Context, Result};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// One simulated episode: T + 1 states and T actions.
#[derive(Clone, Debug)]
pub struct Episode {
    pub env: EnvKind,
    /// Raw physical states S_0 … S_T.
    pub states: Vec<Vec<f64>>,
    pub actions: Vec<usize>,
    pub rewards: Vec<f64>,
    /// π(A_t|S_t).
    pub probs: Vec<f32>,
    pub terminated: bool,
    pub truncated: bool,
}

#[derive(Clone, Debug)]
pub struct RenderOptions {
    pub greedy: bool,
    pub seed: u64,
    pub max_steps: Option<usize>,
    pub backend: Backend,
}

/// Run one episode of the checkpoint at `path` (a run folder or a .pgrad file).
pub fn record_episode(path: &Path, opts: &RenderOptions) -> Result<Episode> {
    let file = checkpoint_file(path)?;
    let opts = opts.clone();
    in_pool(move || {
        let device = opts.backend.device();
        let loaded = checkpoint::load(&file, &device)?;
        let cfg = &loaded.meta.config;
        let mut env = cfg.env.make(opts.max_steps.unwrap_or(cfg.max_steps));
        let behaviour = Behaviour {
            confidence_threshold: None,
            greedy: opts.greedy,
        };
        let mut rng = rng::stream(opts.seed, Stream::Evaluation, 0);
        env.reset(&mut rng);
        let mut ep = Episode {
            env: cfg.env,
            states: vec![env.state()],
            actions: vec![],
            rewards: vec![],
            probs: vec![],
            terminated: false,
            truncated: false,
        };
        let mut actor = Actor::new(&loaded.policy);
        rollout(env.as_mut(), &mut actor, behaviour, &mut rng, |env, probs, a, step| {
            ep.actions.push(a);
            ep.probs.push(probs[a]);
            ep.rewards.push(step.reward);
            ep.states.push(env.state());
            ep.terminated = step.terminated;
            ep.truncated = step.truncated;
        });
        Ok(ep)
    })
}

/// The episode in `verify-env`'s columns (plus π(A_t|S_t)), one row per step.
pub fn episode_csv(ep: &Episode) -> String {
    let mut out = format!(
        "episode,t,{},action,reward,terminated,prob\n",
        ep.env.state_names().join(",")
    );
    let last = ep.actions.len().saturating_sub(1);
    for t in 0..ep.actions.len() {
        let state: Vec<String> = ep.states[t].iter().map(|v| format!("{v:?}")).collect();
        let terminated = (t == last && ep.terminated) as u8;
        out.push_str(&format!(
            "0,{t},{},{},{:?},{terminated},{}\n",
            state.join(","),
            ep.actions[t],
            ep.rewards[t],
            ep.probs[t]
        ));
    }
    out
}

fn action_name(env: EnvKind, a: usize) -> &'static str {
    match (env, a) {
        (EnvKind::Cartpole, 0) => "push left",
        (EnvKind::Cartpole, _) => "push right",
        (EnvKind::Acrobot, 0) => "torque −1",
        (EnvKind::Acrobot, 1) => "torque 0",
        (EnvKind::Acrobot, _) => "torque +1",
    }
}

fn caption(ep: &Episode, t: usize) -> String {
    // 0.0 + …: an empty f64 sum is −0.0.
    let ret: f64 = 0.0 + ep.rewards[..t].iter().sum::<f64>();
    match ep.actions.get(t) {
        Some(&a) => format!(
            "step {t}   return {ret}   action {a} ({}), π = {:.3}",
            action_name(ep.env, a),
            ep.probs[t]
        ),
        None => format!(
            "step {t}   return {ret}   {}",
            if ep.terminated {
                "terminated"
            } else {
                "truncated (time limit)"
            }
        ),
    }
}

fn err<E: std::fmt::Debug>(e: E) -> anyhow::Error {
    anyhow!("drawing failed: {e:?}")
}

/// Draw state `t` of the episode on `area`.
fn draw_frame<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, ep: &Episode, t: usize, font: u32) -> Result<()>
where
    DB::ErrorType: 'static,
{
    area.fill(&WHITE).map_err(err)?;
    let s = &ep.states[t];
    match ep.env {
        EnvKind::Cartpole => {
            let mut chart = ChartBuilder::on(area)
                .caption(caption(ep, t), ("sans-serif", font))
                .margin(10)
                .build_cartesian_2d(-3.0f64..3.0, -0.6f64..1.6)
                .map_err(err)?;
            let (x, theta) = (s[0], s[2]);
            chart
                .draw_series(std::iter::once(PathElement::new(
                    vec![(-3.0, 0.0), (3.0, 0.0)],
                    BLACK.stroke_width(2),
                )))
                .map_err(err)?;
            for lim in [-2.4, 2.4] {
                chart
                    .draw_series(DashedLineSeries::new(
                        vec![(lim, -0.4), (lim, 1.4)],
                        6,
                        4,
                        RED.stroke_width(2),
                    ))
                    .map_err(err)?;
            }
            let (w, h) = (0.5, 0.3);
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(x - w / 2.0, -h / 2.0), (x + w / 2.0, h / 2.0)],
                    BLACK.filled(),
                )))
                .map_err(err)?;
            // The pole is 2 × the half-length 0.5; θ > 0 leans it to the right.
            let pivot = (x, h / 2.0);
            let tip = (x + theta.sin(), h / 2.0 + theta.cos());
            chart
                .draw_series(std::iter::once(PathElement::new(
                    vec![pivot, tip],
                    RGBColor(202, 152, 101).stroke_width(8),
                )))
                .map_err(err)?;
            chart
                .draw_series(std::iter::once(Circle::new(pivot, 5, RGBColor(129, 132, 203).filled())))
                .map_err(err)?;
        }
        EnvKind::Acrobot => {
            let mut chart = ChartBuilder::on(area)
                .caption(caption(ep, t), ("sans-serif", font))
                .margin(10)
                .build_cartesian_2d(-2.6f64..2.6, -2.3f64..2.3)
                .map_err(err)?;
            let (t1, t2) = (s[0], s[1]);
            let p1 = (t1.sin(), -t1.cos());
            let p2 = (p1.0 + (t1 + t2).sin(), p1.1 - (t1 + t2).cos());
            debug_assert!((p2.1 - Acrobot::tip_height(s)).abs() < 1e-9);
            chart
                .draw_series(DashedLineSeries::new(
                    vec![(-2.6, 1.0), (2.6, 1.0)],
                    8,
                    5,
                    RED.stroke_width(2),
                ))
                .map_err(err)?;
            let link = RGBColor(0, 204, 204).stroke_width(10);
            chart
                .draw_series(std::iter::once(PathElement::new(vec![(0.0, 0.0), p1], link)))
                .map_err(err)?;
            chart
                .draw_series(std::iter::once(PathElement::new(vec![p1, p2], link)))
                .map_err(err)?;
            for (p, r) in [((0.0, 0.0), 7), (p1, 7)] {
                chart
                    .draw_series(std::iter::once(Circle::new(p, r, RGBColor(204, 204, 0).filled())))
                    .map_err(err)?;
            }
        }
    }
    Ok(())
}

/// Write the episode to `out`: every state as a GIF frame, or an SVG strip of up to 12 frames.
pub fn render(ep: &Episode, out: &Path, fps: u32) -> Result<usize> {
    crate::plot::register_font()?;
    let ext = out.extension().and_then(|e| e.to_str()).map(str::to_lowercase);
    let name = out
        .file_name()
        .and_then(|n| n.to_str())
        .ok_or_else(|| anyhow!("--out needs a file name"))?;
    let tmp = out.with_file_name(format!(".{name}.tmp{}", std::process::id()));
    let result = (|| -> Result<usize> {
        match ext.as_deref() {
            Some("gif") => {
                let delay = (1000 / fps.max(1)).max(10);
                let root = BitMapBackend::gif(&tmp, (480, 320), delay)
                    .map_err(err)?
                    .into_drawing_area();
                for t in 0..ep.states.len() {
                    draw_frame(&root, ep, t, 14)?;
                    root.present().map_err(err)?;
                }
                Ok(ep.states.len())
            }
            Some("svg") => {
                let n = ep.states.len().min(12);
                let picks: Vec<usize> = (0..n).map(|i| i * (ep.states.len() - 1) / (n - 1).max(1)).collect();
                let cols = 4usize;
                let rows = n.div_ceil(cols);
                let mut svg = String::new();
                {
                    let root =
                        SVGBackend::with_string(&mut svg, (cols as u32 * 400, rows as u32 * 280)).into_drawing_area();
                    root.fill(&WHITE).map_err(err)?;
                    let cells = root.split_evenly((rows, cols));
                    for (cell, &t) in cells.iter().zip(&picks) {
                        draw_frame(cell, ep, t, 12)?;
                    }
                    root.present().map_err(err)?;
                }
                write_atomic(&tmp, svg.as_bytes())?;
                Ok(n)
            }
            _ => bail!("--out must end in .gif or .svg, got {}", out.display()),
        }
    })();
    match result.and_then(|n| {
        std::fs::rename(&tmp, out)
            .with_context(|| format!("cannot write {}", out.display()))
            .map(|_| n)
    }) {
        Ok(n) => Ok(n),
        Err(e) => {
            let _ = std::fs::remove_file(&tmp);
            Err(e)
        }
    }
}
