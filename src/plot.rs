//! Figures: learning curves (mean over seeds with a band), the exploration plot (return and the
//! fraction of non-greedy actions on two axes) and loss curves. PNG or SVG, drawn with plotters
//! and an embedded font, so a bare machine without fonts draws the same picture.

use crate::bail_usage;
use crate::config::{RunConfig, Setting, SETTINGS};
use crate::error::{usage, Usage};
use crate::run::record::{read_episodes, EpisodeRow};
use crate::run::{read_config, EPISODES_FILE};
use crate::stats::{group_by, mean, sample_std};
use anyhow::{anyhow, Context, Result};
use plotters::coord::Shift;
use plotters::prelude::*;
use rand::{RngExt, SeedableRng};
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
    /// 95% bootstrap confidence interval of the mean over seeds (2000 resamples, percentile).
    Ci95,
    None,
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
        bail_usage!(
            "no runs (folders with episodes.csv) in {}",
            dirs.iter()
                .map(|d| d.display().to_string())
                .collect::<Vec<_>>()
                .join(", ")
        );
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

/// Per episode: mean over the runs that reached it, and the band's lower and upper edges.
pub fn mean_and_band(series: &[Vec<f64>], band: Band) -> Vec<(f64, f64, f64)> {
    let len = series.iter().map(Vec::len).max().unwrap_or(0);
    let mut rng = rand::rngs::StdRng::seed_from_u64(0x9e3779b97f4a7c15);
    (0..len)
        .map(|i| {
            let xs: Vec<f64> = series.iter().filter_map(|s| s.get(i).copied()).collect();
            let n = xs.len() as f64;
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
                    let mut means: Vec<f64> = (0..2000)
                        .map(|_| (0..xs.len()).map(|_| xs[rng.random_range(0..xs.len())]).sum::<f64>() / n)
                        .collect();
                    means.sort_by(f64::total_cmp);
                    (m, means[50], means[1949])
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

const COLOURS: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

pub struct PlotOptions {
    pub kind: Kind,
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
    register_font()?;
    let ext = out.extension().and_then(|e| e.to_str()).map(str::to_lowercase);
    let name = out
        .file_name()
        .and_then(|n| n.to_str())
        .ok_or_else(|| usage("--out needs a file name"))?;
    let tmp = out.with_file_name(format!(
        ".{name}.tmp{}.{}",
        std::process::id(),
        ext.as_deref().unwrap_or("png")
    ));
    let size = (1200, 720);
    let result = match ext.as_deref() {
        Some("png") => draw(&BitMapBackend::new(&tmp, size).into_drawing_area(), groups, opts),
        Some("svg") => draw(&SVGBackend::new(&tmp, size).into_drawing_area(), groups, opts),
        _ => bail_usage!("--out must end in .png or .svg, got {}", out.display()),
    };
    match result.and_then(|_| std::fs::rename(&tmp, out).with_context(|| format!("cannot write {}", out.display()))) {
        Ok(()) => Ok(()),
        Err(e) => {
            let _ = std::fs::remove_file(&tmp);
            Err(e)
        }
    }
}

type DrawResult = Result<()>;

/// Each series' band (where it has one) first, then its mean line with a legend entry.
fn draw_mean_lines<DB: DrawingBackend>(
    chart: &mut ChartContext<
        '_,
        DB,
        Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
    >,
    series: &[Vec<(f64, f64, f64)>],
    labels: &[String],
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    for (i, s) in series.iter().enumerate() {
        let c = COLOURS[i % COLOURS.len()];
        if s.iter().any(|p| p.1 != p.2) {
            let mut poly: Vec<(f64, f64)> = s.iter().enumerate().map(|(e, p)| ((e + 1) as f64, p.2)).collect();
            poly.extend(s.iter().enumerate().rev().map(|(e, p)| ((e + 1) as f64, p.1)));
            chart
                .draw_series(std::iter::once(Polygon::new(poly, c.mix(0.18))))
                .map_err(err)?;
        }
    }
    for (i, (s, label)) in series.iter().zip(labels).enumerate() {
        let c = COLOURS[i % COLOURS.len()];
        chart
            .draw_series(LineSeries::new(
                s.iter().enumerate().map(|(e, p)| ((e + 1) as f64, p.0)),
                c.stroke_width(2),
            ))
            .map_err(err)?
            .label(label.as_str())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], c.stroke_width(3)));
    }
    Ok(())
}

fn err<E: std::fmt::Debug>(e: E) -> anyhow::Error {
    anyhow!("drawing failed: {e:?}")
}

fn smoothed(runs: &[Vec<EpisodeRow>], w: usize, f: impl Fn(&EpisodeRow) -> f64) -> Vec<Vec<f64>> {
    runs.iter()
        .map(|r| trailing_average(&r.iter().map(&f).collect::<Vec<_>>(), w))
        .collect()
}

fn y_range(series: &[Vec<(f64, f64, f64)>]) -> (f64, f64) {
    let lo = series.iter().flatten().map(|p| p.1).fold(f64::INFINITY, f64::min);
    let hi = series.iter().flatten().map(|p| p.2).fold(f64::NEG_INFINITY, f64::max);
    let (lo, hi) = if lo.is_finite() && hi.is_finite() {
        (lo, hi)
    } else {
        (0.0, 1.0)
    };
    let pad = ((hi - lo) * 0.05).max(1e-6);
    (lo - pad, hi + pad)
}

fn smoothing_note(w: usize) -> String {
    if w <= 1 {
        "raw".into()
    } else {
        format!("trailing mean over {w} episodes")
    }
}

fn band_note(band: Band, groups: &[Group]) -> String {
    if groups.iter().all(|g| g.runs.len() < 2) || band == Band::None {
        return String::new();
    }
    match band {
        Band::Std => "; band ±1 std over seeds".into(),
        _ => "; band 95% bootstrap CI of the mean".into(),
    }
}

fn draw<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, groups: &[Group], opts: &PlotOptions) -> DrawResult
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(err)?;
    let labels = labels(groups);
    let episodes = groups
        .iter()
        .flat_map(|g| g.runs.iter().map(Vec::len))
        .max()
        .unwrap_or(1) as f64;
    let default_title = match opts.kind {
        Kind::Curves => "Return per episode".to_string(),
        Kind::Exploration => "Return and fraction of non-greedy actions".to_string(),
        Kind::Losses => "Policy and value losses".to_string(),
    };
    let c0 = &groups[0].config;
    let shared = groups
        .iter()
        .all(|g| g.config.env == c0.env && g.config.algo == c0.algo);
    let default_title = if shared {
        format!("{}, {}: {}", c0.env, c0.algo.name(), default_title.to_lowercase())
    } else {
        default_title
    };
    let frame = Frame {
        title: opts.title.clone().unwrap_or(default_title),
        labels,
        episodes,
    };
    match opts.kind {
        Kind::Curves => draw_curves(root, groups, opts, &frame)?,
        Kind::Exploration => draw_exploration(root, groups, opts, &frame)?,
        Kind::Losses => draw_losses(root, groups, opts, &frame)?,
    }
    root.present().map_err(err)?;
    Ok(())
}

/// What every kind of figure shares: its title, the legend's labels and the episode axis.
struct Frame {
    title: String,
    labels: Vec<String>,
    episodes: f64,
}

/// Return per episode, one mean line per configuration with its band.
fn draw_curves<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    groups: &[Group],
    opts: &PlotOptions,
    frame: &Frame,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let Frame {
        title,
        labels,
        episodes,
    } = frame;
    let episodes = *episodes;
    let series: Vec<_> = groups
        .iter()
        .map(|g| mean_and_band(&smoothed(&g.runs, opts.smooth, |r| r.episode_return), opts.band))
        .collect();
    let lines: Vec<Vec<(f64, f64, f64)>> = opts.hlines.iter().map(|&(v, _)| vec![(v, v, v)]).collect();
    let (lo, hi) = y_range(&[&series[..], &lines[..]].concat());
    let mut chart = ChartBuilder::on(root)
        .caption(title, ("sans-serif", 30))
        .margin(20)
        .x_label_area_size(55)
        .y_label_area_size(80)
        .build_cartesian_2d(1.0..episodes.max(2.0), lo..hi)
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc("episode")
        .y_desc(format!(
            "return ({}{})",
            smoothing_note(opts.smooth),
            band_note(opts.band, groups)
        ))
        .x_label_formatter(&|v| format!("{v:.0}"))
        .y_label_formatter(&|v| format!("{v:.0}"))
        .label_style(("sans-serif", 18))
        .axis_desc_style(("sans-serif", 20))
        .draw()
        .map_err(err)?;
    draw_mean_lines(&mut chart, &series, labels)?;
    for (v, label) in &opts.hlines {
        let line = DashedLineSeries::new([(1.0, *v), (episodes.max(2.0), *v)], 8, 5, BLACK.stroke_width(2));
        chart
            .draw_series(line)
            .map_err(err)?
            .label(label.as_str())
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], BLACK.stroke_width(2)));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerRight)
        .label_font(("sans-serif", 17))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(err)?;
    Ok(())
}

/// Return (left axis) and the fraction of non-greedy actions (right axis).
fn draw_exploration<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    groups: &[Group],
    opts: &PlotOptions,
    frame: &Frame,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let Frame {
        title,
        labels,
        episodes,
    } = frame;
    let episodes = *episodes;
    let rows = || groups.iter().flat_map(|g| g.runs.iter().flatten());
    if rows().any(|r| r.non_greedy_fraction.is_none()) {
        bail_usage!("--kind exploration needs discrete actions: a run with a real action has no non-greedy fraction");
    }
    let ret: Vec<_> = groups
        .iter()
        .map(|g| mean_and_band(&smoothed(&g.runs, opts.smooth, |r| r.episode_return), Band::None))
        .collect();
    let frac: Vec<_> = groups
        .iter()
        .map(|g| {
            mean_and_band(
                &smoothed(&g.runs, opts.smooth, |r| r.non_greedy_fraction.unwrap_or(f64::NAN)),
                Band::None,
            )
        })
        .collect();
    let (lo, hi) = y_range(&ret);
    let mut chart = ChartBuilder::on(root)
        .caption(title, ("sans-serif", 30))
        .margin(20)
        .x_label_area_size(55)
        .y_label_area_size(80)
        .right_y_label_area_size(80)
        .build_cartesian_2d(1.0..episodes.max(2.0), lo..hi)
        .map_err(err)?
        .set_secondary_coord(1.0..episodes.max(2.0), 0.0..1.0);
    chart
        .configure_mesh()
        .x_desc("episode")
        .y_desc(format!("return ({})", smoothing_note(opts.smooth)))
        .x_label_formatter(&|v| format!("{v:.0}"))
        .y_label_formatter(&|v| format!("{v:.0}"))
        .label_style(("sans-serif", 18))
        .axis_desc_style(("sans-serif", 20))
        .draw()
        .map_err(err)?;
    chart
        .configure_secondary_axes()
        .y_desc("fraction of non-greedy actions")
        .label_style(("sans-serif", 18))
        .axis_desc_style(("sans-serif", 20))
        .draw()
        .map_err(err)?;
    for (i, label) in labels.iter().enumerate() {
        let c = COLOURS[(2 * i) % COLOURS.len()];
        let c2 = COLOURS[(2 * i + 1) % COLOURS.len()];
        chart
            .draw_series(LineSeries::new(
                ret[i].iter().enumerate().map(|(e, p)| ((e + 1) as f64, p.0)),
                c.stroke_width(2),
            ))
            .map_err(err)?
            .label(format!("return (left): {label}"))
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], c.stroke_width(3)));
        chart
            .draw_secondary_series(LineSeries::new(
                frac[i].iter().enumerate().map(|(e, p)| ((e + 1) as f64, p.0)),
                c2.stroke_width(2),
            ))
            .map_err(err)?
            .label(format!("non-greedy fraction (right): {label}"))
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], c2.stroke_width(3)));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::MiddleRight)
        .label_font(("sans-serif", 16))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(err)?;
    Ok(())
}

/// Mean policy loss (top) and value loss (bottom) per episode.
fn draw_losses<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    groups: &[Group],
    opts: &PlotOptions,
    frame: &Frame,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let Frame {
        title,
        labels,
        episodes,
    } = frame;
    let episodes = *episodes;
    let (top, bottom) = root.split_vertically(360);
    for (area, name, f) in [
        (
            &top,
            "policy loss",
            (|r: &EpisodeRow| r.policy_loss) as fn(&EpisodeRow) -> f64,
        ),
        (&bottom, "value loss", |r: &EpisodeRow| r.value_loss.unwrap_or(f64::NAN)),
    ] {
        // A group without a value (REINFORCE without baseline) has no value-loss line,
        // rather than a line of zeros.
        let has = |g: &&Group| name == "policy loss" || g.runs.iter().flatten().any(|r| r.value_loss.is_some());
        let series: Vec<_> = groups
            .iter()
            .filter(has)
            .map(|g| mean_and_band(&smoothed(&g.runs, opts.smooth, f), opts.band))
            .collect();
        let labels: Vec<String> = groups
            .iter()
            .zip(labels.iter())
            .filter(|(g, _)| has(g))
            .map(|(_, l)| l.clone())
            .collect();
        let (lo, hi) = y_range(&series);
        let caption = if name == "policy loss" {
            title.clone()
        } else {
            String::new()
        };
        let mut chart = ChartBuilder::on(area)
            .caption(caption, ("sans-serif", 28))
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(90)
            .build_cartesian_2d(1.0..episodes.max(2.0), lo..hi)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc("episode")
            .y_desc(format!("{name} ({})", smoothing_note(opts.smooth)))
            .x_label_formatter(&|v| format!("{v:.0}"))
            .label_style(("sans-serif", 16))
            .axis_desc_style(("sans-serif", 18))
            .draw()
            .map_err(err)?;
        draw_mean_lines(&mut chart, &series, &labels)?;
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .label_font(("sans-serif", 15))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()
            .map_err(err)?;
    }
    Ok(())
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
}
