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
//! Defaults: 300 particles, σ 0.1 → 0.002, at least 600 updates, burn-in 50 %, systematic
//! resampling at every step, the paper's likelihood.

use crate::data::{BacData, Sample};
use crate::estimator::{Estimate, Estimator};
use crate::score;
use rand::RngExt;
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

impl Resampling {
    /// Every scheme, as [`Resampling::name`]s them.
    pub const ALL: [Resampling; 4] = [
        Resampling::Systematic,
        Resampling::Stratified,
        Resampling::Multinomial,
        Resampling::Residual,
    ];

    /// Its name: `systematic`, `stratified`, `multinomial` or `residual`.
    pub fn name(self) -> &'static str {
        match self {
            Resampling::Systematic => "systematic",
            Resampling::Stratified => "stratified",
            Resampling::Multinomial => "multinomial",
            Resampling::Residual => "residual",
        }
    }

    /// The scheme named `name`.
    pub fn from_name(name: &str) -> Option<Resampling> {
        Resampling::ALL.into_iter().find(|r| r.name() == name)
    }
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
    /// Keep particle weights as logarithms between resamplings (else as plain numbers,
    /// renormalised every step; both are safe from underflow).
    pub log_weights: bool,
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
            min_updates: 600,
            burn_in: 0.5,
            plain: false,
            log_weights: false,
        }
    }
}

/// Where an update's particles come from: the last update's as they are, or as drawn by
/// the last resampling (each column is copied from its parents just before it moves, rather
/// than all of them in a pass of their own).
#[derive(Clone, Copy)]
enum Parents<'a> {
    Kept,
    Drawn(&'a [usize]),
}

/// Moves every particle coordinate (taken from `from` by `parents`) by `step(x, noise)` into
/// `to` and accumulates the fused vectors, one column (primitive) at a time:
/// `fx = Σ wᵢ vᵢ.x` in the order of the columns.
#[inline(always)]
fn fuse_moved(
    (to, from, parents): (&mut [f32], &[f32], Parents),
    n: usize,
    noise: &[f32],
    sample: &Sample,
    (fx, fy): (&mut [f32], &mut [f32]),
    step: impl Fn(f32, f32) -> f32,
) {
    let columns = to.chunks_exact_mut(n).zip(from.chunks_exact(n));
    for (i, (((to, from), e), v)) in columns
        .zip(noise.chunks_exact(n))
        .zip(&sample.vectors)
        .enumerate()
    {
        // The copy first, then the move in place: the column (a few kB) stays in the
        // fastest cache, and the move runs in vector registers.
        match parents {
            Parents::Kept => to.copy_from_slice(from),
            Parents::Drawn(drawn) => {
                for (slot, &p) in to.iter_mut().zip(drawn) {
                    *slot = from[p];
                }
            }
        }
        let (vx, vy) = (v[0] as f32, v[1] as f32);
        let lanes = to.iter_mut().zip(e);
        let sums = fx.iter_mut().zip(fy.iter_mut());
        if i == 0 {
            for ((w, e), (x, y)) in lanes.zip(sums) {
                *w = step(*w, *e);
                *x = *w * vx;
                *y = *w * vy;
            }
        } else {
            for ((w, e), (x, y)) in lanes.zip(sums) {
                *w = step(*w, *e);
                *x += *w * vx;
                *y += *w * vy;
            }
        }
    }
}

/// Folds x into [0, 1] by reflection at both ends, however far outside it is.
fn reflect(x: f32) -> f32 {
    let y = x.rem_euclid(2.0);
    if y > 1.0 { 2.0 - y } else { y }
}

impl ParticleFilter {
    /// A particle's memory in one filter, bytes: three f32 coordinate buffers (its parent, its
    /// move, its noise) per active primitive, at most 14, and six 8-byte numbers (likelihood,
    /// fused x/y, weight, log-weight, its draw).
    pub const PARTICLE_BYTES: u64 = 3 * 4 * 14 + 6 * 8;

    /// Predict, and the first half of the update, in one pass over the particles
    /// (coordinate-major, `n` of them): every coordinate of the particles' parents moves by
    /// `sigma` × its noise, reflected into [0, 1], and the particles' fused vectors Σ wᵢ vᵢ
    /// for `sample` accumulate column by column into `fx`, `fy`.
    fn predict_and_fuse(
        particles: (&mut [f32], &[f32], Parents),
        n: usize,
        (noise, sigma, wide): (&[f32], f32, bool),
        sample: &Sample,
        fused: (&mut [f32], &mut [f32]),
    ) {
        if wide {
            fuse_moved(particles, n, noise, sample, fused, |x, e| {
                reflect(x + sigma * e)
            });
        } else {
            // No step leaves [−1, 2]: one reflection at each end, without branches, so the
            // loop runs in vector registers.
            fuse_moved(particles, n, noise, sample, fused, |x, e| {
                1.0 - (1.0 - (x + sigma * e).abs()).abs()
            });
        }
    }

    /// The likelihood of every particle for one sample from its fused vector `fx`, `fy`:
    /// D = |V_r − normalise(Σ wᵢ vᵢ)| (D = 1 when the sum is zero, SPEC §4), then α or the
    /// Gaussian. The same arithmetic as `score::distance`, batched over particles.
    fn likelihoods(&self, sample: &Sample, (fx, fy): (&[f32], &[f32]), out: &mut [f64]) {
        let [tx, ty] = sample.target.map(|c| c as f32);
        // Branch-free, so that it runs in vector registers: a zero sum divides by a tiny
        // number and the select below throws the result away.
        for ((l, x), y) in out.iter_mut().zip(fx.iter()).zip(fy.iter()) {
            let norm = (x * x + y * y).sqrt();
            let inv = 1.0 / norm.max(f32::MIN_POSITIVE);
            let (dx, dy) = (x * inv - tx, y * inv - ty);
            let d = (dx * dx + dy * dy).sqrt();
            *l = f64::from(if norm > 1e-12 { d } else { 1.0 });
        }
        match self.likelihood {
            Likelihood::Paper => out.iter_mut().for_each(|d| *d = 1.0 - 0.5 * *d),
            Likelihood::Gaussian { sigma } => {
                let scale = -1.0 / (2.0 * sigma * sigma);
                out.iter_mut().for_each(|d| *d = (*d * *d * scale).exp());
            }
        }
    }

    /// The indices of the particles drawn by `weights` (normalised); `spacing[j]` is j / n.
    fn draw_by_weight(
        &self,
        weights: &[f64],
        spacing: &[f64],
        rng: &mut Xoshiro256PlusPlus,
        out: &mut Vec<usize>,
    ) {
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
                draw_sorted(&mut spacing.iter().map(|s| u0 + s), out);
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
        let samples = &data.samples;
        let updates = self.updates(samples.len());
        let burn_in = ((updates as f64) * self.burn_in) as usize;
        let mut swarm = Swarm::new(self.particles.max(1), k, rng);
        let mut posterior = Posterior::new(k);
        for t in 0..updates {
            let sample = &samples[t % samples.len()];
            self.predict(&mut swarm, sample, self.sigma_at(t, updates), rng);
            self.update(&mut swarm, sample);
            if self.samples_posterior(t, updates, burn_in) {
                posterior.add(&swarm);
            }
            self.resample(&mut swarm, rng);
        }
        (posterior.estimate(), swarm.drawn_particles(), swarm.weights)
    }

    /// How many updates a BAC with `samples` steps gets: one pass (plain), or passes until
    /// at least `min_updates`.
    fn updates(&self, samples: usize) -> usize {
        if self.plain {
            samples
        } else {
            samples * self.min_updates.div_ceil(samples.max(1)).max(1)
        }
    }

    /// The predict noise at update `t` of `updates`: fixed (plain), else shrinking
    /// geometrically from `sigma` to `sigma_min`.
    fn sigma_at(&self, t: usize, updates: usize) -> f32 {
        let sigma = if self.plain || updates < 2 {
            self.sigma
        } else {
            let progress = t as f64 / (updates - 1) as f64;
            self.sigma * (self.sigma_min / self.sigma).powf(progress)
        };
        sigma as f32
    }

    /// Step 1, predict: the last update's particles (or those the last resampling drew) move by
    /// fresh noise, and their fused vectors for `sample` are computed in the same pass.
    fn predict(
        &self,
        swarm: &mut Swarm,
        sample: &Sample,
        sigma: f32,
        rng: &mut Xoshiro256PlusPlus,
    ) {
        let moves = (swarm.noise.draw(rng), sigma, sigma * Noise::MAX > 1.0);
        let from = if swarm.resampled {
            Parents::Drawn(&swarm.drawn)
        } else {
            Parents::Kept
        };
        let particles = (&mut swarm.particles[..], &swarm.parents[..], from);
        let fused = (&mut swarm.fx[..], &mut swarm.fy[..]);
        Self::predict_and_fuse(particles, swarm.n, moves, sample, fused);
    }

    /// Step 2, update: each particle's weight times its likelihood, normalised; scaled by the
    /// maximum every step so it never underflows (or, with `log_weights`, kept as
    /// logarithms).
    fn update(&self, swarm: &mut Swarm, sample: &Sample) {
        self.likelihoods(sample, (&swarm.fx, &swarm.fy), &mut swarm.likelihood);
        let w = &mut swarm.weights;
        if self.log_weights {
            let mut max_log = f64::NEG_INFINITY;
            for (lw, l) in swarm.log_weights.iter_mut().zip(&swarm.likelihood) {
                *lw += l.max(1e-300).ln();
                max_log = max_log.max(*lw);
            }
            for (wi, lw) in w.iter_mut().zip(&swarm.log_weights) {
                *wi = (lw - max_log).exp();
            }
        } else {
            for (wi, l) in w.iter_mut().zip(&swarm.likelihood) {
                *wi *= l.max(1e-300);
            }
        }
        let total: f64 = w.iter().sum();
        w.iter_mut().for_each(|wi| *wi /= total);
    }

    /// Whether update `t` adds to the posterior: the last one (plain), or every few updates
    /// after the burn-in and the last (the posterior changes slowly, and computing it at
    /// every update costs as much as the filter).
    fn samples_posterior(&self, t: usize, updates: usize, burn_in: usize) -> bool {
        let last = t + 1 == updates;
        if self.plain {
            last
        } else {
            t >= burn_in && ((t - burn_in).is_multiple_of(POSTERIOR_EVERY) || last)
        }
    }

    /// Step 3, resample: by weight, at every step or when the effective sample size is low. Only
    /// the indices are drawn here; the next predict copies the particles.
    fn resample(&self, swarm: &mut Swarm, rng: &mut Xoshiro256PlusPlus) {
        let n = swarm.n;
        swarm.resampled = self.ess_threshold >= 1.0 || {
            let ess = 1.0 / swarm.weights.iter().map(|x| x * x).sum::<f64>();
            ess < self.ess_threshold * n as f64
        };
        std::mem::swap(&mut swarm.particles, &mut swarm.parents);
        if swarm.resampled {
            self.draw_by_weight(&swarm.weights, &swarm.spacing, rng, &mut swarm.drawn);
            swarm.weights.iter_mut().for_each(|wi| *wi = 1.0 / n as f64);
            swarm.log_weights.iter_mut().for_each(|lw| *lw = 0.0);
        }
    }
}

/// One run's particles and their working buffers. Particles are coordinate-major (weight i
/// of particle p at i·n + p), so that the fused vectors of all particles are computed
/// primitive by primitive in vector registers; each update moves the last update's
/// particles (`parents`, drawn by `drawn` when it resampled) into `particles`. Coordinates,
/// their moves and fused vectors are f32: ample for weights in [0, 1] moved by at least
/// σ_min, and twice as many fit a vector register. Particle weights stay f64.
struct Swarm {
    n: usize,
    k: usize,
    parents: Vec<f32>,
    particles: Vec<f32>,
    resampled: bool,
    drawn: Vec<usize>,
    weights: Vec<f64>,
    log_weights: Vec<f64>,
    likelihood: Vec<f64>,
    fx: Vec<f32>,
    fy: Vec<f32>,
    noise: Noise,
    /// `spacing[j]` is j / n, computed once per run rather than divided out at every update.
    spacing: Vec<f64>,
}

impl Swarm {
    /// `n` particles of `k` weights, uniform in [0, 1]^k.
    fn new(n: usize, k: usize, rng: &mut Xoshiro256PlusPlus) -> Swarm {
        Swarm {
            n,
            k,
            parents: (0..n * k).map(|_| rng.random::<f32>()).collect(),
            particles: vec![0.0; n * k],
            resampled: false,
            drawn: Vec::with_capacity(n),
            weights: vec![1.0 / n as f64; n],
            log_weights: vec![0.0; n],
            likelihood: vec![0.0; n],
            fx: vec![0.0; n],
            fy: vec![0.0; n],
            noise: Noise::new(n * k),
            spacing: (0..n).map(|j| j as f64 / n as f64).collect(),
        }
    }

    /// The particles as the next predict would take them, one weight vector each.
    fn drawn_particles(&self) -> Vec<Vec<f64>> {
        let n = self.n;
        (0..n)
            .map(|p| {
                let parent = if self.resampled { self.drawn[p] } else { p };
                (0..self.k)
                    .map(|i| f64::from(self.parents[i * n + parent]))
                    .collect()
            })
            .collect()
    }
}

/// The posterior of the scale-free weights, summed over the updates that sample it.
struct Posterior {
    mean_sum: Vec<f64>,
    var_sum: Vec<f64>,
    averaged: usize,
}

impl Posterior {
    fn new(k: usize) -> Posterior {
        Posterior {
            mean_sum: vec![0.0; k],
            var_sum: vec![0.0; k],
            averaged: 0,
        }
    }

    /// Adds the swarm's posterior after an update (before it resamples).
    fn add(&mut self, swarm: &Swarm) {
        let (mean, var) = posterior(&swarm.particles, &swarm.weights, swarm.k, swarm.n);
        for j in 0..swarm.k {
            self.mean_sum[j] += mean[j];
            self.var_sum[j] += var[j];
        }
        self.averaged += 1;
    }

    /// The averaged mean, normalised, and its spread relative to the largest weight.
    fn estimate(&self) -> Estimate {
        let a = self.averaged.max(1) as f64;
        let mean: Vec<f64> = self.mean_sum.iter().map(|m| m / a).collect();
        let max = mean.iter().cloned().fold(0.0, f64::max);
        let spread = self
            .var_sum
            .iter()
            .map(|v| (v / a).sqrt())
            .map(|s| if max > 0.0 { s / max } else { s })
            .collect();
        Estimate {
            weights: score::normalised(&mean),
            spread,
            note: None,
        }
    }
}

/// The posterior is averaged over every this-many updates after the burn-in.
const POSTERIOR_EVERY: usize = 8;

/// Levels of the tabulated standard normal.
const GAUSSIAN_LEVELS: usize = 1 << 12;

/// The standard normal's quantiles at the centres of 4096 equal-probability bins (made once
/// per process): drawing a bin uniformly draws a finely discretised Gaussian (steps under
/// 0.001 σ near the mean, tails cut at ±3.67 σ) by inverse transform, a table look-up an
/// order of magnitude cheaper than a ziggurat draw — the filter draws k × N fresh ones at
/// every update.
fn gaussian_table() -> &'static [f32] {
    static TABLE: std::sync::OnceLock<Vec<f32>> = std::sync::OnceLock::new();
    TABLE.get_or_init(|| {
        (0..GAUSSIAN_LEVELS)
            .map(|i| inverse_normal_cdf((i as f64 + 0.5) / GAUSSIAN_LEVELS as f64) as f32)
            .collect()
    })
}

/// The predict step's Gaussian noise: fresh, independent draws for every update (the paper's
/// filter draws them so; a table read at shifted offsets would let particles and steps share
/// noise).
struct Noise {
    draws: Vec<f32>,
}

impl Noise {
    /// At least the largest draw in magnitude: the table's lowest quantile is −3.668.
    const MAX: f32 = 3.67;

    /// Room for `len` draws per update.
    fn new(len: usize) -> Noise {
        Noise {
            draws: vec![0.0; len],
        }
    }

    /// One update's draws, five 12-bit table indices per random word.
    fn draw(&mut self, rng: &mut Xoshiro256PlusPlus) -> &[f32] {
        let table = gaussian_table();
        for chunk in self.draws.chunks_mut(5) {
            let mut bits: u64 = rng.random();
            for x in chunk {
                *x = table[(bits & (GAUSSIAN_LEVELS as u64 - 1)) as usize];
                bits >>= 12;
            }
        }
        &self.draws
    }
}

/// Φ⁻¹(p) for p in (0, 1): Acklam's rational approximation (relative error below 1.2e-9,
/// far finer than the table's bins).
fn inverse_normal_cdf(p: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969683028665376e+01,
        2.209460984245205e+02,
        -2.759285104469687e+02,
        1.38357751867269e+02,
        -3.066479806614716e+01,
        2.506628277459239e+00,
    ];
    const B: [f64; 5] = [
        -5.447609879822406e+01,
        1.615858368580409e+02,
        -1.556989798598866e+02,
        6.680131188771972e+01,
        -1.328068155288572e+01,
    ];
    const C: [f64; 6] = [
        -7.784894002430293e-03,
        -3.223964580411365e-01,
        -2.400758277161838e+00,
        -2.549732539343734e+00,
        4.374664141464968e+00,
        2.938163982698783e+00,
    ];
    const D: [f64; 4] = [
        7.784695709041462e-03,
        3.224671290700398e-01,
        2.445134137142996e+00,
        3.754408661907416e+00,
    ];
    let tail = |q: f64| {
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    };
    if p < 0.02425 {
        tail((-2.0 * p.ln()).sqrt())
    } else if p > 1.0 - 0.02425 {
        -tail((-2.0 * (1.0 - p).ln()).sqrt())
    } else {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    }
}

/// Weighted mean and variance of the `n` particles (coordinate-major, `k` weights each),
/// each particle scaled so its largest weight is 1.
fn posterior(particles: &[f32], w: &[f64], k: usize, n: usize) -> (Vec<f64>, Vec<f64>) {
    let mut max = vec![0.0f32; n];
    for column in particles.chunks_exact(n) {
        for (m, x) in max.iter_mut().zip(column) {
            *m = m.max(*x);
        }
    }
    // Each particle scaled by its largest weight, in a pass of its own so the divisions
    // run in vector registers.
    let mut scaled = vec![0.0f32; n * k];
    for (to, column) in scaled.chunks_exact_mut(n).zip(particles.chunks_exact(n)) {
        for ((s, x), top) in to.iter_mut().zip(column).zip(&max) {
            *s = if *top > 0.0 { x / top } else { 1.0 };
        }
    }
    // The sums run particle by particle (their order fixes the result); four columns at a
    // time keep eight independent sums in flight instead of waiting on one.
    let mut mean = vec![0.0; k];
    let mut sq = vec![0.0; k];
    for ((m, s), columns) in mean
        .chunks_mut(4)
        .zip(sq.chunks_mut(4))
        .zip(scaled.chunks(4 * n))
    {
        let mut acc = [[0.0f64; 2]; 4];
        for (p, wi) in w.iter().enumerate() {
            for (a, column) in acc.iter_mut().zip(columns.chunks_exact(n)) {
                let x = f64::from(column[p]);
                a[0] += wi * x;
                a[1] += wi * x * x;
            }
        }
        for ((m, s), a) in m.iter_mut().zip(s.iter_mut()).zip(&acc) {
            *m = a[0];
            *s = a[1];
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
    fn every_resampling_scheme_is_found_by_its_name_alone() {
        for r in Resampling::ALL {
            assert_eq!(Resampling::from_name(r.name()), Some(r));
        }
        assert_eq!(Resampling::from_name("Systematic"), None);
    }

    #[test]
    fn the_noise_table_is_a_standard_normal() {
        assert!((inverse_normal_cdf(0.975) - 1.959_963_985).abs() < 1e-8);
        assert!((inverse_normal_cdf(0.001) + 3.090_232_306).abs() < 1e-8);
        let t: Vec<f64> = gaussian_table().iter().map(|&x| f64::from(x)).collect();
        let mean = t.iter().sum::<f64>() / t.len() as f64;
        let var = t.iter().map(|x| x * x).sum::<f64>() / t.len() as f64;
        assert!(
            mean.abs() < 1e-12 && (var - 1.0).abs() < 0.01,
            "{mean} {var}"
        );
    }

    /// Regression: every update once read its noise from one table of 65,536 draws at a random
    /// offset, so the draws of different updates were shifted copies of each other.
    #[test]
    fn every_update_draws_fresh_noise() {
        use rand::SeedableRng;
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
        let mut noise = Noise::new(300 * 4);
        let updates: Vec<Vec<f32>> = (0..200).map(|_| noise.draw(&mut rng).to_vec()).collect();
        // No run of 8 draws of one update appears anywhere in another (with 4096 levels, by
        // chance about once in 10^24 tries).
        let windows: std::collections::HashSet<Vec<u32>> = updates[0]
            .windows(8)
            .map(|w| w.iter().map(|x| x.to_bits()).collect())
            .collect();
        for (t, update) in updates.iter().enumerate().skip(1) {
            let shared = update
                .windows(8)
                .filter(|w| windows.contains(&w.iter().map(|x| x.to_bits()).collect::<Vec<_>>()))
                .count();
            assert_eq!(shared, 0, "update {t} repeats update 0's draws");
        }
        let all: Vec<f64> = updates.iter().flatten().map(|&x| f64::from(x)).collect();
        let mean = all.iter().sum::<f64>() / all.len() as f64;
        let var = all.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / all.len() as f64;
        assert!(
            mean.abs() < 0.01 && (var - 1.0).abs() < 0.02,
            "{mean} {var}"
        );
        let max = all.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        assert!(max > 3.4, "{max}");
        let table_max = gaussian_table().iter().fold(0.0f32, |m, x| m.max(x.abs()));
        assert!(table_max <= Noise::MAX && table_max > 3.66, "{table_max}");
    }

    #[test]
    fn reflection_folds_into_the_unit_interval() {
        for (x, y) in [(0.5, 0.5), (-0.2, 0.2), (1.3, 0.7), (2.4, 0.4), (-1.1, 0.9)] {
            assert!((reflect(x) - y).abs() < 1e-6, "{x} → {}", reflect(x));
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
            let spacing = [0.0, 0.25, 0.5, 0.75];
            for _ in 0..200 {
                pf.draw_by_weight(&weights, &spacing, &mut rng, &mut out);
                assert_eq!(out.len(), 4);
                assert!(out.iter().all(|&i| i < 4));
                heavy += out.iter().filter(|&&i| i == 0).count();
            }
            let share = heavy as f64 / 800.0;
            assert!((share - 0.7).abs() < 0.08, "{resampling:?}: {share}");
        }
    }
}
