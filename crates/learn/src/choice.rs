//! What fitting dmax found (`--dmax auto`, [`crate::choose_dmax`]): its own file, so that the
//! learning report can carry it without the learner and the fit importing each other.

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
