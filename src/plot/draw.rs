//! Drawing the figures: one function per kind, on what every kind shares (title, legend labels,
//! the episode axis, colours and bands).

use super::{labels, mean_and_band, trailing_average, Axis, Band, Group, Kind, PlotOptions};
use crate::bail_usage;
use crate::run::record::EpisodeRow;
use anyhow::{anyhow, Result};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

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

/// A plotting area's pixels: columns and rows.
pub(super) type PixelRect = (std::ops::Range<i32>, std::ops::Range<i32>);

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
    legend: &mut Vec<Entry>,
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
    let (xr, yr) = (chart.x_range(), chart.y_range());
    let pixels = chart.plotting_area().dim_in_pixel();
    for (i, (s, label)) in series.iter().zip(labels).enumerate() {
        let c = COLOURS[i % COLOURS.len()];
        let points: Vec<(f64, f64)> = s.iter().enumerate().map(|(e, p)| (x(i, e), p.0)).collect();
        chart
            .draw_series(segments(&points, (&xr, &yr), pixels, c.stroke_width(2)))
            .map_err(err)?;
        legend.push(Entry {
            label: label.clone(),
            colour: c,
            dashed: false,
        });
    }
    Ok(())
}

/// A line through `points`, as its segments each clipped to the plotting area of `pixels`,
/// inset by half the stroke so that no pixel of it falls outside. A thick line drawn as one
/// path is joined by mitres, which at the sharp turns of a raw curve reach far past its points
/// (through the axes, to the image's edge); segments apart have no joins.
fn segments(
    points: &[(f64, f64)],
    (xr, yr): (&std::ops::Range<f64>, &std::ops::Range<f64>),
    pixels: (u32, u32),
    style: ShapeStyle,
) -> Vec<PathElement<(f64, f64)>> {
    // Half the stroke, and half a pixel for the rounding of its edge.
    let half = (style.stroke_width as f64 + 1.0) / 2.0;
    let inset = |r: &std::ops::Range<f64>, px: u32| {
        let d = (r.end - r.start) * half / px.max(1) as f64;
        (r.start + d)..(r.end - d)
    };
    let (xr, yr) = (inset(xr, pixels.0), inset(yr, pixels.1));
    points
        .windows(2)
        .filter_map(|w| clip(w[0], w[1], &xr, &yr))
        .map(|(a, b)| PathElement::new(vec![a, b], style))
        .collect()
}

/// The part of the segment a–b inside the rectangle xr × yr (Liang–Barsky); none if no part is,
/// or a point is not finite.
fn clip(
    a: (f64, f64),
    b: (f64, f64),
    xr: &std::ops::Range<f64>,
    yr: &std::ops::Range<f64>,
) -> Option<((f64, f64), (f64, f64))> {
    if ![a.0, a.1, b.0, b.1].iter().all(|v| v.is_finite()) {
        return None;
    }
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [
        (-dx, a.0 - xr.start),
        (dx, xr.end - a.0),
        (-dy, a.1 - yr.start),
        (dy, yr.end - a.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let t = q / p;
            if p < 0.0 {
                t0 = t0.max(t);
            } else {
                t1 = t1.min(t);
            }
        }
    }
    (t0 <= t1).then_some(((a.0 + t0 * dx, a.1 + t0 * dy), (a.0 + t1 * dx, a.1 + t1 * dy)))
}

/// A tick's label: an integer as one ("100", not "100.0"), a large count short ("20k", "1.5M"),
/// anything else to three significant digits.
pub(super) fn tick(v: &f64) -> String {
    let v = *v;
    let a = v.abs();
    let trim = |s: String| {
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    };
    if a >= 1e6 && (v / 1e5).fract() == 0.0 {
        format!("{}M", trim(format!("{:.1}", v / 1e6)))
    } else if a >= 1e4 && (v / 100.0).fract() == 0.0 {
        format!("{}k", trim(format!("{:.1}", v / 1e3)))
    } else if v.fract() == 0.0 || a >= 100.0 {
        format!("{v:.0}")
    } else if a == 0.0 {
        "0".to_string()
    } else {
        let decimals = (2 - a.log10().floor() as i32).max(0) as usize;
        trim(format!("{v:.decimals$}"))
    }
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

/// Draw the figure; the plotting areas' pixels, where every series lies.
pub(super) fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    groups: &[Group],
    opts: &PlotOptions,
) -> Result<Vec<PixelRect>>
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
    let per = match opts.x {
        Axis::Episodes => "per episode",
        Axis::Steps => "against environment steps",
    };
    let what = match opts.kind {
        Kind::Curves => format!("return {per}"),
        Kind::Exploration => "return and fraction of non-greedy actions per episode".to_string(),
        Kind::Losses => format!("policy and value losses {per}"),
    };
    // The task and its cap where every run shares them, and the algorithm where it is one.
    let c0 = &groups[0].config;
    let task = groups
        .iter()
        .all(|g| g.config.task_name() == c0.task_name() && g.config.max_steps == c0.max_steps)
        .then(|| format!("{} (cap {})", c0.task_name(), c0.max_steps));
    let algo = groups
        .iter()
        .all(|g| g.config.algo_kind() == c0.algo_kind())
        .then(|| c0.algo_kind().name());
    let default_title = match (task, algo) {
        (Some(task), Some(algo)) => format!("{task}, {algo}: {what}"),
        (Some(task), None) => format!("{task}: {what}"),
        (None, _) => {
            let mut what = what;
            what[..1].make_ascii_uppercase();
            what
        }
    };
    let frame = Frame {
        title: opts.title.clone().unwrap_or(default_title),
        labels,
        episodes,
    };
    let (plot, legend_area) = root.split_vertically(PLOT_ROWS);
    let (areas, legend) = match opts.kind {
        Kind::Curves => draw_curves(&plot, groups, opts, &frame)?,
        Kind::Exploration => draw_exploration(&plot, groups, opts, &frame)?,
        Kind::Losses => draw_losses(&plot, groups, opts, &frame)?,
    };
    draw_legend(&legend_area, &legend)?;
    root.present().map_err(err)?;
    Ok(areas)
}

/// The rows of a figure above its legend.
pub(super) const PLOT_ROWS: u32 = 720;

/// A figure's pixels: the plot's, and its legend's rows under them.
pub(super) fn size(groups: &[Group], opts: &PlotOptions) -> (u32, u32) {
    (1200, PLOT_ROWS + legend_height(legend_entries(groups, opts)))
}

/// The legend's entries of a figure of `groups`: a line per group (two with the exploration
/// plot's second axis), and each reference line.
fn legend_entries(groups: &[Group], opts: &PlotOptions) -> usize {
    match opts.kind {
        Kind::Curves => groups.len() + opts.hlines.len(),
        Kind::Exploration => 2 * groups.len(),
        Kind::Losses => groups.len(),
    }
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
) -> Result<(Vec<PixelRect>, Vec<Entry>)>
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
        .x_label_formatter(&tick)
        .y_label_formatter(&tick)
        .label_style(("sans-serif", 18))
        .axis_desc_style(("sans-serif", 20))
        .draw()
        .map_err(err)?;
    let mut legend = Vec::new();
    draw_mean_lines(&mut chart, &series, labels, xs.as_deref(), &mut legend)?;
    for (v, label) in &opts.hlines {
        let line = DashedLineSeries::new([(x_lo, *v), (x_hi, *v)], 8, 5, BLACK.stroke_width(2));
        chart.draw_series(line).map_err(err)?;
        legend.push(Entry {
            label: label.clone(),
            colour: BLACK,
            dashed: true,
        });
    }
    Ok((vec![chart.plotting_area().get_pixel_range()], legend))
}

/// Return (left axis) and the fraction of non-greedy actions (right axis).
fn draw_exploration<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    groups: &[Group],
    opts: &PlotOptions,
    frame: &Frame,
) -> Result<(Vec<PixelRect>, Vec<Entry>)>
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
        .x_label_formatter(&tick)
        .y_label_formatter(&tick)
        .label_style(("sans-serif", 18))
        .axis_desc_style(("sans-serif", 20))
        .draw()
        .map_err(err)?;
    chart
        .configure_secondary_axes()
        .y_desc("fraction of non-greedy actions")
        .y_label_formatter(&tick)
        .label_style(("sans-serif", 18))
        .axis_desc_style(("sans-serif", 20))
        .draw()
        .map_err(err)?;
    let (xr, yr) = (chart.x_range(), chart.y_range());
    let pixels = chart.plotting_area().dim_in_pixel();
    let points = |s: &[(f64, f64, f64)]| -> Vec<(f64, f64)> {
        s.iter().enumerate().map(|(e, p)| ((e + 1) as f64, p.0)).collect()
    };
    let mut legend = Vec::new();
    for (i, label) in labels.iter().enumerate() {
        let c = COLOURS[(2 * i) % COLOURS.len()];
        let c2 = COLOURS[(2 * i + 1) % COLOURS.len()];
        chart
            .draw_series(segments(&points(&ret[i]), (&xr, &yr), pixels, c.stroke_width(2)))
            .map_err(err)?;
        chart
            .draw_secondary_series(segments(
                &points(&frac[i]),
                (&xr, &(0.0..1.0)),
                pixels,
                c2.stroke_width(2),
            ))
            .map_err(err)?;
        legend.push(Entry {
            label: format!("return (left): {label}"),
            colour: c,
            dashed: false,
        });
        legend.push(Entry {
            label: format!("non-greedy fraction (right): {label}"),
            colour: c2,
            dashed: false,
        });
    }
    Ok((vec![chart.plotting_area().get_pixel_range()], legend))
}

/// Mean policy loss (top) and value loss (bottom) per episode.
fn draw_losses<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    groups: &[Group],
    opts: &PlotOptions,
    frame: &Frame,
) -> Result<(Vec<PixelRect>, Vec<Entry>)>
where
    DB::ErrorType: 'static,
{
    let (title, labels, episodes) = (&frame.title, &frame.labels, frame.episodes);
    let (top, bottom) = root.split_vertically(root.dim_in_pixel().1 / 2);
    let mut rects = Vec::new();
    let mut legend = Vec::new();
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
            .x_label_formatter(&tick)
            .y_label_formatter(&tick)
            .label_style(("sans-serif", 16))
            .axis_desc_style(("sans-serif", 18))
            .draw()
            .map_err(err)?;
        // Each group once in the legend: the value panel's lines are the policy panel's colours.
        let mut entries = Vec::new();
        draw_mean_lines(&mut chart, &series, &labels, xs.as_deref(), &mut entries)?;
        if legend.is_empty() {
            legend = entries;
        }
        rects.push(chart.plotting_area().get_pixel_range());
    }
    Ok((rects, legend))
}

/// One line of the legend.
pub(super) struct Entry {
    label: String,
    colour: RGBColor,
    dashed: bool,
}

/// Rows of the legend under the plot, one entry a row.
const LEGEND_ROW: u32 = 24;

/// The legend's height for `entries` entries.
fn legend_height(entries: usize) -> u32 {
    if entries == 0 {
        0
    } else {
        entries as u32 * LEGEND_ROW + 16
    }
}

/// The legend under the plot, where it covers no data: a sample of each line and its label.
fn draw_legend<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, legend: &[Entry]) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let font = ("sans-serif", 17).into_font().color(&BLACK);
    for (i, e) in legend.iter().enumerate() {
        let y = 8 + (i as u32 * LEGEND_ROW + LEGEND_ROW / 2) as i32;
        let (x0, x1) = (100, 136);
        if e.dashed {
            for x in (x0..x1).step_by(12) {
                area.draw(&PathElement::new(
                    vec![(x, y), ((x + 7).min(x1), y)],
                    e.colour.stroke_width(2),
                ))
                .map_err(err)?;
            }
        } else {
            area.draw(&PathElement::new(vec![(x0, y), (x1, y)], e.colour.stroke_width(3)))
                .map_err(err)?;
        }
        area.draw(&Text::new(
            e.label.clone(),
            (x1 + 10, y),
            font.clone().pos(Pos::new(HPos::Left, VPos::Center)),
        ))
        .map_err(err)?;
    }
    Ok(())
}
