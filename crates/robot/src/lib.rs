//! The robot model shared by the simulator, the behaviors and the teacher.
//!
//! This crate knows nothing of worlds or maps: it describes a differential-drive robot
//! (the Pioneer 3DX of the paper by default), how it moves in one control step, what its
//! sensors look like, and the one map between a desired heading and a velocity command
//! (SPEC §5) that execution and learning both use.
//!
//! Conventions (SPEC §1): SI units, world frame x right / y up with counter-clockwise
//! angles, robot frame x forward / y left, one control step every [`DT`] seconds.

mod heading;
mod kinematics;
mod scan;
mod sensors;

pub use heading::HeadingMap;
pub use kinematics::{Body, Command, DriveLimits, Pose};
pub use scan::{Percept, Reading, Scan};
pub use sensors::{LaserConfig, SonarConfig, Transducer};

/// The control period in seconds (Stage's default interval).
pub const DT: f64 = 0.1;

/// Wraps an angle to (−π, π].
pub fn wrap_angle(a: f64) -> f64 {
    let mut a = a % std::f64::consts::TAU;
    if a <= -std::f64::consts::PI {
        a += std::f64::consts::TAU;
    } else if a > std::f64::consts::PI {
        a -= std::f64::consts::TAU;
    }
    a
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn wrap_angle_lands_in_half_open_interval(a in -100.0f64..100.0) {
            let w = wrap_angle(a);
            prop_assert!(w > -std::f64::consts::PI && w <= std::f64::consts::PI);
            prop_assert!(((a - w) / std::f64::consts::TAU).fract().abs() < 1e-9
                || (1.0 - ((a - w) / std::f64::consts::TAU).fract().abs()) < 1e-9);
        }
    }
}
