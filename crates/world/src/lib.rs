//! Worlds: maps, annotations and the geometry every sensor and collision test asks.
//!
//! A [`World`] is an occupancy map (ROS map_server format, see [`mapfile`]) plus optional
//! [`annotations`] (junctions, start regions, tours). [`Geometry`] is built once from a
//! world's [`Grid`] and answers range queries (single rays and whole scans) and footprint
//! queries on the same cells: what the laser sees is what the robot hits.
//!
//! This crate reads no files: it parses and produces bytes, so the caller decides where
//! they come from and go.

pub mod mapfile;
