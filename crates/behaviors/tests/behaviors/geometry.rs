//! The primitives' geometry on scenes whose answer is known (SPEC §3).

use crate::support::*;
use behaviors::{Evaluator, Primitive, PrimitiveConfig, PrimitiveSet, PrimitiveType};
use robot::{Percept, Reading, Scan};

fn evaluate(percept: &Percept) -> behaviors::Outputs {
    *Evaluator::new(PrimitiveConfig::default()).evaluate(percept)
}

fn assert_direction(outputs: &behaviors::Outputs, p: Primitive, expected_deg: f64) {
    assert!(outputs.is_active(p), "{p} inactive");
    let got = degrees(outputs.vector(p));
    let off = robot::wrap_angle((got - expected_deg).to_radians()).to_degrees();
    assert!(off.abs() < 3.0, "{p}: {got:.2}° instead of {expected_deg}°");
}

#[test]
fn worked_example_wall_one_metre_to_the_left() {
    let out = evaluate(&laser_percept(&[side_wall(1.0)]));
    assert_direction(&out, Primitive::AoL, 60.0);
    assert_direction(&out, Primitive::RontL, -30.0);
    assert_direction(&out, Primitive::RotL, 0.0);
    assert_direction(&out, Primitive::RonL, -90.0);
    assert_direction(&out, Primitive::AonL, 90.0);
    // ROF ≡ −AO_L when only the left has near beams.
    assert_direction(&out, Primitive::Rof, -120.0);
    assert_eq!(
        out.vector(Primitive::Rof),
        out.vector(Primitive::AoL).map(|c| -c)
    );
    // Open space ahead-left (beams 0°…30° read beyond dmax) and everywhere on the right.
    assert!(out.is_active(Primitive::AosL));
    let aos_l = degrees(out.vector(Primitive::AosL));
    assert!(aos_l > 5.0 && aos_l < 25.0, "AOS_L at {aos_l}°");
    assert_direction(&out, Primitive::AosR, -45.0);
    for p in [
        Primitive::AoR,
        Primitive::RotR,
        Primitive::RontR,
        Primitive::RonR,
        Primitive::AonR,
    ] {
        assert!(
            !out.is_active(p),
            "{p} active without obstacles on the right"
        );
        assert_eq!(out.vector(p), [0.0, 0.0]);
    }
}

#[test]
fn nothing_within_dmax_leaves_only_open_space_active() {
    let out = evaluate(&laser_percept(&[]));
    let open = PrimitiveSet::from_types([PrimitiveType::Aos]);
    assert_eq!(out.active(), open);
    assert_direction(&out, Primitive::AosL, 45.0);
    assert_direction(&out, Primitive::AosR, -45.0);
    // Walls 2.5 m away on both sides are beyond dmax, too.
    let out = evaluate(&laser_percept(&[side_wall(2.5), side_wall(-2.5)]));
    assert_eq!(out.active(), open);
}

#[test]
fn without_rear_readings_ror_is_unavailable_not_silently_zero() {
    let out = evaluate(&laser_percept(&[side_wall(0.5)]));
    assert!(!out.is_available(Primitive::Ror));
    assert!(!out.is_active(Primitive::Ror));
    assert_eq!(out.unavailable(), PrimitiveSet::EMPTY.with(Primitive::Ror));
    let empty_rear = Percept {
        rear: Some(Scan::default()),
        ..laser_percept(&[])
    };
    assert!(!evaluate(&empty_rear).is_available(Primitive::Ror));
}

#[test]
fn ror_repulses_from_near_rear_readings() {
    let rear_ring = [-130.0f64, -150.0, -170.0, 170.0, 150.0, 130.0];
    let rear = |range_at: &dyn Fn(f64) -> f64| Scan {
        readings: rear_ring
            .iter()
            .map(|&d| Reading {
                angle: d.to_radians(),
                range: range_at(d),
            })
            .collect(),
        max_range: 5.0,
    };
    // Something close behind-left: pushed ahead-right.
    let percept = Percept {
        rear: Some(rear(&|d| if d > 0.0 && d < 160.0 { 0.6 } else { 5.0 })),
        ..laser_percept(&[])
    };
    let out = evaluate(&percept);
    assert!(out.is_available(Primitive::Ror));
    assert_direction(&out, Primitive::Ror, -40.0);
    let far = Percept {
        rear: Some(rear(&|_| 5.0)),
        ..laser_percept(&[])
    };
    let out = evaluate(&far);
    assert!(out.is_available(Primitive::Ror) && !out.is_active(Primitive::Ror));
}

#[test]
fn wall_ahead_in_a_corridor_end() {
    // Facing a wall 1.5 m ahead: tangents run across the path, normals point back.
    let out = evaluate(&laser_percept(&[front_wall(1.5)]));
    assert_direction(&out, Primitive::RonL, 180.0);
    assert_direction(&out, Primitive::RonR, 180.0);
    assert_direction(&out, Primitive::AonL, 0.0);
    assert_direction(&out, Primitive::AonR, 0.0);
    assert_direction(&out, Primitive::Rof, 180.0);
    // The tangent across the path has x = 0: it points away from the sector's side.
    assert_direction(&out, Primitive::RotL, -90.0);
    assert_direction(&out, Primitive::RotR, 90.0);
}

#[test]
fn readings_beyond_the_front_half_plane_are_ignored() {
    // A 270° scanner sees a wall behind the robot; the front primitives must not.
    let walls = [side_wall(1.0), front_wall(-0.5)];
    let wide = Percept {
        front: scan_of(&walls, &angles(270.0, 541)),
        rear: None,
    };
    let out = evaluate(&wide);
    assert_direction(&out, Primitive::AoL, 60.0);
    assert_direction(&out, Primitive::RotL, 0.0);
    assert!(
        !out.is_active(Primitive::AoR),
        "the rear wall leaked into AO_R"
    );
    // The same scene through a 180° laser agrees to rounding.
    let narrow = evaluate(&laser_percept(&walls));
    for p in Primitive::ALL {
        let (a, b) = (out.vector(p), narrow.vector(p));
        assert!(
            (a[0] - b[0]).abs() < 0.02 && (a[1] - b[1]).abs() < 0.02,
            "{p}: {a:?} vs {b:?}"
        );
    }
}

#[test]
fn reading_order_does_not_matter() {
    let percept = laser_percept(&[side_wall(1.2), front_wall(1.8)]);
    let mut shuffled = percept.clone();
    shuffled.front.readings.reverse();
    shuffled.front.readings.rotate_left(37);
    let (a, b) = (evaluate(&percept), evaluate(&shuffled));
    assert_eq!(a.active(), b.active());
    for p in Primitive::ALL {
        let (x, y) = (a.vector(p), b.vector(p));
        assert!((x[0] - y[0]).abs() < 1e-12 && (x[1] - y[1]).abs() < 1e-12);
    }
}

#[test]
fn invalid_ranges_are_ignored_and_an_empty_scan_is_unavailable() {
    let mut percept = laser_percept(&[]);
    for r in percept.front.readings.iter_mut().step_by(2) {
        r.range = f64::NAN;
    }
    percept.front.readings[5].range = -1.0;
    let out = evaluate(&percept);
    assert_eq!(out.active(), PrimitiveSet::from_types([PrimitiveType::Aos]));
    let out = evaluate(&Percept::default());
    assert_eq!(out.active(), PrimitiveSet::EMPTY);
    assert_eq!(out.unavailable(), PrimitiveSet::ALL);
}

#[test]
fn hysteresis_holds_a_precondition_inside_its_band() {
    let config = PrimitiveConfig {
        hysteresis: 0.2,
        ..PrimitiveConfig::default()
    };
    let mut with_band = Evaluator::new(config);
    let mut plain = Evaluator::new(PrimitiveConfig::default());
    // The nearest left reading (at 90°) is the wall distance.
    let at = |d: f64| laser_percept(&[side_wall(d)]);
    // 2.1 m: beyond dmax + nothing held yet ⇒ not near.
    assert!(!with_band.evaluate(&at(2.1)).is_active(Primitive::AoL));
    // 1.9 m: inside the band but not held ⇒ still not near; without the band it is.
    assert!(!with_band.evaluate(&at(1.9)).is_active(Primitive::AoL));
    assert!(plain.evaluate(&at(1.9)).is_active(Primitive::AoL));
    // 1.7 m: below dmax − band ⇒ near; then held while below dmax + band.
    assert!(with_band.evaluate(&at(1.7)).is_active(Primitive::AoL));
    let held = *with_band.evaluate(&at(2.1));
    assert!(held.is_active(Primitive::AoL));
    assert!(held.is_active(Primitive::Rof));
    assert!((length(held.vector(Primitive::AoL)) - 1.0).abs() < 1e-12);
    assert!(!with_band.evaluate(&at(2.3)).is_active(Primitive::AoL));
    with_band.reset();
    assert!(!with_band.evaluate(&at(1.9)).is_active(Primitive::AoL));
}
