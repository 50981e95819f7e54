//! Learning a controller from one demonstration (SPEC §7–8): the paper's contribution.
//!
//! [`segments`] reads a [`trace::Demonstration`] ([`pool`] several: a demonstration and its
//! corrections) into learning data: every step's active primitives
//! (recomputed from the scan) and the demonstrated heading (from the command, through the
//! inverse of the robot's heading map); goal events split the trace into segments (one
//! fusion-primitive node each, in the order met); within a segment the steps are grouped by
//! BAC across all the sub-segments where it recurs, so each BAC's one weight vector is
//! estimated from all of its steps. [`learn`] runs an [`Estimator`] on every (segment, BAC)
//! and assembles the [`behaviors::Controller`] and a [`Report`].
//!
//! Estimators, same input and output: [`ParticleFilter`] (the paper's, with annealing and
//! options), [`LeastSquares`] (non-negative by default) and [`NelderMead`].
//!
//! **The learner never reads ground truth**: it takes a [`trace::Demonstration`] — scans, rear
//! readings, commands and goal events, what a real robot's bag has — which holds no pose of any
//! kind, so reading one cannot compile. **Results depend on the seed only, never on the
//! thread count.** Weights are known up to scale, so every estimate is scaled to a largest
//! weight of 1; judge estimates by the heading they predict (SPEC §8).

mod choice;
mod data;
mod estimator;
mod fit;
mod learn;
mod ls;
mod nm;
mod pf;
mod score;
mod steady;

pub use choice::{DmaxSetting, DmaxSettingError, SteadyChoice, SteadyScore};
pub use data::{
    BacData, DataConfig, DataError, Pooled, Sample, Segment, TraceShare, pool, segments,
};
pub use estimator::{Estimate, Estimator};
pub use fit::{DMAX_GRID, DmaxChoice, FOLDS, FoldScore, choose_dmax};
pub use learn::{
    BacReport, LearnConfig, LearnError, Learned, NodeReport, Progress, Report, TraceReport,
    WeightReport, learn, learn_with_progress,
};
pub use ls::LeastSquares;
pub use nm::NelderMead;
pub use pf::{Likelihood, ParticleFilter, Resampling};
pub use score::{alpha, fused, heading_error_deg, quantile};
pub use steady::{STEADY_GRID, STEADY_MIN_CUT, choose_steady_dmax};
