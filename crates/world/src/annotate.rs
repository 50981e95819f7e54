//! Annotations derived from a map: corridors, junctions, open areas, circuits and starts.
//!
//! The method (docs/annotate.md tells it at length), on the geometry's distance field:
//!
//! 1. **Where the robot fits**: the cells at least [`AnnotateOptions::clearance_m`] from
//!    any obstacle. Of their 8-connected regions, the largest that does not touch the map's
//!    edge is the building (free space touching the edge is the outside of a line drawing);
//!    the others are reported and left out.
//! 2. **Blocks too small to go round**: an obstacle region inside the building smaller than
//!    [`AnnotateOptions::min_block_m2`] (grown by the clearance: a pillar, furniture, SLAM
//!    noise) is filled, so no circuit runs round it.
//! 3. **Skeleton**: distance-ordered homotopic thinning — cells nearest the walls go
//!    first, a cell goes only if that keeps the region's topology (a simple point, 8-connected
//!    region, 4-connected background) — with no end points kept, so every stub, door
//!    recess and dead-end corridor shrinks away and what remains is one-cell-wide loops
//!    along the corridors' middles.
//! 4. **Graph**: skeleton cells with three or more neighbours are junction seeds; the
//!    chains between them are corridors. Two seeds joined by a corridor shorter than the
//!    clearance at either (inside one another's widest circle) are one junction.
//! 5. **Junctions**: each corridor's centre line near a junction is fitted (principal axis)
//!    over up to [`AnnotateOptions::fit_length_m`] of its straight part (where the corridor
//!    is no wider than usual); that gives the branch directions, and the junction's centre is
//!    the point nearest all branch lines (the lines' crossing: the skeleton's own branch
//!    point sits off-centre, by metres at a 45° junction). Kind: four or more branches X;
//!    three with two less than 67.5° apart Y; else T. Radius: 1.75 corridor half-widths
//!    (the crossing square's corner at √2 plus an approach), as the office's 3.5 m.
//! 6. **Open areas**: cells whose clearance exceeds [`AnnotateOptions::open_factor`] times
//!    the median corridor half-width.
//! 7. **Circuits**: every closed walk taking the leftmost (or rightmost) branch at each
//!    junction, as the office's; the largest clockwise leftmost walk and counter-clockwise
//!    rightmost walk go round the building's outside and are its tours.
//! 8. **Starts**: the middle of every corridor at least [`MIN_START_CORRIDOR_M`] long, named
//!    by its compass direction from the building's centre, heading along the clockwise tour.
//!
//! Everything is deterministic: the same map and options give the same file, byte for byte.

use crate::annotations::{
    Annotations, Circuit, FORMAT, Junction, JunctionKind, OpenArea, Sense, StartRegion, TurnRule,
};
use crate::geometry::Geometry;
use crate::mapfile::OccupancyMap;
use crate::plane::segment_distance;
use std::f64::consts::{PI, TAU};

/// Corridors shorter than this get no named start, metres.
pub const MIN_START_CORRIDOR_M: f64 = 2.0;
/// A corridor longer than this gets a start per this many metres.
pub const START_SPACING_M: f64 = 20.0;
/// The most cells a map may have to be annotated (a 4000 × 4000 map: 10 s or so).
pub const MAX_CELLS: usize = 16_000_000;
/// Junction radius in corridor half-widths: the crossing square's corner (√2) and an
/// approach; the office's 4 m corridors get its 3.5 m.
const RADIUS_PER_HALF_WIDTH: f64 = 1.75;
/// Three branches with two closer than this are a Y, degrees.
const Y_ANGLE_DEG: f64 = 67.5;
/// A corridor cell is on the straight part when its clearance is at most this share, or
/// [`STRAIGHT_CELLS`] cells if more, above the corridor's usual (lower quartile) half-width:
/// where a corridor meets a junction or bends, the skeleton curves away from the centre line
/// and its clearance grows by as much as it strays.
const STRAIGHT_SLACK: f64 = 0.03;
/// See [`STRAIGHT_SLACK`].
const STRAIGHT_CELLS: f64 = 2.0;
/// A branch's fitted direction gives way to the direction in which its corridor leaves the
/// junction's region when the two differ by more than this, degrees.
const EXIT_DISAGREEMENT_DEG: f64 = 30.0;
/// Circuit polylines are simplified to within this of the skeleton, metres.
const SIMPLIFY_M: f64 = 0.1;

/// The thresholds of [`annotate`], with defaults that work on the vendored maps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AnnotateOptions {
    /// Least distance from any obstacle for the robot to fit, metres. Default 0.35: the
    /// Pioneer's half-diagonal (0.32 m) and a little, so it can turn anywhere on the
    /// skeleton; a passage is at least 0.7 m wide (the hospital's doors are 0.8 m).
    pub clearance_m: f64,
    /// Obstacle regions smaller than this (grown by the clearance), square metres, are not
    /// blocks to go round. Default 4: a pillar or table up to about 1 m across.
    pub min_block_m2: f64,
    /// Free space wider than this many corridor half-widths is an open area. Default 2: a
    /// corridor's bend or crossing is up to √2 as wide (and a SLAM map's a little more).
    pub open_factor: f64,
    /// Length of a corridor's centre line fitted for a branch direction, metres. Default 3.
    pub fit_length_m: f64,
    /// How unknown cells are read (default: the fringe along walls is free, the rest an
    /// obstacle: [`crate::reading`]).
    pub unknown: crate::UnknownCells,
}

impl Default for AnnotateOptions {
    fn default() -> Self {
        AnnotateOptions {
            clearance_m: 0.35,
            min_block_m2: 4.0,
            open_factor: 2.0,
            fit_length_m: 3.0,
            unknown: crate::UnknownCells::default(),
        }
    }
}

/// Why a map could not be annotated. Each says what is missing.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum AnnotateError {
    /// An option out of range.
    #[error("{option}: {reason}")]
    Option {
        /// The option.
        option: &'static str,
        /// What is wrong.
        reason: String,
    },
    /// More cells than [`MAX_CELLS`].
    #[error("{width} x {height} cells is more than the {MAX_CELLS} cells annotation handles")]
    TooLarge {
        /// Cells per row.
        width: usize,
        /// Rows.
        height: usize,
    },
    /// The map is smaller than the robot.
    #[error(
        "{width} x {height} cells ({w_m:.2} x {h_m:.2} m) is smaller than a corridor the robot fits in ({need_m:.2} m wide)"
    )]
    TooSmall {
        /// Cells per row.
        width: usize,
        /// Rows.
        height: usize,
        /// Width, metres.
        w_m: f64,
        /// Height, metres.
        h_m: f64,
        /// Twice the clearance, metres.
        need_m: f64,
    },
    /// Every cell is free: no walls, so no corridors.
    #[error("every cell is free: no walls, so no corridors to annotate")]
    AllFree,
    /// No free cell at all.
    #[error("no free cell: the map is all obstacle or unknown")]
    NoFreeSpace,
    /// Free cells, but nowhere wide enough for the robot.
    #[error(
        "no corridor: the free space ({regions} region(s), widest {widest_m:.2} m across) is nowhere {need_m:.2} m wide, as the robot needs"
    )]
    TooNarrow {
        /// Free regions (8-connected).
        regions: usize,
        /// Twice the largest clearance found, metres.
        widest_m: f64,
        /// Twice the clearance asked for, metres.
        need_m: f64,
    },
}

/// What [`annotate`] found besides the annotations.
#[derive(Debug, Clone, PartialEq)]
pub struct AnnotateReport {
    /// Area where the robot fits in the building, square metres.
    pub building_m2: f64,
    /// Other regions where the robot fits, left out (the outside, unreachable rooms).
    pub regions_left_out: usize,
    /// Their area, square metres.
    pub left_out_m2: f64,
    /// Small obstacle regions filled (not blocks to go round).
    pub small_blocks_filled: usize,
    /// Length of the corridor skeleton kept (loops only), metres.
    pub skeleton_m: f64,
    /// Median corridor half-width along the skeleton, metres.
    pub corridor_half_width_m: f64,
    /// Things a user should know (no loop, so no circuits; …).
    pub warnings: Vec<String>,
    /// The middle of the building's passages at least [`PASSAGE_MIN_M`] wide (the ridge of its
    /// free space, every cell on it), each point with its clearance, metres: the corridors a
    /// map's routes should cover.
    pub corridor_ridge: Vec<([f64; 2], f64)>,
    /// Points of that ridge at least [`SEED_SPACING_M`] apart, the widest first: where a
    /// style's follower is started to find the loops it drives.
    pub seeds: Vec<[f64; 2]>,
}

/// Passages narrower than this are doors, not corridors, metres: a follower keeping its
/// distance from a wall passes them by (the Pioneer 3DX is 0.40 m wide; a person drives it
/// through a 0.8 m door, but a follower 0.6 m off each side of its line does not), and the
/// corridors a map's routes should cover are the wider ones.
pub const PASSAGE_MIN_M: f64 = 1.2;
/// Followers are started this far apart along the corridors' ridge, metres.
pub const SEED_SPACING_M: f64 = 12.0;

/// Annotations derived from a map, and what was found on the way.
#[derive(Debug, Clone, PartialEq)]
pub struct Annotated {
    /// The annotations (`bfuse-annotations/1`).
    pub annotations: Annotations,
    /// Areas, counts and warnings.
    pub report: AnnotateReport,
}

/// Derives junctions, open areas, circuits and starts from a map's free space.
///
/// # Errors
///
/// [`AnnotateError`] when an option is out of range, the map is too large, or the map has no
/// corridor where the robot fits (all free, all obstacle, only specks).
pub fn annotate(map: &OccupancyMap, options: &AnnotateOptions) -> Result<Annotated, AnnotateError> {
    check(options)?;
    if map.width.saturating_mul(map.height) > MAX_CELLS {
        return Err(AnnotateError::TooLarge {
            width: map.width,
            height: map.height,
        });
    }
    let (w_m, h_m) = (
        map.width as f64 * map.meta.resolution,
        map.height as f64 * map.meta.resolution,
    );
    if w_m.min(h_m) < 2.0 * options.clearance_m {
        return Err(AnnotateError::TooSmall {
            width: map.width,
            height: map.height,
            w_m,
            h_m,
            need_m: 2.0 * options.clearance_m,
        });
    }
    let occupied = crate::read_cells(map, options.unknown).occupied;
    if !occupied.contains(&false) {
        return Err(AnnotateError::NoFreeSpace);
    }
    if !occupied.contains(&true) {
        return Err(AnnotateError::AllFree);
    }
    let geometry = Geometry::from_cells(
        map.width,
        map.height,
        &occupied,
        map.meta.resolution,
        map.meta.origin,
    );
    Annotator::new(&geometry, &occupied, options).run()
}

fn check(o: &AnnotateOptions) -> Result<(), AnnotateError> {
    let positive = |option: &'static str, v: f64| {
        if v.is_finite() && v > 0.0 {
            Ok(())
        } else {
            Err(AnnotateError::Option {
                option,
                reason: format!("must be a positive number, got {v}"),
            })
        }
    };
    positive("clearance", o.clearance_m)?;
    positive("fit-length", o.fit_length_m)?;
    positive("open-factor", o.open_factor)?;
    if !(o.min_block_m2.is_finite() && o.min_block_m2 >= 0.0) {
        return Err(AnnotateError::Option {
            option: "min-block",
            reason: format!("must be 0 or more, got {}", o.min_block_m2),
        });
    }
    Ok(())
}

/// Offsets of the 8 neighbours in a padded grid, counter-clockwise from east.
fn neighbour_offsets(stride: usize) -> [isize; 8] {
    let s = stride as isize;
    [1, 1 + s, s, s - 1, -1, -1 - s, -s, 1 - s]
}

/// For each 8-neighbourhood (bit k = neighbour k, counter-clockwise from east) whether the
/// centre is a simple point: Yokoi's 8-connectivity number is 1.
fn simple_table() -> [bool; 256] {
    let mut table = [false; 256];
    for (bits, simple) in table.iter_mut().enumerate() {
        let x = |k: usize| 1 - ((bits >> (k % 8)) & 1) as i32; // complement
        let n8: i32 = [0, 2, 4, 6]
            .iter()
            .map(|&k| x(k) - x(k) * x(k + 1) * x(k + 2))
            .sum();
        *simple = n8 == 1;
    }
    table
}

/// A corridor between two skeleton nodes: its cells (padded indices), first and last on
/// the nodes.
#[derive(Debug, Clone)]
struct Edge {
    ends: [usize; 2],
    cells: Vec<usize>,
}

/// One end of a corridor at a junction: the corridor, which end, the branch direction.
#[derive(Debug, Clone, Copy)]
struct Branch {
    edge: usize,
    end: usize,
    direction: f64,
    /// The fitted centre line: a point on it and its unit direction.
    line: ([f64; 2], [f64; 2]),
}

/// A closed walk: corridors with the sense they are driven in (true: from their first end).
type Walk = Vec<(usize, bool)>;

#[derive(Debug, Clone)]
struct Node {
    /// A representative skeleton cell (the one with the largest clearance).
    cell: usize,
    centre: [f64; 2],
    branches: Vec<Branch>,
    radius: f64,
}

struct Annotator<'a> {
    geometry: &'a Geometry,
    options: &'a AnnotateOptions,
    width: usize,
    height: usize,
    stride: usize,
    res: f64,
    /// Clearance of each padded cell, cells (0 on obstacles and the border).
    dist: Vec<f32>,
    /// Whether each padded cell was an obstacle in the map.
    occupied: Vec<bool>,
    offsets: [isize; 8],
}

impl<'a> Annotator<'a> {
    fn new(geometry: &'a Geometry, occupied: &[bool], options: &'a AnnotateOptions) -> Self {
        let (width, height) = (geometry.width(), geometry.height());
        let stride = width + 2;
        let mut dist = vec![0.0f32; stride * (height + 2)];
        let mut padded = vec![true; stride * (height + 2)];
        for y in 0..height {
            for x in 0..width {
                let i = (y + 1) * stride + x + 1;
                dist[i] = geometry.distance_cells(x, y);
                padded[i] = occupied[y * width + x];
            }
        }
        Annotator {
            geometry,
            options,
            width,
            height,
            stride,
            res: geometry.resolution(),
            dist,
            occupied: padded,
            offsets: neighbour_offsets(stride),
        }
    }

    fn on_border(&self, i: usize) -> bool {
        let (x, y) = (i % self.stride, i / self.stride);
        x == 0 || y == 0 || x == self.width + 1 || y == self.height + 1
    }

    fn neighbour(&self, i: usize, k: usize) -> usize {
        (i as isize + self.offsets[k]) as usize
    }

    /// World coordinates of a padded cell's centre.
    fn point(&self, i: usize) -> [f64; 2] {
        let (x, y) = (i % self.stride, i / self.stride);
        self.geometry.cell_centre(x - 1, y - 1)
    }

    fn clearance_m(&self, i: usize) -> f64 {
        self.dist[i] as f64 * self.res
    }

    /// Labels the regions of cells where `inside` holds (8- or 4-connected): the label of
    /// each cell (u32::MAX outside) and each region's cells.
    fn regions(&self, inside: &[bool], eight: bool) -> (Vec<u32>, Vec<Vec<usize>>) {
        let mut label = vec![u32::MAX; inside.len()];
        let mut regions = Vec::new();
        let ks: &[usize] = if eight {
            &[0, 1, 2, 3, 4, 5, 6, 7]
        } else {
            &[0, 2, 4, 6]
        };
        let mut stack = Vec::new();
        for start in 0..inside.len() {
            if !inside[start] || label[start] != u32::MAX {
                continue;
            }
            let id = regions.len() as u32;
            let mut cells = Vec::new();
            label[start] = id;
            stack.push(start);
            while let Some(i) = stack.pop() {
                cells.push(i);
                if self.on_border(i) {
                    // Border cells are only ever in the outside region; no neighbours past it.
                    for k in ks.iter().copied() {
                        let n = i as isize + self.offsets[k];
                        if n >= 0 && (n as usize) < inside.len() {
                            let n = n as usize;
                            let (nx, ix) = (n % self.stride, i % self.stride);
                            if nx.abs_diff(ix) <= 1 && inside[n] && label[n] == u32::MAX {
                                label[n] = id;
                                stack.push(n);
                            }
                        }
                    }
                    continue;
                }
                for &k in ks {
                    let n = self.neighbour(i, k);
                    if inside[n] && label[n] == u32::MAX {
                        label[n] = id;
                        stack.push(n);
                    }
                }
            }
            regions.push(cells);
        }
        (label, regions)
    }

    fn run(self) -> Result<Annotated, AnnotateError> {
        let cell_area = self.res * self.res;
        let need = (self.options.clearance_m / self.res) as f32 + 0.5;
        let fits: Vec<bool> = self.dist.iter().map(|&d| d >= need).collect();
        let (label, regions) = self.regions(&fits, true);
        if regions.is_empty() {
            let free: Vec<bool> = self.occupied.iter().map(|o| !o).collect();
            let (_, free_regions) = self.regions(&free, true);
            let widest = self.dist.iter().copied().fold(0.0f32, f32::max) as f64 * self.res;
            return Err(AnnotateError::TooNarrow {
                regions: free_regions.len(),
                widest_m: 2.0 * widest,
                need_m: 2.0 * self.options.clearance_m,
            });
        }

        let (mut fg, filled) = self.skeleton(&fits);
        let building = self.building(&fg, &label, &regions);
        let left_out: usize = regions
            .iter()
            .enumerate()
            .filter(|&(r, _)| r != building)
            .map(|(_, c)| c.len())
            .sum();
        for (i, f) in fg.iter_mut().enumerate() {
            *f = *f && label[i] == building as u32;
        }
        let building_m2 = regions[building].len() as f64 * cell_area;
        let mut warnings = Vec::new();
        let (mut nodes, mut edges) = self.graph(&fg);
        self.simplify_graph(&mut nodes, &mut edges);
        if edges.is_empty() {
            warnings.push(
                "no corridor loop: the corridors close no circuit round a block, so the routes are the ways the styles' followers drive (round the walls, and open ways along the corridors)".to_string(),
            );
        }
        let half_widths: Vec<f64> = edges.iter().map(|e| self.half_width(e)).collect();
        self.place_junctions(&mut nodes, &edges, &half_widths);
        let mut all: Vec<f64> = edges
            .iter()
            .flat_map(|e| e.cells.iter().map(|&i| self.clearance_m(i)))
            .collect();
        let corridor_half_width_m = median(&mut all).unwrap_or(0.0);
        let skeleton_m: f64 = edges.iter().map(|e| self.length(&e.cells)).sum();

        let open_areas = self.open_areas(
            &fg_building(&regions[building], fits.len()),
            corridor_half_width_m,
        );
        let (circuits, tour_cw) = self.circuits(&nodes, &edges);
        let junctions = self.junctions(&nodes);
        let starts = self.starts(&edges, &tour_cw, &regions[building]);
        if !edges.is_empty() && junctions.is_empty() {
            warnings.push(
                "one loop and no junction: every style drives the same ring, and the judge has no turn to check".to_string(),
            );
        }
        Ok(Annotated {
            annotations: Annotations {
                format: FORMAT.to_string(),
                junctions,
                starts,
                circuits,
                open_areas,
            },
            report: AnnotateReport {
                building_m2,
                regions_left_out: regions.len() - 1,
                left_out_m2: left_out as f64 * cell_area,
                small_blocks_filled: filled,
                skeleton_m,
                corridor_half_width_m,
                warnings,
                corridor_ridge: self.ridge(&regions[building]),
                seeds: self.seeds(&regions[building]),
            },
        })
    }

    /// The ridge of the free space among `cells` where the passage is at least
    /// [`PASSAGE_MIN_M`] wide: cells whose clearance is a local maximum along one of the four
    /// directions through them (across a corridor, its middle).
    fn ridge_cells(&self, cells: &[usize]) -> Vec<usize> {
        let need = (0.5 * PASSAGE_MIN_M / self.res) as f32;
        cells
            .iter()
            .copied()
            .filter(|&i| {
                let d = self.dist[i];
                d >= need
                    && (0..4).any(|k| {
                        let (a, b) = (self.neighbour(i, k), self.neighbour(i, k + 4));
                        d >= self.dist[a] && d >= self.dist[b]
                    })
            })
            .collect()
    }

    /// [`AnnotateReport::corridor_ridge`] of the building's `cells`.
    fn ridge(&self, cells: &[usize]) -> Vec<([f64; 2], f64)> {
        self.ridge_cells(cells)
            .into_iter()
            .map(|i| (self.point(i), self.clearance_m(i)))
            .collect()
    }

    /// [`AnnotateReport::seeds`] of the building's `cells`.
    fn seeds(&self, cells: &[usize]) -> Vec<[f64; 2]> {
        let mut ridge = self.ridge_cells(cells);
        ridge.sort_by(|&a, &b| self.dist[b].total_cmp(&self.dist[a]).then(a.cmp(&b)));
        let mut seeds: Vec<[f64; 2]> = Vec::new();
        for i in ridge {
            let p = self.point(i);
            if seeds.iter().all(|&q| dist(p, q) >= SEED_SPACING_M) {
                seeds.push(p);
            }
        }
        seeds
    }

    /// The corridors' skeleton of the cells where the robot `fits`, and how many small
    /// obstacles it filled: small obstacle regions are not blocks, so the loop round each is
    /// cut at its narrowest cell (the side a driver would not squeeze through) and thinning
    /// goes on, so the two ends of the cut shrink away and the wider side remains.
    fn skeleton(&self, fits: &[bool]) -> (Vec<bool>, usize) {
        let cell_area = self.res * self.res;
        let mut fg = fits.to_vec();
        self.thin(&mut fg);
        let background: Vec<bool> = fits.iter().map(|f| !f).collect();
        let (_, holes) = self.regions(&background, false);
        let open: Vec<bool> = fg.iter().map(|f| !f).collect();
        let (face, _) = self.regions(&open, false);
        let mut cut_faces = std::collections::BTreeMap::new();
        for hole in &holes {
            let enclosed = !hole.iter().any(|&i| self.on_border(i));
            if enclosed && (hole.len() as f64 * cell_area) < self.options.min_block_m2 {
                cut_faces.insert(face[hole[0]], None::<usize>);
            }
        }
        for i in 0..fg.len() {
            if !fg[i] {
                continue;
            }
            for k in [0, 2, 4, 6] {
                if let Some(best) = cut_faces.get_mut(&face[self.neighbour(i, k)]) {
                    let narrower = best.is_none_or(|b: usize| self.dist[i] < self.dist[b]);
                    if narrower {
                        *best = Some(i);
                    }
                }
            }
        }
        for cut in cut_faces.values().flatten() {
            fg[*cut] = false;
        }
        let filled = cut_faces.len();
        if filled > 0 {
            self.thin(&mut fg);
        }
        (fg, filled)
    }

    /// The building among the `regions` (cells labelled by `label`): the region with the
    /// longest corridor loops in the skeleton `fg` (a region without a loop thins to one
    /// point); without any loop, the largest region clear of the map's edge (free space
    /// touching the edge is the outside of a line drawing).
    fn building(&self, fg: &[bool], label: &[u32], regions: &[Vec<usize>]) -> usize {
        let mut loop_cells = vec![0usize; regions.len()];
        for (i, &f) in fg.iter().enumerate() {
            if f && label[i] != u32::MAX {
                loop_cells[label[i] as usize] += 1;
            }
        }
        let touches_edge = |cells: &Vec<usize>| {
            cells.iter().any(|&i| {
                let (x, y) = (i % self.stride, i / self.stride);
                x == 1 || y == 1 || x == self.width || y == self.height
            })
        };
        let inner = regions.iter().any(|r| !touches_edge(r));
        if loop_cells.iter().any(|&c| c > 1) {
            (0..regions.len())
                .max_by_key(|&r| (loop_cells[r], regions[r].len(), std::cmp::Reverse(r)))
                .expect("at least one region")
        } else {
            (0..regions.len())
                .filter(|&r| !inner || !touches_edge(&regions[r]))
                .max_by_key(|&r| (regions[r].len(), std::cmp::Reverse(r)))
                .expect("at least one region")
        }
    }

    /// Distance-ordered homotopic thinning of `fg`, no end points kept.
    fn thin(&self, fg: &mut [bool]) {
        let simple = simple_table();
        let key = |i: usize| (self.dist[i] * 4.0) as usize;
        let levels = fg
            .iter()
            .enumerate()
            .filter(|(_, f)| **f)
            .map(|(i, _)| key(i))
            .max()
            .unwrap_or(0)
            + 1;
        let mut buckets: Vec<Vec<u32>> = vec![Vec::new(); levels];
        let mut queued = vec![false; fg.len()];
        for i in 0..fg.len() {
            if fg[i] && [0, 2, 4, 6].iter().any(|&k| !fg[self.neighbour(i, k)]) {
                buckets[key(i)].push(i as u32);
                queued[i] = true;
            }
        }
        let mut level = 0;
        while level < levels {
            let Some(i) = buckets[level].pop() else {
                level += 1;
                continue;
            };
            let i = i as usize;
            queued[i] = false;
            let mut bits = 0usize;
            for k in 0..8 {
                if fg[self.neighbour(i, k)] {
                    bits |= 1 << k;
                }
            }
            if !simple[bits] {
                continue;
            }
            fg[i] = false;
            for k in 0..8 {
                let n = self.neighbour(i, k);
                if fg[n] && !queued[n] {
                    queued[n] = true;
                    let l = key(n);
                    buckets[l].push(n as u32);
                    level = level.min(l);
                }
            }
        }
    }

    /// The skeleton as nodes (cells with 3+ neighbours, clustered; one cell per ring
    /// without any) and the chains between them.
    fn graph(&self, skel: &[bool]) -> (Vec<Node>, Vec<Edge>) {
        let count = |i: usize| (0..8).filter(|&k| skel[self.neighbour(i, k)]).count();
        let mut node_of = vec![u32::MAX; skel.len()];
        let mut nodes: Vec<Node> = Vec::new();
        let seeds: Vec<bool> = (0..skel.len())
            .map(|i| skel[i] && !self.on_border(i) && count(i) >= 3)
            .collect();
        let (_, clusters) = self.regions(&seeds, true);
        for cells in &clusters {
            let id = nodes.len() as u32;
            for &c in cells {
                node_of[c] = id;
            }
            let cell = *cells
                .iter()
                .max_by(|&&a, &&b| self.dist[a].total_cmp(&self.dist[b]).then(b.cmp(&a)))
                .expect("clusters are not empty");
            nodes.push(self.node(cell));
        }
        let mut visited = vec![false; skel.len()];
        let mut edges = Vec::new();
        let trace_from = |start_node: u32,
                          from: usize,
                          first: usize,
                          node_of: &[u32],
                          visited: &mut [bool]|
         -> Option<Edge> {
            let mut cells = vec![from, first];
            let (mut prev, mut cur) = (from, first);
            visited[first] = true;
            loop {
                let mut next = None;
                let mut end = None;
                for k in 0..8 {
                    let n = self.neighbour(cur, k);
                    if !skel[n] || n == prev {
                        continue;
                    }
                    let id = node_of[n];
                    if id != u32::MAX {
                        // Right by the start, the start's own cells are not an end.
                        if id != start_node || cells.len() > 3 {
                            end = Some(n);
                        }
                    } else if !visited[n] {
                        next = Some(n);
                    }
                }
                if let Some(n) = end {
                    cells.push(n);
                    return Some(Edge {
                        ends: [start_node as usize, node_of[n] as usize],
                        cells,
                    });
                }
                let n = next?;
                visited[n] = true;
                cells.push(n);
                (prev, cur) = (cur, n);
            }
        };
        for (n, own) in clusters.iter().enumerate() {
            let n = n as u32;
            for &c in own {
                for k in 0..8 {
                    let q = self.neighbour(c, k);
                    if skel[q]
                        && node_of[q] == u32::MAX
                        && !visited[q]
                        && let Some(e) = trace_from(n, c, q, &node_of, &mut visited)
                    {
                        edges.push(e);
                    }
                }
            }
        }
        // Rings without a junction: one node on each.
        for i in 0..skel.len() {
            if skel[i] && node_of[i] == u32::MAX && !visited[i] && count(i) == 2 {
                let id = nodes.len() as u32;
                node_of[i] = id;
                visited[i] = true;
                nodes.push(self.node(i));
                if let Some(q) = (0..8)
                    .map(|k| self.neighbour(i, k))
                    .find(|&q| skel[q] && !visited[q])
                    && let Some(e) = trace_from(id, i, q, &node_of, &mut visited)
                {
                    edges.push(e);
                }
            }
        }
        (nodes, edges)
    }

    fn node(&self, cell: usize) -> Node {
        Node {
            cell,
            centre: self.point(cell),
            branches: Vec::new(),
            radius: 0.0,
        }
    }

    fn length(&self, cells: &[usize]) -> f64 {
        cells
            .windows(2)
            .map(|w| {
                let d = w[0].abs_diff(w[1]);
                if d == 1 || d == self.stride {
                    self.res
                } else {
                    self.res * std::f64::consts::SQRT_2
                }
            })
            .sum()
    }

    /// Merges nodes joined by short corridors, drops dead ends, joins corridors through
    /// nodes with two, until nothing changes; renumbers the nodes.
    fn simplify_graph(&self, nodes: &mut Vec<Node>, edges: &mut Vec<Edge>) {
        // Merge: union-find over nodes.
        let mut parent: Vec<usize> = (0..nodes.len()).collect();
        fn find(p: &mut [usize], mut x: usize) -> usize {
            while p[x] != x {
                p[x] = p[p[x]];
                x = p[x];
            }
            x
        }
        let mut merged = true;
        while merged {
            merged = false;
            let mut keep = Vec::with_capacity(edges.len());
            for e in edges.drain(..) {
                let (a, b) = (find(&mut parent, e.ends[0]), find(&mut parent, e.ends[1]));
                let reach = self
                    .clearance_m(nodes[a].cell)
                    .max(self.clearance_m(nodes[b].cell));
                let short = self.length(&e.cells) < reach;
                if short && a != b {
                    // Keep the wider node as the representative.
                    let (wide, narrow) = if self.dist[nodes[a].cell] >= self.dist[nodes[b].cell] {
                        (a, b)
                    } else {
                        (b, a)
                    };
                    parent[narrow] = wide;
                    merged = true;
                } else if !(short && a == b) {
                    keep.push(Edge {
                        ends: [a, b],
                        cells: e.cells,
                    });
                }
            }
            *edges = keep;
        }
        // Dead ends and pass-through nodes.
        loop {
            let mut degree = vec![0usize; nodes.len()];
            for e in edges.iter() {
                degree[e.ends[0]] += 1;
                degree[e.ends[1]] += 1;
            }
            if let Some(pos) = edges
                .iter()
                .position(|e| degree[e.ends[0]] == 1 || degree[e.ends[1]] == 1)
            {
                edges.remove(pos);
                continue;
            }
            // A corridor that is the only link between two loops (a bridge) would be driven
            // there and back by the walk round the outside, its two passes on top of one
            // another: a route that meets itself. Circuits keep to the loops.
            if let Some(pos) = (0..edges.len()).find(|&i| is_bridge(edges, i, nodes.len())) {
                edges.remove(pos);
                continue;
            }
            // A node with two corridor ends that are two different corridors: join them.
            let through = (0..nodes.len()).find(|&n| {
                degree[n] == 2 && edges.iter().filter(|e| e.ends.contains(&n)).count() == 2
            });
            let Some(n) = through else { break };
            let mut at: Vec<usize> = (0..edges.len())
                .filter(|&i| edges[i].ends.contains(&n))
                .collect();
            let second = edges.remove(at.pop().expect("two"));
            let first = edges.remove(at.pop().expect("two"));
            let oriented = |mut e: Edge, end_at_n: usize| {
                if e.ends[end_at_n] != n {
                    e.ends.swap(0, 1);
                    e.cells.reverse();
                }
                e
            };
            let mut a = oriented(first, 1);
            let b = oriented(second, 0);
            a.cells.extend_from_slice(&b.cells[1..]);
            a.ends[1] = b.ends[1];
            edges.push(a);
        }
        // Renumber the nodes that still have corridors, in their first cell's order.
        let mut used: Vec<usize> = edges.iter().flat_map(|e| e.ends).collect();
        used.sort_unstable();
        used.dedup();
        let index = |n: usize| used.binary_search(&n).expect("used node");
        for e in edges.iter_mut() {
            e.ends = [index(e.ends[0]), index(e.ends[1])];
        }
        *nodes = used.iter().map(|&n| nodes[n].clone()).collect();
        edges.sort_by_key(|e| (e.ends, e.cells.len(), e.cells[1]));
    }

    /// A corridor's usual half-width: the lower quartile of its skeleton's clearance, metres.
    fn half_width(&self, e: &Edge) -> f64 {
        let mut c: Vec<f64> = e.cells.iter().map(|&i| self.clearance_m(i)).collect();
        c.sort_by(f64::total_cmp);
        c[c.len() / 4]
    }

    /// Branch directions from the corridors' fitted centre lines, junction centres at their
    /// crossing, radii from the corridors' widths.
    fn place_junctions(&self, nodes: &mut [Node], edges: &[Edge], half_widths: &[f64]) {
        for (ei, e) in edges.iter().enumerate() {
            for end in 0..2 {
                let outward: Vec<usize> = if end == 0 {
                    e.cells.clone()
                } else {
                    e.cells.iter().rev().copied().collect()
                };
                let (direction, line) = self.fit_branch(&outward, half_widths[ei]);
                let node = &mut nodes[e.ends[end]];
                node.branches.push(Branch {
                    edge: ei,
                    end,
                    direction,
                    line,
                });
                node.radius = node.radius.max(RADIUS_PER_HALF_WIDTH * half_widths[ei]);
            }
        }
        for node in nodes.iter_mut() {
            if node.branches.len() >= 3 {
                let lines: Vec<([f64; 2], [f64; 2])> =
                    node.branches.iter().map(|b| b.line).collect();
                if let Some(c) = crossing(&lines) {
                    let skeleton = self.point(node.cell);
                    if dist(c, skeleton) < 2.0 * self.clearance_m(node.cell) + self.res {
                        node.centre = c;
                    }
                }
                // Where two corridors leave side by side and part further on (round a thin
                // wall), their fitted lines point the same way: a branch's direction is then
                // where its corridor leaves the junction's region.
                for b in node.branches.iter_mut() {
                    let e = &edges[b.edge];
                    let outward: Box<dyn Iterator<Item = &usize>> = if b.end == 0 {
                        Box::new(e.cells.iter())
                    } else {
                        Box::new(e.cells.iter().rev())
                    };
                    let mut exit = None;
                    for (k, &c) in outward.enumerate() {
                        let p = self.point(c);
                        if dist(p, node.centre) >= node.radius || k > e.cells.len() / 2 {
                            exit = Some(p);
                            break;
                        }
                    }
                    if let Some(p) = exit {
                        let leaving = (p[1] - node.centre[1]).atan2(p[0] - node.centre[0]);
                        if wrap(leaving - b.direction).abs() > EXIT_DISAGREEMENT_DEG.to_radians() {
                            b.direction = leaving;
                        }
                    }
                }
            }
            node.branches.sort_by(|a, b| {
                a.direction
                    .total_cmp(&b.direction)
                    .then(a.edge.cmp(&b.edge))
            });
        }
    }

    /// The direction (radians) of a corridor leaving a node along `cells` (node first), and
    /// its centre line (a point, a unit direction).
    fn fit_branch(&self, cells: &[usize], half_width: f64) -> (f64, ([f64; 2], [f64; 2])) {
        let hw = half_width / self.res;
        let limit = (hw + (STRAIGHT_SLACK * hw).max(STRAIGHT_CELLS)) as f32;
        let half = (cells.len() / 2).max(2).min(cells.len());
        // From the first straight cell, the straight cells within the fit length (a noisy
        // wall may widen the corridor here and there: those cells are skipped, not a stop).
        // The first straight cell may lie past the corridor's middle: a junction's skeleton
        // point can sit metres off its centre, at the far end of a short corridor.
        let mut picked = Vec::new();
        let mut run = 0.0;
        for w in cells.windows(2) {
            if !picked.is_empty() {
                run += self.length(w);
                if run >= self.options.fit_length_m {
                    break;
                }
            }
            if self.dist[w[1]] <= limit {
                picked.push(w[1]);
            }
        }
        if picked.len() < 5 {
            let take = ((self.options.fit_length_m / self.res) as usize)
                .min(half)
                .max(2)
                .min(cells.len());
            picked = cells[1..take].to_vec();
        }
        let points: Vec<[f64; 2]> = picked.iter().map(|&i| self.point(i)).collect();
        let from = self.point(cells[0]);
        let (mean, mut u) = robust_axis(&points, self.res).unwrap_or_else(|| {
            (
                points[0],
                unit([points[0][0] - from[0], points[0][1] - from[1]]),
            )
        });
        let last = points[points.len() - 1];
        let first = points[0];
        let along = [last[0] - first[0], last[1] - first[1]];
        let away = if along[0].hypot(along[1]) > self.res {
            along
        } else {
            [mean[0] - from[0], mean[1] - from[1]]
        };
        if u[0] * away[0] + u[1] * away[1] < 0.0 {
            u = [-u[0], -u[1]];
        }
        (u[1].atan2(u[0]), (mean, u))
    }

    fn junctions(&self, nodes: &[Node]) -> Vec<Junction> {
        let mut out = Vec::new();
        for node in nodes.iter().filter(|n| n.branches.len() >= 3) {
            let mut degrees: Vec<f64> = node
                .branches
                .iter()
                .map(|b| round_to(b.direction.to_degrees(), 0.1))
                .collect();
            degrees.sort_by(f64::total_cmp);
            let n = degrees.len();
            let smallest_gap = (0..n)
                .map(|i| {
                    let next = if i + 1 < n {
                        degrees[i + 1]
                    } else {
                        degrees[0] + 360.0
                    };
                    next - degrees[i]
                })
                .fold(f64::INFINITY, f64::min);
            let kind = match n {
                3 if smallest_gap < Y_ANGLE_DEG => JunctionKind::Y,
                3 => JunctionKind::T,
                _ => JunctionKind::X,
            };
            out.push(Junction {
                name: format!("J{}", out.len() + 1),
                kind,
                centre: round_point(node.centre),
                radius: round_to(node.radius, 0.01),
                branches_deg: degrees,
            });
        }
        out
    }

    /// Regions of `building` cells whose clearance is over `open_factor` corridor
    /// half-widths.
    fn open_areas(&self, building: &[bool], half_width: f64) -> Vec<OpenArea> {
        if half_width <= 0.0 {
            return Vec::new();
        }
        let threshold = (self.options.open_factor * half_width / self.res) as f32;
        let open: Vec<bool> = (0..building.len())
            .map(|i| building[i] && self.dist[i] > threshold)
            .collect();
        let (_, regions) = self.regions(&open, true);
        regions
            .iter()
            .enumerate()
            .map(|(k, cells)| {
                let widest = *cells
                    .iter()
                    .max_by(|&&a, &&b| self.dist[a].total_cmp(&self.dist[b]).then(b.cmp(&a)))
                    .expect("regions are not empty");
                OpenArea {
                    name: format!("open{}", k + 1),
                    centre: round_point(self.point(widest)),
                    radius: round_to(self.clearance_m(widest), 0.01),
                    area_m2: round_to(cells.len() as f64 * self.res * self.res, 0.01),
                }
            })
            .collect()
    }

    /// Every leftmost and rightmost closed walk, and for each corridor the direction the
    /// clockwise tour drives it (true: from its first end to its second), if it does.
    fn circuits(&self, nodes: &[Node], edges: &[Edge]) -> (Vec<Circuit>, Vec<Option<bool>>) {
        let mut circuits = Vec::new();
        let mut tour_cw = vec![None; edges.len()];
        for rule in [TurnRule::Leftmost, TurnRule::Rightmost] {
            let mut faces = self.faces(nodes, edges, rule);
            faces.sort_by(|a, b| a.1.total_cmp(&b.1).then(a.0.len().cmp(&b.0.len())));
            // The tour: the walk round the outside, the largest in the rule's outer sense.
            let outer_sense = match rule {
                TurnRule::Leftmost => Sense::Cw,
                TurnRule::Rightmost => Sense::Ccw,
            };
            let tour = faces
                .iter()
                .enumerate()
                .filter(|(_, f)| sense_of(f.1) == outer_sense)
                .max_by(|a, b| a.1.1.abs().total_cmp(&b.1.1.abs()))
                .map(|(i, _)| i);
            let mut block = 0;
            for (i, (walk, area)) in faces.iter().enumerate() {
                let sense = sense_of(*area);
                let points = self.walk_polyline(nodes, edges, walk);
                if points.len() < 3 {
                    continue;
                }
                let is_tour = tour == Some(i);
                if is_tour && rule == TurnRule::Leftmost {
                    for &(e, forward) in walk {
                        tour_cw[e] = Some(forward);
                    }
                }
                circuits.push(Circuit::traced(rule, sense, is_tour, points, &mut block));
            }
        }
        (circuits, tour_cw)
    }

    /// The closed walks of `rule`: corridors with the sense they are driven in (true = from
    /// their first end), and the walk's signed area (negative: clockwise).
    fn faces(&self, nodes: &[Node], edges: &[Edge], rule: TurnRule) -> Vec<(Walk, f64)> {
        let mut used = vec![[false; 2]; edges.len()];
        let mut faces = Vec::new();
        let branch_of = |e: usize, end: usize| {
            let node = &nodes[edges[e].ends[end]];
            node.branches
                .iter()
                .position(|b| b.edge == e && b.end == end)
                .expect("every corridor end is a branch")
        };
        for start in 0..edges.len() {
            for forward in [true, false] {
                if used[start][usize::from(!forward)] {
                    continue;
                }
                let mut walk = Vec::new();
                let (mut e, mut fwd) = (start, forward);
                while !used[e][usize::from(!fwd)] {
                    used[e][usize::from(!fwd)] = true;
                    walk.push((e, fwd));
                    // Arrive at the far end.
                    let end = usize::from(fwd);
                    let node = &nodes[edges[e].ends[end]];
                    let arriving = branch_of(e, end);
                    let incoming = node.branches[arriving].direction + PI;
                    let turn = |b: &Branch| wrap(b.direction - incoming);
                    let next = (0..node.branches.len())
                        .filter(|&b| b != arriving)
                        .max_by(|&x, &y| {
                            let (tx, ty) = (turn(&node.branches[x]), turn(&node.branches[y]));
                            match rule {
                                TurnRule::Leftmost => tx.total_cmp(&ty),
                                TurnRule::Rightmost => ty.total_cmp(&tx),
                            }
                        })
                        .unwrap_or(arriving);
                    let b = node.branches[next];
                    (e, fwd) = (b.edge, b.end == 0);
                }
                let points = self.walk_polyline(nodes, edges, &walk);
                faces.push((walk, signed_area(&points)));
            }
        }
        faces
    }

    /// A walk's polyline: each junction's centre, and each corridor's skeleton outside the
    /// junctions, simplified.
    fn walk_polyline(
        &self,
        nodes: &[Node],
        edges: &[Edge],
        walk: &[(usize, bool)],
    ) -> Vec<[f64; 2]> {
        let mut points = Vec::new();
        for &(e, forward) in walk {
            let edge = &edges[e];
            let (from, to) = if forward {
                (&nodes[edge.ends[0]], &nodes[edge.ends[1]])
            } else {
                (&nodes[edge.ends[1]], &nodes[edge.ends[0]])
            };
            let trim = |n: &Node| {
                if n.branches.len() >= 3 {
                    0.8 * n.radius
                } else {
                    0.0
                }
            };
            points.push(from.centre);
            let cells: Box<dyn Iterator<Item = &usize>> = if forward {
                Box::new(edge.cells.iter())
            } else {
                Box::new(edge.cells.iter().rev())
            };
            for &c in cells {
                let p = self.point(c);
                if dist(p, from.centre) > trim(from) && dist(p, to.centre) > trim(to) {
                    points.push(p);
                }
            }
        }
        let simplified = simplify_closed(&points, SIMPLIFY_M.max(2.0 * self.res));
        simplified.into_iter().map(round_point).collect()
    }

    /// Named starts in the middle of every corridor long enough.
    fn starts(
        &self,
        edges: &[Edge],
        tour_cw: &[Option<bool>],
        building: &[usize],
    ) -> Vec<StartRegion> {
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for &i in building {
            let p = self.point(i);
            for a in 0..2 {
                lo[a] = lo[a].min(p[a]);
                hi[a] = hi[a].max(p[a]);
            }
        }
        let centre = [(lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0];
        let reach = 0.5 * (hi[0] - lo[0]).hypot(hi[1] - lo[1]);
        let mut starts: Vec<StartRegion> = Vec::new();
        for (e, edge) in edges.iter().enumerate() {
            let length = self.length(&edge.cells);
            if length < MIN_START_CORRIDOR_M {
                continue;
            }
            let forward = tour_cw[e].unwrap_or(true);
            let cells: Vec<usize> = if forward {
                edge.cells.clone()
            } else {
                edge.cells.iter().rev().copied().collect()
            };
            // One start per START_SPACING_M of corridor, each in the middle of its share.
            let count = ((length / START_SPACING_M) as usize).max(1);
            for part in 0..count {
                let aim = (cells.len() * (2 * part + 1)) / (2 * count);
                // The aim, or the free cell nearest it (a filled speck may lie on the skeleton).
                let need = (self.options.clearance_m / self.res) as f32;
                let Some(mid) = (0..cells.len())
                    .flat_map(|d| [aim.checked_sub(d), Some(aim + d)])
                    .flatten()
                    .find(|&i| i < cells.len() && self.dist[cells[i]] >= need)
                else {
                    continue;
                };
                let step = (0.5 / self.res).ceil() as usize;
                let (a, b) = (
                    self.point(cells[mid.saturating_sub(step)]),
                    self.point(cells[(mid + step).min(cells.len() - 1)]),
                );
                let p = self.point(cells[mid]);
                let offset = [p[0] - centre[0], p[1] - centre[1]];
                let base = if offset[0].hypot(offset[1]) < 0.15 * reach {
                    "centre".to_string()
                } else {
                    const NAMES: [&str; 8] = [
                        "east",
                        "north-east",
                        "north",
                        "north-west",
                        "west",
                        "south-west",
                        "south",
                        "south-east",
                    ];
                    let sector =
                        ((offset[1].atan2(offset[0]) / (PI / 4.0)).round() as i64).rem_euclid(8);
                    NAMES[sector as usize].to_string()
                };
                let taken = |n: &str| starts.iter().any(|s| s.name == n);
                let mut name = base.clone();
                let mut k = 2;
                while taken(&name) {
                    name = format!("{base}-{k}");
                    k += 1;
                }
                starts.push(StartRegion {
                    name,
                    centre: round_point(p),
                    heading_deg: round_to((b[1] - a[1]).atan2(b[0] - a[0]).to_degrees(), 0.1),
                });
            }
        }
        starts
    }
}

/// Whether removing corridor `i` disconnects its ends.
fn is_bridge(edges: &[Edge], i: usize, nodes: usize) -> bool {
    let [a, b] = edges[i].ends;
    if a == b {
        return false;
    }
    let mut seen = vec![false; nodes];
    let mut stack = vec![a];
    seen[a] = true;
    while let Some(n) = stack.pop() {
        for (j, e) in edges.iter().enumerate() {
            if j == i || !e.ends.contains(&n) {
                continue;
            }
            let other = if e.ends[0] == n { e.ends[1] } else { e.ends[0] };
            if !seen[other] {
                if other == b {
                    return false;
                }
                seen[other] = true;
                stack.push(other);
            }
        }
    }
    true
}

fn fg_building(cells: &[usize], len: usize) -> Vec<bool> {
    let mut v = vec![false; len];
    for &i in cells {
        v[i] = true;
    }
    v
}

/// The sense a closed polyline of signed area `area` goes round in.
pub fn sense_of(area: f64) -> Sense {
    if area < 0.0 { Sense::Cw } else { Sense::Ccw }
}

fn wrap(a: f64) -> f64 {
    (a + PI).rem_euclid(TAU) - PI
}

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

fn unit(v: [f64; 2]) -> [f64; 2] {
    let n = v[0].hypot(v[1]);
    if n > 0.0 {
        [v[0] / n, v[1] / n]
    } else {
        [1.0, 0.0]
    }
}

fn round_to(v: f64, step: f64) -> f64 {
    let r = (v / step).round() * step;
    // Print as few digits as the step needs.
    (r * 1000.0).round() / 1000.0
}

fn round_point(p: [f64; 2]) -> [f64; 2] {
    [round_to(p[0], 0.001), round_to(p[1], 0.001)]
}

fn median(v: &mut [f64]) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    Some(v[v.len() / 2])
}

/// The mean of `points` and the direction of their principal axis; `None` when they do
/// not spread.
fn principal_axis(points: &[[f64; 2]]) -> Option<([f64; 2], [f64; 2])> {
    let n = points.len() as f64;
    let mean = [
        points.iter().map(|p| p[0]).sum::<f64>() / n,
        points.iter().map(|p| p[1]).sum::<f64>() / n,
    ];
    let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
    for p in points {
        let (dx, dy) = (p[0] - mean[0], p[1] - mean[1]);
        sxx += dx * dx;
        sxy += dx * dy;
        syy += dy * dy;
    }
    if sxx + syy <= 1e-12 {
        return None;
    }
    let angle = 0.5 * (2.0 * sxy).atan2(sxx - syy);
    Some((mean, [angle.cos(), angle.sin()]))
}

/// [`principal_axis`] of the points that lie on one line: the points farthest from the
/// fitted line are dropped (where the skeleton curves into a junction or a bend) until all
/// are within a cell of it, as long as half of them remain.
fn robust_axis(points: &[[f64; 2]], cell: f64) -> Option<([f64; 2], [f64; 2])> {
    let mut kept = points.to_vec();
    let mut fit = principal_axis(&kept)?;
    loop {
        let (m, u) = fit;
        let residual = |p: &[f64; 2]| ((p[0] - m[0]) * u[1] - (p[1] - m[1]) * u[0]).abs();
        let worst = kept.iter().map(residual).fold(0.0, f64::max);
        if worst <= 0.75 * cell {
            return Some(fit);
        }
        let cut = (0.5 * worst).max(0.75 * cell);
        let next: Vec<[f64; 2]> = kept
            .iter()
            .copied()
            .filter(|p| residual(p) <= cut)
            .collect();
        if next.len() < 5.max(points.len() / 2) {
            return Some(fit);
        }
        match principal_axis(&next) {
            Some(f) => fit = f,
            None => return Some(fit),
        }
        kept = next;
    }
}

/// The point nearest to every line (point, unit direction) in least squares; `None` when
/// the lines are nearly parallel (no two at 30° or more).
fn crossing(lines: &[([f64; 2], [f64; 2])]) -> Option<[f64; 2]> {
    let (mut a, mut b, mut c, mut rx, mut ry) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for (p, u) in lines {
        // (I − u uᵀ)
        let (m00, m01, m11) = (1.0 - u[0] * u[0], -u[0] * u[1], 1.0 - u[1] * u[1]);
        a += m00;
        b += m01;
        c += m11;
        rx += m00 * p[0] + m01 * p[1];
        ry += m01 * p[0] + m11 * p[1];
    }
    let det = a * c - b * b;
    let trace = a + c;
    let smallest = 0.5 * (trace - (trace * trace - 4.0 * det).max(0.0).sqrt());
    // Two lines at 30° give a smallest eigenvalue of 1 − cos 30° ≈ 0.13.
    if smallest < 0.13 {
        return None;
    }
    Some([(c * rx - b * ry) / det, (a * ry - b * rx) / det])
}

/// The signed area a closed polyline encloses, square metres: positive counter-clockwise.
pub fn signed_area(points: &[[f64; 2]]) -> f64 {
    let n = points.len();
    (0..n)
        .map(|i| {
            let (p, q) = (points[i], points[(i + 1) % n]);
            p[0] * q[1] - q[0] * p[1]
        })
        .sum::<f64>()
        * 0.5
}

/// Douglas–Peucker on a closed polyline, keeping points within `tolerance` of the line.
pub fn simplify_closed(points: &[[f64; 2]], tolerance: f64) -> Vec<[f64; 2]> {
    let n = points.len();
    if n < 4 {
        return points.to_vec();
    }
    // Split at the first point and the point farthest from it.
    let far = (1..n)
        .max_by(|&a, &b| dist(points[0], points[a]).total_cmp(&dist(points[0], points[b])))
        .unwrap_or(n / 2);
    let mut keep = vec![false; n];
    keep[0] = true;
    keep[far] = true;
    let mut ring: Vec<[f64; 2]> = points.to_vec();
    ring.push(points[0]);
    let mut stack = vec![(0, far), (far, n)];
    while let Some((a, b)) = stack.pop() {
        if b <= a + 1 {
            continue;
        }
        let (p, q) = (ring[a], ring[b]);
        let (worst, d) = (a + 1..b)
            .map(|i| (i, segment_distance(ring[i], p, q)))
            .max_by(|x, y| x.1.total_cmp(&y.1))
            .expect("non-empty range");
        if d > tolerance {
            keep[worst % n] = true;
            stack.push((a, worst));
            stack.push((worst, b));
        }
    }
    let mut out: Vec<[f64; 2]> = (0..n).filter(|&i| keep[i]).map(|i| points[i]).collect();
    out.dedup_by(|a, b| dist(*a, *b) < 1e-9);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_simple_point_table_knows_ends_interiors_and_bridges() {
        let t = simple_table();
        assert!(
            t[0b0000_0001],
            "an end point is simple (no end points kept)"
        );
        assert!(!t[0], "an isolated point stays");
        assert!(!t[0xff], "an interior point stays");
        assert!(!t[0b0001_0001], "a bridge between east and west stays");
        assert!(t[0b0000_0111], "a corner of a solid block goes");
    }

    fn angle_gap(a: f64, b: f64) -> f64 {
        wrap((a - b).to_radians()).abs().to_degrees()
    }

    /// The greatest distance from a point sampled along `a` (every 0.25 m) to `b`.
    fn farthest(a: &Circuit, b: &Circuit) -> f64 {
        let n = (a.length() / 0.25) as usize;
        (0..n)
            .map(|i| b.project(a.point_at(i as f64 * 0.25).0).1)
            .fold(0.0, f64::max)
    }

    #[test]
    fn the_office_s_derived_annotations_match_its_built_in_ones() {
        let (map, built_in) = crate::office::office(crate::office::OfficeDimensions::default());
        let derived = annotate(&map, &AnnotateOptions::default()).unwrap();
        let d = &derived.annotations;
        assert_eq!(
            d.junctions.len(),
            built_in.junctions.len(),
            "{:#?}",
            d.junctions
        );
        for j in &built_in.junctions {
            let m = d
                .junctions
                .iter()
                .min_by(|a, b| dist(a.centre, j.centre).total_cmp(&dist(b.centre, j.centre)))
                .unwrap();
            assert!(dist(m.centre, j.centre) <= 0.5, "{}: derived {m:?}", j.name);
            assert_eq!(m.kind, j.kind, "{}: derived {m:?}", j.name);
            assert_eq!(
                m.branches_deg.len(),
                j.branches_deg.len(),
                "{}: {m:?}",
                j.name
            );
            for b in &j.branches_deg {
                let nearest = m
                    .branches_deg
                    .iter()
                    .map(|c| angle_gap(*b, *c))
                    .fold(f64::INFINITY, f64::min);
                assert!(
                    nearest < 5.0,
                    "{}: branch {b}° vs {:?}",
                    j.name,
                    m.branches_deg
                );
            }
            assert!(
                (m.radius - j.radius).abs() < 0.2,
                "{}: radius {}",
                j.name,
                m.radius
            );
        }
        assert_eq!(d.circuits.len(), built_in.circuits.len());
        for c in &built_in.circuits {
            let m = d
                .circuits
                .iter()
                .filter(|m| m.rule == c.rule && m.sense == c.sense && m.tour == c.tour)
                .min_by(|a, b| farthest(c, a).total_cmp(&farthest(c, b)))
                .unwrap_or_else(|| panic!("{}: no derived circuit of its rule and sense", c.name));
            // Corners are cut by the medial axis (0.5 m at a 4 m corridor's bend).
            assert!(
                farthest(c, m) < 0.75,
                "{} ~ {}: {}",
                c.name,
                m.name,
                farthest(c, m)
            );
            assert!(
                farthest(m, c) < 0.75,
                "{} ~ {}: {}",
                m.name,
                c.name,
                farthest(m, c)
            );
        }
        assert!(d.open_areas.is_empty(), "{:?}", d.open_areas);
        assert!(derived.report.warnings.is_empty());
        let g = Geometry::new(&map, true);
        for s in &d.starts {
            assert!(g.clearance(s.centre) > 1.5, "{s:?}");
        }
    }

    #[test]
    fn annotating_is_deterministic() {
        let (map, _) = crate::office::office(crate::office::OfficeDimensions::default());
        let a = annotate(&map, &AnnotateOptions::default()).unwrap();
        let b = annotate(&map, &AnnotateOptions::default()).unwrap();
        assert_eq!(a.annotations.to_json(), b.annotations.to_json());
        Annotations::parse(a.annotations.to_json().as_bytes()).unwrap();
    }

    proptest::proptest! {
        /// Any grid annotates or says why, never panics, and what it writes parses back.
        #[test]
        fn arbitrary_grids_never_panic(
            w in 1usize..48,
            h in 1usize..48,
            bits in proptest::collection::vec(proptest::prelude::any::<bool>(), 48 * 48),
            res in 0.05f64..0.3,
        ) {
            let occupied: Vec<bool> = bits[..w * h].to_vec();
            let map = OccupancyMap::from_occupancy(w, h, res, [0.0, 0.0, 0.0], &occupied);
            if let Ok(a) = annotate(&map, &AnnotateOptions::default()) {
                Annotations::parse(a.annotations.to_json().as_bytes()).unwrap();
            }
        }
    }

    #[test]
    fn lines_cross_where_they_should() {
        let c = crossing(&[
            ([0.0, 0.0], [1.0, 0.0]),
            ([5.0, 0.0], [-1.0, 0.0]),
            ([7.0, 3.0], [0.0, 1.0]),
        ])
        .unwrap();
        assert!(dist(c, [7.0, 0.0]) < 1e-9, "{c:?}");
        assert!(crossing(&[([0.0, 0.0], [1.0, 0.0]), ([0.0, 1.0], [1.0, 0.0])]).is_none());
    }
}
