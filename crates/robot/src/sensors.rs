//! Sensor layouts of the Pioneer 3DX (SPEC §2).
//!
//! Laser (Stage `sick.inc`, SICK LMS-200): 181 beams 1° apart over ±90°, range 0–8 m, at
//! the rotation centre facing forward. Sonar: 16 transducers at the Pioneer's poses, range
//! 0–5 m, 15° cone sampled by one ray on its axis as Stage's `pioneer.inc` does (`fov 15`,
//! `samples 1`); `cone_rays` > 1 spreads rays over the cone and keeps the nearest. The last 8
//! transducers form the rear ring.

use serde::{Deserialize, Serialize};

/// A planar scanning laser.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LaserConfig {
    /// Number of beams, evenly spread over the field of view, first and last at its edges.
    pub beams: usize,
    /// Field of view, radians, centred on the mounting yaw.
    pub fov: f64,
    /// Maximum range, metres.
    pub max_range: f64,
    /// Mounting position in the robot frame, metres.
    pub offset: [f64; 2],
    /// Mounting yaw in the robot frame, radians.
    pub yaw: f64,
}

impl Default for LaserConfig {
    fn default() -> Self {
        LaserConfig {
            beams: 181,
            fov: std::f64::consts::PI,
            max_range: 8.0,
            offset: [0.0; 2],
            yaw: 0.0,
        }
    }
}

impl LaserConfig {
    /// Beam angles in the robot frame, radians, from right to left.
    pub fn angles(&self) -> Vec<f64> {
        let n = self.beams.max(1);
        if n == 1 {
            return vec![self.yaw];
        }
        let step = self.fov / (n - 1) as f64;
        (0..n)
            .map(|i| self.yaw - 0.5 * self.fov + step * i as f64)
            .collect()
    }
}

/// One sonar transducer: where it sits and where it looks.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Transducer {
    /// Position in the robot frame, metres.
    pub offset: [f64; 2],
    /// Looking direction in the robot frame, radians.
    pub yaw: f64,
}

/// A ring of sonar transducers.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SonarConfig {
    /// The transducers; those listed in `rear` form the rear ring.
    pub transducers: Vec<Transducer>,
    /// Indices of the rear-ring transducers.
    pub rear: Vec<usize>,
    /// Maximum range, metres.
    pub max_range: f64,
    /// Cone width, radians.
    pub cone: f64,
    /// Rays cast per cone (the reading is the nearest); 1 casts the axis only (Stage's
    /// default).
    pub cone_rays: usize,
}

impl Default for SonarConfig {
    fn default() -> Self {
        // Pioneer 3DX sonar poses (Stage `pioneer.inc`): x, y in metres, yaw in degrees.
        const POSES: [(f64, f64, f64); 16] = [
            (0.069, 0.136, 90.0),
            (0.114, 0.119, 50.0),
            (0.148, 0.078, 30.0),
            (0.166, 0.027, 10.0),
            (0.166, -0.027, -10.0),
            (0.148, -0.078, -30.0),
            (0.114, -0.119, -50.0),
            (0.069, -0.136, -90.0),
            (-0.157, -0.136, -90.0),
            (-0.203, -0.119, -130.0),
            (-0.237, -0.078, -150.0),
            (-0.255, -0.027, -170.0),
            (-0.255, 0.027, 170.0),
            (-0.237, 0.078, 150.0),
            (-0.203, 0.119, 130.0),
            (-0.157, 0.136, 90.0),
        ];
        SonarConfig {
            transducers: POSES
                .iter()
                .map(|&(x, y, deg)| Transducer {
                    offset: [x, y],
                    yaw: deg.to_radians(),
                })
                .collect(),
            rear: (8..16).collect(),
            max_range: 5.0,
            cone: 15f64.to_radians(),
            cone_rays: 1,
        }
    }
}
