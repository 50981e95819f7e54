//! The one geometry: range queries for sensors and footprint queries for collision.
//!
//! Built once from an occupancy map, it keeps the cells padded by a one-cell border of
//! obstacle (so no ray or footprint ever leaves the grid) and a Euclidean distance field:
//! for each cell, the distance from its centre to the nearest obstacle cell's centre.
//!
//! Ray casting marches the distance field: where the nearest obstacle is `d` cells away
//! the ray jumps `d − 1.5` cells at once (never past an obstacle, see [`Geometry::cast`]),
//! and near obstacles it steps cell by cell with an exact grid traversal (Amanatides–Woo),
//! so a range is the exact distance to the boundary of the first obstacle cell on the ray.
//! The footprint query asks the same cells, so what the laser sees is what the robot hits.

use crate::mapfile::OccupancyMap;

/// Distances in the marching table saturate here (cells).
const DIST_CAP: u8 = 255;
/// A jump from a cell whose nearest obstacle is `d` cells away may cover `d − JUMP_MARGIN`
/// cells: √2 would be enough (half a diagonal at each end), the rest absorbs rounding.
const JUMP_MARGIN: f64 = 1.5;
/// Below this distance (cells) the ray steps cell by cell.
const JUMP_MIN: u8 = 3;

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
    origin: [f64; 2],
    /// cos and sin of the map's origin yaw.
    frame: (f64, f64),
}

impl Geometry {
    /// Builds the geometry of a map; unknown cells are obstacles when `unknown_is_obstacle`.
    pub fn new(map: &OccupancyMap, unknown_is_obstacle: bool) -> Geometry {
        let occupied = map.occupied(unknown_is_obstacle);
        Geometry::from_cells(
            map.width,
            map.height,
            &occupied,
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
            origin: [origin[0], origin[1]],
            frame: (origin[2].cos(), origin[2].sin()),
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
            (c * dx + s * dy) / self.resolution + 1.0,
            (-s * dx + c * dy) / self.resolution + 1.0,
        ]
    }

    /// World direction → grid direction (the map may be rotated by its origin yaw).
    fn dir_to_grid(&self, d: [f64; 2]) -> [f64; 2] {
        let (c, s) = self.frame;
        [c * d[0] + s * d[1], -s * d[0] + c * d[1]]
    }

    /// Padded cell index of a grid point, or `None` outside the padded grid.
    fn cell_index(&self, g: [f64; 2]) -> Option<usize> {
        if !(g[0] >= 0.0 && g[1] >= 0.0) {
            return None;
        }
        let (ix, iy) = (g[0] as usize, g[1] as usize);
        (ix < self.stride && iy < self.rows).then(|| iy * self.stride + ix)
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
        let (s, c) = angle.sin_cos();
        let t_max = max_range / self.resolution;
        match Ray::start(self, self.to_grid(origin), self.dir_to_grid([c, s]), t_max) {
            Some(mut ray) => loop {
                if let Some(t) = ray.advance(self) {
                    return t * self.resolution;
                }
            },
            None => 0.0,
        }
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
        let (s, c) = heading.sin_cos();
        let rays = dirs.iter().map(|d| {
            let world = [c * d[0] - s * d[1], s * d[0] + c * d[1]];
            (g, self.dir_to_grid(world))
        });
        self.march_interleaved(rays, max_range, out);
    }

    /// Casts independent rays `(origin, angle)` (world metres and radians) into `out`.
    pub fn cast_many(&self, rays: &[([f64; 2], f64)], max_range: f64, out: &mut [f64]) {
        let rays = rays.iter().map(|&(origin, angle)| {
            let (s, c) = angle.sin_cos();
            (self.to_grid(origin), self.dir_to_grid([c, s]))
        });
        self.march_interleaved(rays, max_range, out);
    }

    /// Marches several rays in lockstep, one iteration of each in turn. Every iteration of
    /// a ray waits on its own table lookup; interleaving independent rays lets the processor
    /// overlap those waits instead of serialising them.
    fn march_interleaved(
        &self,
        rays: impl Iterator<Item = ([f64; 2], [f64; 2])>,
        max_range: f64,
        out: &mut [f64],
    ) {
        const LANES: usize = 8;
        let t_max = max_range / self.resolution;
        let mut pending = rays.enumerate().take(out.len());
        let mut lanes: [(usize, Ray); LANES] = [(0, Ray::IDLE); LANES];
        let mut active = 0;
        let mut refill = |lane: &mut (usize, Ray), out: &mut [f64]| -> bool {
            for (slot, (g, dir)) in pending.by_ref() {
                match Ray::start(self, g, dir, t_max) {
                    Some(ray) => {
                        *lane = (slot, ray);
                        return true;
                    }
                    None => out[slot] = 0.0,
                }
            }
            false
        };
        while active < LANES && refill(&mut lanes[active], out) {
            active += 1;
        }
        while active > 0 {
            let mut lane = 0;
            while lane < active {
                if let Some(t) = lanes[lane].1.advance(self) {
                    out[lanes[lane].0] = t * self.resolution;
                    if !refill(&mut lanes[lane], out) {
                        active -= 1;
                        lanes.swap(lane, active);
                        continue;
                    }
                }
                lane += 1;
            }
        }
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

/// One ray being marched through the padded grid, in cell units.
///
/// Correctness of a jump: from a point p in cell c whose centre is `d` cells from the
/// nearest obstacle centre, any point q within `d − √2` of p lies in a cell whose centre
/// is closer to c's centre than `d`, hence in a free cell. Near obstacles the ray steps
/// cell by cell (Amanatides–Woo), so its range is the exact distance to the boundary of the
/// first obstacle cell it enters.
#[derive(Debug, Clone, Copy)]
struct Ray {
    origin: [f64; 2],
    dir: [f64; 2],
    t: f64,
    t_max: f64,
    /// Whether the ray is stepping cell by cell (else it is jumping).
    tracing: bool,
    /// Traversal state, valid while tracing: the current cell and the ray parameters at
    /// which it next crosses a vertical and a horizontal cell boundary.
    index: usize,
    next: [f64; 2],
    delta: [f64; 2],
    step: [isize; 2],
}

impl Ray {
    const IDLE: Ray = Ray {
        origin: [0.0; 2],
        dir: [0.0; 2],
        t: 0.0,
        t_max: 0.0,
        tracing: false,
        index: 0,
        next: [0.0; 2],
        delta: [0.0; 2],
        step: [0; 2],
    };

    /// A ray from grid point `g`, or `None` when it starts off the map or in an obstacle
    /// (range 0).
    fn start(geo: &Geometry, g: [f64; 2], dir: [f64; 2], t_max: f64) -> Option<Ray> {
        let index = geo.cell_index(g)?;
        if geo.march[index] == 0 {
            return None;
        }
        let stride = geo.stride as isize;
        Some(Ray {
            origin: g,
            dir,
            t: 0.0,
            t_max,
            tracing: false,
            index,
            next: [0.0; 2],
            delta: [1.0 / dir[0].abs(), 1.0 / dir[1].abs()],
            step: [
                if dir[0] >= 0.0 { 1 } else { -1 },
                if dir[1] >= 0.0 { stride } else { -stride },
            ],
        })
    }

    /// One jump or one cell step; the ray parameter of the end (cells) once finished.
    #[inline(always)]
    fn advance(&mut self, geo: &Geometry) -> Option<f64> {
        if !self.tracing {
            let px = self.origin[0] + self.t * self.dir[0];
            let py = self.origin[1] + self.t * self.dir[1];
            let (ix, iy) = (px as usize, py as usize);
            let index = iy * geo.stride + ix;
            let d = geo.march[index];
            if d >= JUMP_MIN {
                self.t += d as f64 - JUMP_MARGIN;
                return (self.t >= self.t_max).then_some(self.t_max);
            }
            if d == 0 {
                return Some(self.t);
            }
            self.tracing = true;
            self.index = index;
            let to_x = if self.dir[0] >= 0.0 {
                (ix + 1) as f64 - px
            } else {
                px - ix as f64
            };
            let to_y = if self.dir[1] >= 0.0 {
                (iy + 1) as f64 - py
            } else {
                py - iy as f64
            };
            self.next = [self.t + to_x * self.delta[0], self.t + to_y * self.delta[1]];
            return None;
        }
        // Which boundary comes first is a coin toss to a branch predictor: select instead.
        let axis = usize::from(self.next[1] <= self.next[0]);
        self.t = self.next[axis];
        self.next[axis] += self.delta[axis];
        self.index = self.index.wrapping_add_signed(self.step[axis]);
        if self.t >= self.t_max {
            return Some(self.t_max);
        }
        let d = geo.march[self.index];
        if d == 0 {
            return Some(self.t);
        }
        if d >= JUMP_MIN {
            // Jump from the cell just entered: its index is known exactly, whereas
            // re-deriving it from a point on its boundary could pick the neighbour.
            self.tracing = false;
            self.t += d as f64 - JUMP_MARGIN;
            return (self.t >= self.t_max).then_some(self.t_max);
        }
        None
    }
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
        let mut tx = if d[0] > 0.0 {
            ((ix + 1) as f64 - p[0]) / d[0]
        } else {
            (p[0] - ix as f64) / -d[0]
        };
        let mut ty = if d[1] > 0.0 {
            ((iy + 1) as f64 - p[1]) / d[1]
        } else {
            (p[1] - iy as f64) / -d[1]
        };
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
        fn march_agrees_with_exact_traversal(
            x in -0.9f64..2.9, y in -0.9f64..1.9, a in -3.2f64..3.2, max in 0.1f64..8.0
        ) {
            let g = room();
            let fast = g.cast([x, y], a, max);
            let exact = reference_cast(&g, [x, y], a, max);
            prop_assert!((fast - exact).abs() <= g.resolution, "fast {fast} exact {exact}");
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
