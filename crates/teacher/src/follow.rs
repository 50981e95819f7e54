//! The follower's law: keep one side's boundary at a distance, and turn where the boundary
//! turns.
//!
//! A follower sees what a scanner all round it would see: [`RING_BEAMS`] ranges out to
//! [`RING_RANGE_M`], cast on the map from its pose ([`Ring::cast`]), and nothing else — no
//! route, no annotations. The boundary it keeps to is the chain of hits on one side (left or
//! right); gaps in it narrower than [`PASSAGE_MIN_M`] (doors) are bridged, so the follower
//! passes them by, and wider ones (corridors, halls) are openings it turns into. A wall
//! straight ahead is part of the boundary too: the follower turns away from it. Round the
//! end of a dead end the boundary goes on, and so does the follower.
//!
//! The law ([`heading`]), each step: Q is the point of the kept boundary nearest to a
//! look-ahead point A, [`LOOKAHEAD_M`] ahead of the robot (or half-way to a wall ahead
//! nearer than that); n is the unit vector from Q to A. The heading follows the boundary's
//! tangent at Q (n turned a quarter toward the travel direction, the boundary on the kept
//! side), turned toward the boundary by [`GAIN`] × (|QA| − keep) — away from it when A is
//! too near. Along a straight wall that holds the line; at a wall ahead Q moves onto it and
//! the follower turns away; past the end of a wall it circles the wall's end.
//!
//! Configuration, with defaults: [`RING_BEAMS`] 180, [`RING_RANGE_M`] 4 m,
//! [`PASSAGE_MIN_M`] 1.2 m, [`LOOKAHEAD_M`] 0.5 m, [`FRONT_WEIGHT`] 1.5, [`SWITCH_M`] 1 m,
//! [`GAIN`] 1 /m.

use robot::Pose;
use world::Geometry;
use world::plane::closest_on_segment;

/// Beams of the ring a follower sees, all round (2° apart).
pub const RING_BEAMS: usize = 180;
/// How far it sees, metres: twice the widest wall distance kept, and a corner's approach.
pub const RING_RANGE_M: f64 = 4.0;
/// Gaps in a boundary narrower than this are bridged, metres: passages a follower does not
/// take (doors; [`world::annotate::PASSAGE_MIN_M`], the one limit for followers and the
/// corridors their routes should cover). Every opening at least this wide is one the
/// follower turns into.
pub const PASSAGE_MIN_M: f64 = world::annotate::PASSAGE_MIN_M;
/// The look-ahead point's distance ahead of the robot, metres: near enough to hold a line
/// in a 1.2 m passage, far enough to see a corner a little before it.
pub const LOOKAHEAD_M: f64 = 0.5;
/// A wall straight ahead counts as this many times farther than it is ([`Ring::nearest`]):
/// it is turned from only once nearer than the kept side is kept, so that an opening on the
/// kept side (a junction's branch) is taken before the wall across the junction is met.
pub const FRONT_WEIGHT: f64 = 1.5;
/// A point on another wall than the one kept at the last step counts this much farther
/// ([`Ring::nearest_in_view`]), metres: about the reach of a corner's turn.
pub const SWITCH_M: f64 = 1.0;
/// The wall kept at the last step is lost when no hit is this near its point, metres (a
/// step moves the robot at most 0.05 m).
const FOCUS_LOST_M: f64 = 0.3;
/// Gain of the distance error, per metre: 1 m too far turns 45° toward the boundary.
pub const GAIN: f64 = 1.0;
/// Points this close to the robot's axis, ahead of it, are straight ahead (the body's
/// half-width, 0.2 m, and a margin), metres.
pub const AHEAD_HALF_WIDTH_M: f64 = 0.35;

/// Which boundary a follower keeps to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    /// The boundary on its left.
    Left,
    /// The boundary on its right.
    Right,
}

impl Side {
    /// +1 for left, −1 for right (the sign of y on that side, in the robot's frame).
    fn sign(self) -> f64 {
        match self {
            Side::Left => 1.0,
            Side::Right => -1.0,
        }
    }
}

/// The boundary a follower sees: hit points in its own frame (x ahead, y left), in angular
/// order (`None` where a beam reached [`RING_RANGE_M`]), and how they join into walls.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Ring {
    points: Vec<Option<[f64; 2]>>,
    /// Per beam, the beam its wall goes on to: the next one, or across a gap narrower than
    /// [`PASSAGE_MIN_M`] to the first hit beyond it.
    links: Vec<Option<usize>>,
    /// Per beam, the beam whose wall goes on to it (the inverse of `links`).
    back: Vec<Option<usize>>,
    /// Beams that see through such a gap (the room behind a door): not the boundary.
    hidden: Vec<bool>,
}

/// A gap is looked across over at most this many beams (60°).
const BRIDGE_BEAMS: usize = RING_BEAMS / 6;

impl Ring {
    /// The ring of `points` (one per beam, in angular order).
    pub fn new(points: Vec<Option<[f64; 2]>>) -> Ring {
        let n = points.len();
        let range = |p: [f64; 2]| p[0].hypot(p[1]);
        let mut links = vec![None; n];
        let mut hidden = vec![false; n];
        for k in 0..n {
            let Some(a) = points[k] else { continue };
            // The farthest beam within reach whose hit is nearer than PASSAGE_MIN_M to this
            // one, with every beam between seeing farther than both: a door's two sides seen
            // from aslant, the room behind it between them.
            let across = (1..BRIDGE_BEAMS.min(n)).rev().find_map(|m| {
                let j = (k + m) % n;
                let b = points[j]?;
                let behind = (1..m)
                    .all(|i| points[(k + i) % n].is_none_or(|c| range(c) > range(a).max(range(b))));
                (dist(a, b) < PASSAGE_MIN_M && (m == 1 || behind)).then_some((m, j))
            });
            if let Some((m, j)) = across {
                links[k] = Some(j);
                (1..m).for_each(|i| hidden[(k + i) % n] = true);
            }
        }
        for k in 0..n {
            if hidden[k] {
                links[k] = None;
            }
        }
        let mut back = vec![None; n];
        for (k, link) in links.iter().enumerate() {
            if let Some(j) = *link
                && !hidden[j]
            {
                back[j] = Some(k);
            }
        }
        Ring {
            points,
            links,
            back,
            hidden,
        }
    }

    /// What a follower at `pose` sees of `geometry`.
    pub fn cast(geometry: &Geometry, pose: &Pose) -> Ring {
        let directions: Vec<[f64; 2]> = (0..RING_BEAMS)
            .map(|k| {
                let (s, c) = (k as f64 * std::f64::consts::TAU / RING_BEAMS as f64).sin_cos();
                [c, s]
            })
            .collect();
        let mut ranges = vec![0.0; RING_BEAMS];
        geometry.cast_fan(
            [pose.x, pose.y],
            pose.theta,
            &directions,
            RING_RANGE_M,
            &mut ranges,
        );
        Ring::new(
            directions
                .iter()
                .zip(&ranges)
                .map(|(d, &r)| (r < RING_RANGE_M - 1e-6).then(|| [d[0] * r, d[1] * r]))
                .collect(),
        )
    }

    /// The hits the boundary is made of (those not seen through a narrow gap).
    fn visible(&self, k: usize) -> Option<[f64; 2]> {
        self.points[k].filter(|_| !self.hidden[k])
    }

    /// The boundary's pieces, with the beam each starts at: a hit joined to the one its wall
    /// goes on to, or alone.
    fn pieces(&self) -> impl Iterator<Item = (usize, [f64; 2], [f64; 2])> + '_ {
        (0..self.points.len()).filter_map(move |k| {
            let a = self.visible(k)?;
            let b = self.links[k].and_then(|j| self.points[j]).unwrap_or(a);
            Some((k, a, b))
        })
    }

    /// The beams of `side`'s wall: from the beam square to that side round toward the front
    /// and on across it, as long as the wall goes on. A wall ahead on them is the kept wall
    /// turning (an inside corner); one off them (the far side of an opening, the tip of a
    /// block across a junction) is not the boundary kept.
    fn kept_wall(&self, side: Side) -> Vec<bool> {
        let n = self.points.len();
        let mut kept = vec![false; n];
        let start = match side {
            Side::Left => n / 4,
            Side::Right => 3 * n / 4,
        };
        let mut k = start;
        if self.visible(k).is_none() {
            return kept;
        }
        kept[k] = true;
        // Toward the front: clockwise (down the beams) on the left, up them on the right.
        while let Some(next) = match side {
            Side::Left => self.back[k],
            Side::Right => self.links[k],
        } {
            let turned = match side {
                Side::Left => (start + n - next) % n,
                Side::Right => (next + n - start) % n,
            };
            if kept[next] || turned > n / 2 {
                break;
            }
            kept[next] = true;
            k = next;
        }
        kept
    }

    /// The point of `side`'s boundary nearest to `from`, among the boundary on that side of
    /// the robot and the kept wall where it lies straight ahead (within
    /// [`AHEAD_HALF_WIDTH_M`] of the robot's axis, counted [`FRONT_WEIGHT`] times farther):
    /// a right follower turns from the wall its right wall runs into, but not from the far
    /// side of an opening on its left.
    pub fn nearest(&self, side: Side, from: [f64; 2]) -> Option<[f64; 2]> {
        self.nearest_in_view(side, from, None)
    }

    /// [`Ring::nearest`], keeping to the wall of `focus` (the point kept at the last step): a
    /// point on another wall (another chain of joined pieces) counts [`SWITCH_M`] farther,
    /// so a follower rounding the end of a wall keeps to it, rather than jumping to the next
    /// wall's corner across the opening.
    pub fn nearest_in_view(
        &self,
        side: Side,
        from: [f64; 2],
        focus: Option<[f64; 2]>,
    ) -> Option<[f64; 2]> {
        let s = side.sign();
        let kept = self.kept_wall(side);
        let chains = self.chains();
        let focused = focus.and_then(|f| {
            self.pieces()
                .map(|(k, a, b)| (k, dist(closest_on_segment(f, a, b), f)))
                .filter(|&(_, d)| d < FOCUS_LOST_M)
                .min_by(|x, y| x.1.total_cmp(&y.1))
                .map(|(k, _)| chains[k])
        });
        let apparent = |(k, q): &(usize, [f64; 2])| {
            let d = dist(*q, from);
            let seen = if s * q[1] > 0.0 { d } else { FRONT_WEIGHT * d };
            let other = focused.is_some_and(|c| chains[*k] != c);
            seen + if other { SWITCH_M } else { 0.0 }
        };
        self.pieces()
            .filter_map(|(k, a, b)| {
                let q = closest_on_segment(from, a, b);
                let ahead = q[1].abs() < AHEAD_HALF_WIDTH_M && q[0] > 0.0;
                let on_kept = kept[k] && self.links[k].is_none_or(|j| kept[j]);
                (s * q[1] > 0.0 || (ahead && on_kept)).then_some((k, q))
            })
            .min_by(|p, q| apparent(p).total_cmp(&apparent(q)))
            .map(|(_, q)| q)
    }

    /// Per beam, the wall it is part of (beams whose walls go on one to the next share a
    /// number).
    fn chains(&self) -> Vec<usize> {
        let n = self.points.len();
        let mut chain: Vec<usize> = (0..n).collect();
        fn root(chain: &mut [usize], mut k: usize) -> usize {
            while chain[k] != k {
                chain[k] = chain[chain[k]];
                k = chain[k];
            }
            k
        }
        for k in 0..n {
            if let Some(j) = self.links[k] {
                let (a, b) = (root(&mut chain, k), root(&mut chain, j));
                chain[a.max(b)] = a.min(b);
            }
        }
        (0..n).map(|k| root(&mut chain, k)).collect()
    }

    /// The free way straight ahead: the nearest hit within [`AHEAD_HALF_WIDTH_M`] of the
    /// robot's axis, metres ([`RING_RANGE_M`] when none).
    pub fn ahead(&self) -> f64 {
        self.points
            .iter()
            .flatten()
            .filter(|p| p[0] > 0.0 && p[1].abs() < AHEAD_HALF_WIDTH_M)
            .map(|p| p[0])
            .fold(RING_RANGE_M, f64::min)
    }

    /// Whether `side`'s boundary runs unbroken from beside the robot to straight ahead of it
    /// (no gap as wide as [`PASSAGE_MIN_M`] between): a wall ahead is then an inside corner
    /// of the kept wall, not the far side of a junction with a branch on the kept side.
    pub fn closed_ahead(&self, side: Side) -> bool {
        let kept = self.kept_wall(side);
        kept[0]
    }

    /// The passage's width across the robot, if both its sides are seen within `max`
    /// metres: the nearest hits left and right, within 45° of square to the robot's axis.
    pub fn width(&self, max: f64) -> Option<f64> {
        let side = |s: f64| {
            self.points
                .iter()
                .flatten()
                .filter(|p| s * p[1] > 0.0 && p[0].abs() < 0.5 && p[1].abs() > p[0].abs())
                .map(|p| p[1].abs())
                .fold(f64::INFINITY, f64::min)
        };
        let width = side(1.0) + side(-1.0);
        (width < max).then_some(width)
    }
}

/// The heading (robot frame, radians) that keeps `side`'s boundary at `keep` metres (see the
/// module docs); `None` where no boundary is seen.
pub fn heading(ring: &Ring, side: Side, keep: f64) -> Option<f64> {
    follow(ring, side, keep, None).map(|(heading, _)| heading)
}

/// [`heading`] with the point kept at the last step (`focus`, in this step's frame), and the
/// point kept now.
pub fn follow(
    ring: &Ring,
    side: Side,
    keep: f64,
    focus: Option<[f64; 2]>,
) -> Option<(f64, [f64; 2])> {
    let a = [LOOKAHEAD_M.min(ring.ahead() / 2.0), 0.0];
    let q = ring.nearest_in_view(side, a, focus)?;
    let d = dist(q, a);
    if d < 1e-9 {
        return None;
    }
    let n = [(a[0] - q[0]) / d, (a[1] - q[1]) / d];
    let along = match side {
        Side::Left => [-n[1], n[0]],
        Side::Right => [n[1], -n[0]],
    };
    let toward = (GAIN * (d - keep)).clamp(-1.5, 1.5);
    let h = [along[0] - toward * n[0], along[1] - toward * n[1]];
    Some((h[1].atan2(h[0]), q))
}

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The hits of a straight wall `d` metres to the left (y = d), seen out to the range,
    /// with `behind` (x from, x to, depth): a gap in it through which a wall `depth` metres
    /// farther is seen (a door into a room), or nothing (an opening) for a depth of 0.
    fn wall_left(d: f64, gap: Option<(f64, f64, f64)>) -> Ring {
        Ring::new(
            (0..RING_BEAMS)
                .map(|k| {
                    let a = k as f64 * std::f64::consts::TAU / RING_BEAMS as f64;
                    let (s, c) = a.sin_cos();
                    let at = |y: f64| (s > 0.0 && y / s < RING_RANGE_M).then(|| [c * y / s, y]);
                    let p = at(d)?;
                    match gap {
                        Some((from, to, depth)) if p[0] > from && p[0] < to => {
                            (depth > 0.0).then(|| at(d + depth)).flatten()
                        }
                        _ => Some(p),
                    }
                })
                .collect(),
        )
    }

    #[test]
    fn along_a_wall_the_line_kept_is_held_and_an_error_turns_back_to_it() {
        let on = heading(&wall_left(1.3, None), Side::Left, 1.3).unwrap();
        assert!(on.abs() < 1e-9, "{on}");
        let far = heading(&wall_left(2.3, None), Side::Left, 1.3).unwrap();
        assert!((far - std::f64::consts::FRAC_PI_4).abs() < 1e-9, "{far}");
        let near = heading(&wall_left(0.8, None), Side::Left, 1.3).unwrap();
        assert!(near < 0.0, "{near}");
        // Kept on the right, the left wall is not the boundary.
        assert_eq!(heading(&wall_left(1.3, None), Side::Right, 1.3), None);
    }

    #[test]
    fn a_door_in_the_wall_is_bridged_and_an_opening_is_not() {
        // A 0.9 m door ahead on the left, with or without the room behind it in view (seen
        // aslant, the room's far wall lies between the door's two sides).
        for depth in [0.0, 2.0] {
            let door = wall_left(1.0, Some((0.2, 1.1, depth)));
            let beside = door.nearest(Side::Left, [0.65, 0.0]).unwrap();
            // On the bridge across the door, square to the point asked from.
            assert!(
                (beside[0] - 0.65).abs() < 0.05 && (beside[1] - 1.0).abs() < 0.05,
                "depth {depth}: {beside:?}"
            );
        }
        let opening = wall_left(1.0, Some((-1.0, 3.0, 0.0)));
        let corner = opening.nearest(Side::Left, [0.5, 0.0]).unwrap();
        assert!(corner[0] < -0.9 || corner[0] > 2.9, "{corner:?}");
    }
}
