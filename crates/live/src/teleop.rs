//! The model of a person at the keyboard (`bfuse teleop`): keys pressed and released become
//! a desired heading φ and a speed factor, both ramped, and the command is the heading map's
//! for φ with v scaled by the speed factor. The terminal that reads the keys and draws the
//! view is the binary's; this is what the keys mean.
//!
//! **Ramping law (SPEC §5).** While a steering key is held, φ moves toward ±90° at 180°/s;
//! once released it decays back to 0 with a time constant of 0.4 s; ↑ / ↓ move the speed
//! factor toward 1 / 0 at 2 per second. Where the terminal reports no key releases, a key
//! counts as held for 0.25 s after its last press or repeat, and after a first press φ keeps
//! its value for up to 0.75 s while the keyboard's repeat delay passes.
//!
//! **Correcting a controller.** [`KeyRamp::steering`] says whether a steering key acted at
//! the last step: what takes over from a learned controller (`trace::takeover::Takeover`),
//! and, gone for a second, hands back.

use robot::{Command, HeadingMap};
use std::f64::consts::{FRAC_PI_2, PI};

/// The farthest a steering key turns the desired heading, radians: 90°, where the heading
/// map turns on the spot at full rate.
pub const TURN_LIMIT: f64 = FRAC_PI_2;
/// How fast a held steering key moves the heading, rad/s (180°/s: 90° in 0.5 s).
const TURN_RATE: f64 = PI;
/// Time constant of the heading's return to straight ahead once released, seconds.
const TURN_DECAY: f64 = 0.4;
/// A decaying heading this small is straight ahead, radians (0.1°), so it ends at exactly 0.
const TURN_SNAP: f64 = 0.1 * PI / 180.0;
/// How fast the speed factor moves toward 1 (go) or 0 (stop), per second.
const SPEED_RATE: f64 = 2.0;
/// Without release events: a steering key counts as held this long after its last press or
/// repeat, seconds. Longer than the gap between auto-repeats (about 30 ms), short enough that
/// letting go shows within three steps.
const HOLD_TIMEOUT: f64 = 0.25;
/// Without release events: how long after a first press the heading waits, keeping its
/// value, for auto-repeat to begin, seconds (repeat delays are typically 0.5 s; X11's
/// default is 0.66 s).
const REPEAT_DELAY: f64 = 0.75;

/// A key that drives the robot.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DriveKey {
    /// Steer left (← or A).
    Left,
    /// Steer right (→ or D).
    Right,
    /// Go: full speed (↑ or W).
    Go,
    /// Stop (↓, S or space).
    Stop,
}

/// What a steering key does to the heading at one step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Steer {
    /// Held: move the heading toward its side's limit.
    Ramp,
    /// Perhaps still held, waiting for auto-repeat: keep the heading.
    Keep,
    /// Not held.
    Off,
}

/// The hold of one steering key, as its press and repeat events tell it.
#[derive(Debug, Clone, Copy)]
struct Hold {
    /// When the hold began, seconds.
    since: f64,
    /// When its last press or repeat came, seconds.
    last: f64,
    /// Whether a second event came (auto-repeat has begun).
    repeated: bool,
}

/// One steering key.
#[derive(Debug, Clone, Copy, Default)]
struct SteerKey {
    hold: Option<Hold>,
    /// Pressed since the last step: a tap shorter than a step still steers for one step.
    tapped: bool,
}

impl SteerKey {
    fn press(&mut self, now: f64) {
        self.tapped = true;
        match &mut self.hold {
            Some(hold) => {
                hold.last = now;
                hold.repeated = true;
            }
            None => {
                self.hold = Some(Hold {
                    since: now,
                    last: now,
                    repeated: false,
                })
            }
        }
    }

    fn release(&mut self) {
        self.hold = None;
    }

    /// What the key does at `now`; forgets a hold whose time is up.
    fn steer(&mut self, now: f64, releases_reported: bool) -> Steer {
        let tapped = std::mem::take(&mut self.tapped);
        let steer = match self.hold {
            None => Steer::Off,
            Some(_) if releases_reported => Steer::Ramp,
            Some(hold) if now - hold.last <= HOLD_TIMEOUT => Steer::Ramp,
            Some(hold) if !hold.repeated && now - hold.since <= REPEAT_DELAY => Steer::Keep,
            Some(_) => {
                self.hold = None;
                Steer::Off
            }
        };
        if tapped { Steer::Ramp } else { steer }
    }
}

/// Turns key events into a desired heading φ and a speed factor, both ramped.
#[derive(Debug, Clone)]
pub struct KeyRamp {
    left: SteerKey,
    right: SteerKey,
    /// Whether the terminal reports key releases (otherwise holds time out).
    releases_reported: bool,
    /// Whether a steering key acted at the last step (held, tapped, or awaiting repeat).
    steered: bool,
    /// The speed factor's target: ↑ sets it, ↓ clears it, and it stays.
    go: bool,
    /// Desired heading, radians, robot frame (+ = left).
    pub heading: f64,
    /// Speed factor, 0 … 1.
    pub speed: f64,
}

impl KeyRamp {
    /// Standing still, heading straight ahead.
    pub fn new(releases_reported: bool) -> KeyRamp {
        KeyRamp {
            left: SteerKey::default(),
            right: SteerKey::default(),
            releases_reported,
            steered: false,
            go: false,
            heading: 0.0,
            speed: 0.0,
        }
    }

    /// A press or auto-repeat of `key` at `now` (seconds).
    pub fn press(&mut self, key: DriveKey, now: f64) {
        match key {
            DriveKey::Left => self.left.press(now),
            DriveKey::Right => self.right.press(now),
            DriveKey::Go => self.go = true,
            DriveKey::Stop => self.go = false,
        }
    }

    /// A release of `key` (speed keys latch, so only steering keys care).
    pub fn release(&mut self, key: DriveKey) {
        match key {
            DriveKey::Left => self.left.release(),
            DriveKey::Right => self.right.release(),
            DriveKey::Go | DriveKey::Stop => {}
        }
    }

    /// Advances the ramps by one step of `dt` seconds ending at `now`; returns the heading
    /// (radians) and the speed factor.
    pub fn step(&mut self, now: f64, dt: f64) -> (f64, f64) {
        let left = self.left.steer(now, self.releases_reported);
        let right = self.right.steer(now, self.releases_reported);
        self.steered = left != Steer::Off || right != Steer::Off;
        self.heading = match (left, right) {
            // Both sides held cancel out.
            (Steer::Ramp, Steer::Ramp) | (Steer::Off, Steer::Off) => decay(self.heading, dt),
            (Steer::Ramp, _) => toward(self.heading, TURN_LIMIT, TURN_RATE * dt),
            (_, Steer::Ramp) => toward(self.heading, -TURN_LIMIT, TURN_RATE * dt),
            _ => self.heading,
        };
        let target = if self.go { 1.0 } else { 0.0 };
        self.speed = toward(self.speed, target, SPEED_RATE * dt);
        (self.heading, self.speed)
    }
}

impl KeyRamp {
    /// Whether a steering key acted at the last step: held, tapped, or (without release
    /// events) perhaps still held, awaiting auto-repeat.
    pub fn steering(&self) -> bool {
        self.steered
    }
}

/// `value` moved toward `target` by at most `max_step`.
fn toward(value: f64, target: f64, max_step: f64) -> f64 {
    value + (target - value).clamp(-max_step, max_step)
}

/// A released heading one step of `dt` later: exponential return to straight ahead.
fn decay(heading: f64, dt: f64) -> f64 {
    let next = heading * (-dt / TURN_DECAY).exp();
    if next.abs() < TURN_SNAP { 0.0 } else { next }
}

/// The command for heading φ at speed factor s: the heading map's (SPEC §5), v scaled by s.
pub fn ramped_command(map: &HeadingMap, heading: f64, speed: f64) -> Command {
    let command = map.command(heading);
    Command {
        v: command.v * speed,
        omega: command.omega,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use sim::RobotParams;
    use trace::takeover::{HAND_BACK_S, Takeover};

    const DT: f64 = 0.1;

    /// Steps the ramp `n` times, starting after `t0`; returns the headings in degrees.
    fn headings(ramp: &mut KeyRamp, t0: f64, n: usize) -> Vec<f64> {
        (1..=n)
            .map(|k| ramp.step(t0 + k as f64 * DT, DT).0.to_degrees())
            .collect()
    }

    fn strictly_increasing(values: &[f64]) -> bool {
        values.windows(2).all(|w| w[1] > w[0])
    }

    #[test]
    fn holding_left_ramps_the_heading_smoothly_up_to_90_degrees() {
        let mut ramp = KeyRamp::new(true);
        ramp.press(DriveKey::Left, 0.0);
        let h = headings(&mut ramp, 0.0, 10);
        // Never bang-bang: one step in, the heading is far from the limit.
        assert!(h[0] > 0.0 && h[0] < 30.0, "{h:?}");
        let below_limit: Vec<f64> = h.iter().copied().take_while(|&d| d < 90.0 - 1e-9).collect();
        assert!(below_limit.len() >= 4, "{h:?}");
        assert!(below_limit.iter().all(|&d| d > 0.0 && d < 90.0), "{h:?}");
        assert!(strictly_increasing(&below_limit), "{h:?}");
        assert!((h[9] - 90.0).abs() < 1e-9, "{h:?}");
    }

    #[test]
    fn releasing_decays_the_heading_back_to_straight_ahead() {
        let mut ramp = KeyRamp::new(true);
        ramp.press(DriveKey::Left, 0.0);
        headings(&mut ramp, 0.0, 10);
        ramp.release(DriveKey::Left);
        let h = headings(&mut ramp, 1.0, 40);
        // Smooth: the first step after release keeps most of the heading.
        assert!(h[0] > 60.0 && h[0] < 90.0, "{h:?}");
        let turning: Vec<f64> = h.iter().copied().take_while(|&d| d > 0.0).collect();
        assert!(turning.windows(2).all(|w| w[1] < w[0]), "{h:?}");
        // After 0.4 s (one time constant) about 37% is left.
        assert!((h[3] / 90.0 - (-1.0f64).exp()).abs() < 0.01, "{h:?}");
        assert_eq!(*h.last().unwrap(), 0.0, "{h:?}");
    }

    #[test]
    fn right_mirrors_left_and_both_cancel() {
        let mut left = KeyRamp::new(true);
        let mut right = KeyRamp::new(true);
        left.press(DriveKey::Left, 0.0);
        right.press(DriveKey::Right, 0.0);
        for k in 1..=6 {
            let t = k as f64 * DT;
            assert_eq!(left.step(t, DT).0, -right.step(t, DT).0);
        }
        right.press(DriveKey::Left, 0.6);
        let before = right.heading;
        let (after, _) = right.step(0.7, DT);
        assert!(after.abs() < before.abs(), "{before} → {after}");
    }

    #[test]
    fn a_tap_shorter_than_a_step_still_steers_a_little() {
        let mut ramp = KeyRamp::new(true);
        ramp.press(DriveKey::Right, 0.02);
        ramp.release(DriveKey::Right);
        let h = headings(&mut ramp, 0.0, 2);
        assert!((h[0] + 18.0).abs() < 1e-9, "{h:?}");
        assert!(h[1] > h[0] && h[1] < 0.0, "{h:?}");
    }

    #[test]
    fn without_release_events_a_held_key_expires_after_the_hold_timeout() {
        let mut ramp = KeyRamp::new(false);
        ramp.press(DriveKey::Left, 0.0);
        let h = headings(&mut ramp, 0.0, 15);
        let ramping = (HOLD_TIMEOUT / DT).floor() as usize; // steps at 0.1, 0.2
        let kept = (REPEAT_DELAY / DT).floor() as usize; // steps up to 0.7 s
        assert!(strictly_increasing(&h[..ramping]), "{h:?}");
        // Past the hold timeout the heading stops growing: it waits for auto-repeat …
        assert!(
            h[ramping..kept].iter().all(|&d| d == h[ramping - 1]),
            "{h:?}"
        );
        assert!(h[ramping - 1] < 90.0, "{h:?}");
        // … which never comes, so it decays.
        assert!(h[kept..].windows(2).all(|w| w[1] < w[0]), "{h:?}");
        assert!(h[14] < h[kept - 1] / 2.0, "{h:?}");
    }

    #[test]
    fn without_release_events_key_repeat_keeps_a_hold_alive() {
        let mut ramp = KeyRamp::new(false);
        let mut h = Vec::new();
        // Press at 0; the keyboard repeats every 33 ms from 0.5 s on; let go at 1.2 s.
        let mut next_repeat = 0.5;
        ramp.press(DriveKey::Left, 0.0);
        for k in 1..=12 {
            let t = k as f64 * DT;
            while next_repeat <= t {
                ramp.press(DriveKey::Left, next_repeat);
                next_repeat += 0.033;
            }
            h.push(ramp.step(t, DT).0.to_degrees());
        }
        assert!(h.windows(2).all(|w| w[1] >= w[0]), "{h:?}");
        assert!((h[11] - 90.0).abs() < 1e-9, "{h:?}");
        // Let go: within the hold timeout (plus a step) the heading starts to fall.
        let after = headings(&mut ramp, 1.2, 4);
        assert!(after[3] < 90.0, "{after:?}");
        assert!(after.windows(2).all(|w| w[1] <= w[0]), "{after:?}");
    }

    /// The time of the step, from step `first` on, at which the person hands back, stepping
    /// `ramp` and `takeover` together; `release` lets go of ← just before that time.
    fn hands_back_at(
        ramp: &mut KeyRamp,
        takeover: &mut Takeover,
        first: usize,
        release: f64,
    ) -> f64 {
        for k in first..first + 60 {
            let t = k as f64 * DT;
            if (t - release).abs() < 1e-9 {
                ramp.release(DriveKey::Left);
            }
            ramp.step(t, DT);
            if let Some(event) = takeover.update(t, ramp.steering())
                && trace::takeover::takeover_switch(&event) == Some(false)
            {
                return t;
            }
        }
        panic!("never handed back");
    }

    #[test]
    fn a_correcting_person_takes_over_by_steering_and_hands_back_a_second_after_letting_go() {
        let mut ramp = KeyRamp::new(true);
        let mut takeover = Takeover::new("person", HAND_BACK_S);
        ramp.press(DriveKey::Go, 0.0);
        ramp.step(DT, DT);
        assert_eq!(
            takeover.update(DT, ramp.steering()),
            None,
            "↑ does not take over"
        );
        ramp.press(DriveKey::Left, 0.15);
        ramp.step(0.2, DT);
        assert!(takeover.update(0.2, ramp.steering()).is_some());
        // Let go just before 1.0 s: from that step on nothing steers, so 2.0 hands back.
        let t = hands_back_at(&mut ramp, &mut takeover, 3, 1.0);
        assert!((t - 2.0).abs() < 1e-9, "handed back at {t}");
        // Without release events, a single press steers until the repeat delay has passed
        // (the step at 0.7 s is the last within 0.75 s), so 0.8 + 1 s hands back.
        let mut ramp = KeyRamp::new(false);
        let mut takeover = Takeover::new("person", HAND_BACK_S);
        ramp.press(DriveKey::Left, 0.0);
        let t = hands_back_at(&mut ramp, &mut takeover, 1, f64::NAN);
        assert!((t - 1.8).abs() < 1e-9, "handed back at {t}");
    }

    #[test]
    fn w_ramps_the_speed_up_and_s_ramps_it_down() {
        let mut ramp = KeyRamp::new(false);
        ramp.press(DriveKey::Go, 0.0);
        let up: Vec<f64> = (1..=6).map(|k| ramp.step(k as f64 * DT, DT).1).collect();
        assert!(up[0] > 0.0 && up[0] < 0.5, "{up:?}");
        assert!(strictly_increasing(&up[..5]), "{up:?}");
        assert_eq!(up[5], 1.0, "{up:?}");
        // The speed keys latch: no release needed to keep going.
        assert_eq!(ramp.step(2.0, DT).1, 1.0);
        ramp.press(DriveKey::Stop, 2.0);
        let down: Vec<f64> = (1..=6)
            .map(|k| ramp.step(2.0 + k as f64 * DT, DT).1)
            .collect();
        assert!(down[0] < 1.0 && down[0] > 0.5, "{down:?}");
        assert!(down[..5].windows(2).all(|w| w[1] < w[0]), "{down:?}");
        assert_eq!(down[5], 0.0, "{down:?}");
    }

    #[test]
    fn the_command_slows_down_as_the_turn_grows() {
        let map = HeadingMap::for_limits(&RobotParams::default().limits);
        let mut ramp = KeyRamp::new(true);
        ramp.press(DriveKey::Go, 0.0);
        headings(&mut ramp, 0.0, 10);
        ramp.press(DriveKey::Left, 1.0);
        let commands: Vec<Command> = (1..=5)
            .map(|k| {
                let (heading, speed) = ramp.step(1.0 + k as f64 * DT, DT);
                ramped_command(&map, heading, speed)
            })
            .collect();
        for w in commands.windows(2) {
            assert!(w[1].v < w[0].v, "{commands:?}");
            assert!(w[1].omega > w[0].omega, "{commands:?}");
        }
        // At the limit: turning on the spot at the full rate.
        let last = commands.last().unwrap();
        assert!(last.v.abs() < 1e-12 && (last.omega - map.omega_max).abs() < 1e-12);
        // The speed factor scales v only.
        let half = ramped_command(&map, 0.3, 0.5);
        let full = map.command(0.3);
        assert_eq!((half.v, half.omega), (full.v * 0.5, full.omega));
    }
}
