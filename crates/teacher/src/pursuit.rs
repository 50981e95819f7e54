//! The route-pursuing law: the teacher drives its style's line along the circuit the
//! corridor graph gives (a built-in office's, and any circuit not traced by a follower), as
//! the scripted teacher always has, so that the paper's experiment in the office keeps its
//! demonstrations.
//!
//! Each step (dt = 0.1 s): project the pose on the circuit, look [`LOOKAHEAD_M`] ahead along
//! it, measure the walls either side of that point with the map's ray caster, place the
//! target at the style's distance from its wall (holding the last offset across openings and
//! door recesses), and head for the target (pure pursuit). Corners noticed late: at some of
//! the corners where its wall is on the outside, it keeps straight on until the wall ahead
//! is [`LATE_TURN_M`] away and then turns hard. In passages narrower than [`CLOSE_WATCH_M`] a
//! wall follower keeps close watch on its wall (see there).

use crate::follower::{Escape, Follower};
use crate::human::Human;
use crate::{
    LEFT_WALL_M, NARROW_CORRIDOR_M, NARROW_WALL_SHARE, RIGHT_WALL_M, Style, TeacherConfig,
    WALL_SEARCH_M, Watch,
};
use rand::Rng;
use robot::{Command, Pose, wrap_angle};
use world::{Circuit, Geometry};

/// How far ahead along the circuit the teacher aims, metres.
pub const LOOKAHEAD_M: f64 = 1.5;
/// A corner noticed late is turned at when the wall ahead is this close, metres.
pub const LATE_TURN_M: f64 = 1.8;
/// Corners (turns of the route of more than 45°) are noticed, or not, this far ahead, metres.
const CORNER_AHEAD_M: f64 = 3.0;
/// The target stays this far inside the corridor's centre line at most, metres.
const MAX_OFFSET_M: f64 = 1.3;
/// A wall follower (left or right style) in a passage narrower than this (metres, measured
/// across the circuit) keeps close watch on its wall, as a person following a wall through
/// a narrow building does, where its line and the middle are less than a metre apart and
/// doors and corners come every few metres: it looks ahead along its line only
/// [`NARROW_WALL_SHARE`] of the passage's width (about as far as it keeps from its wall, not
/// [`LOOKAHEAD_M`]), so it settles on its line within a short straight; and at a corner
/// where its wall is on the outside, with such a passage within [`LOOKAHEAD_M`] of it, it
/// does not cut across: from [`SQUARE_FROM_M`] before the corner it keeps straight on along
/// the way into it until the wall ahead is [`SQUARE_WALL_M`] away or it is [`SQUARE_PAST_M`]
/// past the corner (a doorway has no wall ahead), and only then turns. The office's
/// corridors (3.2 m and wider) are not narrow in this sense. Like the wall distances, the
/// three distances are a calibration (on `hospital_section`, docs/annotate.md), not evidence.
pub const CLOSE_WATCH_M: f64 = 3.0;
/// See [`CLOSE_WATCH_M`], metres.
pub const SQUARE_FROM_M: f64 = 2.0;
/// See [`CLOSE_WATCH_M`], metres.
pub const SQUARE_WALL_M: f64 = 0.6;
/// See [`CLOSE_WATCH_M`], metres.
pub const SQUARE_PAST_M: f64 = 0.3;
/// The target keeps this far from both walls where both are measured, metres: the robot's
/// half-width (0.2 m) and room for its wobble, so a narrow passage is driven through its
/// middle rather than into a wall.
const SIDE_MARGIN_M: f64 = 0.5;

/// The route's corners (turns of more than 45° at a waypoint) where the style's wall is on the
/// outside (a wall-follower meets a wall ahead there; on the inside its wall just ends): arc
/// length and the direction of travel into each, radians.
fn corners(circuit: &Circuit, style: Style) -> Vec<(f64, f64)> {
    let segments: Vec<([f64; 2], [f64; 2])> = circuit.segments().collect();
    let direction = |(a, b): ([f64; 2], [f64; 2])| (b[1] - a[1]).atan2(b[0] - a[0]);
    let mut s = 0.0;
    let mut out = Vec::new();
    for (i, &seg) in segments.iter().enumerate() {
        s += (seg.1[0] - seg.0[0]).hypot(seg.1[1] - seg.0[1]);
        let next = segments[(i + 1) % segments.len()];
        let turn = wrap_angle(direction(next) - direction(seg));
        let outside = match style {
            Style::Left => turn < 0.0,
            Style::Right => turn > 0.0,
            Style::Centre => true,
        };
        if turn.abs() > std::f64::consts::FRAC_PI_4 && outside {
            out.push((s, direction(seg)));
        }
    }
    out
}

/// The walls left and right of a point on the circuit, across its travel direction, metres
/// (`None`: an opening, no wall within [`WALL_SEARCH_M`]).
#[derive(Debug, Clone, Copy)]
struct Walls {
    left: Option<f64>,
    right: Option<f64>,
}

impl Walls {
    /// The walls across travel direction `heading` at `c`.
    fn across(geometry: &Geometry, c: [f64; 2], heading: f64) -> Walls {
        let wall = |angle: f64| {
            let d = geometry.cast(c, heading + angle, WALL_SEARCH_M);
            (d < WALL_SEARCH_M).then_some(d)
        };
        Walls {
            left: wall(std::f64::consts::FRAC_PI_2),
            right: wall(-std::f64::consts::FRAC_PI_2),
        }
    }

    /// The passage's width, where both walls are in view.
    fn width(self) -> Option<f64> {
        self.left.zip(self.right).map(|(l, r)| l + r)
    }
}

/// A corner a wall follower squares ([`CLOSE_WATCH_M`]).
#[derive(Debug, Clone, Copy, PartialEq)]
struct SquareCorner {
    /// The corner's point on the circuit.
    point: [f64; 2],
    /// The way into it: the direction of the circuit's last [`LOOKAHEAD_M`] before it, radians
    /// (the last segment alone can be a short bend of the skeleton).
    heading: f64,
}

/// For each of `corners` of `circuit`, the corner `style` squares there, if it does: a wall
/// follower's corner with a passage narrower than [`CLOSE_WATCH_M`] within [`LOOKAHEAD_M`].
fn square_corners(
    geometry: &Geometry,
    circuit: &Circuit,
    style: Style,
    corners: &[(f64, f64)],
) -> Vec<Option<SquareCorner>> {
    const STEP_M: f64 = 0.25;
    let width = |s: f64| {
        let (c, heading) = circuit.point_at(s);
        Walls::across(geometry, c, heading).width()
    };
    let steps = (LOOKAHEAD_M / STEP_M).round() as i32;
    corners
        .iter()
        .map(|&(s, _)| {
            let narrow = (-steps..=steps)
                .filter_map(|k| width(s + k as f64 * STEP_M))
                .any(|w| w < CLOSE_WATCH_M);
            (style != Style::Centre && narrow).then(|| {
                let (from, _) = circuit.point_at(s - LOOKAHEAD_M);
                let (point, _) = circuit.point_at(s);
                SquareCorner {
                    point,
                    heading: (point[1] - from[1]).atan2(point[0] - from[0]),
                }
            })
        })
        .collect()
}

/// The route-pursuing law's state.
#[derive(Debug, Clone)]
pub(crate) struct Pursuit<'g> {
    geometry: &'g Geometry,
    circuit: Circuit,
    style: Style,
    body: robot::Body,
    /// Its commands, and a wedge's escape.
    follower: Follower<'g>,
    /// The last lateral offset of the target from the centre line, metres.
    offset: Option<f64>,
    /// Arc lengths of the route's outside corners and the direction of travel into each.
    corners: Vec<(f64, f64)>,
    /// The corner last decided on (noticed in time or late).
    decided_corner: Option<usize>,
    /// While a late corner is being approached: the heading kept, world frame.
    holding: Option<f64>,
    /// Per corner (as `corners`), the corner squared there, if it is.
    square_corners: Vec<Option<SquareCorner>>,
    /// The corner decided on, noticed in time and to be squared once near.
    square_ahead: Option<usize>,
    /// The corner being squared (its heading is the one held).
    squaring: Option<usize>,
}

impl<'g> Pursuit<'g> {
    /// The law of `config`'s style along `circuit`.
    pub(crate) fn new(geometry: &'g Geometry, circuit: Circuit, config: &TeacherConfig) -> Self {
        let corners = corners(&circuit, config.style);
        Pursuit {
            geometry,
            square_corners: square_corners(geometry, &circuit, config.style, &corners),
            corners,
            circuit,
            style: config.style,
            body: config.body,
            follower: Follower::new(geometry, config),
            offset: None,
            decided_corner: None,
            holding: None,
            square_ahead: None,
            squaring: None,
        }
    }

    /// The command at `pose`, `human` driving.
    pub(crate) fn command<R: Rng>(&mut self, pose: &Pose, human: &mut Human<R>) -> Command {
        human.update(pose);
        let heading = match self.held_corner(pose, human) {
            Some(kept) => wrap_angle(kept - pose.theta),
            None => self.ideal_heading(pose, human.drift(), human.bias()),
        };
        let acted = human.act(heading);
        self.follower.command_with(pose, acted, Escape::Roomier)
    }

    /// How far ahead the teacher aims from a look-ahead point with `walls`: [`LOOKAHEAD_M`],
    /// or less where a wall follower keeps close watch on its wall ([`CLOSE_WATCH_M`]).
    fn lookahead(&self, walls: Walls) -> f64 {
        match walls.width() {
            Some(w) if self.style != Style::Centre && w < CLOSE_WATCH_M => {
                LOOKAHEAD_M.min(NARROW_WALL_SHARE * w)
            }
            _ => LOOKAHEAD_M,
        }
    }

    /// The target's offset from the centre line at a point with `walls`: the style's wall
    /// distance from its wall, or the corridor's middle.
    fn style_offset(&self, walls: Walls, bias: f64) -> Option<f64> {
        let Walls { left, right } = walls;
        let width = walls.width();
        let keep = |d: f64| {
            let kept = d + bias;
            match width {
                Some(w) if w < NARROW_CORRIDOR_M => kept.min(NARROW_WALL_SHARE * w),
                _ => kept,
            }
        };
        let offset = match self.style {
            // A wall much farther than the kept distance is a recess or an opening: hold.
            Style::Left => left
                .filter(|&l| l < keep(LEFT_WALL_M) + 1.0)
                .map(|l| l - keep(LEFT_WALL_M)),
            Style::Right => right
                .filter(|&r| r < keep(RIGHT_WALL_M) + 1.0)
                .map(|r| keep(RIGHT_WALL_M) - r),
            Style::Centre => match (left, right) {
                (Some(l), Some(r)) if (l + r) < 5.0 => Some((l - r) / 2.0),
                _ => None,
            },
        };
        offset.map(|o| {
            let o = o.clamp(-MAX_OFFSET_M, MAX_OFFSET_M);
            match (left, right) {
                (Some(l), Some(r)) if l + r > 2.0 * SIDE_MARGIN_M => {
                    o.clamp(SIDE_MARGIN_M - r, l - SIDE_MARGIN_M)
                }
                (Some(l), Some(r)) => (l - r) / 2.0,
                _ => o,
            }
        })
    }

    /// The heading (robot frame, radians) the teacher wants at `pose`, before imperfections.
    ///
    /// The target is the first point of the style's line at least [`LOOKAHEAD_M`] (or, in a
    /// narrow passage, the shorter [`Pursuit::lookahead`]) from the robot, searched along the
    /// circuit from the robot's projection: on the inside of a corner the style's line is
    /// shorter than the centre line, and a target too close makes pure pursuit circle round it.
    fn ideal_heading(&mut self, pose: &Pose, drift: f64, bias: f64) -> f64 {
        let (s, _) = self.circuit.project([pose.x, pose.y]);
        let (c, heading) = self.circuit.point_at(s + LOOKAHEAD_M);
        let walls = Walls::across(self.geometry, c, heading);
        let o = self
            .style_offset(walls, bias)
            .or(self.offset)
            .unwrap_or(0.0);
        // Low-pass: a person does not jump to a new line at once.
        let last = self.offset.unwrap_or(o);
        self.offset = Some(last + 0.3 * (o - last));
        let lookahead = self.lookahead(walls);
        self.aim(pose, s, self.offset.unwrap_or(0.0) + drift, lookahead)
    }

    /// The heading (robot frame, radians) toward the target on the line `offset` metres left
    /// of the circuit, from `pose` projected at arc length `s`, aiming `lookahead` ahead (see
    /// [`Pursuit::ideal_heading`]).
    fn aim(&self, pose: &Pose, s: f64, offset: f64, lookahead: f64) -> f64 {
        const SEARCH_STEP_M: f64 = 0.25;
        // The offset is measured at one point ahead; where the line it draws passes where the
        // robot does not fit (a door narrower than the line's distance from its wall), a
        // person goes through the passage's middle, which the circuit follows.
        let on_line = |along: f64| {
            let (c, heading) = self.circuit.point_at(along);
            let (sin, cos) = heading.sin_cos();
            let p = [c[0] - sin * offset, c[1] + cos * offset];
            if self.geometry.clearance(p) < self.body.width / 2.0 {
                c
            } else {
                p
            }
        };
        let mut ahead = lookahead;
        let mut target = on_line(s + ahead);
        while ahead < 4.0 * lookahead && (target[0] - pose.x).hypot(target[1] - pose.y) < lookahead
        {
            ahead += SEARCH_STEP_M;
            target = on_line(s + ahead);
        }
        // A target behind a wall's corner (a narrow corridor turning) is not aimed at through
        // the wall: the target moves back along the line until the robot can see it.
        let mut back = ahead;
        while back > SEARCH_STEP_M && !self.visible(pose, target) {
            back -= SEARCH_STEP_M;
            target = on_line(s + back);
        }
        wrap_angle((target[1] - pose.y).atan2(target[0] - pose.x) - pose.theta)
    }

    /// What the teacher sees of a robot at `pose` that someone else drives: how far it is off
    /// the teacher's line, how far its heading is off the one the teacher would take, and how
    /// near the wall ahead is. It changes nothing (the teacher's imperfections are not in it).
    pub(crate) fn watch(&self, pose: &Pose, bias: f64) -> Watch {
        let (s, _) = self.circuit.project([pose.x, pose.y]);
        let (c, heading) = self.circuit.point_at(s);
        let (sin, cos) = heading.sin_cos();
        let lateral = -(pose.x - c[0]) * sin + (pose.y - c[1]) * cos;
        let walls = Walls::across(self.geometry, c, heading);
        let line = self
            .style_offset(walls, bias)
            .or(self.offset)
            .unwrap_or(0.0);
        let along = heading - pose.theta;
        Watch {
            off_line_m: (lateral - line).abs(),
            heading_error_rad: self.aim(pose, s, line, LOOKAHEAD_M).abs(),
            wrong_way: wrap_angle(along).abs() > std::f64::consts::FRAC_PI_2,
            wall_ahead_m: self
                .geometry
                .cast([pose.x, pose.y], pose.theta, WALL_SEARCH_M),
            clearance_m: self.geometry.clearance([pose.x, pose.y]),
        }
    }

    /// Whether nothing stands between the robot and `target`.
    fn visible(&self, pose: &Pose, target: [f64; 2]) -> bool {
        let (dx, dy) = (target[0] - pose.x, target[1] - pose.y);
        let d = dx.hypot(dy);
        self.geometry.cast([pose.x, pose.y], dy.atan2(dx), d) >= d
    }

    /// A late or a squared corner: on nearing a corner, decides whether it is noticed late;
    /// while one is, the heading to keep (world frame), until the wall ahead is near or the
    /// corner passed. A corner noticed in time that a wall follower squares
    /// ([`CLOSE_WATCH_M`]) is held the same way from nearer and released sooner.
    fn held_corner<R: Rng>(&mut self, pose: &Pose, human: &mut Human<R>) -> Option<f64> {
        let length = self.circuit.length();
        let (s, _) = self.circuit.project([pose.x, pose.y]);
        let ahead = |c: f64| (c - s).rem_euclid(length);
        let next = (0..self.corners.len())
            .min_by(|&a, &b| ahead(self.corners[a].0).total_cmp(&ahead(self.corners[b].0)))?;
        let (corner_s, heading_in) = self.corners[next];
        if ahead(corner_s) < CORNER_AHEAD_M && self.decided_corner != Some(next) {
            self.decided_corner = Some(next);
            let late = human.chance(human.late_corners());
            // Only where a wall closes the way straight on: at a junction whose way straight
            // on is open, keeping straight would take the wrong branch.
            let reach = ahead(corner_s) + CORNER_AHEAD_M;
            let closed = self.geometry.cast([pose.x, pose.y], heading_in, reach) < reach;
            self.holding = (late && closed).then_some(heading_in);
            self.squaring = None;
            self.square_ahead =
                (!late && closed && self.square_corners[next].is_some()).then_some(next);
        }
        if let Some(k) = self
            .square_ahead
            .filter(|_| ahead(corner_s) < SQUARE_FROM_M)
        {
            self.square_ahead = None;
            self.squaring = Some(k);
            self.holding = self.square_corners[k].map(|c| c.heading);
        }
        let square = self.squaring.and_then(|k| self.square_corners[k]);
        let turn_at = if square.is_some() {
            SQUARE_WALL_M
        } else {
            LATE_TURN_M
        };
        let wall_ahead = self.geometry.cast([pose.x, pose.y], pose.theta, turn_at);
        let passed = ahead(corner_s) > CORNER_AHEAD_M;
        let level = square.is_some_and(|c| {
            let (sin, cos) = c.heading.sin_cos();
            (pose.x - c.point[0]) * cos + (pose.y - c.point[1]) * sin > SQUARE_PAST_M
        });
        if wall_ahead < turn_at || passed || level {
            self.holding = None;
            self.squaring = None;
        }
        self.holding
    }
}
