//! Figures: learning curves (mean over seeds with a band), the exploration plot (return and the
//! fraction of non-greedy actions on two axes) and loss curves. PNG or SVG, drawn with plotters
//! and an embedded font, so a bare machine without fonts draws the same picture.

mod draw;
pub mod text;

pub(crate) use draw::COLOURS;

use crate::bail_usage;
use crate::config::{RunConfig, Setting, SETTINGS};
use crate::error::{usage, Usage};
use crate::run::record::{read_episodes, EpisodeRow};
use crate::run::{read_config, EPISODES_FILE};
use crate::stats::{bootstrap, group_by, mean, sample_std};
use anyhow::{anyhow, Context, Result};
use plotters::prelude::*;
use std::path::{Path, PathBuf};

#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Kind {
    /// Return per episode, one line per configuration (mean over seeds) with a band.
    Curves,
    /// Return (left axis) and fraction of non-greedy actions (right axis): the study's Figures 6, 7.
    Exploration,
    /// Mean policy loss and value loss per episode: the study's Figures 9, 10, 15, 16.
    Losses,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Band {
    /// ±1 sample standard deviation across seeds.
    Std,
    /// 95% bootstrap confidence interval of the mean over seeds (2000 resamples, percentile, as
    /// `pgrad report`'s).
    Ci95,
    None,
}

/// What the learning curves' x axis counts.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Axis {
    #[default]
    Episodes,
    /// The run's environment steps (over all its environments): runs whose episodes differ in
    /// length, or a rollout algorithm's, compared on one budget.
    Steps,
}

impl crate::choices::Choices for Axis {
    const ALL: &'static [Self] = &[Axis::Episodes, Axis::Steps];
}

impl crate::choices::Choices for Kind {
    const ALL: &'static [Self] = &[Kind::Curves, Kind::Exploration, Kind::Losses];
}

impl crate::choices::Choices for Band {
    const ALL: &'static [Self] = &[Band::Std, Band::Ci95, Band::None];
}

/// The runs of one configuration.
pub struct Group {
    pub config: RunConfig,
    pub runs: Vec<Vec<EpisodeRow>>,
}

/// The run folders under `dirs` that have episodes to draw.
fn find_run_dirs(dirs: &[PathBuf]) -> Result<Vec<PathBuf>> {
    let out: Vec<PathBuf> = crate::run::run_dirs(dirs)?
        .into_iter()
        .filter(|d| d.join(EPISODES_FILE).exists())
        .collect();
    if out.is_empty() {
        bail_usage!("no runs (folders with episodes.csv) in {}", crate::run::list_dirs(dirs));
    }
    Ok(out)
}

/// Read runs and group them by config (all but the seed), in order of first appearance.
pub fn load_groups(dirs: &[PathBuf]) -> Result<Vec<Group>> {
    let mut runs = Vec::new();
    for dir in find_run_dirs(dirs)? {
        let cfg = read_config(&dir)?;
        let rows = read_episodes(&dir.join(EPISODES_FILE))
            .with_context(|| Usage(format!("cannot read {}", dir.join(EPISODES_FILE).display())))?;
        if !rows.is_empty() {
            runs.push((cfg, rows));
        }
    }
    let groups: Vec<Group> = group_by(runs, |(cfg, _)| cfg.without_seed())
        .into_iter()
        .map(|(config, runs)| Group {
            config,
            runs: runs.into_iter().map(|(_, rows)| rows).collect(),
        })
        .collect();
    if groups.is_empty() {
        bail_usage!("the runs have no episodes yet");
    }
    Ok(groups)
}

/// Trailing moving average: point i is the mean of xs[i+1−w ..= i] (fewer at the start).
pub fn trailing_average(xs: &[f64], w: usize) -> Vec<f64> {
    let w = w.max(1);
    let mut out = Vec::with_capacity(xs.len());
    let mut sum = 0.0;
    for i in 0..xs.len() {
        sum += xs[i];
        if i >= w {
            sum -= xs[i - w];
        }
        out.push(sum / (i + 1).min(w) as f64);
    }
    out
}

/// Replications of the `ci95` band's bootstrap.
const BAND_REPS: usize = 2000;

/// Per episode: mean over the runs that reached it, and the band's lower and upper edges (the
/// `ci95` band: the report's bootstrap percentile interval of the mean, on one seeded stream).
pub fn mean_and_band(series: &[Vec<f64>], band: Band) -> Vec<(f64, f64, f64)> {
    let len = series.iter().map(Vec::len).max().unwrap_or(0);
    let mut rng = crate::rng::stream(0, crate::rng::Stream::Bootstrap, 0);
    (0..len)
        .map(|i| {
            let xs: Vec<f64> = series.iter().filter_map(|s| s.get(i).copied()).collect();
            let m = mean(&xs);
            if xs.len() < 2 || band == Band::None {
                return (m, m, m);
            }
            match band {
                Band::Std => {
                    let sd = sample_std(&xs);
                    (m, m - sd, m + sd)
                }
                _ => {
                    let ci = bootstrap::stratified(&[xs], BAND_REPS, 0.95, &mut rng, |s, out| out.push(mean(&s[0])))[0];
                    (m, ci.lower, ci.upper)
                }
            }
        })
        .collect()
}

/// Legend labels: the settings in which the groups differ (all of them for a single group).
pub fn labels(groups: &[Group]) -> Vec<String> {
    let legend: Vec<&Setting> = SETTINGS.iter().filter(|s| s.legend.is_some()).collect();
    let fields = |c: &RunConfig| -> Vec<(&'static str, String)> {
        legend
            .iter()
            .map(|s| (s.legend.unwrap_or(""), (s.shown)(c).unwrap_or_else(|| "–".into())))
            .collect()
    };
    let all: Vec<Vec<(&str, String)>> = groups.iter().map(|g| fields(&g.config)).collect();
    let n_fields = all[0].len();
    let varying: Vec<usize> = (0..n_fields)
        .filter(|&k| all.iter().any(|f| f[k].1 != all[0][k].1))
        .collect();
    let shown: Vec<usize> = if groups.len() == 1 {
        (0..n_fields).filter(|&k| legend[k].always).collect()
    } else {
        varying
    };
    groups
        .iter()
        .zip(&all)
        .map(|(g, f)| {
            let mut s: Vec<String> = shown
                .iter()
                .filter(|&&k| f[k].1 != "–")
                .map(|&k| format!("{}{}", f[k].0, f[k].1))
                .collect();
            if s.is_empty() {
                s.push("run".into());
            }
            format!(
                "{} ({} seed{})",
                s.join(", "),
                g.runs.len(),
                if g.runs.len() == 1 { "" } else { "s" }
            )
        })
        .collect()
}

pub struct PlotOptions {
    pub kind: Kind,
    /// Episodes or environment steps on the x axis (curves and losses).
    pub x: Axis,
    pub smooth: usize,
    pub band: Band,
    pub title: Option<String>,
    /// Horizontal reference lines on the return axis (value, legend label), e.g. v*(s₀).
    pub hlines: Vec<(f64, String)>,
}

/// `VALUE` or `VALUE=LABEL` (e.g. `-11.6=v*(s0)`), for `--hline`.
pub fn parse_hline(s: &str) -> std::result::Result<(f64, String), String> {
    let (value, label) = s.split_once('=').unwrap_or((s, s));
    let v: f64 = value
        .trim()
        .parse()
        .map_err(|_| format!("cannot read {value:?} as a number (e.g. -11.6 or -11.6=label)"))?;
    if !v.is_finite() {
        return Err(format!("{value:?} is not a finite number"));
    }
    Ok((v, label.trim().to_string()))
}

pub fn register_font() -> Result<()> {
    plotters::style::register_font("sans-serif", FontStyle::Normal, ttf_noto_sans::REGULAR)
        .map_err(|_| anyhow!("the embedded Noto Sans font is not valid"))
}

/// Draw `groups` into `out` (.png or .svg), written whole or not at all.
pub fn plot(groups: &[Group], opts: &PlotOptions, out: &Path) -> Result<()> {
    if opts.x == Axis::Steps && opts.kind == Kind::Exploration {
        bail_usage!("--x steps draws learning curves and losses, not --kind exploration");
    }
    register_font()?;
    let ext = out.extension().and_then(|e| e.to_str()).map(str::to_lowercase);
    let name = out
        .file_name()
        .and_then(|n| n.to_str())
        .ok_or_else(|| usage("--out needs a file name"))?;
    let ext = match ext.as_deref() {
        Some(ext @ ("png" | "svg")) => ext,
        _ => bail_usage!("--out must end in .png or .svg, got {}", out.display()),
    };
    let tmp = out.with_file_name(format!(".{name}.tmp{}.{ext}", std::process::id()));
    // A file that cannot be made (no such folder, say) fails here with its own name, not inside
    // the drawing library.
    std::fs::File::create(&tmp).with_context(|| format!("cannot write {}", out.display()))?;
    let size = draw::size(groups, opts);
    let result = if ext == "png" {
        draw::draw(
            &text::Typeset(BitMapBackend::new(&tmp, size)).into_drawing_area(),
            groups,
            opts,
        )
        .map(drop)
    } else {
        draw::draw(&SVGBackend::new(&tmp, size).into_drawing_area(), groups, opts).map(drop)
    };
    match result.and_then(|_| std::fs::rename(&tmp, out).with_context(|| format!("cannot write {}", out.display()))) {
        Ok(()) => Ok(()),
        Err(e) => {
            let _ = std::fs::remove_file(&tmp);
            Err(e)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trailing_average_uses_what_is_there_at_the_start() {
        assert_eq!(trailing_average(&[2.0, 4.0, 6.0, 8.0], 2), vec![2.0, 3.0, 5.0, 7.0]);
        assert_eq!(trailing_average(&[1.0, 2.0], 1), vec![1.0, 2.0]);
    }

    #[test]
    fn band_is_the_sample_std_across_seeds() {
        let s = mean_and_band(&[vec![1.0, 10.0], vec![3.0]], Band::Std);
        assert_eq!(s[0].0, 2.0);
        assert!((s[0].2 - (2.0 + 2f64.sqrt())).abs() < 1e-12);
        // episode 2 has one run: no band
        assert_eq!(s[1], (10.0, 10.0, 10.0));
        let ci = mean_and_band(&[vec![1.0], vec![3.0], vec![5.0]], Band::Ci95);
        assert!(ci[0].1 >= 1.0 && ci[0].1 < 3.0 && ci[0].2 > 3.0 && ci[0].2 <= 5.0);
    }

    /// Runs whose returns jump between the cap and 0 every episode (a raw curve's sharpest
    /// turns), or a few times in thousands.
    fn zigzag_groups() -> Vec<Group> {
        let row = |e: usize, ret: f64| crate::run::record::EpisodeRow {
            episode: e,
            episode_return: ret,
            length: ret as usize,
            terminated: 1,
            truncated: 0,
            policy_loss: ret.sin(),
            value_loss: Some(ret.cos()),
            non_greedy_fraction: Some((e % 7) as f64 / 7.0),
            env: None,
            cumulative_steps: (e * 250) as u64,
            wall_seconds: 0.0,
        };
        let config = crate::config::test_config(crate::config::ParamKind::Linear, crate::config::ParamKind::Linear);
        let a = (1..=400)
            .map(|e| row(e, if e % 2 == 0 { 500.0 } else { 0.0 }))
            .collect();
        let b = (1..=3000)
            .map(|e| row(e, if e % 997 == 0 { 0.0 } else { 500.0 - (e % 3) as f64 }))
            .collect();
        vec![
            Group {
                config: config.clone(),
                runs: vec![a],
            },
            Group {
                config: RunConfig { gamma: 0.98, ..config },
                runs: vec![b],
            },
        ]
    }

    /// No pixel of a series' colour lies outside its plotting rectangle (the legend under the
    /// plot aside), for every kind of figure, on episodes and on steps.
    #[test]
    fn series_stay_inside_the_plotting_area() {
        register_font().expect("font");
        let groups = zigzag_groups();
        for (kind, x) in [
            (Kind::Curves, Axis::Episodes),
            (Kind::Curves, Axis::Steps),
            (Kind::Exploration, Axis::Episodes),
            (Kind::Losses, Axis::Steps),
        ] {
            let opts = PlotOptions {
                kind,
                x,
                smooth: 1,
                band: Band::Std,
                title: None,
                hlines: vec![(250.0, "half".into())],
            };
            let (w, h) = draw::size(&groups, &opts);
            let mut buf = vec![0u8; (w * h * 3) as usize];
            let rects = {
                let area = text::Typeset(BitMapBackend::with_buffer(&mut buf, (w, h))).into_drawing_area();
                draw::draw(&area, &groups, &opts).expect("drawn")
            };
            let series: Vec<[u8; 3]> = draw::COLOURS[..4].iter().map(|c| [c.0, c.1, c.2]).collect();
            let mut outside = 0;
            for y in 0..draw::PLOT_ROWS as i32 {
                for x in 0..w as i32 {
                    let i = ((y as u32 * w + x as u32) * 3) as usize;
                    let inside = rects.iter().any(|(xs, ys)| xs.contains(&x) && ys.contains(&y));
                    if !inside && series.iter().any(|c| buf[i..i + 3] == c[..]) {
                        outside += 1;
                    }
                }
            }
            assert_eq!(outside, 0, "{kind:?} on {x:?}: series pixels outside the plotting area");
        }
    }

    #[test]
    fn ticks_read_as_numbers() {
        for (v, want) in [
            (100.0, "100"),
            (10000.0, "10k"),
            (25000.0, "25k"),
            (1.5e6, "1.5M"),
            (1e6, "1M"),
            (0.25, "0.25"),
            (-12.5, "-12.5"),
            (0.0, "0"),
            (12345.0, "12345"),
        ] {
            assert_eq!(draw::tick(&v), want, "{v}");
        }
    }

    /// The legend names the algorithm's own settings as SB3 does, γ where it differs, and a
    /// rollout algorithm's one learning rate with its schedule.
    #[test]
    fn the_legend_names_what_differs() {
        let groups = zigzag_groups();
        let l = labels(&groups);
        assert!(l[0].contains("γ=0.99") && l[1].contains("γ=0.98"), "{l:?}");
        let ppo = |lr| {
            let mut c = crate::config::TrainSettings {
                algo: crate::config::Algo::Ppo,
                learning_rate: Some((lr, crate::config::Schedule::Linear)),
                ..crate::config::TrainSettings::new(crate::env::EnvKind::Cartpole)
            }
            .config()
            .expect("a config");
            c.seed = 0;
            Group {
                config: c,
                runs: vec![Vec::new()],
            }
        };
        let l = labels(&[ppo(0.001), ppo(0.0003)]);
        assert!(
            l[0].contains("learning_rate=lin_0.001") && !l[0].contains("α_θ"),
            "{l:?}"
        );
    }
}
