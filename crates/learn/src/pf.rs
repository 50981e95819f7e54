//! The particle filter of the paper (SPEC §8), one BAC at a time.
//!
//! State: the weights of the BAC's k active primitives, particles uniform in [0, 1]^k. Each
//! update takes the BAC's next step (all its steps in time order, across its sub-segments,
//! repeated in passes until at least `min_updates` updates, so a BAC seen for a few dozen
//! steps still converges), and reads top to bottom:
//! 1. predict — every coordinate moves by Gaussian noise, reflected at 0 and 1; the noise
//!    shrinks geometrically from `sigma` to `sigma_min` over the run (annealing: a random walk
//!    of fixed σ forgets within a second or two);
//! 2. update — each particle's log-weight gains ln L, with L the paper's α = (2 − D)/2 (D the
//!    distance between the demonstrated and the particle's fused unit vectors) or a Gaussian
//!    exp(−D²/2σ²);
//! 3. resample — by weight (systematic by default; stratified, multinomial, residual), at
//!    every step or only when the effective sample size falls below a threshold.
//!
//! The estimate is the posterior mean averaged over the updates after a burn-in, each
//! particle scaled so its largest weight is 1 (weights are known only up to scale); its
//! spread is the posterior standard deviation averaged likewise. `plain` is the paper's form:
//! fixed σ, one pass, the last update's posterior mean.
//!
//! Defaults: 300 particles, σ 0.1 → 0.002, at least 1500 updates, burn-in 50 %, systematic
//! resampling at every step, the paper's likelihood.

use crate::data::{BacData, Sample};
use crate::estimator::{Estimate, Estimator};
use crate::score;
use rand::RngExt;
use rand_distr::{Distribution, StandardNormal};
use rand_xoshiro::Xoshiro256PlusPlus;

/// How particles are drawn by weight.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Resampling {
    /// One uniform offset, N evenly spaced pointers (lowest variance; the default).
    Systematic,
    /// One uniform draw in each of N equal strata.
    Stratified,
    /// N independent draws.
    Multinomial,
    /// The integer parts of N·wᵢ kept, the rest drawn multinomially.
    Residual,
}

/// How a particle is scored against a step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Likelihood {
    /// The paper's α = (2 − D)/2.
    Paper,
    /// exp(−D² / 2σ²).
    Gaussian {
        /// σ, in units of D (a distance between unit vectors).
        sigma: f64,
    },
}

/// The particle filter's settings (defaults in the module header).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParticleFilter {
    /// Number of particles.
    pub particles: usize,
    /// Resampling scheme.
    pub resampling: Resampling,
    /// Resample only when the effective sample size is below this share of the particles;
    /// 1 (or more) resamples at every step.
    pub ess_threshold: f64,
    /// The likelihood.
    pub likelihood: Likelihood,
    /// Standard deviation of the noise at the first update.
    pub sigma: f64,
    /// Standard deviation at the last update (annealing); ignored by `plain`.
    pub sigma_min: f64,
    /// The fewest updates: the BAC's steps are taken in passes until this many.
    pub min_updates: usize,
    /// Share of the updates before the posterior mean is averaged.
    pub burn_in: f64,
    /// The paper's plain form: fixed σ, one pass, the last posterior mean.
    pub plain: bool,
}

impl Default for ParticleFilter {
    fn default() -> Self {
        ParticleFilter {
            particles: 300,
            resampling: Resampling::Systematic,
            ess_threshold: 1.0,
            likelihood: Likelihood::Paper,
            sigma: 0.1,
            sigma_min: 0.002,
            min_updates: 1500,
            burn_in: 0.5,
            plain: false,
        }
    }
}

/// Folds x into [0, 1] by reflection at both ends.
fn reflect(x: f64) -> f64 {
    let y = x.rem_euclid(2.0);
    if y > 1.0 { 2.0 - y } else { y }
}

impl ParticleFilter {
    fn log_likelihood(&self, weights: &[f64], sample: &Sample) -> f64 {
        match self.likelihood {
            Likelihood::Paper => score::alpha(weights, sample).max(1e-300).ln(),
            Likelihood::Gaussian { sigma } => {
                let d = score::distance(weights, sample);
                -d * d / (2.0 * sigma * sigma)
            }
        }
    }

    /// The indices of the particles drawn by `weights` (normalised).
    fn resample(&self, weights: &[f64], rng: &mut Xoshiro256PlusPlus, out: &mut Vec<usize>) {
        let n = weights.len();
        out.clear();
        let draw_sorted = |pointers: &mut dyn Iterator<Item = f64>, out: &mut Vec<usize>| {
            let (mut i, mut cumulative) = (0, weights[0]);
            for u in pointers {
                while u > cumulative && i + 1 < n {
                    i += 1;
                    cumulative += weights[i];
                }
                out.push(i);
            }
        };
        match self.resampling {
            Resampling::Systematic => {
                let u0: f64 = rng.random::<f64>() / n as f64;
                draw_sorted(&mut (0..n).map(|j| u0 + j as f64 / n as f64), out);
            }
            Resampling::Stratified => {
                let pointers: Vec<f64> = (0..n)
                    .map(|j| (j as f64 + rng.random::<f64>()) / n as f64)
                    .collect();
                draw_sorted(&mut pointers.into_iter(), out);
            }
            Resampling::Multinomial => {
                let mut pointers: Vec<f64> = (0..n).map(|_| rng.random::<f64>()).collect();
                pointers.sort_by(f64::total_cmp);
                draw_sorted(&mut pointers.into_iter(), out);
            }
            Resampling::Residual => {
                let mut residual = Vec::with_capacity(n);
                for (i, w) in weights.iter().enumerate() {
                    let copies = (w * n as f64).floor() as usize;
                    out.extend(std::iter::repeat_n(i, copies));
                    residual.push(w * n as f64 - copies as f64);
                }
                let rest = n - out.len();
                let total: f64 = residual.iter().sum();
                if rest > 0 && total > 0.0 {
                    let mut pointers: Vec<f64> =
                        (0..rest).map(|_| rng.random::<f64>() * total).collect();
                    pointers.sort_by(f64::total_cmp);
                    let (mut i, mut cumulative) = (0, residual[0]);
                    for u in pointers {
                        while u > cumulative && i + 1 < n {
                            i += 1;
                            cumulative += residual[i];
                        }
                        out.push(i);
                    }
                }
                out.resize(n, out.last().copied().unwrap_or(0));
            }
        }
    }

    /// Runs the filter; returns the estimate and, for tests, the final particles and their
    /// normalised weights.
    pub fn run(
        &self,
        data: &BacData,
        rng: &mut Xoshiro256PlusPlus,
    ) -> (Estimate, Vec<Vec<f64>>, Vec<f64>) {
        let k = data.bac.active().len();
        let n = self.particles.max(1);
        let samples = &data.samples;
        let updates = if self.plain {
            samples.len()
        } else {
            samples.len() * self.min_updates.div_ceil(samples.len().max(1)).max(1)
        };
        let mut particles: Vec<Vec<f64>> = (0..n)
            .map(|_| (0..k).map(|_| rng.random::<f64>()).collect())
            .collect();
        let mut log_w = vec![0.0; n];
        let mut w = vec![1.0 / n as f64; n];
        let burn_in = ((updates as f64) * self.burn_in) as usize;
        let (mut mean_sum, mut var_sum, mut averaged) = (vec![0.0; k], vec![0.0; k], 0usize);
        let mut last_mean = vec![0.0; k];
        let mut drawn = Vec::with_capacity(n);
        for t in 0..updates {
            let sample = &samples[t % samples.len()];
            // 1. predict
            let sigma = if self.plain || updates < 2 {
                self.sigma
            } else {
                let progress = t as f64 / (updates - 1) as f64;
                self.sigma * (self.sigma_min / self.sigma).powf(progress)
            };
            for p in particles.iter_mut() {
                for x in p.iter_mut() {
                    let noise: f64 = StandardNormal.sample(rng);
                    *x = reflect(*x + sigma * noise);
                }
            }
            // 2. update, in log space
            for (lw, p) in log_w.iter_mut().zip(&particles) {
                *lw += self.log_likelihood(p, sample);
            }
            let max = log_w.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
            for (wi, lw) in w.iter_mut().zip(&log_w) {
                *wi = (lw - max).exp();
            }
            let total: f64 = w.iter().sum();
            w.iter_mut().for_each(|wi| *wi /= total);
            // The posterior mean and spread of the scale-free weights.
            let (mean, var) = posterior(&particles, &w, k);
            last_mean.clone_from(&mean);
            if t >= burn_in {
                for j in 0..k {
                    mean_sum[j] += mean[j];
                    var_sum[j] += var[j];
                }
                averaged += 1;
            }
            // 3. resample
            let ess = 1.0 / w.iter().map(|x| x * x).sum::<f64>();
            if ess < self.ess_threshold * n as f64 || self.ess_threshold >= 1.0 {
                self.resample(&w, rng, &mut drawn);
                particles = drawn.iter().map(|&i| particles[i].clone()).collect();
                log_w.iter_mut().for_each(|lw| *lw = 0.0);
                w.iter_mut().for_each(|wi| *wi = 1.0 / n as f64);
            }
        }
        let (mean, spread): (Vec<f64>, Vec<f64>) = if self.plain || averaged == 0 {
            let (_, var) = posterior(&particles, &w, k);
            (
                last_mean,
                var.iter().map(|v| v.sqrt()).collect::<Vec<f64>>(),
            )
        } else {
            let a = averaged as f64;
            (
                mean_sum.iter().map(|m| m / a).collect::<Vec<_>>(),
                var_sum.iter().map(|v| (v / a).sqrt()).collect(),
            )
        };
        let max = mean.iter().cloned().fold(0.0, f64::max);
        let weights = score::normalised(&mean);
        let spread = spread
            .iter()
            .map(|s| if max > 0.0 { s / max } else { *s })
            .collect();
        (
            Estimate {
                weights,
                spread,
                note: None,
            },
            particles,
            w,
        )
    }
}

/// Weighted mean and variance of the particles, each scaled so its largest weight is 1.
fn posterior(particles: &[Vec<f64>], w: &[f64], k: usize) -> (Vec<f64>, Vec<f64>) {
    let mut mean = vec![0.0; k];
    let mut sq = vec![0.0; k];
    for (p, wi) in particles.iter().zip(w) {
        let max = p.iter().cloned().fold(0.0, f64::max);
        for j in 0..k {
            let x = if max > 0.0 { p[j] / max } else { 1.0 };
            mean[j] += wi * x;
            sq[j] += wi * x * x;
        }
    }
    let var = mean
        .iter()
        .zip(&sq)
        .map(|(m, s)| (s - m * m).max(0.0))
        .collect();
    (mean, var)
}

impl Estimator for ParticleFilter {
    fn name(&self) -> String {
        let scheme = match self.resampling {
            Resampling::Systematic => "systematic",
            Resampling::Stratified => "stratified",
            Resampling::Multinomial => "multinomial",
            Resampling::Residual => "residual",
        };
        let likelihood = match self.likelihood {
            Likelihood::Paper => "α = (2 − D)/2".to_string(),
            Likelihood::Gaussian { sigma } => format!("Gaussian σ = {sigma}"),
        };
        format!(
            "particle filter ({} particles, {scheme} resampling{}, {likelihood}, {})",
            self.particles,
            if self.ess_threshold < 1.0 {
                format!(" below ESS {:.0}%", 100.0 * self.ess_threshold)
            } else {
                String::new()
            },
            if self.plain {
                format!("plain: fixed σ {}, last mean", self.sigma)
            } else {
                format!(
                    "σ {} → {}, mean after {:.0}% burn-in",
                    self.sigma,
                    self.sigma_min,
                    100.0 * self.burn_in
                )
            }
        )
    }

    fn estimate(&self, data: &BacData, rng: &mut Xoshiro256PlusPlus) -> Estimate {
        self.run(data, rng).0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reflection_folds_into_the_unit_interval() {
        for (x, y) in [(0.5, 0.5), (-0.2, 0.2), (1.3, 0.7), (2.4, 0.4), (-1.1, 0.9)] {
            assert!((reflect(x) - y).abs() < 1e-12, "{x} → {}", reflect(x));
        }
    }

    #[test]
    fn every_scheme_draws_n_indices_in_range_and_favours_heavy_particles() {
        use rand::SeedableRng;
        let weights = [0.7, 0.1, 0.1, 0.1];
        for resampling in [
            Resampling::Systematic,
            Resampling::Stratified,
            Resampling::Multinomial,
            Resampling::Residual,
        ] {
            let pf = ParticleFilter {
                resampling,
                ..ParticleFilter::default()
            };
            let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
            let mut out = Vec::new();
            let mut heavy = 0;
            for _ in 0..200 {
                pf.resample(&weights, &mut rng, &mut out);
                assert_eq!(out.len(), 4);
                assert!(out.iter().all(|&i| i < 4));
                heavy += out.iter().filter(|&&i| i == 0).count();
            }
            let share = heavy as f64 / 800.0;
            assert!((share - 0.7).abs() < 0.08, "{resampling:?}: {share}");
        }
    }
}
