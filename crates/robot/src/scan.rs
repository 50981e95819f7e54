//! What a robot perceives in one step: range readings by angle.
//!
//! Behaviors read readings by angular sector, never by index, so a scanner of any field
//! of view (180°, 270°, 360°) or a sonar ring fits the same type.

use serde::{Deserialize, Serialize};

/// One range reading: the direction of the beam in the robot frame and the range along it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Reading {
    /// Beam direction, radians, robot frame (0 = ahead, positive = left).
    pub angle: f64,
    /// Measured range, metres; `max_range` of the scan when nothing was hit.
    pub range: f64,
}

/// The readings of one sensor (or one ring of transducers) at one instant.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Scan {
    /// Readings, in any order.
    pub readings: Vec<Reading>,
    /// The sensor's maximum range, metres.
    pub max_range: f64,
}

/// Everything the behaviors see in one step.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Percept {
    /// The forward-looking range sensor (the laser).
    pub front: Scan,
    /// Readings covering the rear (the Pioneer's rear sonar ring, or a scanner's rear
    /// beams), or `None` when the robot has nothing looking backward.
    pub rear: Option<Scan>,
}

impl Scan {
    /// A scan from parallel slices of angles and ranges.
    pub fn from_parts(angles: &[f64], ranges: &[f64], max_range: f64) -> Self {
        Scan {
            readings: angles
                .iter()
                .zip(ranges)
                .map(|(&angle, &range)| Reading { angle, range })
                .collect(),
            max_range,
        }
    }
}
