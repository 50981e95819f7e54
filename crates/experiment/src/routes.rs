//! Routes a follower drives: the loops each style's [`Follower`] settles into, driven in
//! the world from its named starts, and the check that a circuit traced on the corridor
//! graph is one the style's follower keeps to.
//!
//! A follower keeps to one side's boundary, so from any start it ends up going round one
//! wall for good: round a block (a loop with the block on its kept side), or round the
//! building's inside (every corridor, bay and dead end on the way, driven there and back).
//! That loop, driven and simplified, is the style's route: a route exists for every style
//! wherever a follower can drive at all, corridor loop or none, and it is, by its making,
//! the way a follower of the style goes (issue 28). A circuit from the corridor graph is
//! kept for a style only if the style's follower, started on it, stays within
//! [`OFF_CIRCUIT_M`] of it for a lap ([`follows`]).
//!
//! Configuration: [`MIN_LOOP_M`] 10 m, [`LOOP_CLOSE_M`] 0.5 m, [`MAX_TRACE_S`] 1800 s,
//! [`OFF_CIRCUIT_M`] 1.5 m.

use rayon::prelude::*;
use robot::{Percept, Pose};
use sim::{Pilot, RobotParams, RobotState, Simulator};
use std::collections::HashMap;
use teacher::{Follower, Imperfections, Style, TeacherConfig};
use world::annotate::{sense_of, signed_area, simplify_closed};
use world::plane::segment_distance;
use world::{Annotations, Circuit, Geometry, Sense};

/// Loops shorter than this are not routes (a follower circling a pillar), metres.
pub const MIN_LOOP_M: f64 = 10.0;
/// A follower's path closes a loop where it comes back this near a point it passed at least
/// [`MIN_LOOP_M`] before, heading the same way (within 45°), metres.
pub const LOOP_CLOSE_M: f64 = 0.5;
/// The longest a follower is driven to close a loop, simulated seconds (about 700 m).
pub const MAX_TRACE_S: f64 = 1800.0;
/// A circuit is the style's when its follower, started on it, never strays farther from it
/// than this in a lap, metres: within the corridor it runs along.
pub const OFF_CIRCUIT_M: f64 = 1.5;
/// Loops are simplified to within this of the path driven, metres.
const SIMPLIFY_M: f64 = 0.1;
/// Refused moves in a row after which a follower is stuck.
const STUCK_STEPS: usize = 50;

/// Where a follower drove.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Driven {
    /// The way it drove before it settled into a loop (all of it when it never did), at most
    /// [`OPEN_ROUTE_M`] of it.
    pub lead: Vec<[f64; 2]>,
    /// One lap of the loop it settled into, if it did.
    pub lap: Option<Vec<[f64; 2]>>,
    /// Where it could not move on, if it got stuck.
    pub stuck: Option<[f64; 2]>,
}

/// An open route is at most this long, metres: what a demonstration covers and more (five
/// minutes at the teacher's 0.4 m/s is 120 m).
pub const OPEN_ROUTE_M: f64 = 200.0;
/// Open routes shorter than this are not routes, metres: a judged run starts on the first
/// half of one and is asked for 20 m of progress.
pub const MIN_OPEN_M: f64 = 50.0;

/// The follower of `style` going round `sense` (its turn rule's side), with no imperfections.
fn config(style: Style, sense: Sense) -> TeacherConfig {
    TeacherConfig::new(style, sense, Imperfections::none(), &RobotParams::default())
}

/// Drives the follower of (`style`, `sense`) from `start` until its path closes a loop. Only
/// the robot's moves are simulated: a follower sees the map ([`teacher::follow::Ring`]), not
/// the laser.
pub fn drive_loop(geometry: &Geometry, style: Style, sense: Sense, start: Pose) -> Driven {
    let params = RobotParams::default();
    let steps = (MAX_TRACE_S / params.dt).round() as usize;
    let sim = Simulator::new(geometry, params);
    let mut follower = Follower::new(geometry, &config(style, sense));
    let mut state = RobotState::at(start);
    let mut path = Path::default();
    path.push(start);
    let mut refused = 0;
    for _ in 0..steps {
        let decision = follower.decide(&Percept::default(), &state);
        let moved = sim.step(&mut state, decision.command);
        refused = if moved { 0 } else { refused + 1 };
        if refused >= STUCK_STEPS {
            return Driven {
                lead: path.lead(path.points.len()),
                lap: None,
                stuck: Some([state.pose.x, state.pose.y]),
            };
        }
        if let Some(from) = path.push(state.pose) {
            return Driven {
                lead: path.lead(from + 1),
                lap: Some(path.points[from..].to_vec()),
                stuck: None,
            };
        }
    }
    Driven {
        lead: path.lead(path.points.len()),
        ..Driven::default()
    }
}

/// A path driven, with a grid of its points to find where it comes back.
#[derive(Debug, Default)]
struct Path {
    points: Vec<[f64; 2]>,
    headings: Vec<f64>,
    /// Arc length at each point, metres.
    along: Vec<f64>,
    /// Point indices by the 1 m cell they fall in.
    cells: HashMap<(i64, i64), Vec<usize>>,
}

impl Path {
    /// The first `count` points, cut at [`OPEN_ROUTE_M`].
    fn lead(&self, count: usize) -> Vec<[f64; 2]> {
        let within = self.along[..count].partition_point(|&s| s <= OPEN_ROUTE_M);
        self.points[..within].to_vec()
    }

    fn cell(p: [f64; 2]) -> (i64, i64) {
        (p[0].floor() as i64, p[1].floor() as i64)
    }

    /// Adds `pose`; the index of the point where the path closed a loop, if it did.
    fn push(&mut self, pose: Pose) -> Option<usize> {
        let p = [pose.x, pose.y];
        let along = match self.points.last() {
            Some(&q) => self.along[self.along.len() - 1] + (p[0] - q[0]).hypot(p[1] - q[1]),
            None => 0.0,
        };
        let (cx, cy) = Path::cell(p);
        let closed = (cx - 1..=cx + 1)
            .flat_map(|x| (cy - 1..=cy + 1).map(move |y| (x, y)))
            .filter_map(|c| self.cells.get(&c))
            .flatten()
            .copied()
            .filter(|&i| {
                let q = self.points[i];
                along - self.along[i] >= MIN_LOOP_M
                    && (p[0] - q[0]).hypot(p[1] - q[1]) < LOOP_CLOSE_M
                    && robot::wrap_angle(pose.theta - self.headings[i]).abs()
                        < std::f64::consts::FRAC_PI_4
            })
            .min();
        self.cells
            .entry((cx, cy))
            .or_default()
            .push(self.points.len());
        self.points.push(p);
        self.headings.push(pose.theta);
        self.along.push(along);
        closed
    }
}

/// The styles' followers and the senses their loops serve: a wall follower's loops go
/// either way round; a centre follower keeps to the side its sense's rule names.
const FOLLOWERS: [(Style, Sense, &[Sense]); 4] = [
    (Style::Left, Sense::Cw, &[Sense::Cw, Sense::Ccw]),
    (Style::Right, Sense::Cw, &[Sense::Cw, Sense::Ccw]),
    (Style::Centre, Sense::Cw, &[Sense::Cw]),
    (Style::Centre, Sense::Ccw, &[Sense::Ccw]),
];

/// Every loop the styles' followers settle into from `starts` (each driven two ways, on
/// rayon's pool), as circuits traced by their style, named `STYLE-follow-SENSE-N`; each loop
/// once. The order is the starts', whatever the threads.
pub fn followed_circuits(geometry: &Geometry, starts: &[Pose]) -> Vec<Circuit> {
    let drives: Vec<(Style, Sense, &[Sense], Pose)> = FOLLOWERS
        .iter()
        .flat_map(|&(style, sense, serves)| {
            starts.iter().flat_map(move |start| {
                [0.0, std::f64::consts::PI].map(|turn| {
                    let pose = Pose::new(start.x, start.y, start.theta + turn);
                    (style, sense, serves, pose)
                })
            })
        })
        .collect();
    let driven: Vec<Driven> = drives
        .par_iter()
        .map(|&(style, sense, _, pose)| drive_loop(geometry, style, sense, pose))
        .collect();
    let mut circuits: Vec<Circuit> = Vec::new();
    for (&(style, sense, serves, _), driven) in drives.iter().zip(driven) {
        let rule = style.turn_rule(sense);
        let lap = driven
            .lap
            .map(|lap| (false, simplify_closed(&lap, SIMPLIFY_M)));
        let long_lead = route_length(&driven.lead) >= MIN_OPEN_M;
        let lead = long_lead.then(|| (true, simplify_open(&driven.lead, SIMPLIFY_M)));
        for (open, points) in lap.into_iter().chain(lead) {
            let route_sense = if open {
                sense_of(turning(&points))
            } else {
                sense_of(signed_area(&points))
            };
            if points.len() < 3 || !serves.contains(&route_sense) {
                continue;
            }
            let candidate = Circuit {
                name: String::new(),
                rule,
                sense: route_sense,
                tour: false,
                waypoints: points,
                open,
                traced_by: Some(style.name().to_string()),
            };
            add_route(&mut circuits, candidate);
        }
    }
    circuits
}

/// Adds `route` to `routes` unless a route of the same style, rule and sense already runs
/// along all of it; one such a route runs along all of goes. Names are given in the order
/// added: `STYLE-follow-SENSE-N`, `STYLE-open-SENSE-N` for an open route.
fn add_route(routes: &mut Vec<Circuit>, mut route: Circuit) {
    let alike = |c: &Circuit| {
        c.traced_by == route.traced_by && c.rule == route.rule && c.sense == route.sense
    };
    if routes.iter().any(|c| alike(c) && runs_along(&route, c)) {
        return;
    }
    routes.retain(|c| !(alike(c) && runs_along(c, &route)));
    let style = route.traced_by.clone().unwrap_or_default();
    let kind = if route.open { "open" } else { "follow" };
    let n = 1 + routes
        .iter()
        .filter(|c| c.traced_by.as_deref() == Some(style.as_str()) && c.open == route.open)
        .count();
    route.name = format!("{style}-{kind}-{}-{n}", route.sense);
    routes.push(route);
}

/// Whether every point of `a` lies within twice [`LOOP_CLOSE_M`] of `b`'s polyline.
fn runs_along(a: &Circuit, b: &Circuit) -> bool {
    a.waypoints.iter().all(|p| {
        b.segments()
            .any(|(s, t)| segment_distance(*p, s, t) < 2.0 * LOOP_CLOSE_M)
    })
}

/// The length of an open polyline, metres.
fn route_length(points: &[[f64; 2]]) -> f64 {
    points
        .windows(2)
        .map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]))
        .sum()
}

/// The net turning of an open polyline, radians (positive: left, counter-clockwise).
fn turning(points: &[[f64; 2]]) -> f64 {
    points
        .windows(3)
        .map(|w| {
            let a = (w[1][1] - w[0][1]).atan2(w[1][0] - w[0][0]);
            let b = (w[2][1] - w[1][1]).atan2(w[2][0] - w[1][0]);
            robot::wrap_angle(b - a)
        })
        .sum()
}

/// Douglas–Peucker on an open polyline ([`simplify_closed`] on it, its ends kept).
fn simplify_open(points: &[[f64; 2]], tolerance: f64) -> Vec<[f64; 2]> {
    let Some((&first, rest)) = points.split_first() else {
        return Vec::new();
    };
    let mut out = vec![first];
    let mut stack = vec![(0, points.len() - 1)];
    let mut keep = vec![false; points.len()];
    keep[0] = true;
    keep[points.len() - 1] = true;
    while let Some((a, b)) = stack.pop() {
        if b <= a + 1 {
            continue;
        }
        let (worst, d) = (a + 1..b)
            .map(|i| (i, segment_distance(points[i], points[a], points[b])))
            .max_by(|x, y| x.1.total_cmp(&y.1))
            .expect("non-empty range");
        if d > tolerance {
            keep[worst] = true;
            stack.push((a, worst));
            stack.push((worst, b));
        }
    }
    out.extend(
        rest.iter()
            .enumerate()
            .filter(|(i, _)| keep[i + 1])
            .map(|(_, p)| *p),
    );
    out
}

/// Whether the follower of (`style`, `sense`), started in the middle of `circuit`'s longest
/// straight heading along it, keeps within [`OFF_CIRCUIT_M`] of it for a lap; where it
/// strays, the point it strayed to.
pub fn follows(
    geometry: &Geometry,
    style: Style,
    sense: Sense,
    circuit: &Circuit,
) -> Result<(), [f64; 2]> {
    let params = RobotParams::default();
    let length = circuit.length();
    let steps = (1.5 * length / (0.3 * params.dt)).ceil() as usize;
    let start = longest_straight_middle(circuit);
    let mut sim = Simulator::new(geometry, params);
    let mut follower = Follower::new(geometry, &config(style, sense));
    let mut rng = <rand_xoshiro::Xoshiro256PlusPlus as rand::SeedableRng>::seed_from_u64(0);
    let (mut last, mut progress) = (circuit.project([start.x, start.y]).0, 0.0);
    let ended = sim::drive(&mut sim, &mut follower, start, steps, &mut rng, |step| {
        let p = [step.after.pose.x, step.after.pose.y];
        let (s, off) = circuit.project(p);
        if off > OFF_CIRCUIT_M || step.after.stalled {
            return Err(Some(p));
        }
        (last, progress) = (s, progress + circuit.progress(last, s));
        if progress >= length {
            Err(None)
        } else {
            Ok(())
        }
    });
    match ended {
        Err(None) => Ok(()),
        Err(Some(p)) => Err(p),
        Ok((state, _)) => Err([state.pose.x, state.pose.y]),
    }
}

/// The middle of a circuit's longest straight, heading along it.
fn longest_straight_middle(circuit: &Circuit) -> Pose {
    let mut s = 0.0;
    let mut best = (0.0, 0.0);
    for (a, b) in circuit.segments() {
        let len = (b[0] - a[0]).hypot(b[1] - a[1]);
        if len > best.1 {
            best = (s + len / 2.0, len);
        }
        s += len;
    }
    let (p, heading) = circuit.point_at(best.0);
    Pose::new(p[0], p[1], heading)
}

/// A derived map's routes: the circuits a style's route is chosen from, why circuits of
/// the corridor graph were refused, and how much of the building the routes cover.
#[derive(Debug, Clone, PartialEq)]
pub struct RouteSet {
    /// Every circuit a follower drives, each marked with its style.
    pub circuits: Vec<Circuit>,
    /// Per circuit of the corridor graph a style's follower did not keep to, a line saying
    /// where it strayed.
    pub refused: Vec<String>,
    /// The share of the corridors' ridge that lies on some demonstration's route
    /// ([`coverage`]).
    pub coverage: f64,
}

/// The share of `ridge` (points along the middle of the corridors, with their clearance:
/// [`world::annotate::AnnotateReport::corridor_ridge`]) that lies on one of `routes`: within
/// the passage's half-width (and a margin of [`COVER_MARGIN_M`]) of its polyline. 0 for no
/// ridge.
pub fn coverage(ridge: &[([f64; 2], f64)], routes: &[&Circuit]) -> f64 {
    if ridge.is_empty() {
        return 0.0;
    }
    let covered = ridge
        .iter()
        .filter(|(p, clearance)| {
            routes.iter().any(|c| {
                c.segments()
                    .any(|(a, b)| segment_distance(*p, a, b) <= clearance + COVER_MARGIN_M)
            })
        })
        .count();
    covered as f64 / ridge.len() as f64
}

/// A ridge point a route passes within its passage's half-width and this is on the route,
/// metres: a wall follower's line lies off the middle by the half-width less its distance.
pub const COVER_MARGIN_M: f64 = 0.3;

/// The routes of a map annotated from its free space: the loops the styles' followers
/// settle into ([`followed_circuits`]), and, for each demonstration (style and sense) that
/// has no loop of its own, the corridor graph's circuit it would drive, if its follower
/// keeps to it ([`follows`]), copied as that style's (`STYLE-NAME`). Circuits of the graph
/// no follower keeps to are left out: no route is offered that a follower would not take.
pub fn route_set(geometry: &Geometry, annotated: &world::Annotated) -> RouteSet {
    let annotations = &annotated.annotations;
    let named = annotations
        .starts
        .iter()
        .map(|s| Pose::new(s.centre[0], s.centre[1], s.heading_deg.to_radians()));
    let seeds = annotated
        .report
        .seeds
        .iter()
        .map(|p| Pose::new(p[0], p[1], 0.0));
    let starts: Vec<Pose> = named.chain(seeds).collect();
    let mut circuits = followed_circuits(geometry, &starts);
    let graph = Annotations {
        circuits: annotations
            .circuits
            .iter()
            .filter(|c| c.traced_by.is_none())
            .cloned()
            .collect(),
        ..annotations.clone()
    };
    let mut refused = Vec::new();
    for (style, sense) in crate::sweep::DEMONSTRATIONS {
        let own = Annotations {
            circuits: circuits.clone(),
            ..annotations.clone()
        };
        if teacher::route(&own, style, sense).is_ok() {
            continue;
        }
        let Ok(circuit) = teacher::route(&graph, style, sense) else {
            continue;
        };
        match follows(geometry, style, sense, circuit) {
            Ok(()) => circuits.push(Circuit {
                name: format!("{}-{}", style.name(), circuit.name),
                traced_by: Some(style.name().to_string()),
                ..circuit.clone()
            }),
            Err(p) => refused.push(format!(
                "{}: the {} follower leaves {} at ({:.1}, {:.1})",
                crate::sweep::demo_name(style, sense),
                style.name(),
                circuit.name,
                p[0],
                p[1]
            )),
        }
    }
    let own = Annotations {
        circuits: circuits.clone(),
        ..annotations.clone()
    };
    let routes: Vec<&Circuit> = crate::sweep::DEMONSTRATIONS
        .iter()
        .filter_map(|&(style, sense)| teacher::route(&own, style, sense).ok())
        .collect();
    let coverage = coverage(&annotated.report.corridor_ridge, &routes);
    RouteSet {
        circuits,
        refused,
        coverage,
    }
}
