//! The follower: a style's law as a driver, with nothing human about it.
//!
//! A [`Follower`] sees the walls round it ([`Ring::cast`]) and keeps to its side's boundary
//! at its style's distance ([`follow::follow`]), never touching a wall ([`Follower::command`]).
//! It knows no route: where it goes is where its sight takes it, which is what makes it the
//! measure of a route ("would a follower of this style take it?") and the core of the
//! scripted [`crate::Teacher`], which adds a person's imperfections to it.
//!
//! It keeps, between steps, the passage's width (followed at once as it narrows and slowly
//! as it widens: a junction or a door recess widens it for a moment, a new corridor for
//! good) and the boundary point it kept (so it rounds the end of a wall rather than jump to
//! the next).

use crate::follow::{self, Ring, Side};
use crate::{
    LEFT_WALL_M, MIN_KEEP_M, NARROW_CORRIDOR_M, NARROW_WALL_SHARE, RIGHT_WALL_M, Style,
    TeacherConfig,
};
use robot::{Command, HeadingMap, Percept, Pose};
use sim::{Decision, Pilot, RobotState};
use world::{Geometry, TurnRule};

/// The follower checks this far ahead (seconds of its command) that it will not touch a
/// wall.
const CLEAR_AHEAD_S: f64 = 1.0;
/// Speed of backing out of a corner it has wedged itself in, m/s.
const REVERSE_SPEED: f64 = 0.1;
/// Headings tried, either side, when the wanted one would touch a wall, degrees apart.
const CLEAR_SEARCH_STEP_DEG: f64 = 5.0;
/// Passages up to this wide (the two walls in view within [`follow::RING_RANGE_M`]) are
/// measured, metres.
const WIDTH_SEEN_M: f64 = 5.0;

/// A style's law driving the robot (see the module docs).
#[derive(Debug, Clone)]
pub struct Follower<'g> {
    geometry: &'g Geometry,
    style: Style,
    side: Side,
    heading_map: HeadingMap,
    body: robot::Body,
    dt: f64,
    /// The passage's width, as followed.
    width: Option<f64>,
    /// The boundary point kept at the last step, world frame.
    focus: Option<[f64; 2]>,
}

impl<'g> Follower<'g> {
    /// A follower of `config`'s style and turn rule in a world with `geometry` (its
    /// imperfections are not used).
    pub fn new(geometry: &'g Geometry, config: &TeacherConfig) -> Follower<'g> {
        let side = match config.style.turn_rule(config.sense) {
            TurnRule::Leftmost => Side::Left,
            TurnRule::Rightmost => Side::Right,
        };
        Follower {
            geometry,
            style: config.style,
            side,
            heading_map: config.heading_map,
            body: config.body,
            dt: config.dt,
            width: None,
            focus: None,
        }
    }

    /// The boundary it keeps to.
    pub fn side(&self) -> Side {
        self.side
    }

    /// What it sees from `pose`.
    pub fn ring(&self, pose: &Pose) -> Ring {
        Ring::cast(self.geometry, pose)
    }

    /// Follows the passage's width as `ring` shows it.
    pub fn observe(&mut self, ring: &Ring) {
        if let Some(w) = ring.width(WIDTH_SEEN_M) {
            let last = self.width.unwrap_or(w);
            let rate = if w < last { 0.3 } else { 0.02 };
            self.width = Some(last + rate * (w - last));
        }
    }

    /// The distance it keeps from its boundary, with `bias` added to a wall follower's: the
    /// style's wall distance, at most [`NARROW_WALL_SHARE`] of a passage narrower than
    /// [`NARROW_CORRIDOR_M`], or half the passage's width for the centre style; never under
    /// [`MIN_KEEP_M`]. `ring` is seen at the pose asked about: its width counts where the
    /// follower has not measured one.
    pub fn keep(&self, bias: f64, ring: &Ring) -> f64 {
        let width = self.width.or_else(|| ring.width(WIDTH_SEEN_M));
        let wall = |d: f64| {
            let kept = d + bias;
            match width {
                Some(w) if w < NARROW_CORRIDOR_M => kept.min(NARROW_WALL_SHARE * w),
                _ => kept,
            }
        };
        let keep = match self.style {
            Style::Left => wall(LEFT_WALL_M),
            Style::Right => wall(RIGHT_WALL_M),
            Style::Centre => width.map_or(LEFT_WALL_M, |w| w / 2.0),
        };
        keep.max(MIN_KEEP_M)
    }

    /// How far a robot at the centre of `ring` is off the line kept `keep` from the
    /// boundary, metres (0 where no boundary is seen).
    pub fn off_line(&self, ring: &Ring, keep: f64) -> f64 {
        ring.nearest(self.side, [0.0, 0.0])
            .map_or(0.0, |q| (q[0].hypot(q[1]) - keep).abs())
    }

    /// The heading (robot frame, radians) that keeps `keep` from the boundary at `pose`
    /// ([`follow::follow`], with the point kept at the last step), straight on where no
    /// boundary is seen; remembers the point kept.
    pub fn heading(&mut self, pose: &Pose, ring: &Ring, keep: f64) -> f64 {
        let focus = self.focus.map(|f| pose.local(f));
        match follow::follow(ring, self.side, keep, focus) {
            Some((heading, q)) => {
                self.focus = Some(pose.transform(q));
                heading
            }
            None => {
                self.focus = None;
                0.0
            }
        }
    }

    /// The command for `heading`, or, when the next second of it would touch a wall, for the
    /// nearest heading within 90° that does not (a person steers round the corner of a narrow
    /// door rather than into it); where none does, the same over a half and a quarter of that
    /// time (creeping past a tight spot); turning on the spot toward the heading wanted, or
    /// backing off, when even that fails.
    pub fn command(&self, pose: &Pose, heading: f64) -> Command {
        self.command_with(pose, heading, Escape::Wanted)
    }

    /// [`Follower::command`], escaping a wedge as `escape` says.
    pub(crate) fn command_with(&self, pose: &Pose, heading: f64, escape: Escape) -> Command {
        let step = CLEAR_SEARCH_STEP_DEG.to_radians();
        let tries = (90.0 / CLEAR_SEARCH_STEP_DEG) as usize;
        for share in [1.0, 0.5, 0.25] {
            for k in 0..=tries {
                for sign in [1.0, -1.0] {
                    let c = self.heading_map.command(heading + sign * k as f64 * step);
                    if self.clear(pose, c, share * CLEAR_AHEAD_S) {
                        return c;
                    }
                    if k == 0 {
                        break;
                    }
                }
            }
        }
        match escape {
            Escape::Wanted => self.wedged(pose, heading),
            Escape::Roomier => self.wedged_toward_room(pose),
        }
    }

    /// Wedged: turn on the spot toward the heading wanted (a side chosen by the room on
    /// either hand would flip as the robot turns, and it would dither), else the other way,
    /// else back off slowly, straight or turning (as a person reverses out of a corner), over
    /// a quarter of the look-ahead and then over a single step; else wait.
    fn wedged(&self, pose: &Pose, heading: f64) -> Command {
        let side = if heading >= 0.0 { 1.0 } else { -1.0 };
        let slow = 0.5 * self.turn(1.0).omega;
        let ways = [
            self.turn(side),
            self.turn(-side),
            back(0.0),
            back(side * slow),
            back(-side * slow),
        ];
        [0.25 * CLEAR_AHEAD_S, self.dt]
            .into_iter()
            .find_map(|seconds| ways.into_iter().find(|&c| self.clear(pose, c, seconds)))
            .unwrap_or(Command { v: 0.0, omega: 0.0 })
    }

    /// Wedged, as the route-pursuing teacher escapes ([`Escape::Roomier`]): turn on the spot
    /// toward the side with more room, else the other way, else back off slowly, else wait.
    fn wedged_toward_room(&self, pose: &Pose) -> Command {
        let room = |side: f64| self.geometry.cast([pose.x, pose.y], pose.theta + side, 8.0);
        let side = if room(std::f64::consts::FRAC_PI_2) >= room(-std::f64::consts::FRAC_PI_2) {
            1.0
        } else {
            -1.0
        };
        [self.turn(side), self.turn(-side), back(0.0)]
            .into_iter()
            .find(|&c| self.clear(pose, c, 0.25 * CLEAR_AHEAD_S))
            .unwrap_or(Command { v: 0.0, omega: 0.0 })
    }

    /// Turning on the spot, toward the left for `sign` +1.
    fn turn(&self, sign: f64) -> Command {
        self.heading_map.command(sign * std::f64::consts::FRAC_PI_2)
    }

    /// Whether driving `command` from `pose` for `seconds` stays off the walls.
    fn clear(&self, pose: &Pose, command: Command, seconds: f64) -> bool {
        let steps = (seconds / self.dt).round().max(1.0) as usize;
        let mut p = *pose;
        (0..steps).all(|_| {
            p = p.advance(command, self.dt);
            !self
                .geometry
                .footprint_hits(p.x, p.y, p.theta, self.body.length, self.body.width)
        })
    }
}

/// Backing off slowly, turning at `omega`.
fn back(omega: f64) -> Command {
    Command {
        v: -REVERSE_SPEED,
        omega,
    }
}

/// How a wedged robot gets out ([`Follower::command_with`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Escape {
    /// Toward the heading wanted, backing off straight or turning.
    Wanted,
    /// Toward the side with more room, backing off straight (the route-pursuing teacher's
    /// way, kept so that its demonstrations stay as they were).
    Roomier,
}

impl Pilot for Follower<'_> {
    fn decide(&mut self, _percept: &Percept, state: &RobotState) -> Decision {
        let ring = self.ring(&state.pose);
        self.observe(&ring);
        let keep = self.keep(0.0, &ring);
        let heading = self.heading(&state.pose, &ring, keep);
        Decision {
            command: self.command(&state.pose, heading),
            ..Decision::default()
        }
    }
}
