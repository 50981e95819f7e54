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
pub mod plane;
pub mod reading;

pub use annotate::{AnnotateError, AnnotateOptions, Annotated, annotate};
pub use annotations::{Annotations, Circuit, Junction, OpenArea, Sense, TurnRule, UnknownSense};
pub use geometry::Geometry;
pub use mapfile::OccupancyMap;
pub use reading::{Reading, UnknownCells, read_cells};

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

/// Names of the worlds built into bfuse. Beside them, `office:corridor=W` (or `office-Wm`)
/// generates the office with corridors W metres wide.
pub const BUILTIN: &[&str] = &["office", "office-4m"];

pub use office::{CORRIDOR_WIDTH, CORRIDOR_WIDTHS, FIRST_CORRIDOR_WIDTH, OfficeDimensions};

/// What a built-in world is there for, in a few words, so that two of the same map are told
/// apart (`bfuse world list`); `None` for other names.
pub fn purpose(name: &str) -> Option<String> {
    match name {
        "office" => Some(format!(
            "the office at today's corridor width ({CORRIDOR_WIDTH} m), where `reproduce` runs by default"
        )),
        "office-4m" => Some(if CORRIDOR_WIDTH == FIRST_CORRIDOR_WIDTH {
            "the first office, under a name that keeps it if `office` changes: today the same map as `office`".to_string()
        } else {
            "the first office, kept under its own name".to_string()
        }),
        _ => None,
    }
}

/// Why a generated world's name could not be read.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum WorldSpecError {
    /// A parameter the generator does not have.
    #[error("{spec:?}: unknown parameter {name:?} (the office has: corridor)")]
    UnknownParameter {
        /// The whole name.
        spec: String,
        /// The parameter.
        name: String,
    },
    /// A value that is not a number in range.
    #[error("{spec:?}: corridor width {value:?} must be a number of metres in {min}…{max}")]
    BadWidth {
        /// The whole name.
        spec: String,
        /// The value as given.
        value: String,
        /// Smallest width.
        min: f64,
        /// Largest width.
        max: f64,
    },
}

/// The office's dimensions named by `spec`: `office` (the default), `office-4m` (the first
/// office), `office-Wm`, or `office:corridor=W`; `None` when `spec` names no office.
pub fn office_dimensions(spec: &str) -> Option<Result<OfficeDimensions, WorldSpecError>> {
    let width = |value: &str| {
        let bad = || WorldSpecError::BadWidth {
            spec: spec.to_string(),
            value: value.to_string(),
            min: *CORRIDOR_WIDTHS.start(),
            max: *CORRIDOR_WIDTHS.end(),
        };
        let w: f64 = value.trim().parse().map_err(|_| bad())?;
        if CORRIDOR_WIDTHS.contains(&w) {
            Ok(OfficeDimensions { corridor_width: w })
        } else {
            Err(bad())
        }
    };
    if spec == "office" {
        return Some(Ok(OfficeDimensions::default()));
    }
    if let Some(params) = spec.strip_prefix("office:") {
        let mut dimensions = OfficeDimensions::default();
        for param in params.split(',') {
            let (name, value) = param.split_once('=').unwrap_or((param, ""));
            match name.trim() {
                "corridor" => match width(value) {
                    Ok(d) => dimensions.corridor_width = d.corridor_width,
                    Err(e) => return Some(Err(e)),
                },
                other => {
                    return Some(Err(WorldSpecError::UnknownParameter {
                        spec: spec.to_string(),
                        name: other.to_string(),
                    }));
                }
            }
        }
        return Some(Ok(dimensions));
    }
    let value = spec.strip_prefix("office-")?.strip_suffix('m')?;
    Some(width(value))
}

impl World {
    /// A built-in world by name, or a generated office (see [`office_dimensions`]); `None`
    /// when the name is neither, an error for an office whose parameters are wrong.
    pub fn from_spec(spec: &str) -> Option<Result<World, WorldSpecError>> {
        Some(office_dimensions(spec)?.map(|dimensions| {
            let (mut map, annotations) = office::office(dimensions);
            let name = if spec == "office" {
                "office".to_string()
            } else {
                format!("office-{}m", dimensions.corridor_width)
            };
            map.meta.image = format!("{name}.pgm");
            World {
                name,
                map,
                annotations: Some(annotations),
            }
        }))
    }

    /// A built-in world by name (or a generated office); `None` for any other name.
    pub fn builtin(name: &str) -> Option<World> {
        World::from_spec(name).and_then(Result::ok)
    }

    /// The office's dimensions when this world is a built-in office.
    pub fn office_dimensions(&self) -> Option<OfficeDimensions> {
        office_dimensions(&self.name).and_then(Result::ok)
    }
}
