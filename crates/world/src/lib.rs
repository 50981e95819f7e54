//! Worlds: maps, annotations and the geometry every sensor and collision test asks.
//!
//! A [`World`] is an occupancy map (ROS map_server format, see [`mapfile`]) plus optional
//! [`annotations`] (junctions, start regions, tours). [`Geometry`] is built once from a
//! world's occupancy map and answers range queries (single rays, fans, batches) and footprint
//! queries on the same cells: what the laser sees is what the robot hits.
//!
//! This crate reads no files: it parses and produces bytes, so the caller decides where
//! they come from and go.

pub mod annotate;
pub mod annotations;
mod geometry;
pub mod mapfile;
mod office;

pub use annotate::{AnnotateError, AnnotateOptions, Annotated, annotate};
pub use annotations::{Annotations, Circuit, Junction, OpenArea, Sense, TurnRule};
pub use geometry::Geometry;
pub use mapfile::OccupancyMap;

/// A world: a map, its name and, where known, its annotations.
#[derive(Debug, Clone)]
pub struct World {
    /// The name a user gives on the command line (`office`, or a map file's stem).
    pub name: String,
    /// The occupancy map.
    pub map: OccupancyMap,
    /// Junctions, starts and tours, when the world has them.
    pub annotations: Option<Annotations>,
}

/// Names of the worlds built into bfuse.
pub const BUILTIN: &[&str] = &["office"];

impl World {
    /// A built-in world by name.
    pub fn builtin(name: &str) -> Option<World> {
        match name {
            "office" => {
                let (mut map, annotations) = office::office();
                map.meta.image = "office.pgm".to_string();
                Some(World {
                    name: name.to_string(),
                    map,
                    annotations: Some(annotations),
                })
            }
            _ => None,
        }
    }
}
