//! One front sector, evaluated in "left-form" (see the parent module): the raw sums behind
//! AOS, AO, ROT, RONT, RON and AON.
//!
//! Why it is shaped like this (speed, SPEC: ≤ 0.5 µs for a whole 181-beam scan):
//! - Near and far beams come in runs of neighbours. Classifying a beam is mostly one
//!   interval test against its run's class; a run's Σ u is a difference of prefix sums.
//! - Inside a near run every beam's neighbours are near, so the tangents of a run are
//!   computed by plain loops over slices, which the compiler vectorises.
//! - The scan's readings are read in place (no copy) when the sector's beams sit in index
//!   order, as they do for every ordinary scanner.
//!
//! Every choice here is the same for both sectors, so mirroring stays exact.

use robot::Reading;
use std::f64::consts::FRAC_PI_2;

/// A tangent whose |x| is at most this fraction of its |y| runs across the path: rounding
/// in the hit points must not flip it.
const ACROSS_TOLERANCE: f64 = 1e-9;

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
    /// Left-form unit vectors: (cos |θ|, sin |θ|).
    cos: Vec<f64>,
    sin: Vec<f64>,
    /// Σ of the first k unit vectors at position k (one longer than the beams).
    prefix_cos: Vec<f64>,
    prefix_sin: Vec<f64>,
    /// How many leading beams sit at 0° (they belong to both sectors).
    center: usize,
    /// Per step: the beams split into runs of one class.
    runs: Vec<Run>,
    /// Per step, per near beam: hit x, y; chord x, y; unit tangent x, y; unit normal x, y.
    scratch: [Vec<f64>; 8],
}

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
    /// Lays out the sector's beams: (|θ| snapped, reading index), sorted outward from 0°.
    pub(super) fn rebuild(&mut self, beams: &[(f64, u32)]) {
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
        self.scratch = std::array::from_fn(|_| vec![0.0; beams.len()]);
    }

    /// The sector's sums for the scan `readings` (the one it was laid out for).
    pub(super) fn sums(&mut self, readings: &[Reading], thresholds: Thresholds) -> SectorSums {
        let n = self.order.len();
        if n == 0 {
            return SectorSums::default();
        }
        // Groups of four beams in angle order, for the classification's fast path.
        let group = |a: &Reading, b: &Reading, c: &Reading, d: &Reading| {
            [a.range, b.range, c.range, d.range]
        };
        match self.layout {
            Layout::Ascending(first) => {
                let scan = &readings[first..first + n];
                let groups = scan
                    .chunks_exact(4)
                    .map(|c| group(&c[0], &c[1], &c[2], &c[3]));
                self.sums_by(groups, |k| scan[k].range, thresholds)
            }
            Layout::Descending(first) => {
                let scan = &readings[first + 1 - n..=first];
                let groups = scan
                    .rchunks_exact(4)
                    .map(|c| group(&c[3], &c[2], &c[1], &c[0]));
                self.sums_by(groups, |k| scan[n - 1 - k].range, thresholds)
            }
            Layout::Scattered => {
                let order = std::mem::take(&mut self.order);
                let range_at = |k: usize| readings[order[k] as usize].range;
                let groups = (0..n / 4).map(|g| {
                    let k = 4 * g;
                    [
                        range_at(k),
                        range_at(k + 1),
                        range_at(k + 2),
                        range_at(k + 3),
                    ]
                });
                let sums = self.sums_by(groups, range_at, thresholds);
                self.order = order;
                sums
            }
        }
    }

    /// The sums, with beam k's range given by `range_at(k)`, and the ranges of beams
    /// 4g … 4g + 3 by the g-th item of `groups` (the whole groups, in order).
    #[inline(always)]
    fn sums_by(
        &mut self,
        groups: impl Iterator<Item = [f64; 4]>,
        range_at: impl Fn(usize) -> f64,
        thresholds: Thresholds,
    ) -> SectorSums {
        self.split_into_runs(groups, &range_at, thresholds);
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
        sums
    }

    /// Splits the beams into runs of one class.
    #[inline(always)]
    fn split_into_runs(
        &mut self,
        groups: impl Iterator<Item = [f64; 4]>,
        range_at: &impl Fn(usize) -> f64,
        thresholds: Thresholds,
    ) {
        let n = self.cos.len();
        self.runs.clear();
        let (mut class, mut start) = (0, 0);
        let (mut lo, mut hi) = thresholds.interval(class);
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
                    (*lo, *hi) = thresholds.interval(class);
                }
            }
        };
        let mut k = 0;
        for ranges in groups {
            // The common case: all four in the current run's class (one branch for four).
            let [a, b, c, d] = ranges;
            let inside = |r: f64| (lo < r) & (r <= hi);
            if !(inside(a) & inside(b) & inside(c) & inside(d)) {
                for (i, r) in [a, b, c, d].into_iter().enumerate() {
                    visit(k + i, r, &mut lo, &mut hi);
                }
            }
            k += 4;
        }
        for k in k..n {
            visit(k, range_at(k), &mut lo, &mut hi);
        }
        self.runs.push(Run {
            class,
            start,
            end: n,
        });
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
        let [
            hit_x,
            hit_y,
            chord_x,
            chord_y,
            tangent_x,
            tangent_y,
            normal_x,
            normal_y,
        ] = self.scratch.each_mut().map(|v| &mut v[start..end]);
        for k in 0..cos.len() {
            let r = range_at(start + k);
            hit_x[k] = r * cos[k];
            hit_y[k] = r * sin[k];
        }
        if cos.len() == 1 {
            // A lone near beam: take the surface as facing the robot.
            let (t, n) = directions_across_beam(cos[0], sin[0]);
            return (t, n);
        }
        chords(hit_x, chord_x);
        chords(hit_y, chord_y);
        // Equal-length slices and a branch-free body: this loop vectorises.
        for k in 0..cos.len() {
            let (t, n) = directions(chord_x[k], chord_y[k], cos[k], sin[k]);
            [tangent_x[k], tangent_y[k]] = t;
            [normal_x[k], normal_y[k]] = n;
        }
        (
            [lane_sum(tangent_x), lane_sum(tangent_y)],
            [lane_sum(normal_x), lane_sum(normal_y)],
        )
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

/// Differences of neighbouring hits along a run of at least two: central inside, one-sided
/// at the ends.
#[inline(always)]
fn chords(hits: &[f64], chords: &mut [f64]) {
    let n = hits.len();
    chords[0] = hits[1] - hits[0];
    chords[n - 1] = hits[n - 1] - hits[n - 2];
    // Shifted slices rather than indices: no bounds checks, so the loop vectorises.
    for ((chord, next), prev) in chords[1..n - 1].iter_mut().zip(&hits[2..]).zip(hits) {
        *chord = next - prev;
    }
}

/// The unit tangent (oriented as the parent module says) and the unit normal away from the
/// obstacle, from a non-zero `chord` of neighbouring hits around the beam u = (c, s).
///
/// Branch-free (each `if` is a select), so a loop over beams vectorises.
#[inline(always)]
fn directions(tx: f64, ty: f64, c: f64, s: f64) -> ([f64; 2], [f64; 2]) {
    // Forward; a tangent across the path (x zero up to rounding, as for a wall straight
    // ahead) points away from the sector's side instead.
    let across = tx.abs() <= ACROSS_TOLERANCE * ty.abs();
    let backward = if across { ty > 0.0 } else { tx < 0.0 };
    let scale = negated_if((tx * tx + ty * ty).sqrt().recip(), backward);
    let (tx, ty) = (tx * scale, ty * scale);
    // Turned by −90°; flipped if that points into the obstacle (along the beam).
    let into_obstacle = ty * c - tx * s > 0.0;
    (
        [tx, ty],
        [
            negated_if(ty, into_obstacle),
            negated_if(-tx, into_obstacle),
        ],
    )
}

/// `-x` when `negate`, else `x`: a sign flip, which vectorises better than a select.
#[inline(always)]
fn negated_if(x: f64, negate: bool) -> f64 {
    f64::from_bits(x.to_bits() ^ (u64::from(negate) << 63))
}

/// [`directions`] for a surface facing the robot: the tangent is u turned by −90°.
fn directions_across_beam(c: f64, s: f64) -> ([f64; 2], [f64; 2]) {
    directions(s, -c, c, s)
}

/// Σ values in four lanes: independent chains of additions, so they overlap.
#[inline(always)]
fn lane_sum(values: &[f64]) -> f64 {
    const LANES: usize = 4;
    let mut lanes = [0.0; LANES];
    let groups = values.chunks_exact(LANES);
    let rest = groups.remainder();
    for group in groups {
        for lane in 0..LANES {
            lanes[lane] += group[lane];
        }
    }
    for (lane, &v) in lanes.iter_mut().zip(rest) {
        *lane += v;
    }
    (lanes[0] + lanes[1]) + (lanes[2] + lanes[3])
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

    /// A sector of `n` beams 1° apart from 0°, scanned in order.
    fn sector(n: usize) -> Sector {
        let beams: Vec<(f64, u32)> = (0..n)
            .map(|k| ((k as f64).to_radians().min(FRAC_PI_2), k as u32))
            .collect();
        let mut sector = Sector::default();
        sector.rebuild(&beams);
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
            let sums = s.sums(&readings, t);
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
        s.rebuild(&beams);
        let readings = [1.0, 1.0, 1.0].map(|range| Reading { angle: 0.0, range });
        let sums = s.sums(
            &readings,
            Thresholds {
                near_below: 2.0,
                far_above: 2.0,
            },
        );
        assert!(sums.near_any);
        assert!(
            sums.tangent
                .iter()
                .chain(&sums.normal)
                .all(|v| v.is_finite())
        );
    }
}
