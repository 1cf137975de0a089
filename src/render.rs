//! `pgrad render`: one episode of a saved policy as an animated GIF (or an SVG strip of frames),
//! drawn from the environment's own state, so what is drawn is what was simulated.

use crate::backend::{in_pool, Backend};
use crate::bail_usage;
use crate::env::scene::{Rgb, Shape};
use crate::env::Action;
use crate::env::EnvKind;
use crate::error::usage;
use crate::evaluate::checkpoint_file;
use crate::learn::rollout::{rollout, Actor};
use crate::learn::{Behaviour, Pi};
use crate::rng::{self, Stream};
use crate::run::checkpoint;
use crate::run::fsio::write_atomic;
use anyhow::{anyhow, Context, Result};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// One simulated episode: T + 1 states and T actions.
#[derive(Clone, Debug)]
pub struct Episode {
    pub env: EnvKind,
    /// Raw physical states S_0 … S_T.
    pub states: Vec<Vec<f64>>,
    pub actions: Vec<Action>,
    pub rewards: Vec<f64>,
    /// π(·|S_t).
    pub pis: Vec<Pi>,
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
            pis: vec![],
            terminated: false,
            truncated: false,
        };
        let mut actor =
            Actor::new(&loaded.policy, loaded.meta.model.distribution).normalized(loaded.meta.normalization.as_ref());
        rollout(env.as_mut(), &mut actor, behaviour, &mut rng, |env, pi, a, step| {
            ep.actions.push(a);
            ep.pis.push(pi.clone());
            ep.rewards.push(step.reward);
            ep.states.push(env.state());
            ep.terminated = step.terminated;
            ep.truncated = step.truncated;
        });
        Ok(ep)
    })
}

/// The episode in `verify-env`'s columns (plus π(A_t|S_t), or the density of a real action),
/// one row per step.
pub fn episode_csv(ep: &Episode) -> String {
    let last_column = match ep.pis.first() {
        Some(Pi::Gaussian { .. }) => "density",
        _ => "prob",
    };
    let mut out = format!(
        "episode,t,{},action,reward,terminated,{last_column}\n",
        ep.env.state_names().join(",")
    );
    let last = ep.actions.len().saturating_sub(1);
    for t in 0..ep.actions.len() {
        let state: Vec<String> = ep.states[t].iter().map(|v| format!("{v:?}")).collect();
        let terminated = (t == last && ep.terminated) as u8;
        let (action, pi) = match ep.actions[t] {
            // π(A|S) as the f32 it was acted from.
            Action::Discrete(a) => (a.to_string(), (ep.pis[t].density(ep.actions[t]) as f32).to_string()),
            Action::Continuous(u) => (format!("{u:?}"), ep.pis[t].density(ep.actions[t]).to_string()),
        };
        out.push_str(&format!(
            "0,{t},{},{action},{:?},{terminated},{pi}\n",
            state.join(","),
            ep.rewards[t],
        ));
    }
    out
}

fn action_name(env: EnvKind, a: usize) -> &'static str {
    env.spec().action_names.get(a).copied().unwrap_or("?")
}

fn caption(ep: &Episode, t: usize) -> String {
    // 0.0 + …: an empty f64 sum is −0.0.
    let ret: f64 = 0.0 + ep.rewards[..t].iter().sum::<f64>();
    match (ep.actions.get(t), ep.pis.get(t)) {
        (Some(&Action::Discrete(a)), Some(pi)) => format!(
            "step {t}   return {ret}   action {a} ({}), π = {:.3}",
            action_name(ep.env, a),
            pi.density(Action::Discrete(a)) as f32
        ),
        (Some(&Action::Continuous(u)), Some(Pi::Gaussian { mu, sigma })) => {
            format!("step {t}   return {ret:.1}   action {u:.3} (μ {mu:.3}, σ {sigma:.3})")
        }
        (Some(_), _) => format!("step {t}   return {ret}"),
        (None, _) => format!(
            "step {t}   return {ret}   {}",
            if ep.terminated {
                "terminated"
            } else {
                "truncated (time limit)"
            }
        ),
    }
}

fn err<E: std::fmt::Display>(e: E) -> anyhow::Error {
    anyhow!("drawing failed: {e}")
}

/// Draw state `t` of the episode on `area`: the environment's scene of it, under the caption.
fn draw_frame<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, ep: &Episode, t: usize, font: u32) -> Result<()>
where
    DB::ErrorType: 'static,
{
    area.fill(&WHITE).map_err(err)?;
    let scene = (ep.env.spec().scene)(&ep.states[t], ep.actions.get(t).copied());
    let mut chart = ChartBuilder::on(area)
        .caption(caption(ep, t), ("sans-serif", font))
        .margin(10)
        .build_cartesian_2d(scene.x.0..scene.x.1, scene.y.0..scene.y.1)
        .map_err(err)?;
    let rgb = |(r, g, b): Rgb| RGBColor(r, g, b);
    for shape in scene.shapes {
        match shape {
            Shape::Line {
                points,
                colour,
                width,
                dashes: None,
            } => chart
                .draw_series(std::iter::once(PathElement::new(
                    points,
                    rgb(colour).stroke_width(width),
                )))
                .map(|_| ()),
            Shape::Line {
                points,
                colour,
                width,
                dashes: Some((dash, gap)),
            } => chart
                .draw_series(DashedLineSeries::new(
                    points,
                    dash,
                    gap,
                    rgb(colour).stroke_width(width),
                ))
                .map(|_| ()),
            Shape::Rect { from, to, colour } => chart
                .draw_series(std::iter::once(Rectangle::new([from, to], rgb(colour).filled())))
                .map(|_| ()),
            Shape::Dot { at, radius, colour } => chart
                .draw_series(std::iter::once(Circle::new(at, radius, rgb(colour).filled())))
                .map(|_| ()),
        }
        .map_err(err)?;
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
        .ok_or_else(|| usage("--out needs a file name"))?;
    let gif = match ext.as_deref() {
        Some("gif") => true,
        Some("svg") => false,
        _ => bail_usage!("--out must end in .gif or .svg, got {}", out.display()),
    };
    let tmp = out.with_file_name(format!(".{name}.tmp{}", std::process::id()));
    // A file that cannot be made (no such folder, say) fails here with its own name, not inside
    // the drawing library.
    std::fs::File::create(&tmp).with_context(|| format!("cannot write {}", out.display()))?;
    let result = (|| -> Result<usize> {
        if gif {
            let delay = (1000 / fps.max(1)).max(10);
            let root = crate::plot::text::Typeset(BitMapBackend::gif(&tmp, (480, 320), delay).map_err(err)?)
                .into_drawing_area();
            for t in 0..ep.states.len() {
                draw_frame(&root, ep, t, 14)?;
                root.present().map_err(err)?;
            }
            Ok(ep.states.len())
        } else {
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
