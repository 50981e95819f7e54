//! Body, drive limits and unicycle kinematics.
//!
//! Defaults (Stage `pioneer3dx`): body 0.511 m × 0.40 m centred on the rotation centre,
//! |v| ≤ 0.5 m/s, |ω| ≤ 90°/s. [`Pose::advance`] integrates a constant command exactly
//! along its arc for one step of `dt` seconds.

use serde::{Deserialize, Serialize};

/// A planar pose: position in metres, heading in radians (counter-clockwise from +x).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Pose {
    /// x, metres.
    pub x: f64,
    /// y, metres.
    pub y: f64,
    /// Heading, radians in (−π, π].
    pub theta: f64,
}

/// A velocity command: forward speed (m/s) and turn rate (rad/s, counter-clockwise).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Command {
    /// Forward speed, m/s.
    pub v: f64,
    /// Turn rate, rad/s.
    pub omega: f64,
}

/// Velocity bounds of the drive.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DriveLimits {
    /// Largest |v|, m/s.
    pub v_max: f64,
    /// Largest |ω|, rad/s.
    pub omega_max: f64,
}

impl Default for DriveLimits {
    fn default() -> Self {
        DriveLimits {
            v_max: 0.5,
            omega_max: 90f64.to_radians(),
        }
    }
}

impl DriveLimits {
    /// The command with each component clamped to the bounds; NaN becomes 0.
    pub fn clamp(&self, cmd: Command) -> Command {
        let finite = |x: f64| if x.is_finite() { x } else { 0.0 };
        Command {
            v: finite(cmd.v).clamp(-self.v_max, self.v_max),
            omega: finite(cmd.omega).clamp(-self.omega_max, self.omega_max),
        }
    }
}

/// The robot's rectangular footprint, centred on the rotation centre.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Body {
    /// Extent along the robot's x axis, metres.
    pub length: f64,
    /// Extent along the robot's y axis, metres.
    pub width: f64,
}

impl Default for Body {
    fn default() -> Self {
        Body {
            length: 0.511,
            width: 0.40,
        }
    }
}

impl Pose {
    /// A pose from a position and a heading in radians.
    pub fn new(x: f64, y: f64, theta: f64) -> Self {
        Pose {
            x,
            y,
            theta: crate::wrap_angle(theta),
        }
    }

    /// The pose after driving `cmd` for `dt` seconds (exact arc integration).
    pub fn advance(&self, cmd: Command, dt: f64) -> Pose {
        let dtheta = cmd.omega * dt;
        let (dx, dy) = if dtheta.abs() < 1e-9 {
            let mid = self.theta + 0.5 * dtheta;
            (cmd.v * dt * mid.cos(), cmd.v * dt * mid.sin())
        } else {
            let r = cmd.v / cmd.omega;
            let t1 = self.theta + dtheta;
            (
                r * (t1.sin() - self.theta.sin()),
                -r * (t1.cos() - self.theta.cos()),
            )
        };
        Pose::new(self.x + dx, self.y + dy, self.theta + dtheta)
    }

    /// A point given in this pose's frame, expressed in the world frame.
    pub fn transform(&self, p: [f64; 2]) -> [f64; 2] {
        let (s, c) = self.theta.sin_cos();
        [self.x + c * p[0] - s * p[1], self.y + s * p[0] + c * p[1]]
    }

    /// The world point `p` in this pose's frame: the inverse of [`Pose::transform`].
    pub fn local(&self, p: [f64; 2]) -> [f64; 2] {
        let (s, c) = self.theta.sin_cos();
        let (dx, dy) = (p[0] - self.x, p[1] - self.y);
        [c * dx + s * dy, -s * dx + c * dy]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn straight_and_turning_moves() {
        let p = Pose::new(0.0, 0.0, 0.0).advance(Command { v: 0.5, omega: 0.0 }, 0.1);
        assert!((p.x - 0.05).abs() < 1e-12 && p.y.abs() < 1e-12);
        // A quarter circle of radius 1 m in π/2 / 0.5 seconds, stepped finely.
        let mut q = Pose::default();
        let steps = 1000;
        let dt = std::f64::consts::FRAC_PI_2 / 0.5 / steps as f64;
        for _ in 0..steps {
            q = q.advance(Command { v: 0.5, omega: 0.5 }, dt);
        }
        assert!(
            (q.x - 1.0).abs() < 1e-9 && (q.y - 1.0).abs() < 1e-9,
            "{q:?}"
        );
    }

    proptest! {
        #[test]
        fn one_arc_step_equals_many_small_ones(v in -0.5..0.5f64, w in -1.5..1.5f64, th in -3.0..3.0f64) {
            let start = Pose::new(1.0, 2.0, th);
            let one = start.advance(Command { v, omega: w }, 0.1);
            let mut many = start;
            for _ in 0..10 { many = many.advance(Command { v, omega: w }, 0.01); }
            prop_assert!((one.x - many.x).abs() < 1e-9 && (one.y - many.y).abs() < 1e-9);
        }

        #[test]
        fn local_undoes_transform(x in -50.0..50.0f64, y in -50.0..50.0f64, th in -7.0..7.0f64, px in -9.0..9.0f64, py in -9.0..9.0f64) {
            let pose = Pose::new(x, y, th);
            let back = pose.local(pose.transform([px, py]));
            prop_assert!((back[0] - px).abs() < 1e-9 && (back[1] - py).abs() < 1e-9);
        }

        #[test]
        fn clamp_respects_bounds(v in proptest::num::f64::ANY, w in proptest::num::f64::ANY) {
            let l = DriveLimits::default();
            let c = l.clamp(Command { v, omega: w });
            prop_assert!(c.v.abs() <= l.v_max && c.omega.abs() <= l.omega_max);
        }
    }
}
