//! Maps in the ROS map_server format: a YAML description beside a PGM or PNG image.
//!
//! YAML keys: `image` (path relative to the YAML), `resolution` (m/cell), `origin`
//! `[x, y, yaw]` (pose of the lower-left cell), `negate` (0/1), `occupied_thresh`,
//! `free_thresh`, `mode` (`trinary` default | `scale` | `raw`). Cell values follow
//! nav_msgs/OccupancyGrid: −1 unknown, 0 free … 100 occupied, row 0 at the bottom.
//!
//! This module parses and writes bytes; reading and writing files is the caller's job.

/// How image values become cell values (map_server's `mode`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Mode {
    /// Occupied, free or unknown by the thresholds.
    #[default]
    Trinary,
    /// Like trinary, but values between the thresholds are scaled to 1…99.
    Scale,
    /// The image value is the cell value; values outside 0…100 are unknown.
    Raw,
}

/// The YAML part of a map: everything but the cells.
#[derive(Debug, Clone, PartialEq)]
pub struct MapMeta {
    /// The image file named by the YAML, relative to the YAML's folder.
    pub image: String,
    /// Cell size, metres.
    pub resolution: f64,
    /// Pose of the lower-left corner of cell (0, 0): x, y in metres, yaw in radians.
    pub origin: [f64; 3],
    /// Whether black means free instead of occupied.
    pub negate: bool,
    /// Occupancy probability above which a cell is occupied.
    pub occupied_thresh: f64,
    /// Occupancy probability below which a cell is free.
    pub free_thresh: f64,
    /// How image values map to cell values.
    pub mode: Mode,
}

/// A loaded map: the YAML fields and the cells as nav_msgs/OccupancyGrid holds them.
#[derive(Debug, Clone, PartialEq)]
pub struct OccupancyMap {
    /// The YAML fields.
    pub meta: MapMeta,
    /// Cells per row.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// Row-major cell values, row 0 at the bottom (the image's last row): −1 unknown,
    /// 0…100 occupancy.
    pub data: Vec<i8>,
}
