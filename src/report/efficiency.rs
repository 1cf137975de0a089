//! Sample-efficiency curves: the IQM of normalised scores at K points of training, with
//! stratified-bootstrap bands resampled independently at each point (as rliable's curves).

use super::methods::{Method, Task};
use super::normalize::Anchors;
use super::{aggregate, Axis};
use crate::stats::bootstrap::{self, Interval};
use rand::rngs::StdRng;

/// The trailing window a curve point scores a run by: its last 100 episodes (fewer early on).
pub const WINDOW: usize = 100;

/// The mean return of a run's last [`WINDOW`] episodes among its first `done`.
fn trailing(returns: &[f64], done: usize) -> f64 {
    let done = done.clamp(1, returns.len());
    let from = done.saturating_sub(WINDOW);
    crate::stats::mean(&returns[from..done])
}

/// The x of each of `points` points: evenly spaced up to the shortest run's end (episodes or
/// environment steps), the last at that end.
fn grid(method: &Method, axis: Axis, points: usize) -> Vec<u64> {
    let end = method
        .tasks
        .iter()
        .flat_map(|t| &t.runs)
        .map(|r| match axis {
            Axis::Episodes => r.returns.len() as u64,
            Axis::Steps => r.cumulative_steps.last().copied().unwrap_or(0),
        })
        .min()
        .unwrap_or(0);
    let mut xs: Vec<u64> = (1..=points as u64).map(|k| (k * end).div_ceil(points as u64)).collect();
    xs.dedup();
    xs.retain(|&x| x > 0);
    xs
}

/// The IQM curve of `method` and its bands.
pub fn curve(
    method: &Method,
    anchor: &dyn Fn(&Task) -> Anchors,
    axis: Axis,
    points: usize,
    reps: usize,
    confidence: f64,
    rng: &mut StdRng,
) -> Vec<(u64, Interval)> {
    grid(method, axis, points)
        .into_iter()
        .map(|x| {
            let scores: Vec<Vec<f64>> = method
                .tasks
                .iter()
                .map(|t| {
                    t.runs
                        .iter()
                        .map(|r| {
                            let done = match axis {
                                Axis::Episodes => x as usize,
                                Axis::Steps => r.cumulative_steps.partition_point(|&s| s <= x),
                            };
                            anchor(t).normalize(trailing(&r.returns, done))
                        })
                        .collect()
                })
                .collect();
            let ci = bootstrap::stratified(&scores, reps, confidence, rng, |s, out| {
                let mut pooled: Vec<f64> = s.iter().flatten().copied().collect();
                out.push(aggregate::interquartile_mean(&mut pooled));
            })[0];
            (x, ci)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_point_scores_the_trailing_window() {
        let returns: Vec<f64> = (1..=250).map(f64::from).collect();
        assert_eq!(trailing(&returns, 1), 1.0);
        assert_eq!(trailing(&returns, 10), 5.5);
        // Episodes 101..=200.
        assert_eq!(trailing(&returns, 200), 150.5);
        assert_eq!(trailing(&returns, 0), 1.0, "no episode yet: the first");
    }
}
