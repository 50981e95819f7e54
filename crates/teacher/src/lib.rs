//! The scripted teacher: a reproducible stand-in for the person at the joystick (SPEC §5,
//! §9, §10).
//!
//! **It knows nothing of behavior primitives** (no dependency on the behaviors crate): it
//! steers by its pose and the map's geometry, as a person steers by what they see. It drives
//! one of two ways, as its route was made:
//!
//! - on a route a follower traced (a map annotated from its free space: [`Circuit::traced_by`])
//!   it drives as that style's [`Follower`] does, by what it sees all round it ([`follow`]),
//!   turning where its sight shows the turn: it keeps to one side's boundary, takes every
//!   opening on that side wide enough to drive ([`follow::PASSAGE_MIN_M`]) and passes narrower
//!   ones (doors), turns away from a wall ahead, and comes back round a dead end ([`sight`]);
//! - on a circuit of the corridor graph (the built-in office's) it pursues its style's line
//!   along the circuit, as it always has, so that the paper's experiment keeps its
//!   demonstrations ([`pursuit`]).
//!
//! Styles: left-wall following keeps the left wall at [`LEFT_WALL_M`], right-wall following
//! the right one at [`RIGHT_WALL_M`] (the "about 1.4 m" and "about 1.7 m",
//! calibrated); in a passage narrower than [`NARROW_CORRIDOR_M`] a wall follower keeps at
//! most [`NARROW_WALL_SHARE`] of its width from its wall, as a person does. Centre following
//! keeps to the middle. Left-follow and centre counter-clockwise take the leftmost branch at
//! every junction, right-follow and centre clockwise the rightmost ([`route`]).
//!
//! The heading becomes a command through the robot's [`HeadingMap`] — v falls as the turn
//! grows, exactly the form a learned controller commands in, so the learner's inverse map
//! recovers the teacher's heading.
//!
//! Human imperfections ([`Imperfections`], all seeded, `human`): a reaction lag, smooth
//! command noise, occasional over-correction (the turn exaggerated for a second), a slow
//! drift off the line and back, an inconsistency that re-draws the kept wall distance on
//! every stretch between junctions, and corners noticed late: the teacher keeps straight on
//! toward a wall ahead and then turns hard ([`pursuit::LATE_TURN_M`], [`sight::LATE_WALL_M`]).
//! That last one matters for learning: a controller from a random start meets a wall ahead
//! closer than a smooth demonstration ever does, and it can only know what to do there if
//! the teacher showed it.

pub mod follow;
mod follower;
mod human;
pub mod perturb;
pub mod pursuit;
pub mod sight;

pub use follower::Follower;
pub use perturb::Recoveries;
pub use pursuit::CLOSE_WATCH_M;

use human::Human;
use perturb::Perturber;
use pursuit::Pursuit;
use rand::Rng;
use robot::{Command, HeadingMap, Percept, Pose};
use sight::Sight;
use sim::{Decision, Pilot, RobotState};
use std::fmt;
use std::str::FromStr;
use world::{Annotations, Circuit, Geometry, Sense, TurnRule};

/// Left wall distance kept by left-wall following, metres. A calibration (SPEC §10), not
/// evidence: with it the full-lap unfiltered MLW of the clockwise tour lands near the paper's
/// 1.41 m (openings push the mean above the distance kept).
pub const LEFT_WALL_M: f64 = 1.3;
/// Right wall distance kept by right-wall following, metres: the full-lap MRW of the two
/// right-wall routes then averages near the paper's 1.68 m.
pub const RIGHT_WALL_M: f64 = 1.5;
/// Walls farther than this straight ahead are not near ([`Watch::wall_ahead_m`]), metres.
pub(crate) const WALL_SEARCH_M: f64 = 3.5;
/// In a passage narrower than this (metres) a wall follower keeps its wall at most
/// [`NARROW_WALL_SHARE`] of the width away, as a person does: 1.3 m from the left wall of a
/// 1.9 m corridor would be nearer the right one, and of a 3.5 m corridor hardly off its
/// middle. Wider passages (the office's 4 m) keep the style's distance. (It was 3.2 m: the
/// office at 3.4 and 3.5 m then put the right follower's far wall at the primitives' 2 m
/// range, and its controllers failed; docs/experiment.md, *Corridor widths*.)
pub const NARROW_CORRIDOR_M: f64 = 3.6;
/// See [`NARROW_CORRIDOR_M`].
pub const NARROW_WALL_SHARE: f64 = 0.3;
/// The closest a follower keeps to a boundary, metres: the body's half-width (0.2 m) and
/// room for its wobble.
pub const MIN_KEEP_M: f64 = 0.45;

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

/// A loop a follower drove is preferred as a route once it is this long, metres: from any
/// start on it a follower comes back to it, where on an open route a start past a branch
/// point can take the follower elsewhere; a shorter loop (round a pillar or a counter) shows
/// little of a building.
pub const MIN_LOOP_ROUTE_M: f64 = 40.0;

/// The circuit `style` drives going round in `sense`: of those its own follower drove (a
/// circuit [`Circuit::traced_by`] the style), the longest loop of at least
/// [`MIN_LOOP_ROUTE_M`], else the longest of any; else the building's tour when the style's
/// rule traces it on the corridor graph, else the longest circuit that rule traces in that
/// sense.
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
    let longest = |a: &&Circuit, b: &&Circuit| a.length().total_cmp(&b.length());
    let own = candidates
        .clone()
        .filter(|c| c.traced_by.as_deref() == Some(style.name()));
    let graph = candidates.filter(|c| c.traced_by.is_none());
    own.clone()
        .filter(|c| !c.open && c.length() >= MIN_LOOP_ROUTE_M)
        .max_by(longest)
        .or_else(|| own.max_by(longest))
        .or_else(|| graph.clone().find(|c| c.tour))
        .or_else(|| graph.max_by(longest))
        .ok_or(TeacherError::NoRoute { style, rule, sense })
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
    /// Share of corners (walls ahead) noticed late: the teacher keeps straight on until the
    /// wall ahead is near ([`pursuit::LATE_TURN_M`], [`sight::LATE_WALL_M`]), then turns hard
    /// (so the demonstration shows what to do close to a wall ahead, where a learned
    /// controller that turns a little late will find itself).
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
    /// some inconsistency, one wall ahead in two noticed late.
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
    /// The wall straight ahead, metres (3.5 when none is that near).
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

/// How the teacher drives: by its route, or by what it sees.
#[derive(Debug, Clone)]
enum Law<'g> {
    /// Pursuing the corridor graph's circuit ([`pursuit`]).
    Pursuit(Box<Pursuit<'g>>),
    /// As its style's follower, on a route a follower traced ([`sight`]).
    Sight(Sight<'g>),
}

/// The scripted teacher: one style, started on one route, with a person's imperfections. On
/// a route a follower traced ([`Circuit::traced_by`]: a map annotated from its free space)
/// it drives as that follower does, by what it sees ([`sight`]); on a circuit of the
/// corridor graph (the built-in office's) it pursues the circuit, as it always has
/// ([`pursuit`]), so the paper's experiment keeps its demonstrations.
#[derive(Debug, Clone)]
pub struct Teacher<'g, R> {
    circuit: Circuit,
    law: Law<'g>,
    human: Human<R>,
    style: Style,
    dt: f64,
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
        let law = if circuit.traced_by.is_some() {
            Law::Sight(Sight::new(geometry, config))
        } else {
            Law::Pursuit(Box::new(Pursuit::new(geometry, circuit.clone(), config)))
        };
        Ok(Teacher {
            circuit,
            law,
            human: Human::new(config, annotations, rng),
            style: config.style,
            dt: config.dt,
        })
    }

    /// The same teacher, its drive perturbed in short episodes at `recoveries`' rate, drawn
    /// from `rng`, so that the demonstration shows it recovering ([`perturb`]: DART). The
    /// episodes are marked in the events of its decisions ([`Pilot::decide`]).
    pub fn with_recoveries(mut self, recoveries: Recoveries, rng: R) -> Teacher<'g, R> {
        if recoveries.per_min > 0.0 {
            let perturber = Perturber::new(recoveries, self.style, self.dt, rng);
            self.human.perturbed_by(perturber);
        }
        self
    }

    /// What its perturbations have come to so far: the episodes started and the steps driven
    /// in them (none without [`Teacher::with_recoveries`]).
    pub fn perturbations_shown(&self) -> perturb::Shown {
        self.human.perturbations_shown()
    }

    /// The circuit it starts on.
    pub fn circuit(&self) -> &Circuit {
        &self.circuit
    }

    /// A start on the route: the start of an open route, else the middle of its longest
    /// straight, heading along it.
    pub fn start_pose(&self) -> Pose {
        if self.circuit.open {
            let (p, heading) = self.circuit.point_at(0.0);
            return Pose::new(p[0], p[1], heading);
        }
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

    /// What the teacher sees of a robot at `pose` that someone else drives: how far it is off
    /// the teacher's line, how far its heading is off the one the teacher would take, and how
    /// near the wall ahead is. It changes nothing (the teacher's imperfections are not in it).
    pub fn watch(&self, pose: &Pose) -> Watch {
        let bias = self.human.bias();
        match &self.law {
            Law::Pursuit(law) => law.watch(pose, bias),
            Law::Sight(law) => law.watch(pose, &self.circuit, bias),
        }
    }

    /// The command at `pose`.
    pub fn command(&mut self, pose: &Pose) -> Command {
        match &mut self.law {
            Law::Pursuit(law) => law.command(pose, &mut self.human),
            Law::Sight(law) => law.command(pose, &mut self.human),
        }
    }
}

impl<R: Rng> Pilot for Teacher<'_, R> {
    fn decide(&mut self, percept: &Percept, state: &RobotState) -> Decision {
        let perturbation = self
            .human
            .perturber()
            .and_then(|p| p.step(percept, state.time));
        Decision {
            command: self.command(&state.pose),
            events: perturbation.into_iter().collect(),
            ..Decision::default()
        }
    }
}
