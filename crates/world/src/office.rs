//! The built-in world `office`, modelled on the paper's building.
//!
//! The building is a corridor graph: corridors along the edges below, as wide as its
//! [`OfficeDimensions`] say ([`CORRIDOR_WIDTH`] by default; the first office had 4 m), drawn at
//! 5 cm cells, between solid office blocks. Corridor centres lie on the lines x, y ∈
//! {0, 7, 21, 28} m plus one diagonal, giving a loop round the building, eight T
//! junctions on its outside, four crossings inside and a Y junction at each end of the
//! diagonal (a branch at 45°). Along every circuit, consecutive junctions are at most
//! 15 m apart. Door recesses (1 m × 0.3 m) are cut into the walls here and there.
//!
//! Annotations are derived from the same graph: junctions with their branch directions,
//! named starts in the middle of corridors, and every circuit that the leftmost- or
//! rightmost-branch rule traces (faces of the planar graph), the outer ones being the tours.

use crate::annotations::{
    Annotations, Circuit, FORMAT, Junction, JunctionKind, Sense, StartRegion, TurnRule,
};
use crate::mapfile::OccupancyMap;

/// Cell size of the office, metres.
pub const RESOLUTION: f64 = 0.05;
/// The default corridor width, metres (the derivation is in `docs/experiment.md`).
pub const CORRIDOR_WIDTH: f64 = 4.0;
/// The first office's corridor width, metres (kept as the world `office-4m`).
pub const FIRST_CORRIDOR_WIDTH: f64 = 4.0;
/// The corridor widths the generator accepts, metres: the robot (0.511 m long) must turn in
/// a corridor, and the office blocks between corridors (7 m apart) must stay solid.
pub const CORRIDOR_WIDTHS: std::ops::RangeInclusive<f64> = 1.5..=5.0;
/// Free margin of solid wall around the building, metres.
const MARGIN: f64 = 1.0;
/// How far a junction region reaches beyond the crossing square, metres (the approach).
const JUNCTION_APPROACH: f64 = 1.5;

/// The office's dimensions, the parameters of its generator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OfficeDimensions {
    /// Corridor width, metres, within [`CORRIDOR_WIDTHS`].
    pub corridor_width: f64,
}

impl Default for OfficeDimensions {
    fn default() -> Self {
        OfficeDimensions {
            corridor_width: CORRIDOR_WIDTH,
        }
    }
}

/// Junction and corner points of the corridor graph, metres.
const NODES: &[[f64; 2]] = &[
    [0.0, 0.0],   // 0 corner SW
    [7.0, 0.0],   // 1
    [21.0, 0.0],  // 2
    [28.0, 0.0],  // 3 corner SE
    [0.0, 7.0],   // 4
    [7.0, 7.0],   // 5
    [11.0, 7.0],  // 6 Y
    [21.0, 7.0],  // 7
    [28.0, 7.0],  // 8
    [21.0, 17.0], // 9 Y
    [0.0, 21.0],  // 10
    [7.0, 21.0],  // 11
    [21.0, 21.0], // 12
    [28.0, 21.0], // 13
    [0.0, 28.0],  // 14 corner NW
    [7.0, 28.0],  // 15
    [21.0, 28.0], // 16
    [28.0, 28.0], // 17 corner NE
];

/// Corridors as pairs of node indices.
const EDGES: &[(usize, usize)] = &[
    (0, 1),
    (1, 2),
    (2, 3),
    (4, 5),
    (5, 6),
    (6, 7),
    (7, 8),
    (10, 11),
    (11, 12),
    (12, 13),
    (14, 15),
    (15, 16),
    (16, 17),
    (0, 4),
    (4, 10),
    (10, 14),
    (1, 5),
    (5, 11),
    (11, 15),
    (2, 7),
    (7, 9),
    (9, 12),
    (12, 16),
    (3, 8),
    (8, 13),
    (13, 17),
    (6, 9),
];

/// Door recesses: a point on a corridor's centre line and the outward normal of the wall
/// (half a corridor away) the recess is cut into, metres. (The first office listed an eighth
/// at (14, 19) cut toward the corridor, which carved nothing; it is left out.)
const RECESSES: [([f64; 2], [f64; 2]); 7] = [
    ([3.5, 0.0], [0.0, -1.0]),
    ([14.0, 0.0], [0.0, -1.0]),
    ([28.0, 3.5], [1.0, 0.0]),
    ([28.0, 14.0], [1.0, 0.0]),
    ([14.0, 28.0], [0.0, 1.0]),
    ([24.5, 28.0], [0.0, 1.0]),
    ([0.0, 14.0], [-1.0, 0.0]),
];

/// Named starts: corridor, fraction along it.
const STARTS: [(&str, usize, usize, f64); 8] = [
    ("south", 2, 1, 0.5),
    ("south-west", 1, 0, 0.5),
    ("west", 4, 10, 0.5),
    ("north-west", 14, 15, 0.5),
    ("north", 15, 16, 0.5),
    ("east", 13, 8, 0.5),
    ("centre", 5, 11, 0.5),
    ("diagonal", 6, 9, 0.5),
];

/// The office's occupancy map and annotations, of the given dimensions.
///
/// # Panics
///
/// If the corridor width is outside [`CORRIDOR_WIDTHS`] (callers check user input first).
pub fn office(dimensions: OfficeDimensions) -> (OccupancyMap, Annotations) {
    assert!(
        CORRIDOR_WIDTHS.contains(&dimensions.corridor_width),
        "corridor width {} m",
        dimensions.corridor_width
    );
    let half = 0.5 * dimensions.corridor_width;
    (rasterise(EDGES, half), annotate(EDGES, half))
}

/// Draws the corridors (half-width `half`) and recesses as free cells into solid ground.
fn rasterise(edges: &[(usize, usize)], half: f64) -> OccupancyMap {
    let lo = -half - MARGIN;
    let hi = 28.0 + half + MARGIN;
    let cells = ((hi - lo) / RESOLUTION).round() as usize;
    let mut occupied = vec![true; cells * cells];
    let mut carve = |centre: [f64; 2], along: [f64; 2], half_len: f64, half_wid: f64| {
        // Only cells within the rectangle's bounding circle can be inside it.
        let reach = half_len.hypot(half_wid);
        let span = |c: f64| {
            let lo_cell = ((c - reach - lo) / RESOLUTION).floor().max(0.0) as usize;
            let hi_cell = (((c + reach - lo) / RESOLUTION).ceil() as usize).min(cells);
            lo_cell..hi_cell
        };
        for y in span(centre[1]) {
            for x in span(centre[0]) {
                let px = lo + (x as f64 + 0.5) * RESOLUTION - centre[0];
                let py = lo + (y as f64 + 0.5) * RESOLUTION - centre[1];
                let u = px * along[0] + py * along[1];
                let v = -px * along[1] + py * along[0];
                if u.abs() <= half_len && v.abs() <= half_wid {
                    occupied[y * cells + x] = false;
                }
            }
        }
    };
    for &(a, b) in edges {
        let (p, q) = (NODES[a], NODES[b]);
        let len = (q[0] - p[0]).hypot(q[1] - p[1]);
        let along = [(q[0] - p[0]) / len, (q[1] - p[1]) / len];
        let axis_aligned = along[0].abs() < 1e-9 || along[1].abs() < 1e-9;
        // Square caps close the corners of axis-aligned corridors; a diagonal's square
        // cap would poke into the walls of the corridor it joins, so it ends flat.
        let cap = if axis_aligned { half } else { 0.0 };
        let mid = [0.5 * (p[0] + q[0]), 0.5 * (p[1] + q[1])];
        carve(mid, along, 0.5 * len + cap, half);
    }
    for (line, normal) in RECESSES {
        let depth = half + 0.15;
        let inward = [line[0] + depth * normal[0], line[1] + depth * normal[1]];
        carve(inward, [normal[1], -normal[0]], 0.5, 0.15);
    }
    OccupancyMap::from_occupancy(cells, cells, RESOLUTION, [lo, lo, 0.0], &occupied)
}

fn heading(a: [f64; 2], b: [f64; 2]) -> f64 {
    (b[1] - a[1]).atan2(b[0] - a[0])
}

fn neighbours(edges: &[(usize, usize)], n: usize) -> Vec<usize> {
    edges
        .iter()
        .filter_map(|&(a, b)| {
            if a == n {
                Some(b)
            } else if b == n {
                Some(a)
            } else {
                None
            }
        })
        .collect()
}

fn annotate(edges: &[(usize, usize)], half: f64) -> Annotations {
    let mut junctions = Vec::new();
    for (n, &centre) in NODES.iter().enumerate() {
        let nb = neighbours(edges, n);
        if nb.len() < 3 {
            continue;
        }
        let mut branches: Vec<f64> = nb
            .iter()
            .map(|&m| heading(centre, NODES[m]).to_degrees())
            .collect();
        branches.sort_by(f64::total_cmp);
        let diagonal = branches
            .iter()
            .any(|d| (d.rem_euclid(90.0) - 45.0).abs() < 1.0);
        let kind = match (nb.len(), diagonal) {
            (3, false) => JunctionKind::T,
            (3, true) => JunctionKind::Y,
            _ => JunctionKind::X,
        };
        junctions.push(Junction {
            name: format!("J{}", junctions.len() + 1),
            kind,
            centre,
            radius: half + JUNCTION_APPROACH,
            branches_deg: branches,
        });
    }
    let mut circuits = Vec::new();
    for rule in [TurnRule::Leftmost, TurnRule::Rightmost] {
        let mut faces = trace_faces(edges, rule);
        // Stable, readable names: the tour first, then blocks by their first corner.
        faces.sort_by(|a, b| a.1.total_cmp(&b.1));
        let mut block = 0;
        for (points, area) in faces {
            let sense = if area < 0.0 { Sense::Cw } else { Sense::Ccw };
            let tour = matches!(
                (rule, sense),
                (TurnRule::Leftmost, Sense::Cw) | (TurnRule::Rightmost, Sense::Ccw)
            );
            circuits.push(Circuit::traced(rule, sense, tour, points, &mut block));
        }
    }
    let starts = STARTS
        .iter()
        .map(|&(name, a, b, f)| {
            let (p, q) = (NODES[a], NODES[b]);
            StartRegion {
                name: name.to_string(),
                centre: [p[0] + f * (q[0] - p[0]), p[1] + f * (q[1] - p[1])],
                heading_deg: heading(p, q).to_degrees(),
            }
        })
        .collect();
    Annotations {
        format: FORMAT.to_string(),
        junctions,
        starts,
        circuits,
        open_areas: Vec::new(),
    }
}

/// Every closed walk that always takes the leftmost (or rightmost) branch, with its signed
/// area (negative = clockwise). The walk lists every node it passes, corners included.
fn trace_faces(edges: &[(usize, usize)], rule: TurnRule) -> Vec<(Vec<[f64; 2]>, f64)> {
    let mut used = std::collections::HashSet::new();
    let mut faces = Vec::new();
    for &(a, b) in edges {
        for (from, to) in [(a, b), (b, a)] {
            if used.contains(&(from, to)) {
                continue;
            }
            let mut walk = Vec::new();
            let (mut u, mut v) = (from, to);
            while used.insert((u, v)) {
                walk.push(u);
                let incoming = heading(NODES[u], NODES[v]);
                let turn = |w: &usize| {
                    let t = heading(NODES[v], NODES[*w]) - incoming;
                    let t = (t + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
                        - std::f64::consts::PI;
                    // A U-turn is the last resort for either rule.
                    if *w == u { f64::NAN } else { t }
                };
                let options = neighbours(edges, v);
                let next = options
                    .iter()
                    .filter(|w| !turn(w).is_nan())
                    .max_by(|x, y| match rule {
                        TurnRule::Leftmost => turn(x).total_cmp(&turn(y)),
                        TurnRule::Rightmost => turn(y).total_cmp(&turn(x)),
                    })
                    .copied()
                    .unwrap_or(u);
                (u, v) = (v, next);
            }
            let points: Vec<[f64; 2]> = walk.iter().map(|&n| NODES[n]).collect();
            let area = points
                .iter()
                .zip(points.iter().cycle().skip(1))
                .map(|(p, q)| p[0] * q[1] - q[0] * p[1])
                .sum::<f64>()
                * 0.5;
            faces.push((points, area));
        }
    }
    faces
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn office_has_the_junctions_the_paper_needs() {
        let (_, a) = office(OfficeDimensions::default());
        let count = |k| a.junctions.iter().filter(|j| j.kind == k).count();
        assert_eq!(count(JunctionKind::T), 8);
        assert_eq!(count(JunctionKind::Y), 2);
        assert_eq!(count(JunctionKind::X), 4);
        assert!(a.tour(Sense::Cw).is_some() && a.tour(Sense::Ccw).is_some());
    }

    #[test]
    fn junctions_are_at_most_15_m_apart_along_every_circuit() {
        let (_, a) = office(OfficeDimensions::default());
        for c in &a.circuits {
            let total = c.length();
            let mut marks: Vec<f64> = a
                .junctions
                .iter()
                .filter_map(|j| {
                    let (s, d) = c.project(j.centre);
                    (d < 1e-6).then_some(s)
                })
                .collect();
            marks.sort_by(f64::total_cmp);
            assert!(marks.len() >= 2, "{}", c.name);
            let mut gaps: Vec<f64> = marks.windows(2).map(|w| w[1] - w[0]).collect();
            gaps.push(total - marks.last().unwrap() + marks[0]);
            let worst = gaps.iter().cloned().fold(0.0, f64::max);
            assert!(worst <= 15.0 + 1e-9, "{}: gap {worst} m", c.name);
        }
    }

    #[test]
    fn corridors_are_as_wide_as_asked_and_starts_are_free() {
        for width in [2.5, 3.2, 3.6, 4.0] {
            let half = width / 2.0;
            let (map, a) = office(OfficeDimensions {
                corridor_width: width,
            });
            let g = crate::Geometry::new(&map, true);
            for s in &a.starts {
                let c = g.clearance(s.centre);
                assert!(
                    (half - 0.1..=half + 0.1).contains(&c),
                    "{width} m, {}: clearance {c}",
                    s.name
                );
            }
            for j in &a.junctions {
                assert!((j.radius - (half + JUNCTION_APPROACH)).abs() < 1e-12);
            }
        }
    }
}
