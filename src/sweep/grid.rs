//! A sweep's grid: its axes (from flags or a TOML/JSON file), seed lists and run names.

use crate::config::parse_step_size;
use crate::error::Usage;
use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};
use std::path::Path;

use super::MAX_SWEEP_RUNS;

/// The axes of a sweep. Empty `hidden` means the base config's.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Grid {
    #[serde(default, deserialize_with = "step_sizes")]
    pub alpha_theta: Vec<f64>,
    #[serde(default, deserialize_with = "step_sizes")]
    pub alpha_w: Vec<f64>,
    #[serde(default)]
    pub fourier_order: Vec<usize>,
    #[serde(default)]
    pub hidden: Vec<crate::param::Hidden>,
    #[serde(default, deserialize_with = "seed_list")]
    pub seeds: Vec<u64>,
    /// The i-th α_θ goes with the i-th α_w (the study's network grids), instead of every
    /// combination.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub paired: bool,
}

impl Grid {
    /// The (α_θ, α_w) pairs of the grid, in order.
    pub fn step_sizes(&self) -> Vec<(f64, f64)> {
        if self.paired {
            self.alpha_theta
                .iter()
                .copied()
                .zip(self.alpha_w.iter().copied())
                .collect()
        } else {
            self.alpha_theta
                .iter()
                .flat_map(|&at| self.alpha_w.iter().map(move |&aw| (at, aw)))
                .collect()
        }
    }
}

#[derive(Deserialize)]
#[serde(untagged)]
enum NumberOrText {
    Number(f64),
    Text(String),
}

fn step_sizes<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Vec<f64>, D::Error> {
    let raw: Vec<NumberOrText> = Vec::deserialize(d)?;
    raw.into_iter()
        .map(|v| match v {
            NumberOrText::Number(x) => parse_step_size(&x.to_string()),
            NumberOrText::Text(s) => parse_step_size(&s),
        })
        .collect::<Result<_, _>>()
        .map_err(serde::de::Error::custom)
}

fn seed_list<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Vec<u64>, D::Error> {
    #[derive(Deserialize)]
    #[serde(untagged)]
    enum Seeds {
        List(Vec<u64>),
        Text(String),
    }
    match Seeds::deserialize(d)? {
        Seeds::List(v) => Ok(v),
        Seeds::Text(s) => parse_seeds(&s).map_err(serde::de::Error::custom),
    }
}

/// `0..5` (0 to 4), `3`, or comma-separated mixtures such as `0..3,7`.
pub fn parse_seeds(s: &str) -> Result<Vec<u64>, String> {
    let mut seeds = Vec::new();
    for part in s.split(',').map(str::trim).filter(|p| !p.is_empty()) {
        let bad = || format!("cannot read seeds {s:?}: use integers and ranges like 0..5");
        match part.split_once("..") {
            Some((a, b)) => {
                let (a, b): (u64, u64) = (
                    a.trim().parse().map_err(|_| bad())?,
                    b.trim().parse().map_err(|_| bad())?,
                );
                if b <= a {
                    return Err(format!("seed range {part:?} is empty (the end is exclusive)"));
                }
                if b - a > MAX_SWEEP_RUNS as u64 {
                    return Err(format!("seed range {part:?} has more than {MAX_SWEEP_RUNS} seeds"));
                }
                seeds.extend(a..b);
            }
            None => seeds.push(part.parse().map_err(|_| bad())?),
        }
    }
    if seeds.is_empty() {
        return Err("no seeds given".into());
    }
    Ok(seeds)
}

/// Read a grid file (TOML, or JSON when it ends in .json).
pub fn read_grid(path: &Path) -> Result<Grid> {
    let text =
        std::fs::read_to_string(path).with_context(|| Usage(format!("cannot read grid file {}", path.display())))?;
    let grid = if path.extension().is_some_and(|e| e == "json") {
        serde_json::from_str(&text).with_context(|| Usage(format!("grid file {}", path.display())))?
    } else {
        toml::from_str(&text).with_context(|| Usage(format!("grid file {}", path.display())))?
    };
    Ok(grid)
}

#[cfg(test)]
mod tests {
    use super::super::{parse_shard, Shard, Sweep};
    use super::*;
    use crate::config::run_name;

    #[test]
    fn seeds_parse_as_lists_and_exclusive_ranges() {
        assert_eq!(parse_seeds("0..5"), Ok(vec![0, 1, 2, 3, 4]));
        assert_eq!(parse_seeds("0..2,7, 9"), Ok(vec![0, 1, 7, 9]));
        assert!(parse_seeds("5..5").is_err());
        assert!(parse_seeds("a").is_err());
        assert!(parse_seeds("").is_err());
    }

    /// `--paired` zips the step sizes: the i-th α_θ with the i-th α_w, in order.
    #[test]
    fn a_paired_grid_zips_its_step_sizes() {
        let grid = Grid {
            alpha_theta: vec![0.1, 0.2, 0.3],
            alpha_w: vec![0.01, 0.02, 0.03],
            paired: true,
            ..Grid::default()
        };
        assert_eq!(grid.step_sizes(), vec![(0.1, 0.01), (0.2, 0.02), (0.3, 0.03)]);
        let crossed = Grid { paired: false, ..grid };
        assert_eq!(crossed.step_sizes().len(), 9);
        let sweep = Sweep {
            base: crate::run::checkpoint::tests_config(),
            grid: Grid {
                alpha_w: vec![0.01],
                fourier_order: vec![5],
                seeds: vec![0],
                ..crossed
            },
        };
        let uneven = Sweep {
            grid: Grid {
                paired: true,
                ..sweep.grid.clone()
            },
            ..sweep
        };
        assert!(uneven
            .validate()
            .expect_err("3 and 1")
            .to_string()
            .contains("--paired needs as many"));
    }

    #[test]
    fn shards_are_disjoint_and_cover_the_grid() {
        assert!(parse_shard("3/2").is_err() && parse_shard("0/2").is_err() && parse_shard("1/0").is_err());
        let base = crate::run::checkpoint::tests_config();
        let sweep = Sweep {
            base,
            grid: Grid {
                alpha_theta: vec![0.1, 0.2, 0.3],
                alpha_w: vec![0.01, 0.02],
                fourier_order: vec![5, 15],
                hidden: vec![],
                seeds: vec![0, 1],
                paired: false,
            },
        };
        let all: Vec<String> = sweep.runs().iter().map(run_name).collect();
        assert_eq!(all.len(), 24);
        let unique: std::collections::BTreeSet<_> = all.iter().collect();
        assert_eq!(unique.len(), 24, "run names must be distinct");
        for n in 1..=5 {
            let mut seen = Vec::new();
            for k in 1..=n {
                let s = Shard { k, n };
                seen.extend(
                    all.iter()
                        .enumerate()
                        .filter(|(i, _)| i % s.n == s.k - 1)
                        .map(|(_, r)| r.clone()),
                );
            }
            seen.sort();
            let mut expected = all.clone();
            expected.sort();
            assert_eq!(seen, expected, "n={n}");
        }
    }

    #[test]
    fn grid_files_accept_powers_and_seed_ranges() {
        let g: Grid =
            toml::from_str("alpha_theta = [0.01, \"2^-12\"]\nseeds = \"0..3\"\nfourier_order = [5]\n").expect("toml");
        assert_eq!(g.alpha_theta, vec![0.01, 1.0 / 4096.0]);
        assert_eq!(g.seeds, vec![0, 1, 2]);
        assert!(toml::from_str::<Grid>("alpha = [1]").is_err());
        assert!(toml::from_str::<Grid>("alpha_w = [-1]").is_err());
    }
}
