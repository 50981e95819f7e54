//! Goals: the predicates that end a node of the behavior network (SPEC §7).
//!
//! Window half-widths are in degrees (`half_width_deg`), as in the controller file, so that
//! a file reads back exactly as written. Sensed goals read the front readings by angle
//! window (angles wrapped to (−180°, 180°]):
//! - `Opening { side, range, half_width_deg }`: every reading within `half_width` of ±90° reads
//!   beyond `range` (a run of far beams beside the robot), and there is at least one.
//!   Defaults: range [`OPENING_RANGE`] = 4 m (beyond the far wall of a 4 m corridor),
//!   half-width [`OPENING_HALF_WIDTH_DEG`] = 10°.
//! - `FrontBlocked { distance, half_width_deg }`: some reading within `half_width` of 0° is
//!   nearer than `distance`. Defaults [`FRONT_BLOCKED_DISTANCE`] = 1 m,
//!   [`FRONT_HALF_WIDTH_DEG`] = 15°.
//! - `CorridorEnd { range, half_width_deg }`: openings on both sides at once (the side walls end:
//!   a crossing, a T junction, a hall). Defaults as for `Opening`.
//! - `Junction { in_sight, range, half_width_deg, distance }`: with `in_sight`, an opening on
//!   either side, or the front blocked within `distance` (window [`FRONT_HALF_WIDTH_DEG`]): a
//!   junction, a corner or a door, where a corridor's weights do not fit; without, none of
//!   these. The two are the goals of a sensed network's two nodes, corridor and junction,
//!   taken in turn (issue 29's sensed goals); in a file, `junction_in_sight` and
//!   `junction_out_of_sight`. Defaults as for `Opening` and `FrontBlocked`.
//!
//! Context goals need the caller (in simulation):
//! - `RegionReached { x, y, radius }`: the pose is within `radius` metres of (x, y), world
//!   frame; never met without a pose.
//! - `TimeElapsed { seconds }`: the node has been active for at least `seconds`.

use crate::json::{number, text};
use crate::primitive::Side;
use robot::{Percept, Pose, Reading};
use std::f64::consts::FRAC_PI_2;
use std::fmt::Write;

/// Default `range` of opening goals, metres.
pub const OPENING_RANGE: f64 = 4.0;
/// Default `half_width` of opening goals, degrees.
pub const OPENING_HALF_WIDTH_DEG: f64 = 10.0;
/// Default `distance` of the front-blocked goal, metres.
pub const FRONT_BLOCKED_DISTANCE: f64 = 1.0;
/// Default `half_width` of the front-blocked goal, degrees.
pub const FRONT_HALF_WIDTH_DEG: f64 = 15.0;

/// Slack on window edges, radians: beam angles are computed in floating point.
const WINDOW_SLACK: f64 = 1e-9;

/// A goal that ends a node when met (see the module header).
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum Goal {
    /// A run of far readings around +90° (left) or −90° (right).
    Opening {
        /// Which side.
        side: Side,
        /// Readings must exceed this, metres.
        range: f64,
        /// Window half-width, degrees.
        half_width_deg: f64,
    },
    /// Something close ahead.
    FrontBlocked {
        /// Some reading must be below this, metres.
        distance: f64,
        /// Window half-width around 0°, degrees.
        half_width_deg: f64,
    },
    /// Openings on both sides at once.
    CorridorEnd {
        /// Readings must exceed this, metres.
        range: f64,
        /// Window half-width around ±90°, degrees.
        half_width_deg: f64,
    },
    /// A junction in sight (an opening on either side, or something close ahead), or, when
    /// not `in_sight`, out of sight (none of these).
    Junction {
        /// Whether the goal is the junction coming into sight or going out of it.
        in_sight: bool,
        /// An opening's readings must exceed this, metres.
        range: f64,
        /// An opening's window half-width around ±90°, degrees.
        half_width_deg: f64,
        /// Some reading ahead must be below this, metres, for a blocked front.
        distance: f64,
    },
    /// A circle of the map reached.
    RegionReached {
        /// Centre x, metres, world frame.
        x: f64,
        /// Centre y, metres, world frame.
        y: f64,
        /// Radius, metres.
        radius: f64,
    },
    /// Time spent in the node.
    TimeElapsed {
        /// Seconds.
        seconds: f64,
    },
}

impl Goal {
    /// The goal of the mirror image: an opening's side swapped; the others are symmetric or,
    /// for a region, in the world's frame (whose mirror axis the goal does not know).
    pub fn mirrored(self) -> Goal {
        match self {
            Goal::Opening {
                side,
                range,
                half_width_deg,
            } => Goal::Opening {
                side: side.mirrored(),
                range,
                half_width_deg,
            },
            other => other,
        }
    }

    /// An opening on `side` with the default range and window.
    pub fn opening(side: Side) -> Goal {
        Goal::Opening {
            side,
            range: OPENING_RANGE,
            half_width_deg: OPENING_HALF_WIDTH_DEG,
        }
    }

    /// Front blocked with the default distance and window.
    pub fn front_blocked() -> Goal {
        Goal::FrontBlocked {
            distance: FRONT_BLOCKED_DISTANCE,
            half_width_deg: FRONT_HALF_WIDTH_DEG,
        }
    }

    /// A junction in sight (`in_sight`) or out of sight, with the default ranges and windows:
    /// the goal of a sensed network's corridor node, or of its junction node.
    pub fn junction(in_sight: bool) -> Goal {
        Goal::Junction {
            in_sight,
            range: OPENING_RANGE,
            half_width_deg: OPENING_HALF_WIDTH_DEG,
            distance: FRONT_BLOCKED_DISTANCE,
        }
    }

    /// Corridor end with the default range and window.
    pub fn corridor_end() -> Goal {
        Goal::CorridorEnd {
            range: OPENING_RANGE,
            half_width_deg: OPENING_HALF_WIDTH_DEG,
        }
    }

    /// The goal as JSON, in the form of a controller file's `goal` object (read back by
    /// [`parse_goal`](crate::parse_goal)).
    pub fn to_json(&self) -> String {
        goal_json(self)
    }

    /// Whether the goal is met, given what the robot senses, its pose if known, and how
    /// long its node has been active.
    pub fn is_met(&self, percept: &Percept, pose: Option<Pose>, seconds_in_node: f64) -> bool {
        let readings = &percept.front.readings;
        match *self {
            Goal::Opening {
                side,
                range,
                half_width_deg,
            } => opening(readings, side, range, half_width_deg.to_radians()),
            Goal::FrontBlocked {
                distance,
                half_width_deg,
            } => {
                window(readings, 0.0, half_width_deg.to_radians()).any(|r| r >= 0.0 && r < distance)
            }
            Goal::CorridorEnd {
                range,
                half_width_deg,
            } => {
                let half_width = half_width_deg.to_radians();
                opening(readings, Side::Left, range, half_width)
                    && opening(readings, Side::Right, range, half_width)
            }
            Goal::Junction {
                in_sight,
                range,
                half_width_deg,
                distance,
            } => junction_in_sight(readings, range, half_width_deg, distance) == in_sight,
            Goal::RegionReached { x, y, radius } => pose.is_some_and(|p| {
                let (dx, dy) = (p.x - x, p.y - y);
                dx * dx + dy * dy <= radius * radius
            }),
            Goal::TimeElapsed { seconds } => seconds_in_node >= seconds,
        }
    }
}

/// A goal as a node's `goal` object is written.
pub(crate) fn goal_json(goal: &Goal) -> String {
    let (kind, params): (&str, Vec<(&str, f64)>) = match *goal {
        Goal::Opening {
            side,
            range,
            half_width_deg,
        } => (
            match side {
                Side::Left => "opening_left",
                Side::Right => "opening_right",
            },
            vec![("range_m", range), ("half_width_deg", half_width_deg)],
        ),
        Goal::CorridorEnd {
            range,
            half_width_deg,
        } => (
            "corridor_end",
            vec![("range_m", range), ("half_width_deg", half_width_deg)],
        ),
        Goal::FrontBlocked {
            distance,
            half_width_deg,
        } => (
            "front_blocked",
            vec![("distance_m", distance), ("half_width_deg", half_width_deg)],
        ),
        Goal::Junction {
            in_sight,
            range,
            half_width_deg,
            distance,
        } => (
            if in_sight {
                "junction_in_sight"
            } else {
                "junction_out_of_sight"
            },
            vec![
                ("range_m", range),
                ("half_width_deg", half_width_deg),
                ("distance_m", distance),
            ],
        ),
        Goal::RegionReached { x, y, radius } => {
            ("region", vec![("x_m", x), ("y_m", y), ("radius_m", radius)])
        }
        Goal::TimeElapsed { seconds } => ("time", vec![("seconds", seconds)]),
    };
    let mut json = format!("{{\"kind\": {}", text(kind));
    for (key, value) in params {
        let _ = write!(json, ", {}: {}", text(key), number(value));
    }
    json.push('}');
    json
}

/// A goal parameter out of its range.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("{value} is out of range ({requirement})")]
#[non_exhaustive]
pub struct InvalidGoal {
    /// The parameter, named as in the controller file (e.g. `"range_m"`).
    pub field: &'static str,
    /// Its value.
    pub value: f64,
    /// What it must satisfy.
    pub requirement: &'static str,
}

impl Goal {
    /// Checks every parameter: distances positive, half-widths in (0°, 180°], coordinates
    /// finite, durations non-negative.
    pub fn check(&self) -> Result<(), InvalidGoal> {
        const POSITIVE: &str = "a positive number of metres";
        const HALF_WIDTH: &str = "degrees, above 0 and at most 180";
        let positive = |v: f64| v.is_finite() && v > 0.0;
        let half_width = |v: f64| v > 0.0 && v <= 180.0;
        let checks: &[(&'static str, f64, bool, &'static str)] = match *self {
            Goal::Opening {
                range,
                half_width_deg,
                ..
            }
            | Goal::CorridorEnd {
                range,
                half_width_deg,
            } => &[
                ("range_m", range, positive(range), POSITIVE),
                (
                    "half_width_deg",
                    half_width_deg,
                    half_width(half_width_deg),
                    HALF_WIDTH,
                ),
            ],
            Goal::FrontBlocked {
                distance,
                half_width_deg,
            } => &[
                ("distance_m", distance, positive(distance), POSITIVE),
                (
                    "half_width_deg",
                    half_width_deg,
                    half_width(half_width_deg),
                    HALF_WIDTH,
                ),
            ],
            Goal::Junction {
                range,
                half_width_deg,
                distance,
                ..
            } => &[
                ("range_m", range, positive(range), POSITIVE),
                (
                    "half_width_deg",
                    half_width_deg,
                    half_width(half_width_deg),
                    HALF_WIDTH,
                ),
                ("distance_m", distance, positive(distance), POSITIVE),
            ],
            Goal::RegionReached { x, y, radius } => &[
                ("x_m", x, x.is_finite(), "a finite number of metres"),
                ("y_m", y, y.is_finite(), "a finite number of metres"),
                ("radius_m", radius, positive(radius), POSITIVE),
            ],
            Goal::TimeElapsed { seconds } => &[(
                "seconds",
                seconds,
                seconds.is_finite() && seconds >= 0.0,
                "a non-negative number of seconds",
            )],
        };
        match checks.iter().find(|check| !check.2) {
            Some(&(field, value, _, requirement)) => Err(InvalidGoal {
                field,
                value,
                requirement,
            }),
            None => Ok(()),
        }
    }
}

/// An opening on either side (`range`, `half_width_deg`) or a reading ahead nearer than
/// `distance`.
fn junction_in_sight(readings: &[Reading], range: f64, half_width_deg: f64, distance: f64) -> bool {
    let half_width = half_width_deg.to_radians();
    opening(readings, Side::Left, range, half_width)
        || opening(readings, Side::Right, range, half_width)
        || window(readings, 0.0, FRONT_HALF_WIDTH_DEG.to_radians())
            .any(|r| r >= 0.0 && r < distance)
}

fn opening(readings: &[Reading], side: Side, range: f64, half_width: f64) -> bool {
    let center = match side {
        Side::Left => FRAC_PI_2,
        Side::Right => -FRAC_PI_2,
    };
    let mut seen = false;
    window(readings, center, half_width).all(|r| {
        seen = true;
        r > range
    }) && seen
}

/// The ranges of the readings within `half_width` of `center`.
fn window(readings: &[Reading], center: f64, half_width: f64) -> impl Iterator<Item = f64> + '_ {
    readings
        .iter()
        .filter(move |r| robot::wrap_angle(r.angle - center).abs() <= half_width + WINDOW_SLACK)
        .map(|r| r.range)
}

#[cfg(test)]
mod tests {
    use super::*;
    use robot::Scan;

    fn scan(range_at: impl Fn(f64) -> f64) -> Percept {
        let angles: Vec<f64> = (-90..=90).map(|d| f64::from(d).to_radians()).collect();
        let ranges: Vec<f64> = angles.iter().map(|&a| range_at(a)).collect();
        Percept {
            front: Scan::from_parts(&angles, &ranges, 8.0),
            rear: None,
        }
    }

    #[test]
    fn openings_and_blocked_front() {
        let left_open = scan(|a| if a > 1.3 { 8.0 } else { 1.5 });
        assert!(Goal::opening(Side::Left).is_met(&left_open, None, 0.0));
        assert!(!Goal::opening(Side::Right).is_met(&left_open, None, 0.0));
        assert!(!Goal::corridor_end().is_met(&left_open, None, 0.0));
        let both = scan(|a| if a.abs() > 1.3 { 8.0 } else { 0.8 });
        assert!(Goal::corridor_end().is_met(&both, None, 0.0));
        assert!(Goal::front_blocked().is_met(&both, None, 0.0));
        assert!(!Goal::front_blocked().is_met(&left_open, None, 0.0));
        let corridor = scan(|a| if a.abs() > 1.3 { 1.5 } else { 3.0 });
        for (percept, in_sight) in [(&left_open, true), (&both, true), (&corridor, false)] {
            assert_eq!(Goal::junction(true).is_met(percept, None, 0.0), in_sight);
            assert_eq!(Goal::junction(false).is_met(percept, None, 0.0), !in_sight);
        }
        // A scanner that does not look sideways sees no opening.
        let narrow = Percept {
            front: Scan::from_parts(&[0.0], &[8.0], 8.0),
            rear: None,
        };
        assert!(!Goal::opening(Side::Left).is_met(&narrow, None, 0.0));
    }

    #[test]
    fn context_goals() {
        let p = scan(|_| 8.0);
        let region = Goal::RegionReached {
            x: 1.0,
            y: 2.0,
            radius: 0.5,
        };
        assert!(region.is_met(&p, Some(Pose::new(1.3, 2.3, 0.0)), 0.0));
        assert!(!region.is_met(&p, Some(Pose::new(1.4, 2.4, 0.0)), 0.0));
        assert!(!region.is_met(&p, None, 0.0));
        let time = Goal::TimeElapsed { seconds: 3.0 };
        assert!(!time.is_met(&p, None, 2.9));
        assert!(time.is_met(&p, None, 3.0));
    }
}
