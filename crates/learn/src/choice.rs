//! What choosing dmax found (`--dmax auto`, [`crate::choose_dmax`]; `--dmax steady`,
//! [`crate::choose_steady_dmax`]): its own file, so that the learning report can carry it
//! without the learner and the choosers importing each other.

use serde::Serialize;

/// One dmax's cross-validated score.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FoldScore {
    /// The dmax tried, metres.
    pub dmax: f64,
    /// Mean heading error over every held-out driving step, degrees.
    pub error_deg: f64,
    /// Held-out steps scored.
    pub steps: usize,
    /// Each fold's mean heading error, degrees (NaN for a fold with nothing to score).
    pub fold_errors_deg: Vec<f64>,
    /// Mean over the folds of the paper's dmax's error less this one's, degrees: its gain.
    pub gain_deg: f64,
    /// Standard error of that gain over the folds, degrees.
    pub gain_se_deg: f64,
}

/// The cross-validation curve and the dmax chosen from it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DmaxChoice {
    /// The dmax with the lowest held-out error, metres.
    pub chosen: f64,
    /// Every dmax tried, in grid order.
    pub curve: Vec<FoldScore>,
}

/// One dmax's count.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SteadyScore {
    /// The dmax tried, metres.
    pub dmax: f64,
    /// BAC runs (sub-segments) over the traces with it.
    pub bac_runs: usize,
}

/// The counts and the dmax chosen from them.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SteadyChoice {
    /// The dmax chosen, metres.
    pub chosen: f64,
    /// Every dmax tried, in grid order.
    pub counts: Vec<SteadyScore>,
}
