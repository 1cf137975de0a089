//! The stratified bootstrap (Agarwal et al. 2021): each task's runs are resampled with
//! replacement, tasks kept, and a statistic's percentile interval is read off its replicates.
//! Every draw comes from the report's own seeded stream, so a report is reproducible bit for bit.

use rand::rngs::StdRng;
use rand::RngExt;

/// A point estimate and its interval.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Interval {
    pub estimate: f64,
    pub lower: f64,
    pub upper: f64,
}

/// The q-quantile (q in [0, 1]) of sorted values, linearly interpolated between order
/// statistics as NumPy's default `percentile` does.
pub fn quantile(sorted: &[f64], q: f64) -> f64 {
    let h = q * (sorted.len() - 1) as f64;
    let (lo, hi) = (h.floor() as usize, h.ceil() as usize);
    sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo])
}

/// The percentile interval of `confidence` (e.g. 0.95) over `replicates` (sorted in place).
pub fn percentile_interval(replicates: &mut [f64], confidence: f64) -> (f64, f64) {
    replicates.sort_by(f64::total_cmp);
    let tail = (1.0 - confidence) / 2.0;
    (quantile(replicates, tail), quantile(replicates, 1.0 - tail))
}

/// One stratified resample of `scores` (per task, its runs) into `out`, of the same shape.
pub fn resample(scores: &[Vec<f64>], rng: &mut StdRng, out: &mut Vec<Vec<f64>>) {
    out.resize_with(scores.len(), Vec::new);
    for (runs, drawn) in scores.iter().zip(out.iter_mut()) {
        drawn.clear();
        drawn.extend((0..runs.len()).map(|_| runs[rng.random_range(0..runs.len())]));
    }
}

/// The statistic `stat` (which writes K values) of `samples`, with the percentile interval of
/// each value over `reps` replicates; `draw` makes one replicate's samples from the originals.
fn intervals<S>(
    samples: &S,
    reps: usize,
    confidence: f64,
    mut draw: impl FnMut(&S, &mut S),
    mut stat: impl FnMut(&S, &mut Vec<f64>),
    mut scratch: S,
) -> Vec<Interval> {
    let mut values = Vec::new();
    stat(samples, &mut values);
    let estimates = values.clone();
    let mut replicates = vec![Vec::with_capacity(reps); estimates.len()];
    for _ in 0..reps {
        draw(samples, &mut scratch);
        values.clear();
        stat(&scratch, &mut values);
        for (r, &v) in replicates.iter_mut().zip(&values) {
            r.push(v);
        }
    }
    estimates
        .into_iter()
        .zip(replicates.iter_mut())
        .map(|(estimate, r)| {
            let (lower, upper) = percentile_interval(r, confidence);
            Interval { estimate, lower, upper }
        })
        .collect()
}

/// `stat` of one method's `scores`, each value with its stratified-bootstrap interval.
pub fn stratified(
    scores: &[Vec<f64>],
    reps: usize,
    confidence: f64,
    rng: &mut StdRng,
    mut stat: impl FnMut(&[Vec<f64>], &mut Vec<f64>),
) -> Vec<Interval> {
    let samples = scores.to_vec();
    intervals(
        &samples,
        reps,
        confidence,
        |s, out| resample(s, rng, out),
        |s, out| stat(s, out),
        Vec::new(),
    )
}

/// `stat` of two methods' scores, each value with the interval of an independent stratified
/// bootstrap of each method (rliable's `StratifiedIndependentBootstrap`).
pub fn stratified_pair(
    x: &[Vec<f64>],
    y: &[Vec<f64>],
    reps: usize,
    confidence: f64,
    rng: &mut StdRng,
    mut stat: impl FnMut(&[Vec<f64>], &[Vec<f64>], &mut Vec<f64>),
) -> Vec<Interval> {
    let samples = (x.to_vec(), y.to_vec());
    intervals(
        &samples,
        reps,
        confidence,
        |(x, y), (xs, ys)| {
            resample(x, rng, xs);
            resample(y, rng, ys);
        },
        |(x, y), out| stat(x, y, out),
        (Vec::new(), Vec::new()),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::{stream, Stream};
    use crate::stats::mean;

    #[test]
    fn quantiles_interpolate_as_numpy() {
        let v = [1.0, 2.0, 3.0, 4.0];
        // np.percentile([1, 2, 3, 4], [0, 2.5, 50, 97.5, 100]) = 1, 1.075, 2.5, 3.925, 4.
        let q = [0.0, 0.025, 0.5, 0.975, 1.0].map(|q| quantile(&v, q));
        let expected = [1.0, 1.075, 2.5, 3.925, 4.0];
        for (a, b) in q.iter().zip(expected) {
            assert!((a - b).abs() < 1e-12, "{q:?}");
        }
    }

    /// A resample keeps each task's run count and draws only that task's values.
    #[test]
    fn resampling_stays_within_each_task() {
        let scores = vec![vec![1.0, 2.0, 3.0], vec![10.0, 20.0]];
        let mut rng = stream(0, Stream::Bootstrap, 0);
        let mut out = Vec::new();
        let mut seen = [false; 5];
        for _ in 0..200 {
            resample(&scores, &mut rng, &mut out);
            assert_eq!((out[0].len(), out[1].len()), (3, 2));
            for (t, runs) in out.iter().enumerate() {
                for x in runs {
                    let i = scores[t].iter().position(|y| y == x).expect("a value of its own task");
                    seen[[0, 3][t] + i] = true;
                }
            }
        }
        assert!(seen.iter().all(|&s| s), "every run is drawn sometimes");
    }

    /// The 95 % percentile interval of the mean of 50 draws from U(0, 1) covers the true mean
    /// ½ in about 95 % of 1,000 repetitions (seeded, so the count is fixed).
    #[test]
    fn the_interval_of_a_mean_covers_the_truth_about_95_percent_of_the_time() {
        let mut data_rng = stream(1, Stream::Bootstrap, 1);
        let mut rng = stream(1, Stream::Bootstrap, 2);
        let mut covered = 0;
        let repetitions = 1000;
        for _ in 0..repetitions {
            let sample: Vec<f64> = (0..50).map(|_| data_rng.random::<f64>()).collect();
            let ci = stratified(&[sample], 1000, 0.95, &mut rng, |s, out| out.push(mean(&s[0])))[0];
            covered += (ci.lower <= 0.5 && 0.5 <= ci.upper) as usize;
        }
        let rate = covered as f64 / repetitions as f64;
        assert!((0.92..=0.975).contains(&rate), "coverage {rate}");
    }

    #[test]
    fn the_same_seed_gives_the_same_interval() {
        let scores = vec![
            (0..20).map(|i| (i as f64 * 0.37).sin()).collect::<Vec<_>>(),
            vec![0.3, 0.2, 0.8],
        ];
        let run = |seed| {
            let mut rng = stream(seed, Stream::Bootstrap, 0);
            stratified(&scores, 500, 0.95, &mut rng, |s, out| {
                out.push(mean(&s[0]) + mean(&s[1]))
            })
        };
        assert_eq!(run(3), run(3));
        assert_ne!(run(3), run(4));
    }
}
