//! A reference table's numbers beside pgrad's (the study's Tables 1 and 2): for each row, is
//! the reference's single draw within 3 standard deviations of pgrad's mean over seeds?
//!
//! The study ran each configuration once, so its number is one draw from the distribution of
//! a run's mean return; pgrad's seeds estimate that distribution. A faithful reproduction puts
//! almost every reference number within 3 standard deviations of pgrad's mean, and a few near the
//! edge by chance.

use crate::bail_usage;
use crate::config::{RunConfig, SETTINGS};
use crate::error::Usage;
use crate::markdown::{self, column};
use crate::param::Hidden;
use crate::table::{Key, TableRow};
use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// How many standard deviations count as "within seed noise".
pub const WITHIN_STDS: f64 = 3.0;

/// One row of a reference table: the settings that pick a configuration (`None`: any) and its
/// mean return (and the standard deviation of the return within its run, if it has one).
#[derive(Clone, Debug, Deserialize)]
pub struct ReferenceRow {
    #[serde(default)]
    pub fourier_order: Option<usize>,
    pub alpha_theta: f64,
    /// Empty or absent: a run without a value.
    #[serde(default)]
    pub alpha_w: Option<f64>,
    #[serde(default)]
    pub hidden: Option<Hidden>,
    pub mean_return: f64,
    #[serde(default)]
    pub std_return: Option<f64>,
}

/// A reference row and the pgrad row of the same configuration.
#[derive(Clone, Debug, Serialize)]
pub struct Compared {
    pub fourier_order: Option<usize>,
    pub alpha_theta: f64,
    pub alpha_w: Option<f64>,
    #[serde(serialize_with = "crate::param::serialize_written")]
    pub hidden: Option<Hidden>,
    pub reference_mean: f64,
    pub reference_std: Option<f64>,
    pub seeds: usize,
    pub mean: f64,
    /// Sample standard deviation across seeds of the runs' mean returns.
    pub std: f64,
    pub min: f64,
    pub max: f64,
    /// (reference − mean) / std.
    pub z: f64,
    pub within: bool,
}

/// Read a reference table (CSV with a header: alpha_theta, alpha_w, mean_return, and optionally
/// fourier_order, hidden, std_return).
pub fn read_reference(path: &Path) -> Result<Vec<ReferenceRow>> {
    let mut reader = csv::Reader::from_path(path).with_context(|| Usage(format!("cannot read {}", path.display())))?;
    let rows: Vec<ReferenceRow> = reader.deserialize().collect::<Result<_, _>>().with_context(|| {
        Usage(format!(
            "{} is not a reference table (alpha_theta, alpha_w, mean_return, …)",
            path.display()
        ))
    })?;
    if rows.is_empty() {
        bail_usage!("{} has no rows", path.display());
    }
    Ok(rows)
}

fn same_step(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * a.abs().max(b.abs())
}

/// Each reference row beside pgrad's row of the same configuration, in the reference's order.
pub fn compare(rows: &[TableRow], reference: &[ReferenceRow]) -> Result<Vec<Compared>> {
    reference
        .iter()
        .map(|r| {
            let matches: Vec<&TableRow> = rows
                .iter()
                .filter(|t| {
                    same_step(t.alpha_theta, r.alpha_theta)
                        && match (t.alpha_w, r.alpha_w) {
                            (Some(a), Some(b)) => same_step(a, b),
                            (a, b) => a.is_none() && b.is_none(),
                        }
                        && r.fourier_order.is_none_or(|m| t.fourier_order == Some(m))
                        && r.hidden.as_ref().is_none_or(|h| t.hidden.as_ref() == Some(h))
                })
                .collect();
            let t = match matches[..] {
                [t] => t,
                [] => bail_usage!(
                    "no run matches the reference row M {:?}, α_θ {}, α_w {:?}",
                    r.fourier_order,
                    r.alpha_theta,
                    r.alpha_w
                ),
                _ => bail_usage!(
                    "{} configurations match the reference row M {:?}, α_θ {}, α_w {:?}: give more of its settings",
                    matches.len(),
                    r.fourier_order,
                    r.alpha_theta,
                    r.alpha_w
                ),
            };
            let z = if t.mean_return_std > 0.0 {
                (r.mean_return - t.mean_return) / t.mean_return_std
            } else if r.mean_return == t.mean_return {
                0.0
            } else {
                f64::INFINITY.copysign(r.mean_return - t.mean_return)
            };
            Ok(Compared {
                fourier_order: t.fourier_order,
                alpha_theta: t.alpha_theta,
                alpha_w: t.alpha_w,
                hidden: t.hidden.clone(),
                reference_mean: r.mean_return,
                reference_std: r.std_return,
                seeds: t.seeds,
                mean: t.mean_return,
                std: t.mean_return_std,
                min: t.mean_return_min,
                max: t.mean_return_max,
                z,
                within: z.abs() <= WITHIN_STDS,
            })
        })
        .collect()
}

/// The comparison as markdown, with the count of rows within seed noise on top.
pub fn markdown(compared: &[Compared], reference_name: &str) -> String {
    let within = compared.iter().filter(|c| c.within).count();
    let show_m = compared.iter().any(|c| c.fourier_order.is_some());
    let show_h = compared.iter().any(|c| c.hidden.is_some());
    let mut out = format!(
        "{within} of the {} numbers of {reference_name} lie within {WITHIN_STDS} standard deviations of pgrad's mean \
         over seeds (a run's mean return over its episodes; the standard deviation is across seeds).\n\n",
        compared.len()
    );
    let key = |c: &Compared| Key {
        fourier_order: c.fourier_order,
        alpha_theta: c.alpha_theta,
        alpha_w: c.alpha_w,
        hidden: c.hidden.clone(),
    };
    // The study's methods, each with its α_θ and α_w.
    let mut columns = Key::columns(show_m, show_h, false, key);
    columns.extend([
        column("study: mean (std within its run)", |c: &Compared| {
            match c.reference_std {
                Some(s) => format!("{:.2} ({s:.2})", c.reference_mean),
                None => format!("{:.2}", c.reference_mean),
            }
        }),
        column("pgrad: mean ± std over seeds", |c: &Compared| {
            format!("{:.2} ± {:.2}", c.mean, c.std)
        }),
        column("min", |c: &Compared| format!("{:.2}", c.min)),
        column("max", |c: &Compared| format!("{:.2}", c.max)),
        column("seeds", |c: &Compared| c.seeds.to_string()),
        column("(study − mean) / std", |c: &Compared| format!("{:+.2}", c.z)),
        column("within 3 std", |c: &Compared| {
            if c.within { "yes" } else { "**no**" }.into()
        }),
    ]);
    out.push_str(&markdown::table(&columns, compared));
    out
}

/// What `pgrad table` adds to a table: the comparison with a reference table
/// (`comparison.csv`, `comparison.md`) and the ablation against a baseline (`ablation.md`).
#[derive(Default)]
pub struct Extras {
    /// The comparison as CSV rows and as markdown.
    comparison: Option<(Vec<Compared>, String)>,
    ablation: Option<String>,
}

impl Extras {
    /// Read and match the reference table at `reference` and the one configuration under
    /// `baseline` against `rows`.
    pub fn new(rows: &[TableRow], reference: Option<&Path>, baseline: Option<&Path>) -> Result<Self> {
        let mut extras = Extras::default();
        if let Some(path) = reference {
            let compared = compare(rows, &read_reference(path)?)?;
            let name = path
                .file_stem()
                .map_or("reference".into(), |s| s.to_string_lossy().to_string());
            let text = markdown(&compared, &name);
            extras.comparison = Some((compared, text));
        }
        if let Some(dir) = baseline {
            let (runs, _) = crate::table::collect_runs(std::slice::from_ref(&dir.to_path_buf()))?;
            let base = crate::table::aggregate(&runs);
            let [baseline] = &base[..] else {
                bail_usage!(
                    "--baseline {} holds {} configurations, not one",
                    dir.display(),
                    base.len()
                );
            };
            let name = dir
                .file_name()
                .map_or_else(|| dir.display().to_string(), |n| n.to_string_lossy().to_string());
            extras.ablation = Some(ablation_markdown(rows, baseline, &name));
        }
        Ok(extras)
    }

    /// Write the files into `dir`.
    pub fn write(&self, dir: &Path) -> Result<()> {
        let write = |name: &str, bytes: &[u8]| {
            crate::run::fsio::write_atomic(&dir.join(name), bytes)
                .with_context(|| format!("cannot write {}", dir.join(name).display()))
        };
        if let Some((compared, text)) = &self.comparison {
            let mut w = csv::Writer::from_writer(Vec::new());
            for c in compared {
                w.serialize(c).context("cannot encode the comparison")?;
            }
            write(
                "comparison.csv",
                &w.into_inner().context("cannot encode the comparison")?,
            )?;
            write("comparison.md", text.as_bytes())?;
        }
        if let Some(text) = &self.ablation {
            write("ablation.md", text.as_bytes())?;
        }
        Ok(())
    }

    pub fn print(&self) {
        for text in [self.comparison.as_ref().map(|c| &c.1), self.ablation.as_ref()]
            .into_iter()
            .flatten()
        {
            println!("{text}");
        }
    }
}

/// What sets `row` apart from `baseline`: the study's choices it leaves out or adds, and any
/// other setting shown in tables that differs.
fn difference(row: &RunConfig, baseline: &RunConfig) -> String {
    let (mine, theirs) = (row.study.names(), baseline.study.names());
    let mut parts: Vec<String> = if mine.is_empty() && theirs.len() > 1 {
        vec!["the book: none of the study's choices".into()]
    } else {
        theirs
            .iter()
            .filter(|c| !mine.contains(c))
            .map(|c| format!("without {c}"))
            .collect()
    };
    parts.extend(mine.iter().filter(|c| !theirs.contains(c)).map(|c| format!("with {c}")));
    for s in SETTINGS
        .iter()
        .filter(|s| s.table.is_some() && s.table != Some("study"))
    {
        let (a, b) = ((s.shown)(row), (s.shown)(baseline));
        if a != b {
            parts.push(format!("{} {}", s.table.unwrap_or(""), a.unwrap_or_else(|| "–".into())));
        }
    }
    if parts.is_empty() {
        "the baseline".into()
    } else {
        parts.join(", ")
    }
}

/// An ablation: every configuration of `rows` against the one configuration of `baseline`, as
/// markdown (Δ = its mean return − the baseline's, and Δ over the standard error of that
/// difference across seeds).
pub fn ablation_markdown(rows: &[TableRow], baseline: &TableRow, baseline_name: &str) -> String {
    let mut out = format!(
        "Each configuration against {baseline_name} ({}; mean return {:.2} ± {:.2} over {} seeds). \
         Δ is its mean return minus the baseline's; Δ / se divides by the standard error of that difference \
         (√(s²/n + s_b²/n_b) over seeds).\n\n",
        baseline.config.study.names().join(", "),
        baseline.mean_return,
        baseline.mean_return_std,
        baseline.seeds
    );
    out.push_str(
        "| change | Mean Sum Rewards (± std over seeds) | Δ mean | Δ / se | last-100 mean | solved | seeds |\n|---|---|---|---|---|---|---|\n",
    );
    let se = |r: &TableRow| r.mean_return_std.powi(2) / r.seeds as f64;
    for r in rows {
        let delta = r.mean_return - baseline.mean_return;
        let spread = (se(r) + se(baseline)).sqrt();
        out.push_str(&format!(
            "| {} | {:.2} ± {:.2} | {:+.2} | {} | {:.2} ± {:.2} | {:.0}% | {} |\n",
            difference(&r.config, &baseline.config),
            r.mean_return,
            r.mean_return_std,
            delta,
            if spread > 0.0 {
                format!("{:+.1}", delta / spread)
            } else {
                "–".into()
            },
            r.last100_mean,
            r.last100_std,
            100.0 * r.solved_fraction,
            r.seeds
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::table::{aggregate, tests::run};

    /// Two configurations (α_θ 0.01 and 0.02, M 4, α_w 0.001), two seeds each.
    fn rows(means: [f64; 4]) -> Vec<TableRow> {
        let runs = [(0.01, 0), (0.01, 1), (0.02, 0), (0.02, 1)]
            .iter()
            .zip(means)
            .map(|(&(at, seed), m)| run(at, seed, m, 1.0, m, None, None))
            .collect::<Vec<_>>();
        aggregate(&runs)
    }

    fn reference(at: f64, mean: f64) -> ReferenceRow {
        ReferenceRow {
            fourier_order: Some(4),
            alpha_theta: at,
            alpha_w: Some(0.001),
            hidden: None,
            mean_return: mean,
            std_return: None,
        }
    }

    #[test]
    fn a_reference_number_is_within_three_stds_or_not() {
        // Seeds 145 and 155: mean 150, std √50 ≈ 7.07; 170 is 2.83 std away, 100 is 7.07.
        let c = compare(
            &rows([145.0, 155.0, 95.0, 105.0]),
            &[reference(0.01, 170.0), reference(0.02, 150.0)],
        )
        .expect("matches");
        assert_eq!((c[0].within, c[1].within), (true, false));
        assert!((c[0].z - 20.0 / 50f64.sqrt()).abs() < 1e-12, "{}", c[0].z);
        assert_eq!((c[0].min, c[0].max, c[0].seeds), (145.0, 155.0, 2));
        assert!(markdown(&c, "study").starts_with("1 of the 2 numbers of study"));
    }

    #[test]
    fn a_row_without_spread_is_within_only_when_equal() {
        let rows = rows([-500.0, -500.0, 1.0, 2.0]);
        assert!(compare(&rows, &[reference(0.01, -500.0)]).expect("matches")[0].within);
        assert!(!compare(&rows, &[reference(0.01, -499.0)]).expect("matches")[0].within);
    }

    #[test]
    fn a_reference_row_without_its_run_is_an_error() {
        let err = compare(&rows([1.0; 4]), &[reference(0.03, 1.0)]).expect_err("no run");
        assert!(err.to_string().contains("no run matches"), "{err}");
    }
}
