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

use robot::Pose;
use sim::{RobotParams, Simulator};
use std::collections::HashMap;
use teacher::{Follower, Imperfections, Style, TeacherConfig};
use world::annotate::{sense_of, signed_area, simplify_closed};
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

/// How driving a follower ended.
#[derive(Debug, Clone, PartialEq)]
pub enum Driven {
    /// It closed a loop: the points of one lap of it, in order.
    Loop(Vec<[f64; 2]>),
    /// It could not move on, there.
    Stuck([f64; 2]),
    /// It drove [`MAX_TRACE_S`] without closing a loop.
    Open,
}

/// The follower of `style` going round `sense` (its turn rule's side), with no imperfections.
fn config(style: Style, sense: Sense) -> TeacherConfig {
    TeacherConfig::new(style, sense, Imperfections::none(), &RobotParams::default())
}

/// Drives the follower of (`style`, `sense`) from `start` until its path closes a loop.
pub fn drive_loop(geometry: &Geometry, style: Style, sense: Sense, start: Pose) -> Driven {
    let params = RobotParams::default();
    let steps = (MAX_TRACE_S / params.dt).round() as usize;
    let mut sim = Simulator::new(geometry, params);
    let mut follower = Follower::new(geometry, &config(style, sense));
    let mut rng = <rand_xoshiro::Xoshiro256PlusPlus as rand::SeedableRng>::seed_from_u64(0);
    let mut path = Path::default();
    path.push(start);
    let mut refused = 0;
    let ended = sim::drive(&mut sim, &mut follower, start, steps, &mut rng, |step| {
        let pose = step.after.pose;
        refused = if step.after.stalled { refused + 1 } else { 0 };
        if refused >= STUCK_STEPS {
            return Err(Driven::Stuck([pose.x, pose.y]));
        }
        match path.push(pose) {
            Some(from) => Err(Driven::Loop(path.points[from..].to_vec())),
            None => Ok(()),
        }
    });
    match ended {
        Err(driven) => driven,
        Ok(_) => Driven::Open,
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

/// Every loop the styles' followers settle into from the named starts of `annotations`
/// (each start driven both ways), as circuits traced by their style, named
/// `STYLE-follow-SENSE-N`; each loop once.
pub fn followed_circuits(geometry: &Geometry, annotations: &Annotations) -> Vec<Circuit> {
    let mut circuits: Vec<Circuit> = Vec::new();
    for (style, sense, serves) in FOLLOWERS {
        let rule = style.turn_rule(sense);
        for start in &annotations.starts {
            for turn in [0.0, 180.0] {
                let heading = (start.heading_deg + turn).to_radians();
                let pose = Pose::new(start.centre[0], start.centre[1], heading);
                let Driven::Loop(points) = drive_loop(geometry, style, sense, pose) else {
                    continue;
                };
                let looped = simplify_closed(&points, SIMPLIFY_M);
                let loop_sense = sense_of(signed_area(&looped));
                let known = circuits.iter().any(|c| {
                    c.traced_by.as_deref() == Some(style.name())
                        && c.rule == rule
                        && same_loop(&c.waypoints, &looped)
                });
                if looped.len() < 3 || !serves.contains(&loop_sense) || known {
                    continue;
                }
                let n = 1 + circuits
                    .iter()
                    .filter(|c| c.traced_by.as_deref() == Some(style.name()))
                    .count();
                circuits.push(Circuit {
                    name: format!("{}-follow-{}-{n}", style.name(), loop_sense),
                    rule,
                    sense: loop_sense,
                    tour: false,
                    waypoints: looped,
                    traced_by: Some(style.name().to_string()),
                });
            }
        }
    }
    circuits
}

/// Whether two closed polylines run along each other: every point of each within
/// [`LOOP_CLOSE_M`] of the other's line.
fn same_loop(a: &[[f64; 2]], b: &[[f64; 2]]) -> bool {
    let near = |p: &[f64; 2], line: &[[f64; 2]]| {
        (0..line.len()).any(|i| {
            let (s, t) = (line[i], line[(i + 1) % line.len()]);
            segment_distance(*p, s, t) < 2.0 * LOOP_CLOSE_M
        })
    };
    a.iter().all(|p| near(p, b)) && b.iter().all(|p| near(p, a))
}

fn segment_distance(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let l2 = dx * dx + dy * dy;
    let t = if l2 > 0.0 {
        (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p[0] - a[0] - t * dx).hypot(p[1] - a[1] - t * dy)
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
        let mut ds = s - last;
        if ds > length / 2.0 {
            ds -= length;
        } else if ds < -length / 2.0 {
            ds += length;
        }
        (last, progress) = (s, progress + ds);
        if progress >= length { Err(None) } else { Ok(()) }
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
