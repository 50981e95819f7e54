//! What the robot is told: the controller's wish within speed and acceleration limits, and
//! zero when the scans stop or the e-stop is on. Time is passed in.

use robot::{Command, DriveLimits};
use std::time::{Duration, Instant};

/// Speed and acceleration limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Top speeds.
    pub speed: DriveLimits,
    /// m/s².
    pub accel: f64,
    /// rad/s².
    pub turn_accel: f64,
}

/// A limit that is not a positive number.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("every limit must be positive and finite, got {0}")]
pub struct BadLimit(pub f64);

impl std::fmt::Display for Limits {
    /// `0.5 m/s, 60°/s, 0.5 m/s², 90°/s²`
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} m/s, {:.0}°/s, {} m/s², {:.0}°/s²",
            self.speed.v_max,
            self.speed.omega_max.to_degrees(),
            self.accel,
            self.turn_accel.to_degrees()
        )
    }
}

impl Limits {
    /// Top speed `v` m/s and turn rate `turn_deg` °/s, acceleration `accel` m/s² and
    /// turn acceleration `turn_accel_deg` °/s²; each must be positive.
    pub fn new(v: f64, turn_deg: f64, accel: f64, turn_accel_deg: f64) -> Result<Limits, BadLimit> {
        if let Some(bad) = [v, turn_deg, accel, turn_accel_deg]
            .into_iter()
            .find(|x| !(x.is_finite() && *x > 0.0))
        {
            return Err(BadLimit(bad));
        }
        Ok(Limits {
            speed: DriveLimits {
                v_max: v,
                omega_max: turn_deg.to_radians(),
            },
            accel,
            turn_accel: turn_accel_deg.to_radians(),
        })
    }
}

/// What the robot is told: the controller's wish within the limits, zero when the scans stop
/// coming or the e-stop is on. Time is passed in, so the rules are tested without waiting.
#[derive(Debug)]
pub struct Governor {
    limits: Limits,
    watchdog: Duration,
    /// When driving began: the watchdog counts from here until the first scan.
    since: Instant,
    last_scan: Option<Instant>,
    last_stamp: Option<f64>,
    commanded: Command,
    estop: bool,
}

/// Why the governor commands zero.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Halt {
    /// No scan for the watchdog period.
    Stale,
    /// The e-stop is on.
    EStop,
}

impl Governor {
    /// Commands within `limits`, zero after `watchdog` without a scan; driving begins at
    /// `now`.
    pub fn new(limits: Limits, watchdog: Duration, now: Instant) -> Governor {
        Governor {
            limits,
            watchdog,
            since: now,
            last_scan: None,
            last_stamp: None,
            commanded: Command::default(),
            estop: false,
        }
    }

    /// A scan stamped `stamp` (seconds) arrived at `now` and the controller wants `wanted`:
    /// the command to send. Acceleration is limited over the time between the scans' stamps
    /// (the robot's clock, which a simulator may run faster than the wall's).
    pub fn on_scan(&mut self, now: Instant, stamp: f64, wanted: Command) -> Command {
        let since_last = self.last_stamp.map(|t| stamp - t);
        let wall = self.last_scan.map(|t| now.duration_since(t).as_secs_f64());
        self.last_scan = Some(now);
        self.last_stamp = Some(stamp);
        // A stamp that does not advance (a driver that leaves it 0) falls back on the wall.
        let dt = match (since_last, wall) {
            (Some(dt), _) if dt > 0.0 => dt,
            (_, Some(dt)) => dt,
            _ => 0.0,
        }
        .min(self.watchdog.as_secs_f64());
        if self.estop {
            self.commanded = Command::default();
            return self.commanded;
        }
        let wanted = self.limits.speed.clamp(wanted);
        let step = |from: f64, to: f64, rate: f64| from + (to - from).clamp(-rate * dt, rate * dt);
        self.commanded = Command {
            v: step(self.commanded.v, wanted.v, self.limits.accel),
            omega: step(self.commanded.omega, wanted.omega, self.limits.turn_accel),
        };
        self.commanded
    }

    /// The e-stop switched; `Some(zero)` to send at once when it went on.
    pub fn on_estop(&mut self, on: bool) -> Option<Command> {
        self.estop = on;
        on.then(|| self.halt())
    }

    /// At `now` with no scan: `Some(why)` when the robot must be held at zero.
    pub fn check(&mut self, now: Instant) -> Option<Halt> {
        let last = self.last_scan.unwrap_or(self.since);
        let stale = now.duration_since(last) >= self.watchdog;
        if self.estop {
            Some(Halt::EStop)
        } else if stale {
            self.halt();
            Some(Halt::Stale)
        } else {
            None
        }
    }

    /// How long until the watchdog fires, if it has not.
    pub fn until_stale(&self, now: Instant) -> Option<Duration> {
        // None once past the deadline: the loop then wakes every tick.
        let deadline = self.last_scan.unwrap_or(self.since) + self.watchdog;
        deadline.checked_duration_since(now)
    }

    /// The command sent last.
    pub fn commanded(&self) -> Command {
        self.commanded
    }

    /// Whether the e-stop is on.
    pub fn estopped(&self) -> bool {
        self.estop
    }

    /// Whether a scan has come.
    pub fn has_scanned(&self) -> bool {
        self.last_scan.is_some()
    }

    /// Forgets the speed: after a halt the robot ramps up from zero again.
    pub fn halt(&mut self) -> Command {
        self.commanded = Command::default();
        self.commanded
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn governor_from(t0: Instant) -> Governor {
        Governor::new(
            Limits::new(0.5, 90.0, 0.3, 100.0).unwrap(),
            Duration::from_millis(500),
            t0,
        )
    }

    fn governor() -> Governor {
        governor_from(Instant::now())
    }

    #[test]
    fn no_scan_for_the_watchdog_period_means_zero() {
        let t0 = Instant::now();
        let mut g = governor_from(t0);
        assert_eq!(
            g.check(t0 + Duration::from_millis(100)),
            None,
            "counts from the start"
        );
        assert_eq!(
            g.check(t0 + Duration::from_millis(500)),
            Some(Halt::Stale),
            "no scan"
        );
        g.on_scan(t0, 0.0, Command { v: 0.4, omega: 0.0 });
        assert_eq!(g.check(t0 + Duration::from_millis(499)), None);
        assert_eq!(g.check(t0 + Duration::from_millis(500)), Some(Halt::Stale));
        // After a halt the robot ramps up from zero, not from the old speed.
        let c = g.on_scan(
            t0 + Duration::from_millis(600),
            0.6,
            Command { v: 0.4, omega: 0.0 },
        );
        assert!(c.v <= 0.3 * 0.5 + 1e-12, "{c:?}");
    }

    #[test]
    fn the_estop_holds_zero_until_released() {
        let mut g = governor();
        let t0 = Instant::now();
        for i in 0..20 {
            g.on_scan(t0, f64::from(i) * 0.1, Command { v: 0.5, omega: 0.0 });
        }
        assert!(g.commanded.v > 0.4);
        assert_eq!(g.on_estop(true), Some(Command::default()));
        let c = g.on_scan(t0, 2.1, Command { v: 0.5, omega: 0.0 });
        assert_eq!(c, Command::default());
        assert_eq!(g.check(t0), Some(Halt::EStop));
        assert_eq!(g.on_estop(false), None);
        assert!(g.on_scan(t0, 2.2, Command { v: 0.5, omega: 0.0 }).v > 0.0);
    }

    #[test]
    fn bad_limits_are_refused() {
        assert_eq!(Limits::new(0.5, 90.0, 0.0, 100.0), Err(BadLimit(0.0)));
        assert!(Limits::new(0.5, f64::NAN, 0.3, 100.0).is_err());
        assert!(Limits::new(-0.5, 90.0, 0.3, 100.0).is_err());
    }

    proptest! {
        /// Whatever the controller asks and however scans are spaced, the command stays
        /// within the speed limits and changes by at most acceleration × time.
        #[test]
        fn commands_respect_speed_and_acceleration(
            wishes in proptest::collection::vec((-2.0f64..2.0, -4.0f64..4.0, 0.001f64..0.3), 1..60)
        ) {
            let mut g = governor();
            let t0 = Instant::now();
            let (mut stamp, mut last) = (0.0, Command::default());
            for (i, (v, omega, dt)) in wishes.into_iter().enumerate() {
                stamp += dt;
                let c = g.on_scan(t0 + Duration::from_millis(i as u64), stamp, Command { v, omega });
                prop_assert!(c.v.abs() <= 0.5 + 1e-12 && c.omega.abs() <= 90f64.to_radians() + 1e-12);
                let dt = if i == 0 { 0.0 } else { dt.min(0.5) };
                prop_assert!((c.v - last.v).abs() <= 0.3 * dt + 1e-9, "{c:?} after {last:?} in {dt}");
                prop_assert!((c.omega - last.omega).abs() <= 100f64.to_radians() * dt + 1e-9);
                last = c;
            }
        }
    }
}
