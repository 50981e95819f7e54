//! Stage-style sensor noise, off by default.
//!
//! Keys and defaults (all standard deviations of a Gaussian, all 0 = off):
//! `range_const` (m) added to every range, `range_prop` (fraction of the range) added in
//! proportion to it, `angular` (rad) jitter of each beam's direction. Noisy ranges are
//! clamped to [0, max_range].

use rand::{Rng, RngExt};
use rand_distr::StandardNormal;

/// Sensor noise parameters.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Noise {
    /// Constant range noise, metres (standard deviation).
    pub range_const: f64,
    /// Proportional range noise, fraction of the range (standard deviation).
    pub range_prop: f64,
    /// Angular jitter of beam directions, radians (standard deviation).
    pub angular: f64,
}

impl Noise {
    /// Adds range noise in place, keeping readings within [0, max_range].
    pub(crate) fn perturb_ranges(&self, rng: &mut impl Rng, ranges: &mut [f64], max_range: f64) {
        if self.range_const <= 0.0 && self.range_prop <= 0.0 {
            return;
        }
        for r in ranges {
            let a: f64 = rng.sample(StandardNormal);
            let b: f64 = rng.sample(StandardNormal);
            *r = (*r + self.range_const * a + self.range_prop * *r * b).clamp(0.0, max_range);
        }
    }

    /// Writes each direction of `dirs` rotated by a random angle into `out`.
    pub(crate) fn jitter(&self, rng: &mut impl Rng, dirs: &[[f64; 2]], out: &mut Vec<[f64; 2]>) {
        out.clear();
        out.extend(dirs.iter().map(|d| {
            let e: f64 = rng.sample::<f64, _>(StandardNormal) * self.angular;
            let (s, c) = e.sin_cos();
            [c * d[0] - s * d[1], s * d[0] + c * d[1]]
        }));
    }
}
