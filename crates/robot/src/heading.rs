//! The heading map of SPEC §5, in both directions.
//!
//! Execution: heading φ ⇒ ω = clamp(k·φ, ±ω_max), v = v_max·max(0, cos φ).
//! Learning: ω ⇒ φ = ω / k, the exact inverse on |φ| ≤ ω_max / k.
//! Defaults: v_max = 0.5 m/s, ω_max = 90°/s, k = ω_max / (π/2) = 1 s⁻¹.

use crate::{Command, DriveLimits};
use serde::{Deserialize, Serialize};
use std::f64::consts::FRAC_PI_2;

/// Maps a desired heading (robot frame, radians) to a velocity command and back.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct HeadingMap {
    /// Forward speed at heading 0, m/s.
    pub v_max: f64,
    /// Largest turn rate, rad/s.
    pub omega_max: f64,
    /// Turn-rate gain k, 1/s: ω = k·φ before clamping.
    pub gain: f64,
}

impl Default for HeadingMap {
    fn default() -> Self {
        HeadingMap::for_limits(&DriveLimits::default())
    }
}

impl HeadingMap {
    /// The default map for the given limits: full turn rate at a heading 90° off.
    pub fn for_limits(limits: &DriveLimits) -> Self {
        HeadingMap {
            v_max: limits.v_max,
            omega_max: limits.omega_max,
            gain: limits.omega_max / FRAC_PI_2,
        }
    }

    /// The command that steers toward `heading` (radians, robot frame).
    pub fn command(&self, heading: f64) -> Command {
        let heading = crate::wrap_angle(heading);
        Command {
            v: self.v_max * heading.cos().max(0.0),
            omega: (self.gain * heading).clamp(-self.omega_max, self.omega_max),
        }
    }

    /// The command for a fused heading vector; a zero vector means "go straight on".
    pub fn command_for_vector(&self, vector: [f64; 2]) -> Command {
        if vector[0] == 0.0 && vector[1] == 0.0 {
            return self.command(0.0);
        }
        self.command(vector[1].atan2(vector[0]))
    }

    /// The heading a demonstrator meant when it commanded turn rate `omega` (the inverse map).
    pub fn heading_from_omega(&self, omega: f64) -> f64 {
        omega.clamp(-self.omega_max, self.omega_max) / self.gain
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn defaults_match_spec() {
        let m = HeadingMap::default();
        assert!((m.gain - 1.0).abs() < 1e-12);
        let c = m.command(FRAC_PI_2);
        assert!((c.omega - m.omega_max).abs() < 1e-12);
        assert!(c.v.abs() < 1e-12);
        assert_eq!(
            m.command_for_vector([0.0, 0.0]),
            Command { v: 0.5, omega: 0.0 }
        );
    }

    proptest! {
        #[test]
        fn inverse_recovers_heading_within_turn_range(phi in -FRAC_PI_2..FRAC_PI_2) {
            let m = HeadingMap::default();
            let back = m.heading_from_omega(m.command(phi).omega);
            prop_assert!((back - phi).abs() < 1e-12);
        }

        #[test]
        fn speed_falls_as_turn_grows(a in 0.0..FRAC_PI_2, b in 0.0..FRAC_PI_2) {
            let m = HeadingMap::default();
            let (lo, hi) = if a < b { (a, b) } else { (b, a) };
            prop_assert!(m.command(hi).v <= m.command(lo).v + 1e-12);
        }
    }
}
