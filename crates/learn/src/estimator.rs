//! The estimators behind one interface (SPEC §8): each turns one BAC's samples into one
//! weight vector (largest weight 1) and its uncertainty.

use crate::data::BacData;
use rand_xoshiro::Xoshiro256PlusPlus;

/// One BAC's estimate.
#[derive(Debug, Clone, PartialEq)]
pub struct Estimate {
    /// One non-negative weight per active primitive, canonical order, the largest 1.
    pub weights: Vec<f64>,
    /// Per weight, the estimator's uncertainty on the same scale (posterior standard
    /// deviation for the particle filter; NaN where the estimator has none).
    pub spread: Vec<f64>,
    /// Something the user should know about this estimate (e.g. clipped weights).
    pub note: Option<String>,
}

/// A fusion estimator: same input, same output type.
pub trait Estimator: Sync {
    /// Its name in reports.
    fn name(&self) -> String;

    /// Estimates the weights of `data`'s BAC from all of its samples (at least one, with
    /// at least two active primitives), drawing any randomness from `rng`.
    fn estimate(&self, data: &BacData, rng: &mut Xoshiro256PlusPlus) -> Estimate;
}
