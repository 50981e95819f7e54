//! Evaluating the 14 primitives on one [`Percept`] (SPEC §3).
//!
//! Configuration ([`PrimitiveConfig`], defaults in its `Default`):
//! - `dmax` = 2.0 m: a reading is *near* when its range is below `dmax`, *far* when above.
//! - `hysteresis` = 0.0 m (off): half-width of a band around `dmax` against BAC flicker. A
//!   precondition that held at the previous step keeps holding until the readings leave the
//!   band (near: range < `dmax + hysteresis`; far: range > `dmax − hysteresis`); one that did
//!   not hold needs them to cross it (`dmax − hysteresis`, `dmax + hysteresis`). The state is
//!   per precondition: front left near, front right near, left far, right far, rear near.
//!
//! Readings are taken by angle, never by index. Front primitives use the front readings
//! with angle (wrapped to (−180°, 180°]) in [−90°, 90°]: left sector [0°, 90°], right sector
//! [−90°, 0°], the 0° beam in both. An angle within 1e-9 rad of 0° or ±90° counts as exactly
//! there, since scanners compute their beam angles in floating point. ROR uses every reading
//! of `Percept::rear`; without rear readings ROR is *unavailable* (inactive, and
//! [`Outputs::is_available`] says so). A sector without readings makes its primitives
//! unavailable in the same way. Readings with a NaN or negative range are ignored.
//!
//! Per beam: unit direction u = (cos θ, sin θ), hit point p = r·u. The tangent at a near hit
//! is p_next − p_prev over its neighbours in angle order within the sector when those are
//! near (one-sided at the sector's ends and next to non-near beams); an isolated near hit (or
//! coincident neighbours) takes the surface as facing the robot. Tangents point forward
//! (positive x); one across the path (|x| ≤ 1e-9·|y|, e.g. a wall straight ahead, where
//! rounding alone decides the sign of x) points away from the sector's side. RON's normal is
//! the tangent turned by 90° toward the robot's side of the surface (on a tie, clockwise in
//! the left sector and counter-clockwise in the right); AON is its opposite; RONT is u turned
//! by 90° toward the front (for the 0° beam: away from the sector's side). Every beam vector
//! is unit length and each sector sum is normalised (zero stays zero). ROF and ROR can be
//! active with a zero vector when opposite pushes cancel exactly.
//!
//! Mirroring is exact by construction: both sectors run through one function on
//! "left-form" beams — a right-sector beam at −θ enters as its mirror image at +θ, unit
//! vectors are computed from |θ|, and beams are taken in order of |θ| — and the right
//! sector's results are mirrored back. ROF combines the two sectors with commutative
//! operations only, so it mirrors exactly too (up to the sign of a zero).
//!
//! Speed: no allocation per step. Each sector's unit vectors, prefix sums and angle order are
//! cached by the scan's angle list and rebuilt only when the angles change; the per-step
//! work is in the `sector` submodule.

mod sector;

use crate::bac::Bac;
use crate::primitive::{Primitive, PrimitiveSet, PrimitiveType, Side};
use crate::vector::normalize;
use robot::{Percept, Reading};
use sector::{Sector, SectorSums, Thresholds};
use serde::Serialize;
use std::f64::consts::FRAC_PI_2;

/// Angles this close to 0° or ±90° (radians) count as exactly there.
const ANGLE_SNAP: f64 = 1e-9;

/// The primitives' parameters (see the module header for meanings and defaults).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PrimitiveConfig {
    /// Near/far threshold, metres.
    pub dmax: f64,
    /// Half-width of the precondition hysteresis band around `dmax`, metres; 0 = off.
    pub hysteresis: f64,
}

impl Default for PrimitiveConfig {
    fn default() -> Self {
        PrimitiveConfig {
            dmax: 2.0,
            hysteresis: 0.0,
        }
    }
}

/// Preconditions that cannot be run with.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum PreconditionError {
    /// `dmax` is not a positive number of metres.
    #[error("must be a positive number of metres, got {0}")]
    Dmax(f64),
    /// `hysteresis` is outside [0, `dmax`).
    #[error("must be a number of metres at least 0 and below dmax ({dmax} m), got {hysteresis}")]
    Hysteresis {
        /// The half-width given.
        hysteresis: f64,
        /// The threshold it must stay below.
        dmax: f64,
    },
}

impl PrimitiveConfig {
    /// The preconditions with `dmax` and `hysteresis`, checked (see [`PrimitiveConfig::check`]).
    pub fn new(dmax: f64, hysteresis: f64) -> Result<PrimitiveConfig, PreconditionError> {
        let config = PrimitiveConfig { dmax, hysteresis };
        config.check()?;
        Ok(config)
    }

    /// Refuses a `dmax` that is not a positive number of metres, and a `hysteresis` outside
    /// [0, `dmax`): the band round `dmax` must leave some range near.
    pub fn check(&self) -> Result<(), PreconditionError> {
        if !(self.dmax.is_finite() && self.dmax > 0.0) {
            return Err(PreconditionError::Dmax(self.dmax));
        }
        if !(self.hysteresis >= 0.0 && self.hysteresis < self.dmax) {
            return Err(PreconditionError::Hysteresis {
                hysteresis: self.hysteresis,
                dmax: self.dmax,
            });
        }
        Ok(())
    }
}

/// One primitive's result at one step.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PrimitiveOutput {
    /// Which primitive.
    pub primitive: Primitive,
    /// Unit vector in the robot frame, or zero.
    pub vector: [f64; 2],
    /// Whether its precondition holds.
    pub active: bool,
    /// False when the sensor it needs gave no readings (then it is inactive).
    pub available: bool,
}

/// All 14 primitives' results at one step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Outputs {
    vectors: [[f64; 2]; Primitive::COUNT],
    active: PrimitiveSet,
    unavailable: PrimitiveSet,
}

impl Outputs {
    /// The primitive's vector: unit length, or zero when inactive.
    pub fn vector(&self, primitive: Primitive) -> [f64; 2] {
        self.vectors[primitive.index()]
    }

    /// Every primitive's vector, in canonical order.
    pub(crate) fn vectors(&self) -> &[[f64; 2]; Primitive::COUNT] {
        &self.vectors
    }

    /// Whether the primitive's precondition holds.
    pub fn is_active(&self, primitive: Primitive) -> bool {
        self.active.contains(primitive)
    }

    /// False when the primitive could not be evaluated (ROR without rear readings, or a
    /// sector without readings); it is then inactive.
    pub fn is_available(&self, primitive: Primitive) -> bool {
        !self.unavailable.contains(primitive)
    }

    /// The active primitives.
    pub fn active(&self) -> PrimitiveSet {
        self.active
    }

    /// The primitives that could not be evaluated.
    pub fn unavailable(&self) -> PrimitiveSet {
        self.unavailable
    }

    /// The BAC over the primitives in `in_use`.
    pub fn bac(&self, in_use: PrimitiveSet) -> Bac {
        Bac::new(self.active.intersection(in_use))
    }

    /// Every primitive's result, in canonical order.
    pub fn iter(&self) -> impl Iterator<Item = PrimitiveOutput> + '_ {
        Primitive::ALL.into_iter().map(|primitive| PrimitiveOutput {
            primitive,
            vector: self.vector(primitive),
            active: self.is_active(primitive),
            available: self.is_available(primitive),
        })
    }

    /// Marks `primitive` active with `vector` (outputs start all inactive with zero vectors).
    fn activate(&mut self, primitive: Primitive, vector: [f64; 2]) {
        self.vectors[primitive.index()] = vector;
        self.active.insert(primitive);
    }
}

/// Evaluates the primitives step after step, reusing its buffers.
#[derive(Debug, Clone)]
pub struct Evaluator {
    config: PrimitiveConfig,
    front: FrontLayout,
    rear: RearLayout,
    held: HeldPreconditions,
    outputs: Outputs,
}

impl Evaluator {
    /// An evaluator with the given parameters.
    pub fn new(config: PrimitiveConfig) -> Evaluator {
        Evaluator {
            config,
            front: FrontLayout::default(),
            rear: RearLayout::default(),
            held: HeldPreconditions::default(),
            outputs: Outputs::default(),
        }
    }

    /// The parameters.
    pub fn config(&self) -> PrimitiveConfig {
        self.config
    }

    /// Forgets the hysteresis state (the start of a new run).
    pub fn reset(&mut self) {
        self.held = HeldPreconditions::default();
    }

    /// The results of the last [`Evaluator::evaluate`] (all inactive before the first).
    pub fn outputs(&self) -> &Outputs {
        &self.outputs
    }

    /// Evaluates all 14 primitives on `percept`.
    pub fn evaluate(&mut self, percept: &Percept) -> &Outputs {
        let held = self.held;
        let thresholds = |near_held, far_held| Thresholds {
            near_below: self.config.near_below(near_held),
            far_above: self.config.far_above(far_held),
        };
        let [left, right] = self.front.sums(
            &percept.front.readings,
            [
                thresholds(held.left_near, held.left_far),
                thresholds(held.right_near, held.right_far),
            ],
        );
        let rear = match &percept.rear {
            Some(scan) if !scan.readings.is_empty() => {
                self.rear.update(&scan.readings);
                Some(
                    self.rear
                        .push(&scan.readings, self.config.near_below(held.rear_near)),
                )
            }
            _ => None,
        };

        let out = &mut self.outputs;
        *out = Outputs::default();
        write_sector(out, Side::Left, &left);
        write_sector(out, Side::Right, &right);
        write_rof(out, &left, &right);
        match rear {
            Some(Some(push)) => out.activate(Primitive::Ror, push),
            Some(None) => {}
            None => out.unavailable.insert(Primitive::Ror),
        }

        self.held = HeldPreconditions {
            left_near: left.near_any,
            right_near: right.near_any,
            left_far: left.far_any,
            right_far: right.far_any,
            rear_near: out.is_active(Primitive::Ror),
        };
        &self.outputs
    }
}

impl PrimitiveConfig {
    fn near_below(&self, held: bool) -> f64 {
        if held {
            self.dmax + self.hysteresis
        } else {
            self.dmax - self.hysteresis
        }
    }

    fn far_above(&self, held: bool) -> f64 {
        if held {
            self.dmax - self.hysteresis
        } else {
            self.dmax + self.hysteresis
        }
    }
}

/// Which preconditions held at the previous step (only matters with hysteresis).
#[derive(Debug, Clone, Copy, Default)]
struct HeldPreconditions {
    left_near: bool,
    right_near: bool,
    left_far: bool,
    right_far: bool,
    rear_near: bool,
}

/// Writes one sector's sided primitives, mirroring the right sector back from left-form.
fn write_sector(out: &mut Outputs, side: Side, sums: &SectorSums) {
    let to_side = |v: [f64; 2]| match side {
        Side::Left => v,
        Side::Right => [v[0], -v[1]],
    };
    if !sums.has_beams {
        // Every type but ROF and ROR has a version per side.
        for kind in &PrimitiveType::ALL[2..] {
            out.unavailable.insert(kind.version(side));
        }
        return;
    }
    if sums.far_any {
        let aos = normalize(sums.far);
        out.activate(PrimitiveType::Aos.version(side), to_side(aos));
    }
    if !sums.near_any {
        return;
    }
    let ao = normalize(sums.near);
    out.activate(PrimitiveType::Ao.version(side), to_side(ao));
    let rot = normalize(sums.tangent);
    out.activate(PrimitiveType::Rot.version(side), to_side(rot));
    // Each beam's RONT vector is its u turned by −90° (forward in left-form), so their sum
    // is AO's sum turned, and turning commutes with normalising bit for bit.
    out.activate(PrimitiveType::Ront.version(side), to_side([ao[1], -ao[0]]));
    let ron = normalize(sums.normal);
    out.activate(PrimitiveType::Ron.version(side), to_side(ron));
    out.activate(
        PrimitiveType::Aon.version(side),
        to_side([-ron[0], -ron[1]]),
    );
}

/// ROF: −u over the near beams of both sectors, the shared 0° beams counted once.
///
/// The 0° beams have u = (1, 0) exactly and sit in both sectors' sums; those near in both
/// (the smaller count: the sectors' thresholds differ only under hysteresis) are taken out
/// once, so ROF's near set is the union of the sectors' near sets.
fn write_rof(out: &mut Outputs, left: &SectorSums, right: &SectorSums) {
    if !left.has_beams && !right.has_beams {
        out.unavailable.insert(Primitive::Rof);
        return;
    }
    let twice = left.near_center.min(right.near_center) as f64;
    let (l, r) = (left.near, right.near);
    // The right sector is in left-form: its y counts negatively in the robot frame.
    let sum = [-((l[0] + r[0]) - twice), -(l[1] - r[1])];
    if left.near_any || right.near_any {
        out.activate(Primitive::Rof, normalize(sum));
    }
}

/// The front readings split into sectors, cached by the readings' angles. The sectors check
/// the angles of their beams while they read the ranges; the layout checks the rest.
#[derive(Debug, Clone, Default)]
struct FrontLayout {
    /// How many readings it was laid out for.
    len: usize,
    /// The readings in neither sector: (index, bits of the angle).
    outside: Vec<(u32, u64)>,
    sectors: [Sector; 2],
}

impl FrontLayout {
    /// Both sectors' sums, laying them out again first if the angles changed.
    fn sums(&mut self, readings: &[Reading], thresholds: [Thresholds; 2]) -> [SectorSums; 2] {
        if let Some(sums) = self.sums_as_laid_out(readings, thresholds) {
            return sums;
        }
        self.rebuild(readings);
        self.sums_as_laid_out(readings, thresholds)
            .expect("a layout matches the readings it was made for")
    }

    /// Both sectors' sums, or `None` when some angle is not as laid out.
    #[inline(always)]
    fn sums_as_laid_out(
        &mut self,
        readings: &[Reading],
        thresholds: [Thresholds; 2],
    ) -> Option<[SectorSums; 2]> {
        if readings.len() != self.len {
            return None;
        }
        let outside_diff = self.outside.iter().fold(0, |diff, &(index, bits)| {
            diff | (bits ^ readings[index as usize].angle.to_bits())
        });
        if outside_diff != 0 {
            return None;
        }
        let [left, right] = &mut self.sectors;
        Some([
            left.sums(readings, thresholds[0])?,
            right.sums(readings, thresholds[1])?,
        ])
    }

    fn rebuild(&mut self, readings: &[Reading]) {
        self.len = readings.len();
        self.outside.clear();
        // (|θ| snapped, reading index) per sector, sorted: angle order from 0° outward.
        let mut members: [Vec<(f64, u32)>; 2] = Default::default();
        for (index, reading) in readings.iter().enumerate() {
            let angle = robot::wrap_angle(reading.angle);
            let mut magnitude = angle.abs();
            if magnitude <= ANGLE_SNAP {
                magnitude = 0.0;
            } else if (magnitude - FRAC_PI_2).abs() <= ANGLE_SNAP {
                magnitude = FRAC_PI_2;
            }
            let index = index as u32;
            // Behind the front half-plane, or NaN.
            if magnitude > FRAC_PI_2 || magnitude.is_nan() {
                self.outside.push((index, reading.angle.to_bits()));
                continue;
            }
            if magnitude == 0.0 || angle > 0.0 {
                members[0].push((magnitude, index));
            }
            if magnitude == 0.0 || angle < 0.0 {
                members[1].push((magnitude, index));
            }
        }
        for (sector, mut beams) in self.sectors.iter_mut().zip(members) {
            beams.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            sector.rebuild(readings, &beams);
        }
    }
}

fn same_angles(cached: &[u64], readings: &[Reading]) -> bool {
    // A fold rather than an early exit: it compiles to a tight branch-free loop.
    cached.len() == readings.len()
        && cached
            .iter()
            .zip(readings)
            .fold(0, |diff, (bits, r)| diff | (bits ^ r.angle.to_bits()))
            == 0
}

/// The rear readings' unit vectors, cached by their angles.
#[derive(Debug, Clone, Default)]
struct RearLayout {
    angle_bits: Vec<u64>,
    cos: Vec<f64>,
    sin: Vec<f64>,
}

impl RearLayout {
    fn update(&mut self, readings: &[Reading]) {
        if same_angles(&self.angle_bits, readings) {
            return;
        }
        self.angle_bits = readings.iter().map(|r| r.angle.to_bits()).collect();
        // From |θ| with the sign applied after, so a mirrored ring gives mirrored vectors.
        (self.cos, self.sin) = readings
            .iter()
            .map(|r| {
                let (s, c) = r.angle.abs().sin_cos();
                (c, if r.angle < 0.0 { -s } else { s })
            })
            .unzip();
    }

    /// ROR's vector, or `None` when no rear reading is near.
    fn push(&self, readings: &[Reading], near_below: f64) -> Option<[f64; 2]> {
        let mut push = [0.0, 0.0];
        let mut near_any = false;
        for (k, reading) in readings.iter().enumerate() {
            if reading.range >= 0.0 && reading.range < near_below {
                push = [push[0] - self.cos[k], push[1] - self.sin[k]];
                near_any = true;
            }
        }
        near_any.then(|| normalize(push))
    }
}
