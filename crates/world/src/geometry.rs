//! The one geometry: range queries for sensors and footprint queries for collision.
//!
//! Built once from an occupancy map, it keeps the cells padded by a one-cell border of
//! obstacle (so no ray or footprint ever leaves the grid) and a Euclidean distance field:
//! for each cell, the distance from its centre to the nearest obstacle cell's centre.
//!
//! Ray casting marches the distance field: where the nearest obstacle is `d` cells away
//! a ray jumps `d − 1.5` cells at once (never past an obstacle, see
//! `Geometry::march_group`), and near obstacles it steps cell by cell with an exact grid
//! traversal (Amanatides–Woo), so a range is the distance to the boundary of the first
//! obstacle cell on the ray (to within 10⁻⁶ m of rounding). Rays are marched four at a
//! time, side by side, so the processor overlaps their table lookups.
//! The footprint query asks the same cells, so what the laser sees is what the robot hits.

use crate::mapfile::OccupancyMap;
use std::hint::select_unpredictable;

/// Distances in the marching table saturate here (cells).
const DIST_CAP: u8 = 255;
/// A jump from a cell whose nearest obstacle is `d` cells away may cover `d − JUMP_MARGIN`
/// cells: √2 would be enough (half a diagonal at each end), the rest absorbs rounding.
const JUMP_MARGIN: f64 = 1.5;
/// Below this distance (cells) the ray steps cell by cell.
const JUMP_MIN: u8 = 3;
/// [`JUMP_MARGIN`] in half cells.
const JUMP_MARGIN_HALVES: i64 = 3;
/// Fractional bits of the fixed-point positions of the jump phase.
const FIXED_BITS: u32 = 32;
/// 2^FIXED_BITS.
const FIXED_ONE: f64 = (1u64 << FIXED_BITS) as f64;

/// Occupancy and distance field of a map, ready for queries in world coordinates.
#[derive(Debug, Clone)]
pub struct Geometry {
    /// Padded grid width (map width + 2).
    stride: usize,
    /// Padded grid height (map height + 2).
    rows: usize,
    /// Floor of the distance to the nearest obstacle, in cells, saturated; 0 = obstacle.
    march: Vec<u8>,
    /// Exact distance to the nearest obstacle cell centre, in cells.
    distance: Vec<f32>,
    resolution: f64,
    /// 1 / resolution, so that converting to cells multiplies.
    per_metre: f64,
    origin: [f64; 2],
    /// cos and sin of the map's origin yaw.
    frame: (f64, f64),
    /// The map's origin yaw, radians.
    yaw: f64,
}

impl Geometry {
    /// Builds the geometry of a map; unknown cells are obstacles when `unknown_is_obstacle`.
    pub fn new(map: &OccupancyMap, unknown_is_obstacle: bool) -> Geometry {
        Geometry::of_cells(map, &map.occupied(unknown_is_obstacle))
    }

    /// Builds the geometry of a map as `reading` read its cells ([`crate::read_cells`]).
    pub fn read(map: &OccupancyMap, reading: &crate::Reading) -> Geometry {
        Geometry::of_cells(map, &reading.occupied)
    }

    /// The geometry of `map`'s grid with `occupied` as its obstacles.
    fn of_cells(map: &OccupancyMap, occupied: &[bool]) -> Geometry {
        Geometry::from_cells(
            map.width,
            map.height,
            occupied,
            map.meta.resolution,
            map.meta.origin,
        )
    }

    /// Builds the geometry of a boolean grid (row 0 at the bottom, `true` = obstacle).
    pub fn from_cells(
        width: usize,
        height: usize,
        occupied: &[bool],
        resolution: f64,
        origin: [f64; 3],
    ) -> Geometry {
        let stride = width + 2;
        let rows = height + 2;
        let mut obstacle = vec![true; stride * rows];
        for y in 0..height {
            for x in 0..width {
                obstacle[(y + 1) * stride + x + 1] = occupied[y * width + x];
            }
        }
        let distance = distance_field(&obstacle, stride, rows);
        let march = distance
            .iter()
            .map(|&d| d.floor().min(DIST_CAP as f32) as u8)
            .collect();
        Geometry {
            stride,
            rows,
            march,
            distance,
            resolution,
            per_metre: 1.0 / resolution,
            origin: [origin[0], origin[1]],
            frame: (origin[2].cos(), origin[2].sin()),
            yaw: origin[2],
        }
    }

    /// Map width in cells.
    pub fn width(&self) -> usize {
        self.stride - 2
    }

    /// Map height in cells.
    pub fn height(&self) -> usize {
        self.rows - 2
    }

    /// Cell size, metres.
    pub fn resolution(&self) -> f64 {
        self.resolution
    }

    /// Whether each map cell is an obstacle as this geometry reads it (row 0 at the bottom,
    /// row-major): what every ray and collision test sees, however the map's unknown cells
    /// were read.
    pub fn obstacle_cells(&self) -> Vec<bool> {
        let (width, height) = (self.width(), self.height());
        (0..height)
            .flat_map(|y| (0..width).map(move |x| (y + 1) * self.stride + x + 1))
            .map(|i| self.march[i] == 0)
            .collect()
    }

    /// Memory held by the precomputed tables, bytes.
    pub fn table_bytes(&self) -> usize {
        self.march.len() * std::mem::size_of::<u8>()
            + self.distance.len() * std::mem::size_of::<f32>()
    }

    /// World point → padded grid coordinates (cells, fractional).
    fn to_grid(&self, p: [f64; 2]) -> [f64; 2] {
        let (c, s) = self.frame;
        let dx = p[0] - self.origin[0];
        let dy = p[1] - self.origin[1];
        [
            (c * dx + s * dy) * self.per_metre + 1.0,
            (-s * dx + c * dy) * self.per_metre + 1.0,
        ]
    }

    /// World direction → grid direction (the map may be rotated by its origin yaw).
    fn dir_to_grid(&self, d: [f64; 2]) -> [f64; 2] {
        let (c, s) = self.frame;
        [c * d[0] + s * d[1], -s * d[0] + c * d[1]]
    }

    /// Padded cell index of a grid point, or `None` outside the padded grid.
    fn cell_index(&self, g: [f64; 2]) -> Option<usize> {
        let inside = |v: f64, n: usize| v >= 0.0 && v < n as f64;
        (inside(g[0], self.stride) && inside(g[1], self.rows))
            .then(|| g[1] as usize * self.stride + g[0] as usize)
    }

    /// Whether the cell under a world point is an obstacle (outside the map counts as one).
    pub fn is_obstacle(&self, p: [f64; 2]) -> bool {
        self.cell_index(self.to_grid(p))
            .is_none_or(|i| self.march[i] == 0)
    }

    /// Distance from a world point's cell centre to the nearest obstacle cell centre, metres
    /// (0 on an obstacle or outside the map).
    pub fn clearance(&self, p: [f64; 2]) -> f64 {
        self.cell_index(self.to_grid(p))
            .map_or(0.0, |i| self.distance[i] as f64 * self.resolution)
    }

    /// Range from `origin` along the world direction `angle` (radians) to the first
    /// obstacle, capped at `max_range` (metres).
    pub fn cast(&self, origin: [f64; 2], angle: f64, max_range: f64) -> f64 {
        let mut range = [0.0];
        self.cast_many(&[(origin, angle)], max_range, &mut range);
        range[0]
    }

    /// Casts a fan of rays from one point: `dirs` are unit vectors in a frame rotated by
    /// `heading` from the world (for a sensor, its beam directions in the robot frame), and
    /// `out[i]` receives the range of `dirs[i]`. Sharing the rotation keeps trigonometry out
    /// of the loop.
    pub fn cast_fan(
        &self,
        origin: [f64; 2],
        heading: f64,
        dirs: &[[f64; 2]],
        max_range: f64,
        out: &mut [f64],
    ) {
        let g = self.to_grid(origin);
        if !self.starts_free(g) {
            out.iter_mut().for_each(|r| *r = 0.0);
            return;
        }
        // One rotation takes the beams from the sensor's frame straight to the grid's.
        let ([s], [c]) = sin_cos([heading - self.yaw]);
        let rays = dirs
            .iter()
            .map(|d| (g, [c * d[0] - s * d[1], s * d[0] + c * d[1]], true));
        self.march_all(rays, max_range, out);
    }

    /// Casts independent rays `(origin, angle)` (world metres and radians) into `out`.
    pub fn cast_many(&self, rays: &[([f64; 2], f64)], max_range: f64, out: &mut [f64]) {
        for (group, out) in rays.chunks(LANES).zip(out.chunks_mut(LANES)) {
            // The directions of a group at once, side by side in vector registers.
            let mut angles = [0.0; LANES];
            for (a, ray) in angles.iter_mut().zip(group) {
                *a = ray.1 - self.yaw;
            }
            let (s, c) = sin_cos(angles);
            let rays = group.iter().enumerate().map(|(i, &(origin, _))| {
                let g = self.to_grid(origin);
                (g, [c[i], s[i]], self.starts_free(g))
            });
            self.march_all(rays, max_range, out);
        }
    }

    /// Marches rays `(grid origin, unit grid direction, starts free)` into `out` (metres),
    /// [`LANES`] at a time.
    fn march_all(
        &self,
        rays: impl Iterator<Item = ([f64; 2], [f64; 2], bool)>,
        max_range: f64,
        out: &mut [f64],
    ) {
        let t_max = self.ray_limit(max_range);
        let mut rays = rays.take(out.len());
        for chunk in out.chunks_mut(LANES) {
            let mut group = [Lane::IDLE; LANES];
            for (lane, ray) in group.iter_mut().zip(rays.by_ref()) {
                *lane = Lane::new(self, ray, t_max);
            }
            self.march_group(&mut group);
            for (r, lane) in chunk.iter_mut().zip(&group) {
                *r = lane.end.unwrap_or(0.0) * self.resolution;
            }
        }
    }

    /// Marches a group of rays to their ends, phase by phase in lockstep.
    ///
    /// Far from obstacles a ray jumps: from a point p in cell c whose centre is `d` cells
    /// from the nearest obstacle centre, any point q within `d − √2` of p lies in a cell
    /// whose centre is closer to c's centre than `d`, hence in a free cell. Jumps move a
    /// fixed-point position, so finding a cell is a shift. Near obstacles a ray steps cell
    /// by cell (Amanatides–Woo), so its range is exact to the grid. Every iteration waits on
    /// one table lookup; running the rays of a group side by side lets the processor overlap
    /// those waits instead of serialising them.
    fn march_group(&self, group: &mut [Lane; LANES]) {
        let (march, stride) = (&self.march[..], self.stride);
        while group.iter().any(|l| l.end.is_none()) {
            for lane in group.iter_mut() {
                lane.begin_jumps();
            }
            while group.iter().any(|l| l.jumping) {
                for lane in group.iter_mut() {
                    lane.jump(march, stride);
                }
            }
            for lane in group.iter_mut() {
                lane.begin_trace();
            }
            while group.iter().any(|l| l.tracing) {
                for lane in group.iter_mut() {
                    lane.trace(march);
                }
            }
        }
    }

    /// Whether a ray from grid point `g` starts on the map in free space (else its range is 0).
    fn starts_free(&self, g: [f64; 2]) -> bool {
        self.cell_index(g).is_some_and(|i| self.march[i] != 0)
    }

    /// `max_range` in cells, capped at the grid's size so fixed-point positions cannot
    /// overflow whatever range is asked for.
    fn ray_limit(&self, max_range: f64) -> f64 {
        (max_range * self.per_metre).min((self.stride + self.rows) as f64)
    }

    /// Whether a `length` × `width` rectangle centred at `(x, y)` with heading `theta`
    /// overlaps any obstacle cell (cells outside the map are obstacles).
    pub fn footprint_hits(&self, x: f64, y: f64, theta: f64, length: f64, width: f64) -> bool {
        let g = self.to_grid([x, y]);
        let Some(centre) = self.cell_index(g) else {
            return true;
        };
        let half = [
            0.5 * length / self.resolution,
            0.5 * width / self.resolution,
        ];
        let radius = half[0].hypot(half[1]);
        // Obstacle boundaries are at least `distance − √2` cells from the centre.
        if (self.distance[centre] as f64) - std::f64::consts::SQRT_2 > radius {
            return false;
        }
        let heading = self.dir_to_grid([theta.cos(), theta.sin()]);
        let axis_u = heading;
        let axis_v = [-heading[1], heading[0]];
        // Half extents of the rectangle projected on the grid axes.
        let ext_x = half[0] * axis_u[0].abs() + half[1] * axis_v[0].abs();
        let ext_y = half[0] * axis_u[1].abs() + half[1] * axis_v[1].abs();
        let x0 = (g[0] - ext_x).floor().max(0.0) as usize;
        let x1 = ((g[0] + ext_x).floor() as usize).min(self.stride - 1);
        let y0 = (g[1] - ext_y).floor().max(0.0) as usize;
        let y1 = ((g[1] + ext_y).floor() as usize).min(self.rows - 1);
        for iy in y0..=y1 {
            let row = iy * self.stride;
            for ix in x0..=x1 {
                if self.march[row + ix] != 0 {
                    continue;
                }
                // Separating-axis test of the cell square against the rectangle: the grid
                // axes are covered by the bounding box; test the rectangle's own two axes.
                let cx = ix as f64 + 0.5 - g[0];
                let cy = iy as f64 + 0.5 - g[1];
                let sep_u = (cx * axis_u[0] + cy * axis_u[1]).abs()
                    - 0.5 * (axis_u[0].abs() + axis_u[1].abs());
                let sep_v = (cx * axis_v[0] + cy * axis_v[1]).abs()
                    - 0.5 * (axis_v[0].abs() + axis_v[1].abs());
                let overlap_x = cx.abs() - 0.5 < ext_x;
                let overlap_y = cy.abs() - 0.5 < ext_y;
                if overlap_x && overlap_y && sep_u < half[0] && sep_v < half[1] {
                    return true;
                }
            }
        }
        false
    }

    /// World coordinates of the centre of map cell `(x, y)` (unpadded indices).
    pub fn cell_centre(&self, x: usize, y: usize) -> [f64; 2] {
        let (c, s) = self.frame;
        let gx = (x as f64 + 0.5) * self.resolution;
        let gy = (y as f64 + 0.5) * self.resolution;
        [
            self.origin[0] + c * gx - s * gy,
            self.origin[1] + s * gx + c * gy,
        ]
    }

    /// Distance from the centre of map cell `(x, y)` (unpadded indices) to the nearest
    /// obstacle cell centre, in cells (0 on an obstacle).
    pub(crate) fn distance_cells(&self, x: usize, y: usize) -> f32 {
        self.distance[(y + 1) * self.stride + x + 1]
    }

    /// Map cells (unpadded indices) whose centre is at least `min_clearance` metres from
    /// any obstacle cell centre.
    pub fn cells_with_clearance(&self, min_clearance: f64) -> Vec<(usize, usize)> {
        let min_cells = (min_clearance / self.resolution) as f32;
        let mut cells = Vec::new();
        for y in 0..self.height() {
            for x in 0..self.width() {
                let d = self.distance[(y + 1) * self.stride + x + 1];
                if d > 0.0 && d >= min_cells {
                    cells.push((x, y));
                }
            }
        }
        cells
    }
}

/// Rays marched side by side in [`Geometry::march_group`].
const LANES: usize = 4;

/// One ray in flight, in grid units: its jump state (a fixed-point position) and its
/// traversal state (the current cell and where the ray next crosses a vertical and a
/// horizontal cell boundary).
#[derive(Debug, Clone, Copy)]
struct Lane {
    origin: [f64; 2],
    dir: [f64; 2],
    dir_fixed: [i64; 2],
    /// Ray parameter per cell crossed along x and y (infinite along an axis never crossed).
    delta: [f64; 2],
    /// Index steps to the next cell along x and y.
    step: [isize; 2],
    t: f64,
    t_max: f64,
    /// The range (cells), once known.
    end: Option<f64>,
    jumping: bool,
    pos: [i64; 2],
    halves: i64,
    half_limit: i64,
    tracing: bool,
    index: usize,
    next: [f64; 2],
}

impl Lane {
    /// A lane with nothing to do (range 0).
    const IDLE: Lane = Lane {
        origin: [0.0; 2],
        dir: [1.0, 0.0],
        dir_fixed: [0; 2],
        delta: [0.0; 2],
        step: [0; 2],
        t: 0.0,
        t_max: 0.0,
        end: Some(0.0),
        jumping: false,
        pos: [0; 2],
        halves: 0,
        half_limit: 0,
        tracing: false,
        index: 0,
        next: [0.0; 2],
    };

    fn new(geo: &Geometry, (origin, dir, free): ([f64; 2], [f64; 2], bool), t_max: f64) -> Lane {
        if !free {
            return Lane::IDLE;
        }
        let stride = geo.stride as isize;
        // 1 / |±0| is +∞: a ray parallel to an axis never crosses it.
        let inverse = |d: f64| 1.0 / d.abs();
        Lane {
            origin,
            dir,
            dir_fixed: [(dir[0] * FIXED_ONE) as i64, (dir[1] * FIXED_ONE) as i64],
            delta: [inverse(dir[0]), inverse(dir[1])],
            step: [
                select_unpredictable(dir[0] >= 0.0, 1, -1),
                select_unpredictable(dir[1] >= 0.0, stride, -stride),
            ],
            t_max,
            end: (t_max <= 0.0).then_some(0.0),
            ..Lane::IDLE
        }
    }

    /// Starts a jump phase from the current parameter.
    #[inline(always)]
    fn begin_jumps(&mut self) {
        if self.end.is_some() {
            return;
        }
        let p = [
            self.origin[0] + self.t * self.dir[0],
            self.origin[1] + self.t * self.dir[1],
        ];
        self.pos = [(p[0] * FIXED_ONE) as i64, (p[1] * FIXED_ONE) as i64];
        self.halves = 0;
        // Jumps are whole half cells. Truncated plus one (`ceil` is a libm call on baseline
        // x86-64): a ray that runs on past t_max through free cells still reports t_max.
        self.half_limit = ((self.t_max - self.t) * 2.0) as i64 + 1;
        self.jumping = true;
    }

    /// One jump, or the end of the jump phase near an obstacle or past `t_max`.
    #[inline(always)]
    fn jump(&mut self, march: &[u8], stride: usize) {
        if !self.jumping {
            return;
        }
        let index =
            (self.pos[1] >> FIXED_BITS) as usize * stride + (self.pos[0] >> FIXED_BITS) as usize;
        let d = march[index];
        if d < JUMP_MIN {
            self.jumping = false;
            self.index = index;
            // Only a start on an obstacle's face can be here (jumps never enter one).
            if d == 0 {
                self.end = Some(self.t);
            }
            return;
        }
        let jump = 2 * d as i64 - JUMP_MARGIN_HALVES;
        self.halves += jump;
        if self.halves >= self.half_limit {
            self.jumping = false;
            self.end = Some(self.t_max);
            return;
        }
        self.pos[0] += (self.dir_fixed[0] * jump) >> 1;
        self.pos[1] += (self.dir_fixed[1] * jump) >> 1;
    }

    /// Turns the end of a jump phase into the start of a cell-by-cell traversal.
    #[inline(always)]
    fn begin_trace(&mut self) {
        if self.end.is_some() {
            return;
        }
        // The jumps stopped in a free cell (they never enter an obstacle), next to one.
        self.t += self.halves as f64 * 0.5;
        let p = [
            self.pos[0] as f64 / FIXED_ONE,
            self.pos[1] as f64 / FIXED_ONE,
        ];
        let cell = [
            (self.pos[0] >> FIXED_BITS) as f64,
            (self.pos[1] >> FIXED_BITS) as f64,
        ];
        for k in 0..2 {
            // A ray's direction is a coin toss to a branch predictor: select.
            let to_boundary =
                select_unpredictable(self.dir[k] >= 0.0, cell[k] + 1.0 - p[k], p[k] - cell[k]);
            // Parallel to an axis (±0), the ray takes the upper side, whose distance is
            // positive, so the crossing is at +∞ (never 0 · ∞).
            self.next[k] = self.t + to_boundary * self.delta[k];
        }
        self.tracing = true;
    }

    /// One cell step; ends the ray on an obstacle or past `t_max`, or hands it back to the
    /// jump phase on reaching a cell far from obstacles.
    #[inline(always)]
    fn trace(&mut self, march: &[u8]) {
        if !self.tracing {
            return;
        }
        // Which boundary comes first is a coin toss to a branch predictor: select.
        let x_first = self.next[0] < self.next[1];
        self.t = select_unpredictable(x_first, self.next[0], self.next[1]);
        self.next[0] += select_unpredictable(x_first, self.delta[0], 0.0);
        self.next[1] += select_unpredictable(x_first, 0.0, self.delta[1]);
        let step = select_unpredictable(x_first, self.step[0], self.step[1]);
        self.index = self.index.wrapping_add_signed(step);
        if self.t >= self.t_max {
            self.finish(self.t_max);
            return;
        }
        let d = march[self.index];
        if d == 0 {
            self.finish(self.t);
        } else if d >= JUMP_MIN {
            // Jump from the cell just entered: its index is known exactly, whereas
            // re-deriving it from a point on its boundary could pick the neighbour.
            self.t += d as f64 - JUMP_MARGIN;
            self.tracing = false;
            if self.t >= self.t_max {
                self.end = Some(self.t_max);
            }
        }
    }

    fn finish(&mut self, t: f64) {
        self.end = Some(t);
        self.tracing = false;
    }
}

/// Sines and cosines of `N` angles to within a few ulps for |a| < 10⁶, several times faster
/// than libm's `sincos`: reduction by π/2 (Cody–Waite, π/2 split in two) and Taylor
/// polynomials on [−π/4, π/4] (truncation error below 2·10⁻¹⁴). Casting a ray needs its
/// direction, and the call to libm cost as much as marching a short ray. The angles are
/// taken lane by lane, without branches, so that several run side by side in vector
/// registers (each lane's arithmetic is the same whatever `N`).
#[inline(always)]
fn sin_cos<const N: usize>(angles: [f64; N]) -> ([f64; N], [f64; N]) {
    const ROUNDER: f64 = 6_755_399_441_055_744.0;
    const PIO2_HI: f64 = 1.570_796_326_734_125_6;
    const PIO2_LO: f64 = 6.077_100_506_506_192e-11;
    let (mut sines, mut cosines) = ([0.0; N], [0.0; N]);
    for ((a, sine), cosine) in angles.iter().zip(&mut sines).zip(&mut cosines) {
        let shifted = a * std::f64::consts::FRAC_2_PI + ROUNDER;
        let quadrant = shifted.to_bits() & 3;
        let k = shifted - ROUNDER;
        let r = (a - k * PIO2_HI) - k * PIO2_LO;
        let r2 = r * r;
        let sin = r + r
            * r2
            * (-1.0 / 6.0
                + r2 * (1.0 / 120.0
                    + r2 * (-1.0 / 5040.0
                        + r2 * (1.0 / 362_880.0
                            + r2 * (-1.0 / 39_916_800.0 + r2 / 6_227_020_800.0)))));
        let cos = 1.0
            + r2 * (-0.5
                + r2 * (1.0 / 24.0
                    + r2 * (-1.0 / 720.0
                        + r2 * (1.0 / 40_320.0
                            + r2 * (-1.0 / 3_628_800.0
                                + r2 * (1.0 / 479_001_600.0 - r2 / 87_178_291_200.0))))));
        // Rotate by the quadrant: (sin, cos) of a = r + k·π/2; ±1 as a number, exactly.
        let odd = quadrant & 1 == 1;
        let flip = 1.0 - (quadrant & 2) as f64;
        *sine = flip * select_unpredictable(odd, cos, sin);
        *cosine = flip * select_unpredictable(odd, -sin, cos);
    }
    (sines, cosines)
}

/// Exact Euclidean distance (in cells, between centres) from every cell to the nearest
/// obstacle cell, by Felzenszwalb–Huttenlocher's separable squared transform.
fn distance_field(obstacle: &[bool], width: usize, height: usize) -> Vec<f32> {
    const FAR: f64 = 1e20;
    let mut squared: Vec<f64> = obstacle
        .iter()
        .map(|&o| if o { 0.0 } else { FAR })
        .collect();
    let mut line = vec![0.0; width.max(height)];
    let mut out = vec![0.0; width.max(height)];
    let mut scratch = Scratch::new(width.max(height));
    for x in 0..width {
        for y in 0..height {
            line[y] = squared[y * width + x];
        }
        transform_1d(&line[..height], &mut out[..height], &mut scratch);
        for y in 0..height {
            squared[y * width + x] = out[y];
        }
    }
    for y in 0..height {
        let row = &mut squared[y * width..(y + 1) * width];
        line[..width].copy_from_slice(row);
        transform_1d(&line[..width], &mut out[..width], &mut scratch);
        row.copy_from_slice(&out[..width]);
    }
    squared.iter().map(|&d| d.sqrt() as f32).collect()
}

/// Buffers of the lower envelope of parabolas.
struct Scratch {
    vertex: Vec<usize>,
    boundary: Vec<f64>,
}

impl Scratch {
    fn new(n: usize) -> Self {
        Scratch {
            vertex: vec![0; n],
            boundary: vec![0.0; n + 1],
        }
    }
}

/// One-dimensional squared distance transform: out[q] = min_p (q − p)² + f[p].
fn transform_1d(f: &[f64], out: &mut [f64], s: &mut Scratch) {
    let n = f.len();
    let mut k = 0usize;
    s.vertex[0] = 0;
    s.boundary[0] = f64::NEG_INFINITY;
    s.boundary[1] = f64::INFINITY;
    for q in 1..n {
        let intersect = |p: usize| {
            ((f[q] + (q * q) as f64) - (f[p] + (p * p) as f64)) / (2.0 * q as f64 - 2.0 * p as f64)
        };
        let mut x = intersect(s.vertex[k]);
        while x <= s.boundary[k] {
            k -= 1;
            x = intersect(s.vertex[k]);
        }
        k += 1;
        s.vertex[k] = q;
        s.boundary[k] = x;
        s.boundary[k + 1] = f64::INFINITY;
    }
    k = 0;
    for (q, o) in out.iter_mut().enumerate() {
        while s.boundary[k + 1] < q as f64 {
            k += 1;
        }
        let p = s.vertex[k];
        let d = q as f64 - p as f64;
        *o = d * d + f[p];
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// A 40 × 30 room with a pillar, 10 cm cells, origin at (−1, −1).
    fn room() -> Geometry {
        let (w, h) = (40, 30);
        let mut cells = vec![false; w * h];
        for y in 0..h {
            for x in 0..w {
                let wall = x == 0 || y == 0 || x == w - 1 || y == h - 1;
                let pillar = (18..22).contains(&x) && (12..16).contains(&y);
                cells[y * w + x] = wall || pillar;
            }
        }
        Geometry::from_cells(w, h, &cells, 0.1, [-1.0, -1.0, 0.0])
    }

    /// Reference: plain cell-by-cell traversal with no distance field.
    fn reference_cast(g: &Geometry, origin: [f64; 2], angle: f64, max_range: f64) -> f64 {
        let p = g.to_grid(origin);
        let d = g.dir_to_grid([angle.cos(), angle.sin()]);
        let (mut ix, mut iy) = (p[0].floor() as isize, p[1].floor() as isize);
        let occupied = |ix: isize, iy: isize| {
            ix < 0
                || iy < 0
                || ix as usize >= g.stride
                || iy as usize >= g.rows
                || g.march[iy as usize * g.stride + ix as usize] == 0
        };
        if occupied(ix, iy) {
            return 0.0;
        }
        let (sx, sy) = (d[0].signum() as isize, d[1].signum() as isize);
        let first = |p: f64, i: isize, d: f64| {
            if d == 0.0 {
                f64::INFINITY
            } else if d > 0.0 {
                ((i + 1) as f64 - p) / d
            } else {
                (p - i as f64) / -d
            }
        };
        let mut tx = first(p[0], ix, d[0]);
        let mut ty = first(p[1], iy, d[1]);
        let t_max = max_range / g.resolution;
        loop {
            let t;
            if tx < ty {
                t = tx;
                tx += 1.0 / d[0].abs();
                ix += sx;
            } else {
                t = ty;
                ty += 1.0 / d[1].abs();
                iy += sy;
            }
            if t >= t_max {
                return max_range;
            }
            if occupied(ix, iy) {
                return t * g.resolution;
            }
        }
    }

    #[test]
    fn distance_field_is_exact_on_a_small_grid() {
        let g = room();
        // Cell (5, 5) of the map is 5 cells from the wall at x = 0 and y = 0.
        let d = g.distance[6 * g.stride + 6];
        assert!((d - 5.0).abs() < 1e-6, "{d}");
        // Next to the pillar's corner (18, 12): cell (16, 10) is √8 away.
        let d = g.distance[11 * g.stride + 17];
        assert!((d - 8f32.sqrt()).abs() < 1e-5, "{d}");
    }

    #[test]
    fn ray_hits_walls_at_exact_distance() {
        let g = room();
        // From (0.05, 0.05) in world = cell (10, 10) centre; wall cells start at x = 3.9 m.
        let r = g.cast([0.05, 0.05], 0.0, 8.0);
        assert!((r - (2.9 - 0.05)).abs() < 1e-9, "{r}");
        assert_eq!(g.cast([0.05, 0.05], 0.0, 1.0), 1.0);
        assert_eq!(g.cast([-0.95, -0.95], 0.3, 8.0), 0.0, "inside the wall");
        assert_eq!(g.cast([-50.0, 0.0], 0.0, 8.0), 0.0, "outside the map");
    }

    /// Regression: from a point on a cell corner, an axis-parallel ray computed 0 · ∞.
    #[test]
    fn axis_parallel_rays_from_cell_corners_are_finite() {
        let g = room();
        for (x, y) in [(0.0, 0.0), (0.5, 0.3), (1.5, 1.0)] {
            for a in [
                0.0,
                std::f64::consts::FRAC_PI_2,
                std::f64::consts::PI,
                -std::f64::consts::FRAC_PI_2,
            ] {
                let r = g.cast([x, y], a, 8.0);
                let exact = reference_cast(&g, [x, y], a, 8.0);
                assert!(
                    r.is_finite() && (r - exact).abs() <= g.resolution,
                    "({x}, {y}) at {a}: {r} vs {exact}"
                );
            }
        }
    }

    /// Regression: a ray starting exactly on an obstacle's face passed through the wall,
    /// because the start check and the march rounded the start cell differently.
    #[test]
    fn a_ray_from_an_obstacle_face_stops_there() {
        // Wall cells start at x = 3.9 m: the points on that face belong to the wall.
        let g = room();
        for y in [0.05, 0.55, 1.05] {
            assert_eq!(g.cast([3.9, y], 0.0, 8.0), 0.0);
            assert!(g.is_obstacle([3.9, y]));
            assert!(g.cast([3.9, y], std::f64::consts::PI, 8.0) == 0.0);
        }
        // Every cell boundary along a row: exact traversal and the march agree.
        for k in 0..40 {
            let x = -1.0 + 0.1 * k as f64;
            for a in [0.0, 0.3, std::f64::consts::PI, -2.0] {
                let (fast, exact) = (
                    g.cast([x, 0.05], a, 8.0),
                    reference_cast(&g, [x, 0.05], a, 8.0),
                );
                assert!(
                    (fast - exact).abs() <= 1e-6,
                    "x {x} a {a}: {fast} vs {exact}"
                );
            }
        }
    }

    #[test]
    fn footprint_sees_obstacles_between_rays_and_clears_open_space() {
        let g = room();
        // The pillar spans x ∈ [0.8, 1.2), y ∈ [0.2, 0.6) in world coordinates.
        assert!(g.footprint_hits(1.0, 0.4, 0.3, 0.5, 0.4));
        assert!(
            g.footprint_hits(0.6, 0.4, 0.0, 0.5, 0.4),
            "front edge reaches the pillar"
        );
        assert!(
            !g.footprint_hits(0.5, 0.4, 0.0, 0.5, 0.4),
            "a hair before it"
        );
        assert!(!g.footprint_hits(0.0, 1.2, 1.0, 0.5, 0.4));
        // Rotated 90°: the long side now spans y.
        assert!(!g.footprint_hits(0.55, 0.4, std::f64::consts::FRAC_PI_2, 0.5, 0.4));
    }

    proptest! {
        #[test]
        fn fast_sin_cos_matches_libm(a in -1000.0f64..1000.0) {
            let ([s], [c]) = sin_cos([a]);
            prop_assert!((s - a.sin()).abs() < 1e-13 && (c - a.cos()).abs() < 1e-13, "{a}: {s} {c}");
        }

        #[test]
        fn march_agrees_with_exact_traversal(
            x in -0.9f64..2.9, y in -0.9f64..1.9, a in -3.2f64..3.2, max in 0.1f64..8.0
        ) {
            let g = room();
            let fast = g.cast([x, y], a, max);
            let exact = reference_cast(&g, [x, y], a, max);
            prop_assert!((fast - exact).abs() <= 1e-6, "fast {fast} exact {exact}");
        }

        #[test]
        fn fan_equals_single_rays(x in -0.5f64..2.5, y in -0.5f64..1.5, heading in -3.2f64..3.2) {
            let g = room();
            let dirs: Vec<[f64; 2]> = (0..9).map(|i| {
                let a = -1.5 + i as f64 * 0.37;
                [a.cos(), a.sin()]
            }).collect();
            let mut out = vec![0.0; dirs.len()];
            g.cast_fan([x, y], heading, &dirs, 8.0, &mut out);
            for (d, r) in dirs.iter().zip(&out) {
                let single = g.cast([x, y], heading + d[1].atan2(d[0]), 8.0);
                prop_assert!((single - r).abs() < 1e-9);
            }
        }
    }
}
