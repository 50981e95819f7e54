//! Machine-readable annotations of a world: junctions, start regions and circuits.
//!
//! The file (`<stem>.annotations.json` beside a map's YAML) is JSON with
//! `"format": "bfuse-annotations/1"`. Coordinates are world metres, directions degrees
//! counter-clockwise from +x. Circuits are closed polylines along corridor centres; each
//! says which turn rule traces it (`leftmost` or `rightmost` branch at every junction) and
//! in which sense (`cw` or `ccw`). The building's outer circuits are the tours.

use serde::{Deserialize, Serialize};

/// The format tag written into and required from annotation files.
pub const FORMAT: &str = "bfuse-annotations/1";

/// All annotations of a world.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Annotations {
    /// Always [`FORMAT`].
    pub format: String,
    /// Junction regions.
    pub junctions: Vec<Junction>,
    /// Named start regions.
    pub starts: Vec<StartRegion>,
    /// Closed circuits along the corridors.
    pub circuits: Vec<Circuit>,
    /// Open areas: where the free space is wider than a corridor (halls, big rooms). Absent
    /// in files written before it existed, and left out when there are none.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub open_areas: Vec<OpenArea>,
}

/// A region where the free space is wider than a corridor's: a hall or a big room, where
/// walls on both sides are out of a wall follower's reach.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OpenArea {
    /// A short unique name.
    pub name: String,
    /// The point farthest from any wall, metres.
    pub centre: [f64; 2],
    /// Its distance from the nearest wall, metres.
    pub radius: f64,
    /// The region's area, square metres.
    pub area_m2: f64,
}

/// The shape of a junction.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum JunctionKind {
    /// Three branches at right angles.
    T,
    /// Three branches, one leaving at about 45° to another.
    Y,
    /// Four branches.
    X,
}

/// A region where corridors meet.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Junction {
    /// A short unique name.
    pub name: String,
    /// The junction's shape.
    pub kind: JunctionKind,
    /// Centre of the region, metres.
    pub centre: [f64; 2],
    /// Radius of the region, metres.
    pub radius: f64,
    /// Directions of the corridors that leave the junction, degrees.
    pub branches_deg: Vec<f64>,
}

/// A named place to start a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StartRegion {
    /// The name used on the command line (`--start NAME`).
    pub name: String,
    /// Centre of the region, metres.
    pub centre: [f64; 2],
    /// Heading of the start pose, degrees (along the clockwise tour).
    pub heading_deg: f64,
}

/// The turn rule that traces a circuit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TurnRule {
    /// Take the leftmost branch at every junction (left-follow, centre counter-clockwise).
    Leftmost,
    /// Take the rightmost branch at every junction (right-follow, centre clockwise).
    Rightmost,
}

/// The sense in which a circuit goes round.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Sense {
    /// Clockwise.
    Cw,
    /// Counter-clockwise.
    Ccw,
}

impl Sense {
    /// Its short name, as circuit names and the command line write it: `cw` or `ccw`.
    pub fn name(self) -> &'static str {
        match self {
            Sense::Cw => "cw",
            Sense::Ccw => "ccw",
        }
    }
}

impl std::fmt::Display for Sense {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// A sense that is neither `cw` nor `ccw`.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("expected cw or ccw, got {0:?}")]
pub struct UnknownSense(pub String);

impl std::str::FromStr for Sense {
    type Err = UnknownSense;
    /// `cw` / `clockwise` or `ccw` / `counter-clockwise`, in any case.
    fn from_str(text: &str) -> Result<Sense, UnknownSense> {
        match text.to_ascii_lowercase().as_str() {
            "cw" | "clockwise" => Ok(Sense::Cw),
            "ccw" | "counter-clockwise" | "counterclockwise" => Ok(Sense::Ccw),
            _ => Err(UnknownSense(text.to_string())),
        }
    }
}

/// A route along the corridors: closed (a circuit, the last waypoint joined to the first),
/// or open (from its first waypoint to its last).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Circuit {
    /// A unique name, e.g. `tour-cw`.
    pub name: String,
    /// The rule that traces it.
    pub rule: TurnRule,
    /// Its sense of circulation.
    pub sense: Sense,
    /// Whether it is one of the building's outer tours.
    pub tour: bool,
    /// Corner points in order; the last connects back to the first unless the route is
    /// [`open`](Circuit::open).
    pub waypoints: Vec<[f64; 2]>,
    /// Whether it runs from its first waypoint to its last without closing (a route a
    /// follower drives before it settles into a loop). Absent (closed) in files written
    /// before it existed.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub open: bool,
    /// The style whose follower drove it, for a circuit traced by driving (`left`, `right`,
    /// `centre`); absent for one traced on the corridor graph. Absent in files written
    /// before it existed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub traced_by: Option<String>,
}

impl Circuit {
    /// A circuit traced by `rule` in `sense`, named as every annotation file names them:
    /// `tour-cw` / `tour-ccw` for the building's outer tours, `blockN-cw` for the others,
    /// numbered in the order given (`blocks` counts them).
    pub fn traced(
        rule: TurnRule,
        sense: Sense,
        tour: bool,
        waypoints: Vec<[f64; 2]>,
        blocks: &mut usize,
    ) -> Circuit {
        let tag = sense.name();
        let name = if tour {
            format!("tour-{tag}")
        } else {
            *blocks += 1;
            format!("block{blocks}-{tag}")
        };
        Circuit {
            name,
            rule,
            sense,
            tour,
            waypoints,
            open: false,
            traced_by: None,
        }
    }
}

/// Why an annotations file was refused.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum AnnotationsError {
    /// Not JSON of the expected shape.
    #[error("{0}")]
    Json(#[from] serde_json::Error),
    /// The `format` field names another format or version.
    #[error("format: expected \"{FORMAT}\", got \"{0}\"")]
    Format(String),
    /// A value that cannot be used.
    #[error("{field}: {reason}")]
    Invalid {
        /// Where in the file.
        field: String,
        /// What is wrong.
        reason: String,
    },
}

impl Annotations {
    /// Parses and validates an annotations file.
    pub fn parse(bytes: &[u8]) -> Result<Annotations, AnnotationsError> {
        let a: Annotations = serde_json::from_slice(bytes)?;
        if a.format != FORMAT {
            return Err(AnnotationsError::Format(a.format));
        }
        let finite = |p: &[f64; 2]| p.iter().all(|v| v.is_finite());
        for (i, j) in a.junctions.iter().enumerate() {
            if !(finite(&j.centre) && j.radius > 0.0 && j.radius.is_finite()) {
                return Err(invalid(
                    format!("junctions[{i}]"),
                    "centre and radius must be finite, radius positive",
                ));
            }
        }
        for (i, o) in a.open_areas.iter().enumerate() {
            if !(finite(&o.centre) && o.radius.is_finite() && o.area_m2.is_finite()) {
                return Err(invalid(
                    format!("open_areas[{i}]"),
                    "centre, radius and area must be finite",
                ));
            }
        }
        for (i, s) in a.starts.iter().enumerate() {
            if !finite(&s.centre) || !s.heading_deg.is_finite() {
                return Err(invalid(
                    format!("starts[{i}]"),
                    "centre and heading must be finite",
                ));
            }
        }
        for (i, c) in a.circuits.iter().enumerate() {
            // Points far apart can still add up to an infinite length.
            let length = c.length();
            if c.waypoints.len() < 3 || !(length.is_finite() && length > 0.0) {
                return Err(invalid(
                    format!("circuits[{i}].waypoints"),
                    "need at least 3 finite points enclosing a finite, non-zero length",
                ));
            }
        }
        Ok(a)
    }

    /// Pretty JSON of these annotations.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("annotations always serialise")
    }

    /// The tour (outer circuit) in `sense`, if the world has one.
    pub fn tour(&self, sense: Sense) -> Option<&Circuit> {
        self.circuits.iter().find(|c| c.tour && c.sense == sense)
    }
}

fn invalid(field: String, reason: &str) -> AnnotationsError {
    AnnotationsError::Invalid {
        field,
        reason: reason.to_string(),
    }
}

impl Circuit {
    /// Total length of the polyline, metres.
    pub fn length(&self) -> f64 {
        self.segments().map(|(a, b)| dist(a, b)).sum()
    }

    /// The polyline's segments, last back to first when it is closed.
    pub fn segments(&self) -> impl Iterator<Item = ([f64; 2], [f64; 2])> + '_ {
        let n = self.waypoints.len();
        let count = if self.open { n.saturating_sub(1) } else { n };
        (0..count).map(move |i| (self.waypoints[i], self.waypoints[(i + 1) % n]))
    }

    /// The way along the route from arc length `from` to `to`, metres: their difference, the
    /// short way round a closed route (a step across its start is a step, not a lap back).
    pub fn progress(&self, from: f64, to: f64) -> f64 {
        let ds = to - from;
        let length = self.length();
        if self.open {
            ds
        } else if ds > length / 2.0 {
            ds - length
        } else if ds < -length / 2.0 {
            ds + length
        } else {
            ds
        }
    }

    /// The arc length along the circuit of the point on it nearest to `p`, and that
    /// point's distance from `p`.
    pub fn project(&self, p: [f64; 2]) -> (f64, f64) {
        self.nearest(p, None)
    }

    /// [`Circuit::project`] among the route's points within `window` metres of arc length of
    /// `around`: where a route passes one place twice (a follower's loop drives a corridor
    /// there and back), the point a moving robot is at, not the nearest leg. A route too
    /// short for the window to matter is projected whole.
    pub fn project_near(&self, p: [f64; 2], around: f64, window: f64) -> (f64, f64) {
        if self.length() <= 4.0 * window {
            return self.project(p);
        }
        self.nearest(p, Some((around, window)))
    }

    /// The nearest point on the polyline to `p` (arc length, distance), among the points
    /// within `window.1` of arc length `window.0` when a window is given.
    fn nearest(&self, p: [f64; 2], window: Option<(f64, f64)>) -> (f64, f64) {
        let mut best = (0.0, f64::INFINITY);
        let mut start = 0.0;
        for (a, b) in self.segments() {
            let len = dist(a, b);
            // The share of this segment, as t in [0, 1], that the window keeps.
            let (lo, hi) = match window {
                None => (0.0, 1.0),
                Some((around, w)) => {
                    let offset = self.progress(around, start);
                    let (lo, hi) = ((-w - offset).max(0.0), (w - offset).min(len));
                    if lo > hi || len <= 0.0 {
                        start += len;
                        continue;
                    }
                    (lo / len, hi / len)
                }
            };
            let t = if len > 0.0 {
                (((p[0] - a[0]) * (b[0] - a[0]) + (p[1] - a[1]) * (b[1] - a[1])) / (len * len))
                    .clamp(lo, hi)
            } else {
                0.0
            };
            let q = [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])];
            let d = dist(p, q);
            if d < best.1 {
                best = (start + t * len, d);
            }
            start += len;
        }
        best
    }

    /// The point at arc length `s` (wrapped round a closed route, held to an open one's ends)
    /// and the direction of travel there, radians.
    pub fn point_at(&self, s: f64) -> ([f64; 2], f64) {
        let total = self.length();
        let mut s = if self.open {
            s.clamp(0.0, total)
        } else {
            s.rem_euclid(total.max(f64::MIN_POSITIVE))
        };
        for (a, b) in self.segments() {
            let len = dist(a, b);
            if s <= len && len > 0.0 {
                let t = s / len;
                let heading = (b[1] - a[1]).atan2(b[0] - a[0]);
                return (
                    [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])],
                    heading,
                );
            }
            s -= len;
        }
        let (a, b) = (self.waypoints[0], self.waypoints[1]);
        (a, (b[1] - a[1]).atan2(b[0] - a[0]))
    }
}

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// A loop that drives a 20 m corridor out along one side and back along the other, 1 m
    /// apart (as a wall follower's loop does in a dead-end corridor), then round a 10 m block.
    fn there_and_back() -> Circuit {
        let mut blocks = 0;
        Circuit::traced(
            TurnRule::Leftmost,
            Sense::Ccw,
            false,
            vec![
                [0.0, 0.0],
                [20.0, 0.0],
                [20.0, 1.0],
                [0.0, 1.0],
                [0.0, 10.0],
                [-10.0, 10.0],
                [-10.0, 0.0],
            ],
            &mut blocks,
        )
    }

    /// Regression (issue 28): a robot on the outward leg, nearer the return leg, is tracked on
    /// the leg it drives; the whole route's nearest point is the other leg's.
    #[test]
    fn tracking_near_the_last_point_keeps_to_the_leg_being_driven() {
        let loop_ = there_and_back();
        let p = [10.0, 0.6];
        let (nearest, _) = loop_.project(p);
        assert!((nearest - 31.0).abs() < 1e-9, "the return leg: {nearest}");
        let (tracked, d) = loop_.project_near(p, 9.5, 2.0);
        assert!(
            (tracked - 10.0).abs() < 1e-9 && (d - 0.6).abs() < 1e-9,
            "{tracked} {d}"
        );
        // Across the start of a closed route, the window wraps.
        let (s, _) = loop_.project_near([-10.0, 0.5], 0.5, 2.0);
        assert!((s - 78.5).abs() < 1e-9, "2 m before the start: {s}");
    }

    /// Regression: a circuit of coincident points passed validation and made random starts
    /// panic on an empty range.
    #[test]
    fn degenerate_circuits_are_refused() {
        let (_, good) = crate::office::office(crate::OfficeDimensions::default());
        for points in [
            vec![[14.0, 0.0]; 3],
            vec![[0.0, 0.0], [1e308, 0.0], [-1e308, 0.0]],
        ] {
            let mut a = good.clone();
            a.circuits[0].waypoints = points;
            let err = Annotations::parse(a.to_json().as_bytes()).unwrap_err();
            assert!(
                err.to_string().starts_with("circuits[0].waypoints"),
                "{err}"
            );
        }
        assert_eq!(Annotations::parse(good.to_json().as_bytes()).unwrap(), good);
    }

    proptest! {
        #[test]
        fn arbitrary_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..512)) {
            let _ = Annotations::parse(&bytes);
        }

        #[test]
        fn mutated_files_never_panic(keep in 1usize..4000, byte in any::<u8>(), at in 0usize..100_000) {
            static OFFICE: std::sync::OnceLock<Vec<u8>> = std::sync::OnceLock::new();
            let mut bytes = OFFICE.get_or_init(|| crate::office::office(crate::OfficeDimensions::default()).1.to_json().into_bytes()).clone();
            let at = at % bytes.len();
            bytes[at] = byte;
            bytes.truncate(keep * bytes.len() / 4000 + 1);
            let _ = Annotations::parse(&bytes);
        }
    }
}
