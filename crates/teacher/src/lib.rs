//! The scripted teacher: a reproducible stand-in for the person at the joystick (SPEC §5,
//! §9, §10).
//!
//! **It knows nothing of behavior primitives** (no dependency on the behaviors crate): it
//! steers by its pose and the map's geometry, as a person steers by what they see, along its
//! style's circuit of the world's annotations.
//!
//! Styles and routes: left-wall following keeps the left wall at [`LEFT_WALL_M`], right-wall
//! following the right wall at [`RIGHT_WALL_M`] (the "about 1.4 m" and "about 1.7 m",
//! calibrated), centre following the corridor's middle.
//! Left-follow and centre counter-clockwise take the leftmost branch at every junction,
//! right-follow and centre clockwise the rightmost; the circuit that rule traces in the
//! demonstrated sense is the route ([`route`]).
//!
//! The law, each step (dt = 0.1 s): project the pose on the circuit, look
//! [`LOOKAHEAD_M`] ahead along it, measure the walls either side of that point with the
//! map's ray caster, place the target at the style's distance from its wall (holding the last
//! offset across openings and door recesses), and head for the target (pure pursuit). The
//! heading becomes a command through the robot's [`HeadingMap`] — v falls as the turn grows,
//! exactly the form a learned controller commands in, so the learner's inverse map recovers
//! the teacher's heading.
//!
//! Human imperfections ([`Imperfections`], all seeded): a reaction lag (decisions act
//! [`Imperfections::lag_s`] late), smooth command noise, occasional over-correction (the turn
//! exaggerated for a second), a slow drift off the line and back, an inconsistency that
//! re-draws the kept wall distance on every stretch between junctions, and corners noticed
//! late: at some of the corners where its wall is on the outside, the teacher keeps straight
//! on until the wall ahead is [`LATE_WALL_M`] away and then turns hard. That last one matters
//! for learning: a controller from a random start meets a wall ahead closer than a smooth
//! demonstration ever does, and it can only know what to do there if the teacher showed it.
//!
//! In passages narrower than [`CLOSE_WATCH_M`] a wall follower keeps close watch on its wall
//! (see there): it looks ahead only as far as it keeps from its wall, and it squares the
//! corners where its wall is on the outside instead of cutting them.

use rand::{Rng, RngExt};
use rand_distr::{Distribution, StandardNormal};
use robot::{Command, HeadingMap, Percept, Pose, wrap_angle};
use sim::{Decision, Pilot, RobotState};
use std::collections::VecDeque;
use std::fmt;
use std::str::FromStr;
use world::{Annotations, Circuit, Geometry, Sense, TurnRule};

/// Left wall distance aimed at by left-wall following, metres. A calibration (SPEC §10), not
/// evidence: with it the full-lap unfiltered MLW of the clockwise tour lands near the paper's
/// 1.41 m (cutting inside corners pulls the mean below the aim, openings push it above).
pub const LEFT_WALL_M: f64 = 1.3;
/// Right wall distance aimed at by right-wall following, metres: the full-lap MRW of the
/// two right-wall routes then averages near the paper's 1.68 m.
pub const RIGHT_WALL_M: f64 = 1.5;
/// How far ahead along the circuit the teacher aims, metres.
pub const LOOKAHEAD_M: f64 = 1.5;
/// A corner noticed late is turned at when the wall ahead is this close, metres.
pub const LATE_WALL_M: f64 = 1.8;
/// The teacher checks this far ahead (seconds of its command) that it will not touch a wall.
const CLEAR_AHEAD_S: f64 = 1.0;
/// Speed of backing out of a corner the teacher has wedged itself in, m/s.
const REVERSE_SPEED: f64 = 0.1;
/// Headings tried, either side, when the wanted one would touch a wall, degrees apart.
const CLEAR_SEARCH_STEP_DEG: f64 = 5.0;
/// Corners (turns of the route of more than 45°) are noticed, or not, this far ahead, metres.
const CORNER_AHEAD_M: f64 = 3.0;
/// Walls farther than this from the look-ahead point are openings, metres.
const WALL_SEARCH_M: f64 = 3.5;
/// The target stays this far inside the corridor's centre line at most, metres.
const MAX_OFFSET_M: f64 = 1.3;
/// In a corridor narrower than this (metres) a wall follower keeps its wall at most
/// [`NARROW_WALL_SHARE`] of the width away, as a person does: 1.3 m from the left wall of a
/// 1.9 m corridor would be nearer the right one, and of a 3.5 m corridor hardly off its
/// middle. Wider corridors (the office's 4 m) keep the style's distance. (It was 3.2 m: the
/// office at 3.4 and 3.5 m then put the right follower's far wall at the primitives' 2 m
/// range, and its controllers failed; docs/experiment.md, *Corridor widths*.)
const NARROW_CORRIDOR_M: f64 = 3.6;
/// See [`NARROW_CORRIDOR_M`].
const NARROW_WALL_SHARE: f64 = 0.3;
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

/// A demonstrated driving style.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Style {
    /// Follow the left wall, take left turns.
    Left,
    /// Follow the right wall, take right turns.
    Right,
    /// Keep to the corridor's centre; turn right when clockwise, left when not.
    Centre,
}

impl Style {
    /// All three, in the order the paper lists them.
    pub const ALL: [Style; 3] = [Style::Right, Style::Left, Style::Centre];

    /// The lower-case name used on the command line and in file names.
    pub fn name(self) -> &'static str {
        match self {
            Style::Left => "left",
            Style::Right => "right",
            Style::Centre => "centre",
        }
    }

    /// The branch this style takes at every junction when going round in `sense`.
    pub fn turn_rule(self, sense: Sense) -> TurnRule {
        match (self, sense) {
            (Style::Left, _) | (Style::Centre, Sense::Ccw) => TurnRule::Leftmost,
            (Style::Right, _) | (Style::Centre, Sense::Cw) => TurnRule::Rightmost,
        }
    }
}

impl fmt::Display for Style {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A style name that is not one of `left`, `right`, `centre`.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown style {0:?}: expected left, right or centre")]
pub struct UnknownStyle(String);

impl FromStr for Style {
    type Err = UnknownStyle;
    fn from_str(s: &str) -> Result<Style, UnknownStyle> {
        match s.to_ascii_lowercase().as_str() {
            "left" => Ok(Style::Left),
            "right" => Ok(Style::Right),
            "centre" | "center" => Ok(Style::Centre),
            _ => Err(UnknownStyle(s.to_string())),
        }
    }
}

/// Why a teacher cannot be made.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum TeacherError {
    /// The world's annotations have no circuit for this style and sense.
    #[error(
        "the world has no circuit traced by the {rule:?} rule going {sense:?}: the {style} style has no route here"
    )]
    NoRoute {
        /// The style.
        style: Style,
        /// Its turn rule.
        rule: TurnRule,
        /// The sense asked for.
        sense: Sense,
    },
}

/// The circuit `style` drives going round in `sense`: the building's tour when the style's
/// rule traces it, else the longest circuit that rule traces in that sense.
pub fn route(
    annotations: &Annotations,
    style: Style,
    sense: Sense,
) -> Result<&Circuit, TeacherError> {
    let rule = style.turn_rule(sense);
    let candidates = annotations
        .circuits
        .iter()
        .filter(|c| c.rule == rule && c.sense == sense);
    candidates
        .clone()
        .find(|c| c.tour)
        .or_else(|| candidates.max_by(|a, b| a.length().total_cmp(&b.length())))
        .ok_or(TeacherError::NoRoute { style, rule, sense })
}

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

/// How human the teacher drives. [`Imperfections::none`] drives the ideal line.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Imperfections {
    /// Reaction lag, seconds (rounded to steps).
    pub lag_s: f64,
    /// Standard deviation of the heading noise, degrees (smooth: correlated over ~0.5 s).
    pub noise_deg: f64,
    /// Over-corrections per minute: for a second the turn is exaggerated.
    pub overcorrections_per_min: f64,
    /// How much an over-correction exaggerates the turn (1 = not at all).
    pub overcorrection_gain: f64,
    /// Standard deviation of the slow drift off the line, metres (correlated over ~8 s).
    pub drift_m: f64,
    /// 0 = the same wall distance everywhere; 1 = re-drawn on every stretch between junctions
    /// with a standard deviation of 0.3 m, and noise 1.5× stronger.
    pub inconsistency: f64,
    /// Share of corners noticed late: the teacher keeps straight on until the wall ahead is
    /// [`LATE_WALL_M`] away, then turns hard (so the demonstration shows what to do close to a
    /// wall ahead, where a learned controller that turns a little late will find itself).
    pub late_corners: f64,
}

impl Imperfections {
    /// A perfect driver.
    pub fn none() -> Imperfections {
        Imperfections {
            lag_s: 0.0,
            noise_deg: 0.0,
            overcorrections_per_min: 0.0,
            overcorrection_gain: 1.0,
            drift_m: 0.0,
            inconsistency: 0.0,
            late_corners: 0.0,
        }
    }
}

impl Default for Imperfections {
    /// A careful person: 0.2 s lag, 3° noise, two over-corrections a minute, 0.25 m drift,
    /// some inconsistency, one corner in two noticed late.
    fn default() -> Imperfections {
        Imperfections {
            lag_s: 0.2,
            noise_deg: 3.0,
            overcorrections_per_min: 2.0,
            overcorrection_gain: 1.8,
            drift_m: 0.25,
            inconsistency: 0.3,
            late_corners: 0.5,
        }
    }
}

/// Who the teacher is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TeacherConfig {
    /// The style shown.
    pub style: Style,
    /// The sense it goes round in.
    pub sense: Sense,
    /// How human it drives.
    pub imperfections: Imperfections,
    /// Heading → command (the robot's, as a learned controller uses it).
    pub heading_map: HeadingMap,
    /// Seconds per step.
    pub dt: f64,
    /// The robot's footprint (the teacher does not drive it into a wall).
    pub body: robot::Body,
}

impl TeacherConfig {
    /// A teacher of `style` going round `sense` for the robot of `params` (its heading map
    /// and step).
    pub fn new(
        style: Style,
        sense: Sense,
        imperfections: Imperfections,
        params: &sim::RobotParams,
    ) -> TeacherConfig {
        TeacherConfig {
            style,
            sense,
            imperfections,
            heading_map: HeadingMap::for_limits(&params.limits),
            dt: params.dt,
            body: params.body,
        }
    }
}

/// What the teacher sees of a robot driven by someone else ([`Teacher::watch`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Watch {
    /// Distance from the line the teacher would drive, metres.
    pub off_line_m: f64,
    /// Angle between the robot's heading and the one the teacher would take, radians (≥ 0).
    pub heading_error_rad: f64,
    /// Whether the robot faces against the route's sense.
    pub wrong_way: bool,
    /// The wall straight ahead, metres ([`WALL_SEARCH_M`] when none is that near).
    pub wall_ahead_m: f64,
    /// The nearest wall in any direction from the robot's centre, metres.
    pub clearance_m: f64,
}

/// When the teacher, watching a learned controller drive, takes over and when it hands
/// back: what a person at the joystick would see, never the judge's verdict.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TakeoverRule {
    /// Takes over when the robot is this far off its line, metres.
    pub off_line_m: f64,
    /// … or its heading this far off, degrees.
    pub heading_deg: f64,
    /// … or a wall this near straight ahead, metres.
    pub wall_ahead_m: f64,
    /// … or a wall this near the robot's centre in any direction, metres.
    pub near_wall_m: f64,
    /// Hands back only when the robot is within this share of each of those limits …
    pub back_on_line_share: f64,
    /// … and has been for this long, seconds (and never before this long a takeover).
    pub settle_s: f64,
}

impl Default for TakeoverRule {
    /// A person who lets the robot wander a little: a metre off the line (the corridor's
    /// quarter, the style plainly lost), 60° off the heading (turning away, not wobbling: the
    /// teacher's own noise and over-corrections stay far below), a wall within 0.6 m straight
    /// ahead (closer than the robot's length plus a stopping margin at 0.5 m/s), or a wall
    /// within 0.45 m of its centre (0.15 m from scraping it with a corner: the Pioneer's
    /// half-diagonal is 0.30 m). Hands back within a third of each limit (and 0.2 m clear of
    /// the near-wall one, which a narrow corridor would never let a third of), held 1.5 s.
    fn default() -> TakeoverRule {
        TakeoverRule {
            off_line_m: 1.0,
            heading_deg: 60.0,
            wall_ahead_m: 0.6,
            near_wall_m: 0.45,
            back_on_line_share: 1.0 / 3.0,
            settle_s: 1.5,
        }
    }
}

impl TakeoverRule {
    /// Whether what the teacher sees calls for it to take over (a robot that cannot move,
    /// `stalled`, always does).
    pub fn takes_over(&self, watch: &Watch, stalled: bool) -> bool {
        stalled
            || watch.wrong_way
            || watch.off_line_m > self.off_line_m
            || watch.heading_error_rad > self.heading_deg.to_radians()
            || watch.wall_ahead_m < self.wall_ahead_m
            || watch.clearance_m < self.near_wall_m
    }

    /// Whether the robot is back on the teacher's line, well within every limit.
    pub fn back_on_line(&self, watch: &Watch) -> bool {
        let k = self.back_on_line_share;
        !watch.wrong_way
            && watch.off_line_m < k * self.off_line_m
            && watch.heading_error_rad < k * self.heading_deg.to_radians()
            && watch.wall_ahead_m > self.wall_ahead_m / k
            && watch.clearance_m > self.near_wall_m + 0.2
    }
}

/// The scripted teacher, driving one style along one circuit.
#[derive(Debug, Clone)]
pub struct Teacher<'g, R> {
    geometry: &'g Geometry,
    circuit: Circuit,
    style: Style,
    heading_map: HeadingMap,
    imperfections: Imperfections,
    dt: f64,
    body: robot::Body,
    /// Its randomness, owned by the caller's seed.
    rng: R,
    /// Headings decided but not yet acted on (the reaction lag).
    pending: VecDeque<f64>,
    /// The smooth heading noise, radians.
    noise: f64,
    /// The drift off the line, metres (positive = left).
    drift: f64,
    /// Seconds of over-correction left.
    overcorrecting: f64,
    /// The wall distance bias of this stretch, metres.
    bias: f64,
    /// Whether the teacher was inside a junction region at the last step.
    in_junction: bool,
    /// The last lateral offset of the target from the centre line, metres.
    offset: Option<f64>,
    junctions: Vec<([f64; 2], f64)>,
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

impl<'g, R: Rng> Teacher<'g, R> {
    /// A teacher in a world with `geometry` and `annotations`, drawing its imperfections
    /// from `rng`.
    pub fn new(
        geometry: &'g Geometry,
        annotations: &Annotations,
        config: &TeacherConfig,
        rng: R,
    ) -> Result<Teacher<'g, R>, TeacherError> {
        let circuit = route(annotations, config.style, config.sense)?.clone();
        let imperfections = config.imperfections;
        let lag = (imperfections.lag_s / config.dt).round().max(0.0) as usize;
        let corners = corners(&circuit, config.style);
        Ok(Teacher {
            geometry,
            style: config.style,
            heading_map: config.heading_map,
            imperfections,
            dt: config.dt,
            body: config.body,
            rng,
            pending: VecDeque::from(vec![0.0; lag]),
            noise: 0.0,
            drift: 0.0,
            overcorrecting: 0.0,
            bias: 0.0,
            in_junction: false,
            offset: None,
            junctions: annotations
                .junctions
                .iter()
                .map(|j| (j.centre, j.radius))
                .collect(),
            square_corners: square_corners(geometry, &circuit, config.style, &corners),
            corners,
            circuit,
            decided_corner: None,
            holding: None,
            square_ahead: None,
            squaring: None,
        })
    }

    /// The circuit it drives.
    pub fn circuit(&self) -> &Circuit {
        &self.circuit
    }

    /// A start on the route: the middle of its longest straight, heading along it.
    pub fn start_pose(&self) -> Pose {
        let mut s = 0.0;
        let mut best = (0.0, 0.0);
        for (a, b) in self.circuit.segments() {
            let len = (b[0] - a[0]).hypot(b[1] - a[1]);
            if len > best.1 {
                best = (s + len / 2.0, len);
            }
            s += len;
        }
        let (p, heading) = self.circuit.point_at(best.0);
        Pose::new(p[0], p[1], heading)
    }

    fn gaussian(&mut self) -> f64 {
        StandardNormal.sample(&mut self.rng)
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
    fn style_offset(&self, walls: Walls) -> Option<f64> {
        let Walls { left, right } = walls;
        let width = walls.width();
        let keep = |d: f64| {
            let kept = d + self.bias;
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
    /// narrow passage, the shorter [`Teacher::lookahead`]) from the robot, searched along the
    /// circuit from the robot's projection: on the inside of a corner the style's line is
    /// shorter than the centre line, and a target too close makes pure pursuit circle round it.
    pub fn ideal_heading(&mut self, pose: &Pose) -> f64 {
        let (s, _) = self.circuit.project([pose.x, pose.y]);
        let (c, heading) = self.circuit.point_at(s + LOOKAHEAD_M);
        let walls = Walls::across(self.geometry, c, heading);
        let o = self.style_offset(walls).or(self.offset).unwrap_or(0.0);
        // Low-pass: a person does not jump to a new line at once.
        let last = self.offset.unwrap_or(o);
        self.offset = Some(last + 0.3 * (o - last));
        let lookahead = self.lookahead(walls);
        self.aim(pose, s, self.offset.unwrap_or(0.0) + self.drift, lookahead)
    }

    /// The heading (robot frame, radians) toward the target on the line `offset` metres left
    /// of the circuit, from `pose` projected at arc length `s`, aiming `lookahead` ahead (see
    /// [`Teacher::ideal_heading`]).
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
    pub fn watch(&self, pose: &Pose) -> Watch {
        let (s, _) = self.circuit.project([pose.x, pose.y]);
        let (c, heading) = self.circuit.point_at(s);
        let (sin, cos) = heading.sin_cos();
        let lateral = -(pose.x - c[0]) * sin + (pose.y - c[1]) * cos;
        let walls = Walls::across(self.geometry, c, heading);
        let line = self.style_offset(walls).or(self.offset).unwrap_or(0.0);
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

    /// Advances the human imperfections by one step.
    fn update_imperfections(&mut self, pose: &Pose) {
        let imp = self.imperfections;
        let dt = self.dt;
        let scale = 1.0 + 0.5 * imp.inconsistency;
        // Heading noise: AR(1) with a 0.5 s correlation time.
        let a = (-dt / 0.5f64).exp();
        let sigma = imp.noise_deg.to_radians() * scale;
        self.noise = a * self.noise + sigma * (1.0 - a * a).sqrt() * self.gaussian();
        // Drift: Ornstein–Uhlenbeck with an 8 s correlation time.
        let b = (-dt / 8.0f64).exp();
        self.drift = b * self.drift + imp.drift_m * (1.0 - b * b).sqrt() * self.gaussian();
        // Over-correction episodes.
        self.overcorrecting = (self.overcorrecting - dt).max(0.0);
        if self.overcorrecting == 0.0
            && self.rng.random::<f64>() < imp.overcorrections_per_min * dt / 60.0
        {
            self.overcorrecting = 1.0;
        }
        // Inconsistency: a new wall distance on leaving each junction.
        let inside = self
            .junctions
            .iter()
            .any(|(c, r)| (pose.x - c[0]).hypot(pose.y - c[1]) < *r);
        if self.in_junction && !inside {
            self.bias = 0.3 * imp.inconsistency * self.gaussian();
        }
        self.in_junction = inside;
    }

    /// A late or a squared corner: on nearing a corner, decides whether it is noticed late;
    /// while one is, the heading to keep (world frame), until the wall ahead is near or the
    /// corner passed. A corner noticed in time that a wall follower squares
    /// ([`CLOSE_WATCH_M`]) is held the same way from nearer and released sooner.
    fn held_corner(&mut self, pose: &Pose) -> Option<f64> {
        let length = self.circuit.length();
        let (s, _) = self.circuit.project([pose.x, pose.y]);
        let ahead = |c: f64| (c - s).rem_euclid(length);
        let next = (0..self.corners.len())
            .min_by(|&a, &b| ahead(self.corners[a].0).total_cmp(&ahead(self.corners[b].0)))?;
        let (corner_s, heading_in) = self.corners[next];
        if ahead(corner_s) < CORNER_AHEAD_M && self.decided_corner != Some(next) {
            self.decided_corner = Some(next);
            let late = self.rng.random::<f64>() < self.imperfections.late_corners;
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
            LATE_WALL_M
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

    /// The command at `pose`.
    pub fn command(&mut self, pose: &Pose) -> Command {
        self.update_imperfections(pose);
        let mut heading = match self.held_corner(pose) {
            Some(kept) => wrap_angle(kept - pose.theta),
            None => self.ideal_heading(pose),
        };
        if self.overcorrecting > 0.0 {
            heading *= self.imperfections.overcorrection_gain;
        }
        heading += self.noise;
        self.pending.push_back(heading);
        let acted = self.pending.pop_front().unwrap_or(heading);
        self.unblocked(pose, acted)
    }

    /// The command for `heading`, or, when the next [`CLEAR_AHEAD_S`] of it would touch a
    /// wall, for the nearest heading within 90° that does not (a person steers round the
    /// corner of a narrow door rather than into it); where none does, the same over a half
    /// and a quarter of that time (creeping past a tight spot); turning on the spot toward
    /// the side with more room when even that fails.
    fn unblocked(&self, pose: &Pose, heading: f64) -> Command {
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
        // Wedged: turn on the spot toward the side with more room, else the other way, else
        // back off slowly (as a person reverses out of a corner), else wait.
        let room = |side: f64| self.geometry.cast([pose.x, pose.y], pose.theta + side, 8.0);
        let side = if room(std::f64::consts::FRAC_PI_2) >= room(-std::f64::consts::FRAC_PI_2) {
            1.0
        } else {
            -1.0
        };
        let turn = |sign: f64| self.heading_map.command(sign * std::f64::consts::FRAC_PI_2);
        let back = Command {
            v: -REVERSE_SPEED,
            omega: 0.0,
        };
        [turn(side), turn(-side), back]
            .into_iter()
            .find(|&c| self.clear(pose, c, 0.25 * CLEAR_AHEAD_S))
            .unwrap_or(Command { v: 0.0, omega: 0.0 })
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

impl<R: Rng> Pilot for Teacher<'_, R> {
    fn decide(&mut self, _percept: &Percept, state: &RobotState) -> Decision {
        Decision {
            command: self.command(&state.pose),
            ..Decision::default()
        }
    }
}
