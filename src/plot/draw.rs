//! Drawing the figures: one function per kind, on what every kind shares (title, legend labels,
//! the episode axis, colours and bands).

use super::{labels, mean_and_band, trailing_average, Axis, Band, Group, Kind, PlotOptions};
use crate::bail_usage;
use crate::run::record::EpisodeRow;
use anyhow::{anyhow, Result};
use plotters::coord::Shift;
use plotters::prelude::*;

pub(crate) const COLOURS: [RGBColor; 10] = [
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
    xs: Option<&[Vec<f64>]>,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    // Episode e + 1 at point e, unless the points have x values of their own.
    let x = |i: usize, e: usize| xs.map_or((e + 1) as f64, |xs| xs[i][e]);
    for (i, s) in series.iter().enumerate() {
        let c = COLOURS[i % COLOURS.len()];
        if s.iter().any(|p| p.1 != p.2) {
            let mut poly: Vec<(f64, f64)> = s.iter().enumerate().map(|(e, p)| (x(i, e), p.2)).collect();
            poly.extend(s.iter().enumerate().rev().map(|(e, p)| (x(i, e), p.1)));
            chart
                .draw_series(std::iter::once(Polygon::new(poly, c.mix(0.18))))
                .map_err(err)?;
        }
    }
    for (i, (s, label)) in series.iter().zip(labels).enumerate() {
        let c = COLOURS[i % COLOURS.len()];
        chart
            .draw_series(LineSeries::new(
                s.iter().enumerate().map(|(e, p)| (x(i, e), p.0)),
                c.stroke_width(2),
            ))
            .map_err(err)?
            .label(label.as_str())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], c.stroke_width(3)));
    }
    Ok(())
}

fn err<E: std::fmt::Display>(e: E) -> anyhow::Error {
    anyhow!("drawing failed: {e}")
}

/// A group's curve of `f` (per episode) against environment steps: at each of [`STEP_POINTS`]
/// steps up to the shortest run's last episode, each run's (smoothed) `f` of the last episode it
/// had finished by then, from the first point where every run has finished one; the mean and
/// band over runs.
fn on_steps(group: &Group, opts: &PlotOptions, f: impl Fn(&EpisodeRow) -> f64) -> (Vec<(f64, f64, f64)>, Vec<f64>) {
    let smooth = smoothed(&group.runs, opts.smooth, f);
    let end = group
        .runs
        .iter()
        .map(|r| r.last().map_or(0, |row| row.cumulative_steps))
        .min()
        .unwrap_or(0);
    let start = group
        .runs
        .iter()
        .map(|r| r.first().map_or(0, |row| row.cumulative_steps))
        .max()
        .unwrap_or(0);
    let xs: Vec<u64> = (0..=STEP_POINTS as u64)
        .map(|j| start + (end.saturating_sub(start)) * j / STEP_POINTS as u64)
        .collect();
    let at: Vec<Vec<f64>> = group
        .runs
        .iter()
        .zip(&smooth)
        .map(|(rows, values)| {
            xs.iter()
                .map(|&x| values[rows.partition_point(|r| r.cumulative_steps <= x).max(1) - 1])
                .collect()
        })
        .collect();
    (
        mean_and_band(&at, opts.band),
        xs.into_iter().map(|x| x as f64).collect(),
    )
}

/// Points of a curve against environment steps.
const STEP_POINTS: usize = 200;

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

pub(super) fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    groups: &[Group],
    opts: &PlotOptions,
) -> DrawResult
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
        format!(
            "{}, {}: {}",
            c0.env,
            c0.algo_kind().name(),
            default_title.to_lowercase()
        )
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
    let (title, labels) = (&frame.title, &frame.labels);
    let (series, xs): (Vec<_>, Option<Vec<Vec<f64>>>) = match opts.x {
        Axis::Episodes => (
            groups
                .iter()
                .map(|g| mean_and_band(&smoothed(&g.runs, opts.smooth, |r| r.episode_return), opts.band))
                .collect(),
            None,
        ),
        Axis::Steps => {
            let (series, xs) = groups.iter().map(|g| on_steps(g, opts, |r| r.episode_return)).unzip();
            (series, Some(xs))
        }
    };
    let (x_lo, x_hi) = match &xs {
        None => (1.0, frame.episodes.max(2.0)),
        Some(xs) => (0.0, xs.iter().flatten().copied().fold(1.0, f64::max)),
    };
    let lines: Vec<Vec<(f64, f64, f64)>> = opts.hlines.iter().map(|&(v, _)| vec![(v, v, v)]).collect();
    let (lo, hi) = y_range(&[&series[..], &lines[..]].concat());
    let mut chart = ChartBuilder::on(root)
        .caption(title, ("sans-serif", 30))
        .margin(20)
        .x_label_area_size(55)
        .y_label_area_size(80)
        .build_cartesian_2d(x_lo..x_hi, lo..hi)
        .map_err(err)?;
    let x_desc = match opts.x {
        Axis::Episodes => "episode",
        Axis::Steps => "environment steps",
    };
    chart
        .configure_mesh()
        .x_desc(x_desc)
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
    draw_mean_lines(&mut chart, &series, labels, xs.as_deref())?;
    for (v, label) in &opts.hlines {
        let line = DashedLineSeries::new([(x_lo, *v), (x_hi, *v)], 8, 5, BLACK.stroke_width(2));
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
    let (title, labels, episodes) = (&frame.title, &frame.labels, frame.episodes);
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
    let (title, labels, episodes) = (&frame.title, &frame.labels, frame.episodes);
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
        let (series, xs): (Vec<_>, Option<Vec<Vec<f64>>>) = match opts.x {
            Axis::Episodes => (
                groups
                    .iter()
                    .filter(has)
                    .map(|g| mean_and_band(&smoothed(&g.runs, opts.smooth, f), opts.band))
                    .collect(),
                None,
            ),
            Axis::Steps => {
                let (series, xs) = groups.iter().filter(has).map(|g| on_steps(g, opts, f)).unzip();
                (series, Some(xs))
            }
        };
        let (x_lo, x_hi) = match &xs {
            None => (1.0, episodes.max(2.0)),
            Some(xs) => (0.0, xs.iter().flatten().copied().fold(1.0, f64::max)),
        };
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
            .build_cartesian_2d(x_lo..x_hi, lo..hi)
            .map_err(err)?;
        let x_desc = match opts.x {
            Axis::Episodes => "episode",
            Axis::Steps => "environment steps",
        };
        chart
            .configure_mesh()
            .x_desc(x_desc)
            .y_desc(format!("{name} ({})", smoothing_note(opts.smooth)))
            .x_label_formatter(&|v| format!("{v:.0}"))
            .label_style(("sans-serif", 16))
            .axis_desc_style(("sans-serif", 18))
            .draw()
            .map_err(err)?;
        draw_mean_lines(&mut chart, &series, &labels, xs.as_deref())?;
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
