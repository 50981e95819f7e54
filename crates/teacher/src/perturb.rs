//! Demonstrations that show recoveries (DART: Laskey et al., 2017): in short, seeded
//! episodes the teacher's drive is pushed off its line, and then the teacher recovers by its
//! own law. A smooth demonstration never shows a robot that has drifted toward a wall or
//! turned late; a learned controller from a random start finds itself there, and can only
//! know what to do if the demonstration showed it.
//!
//! Keys and defaults ([`Recoveries`], `bfuse demo --recoveries RATE`):
//! - **rate**: episodes started per minute of driving; 0, the default, perturbs nothing (and
//!   draws nothing, so the demonstration is bit for bit the one without);
//! - **length**: drawn uniformly in [`EPISODE_S`];
//! - **kind**, one of two, equally likely ([`Kind`]): a heading offset toward a wall, drawn
//!   uniformly in [`OFFSET_DEG`] (toward the followed wall; for a centre follower, a side
//!   drawn at random), or straight on: the teacher's turn is withheld, so at a corner it
//!   turns late and at a wall ahead it drifts toward it;
//! - **recovery**: after each episode at least [`RECOVER_S`] of the teacher's own driving
//!   comes before the next can start, so every perturbation is followed by a recovery;
//! - **safety**: an episode ends early once the laser shows a wall within [`END_AHEAD_M`]
//!   straight ahead or [`END_NEAR_M`] anywhere in front, where the recovery can still be
//!   made without touching it (the takeover rule's 0.6 m ahead and 0.45 m near, with room
//!   for the reaction lag).
//!
//! Each episode is marked on `/bfuse/events`: `{"time": t, "perturbation": true, "kind":
//! "toward-wall"}` when it starts and `{"time": t, "perturbation": false}` when it ends. The
//! learner leaves the steps between out (the heading driven there was the perturbation's,
//! not the teacher's) and learns from the recovery after them.

use crate::Style;
use rand::{Rng, RngExt};
use robot::Percept;

/// Length of an episode, seconds: drawn uniformly in this range.
pub const EPISODE_S: (f64, f64) = (0.8, 1.6);
/// A toward-wall episode's heading offset, degrees: drawn uniformly in this range. Less
/// than 25° hardly leaves the teacher's own noise; more than 45° turns into the wall before
/// the episode can end.
pub const OFFSET_DEG: (f64, f64) = (25.0, 45.0);
/// Seconds of the teacher's own driving after an episode before the next may start.
pub const RECOVER_S: f64 = 4.0;
/// An episode ends when a wall is this near straight ahead (within ±[`AHEAD_HALF_DEG`]),
/// metres.
pub const END_AHEAD_M: f64 = 1.0;
/// … or this near anywhere in front (±90°), metres.
pub const END_NEAR_M: f64 = 0.6;
/// Half-width of the sector read as straight ahead, degrees.
pub const AHEAD_HALF_DEG: f64 = 20.0;

/// How often the teacher's drive is perturbed (DART). [`Recoveries::none`] never is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Recoveries {
    /// Episodes started per minute of driving.
    pub per_min: f64,
}

/// The highest rate [`Recoveries::per_minute`] takes: with [`RECOVER_S`] after each episode,
/// more than about ten a minute cannot start anyway.
pub const MAX_PER_MIN: f64 = 30.0;

/// A rate of perturbations that is not a number from 0 to [`MAX_PER_MIN`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("must be from 0 to {MAX_PER_MIN} perturbations a minute, got {0}")]
pub struct BadRate(pub f64);

impl Recoveries {
    /// No perturbation: a plain demonstration.
    pub fn none() -> Recoveries {
        Recoveries { per_min: 0.0 }
    }

    /// `rate` episodes a minute, or why not.
    pub fn per_minute(rate: f64) -> Result<Recoveries, BadRate> {
        if (0.0..=MAX_PER_MIN).contains(&rate) {
            Ok(Recoveries { per_min: rate })
        } else {
            Err(BadRate(rate))
        }
    }
}

/// What an episode does to the heading the teacher acts on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Kind {
    /// This offset (radians, robot frame: positive is left) is added to it.
    TowardWall(f64),
    /// It is held straight on: the teacher's turn is withheld.
    StraightOn,
}

impl Kind {
    /// Its name on `/bfuse/events`.
    pub fn name(self) -> &'static str {
        match self {
            Kind::TowardWall(_) => "toward-wall",
            Kind::StraightOn => "straight-on",
        }
    }

    /// The heading acted on in place of `heading` (robot frame, radians).
    fn apply(self, heading: f64) -> f64 {
        match self {
            Kind::TowardWall(offset) => heading + offset,
            Kind::StraightOn => 0.0,
        }
    }
}

/// What a demonstration's perturbations have come to: the episodes started, and the steps
/// driven while one was under way (the learner leaves those out).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Shown {
    /// Episodes started.
    pub episodes: usize,
    /// Steps driven perturbed.
    pub steps: usize,
}

/// An episode under way.
#[derive(Debug, Clone, Copy)]
struct Episode {
    kind: Kind,
    left_s: f64,
}

/// The perturbations of one demonstration, drawn from their own generator.
#[derive(Debug, Clone)]
pub(crate) struct Perturber<R> {
    per_min: f64,
    style: Style,
    dt: f64,
    rng: R,
    episode: Option<Episode>,
    /// Seconds since the last episode ended (or since the start).
    calm_s: f64,
    shown: Shown,
}

impl<R: Rng> Perturber<R> {
    /// Perturbations at `recoveries`' rate for a teacher of `style` stepping every `dt`
    /// seconds, drawn from `rng`.
    pub(crate) fn new(recoveries: Recoveries, style: Style, dt: f64, rng: R) -> Perturber<R> {
        Perturber {
            per_min: recoveries.per_min,
            style,
            dt,
            rng,
            episode: None,
            calm_s: 0.0,
            shown: Shown::default(),
        }
    }

    /// Advances by the step that starts at `time` with `percept` sensed: an episode may start
    /// or end. The event to record if one did.
    pub(crate) fn step(&mut self, percept: &Percept, time: f64) -> Option<String> {
        let event = self.advance(percept, time);
        self.shown.steps += usize::from(self.episode.is_some());
        event
    }

    /// What the perturbations have come to so far.
    pub(crate) fn shown(&self) -> Shown {
        self.shown
    }

    fn advance(&mut self, percept: &Percept, time: f64) -> Option<String> {
        match &mut self.episode {
            Some(episode) => {
                episode.left_s -= self.dt;
                if episode.left_s > 1e-9 && !walls_near(percept) {
                    return None;
                }
                self.episode = None;
                self.calm_s = 0.0;
                Some(format!("{{\"time\": {time}, \"perturbation\": false}}"))
            }
            None => {
                self.calm_s += self.dt;
                let p = self.per_min * self.dt / 60.0;
                let calm = self.calm_s >= RECOVER_S && !walls_near(percept);
                if p <= 0.0 || !calm || self.rng.random::<f64>() >= p {
                    return None;
                }
                let kind = self.draw_kind();
                self.shown.episodes += 1;
                let length = self.rng.random_range(EPISODE_S.0..EPISODE_S.1);
                self.episode = Some(Episode {
                    kind,
                    left_s: length,
                });
                Some(format!(
                    "{{\"time\": {time}, \"perturbation\": true, \"kind\": \"{}\"}}",
                    kind.name()
                ))
            }
        }
    }

    fn draw_kind(&mut self) -> Kind {
        if self.rng.random::<bool>() {
            return Kind::StraightOn;
        }
        let side = match self.style {
            Style::Left => 1.0,
            Style::Right => -1.0,
            Style::Centre if self.rng.random::<bool>() => 1.0,
            Style::Centre => -1.0,
        };
        let size = self
            .rng
            .random_range(OFFSET_DEG.0..OFFSET_DEG.1)
            .to_radians();
        Kind::TowardWall(side * size)
    }

    /// The heading acted on for `heading`: perturbed while an episode is under way.
    pub(crate) fn apply(&self, heading: f64) -> f64 {
        self.episode.map_or(heading, |e| e.kind.apply(heading))
    }
}

/// Whether the laser shows a wall too near to go on perturbing ([`END_AHEAD_M`],
/// [`END_NEAR_M`]).
fn walls_near(percept: &Percept) -> bool {
    let ahead = AHEAD_HALF_DEG.to_radians();
    percept.front.readings.iter().any(|r| {
        let angle = r.angle.abs();
        (angle <= ahead && r.range < END_AHEAD_M)
            || (angle <= std::f64::consts::FRAC_PI_2 && r.range < END_NEAR_M)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_xoshiro::Xoshiro256PlusPlus;
    use robot::Scan;

    fn open_scan() -> Percept {
        let angles: Vec<f64> = (-90..=90).map(|d| f64::from(d).to_radians()).collect();
        Percept {
            front: Scan::from_parts(&angles, &vec![5.0; angles.len()], 8.0),
            rear: None,
        }
    }

    fn perturber(per_min: f64, style: Style) -> Perturber<Xoshiro256PlusPlus> {
        let rng = Xoshiro256PlusPlus::seed_from_u64(7);
        Perturber::new(Recoveries { per_min }, style, 0.1, rng)
    }

    /// The events of `steps` steps in open space.
    fn events(p: &mut Perturber<Xoshiro256PlusPlus>, steps: usize) -> Vec<(f64, String)> {
        let open = open_scan();
        (0..steps)
            .filter_map(|i| {
                let time = i as f64 * 0.1;
                p.step(&open, time).map(|e| (time, e))
            })
            .collect()
    }

    #[test]
    fn episodes_alternate_start_and_end_and_keep_their_length_and_the_recovery_gap() {
        let mut p = perturber(6.0, Style::Left);
        let events = events(&mut p, 6000);
        assert!(events.len() >= 40, "{} events in 10 minutes", events.len());
        for (i, pair) in events.windows(2).enumerate() {
            let starts = pair[0].1.contains("\"perturbation\": true");
            assert_eq!(starts, i % 2 == 0, "{pair:?}");
            let gap = pair[1].0 - pair[0].0;
            if starts {
                assert!(
                    gap > EPISODE_S.0 - 0.15 && gap < EPISODE_S.1 + 0.15,
                    "{pair:?}"
                );
            } else {
                assert!(gap >= RECOVER_S - 1e-9, "{pair:?}");
            }
        }
    }

    /// Counted as a reader of the events counts them: an episode from the step that marks
    /// its start up to the step that marks its end.
    #[test]
    fn the_perturbations_shown_are_the_episodes_marked_and_the_steps_between() {
        let mut p = perturber(6.0, Style::Left);
        let open = open_scan();
        let (mut starts, mut under_way, mut steps) = (0, false, 0);
        for i in 0..6000 {
            if let Some(event) = p.step(&open, i as f64 * 0.1) {
                under_way = event.contains("\"perturbation\": true");
                starts += usize::from(under_way);
            }
            steps += usize::from(under_way);
        }
        assert!(
            starts > 0 && steps > starts,
            "{starts} episodes, {steps} steps"
        );
        assert_eq!(
            p.shown(),
            Shown {
                episodes: starts,
                steps
            }
        );
    }

    #[test]
    fn a_left_follower_is_pushed_toward_the_left_wall_or_held_straight() {
        let mut p = perturber(60.0, Style::Left);
        let open = open_scan();
        let mut seen = (false, false);
        for i in 0..3000 {
            p.step(&open, i as f64 * 0.1);
            match p.episode.map(|e| e.kind) {
                Some(Kind::TowardWall(offset)) => {
                    let deg = offset.to_degrees();
                    assert!((OFFSET_DEG.0..OFFSET_DEG.1).contains(&deg), "{deg}");
                    assert_eq!(p.apply(0.1), 0.1 + offset);
                    seen.0 = true;
                }
                Some(Kind::StraightOn) => {
                    assert_eq!(p.apply(0.7), 0.0);
                    seen.1 = true;
                }
                None => assert_eq!(p.apply(0.3), 0.3),
            }
        }
        assert_eq!(seen, (true, true));
    }

    #[test]
    fn a_wall_near_ends_an_episode_at_once_and_none_starts_beside_one() {
        let mut p = perturber(600.0, Style::Right);
        // The first starts once the recovery gap has passed, and is under way 0.4 s later.
        let events = events(&mut p, 45);
        assert_eq!(events.len(), 1, "{events:?}");
        assert!(events[0].1.contains("true"), "{events:?}");
        let mut near = open_scan();
        near.front.readings[90].range = 0.9; // straight ahead
        assert!(p.step(&near, 4.5).is_some_and(|e| e.contains("false")));
        for i in 0..100 {
            assert_eq!(p.step(&near, 4.6 + i as f64 * 0.1), None);
        }
    }

    #[test]
    fn no_rate_draws_nothing_and_perturbs_nothing() {
        let mut p = perturber(0.0, Style::Centre);
        assert!(events(&mut p, 6000).is_empty());
        let mut untouched = Xoshiro256PlusPlus::seed_from_u64(7);
        assert_eq!(p.rng.random::<u64>(), untouched.random::<u64>());
    }
}
