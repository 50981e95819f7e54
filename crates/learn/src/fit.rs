//! Preconditions fitted to the demonstration (`--dmax auto`): dmax chosen from a grid by
//! blocked cross-validation of the held-out heading error, on the demonstration alone.
//!
//! The paper fixes dmax at 2 m. In a corridor narrower than about twice that, every wall is
//! near, every primitive is active on most steps, and straights, corners and doors share one
//! BAC and one weight vector (issue 28: 80–91% of the steps in a 2 m corridor). A dmax fitted
//! to the building splits them again. The choice uses what a user has, the demonstration:
//! never the judge, never ground truth.
//!
//! For each dmax of [`DMAX_GRID`], the first trace's steps are cut into [`FOLDS`] contiguous
//! blocks (blocked, because neighbouring steps are nearly the same: a random split would
//! test on steps the learner has all but seen). Each block in turn is held out: the
//! controller is learned from the other blocks (and every further trace, a correction, in
//! full) and drives open-loop over the held-out steps, every one of them, whatever its BAC
//! (a BAC never seen falls back as at run time, an empty one drives straight on). The score
//! of a fold is the mean heading error over its held-out steps.
//!
//! The paper's 2 m stays unless another dmax beats it by more than the noise of the
//! estimate: by more than one standard error of the fold-paired difference (the
//! one-standard-error rule, Hastie, Tibshirani and Friedman, *The Elements of Statistical
//! Learning*, §7.10, with the paper's setting as the default model). Of the dmax that do, the
//! one with the largest mean gain is chosen. (The plain argmin, tried first, picked 1 m in
//! the 4 m office on a gain of 0.1° and lost every left-cw subset of the quick sweep: 27 of
//! 93 → 0, 2026-12-22.) Every fold of every dmax draws from the same seed, so the comparison
//! is not one of random streams.

pub use crate::choice::{DmaxChoice, FoldScore};
use crate::data::segments;
use crate::estimator::Estimator;
use crate::learn::{LearnConfig, LearnError, learn};
use crate::score::heading_error_deg;
use behaviors::PrimitiveConfig;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use trace::Demonstration;

/// The dmax values tried, metres: from half the paper's 2 m to half as much again, in
/// quarter metres (the robot's own half-length is 0.26 m: a finer step changes little).
pub const DMAX_GRID: [f64; 9] = [1.0, 1.25, 1.5, 1.75, 2.0, 2.25, 2.5, 2.75, 3.0];
/// Blocks the demonstration is cut into: each held out once (60 s of a 300 s demonstration).
pub const FOLDS: usize = 5;
/// The paper's dmax, preferred on a tie.
const PAPER_DMAX: f64 = 2.0;

/// Chooses dmax for learning from `traces` (the demonstration first) as the module docs
/// say; `config`'s hysteresis is kept (grid values it does not fit below are skipped).
pub fn choose_dmax(
    traces: &[Demonstration],
    config: &LearnConfig,
    estimator: &dyn Estimator,
    seed: u64,
) -> Result<DmaxChoice, LearnError> {
    let hysteresis = config.data.primitive_config.hysteresis;
    let mut tried = Vec::new();
    for dmax in DMAX_GRID {
        let Ok(preconditions) = PrimitiveConfig::new(dmax, hysteresis) else {
            continue;
        };
        let mut with = *config;
        with.data.primitive_config = preconditions;
        tried.push((dmax, cross_validate(traces, &with, estimator, seed)?));
    }
    let paper: Vec<(f64, usize)> = tried
        .iter()
        .find(|(dmax, _)| *dmax == PAPER_DMAX)
        .map_or_else(Vec::new, |(_, folds)| folds.clone());
    let curve: Vec<FoldScore> = tried
        .into_iter()
        .map(|(dmax, folds)| score(dmax, &folds, &paper))
        .collect();
    // The one-standard-error rule against the paper's dmax (module docs).
    let chosen = curve
        .iter()
        .filter(|s| s.gain_deg > s.gain_se_deg)
        .max_by(|a, b| a.gain_deg.total_cmp(&b.gain_deg))
        .map_or(PAPER_DMAX, |s| s.dmax);
    Ok(DmaxChoice { chosen, curve })
}

/// A dmax's score from its folds' (error sum, steps), with its gain over `paper`'s folds.
fn score(dmax: f64, folds: &[(f64, usize)], paper: &[(f64, usize)]) -> FoldScore {
    let mean = |(sum, steps): (f64, usize)| {
        if steps == 0 {
            f64::NAN
        } else {
            sum / steps as f64
        }
    };
    let (sum, steps) = folds
        .iter()
        .fold((0.0, 0), |(a, n), &(s, k)| (a + s, n + k));
    let fold_errors_deg: Vec<f64> = folds.iter().map(|&f| mean(f)).collect();
    let gains: Vec<f64> = paper
        .iter()
        .zip(&fold_errors_deg)
        .map(|(&p, &e)| mean(p) - e)
        .filter(|g| g.is_finite())
        .collect();
    let (gain_deg, gain_se_deg) = mean_and_standard_error(&gains);
    FoldScore {
        dmax,
        error_deg: if steps == 0 {
            f64::INFINITY
        } else {
            sum / steps as f64
        },
        steps,
        fold_errors_deg,
        gain_deg,
        gain_se_deg,
    }
}

/// The mean of `values` and its standard error (0 and infinity for fewer than two).
fn mean_and_standard_error(values: &[f64]) -> (f64, f64) {
    let n = values.len() as f64;
    if values.len() < 2 {
        return (values.first().copied().unwrap_or(0.0), f64::INFINITY);
    }
    let mean = values.iter().sum::<f64>() / n;
    let variance = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, (variance / n).sqrt())
}

/// Each fold's summed heading error, degrees, and the steps it scored, under `config`.
fn cross_validate(
    traces: &[Demonstration],
    config: &LearnConfig,
    estimator: &dyn Estimator,
    seed: u64,
) -> Result<Vec<(f64, usize)>, LearnError> {
    let Some((demo, corrections)) = traces.split_first() else {
        return Ok(Vec::new());
    };
    let mut folds = Vec::with_capacity(FOLDS);
    for fold in 0..FOLDS {
        let (training, held_out) = split(demo, fold);
        let mut learning = vec![training];
        learning.extend_from_slice(corrections);
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let learned = match learn(&learning, config, estimator, &mut rng) {
            Ok(learned) => learned,
            // A training part where the demonstrator stood still teaches nothing to score.
            Err(LearnError::NothingToLearn(_)) => {
                folds.push((0.0, 0));
                continue;
            }
            Err(e) => return Err(e),
        };
        let (mut error_sum, mut steps) = (0.0, 0);
        if let Some(fusion) = learned.controller.nodes().first() {
            let (held_out_segments, _) = segments(&held_out, &config.data)?;
            for bac in held_out_segments.iter().flat_map(|s| &s.bacs) {
                let weights = fusion.resolve(bac.bac).of_active(bac.bac);
                for sample in &bac.samples {
                    error_sum += heading_error_deg(&weights, sample);
                    steps += 1;
                }
            }
        }
        folds.push((error_sum, steps));
    }
    Ok(folds)
}

/// The steps of block `fold` of `n` steps: contiguous, the blocks in order covering all.
fn block(n: usize, fold: usize) -> std::ops::Range<usize> {
    n * fold / FOLDS..n * (fold + 1) / FOLDS
}

/// `demo` without its `fold`-th block of steps (its events kept where they fall in the
/// rest), and that block alone (no events: it is scored against the first node).
fn split(demo: &Demonstration, fold: usize) -> (Demonstration, Demonstration) {
    let held = block(demo.steps.len(), fold);
    let time = |i: usize| demo.steps.get(i).map_or(f64::INFINITY, |s| s.time);
    let (start, end) = (time(held.start), time(held.end));
    let mut training = demo.clone();
    training.steps = demo.steps[..held.start]
        .iter()
        .chain(&demo.steps[held.end..])
        .cloned()
        .collect();
    training.events.retain(|e| !(start..end).contains(&e.time));
    let mut held_out = demo.clone();
    held_out.steps = demo.steps[held].to_vec();
    held_out.events.clear();
    (training, held_out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The gain is paired by fold, so a dmax that is better in every fold by a steady
    /// margin passes the rule even when the folds' errors differ widely.
    #[test]
    fn a_steady_gain_passes_the_one_standard_error_rule_and_noise_does_not() {
        let paper = [(100.0, 10), (300.0, 10), (500.0, 10)];
        let steady = score(1.5, &[(90.0, 10), (290.0, 10), (490.0, 10)], &paper);
        assert!((steady.gain_deg - 1.0).abs() < 1e-9);
        assert!(steady.gain_deg > steady.gain_se_deg, "{steady:?}");
        let noisy = score(2.5, &[(80.0, 10), (320.0, 10), (490.0, 10)], &paper);
        assert!(noisy.gain_deg <= noisy.gain_se_deg, "{noisy:?}");
        assert_eq!(score(2.0, &paper, &paper).gain_deg, 0.0);
    }

    /// The blocks partition the steps: each held out once, in order, none lost or repeated,
    /// none empty once there are as many steps as folds.
    #[test]
    fn the_blocks_partition_the_demonstration() {
        for n in [5, 23, 3000] {
            let blocks: Vec<usize> = (0..FOLDS).flat_map(|f| block(n, f)).collect();
            assert_eq!(blocks, (0..n).collect::<Vec<_>>(), "{n} steps");
            assert!((0..FOLDS).all(|f| !block(n, f).is_empty()), "{n} steps");
        }
    }
}
