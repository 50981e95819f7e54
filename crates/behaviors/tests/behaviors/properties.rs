//! Properties over arbitrary scans: unit-or-zero outputs, exact mirroring, fusion of a
//! single primitive.

use crate::support::*;
use behaviors::{
    Bac, Evaluator, FusionPrimitive, Outputs, Primitive, PrimitiveConfig, PrimitiveSet,
};
use proptest::prelude::*;
use robot::{Percept, Reading, Scan};
use std::f64::consts::{FRAC_PI_2, PI};

/// Angles anywhere, with the sector edges (0°, ±90°) and duplicates well represented.
fn any_angle() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => -PI..PI,
        1 => Just(0.0),
        1 => Just(-0.0),
        1 => Just(FRAC_PI_2),
        1 => Just(-FRAC_PI_2),
        1 => (-3i32..=3).prop_map(|d| f64::from(d) * 1e-10),
        1 => -10.0..10.0f64,
    ]
}

/// Ranges near and far, on dmax exactly, and invalid ones.
fn any_range() -> impl Strategy<Value = f64> {
    prop_oneof![
        8 => 0.0..9.0f64,
        1 => Just(2.0),
        1 => Just(0.0),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NAN),
        1 => Just(-1.0),
    ]
}

fn any_scan(max_readings: usize) -> impl Strategy<Value = Scan> {
    prop::collection::vec((any_angle(), any_range()), 0..max_readings).prop_map(|pairs| Scan {
        readings: pairs
            .into_iter()
            .map(|(angle, range)| Reading { angle, range })
            .collect(),
        max_range: 8.0,
    })
}

fn any_percept() -> impl Strategy<Value = Percept> {
    (any_scan(60), prop::option::of(any_scan(10))).prop_map(|(front, rear)| Percept { front, rear })
}

/// A laser scan of one to four random straight walls: realistic runs of near hits.
fn walled_percept() -> impl Strategy<Value = Percept> {
    let wall =
        (-4.0..4.0f64, -4.0..4.0f64, -4.0..4.0f64, -4.0..4.0f64).prop_map(|(ax, ay, bx, by)| {
            Wall {
                a: [ax, ay],
                b: [bx, by],
            }
        });
    prop::collection::vec(wall, 1..5).prop_map(|walls| laser_percept(&walls))
}

fn evaluate(percept: &Percept) -> Outputs {
    *Evaluator::new(PrimitiveConfig::default()).evaluate(percept)
}

fn check_unit_or_zero(out: &Outputs) -> Result<(), TestCaseError> {
    for o in out.iter() {
        let l = length(o.vector);
        prop_assert!(
            l == 0.0 || (l - 1.0).abs() < 1e-12,
            "{}: length {l}",
            o.primitive
        );
        prop_assert!(
            o.active || l == 0.0,
            "{} inactive but non-zero",
            o.primitive
        );
        prop_assert!(
            o.available || !o.active,
            "{} unavailable but active",
            o.primitive
        );
    }
    Ok(())
}

/// Mirroring swaps L and R and mirrors their vectors bit for bit; ROF and ROR mirror onto
/// themselves, and inactive primitives are zero on both sides (compared with `==`: the sign
/// of a zero may differ).
fn check_mirror(percept: &Percept) -> Result<(), TestCaseError> {
    let (out, mirror) = (evaluate(percept), evaluate(&mirrored(percept)));
    for p in Primitive::ALL {
        let (v, m) = (out.vector(p), mirror.vector(p.mirrored()));
        prop_assert_eq!(out.is_active(p), mirror.is_active(p.mirrored()), "{}", p);
        prop_assert_eq!(out.is_available(p), mirror.is_available(p.mirrored()));
        if p.side().is_some() && out.is_active(p) {
            prop_assert_eq!(
                [m[0].to_bits(), m[1].to_bits()],
                [v[0].to_bits(), (-v[1]).to_bits()],
                "{}: {:?} mirrors to {:?}",
                p,
                v,
                m
            );
        } else {
            prop_assert!(m[0] == v[0] && m[1] == -v[1], "{p}: {v:?} mirrors to {m:?}");
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn every_output_is_unit_length_or_zero(percept in any_percept()) {
        check_unit_or_zero(&evaluate(&percept))?;
    }

    #[test]
    fn every_output_of_a_walled_scene_is_unit_length_or_zero(percept in walled_percept()) {
        check_unit_or_zero(&evaluate(&percept))?;
    }

    #[test]
    fn mirroring_any_scan_swaps_sides_exactly(percept in any_percept()) {
        check_mirror(&percept)?;
    }

    #[test]
    fn mirroring_a_walled_scene_swaps_sides_exactly(percept in walled_percept()) {
        check_mirror(&percept)?;
    }

    #[test]
    fn one_active_primitive_fuses_to_its_own_vector(
        percept in walled_percept(),
        weight in prop_oneof![1e-300..1e-290f64, 1e-6..1e6f64, 1e290..1e300f64],
    ) {
        let out = evaluate(&percept);
        for p in out.active().iter() {
            let mut fp = FusionPrimitive::new(PrimitiveSet::EMPTY.with(p), 10);
            fp.insert(Bac::new(PrimitiveSet::EMPTY.with(p)), vec![weight], None).unwrap();
            let fused = fp.fuse(&out);
            let (f, v) = (fused.vector, out.vector(p));
            prop_assert!(
                (f[0] - v[0]).abs() < 1e-12 && (f[1] - v[1]).abs() < 1e-12,
                "{p}: fused {f:?}, primitive {v:?}"
            );
            prop_assert!(!fused.weights_from.is_fallback());
        }
    }

    #[test]
    fn fused_output_is_unit_length_or_zero(
        percept in walled_percept(),
        weights in prop::collection::vec(0.0..10.0f64, Primitive::COUNT),
    ) {
        let out = evaluate(&percept);
        let bac = out.bac(PrimitiveSet::ALL);
        let mut fp = FusionPrimitive::new(PrimitiveSet::ALL, 10);
        let own: Vec<f64> = bac.active().iter().map(|p| weights[p.index()]).collect();
        fp.insert(bac, own, Some(10)).unwrap();
        let l = length(fp.fuse(&out).vector);
        prop_assert!(l == 0.0 || (l - 1.0).abs() < 1e-12, "length {l}");
    }
}

/// A fusion table over `in_use` with BACs of any shape, weights and step counts drawn from
/// few values (so that ties in distance and steps are common), hand-set entries among them.
fn any_table() -> impl Strategy<Value = FusionPrimitive> {
    let entry = (
        0u16..(1 << Primitive::COUNT),
        prop::collection::vec(
            prop_oneof![Just(0.5), Just(1.0), 0.0..2.0f64],
            Primitive::COUNT,
        ),
        prop_oneof![
            Just(None),
            Just(Some(3u64)),
            Just(Some(10)),
            Just(Some(40)),
            (0u64..60).prop_map(Some)
        ],
    );
    (
        1u16..(1 << Primitive::COUNT),
        prop::collection::vec(entry, 0..12),
        prop_oneof![Just(1u64), Just(10)],
    )
        .prop_map(|(in_use, entries, min_steps)| {
            let in_use = set_of_bits(in_use);
            let mut fp = FusionPrimitive::new(in_use, min_steps);
            for (bits, weights, steps) in entries {
                let bac = Bac::new(set_of_bits(bits).intersection(in_use));
                let own = bac.active().iter().map(|p| weights[p.index()]).collect();
                // A BAC drawn twice keeps its first weights.
                let _ = fp.insert(bac, own, steps);
            }
            fp
        })
}

fn set_of_bits(bits: u16) -> PrimitiveSet {
    Primitive::ALL
        .into_iter()
        .filter(|p| bits >> p.index() & 1 == 1)
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2048))]

    /// Issue 15: the Hamming fallback treats a BAC and its mirror image alike — the mirrored
    /// table gives the mirrored BAC the mirrored weights, however the neighbours tie.
    #[test]
    fn the_fallback_is_mirror_symmetric(fp in any_table(), query in 0u16..(1 << Primitive::COUNT)) {
        let bac = Bac::new(set_of_bits(query).intersection(fp.primitives()));
        let mirror = fp.mirrored();
        let (r, m) = (fp.resolve(bac), mirror.resolve(bac.mirrored()));
        prop_assert_eq!(r.from.is_fallback(), m.from.is_fallback());
        for p in Primitive::ALL {
            // Means are summed in table order, which mirroring changes: equal up to rounding.
            let (w, wm) = (r.weights[p.index()], m.weights[p.mirrored().index()]);
            prop_assert!((w - wm).abs() <= 1e-12 * w.abs().max(1.0), "{} of {}: {:?} vs {:?}", p, bac, r, m);
        }
        prop_assert_eq!(mirror.mirrored(), fp);
    }
}
