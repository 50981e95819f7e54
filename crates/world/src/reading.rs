//! How a map's unknown cells (occupancy −1) are read: what the robot collides with and what
//! its beams stop at.
//!
//! A SLAM map leaves cells unknown in two kinds of place: everywhere the laser never
//! reached (outside the building, behind walls, unexplored rooms), and in a fringe along
//! walls, where a cell was seen too seldom to be called free (often a metre or more wide on
//! cartographer's and slam_toolbox's maps). Read as obstacles, the fringe makes every wall
//! thicker and every corridor narrower (a 4 m corridor reads about 1 m); read as free, the
//! outside becomes drivable. [`UnknownCells::WallBand`], the default, reads each as what it
//! is:
//!
//! - an unknown cell on a straight line of sight from free space to an occupied cell, at
//!   most `band_m` from the free cell the line starts at, is the fringe a laser left before
//!   that wall: free, so the wall is as thick as its occupied cells;
//! - every other unknown cell is an obstacle: the outside and unexplored space, which no
//!   wall closes within `band_m` (a line through a gap in a wall runs on into the unknown
//!   and marks nothing), and unknown patches bounded by free space alone.
//!
//! Lines are cast in [`DIRECTIONS`] directions from every free cell that borders an unknown
//! one. Maps drawn with no unknown cells (floor plans) read the same in every mode.

use crate::OccupancyMap;
use std::fmt;
use std::str::FromStr;

/// The default width of the fringe read as free, metres: the fringe of the vendored SLAM
/// maps (range_libc's basement, a few cells) and some room, while a line through a gap in a
/// wall reaches no more than this beyond it (at 3 m the basement's outside showed fans of
/// such lines, reaching other walls behind the gaps). Maps whose fringe is wider (a 4 m
/// corridor read 1 m wide) take `--unknown band:M`.
pub const DEFAULT_BAND_M: f64 = 0.5;

/// Directions cast from each free cell at the fringe.
pub const DIRECTIONS: usize = 64;

/// How unknown cells are read.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum UnknownCells {
    /// Every unknown cell is an obstacle.
    Obstacle,
    /// Every unknown cell is free.
    Free,
    /// The fringe along walls is free, the rest an obstacle (see the module docs).
    WallBand {
        /// The fringe's widest reach from free space, metres.
        band_m: f64,
    },
}

impl Default for UnknownCells {
    fn default() -> Self {
        UnknownCells::WallBand {
            band_m: DEFAULT_BAND_M,
        }
    }
}

impl fmt::Display for UnknownCells {
    /// `obstacle`, `free` or `band:3` (what [`FromStr`] reads back).
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            UnknownCells::Obstacle => write!(f, "obstacle"),
            UnknownCells::Free => write!(f, "free"),
            UnknownCells::WallBand { band_m } => write!(f, "band:{band_m}"),
        }
    }
}

/// Why a reading of unknown cells was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("expected obstacle, free, band or band:M (M metres, 0 < M ≤ 20), got {0:?}")]
pub struct UnknownCellsError(String);

impl FromStr for UnknownCells {
    type Err = UnknownCellsError;

    fn from_str(text: &str) -> Result<Self, Self::Err> {
        let refused = || UnknownCellsError(text.to_string());
        match text.trim().to_ascii_lowercase().as_str() {
            "obstacle" => Ok(UnknownCells::Obstacle),
            "free" => Ok(UnknownCells::Free),
            "band" => Ok(UnknownCells::default()),
            other => {
                let band_m: f64 = other
                    .strip_prefix("band:")
                    .and_then(|m| m.trim().parse().ok())
                    .ok_or_else(refused)?;
                if band_m > 0.0 && band_m <= 20.0 {
                    Ok(UnknownCells::WallBand { band_m })
                } else {
                    Err(refused())
                }
            }
        }
    }
}

/// A map's cells as read: which block the robot, and what became of its unknown cells.
#[derive(Debug, Clone, PartialEq)]
pub struct Reading {
    /// Per cell (in the map's order), whether it is an obstacle.
    pub occupied: Vec<bool>,
    /// How the unknown cells were read.
    pub unknown: UnknownCells,
    /// Unknown cells in the map.
    pub unknown_cells: usize,
    /// Of those, how many were read as free.
    pub read_free: usize,
}

impl Reading {
    /// Marks free in `map` (the map read) the unknown cells this reading takes as free, so
    /// that a drawing of it shows the map as read; those read as obstacles stay unknown.
    pub fn mark_free(&self, map: &mut OccupancyMap) {
        for (v, &occupied) in map.data.iter_mut().zip(&self.occupied) {
            if *v < 0 && !occupied {
                *v = 0;
            }
        }
    }

    /// One sentence for a user: how the map was read.
    pub fn describe(&self, resolution: f64) -> String {
        let area = |cells: usize| cells as f64 * resolution * resolution;
        if self.unknown_cells == 0 {
            return "no unknown cells (a drawn map: every reading is the same)".to_string();
        }
        let obstacles = self.unknown_cells - self.read_free;
        match self.unknown {
            UnknownCells::Obstacle => format!(
                "{:.0} m² of unknown cells read as obstacles (--unknown obstacle)",
                area(self.unknown_cells)
            ),
            UnknownCells::Free => format!(
                "{:.0} m² of unknown cells read as free (--unknown free)",
                area(self.unknown_cells)
            ),
            UnknownCells::WallBand { band_m } => format!(
                "{:.1} m² of unknown cells along walls read as free (the fringe SLAM leaves before a wall, up to {band_m} m; --unknown band:{band_m}), {:.0} m² as obstacles (outside, unexplored)",
                area(self.read_free),
                area(obstacles)
            ),
        }
    }
}

/// What a cell holds, as map_server's thresholds classify it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Cell {
    Free,
    Occupied,
    Unknown,
}

fn cell(v: i8) -> Cell {
    match v {
        50..=100 => Cell::Occupied,
        0..50 => Cell::Free,
        _ => Cell::Unknown,
    }
}

/// Reads `map`'s cells with its unknown cells read as `unknown` says.
pub fn read_cells(map: &OccupancyMap, unknown: UnknownCells) -> Reading {
    let cells: Vec<Cell> = map.data.iter().map(|&v| cell(v)).collect();
    let unknown_cells = cells.iter().filter(|&&c| c == Cell::Unknown).count();
    let (occupied, read_free) = match unknown {
        UnknownCells::Obstacle => (cells.iter().map(|&c| c != Cell::Free).collect(), 0),
        UnknownCells::Free => (
            cells.iter().map(|&c| c == Cell::Occupied).collect(),
            unknown_cells,
        ),
        UnknownCells::WallBand { band_m } => {
            let band = wall_band(&cells, map.width, map.height, band_m / map.meta.resolution);
            let occupied: Vec<bool> = cells
                .iter()
                .zip(&band)
                .map(|(&c, &b)| c == Cell::Occupied || (c == Cell::Unknown && !b))
                .collect();
            (occupied, band.iter().filter(|&&b| b).count())
        }
    };
    Reading {
        occupied,
        unknown,
        unknown_cells,
        read_free,
    }
}

/// The unknown cells on a line of sight from a free cell to an occupied one within `reach`
/// cells (see the module docs).
fn wall_band(cells: &[Cell], width: usize, height: usize, reach: f64) -> Vec<bool> {
    let mut band = vec![false; cells.len()];
    let at = |x: i64, y: i64| {
        (x >= 0 && y >= 0 && (x as usize) < width && (y as usize) < height)
            .then(|| y as usize * width + x as usize)
    };
    let borders_unknown = |x: i64, y: i64| {
        [(1, 0), (-1, 0), (0, 1), (0, -1)]
            .iter()
            .any(|(dx, dy)| at(x + dx, y + dy).is_some_and(|i| cells[i] == Cell::Unknown))
    };
    let mut line = Vec::new();
    for y in 0..height as i64 {
        for x in 0..width as i64 {
            if cells[y as usize * width + x as usize] != Cell::Free || !borders_unknown(x, y) {
                continue;
            }
            for k in 0..DIRECTIONS {
                let angle = k as f64 * std::f64::consts::TAU / DIRECTIONS as f64;
                line.clear();
                if march(cells, &at, [x, y], angle, reach, &mut line) {
                    line.iter().for_each(|&i| band[i] = true);
                }
            }
        }
    }
    band
}

/// Walks the grid from the centre of cell `from` along `angle` (exact cell traversal),
/// collecting the unknown cells passed into `line`; whether it met an occupied cell within
/// `reach` cells, through unknown cells only.
fn march(
    cells: &[Cell],
    at: &impl Fn(i64, i64) -> Option<usize>,
    from: [i64; 2],
    angle: f64,
    reach: f64,
    line: &mut Vec<usize>,
) -> bool {
    let (dy, dx) = angle.sin_cos();
    let step = [dx.signum() as i64, dy.signum() as i64];
    // Ray parameter (cells travelled) at the next vertical and horizontal cell boundary, and
    // between boundaries.
    let delta = [1.0 / dx.abs(), 1.0 / dy.abs()];
    let mut next = [0.5 * delta[0], 0.5 * delta[1]];
    let [mut x, mut y] = from;
    loop {
        let axis = usize::from(next[1] < next[0]);
        let travelled = next[axis];
        if travelled > reach {
            return false;
        }
        next[axis] += delta[axis];
        if axis == 0 {
            x += step[0];
        } else {
            y += step[1];
        }
        match at(x, y).map(|i| (i, cells[i])) {
            Some((i, Cell::Unknown)) => line.push(i),
            Some((_, Cell::Occupied)) => return true,
            Some((_, Cell::Free)) | None => return false,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_the_unknown_cells_read_as_free_are_marked_free() {
        for (unknown, marked) in [(UnknownCells::Free, 0), (UnknownCells::Obstacle, -1)] {
            let mut m = map(&["#?.#"]);
            read_cells(&m, unknown).mark_free(&mut m);
            assert_eq!(m.data, [100, marked, 0, 100], "{unknown:?}");
        }
    }

    /// A SLAM-like corridor at 10 cm cells, read from text rows (top row first): `.` free,
    /// `#` occupied, `?` unknown.
    fn map(rows: &[&str]) -> OccupancyMap {
        let height = rows.len();
        let width = rows[0].len();
        let mut data = vec![0i8; width * height];
        for (r, row) in rows.iter().enumerate() {
            for (x, c) in row.bytes().enumerate() {
                data[(height - 1 - r) * width + x] = match c {
                    b'#' => 100,
                    b'?' => -1,
                    _ => 0,
                };
            }
        }
        OccupancyMap {
            data,
            ..OccupancyMap::from_occupancy(
                width,
                height,
                0.1,
                [0.0; 3],
                &vec![false; width * height],
            )
        }
    }

    fn row_of(reading: &Reading, map: &OccupancyMap, r: usize) -> String {
        let y = map.height - 1 - r;
        (0..map.width)
            .map(|x| {
                if reading.occupied[y * map.width + x] {
                    '#'
                } else {
                    '.'
                }
            })
            .collect()
    }

    /// The fringe between a corridor's free middle and its walls reads free; what lies
    /// behind the walls, and behind a gap in a wall, stays an obstacle.
    #[test]
    fn the_fringe_before_a_wall_is_free_and_the_outside_stays_an_obstacle() {
        let m = map(&[
            "????????????????????",
            "????????????????????",
            "#########?##########",
            "????????????????????",
            "????????????????????",
            "....................",
            "....................",
            "????????????????????",
            "????????????????????",
            "####################",
            "????????????????????",
        ]);
        let read = read_cells(&m, UnknownCells::default());
        assert_eq!(row_of(&read, &m, 0), "####################");
        assert_eq!(
            row_of(&read, &m, 1),
            "####################",
            "behind the gap"
        );
        // The gap's own cell lies on lines of sight to the wall beside it: a cell-wide hole,
        // no passage; what lies behind it stays an obstacle.
        assert_eq!(row_of(&read, &m, 2), "#########.##########");
        for r in [3, 4, 7, 8] {
            assert_eq!(
                row_of(&read, &m, r),
                "....................",
                "fringe row {r}"
            );
        }
        assert_eq!(row_of(&read, &m, 10), "####################");
        assert_eq!(read.unknown_cells, 20 * 7 + 1);
        assert_eq!(read.read_free, 20 * 4 + 1);
        let as_obstacle = read_cells(&m, UnknownCells::Obstacle);
        assert_eq!(row_of(&as_obstacle, &m, 3), "####################");
        let as_free = read_cells(&m, UnknownCells::Free);
        assert_eq!(row_of(&as_free, &m, 0), "....................");
    }

    /// A fringe wider than the band stays an obstacle beyond the band's reach.
    #[test]
    fn the_band_reaches_only_as_far_as_it_is_told() {
        let m = map(&[
            "#####", "?????", "?????", "?????", "?????", ".....", ".....",
        ]);
        let narrow = read_cells(&m, UnknownCells::WallBand { band_m: 0.25 });
        assert_eq!(narrow.read_free, 0, "the wall is 0.4–0.5 m away");
        let wide = read_cells(&m, UnknownCells::WallBand { band_m: 0.6 });
        assert_eq!(wide.read_free, 20);
    }

    #[test]
    fn readings_parse_and_print_back() {
        for text in ["obstacle", "free", "band:3", "band:0.25"] {
            let reading: UnknownCells = text.parse().unwrap();
            assert_eq!(reading.to_string(), text);
        }
        assert_eq!(
            "band".parse::<UnknownCells>().unwrap(),
            UnknownCells::default()
        );
        for bad in [
            "", "wall", "band:", "band:0", "band:-1", "band:nan", "band:25",
        ] {
            assert!(bad.parse::<UnknownCells>().is_err(), "{bad:?}");
        }
    }
}
