//! A report's figures, in the style of rliable's: interval estimates of the four aggregates,
//! performance profiles and sample-efficiency curves with bands, and the probabilities of
//! improvement. PNG, drawn with the embedded font (as `pgrad plot`).

use super::aggregate::Metric;
use super::Report;
use crate::plot::text::Typeset;
use crate::plot::{register_font, COLOURS};
use anyhow::{anyhow, Context, Result};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

type Area<'a> = DrawingArea<Typeset<BitMapBackend<'a>>, Shift>;
/// A method's line: (x, estimate, lower, upper) at each point.
type Series = (String, Vec<(f64, f64, f64, f64)>);

fn err<E: std::fmt::Display>(e: E) -> anyhow::Error {
    anyhow!("drawing failed: {e}")
}

/// Draw into `out` through a temporary file, so the figure is whole or absent.
fn png(out: &Path, size: (u32, u32), draw: impl FnOnce(&Area) -> Result<()>) -> Result<()> {
    let tmp = out.with_extension(format!("tmp{}.png", std::process::id()));
    let result = {
        let area = Typeset(BitMapBackend::new(&tmp, size)).into_drawing_area();
        area.fill(&WHITE)
            .map_err(err)
            .and_then(|_| draw(&area))
            .and_then(|_| area.present().map_err(err))
    };
    match result.and_then(|_| std::fs::rename(&tmp, out).with_context(|| format!("cannot write {}", out.display()))) {
        Ok(()) => Ok(()),
        Err(e) => {
            let _ = std::fs::remove_file(&tmp);
            Err(e)
        }
    }
}

/// (lo, hi) padded by 5 %, or (0, 1) for nothing finite.
fn span(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let pad = ((hi - lo) * 0.05).max(1e-3);
    (lo - pad, hi + pad)
}

type Chart<'a, 'b> = ChartContext<
    'a,
    Typeset<BitMapBackend<'b>>,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

/// An interval as a bar at height `y`, its estimate a black stroke across it.
fn interval_bar(chart: &mut Chart, y: f64, (estimate, lower, upper): (f64, f64, f64), c: RGBColor) -> Result<()> {
    chart
        .draw_series(std::iter::once(Rectangle::new(
            [(lower, y - 0.3), (upper, y + 0.3)],
            c.mix(0.6).filled(),
        )))
        .map_err(err)?;
    chart
        .draw_series(std::iter::once(PathElement::new(
            vec![(estimate, y - 0.3), (estimate, y + 0.3)],
            BLACK.stroke_width(3),
        )))
        .map_err(err)?;
    Ok(())
}

/// How the intervals were made, for an axis: "95 % stratified-bootstrap CIs".
fn confidence(report: &Report) -> String {
    format!("{:.0} % stratified-bootstrap CIs", report.options.confidence * 100.0)
}

/// One panel per aggregate: each method's estimate and its interval as a bar.
fn aggregates(report: &Report, area: &Area) -> Result<()> {
    let names: Vec<&str> = report.methods.iter().map(|m| m.name.as_str()).collect();
    let panels = area.split_evenly((1, Metric::ALL.len()));
    for (metric, panel) in Metric::ALL.iter().zip(&panels) {
        let rows: Vec<_> = report.aggregates.iter().filter(|a| a.metric == metric.name()).collect();
        let (lo, hi) = span(rows.iter().flat_map(|a| [a.lower, a.upper]));
        let n = names.len() as f64;
        let mut chart = ChartBuilder::on(panel)
            .caption(metric.title(), ("sans-serif", 26))
            .margin(12)
            .x_label_area_size(60)
            .y_label_area_size(if metric == &Metric::Iqm { 110 } else { 10 })
            .build_cartesian_2d(lo..hi, -0.5..n - 0.5)
            .map_err(err)?;
        chart
            .configure_mesh()
            .disable_y_mesh()
            .y_labels(names.len())
            .y_label_formatter(&|y| {
                let i = y.round();
                if (y - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < names.len() && metric == &Metric::Iqm {
                    names[i as usize].to_string()
                } else {
                    String::new()
                }
            })
            .x_labels(4)
            .x_desc(format!("normalised score, {}", confidence(report)))
            .label_style(("sans-serif", 16))
            .axis_desc_style(("sans-serif", 16))
            .draw()
            .map_err(err)?;
        for (i, name) in names.iter().enumerate() {
            let Some(a) = rows.iter().find(|a| a.method == *name) else {
                continue;
            };
            interval_bar(
                &mut chart,
                i as f64,
                (a.estimate, a.lower, a.upper),
                COLOURS[i % COLOURS.len()],
            )?;
        }
    }
    Ok(())
}

/// Series of (x, estimate, lower, upper) per method, as lines with bands.
fn bands(area: &Area, title: &str, x_desc: &str, y_desc: &str, series: &[Series]) -> Result<()> {
    let (x0, x1) = span(series.iter().flat_map(|(_, s)| s.iter().map(|p| p.0)));
    let (y0, y1) = span(series.iter().flat_map(|(_, s)| s.iter().flat_map(|p| [p.2, p.3])));
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 28))
        .margin(16)
        .x_label_area_size(50)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .label_style(("sans-serif", 18))
        .draw()
        .map_err(err)?;
    for (i, (name, s)) in series.iter().enumerate() {
        let c = COLOURS[i % COLOURS.len()];
        let mut poly: Vec<(f64, f64)> = s.iter().map(|p| (p.0, p.3)).collect();
        poly.extend(s.iter().rev().map(|p| (p.0, p.2)));
        chart
            .draw_series(std::iter::once(Polygon::new(poly, c.mix(0.2))))
            .map_err(err)?;
        chart
            .draw_series(LineSeries::new(s.iter().map(|p| (p.0, p.1)), c.stroke_width(3)))
            .map_err(err)?
            .label(name.as_str())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], c.stroke_width(3)));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 18))
        .draw()
        .map_err(err)
}

/// P(X > Y) of each pair (X before Y in the order given) as a bar with its estimate, 0.5 marked.
fn improvement(report: &Report, area: &Area) -> Result<()> {
    let order = |name: &str| report.methods.iter().position(|m| m.name == name).unwrap_or(0);
    let pairs: Vec<_> = report
        .improvement
        .iter()
        .filter(|r| order(&r.x) < order(&r.y))
        .collect();
    let n = pairs.len().max(1) as f64;
    let labels: Vec<String> = pairs.iter().map(|r| format!("P({} > {})", r.x, r.y)).collect();
    let mut chart = ChartBuilder::on(area)
        .caption("Probability of improvement", ("sans-serif", 28))
        .margin(16)
        .x_label_area_size(65)
        .y_label_area_size(240)
        .build_cartesian_2d(0.0..1.0, -0.5..n - 0.5)
        .map_err(err)?;
    chart
        .configure_mesh()
        .disable_y_mesh()
        .y_labels(pairs.len().max(1))
        .y_label_formatter(&|y| {
            let i = y.round();
            if (y - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < labels.len() {
                labels[i as usize].clone()
            } else {
                String::new()
            }
        })
        .x_desc(format!(
            "P(X > Y): the probability that a run of X scores above one of Y, {}",
            confidence(report)
        ))
        .axis_desc_style(("sans-serif", 18))
        .label_style(("sans-serif", 18))
        .draw()
        .map_err(err)?;
    chart
        .draw_series(std::iter::once(PathElement::new(
            vec![(0.5, -0.5), (0.5, n - 0.5)],
            BLACK.mix(0.5).stroke_width(2),
        )))
        .map_err(err)?;
    for (i, r) in pairs.iter().enumerate() {
        let c = COLOURS[order(&r.x) % COLOURS.len()];
        interval_bar(&mut chart, i as f64, (r.estimate, r.lower, r.upper), c)?;
    }
    Ok(())
}

/// Every figure of `report` into `out`.
pub fn draw_all(report: &Report, out: &Path) -> Result<()> {
    register_font()?;
    png(
        &out.join("aggregates.png"),
        (1600, 360 + 40 * report.methods.len() as u32),
        |a| aggregates(report, a),
    )?;
    let per_method = |rows: &mut dyn Iterator<Item = (&str, (f64, f64, f64, f64))>| {
        let mut series: Vec<Series> = report.methods.iter().map(|m| (m.name.clone(), Vec::new())).collect();
        for (name, p) in rows {
            if let Some((_, s)) = series.iter_mut().find(|(n, _)| n == name) {
                s.push(p);
            }
        }
        series
    };
    let profile = |kind: &str| {
        per_method(
            &mut report
                .profiles
                .iter()
                .filter(|r| r.kind == kind)
                .map(|r| (r.method.as_str(), (r.tau, r.fraction, r.lower, r.upper))),
        )
    };
    let (runs, average) = (profile("runs"), profile("average"));
    let bands_of = confidence(report);
    png(&out.join("performance_profile.png"), (1800, 720), |a| {
        let (left, right) = a.split_horizontally(900);
        bands(
            &left,
            "Performance profile: runs",
            "normalised score τ",
            &format!("fraction of runs with score > τ ({bands_of})"),
            &runs,
        )?;
        bands(
            &right,
            "Performance profile: average over tasks",
            "normalised score τ",
            &format!("mean over tasks of the fraction > τ ({bands_of})"),
            &average,
        )
    })?;
    let curves = per_method(
        &mut report
            .efficiency
            .iter()
            .map(|r| (r.method.as_str(), (r.x as f64, r.iqm, r.lower, r.upper))),
    );
    let x_desc = match report.x() {
        super::Axis::Episodes => "episodes",
        super::Axis::Steps => "environment steps",
    };
    png(&out.join("sample_efficiency.png"), (1200, 720), |a| {
        bands(
            a,
            "Sample efficiency",
            x_desc,
            &format!("IQM normalised score, trailing 100 episodes ({})", confidence(report)),
            &curves,
        )
    })?;
    if report.methods.len() > 1 {
        png(
            &out.join("probability_of_improvement.png"),
            (1200, 200 + 60 * report.improvement.len() as u32 / 2),
            |a| improvement(report, a),
        )?;
    }
    Ok(())
}
