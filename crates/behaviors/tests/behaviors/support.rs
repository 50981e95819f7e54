//! Test harness: synthetic scans of straight walls, and small vector helpers.

use robot::{Percept, Reading, Scan};

/// The SICK LMS-200 of SPEC §2: 181 beams, 1° apart, ±90°.
pub const MAX_RANGE: f64 = 8.0;

/// Beam angles, radians, evenly spread over `fov_deg` centred ahead, first and last at its
/// edges (as `robot::LaserConfig::angles`).
pub fn angles(fov_deg: f64, beams: usize) -> Vec<f64> {
    robot::LaserConfig {
        beams,
        fov: fov_deg.to_radians(),
        ..robot::LaserConfig::default()
    }
    .angles()
}

/// A wall segment from `a` to `b`, robot frame, metres.
#[derive(Debug, Clone, Copy)]
pub struct Wall {
    pub a: [f64; 2],
    pub b: [f64; 2],
}

/// An infinite-looking wall parallel to the robot's heading, `distance` to the left
/// (negative: to the right).
pub fn side_wall(distance: f64) -> Wall {
    Wall {
        a: [-100.0, distance],
        b: [100.0, distance],
    }
}

/// A wall across the robot's path, `distance` ahead.
pub fn front_wall(distance: f64) -> Wall {
    Wall {
        a: [distance, -100.0],
        b: [distance, 100.0],
    }
}

/// The range along a ray from the origin at `angle` to the nearest wall, or the maximum.
pub fn cast(walls: &[Wall], angle: f64) -> f64 {
    let (dy, dx) = angle.sin_cos();
    walls
        .iter()
        .filter_map(|w| {
            let (ex, ey) = (w.b[0] - w.a[0], w.b[1] - w.a[1]);
            let denom = dx * ey - dy * ex;
            if denom.abs() < 1e-12 {
                return None;
            }
            // Solve t·d = a + s·e for t (along the ray) and s (along the wall).
            let t = (w.a[0] * ey - w.a[1] * ex) / denom;
            let s = (w.a[0] * dy - w.a[1] * dx) / denom;
            (t > 0.0 && (0.0..=1.0).contains(&s)).then_some(t)
        })
        .fold(MAX_RANGE, f64::min)
}

/// A scan of `walls` at the given beam angles.
pub fn scan_of(walls: &[Wall], angles: &[f64]) -> Scan {
    Scan {
        readings: angles
            .iter()
            .map(|&angle| Reading {
                angle,
                range: cast(walls, angle),
            })
            .collect(),
        max_range: MAX_RANGE,
    }
}

/// What a robot with the standard laser and no rear sensor sees among `walls`.
pub fn laser_percept(walls: &[Wall]) -> Percept {
    Percept {
        front: scan_of(walls, &angles(180.0, 181)),
        rear: None,
    }
}

/// Direction of a vector, degrees.
pub fn degrees(v: [f64; 2]) -> f64 {
    v[1].atan2(v[0]).to_degrees()
}

/// Length of a vector.
pub fn length(v: [f64; 2]) -> f64 {
    v[0].hypot(v[1])
}

/// The scan seen in a mirror: every angle negated.
pub fn mirrored(percept: &Percept) -> Percept {
    let mirror = |scan: &Scan| Scan {
        readings: scan
            .readings
            .iter()
            .map(|r| Reading {
                angle: -r.angle,
                range: r.range,
            })
            .collect(),
        max_range: scan.max_range,
    };
    Percept {
        front: mirror(&percept.front),
        rear: percept.rear.as_ref().map(mirror),
    }
}
