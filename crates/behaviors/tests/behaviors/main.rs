//! Integration tests of the behaviors crate, grouped by what they prove.

mod controller_file;
mod geometry;
mod network;
mod properties;
mod support;
