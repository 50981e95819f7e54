//! One front sector, evaluated in "left-form" (see the parent module): the raw sums behind
//! AOS, AO, ROT, RONT, RON and AON.
//!
//! Why it is shaped like this (speed, SPEC: ≤ 0.5 µs for a whole 181-beam scan):
//! - Near and far beams come in runs of neighbours. Classifying a beam is mostly one
//!   interval test against its run's class, made for a whole group of beams at once; a run's
//!   Σ u is a difference of prefix sums.
//! - The same pass checks that the beams' angles are still those the sector was laid out for
//!   (the cache key), so the scan is read only once.
//! - Inside a near run every beam's neighbours are near, so the tangents of a run are
//!   computed by plain loops over slices, which the compiler vectorises (the end hits are
//!   repeated past the ends, so the ends need no case of their own). When all of a run's
//!   normals are flipped alike, as they mostly are, their sum is the tangents' sum turned.
//! - The scan's readings are read in place (no copy) when the sector's beams sit in index
//!   order, as they do for every ordinary scanner.
//!
//! Every choice here is the same for both sectors, so mirroring stays exact.

use robot::Reading;
use std::f64::consts::FRAC_PI_2;

/// A tangent whose |x| is at most this fraction of its |y| runs across the path: rounding
/// in the hit points must not flip it.
const ACROSS_TOLERANCE: f64 = 1e-9;

/// The sign bit of an `f64`.
const SIGN_BIT: u64 = 1 << 63;

/// Beams per group in the classification's fast path.
const GROUP: usize = 8;

/// A beam's class: bit 0 near, bit 1 far (both at once only under hysteresis).
const NEAR: u8 = 1;
const FAR: u8 = 2;

/// One sector's beams in left-form, in angle order from 0° outward, and per-step scratch.
#[derive(Debug, Clone, Default)]
pub(super) struct Sector {
    /// Index of each beam's reading in the scan.
    order: Vec<u32>,
    /// How `order` runs through the scan.
    layout: Layout,
    /// The bits of each beam's angle, in the order the beams sit in the scan (angle order
    /// for the `Scattered` layout).
    angle_bits: Vec<u64>,
    /// Left-form unit vectors: (cos |θ|, sin |θ|).
    cos: Vec<f64>,
    sin: Vec<f64>,
    /// Σ of the first k unit vectors at position k (one longer than the beams).
    prefix_cos: Vec<f64>,
    prefix_sin: Vec<f64>,
    /// How many leading beams sit at 0° (they belong to both sectors).
    center: usize,
    /// Per step, for the `Scattered` layout: the sector's readings in angle order.
    gathered: Vec<Reading>,
    /// The fast-test interval of each class, for the thresholds (by their bits) last used.
    intervals: Option<([u64; 2], Intervals)>,
    /// Per step: the beams split into runs of one class.
    runs: Vec<Run>,
    /// Per step, per near beam: hit x, y (with room for one more at either end of a run);
    /// unit tangent x, y; unit normal x, y.
    scratch: [Vec<f64>; 6],
    /// Per step, per near beam: how its normal is flipped (see [`tangent_and_flip`]).
    flips: Vec<u64>,
}

/// The fast-test interval of each class (see [`Thresholds::interval`]), by class.
type Intervals = [(f64, f64); 4];

/// How a sector's beams, in angle order, sit in the scan.
#[derive(Debug, Clone, Copy, Default)]
enum Layout {
    /// Readings `first`, `first + 1`, … (a scanner listing angles upward: the left sector).
    Ascending(usize),
    /// Readings `first`, `first − 1`, … (the right sector of such a scanner).
    Descending(usize),
    /// Any other order.
    #[default]
    Scattered,
}

/// Beams `start..end` of a sector, all of the same class.
#[derive(Debug, Clone, Copy)]
struct Run {
    class: u8,
    start: usize,
    end: usize,
}

/// One sector's raw (unnormalised) sums, in left-form.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct SectorSums {
    /// Whether the sector has any beam at all.
    pub(super) has_beams: bool,
    /// Whether some beam is near (far).
    pub(super) near_any: bool,
    pub(super) far_any: bool,
    /// Σ u over near beams.
    pub(super) near: [f64; 2],
    /// How many of the near beams sit at 0°.
    pub(super) near_center: usize,
    /// Σ u over far beams.
    pub(super) far: [f64; 2],
    /// Σ unit tangent, Σ unit normal (away from the obstacle) over near beams.
    pub(super) tangent: [f64; 2],
    pub(super) normal: [f64; 2],
}

/// Where a beam is near (`range < near_below`, range ≥ 0) and far (`range > far_above`).
#[derive(Debug, Clone, Copy)]
pub(super) struct Thresholds {
    pub(super) near_below: f64,
    pub(super) far_above: f64,
}

impl Thresholds {
    fn class(&self, r: f64) -> u8 {
        u8::from(r >= 0.0 && r < self.near_below) | (u8::from(r > self.far_above) << 1)
    }

    /// An interval (lo, hi] of ranges that surely have class `class`, for the fast test; it
    /// may be smaller than the class (then a beam just takes the full test), never larger.
    fn interval(&self, class: u8) -> (f64, f64) {
        // The largest range below `near_below`, so that `r ≤ hi` means `r < near_below`.
        let below_near = self.near_below.next_down();
        // Just below −0.0, so that `lo < r` means `r ≥ 0` (−0.0 included, as `r >= 0.0`).
        let non_negative = -f64::from_bits(1);
        match class {
            NEAR => (non_negative, below_near.min(self.far_above)),
            FAR => (self.far_above.max(below_near), f64::INFINITY),
            c if c == NEAR | FAR => (self.far_above.max(non_negative), below_near),
            _ => (f64::NAN, f64::NAN), // neither: always the full test
        }
    }
}

impl Sector {
    /// Lays out the sector's beams of the scan `readings`: (|θ| snapped, reading index),
    /// sorted outward from 0°.
    pub(super) fn rebuild(&mut self, readings: &[Reading], beams: &[(f64, u32)]) {
        self.order = beams.iter().map(|&(_, index)| index).collect();
        let steps = |step: i64| {
            self.order
                .windows(2)
                .all(|w| i64::from(w[1]) - i64::from(w[0]) == step)
        };
        self.layout = match self.order.first() {
            Some(&first) if steps(1) => Layout::Ascending(first as usize),
            Some(&first) if steps(-1) => Layout::Descending(first as usize),
            _ => Layout::Scattered,
        };
        let mut scan_order = self.order.clone();
        if let Layout::Descending(_) = self.layout {
            scan_order.reverse();
        }
        self.angle_bits = scan_order
            .iter()
            .map(|&index| readings[index as usize].angle.to_bits())
            .collect();
        self.center = beams.iter().take_while(|&&(m, _)| m == 0.0).count();
        // Snapped angles get exact vectors (cos(π/2) in floating point is 6e-17, not 0).
        (self.cos, self.sin) = beams
            .iter()
            .map(|&(magnitude, _)| {
                if magnitude == 0.0 {
                    (1.0, 0.0)
                } else if magnitude == FRAC_PI_2 {
                    (0.0, 1.0)
                } else {
                    (magnitude.cos(), magnitude.sin())
                }
            })
            .unzip();
        self.prefix_cos = prefix_sums(&self.cos);
        self.prefix_sin = prefix_sums(&self.sin);
        // At most one run per beam, plus an empty one before the first: no allocation per
        // step.
        self.runs = Vec::with_capacity(beams.len() + 1);
        self.scratch = std::array::from_fn(|_| vec![0.0; beams.len() + 2]);
        self.flips = vec![0; beams.len()];
    }

    /// The sector's sums for the scan `readings`, or `None` when the angles of the sector's
    /// beams are not those it was laid out for (`readings` must be as long as then).
    pub(super) fn sums(
        &mut self,
        readings: &[Reading],
        thresholds: Thresholds,
    ) -> Option<SectorSums> {
        let n = self.order.len();
        if n == 0 {
            return Some(SectorSums::default());
        }
        // Taken out meanwhile, so that the scan can borrow them while the sums are written.
        let (angle_bits, mut gathered) = (
            std::mem::take(&mut self.angle_bits),
            std::mem::take(&mut self.gathered),
        );
        let sums = match self.layout {
            Layout::Ascending(first) => {
                self.ascending_sums(&readings[first..first + n], &angle_bits, thresholds)
            }
            Layout::Descending(first) => {
                let scan = &readings[first + 1 - n..=first];
                // Whole groups aligned to the scan's end, where the angle order starts.
                let (tail, groups) = scan.as_rchunks::<GROUP>();
                let (tail_bits, group_bits) = angle_bits.as_rchunks::<GROUP>();
                let groups = groups.iter().zip(group_bits).rev();
                let range_at = |k: usize| scan[n - 1 - k].range;
                self.sums_by::<true>(groups, (tail, tail_bits), range_at, thresholds)
            }
            Layout::Scattered => {
                // Copied into angle order, so that they read as an ascending scan.
                gathered.clear();
                gathered.extend(self.order.iter().map(|&index| readings[index as usize]));
                self.ascending_sums(&gathered, &angle_bits, thresholds)
            }
        };
        (self.angle_bits, self.gathered) = (angle_bits, gathered);
        sums
    }

    /// The sums for a scan of the sector's beams in angle order, with their angles' bits.
    fn ascending_sums(
        &mut self,
        scan: &[Reading],
        angle_bits: &[u64],
        thresholds: Thresholds,
    ) -> Option<SectorSums> {
        let (groups, tail) = scan.as_chunks::<GROUP>();
        let (group_bits, tail_bits) = angle_bits.as_chunks::<GROUP>();
        let groups = groups.iter().zip(group_bits);
        self.sums_by::<false>(groups, (tail, tail_bits), |k| scan[k].range, thresholds)
    }

    /// The sums, with beam k's range given by `range_at(k)`; `groups` are the readings of
    /// beams `GROUP`·g … `GROUP`·g + `GROUP` − 1 with the bits their angles should have, and
    /// `tail` the beams after them, each in angle order or, if `REVERSED`, in reverse. `None`
    /// when an angle differs.
    #[inline(always)]
    fn sums_by<'a, const REVERSED: bool>(
        &mut self,
        groups: impl Iterator<Item = (&'a [Reading; GROUP], &'a [u64; GROUP])>,
        tail: (&[Reading], &[u64]),
        range_at: impl Fn(usize) -> f64,
        thresholds: Thresholds,
    ) -> Option<SectorSums> {
        if !self.split_into_runs::<REVERSED>(groups, tail, thresholds) {
            return None;
        }
        let mut sums = SectorSums {
            has_beams: true,
            ..SectorSums::default()
        };
        for run in &self.runs {
            let run_sum = [
                self.prefix_cos[run.end] - self.prefix_cos[run.start],
                self.prefix_sin[run.end] - self.prefix_sin[run.start],
            ];
            if run.class & NEAR != 0 {
                sums.near_any = true;
                sums.near = add(sums.near, run_sum);
                sums.near_center += run.end.min(self.center) - run.start.min(self.center);
            }
            if run.class & FAR != 0 {
                sums.far_any = true;
                sums.far = add(sums.far, run_sum);
            }
        }
        if sums.near_any {
            (sums.tangent, sums.normal) = self.surface_sums(&range_at);
        }
        Some(sums)
    }

    /// Splits the beams into runs of one class (see [`Sector::sums_by`] for the arguments);
    /// false when an angle is not as laid out.
    #[inline(always)]
    fn split_into_runs<'a, const REVERSED: bool>(
        &mut self,
        groups: impl Iterator<Item = (&'a [Reading; GROUP], &'a [u64; GROUP])>,
        (tail, tail_bits): (&[Reading], &[u64]),
        thresholds: Thresholds,
    ) -> bool {
        let n = self.cos.len();
        self.runs.clear();
        let intervals = self.intervals(thresholds);
        let (mut class, mut start) = (0, 0);
        let (mut lo, mut hi) = intervals[usize::from(class)];
        let mut visit = |k: usize, r: f64, lo: &mut f64, hi: &mut f64| {
            if !(*lo < r && r <= *hi) {
                let here = thresholds.class(r);
                if here != class {
                    self.runs.push(Run {
                        class,
                        start,
                        end: k,
                    });
                    (class, start) = (here, k);
                    (*lo, *hi) = intervals[usize::from(class)];
                }
            }
        };
        // The common case: a whole group in the current run's class (one branch for it).
        let (mut groups, mut k, mut angle_diff) = (groups, 0, 0);
        loop {
            let (passed, diff, stopped) = skip_inside(&mut groups, lo, hi);
            angle_diff |= diff;
            k += GROUP * passed;
            let Some(group) = stopped else {
                break;
            };
            for i in 0..GROUP {
                let reading = &group[if REVERSED { GROUP - 1 - i } else { i }];
                visit(k + i, reading.range, &mut lo, &mut hi);
            }
            k += GROUP;
        }
        // The tail beams one by one, in angle order.
        let tail = tail.iter().zip(tail_bits);
        let mut visit_tail = |(reading, bits): (&Reading, &u64)| {
            angle_diff |= reading.angle.to_bits() ^ bits;
            visit(k, reading.range, &mut lo, &mut hi);
            k += 1;
        };
        if REVERSED {
            tail.rev().for_each(&mut visit_tail);
        } else {
            tail.for_each(&mut visit_tail);
        }
        self.runs.push(Run {
            class,
            start,
            end: n,
        });
        angle_diff == 0
    }

    /// The fast-test interval of each class (see [`Thresholds::interval`]), kept while the
    /// thresholds stay the same (they change only under hysteresis).
    fn intervals(&mut self, thresholds: Thresholds) -> Intervals {
        let key = [thresholds.near_below, thresholds.far_above].map(f64::to_bits);
        match self.intervals {
            Some((cached, intervals)) if cached == key => intervals,
            _ => {
                let intervals = [0, NEAR, FAR, NEAR | FAR].map(|class| thresholds.interval(class));
                self.intervals = Some((key, intervals));
                intervals
            }
        }
    }

    /// Σ unit tangent and Σ unit normal (away from the obstacle) over the near beams.
    #[inline(always)]
    fn surface_sums(&mut self, range_at: &impl Fn(usize) -> f64) -> ([f64; 2], [f64; 2]) {
        let (mut tangent, mut normal) = ([0.0; 2], [0.0; 2]);
        for i in 0..self.runs.len() {
            let Run { class, start, end } = self.runs[i];
            if class & NEAR == 0 {
                continue;
            }
            let (t, n) = match self.run_surface_sums(range_at, start, end) {
                // Coincident neighbours (a zero chord) poison the fast path: redo the run.
                (t, n) if t.iter().chain(&n).all(|v| v.is_finite()) => (t, n),
                _ => self.careful_run_surface_sums(range_at, start, end),
            };
            (tangent, normal) = (add(tangent, t), add(normal, n));
        }
        (tangent, normal)
    }

    /// The surface sums of the near run `start..end`, assuming every chord is non-zero (a
    /// zero chord makes them non-finite).
    #[inline(always)]
    fn run_surface_sums(
        &mut self,
        range_at: &impl Fn(usize) -> f64,
        start: usize,
        end: usize,
    ) -> ([f64; 2], [f64; 2]) {
        let (cos, sin) = (&self.cos[start..end], &self.sin[start..end]);
        let n = cos.len();
        if n == 1 {
            // A lone near beam: take the surface as facing the robot.
            return directions_across_beam(cos[0], sin[0]);
        }
        let [hit_x, hit_y, tangent_x, tangent_y, normal_x, normal_y] = &mut self.scratch;
        let (hit_x, hit_y) = (&mut hit_x[start..end + 2], &mut hit_y[start..end + 2]);
        run_hits(|k| range_at(start + k), [cos, sin], hit_x, hit_y);
        let [tangent_x, tangent_y] = [tangent_x, tangent_y].map(|v| &mut v[start..end]);
        let flips = &mut self.flips[start..end];
        let (all, any) = run_tangents([hit_x, hit_y], [cos, sin], tangent_x, tangent_y, flips);
        let tangent = lane_sums([&*tangent_x, &*tangent_y]);
        if all == any {
            // All normals flipped alike: their sum is the tangents' sum turned, bit for bit.
            return (tangent, normal(tangent, all));
        }
        let [normal_x, normal_y] = [normal_x, normal_y].map(|v| &mut v[start..end]);
        for k in 0..n {
            [normal_x[k], normal_y[k]] = normal([tangent_x[k], tangent_y[k]], flips[k]);
        }
        (tangent, lane_sums([&*normal_x, &*normal_y]))
    }

    /// The surface sums of the near run `start..end`, beam by beam, any chord allowed.
    fn careful_run_surface_sums(
        &self,
        range_at: &impl Fn(usize) -> f64,
        start: usize,
        end: usize,
    ) -> ([f64; 2], [f64; 2]) {
        let hit = |k: usize| {
            let r = range_at(k);
            [r * self.cos[k], r * self.sin[k]]
        };
        let (mut tangent, mut normal) = ([0.0; 2], [0.0; 2]);
        for k in start..end {
            let (prev, next) = (hit(k.max(start + 1) - 1), hit((k + 1).min(end - 1)));
            let chord = [next[0] - prev[0], next[1] - prev[1]];
            let (c, s) = (self.cos[k], self.sin[k]);
            let (t, n) = if (chord[0] * chord[0] + chord[1] * chord[1]).is_normal() {
                directions(chord[0], chord[1], c, s)
            } else {
                directions_across_beam(c, s)
            };
            (tangent, normal) = (add(tangent, t), add(normal, n));
        }
        (tangent, normal)
    }
}

/// Takes groups while all their ranges lie in (`lo`, `hi`]: how many did, the OR of the angle
/// differences (see [`check_beams`]) of those and of the group that stopped it, and that
/// group. Not inlined: in a function of its own, the loop keeps everything in registers.
#[inline(never)]
fn skip_inside<'a>(
    groups: &mut impl Iterator<Item = (&'a [Reading; GROUP], &'a [u64; GROUP])>,
    lo: f64,
    hi: f64,
) -> (usize, u64, Option<&'a [Reading; GROUP]>) {
    let (mut passed, mut angle_diff) = (0, 0);
    for (group, bits) in groups {
        let (inside, diff) = check_beams(group, bits, lo, hi);
        angle_diff |= diff;
        if !inside {
            return (passed, angle_diff, Some(group));
        }
        passed += 1;
    }
    (passed, angle_diff, None)
}

/// Whether the ranges of all `readings` lie in (`lo`, `hi`], and the OR of the differences
/// between their angles' bits and `angle_bits`. No early exit, so that the comparisons
/// vectorise.
#[inline(always)]
fn check_beams(readings: &[Reading], angle_bits: &[u64], lo: f64, hi: f64) -> (bool, u64) {
    readings
        .iter()
        .zip(angle_bits)
        .fold((true, 0), |(inside, diff), (reading, &bits)| {
            let r = reading.range;
            (
                inside & (lo < r) & (r <= hi),
                diff | (reading.angle.to_bits() ^ bits),
            )
        })
}

fn prefix_sums(values: &[f64]) -> Vec<f64> {
    let mut sums = Vec::with_capacity(values.len() + 1);
    let mut total = 0.0;
    sums.push(total);
    for &v in values {
        total += v;
        sums.push(total);
    }
    sums
}

/// The hits of a run's beams, in `hit_x`, `hit_y` from index 1, with the end ones repeated
/// outside (at 0 and past the last): then every chord is next − previous hit, which at the
/// ends is the one-sided difference. The outputs are separate parameters so that the compiler
/// knows they do not overlap the inputs.
#[inline(always)]
fn run_hits(
    range_at: impl Fn(usize) -> f64,
    [cos, sin]: [&[f64]; 2],
    hit_x: &mut [f64],
    hit_y: &mut [f64],
) {
    let n = cos.len();
    let (sin, run_x, run_y) = (&sin[..n], &mut hit_x[1..=n], &mut hit_y[1..=n]);
    for k in 0..n {
        let r = range_at(k);
        run_x[k] = r * cos[k];
        run_y[k] = r * sin[k];
    }
    for hits in [hit_x, hit_y] {
        (hits[0], hits[n + 1]) = (hits[1], hits[n]);
    }
}

/// Each beam's unit tangent and normal flip (see [`tangent_and_flip`]) from its chord of
/// `hits` (with the end ones repeated outside the run) and its direction; and the AND and the
/// OR of the flips. The outputs are separate parameters so that the compiler knows they do
/// not overlap the inputs.
#[inline(always)]
fn run_tangents(
    [hit_x, hit_y]: [&[f64]; 2],
    [cos, sin]: [&[f64]; 2],
    tangent_x: &mut [f64],
    tangent_y: &mut [f64],
    flips: &mut [u64],
) -> (u64, u64) {
    let n = cos.len();
    let (next_x, prev_x, next_y, prev_y) = (&hit_x[2..], &hit_x[..n], &hit_y[2..], &hit_y[..n]);
    let (sin, tangent_x, tangent_y, flips) = (
        &sin[..n],
        &mut tangent_x[..n],
        &mut tangent_y[..n],
        &mut flips[..n],
    );
    let (mut all, mut any) = (SIGN_BIT, 0);
    // Equal-length slices and a branch-free body: this loop vectorises.
    for k in 0..n {
        let chord = [next_x[k] - prev_x[k], next_y[k] - prev_y[k]];
        let (t, flip) = tangent_and_flip(chord[0], chord[1], cos[k], sin[k]);
        [tangent_x[k], tangent_y[k]] = t;
        flips[k] = flip;
        (all, any) = (all & flip, any | flip);
    }
    (all, any)
}

/// The unit tangent (oriented as the parent module says) and the unit normal away from the
/// obstacle, from a non-zero `chord` of neighbouring hits around the beam u = (c, s).
#[inline(always)]
fn directions(tx: f64, ty: f64, c: f64, s: f64) -> ([f64; 2], [f64; 2]) {
    let (t, flip) = tangent_and_flip(tx, ty, c, s);
    (t, normal(t, flip))
}

/// The unit tangent of [`directions`], and the sign bit by which its normal is flipped.
///
/// Branch-free (each `if` is a select), so a loop over beams vectorises.
#[inline(always)]
fn tangent_and_flip(tx: f64, ty: f64, c: f64, s: f64) -> ([f64; 2], u64) {
    // Forward; a tangent across the path (x zero up to rounding, as for a wall straight
    // ahead) points away from the sector's side instead. So it is turned back when x, or
    // across the path −y, is negative: the sign bit of one that is non-zero (the chord is).
    let across = tx.abs() <= ACROSS_TOLERANCE * ty.abs();
    let backward = if across { -ty } else { tx }.to_bits() & SIGN_BIT;
    let scale = f64::from_bits((tx * tx + ty * ty).sqrt().recip().to_bits() ^ backward);
    let (tx, ty) = (tx * scale, ty * scale);
    // The normal is the tangent turned by −90°, flipped if that points into the obstacle
    // (along the beam).
    let into_obstacle = ty * c - tx * s > 0.0;
    ([tx, ty], u64::from(into_obstacle) << 63)
}

/// The tangent `t` (or a sum of tangents) turned by −90° and flipped by the sign bit `flip`.
/// The negation is 0 − x: for a sum of negated terms that is the negated sum bit for bit, also
/// when the sum is 0 (then +0, not −0).
#[inline(always)]
fn normal([tx, ty]: [f64; 2], flip: u64) -> [f64; 2] {
    if flip == 0 {
        [ty, 0.0 - tx]
    } else {
        [0.0 - ty, tx]
    }
}

/// [`directions`] for a surface facing the robot: the tangent is u turned by −90°.
fn directions_across_beam(c: f64, s: f64) -> ([f64; 2], [f64; 2]) {
    directions(s, -c, c, s)
}

/// Σ of each of some equally long arrays, element k in lane k mod 4: independent chains of
/// additions, so they overlap. All in one loop, which vectorises.
#[inline(never)]
fn lane_sums<const N: usize>(values: [&[f64]; N]) -> [f64; N] {
    const LANES: usize = 4;
    let mut lanes = [[0.0; LANES]; N];
    let chunks = values.map(|v| v.as_chunks::<LANES>());
    for (g, _) in chunks[0].0.iter().enumerate() {
        for (sums, (groups, _)) in lanes.iter_mut().zip(&chunks) {
            for lane in 0..LANES {
                sums[lane] += groups[g][lane];
            }
        }
    }
    for (sums, (_, rest)) in lanes.iter_mut().zip(&chunks) {
        for (lane, &v) in sums.iter_mut().zip(*rest) {
            *lane += v;
        }
    }
    lanes.map(|l| (l[0] + l[1]) + (l[2] + l[3]))
}

fn add(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    [a[0] + b[0], a[1] + b[1]]
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn thresholds() -> impl Strategy<Value = Thresholds> {
        (0.0..4.0f64, -1.0..1.0f64).prop_map(|(dmax, band)| Thresholds {
            near_below: dmax + band,
            far_above: dmax - band,
        })
    }

    fn range() -> impl Strategy<Value = f64> {
        prop_oneof![
            -1.0..6.0f64,
            Just(0.0),
            Just(-0.0),
            Just(f64::INFINITY),
            Just(f64::NAN)
        ]
    }

    /// A sector of `n` beams 1° apart from 0°, scanned in order, laid out for readings whose
    /// angles are all 0 (as the tests give them).
    fn sector(n: usize) -> Sector {
        let beams: Vec<(f64, u32)> = (0..n)
            .map(|k| ((k as f64).to_radians().min(FRAC_PI_2), k as u32))
            .collect();
        let mut sector = Sector::default();
        let readings = vec![
            Reading {
                angle: 0.0,
                range: 0.0
            };
            n
        ];
        sector.rebuild(&readings, &beams);
        sector
    }

    proptest! {
        #[test]
        fn the_fast_interval_never_claims_a_wrong_class(t in thresholds(), r in range(), class in 0u8..4) {
            let (lo, hi) = t.interval(class);
            if lo < r && r <= hi {
                prop_assert_eq!(t.class(r), class);
            }
        }

        #[test]
        fn runs_cover_the_beams_with_their_classes(
            t in thresholds(),
            ranges in prop::collection::vec(range(), 1..40),
        ) {
            let mut s = sector(ranges.len());
            let readings: Vec<Reading> =
                ranges.iter().map(|&range| Reading { angle: 0.0, range }).collect();
            let sums = s.sums(&readings, t).unwrap();
            let mut next = 0;
            for run in &s.runs {
                prop_assert_eq!(run.start, next);
                for &r in &ranges[run.start..run.end] {
                    prop_assert_eq!(t.class(r), run.class);
                }
                next = run.end;
            }
            prop_assert_eq!(next, ranges.len());
            prop_assert_eq!(sums.near_any, ranges.iter().any(|&r| t.class(r) & NEAR != 0));
        }

        #[test]
        fn fast_and_careful_surface_sums_agree(ranges in prop::collection::vec(0.1..1.9f64, 2..60)) {
            let mut s = sector(ranges.len());
            let range_at = |k: usize| ranges[k];
            let (ft, fnorm) = s.run_surface_sums(&range_at, 0, ranges.len());
            let (ct, cnorm) = s.careful_run_surface_sums(&range_at, 0, ranges.len());
            for (a, b) in ft.iter().chain(&fnorm).zip(ct.iter().chain(&cnorm)) {
                prop_assert!((a - b).abs() < 1e-9, "{a} vs {b}");
            }
        }
    }

    #[test]
    fn coincident_neighbours_take_the_careful_path() {
        // Beams 0 and 2 hit the same point (both at 0°, same range): a zero chord for beam 1.
        let beams = [(0.0, 0), (0.1, 1), (0.0, 2)];
        let mut s = Sector::default();
        let readings = [1.0, 1.0, 1.0].map(|range| Reading { angle: 0.0, range });
        s.rebuild(&readings, &beams);
        let sums = s
            .sums(
                &readings,
                Thresholds {
                    near_below: 2.0,
                    far_above: 2.0,
                },
            )
            .unwrap();
        assert!(sums.near_any);
        assert!(
            sums.tangent
                .iter()
                .chain(&sums.normal)
                .all(|v| v.is_finite())
        );
    }
}
