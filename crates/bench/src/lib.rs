//! The speed of bfuse's own code paths: the workloads `bfuse bench` times.
//!
//! Each workload generates its inputs before timing starts, runs its passes and returns what
//! it measured as [`Measured`]: the method, the memory of any precomputed structure, and its
//! [`Figure`]s (the minimum, median and maximum over the passes, counted in on-CPU time, the
//! on-CPU share of wall time beside them). [`spread`] reads the figures back from fresh
//! processes' output, for `--processes N`.
//!
//! **This crate reads no file and starts no process**: it takes worlds and settings as
//! values; the binary loads the map, checks the flags, prints, and re-runs itself for
//! `--processes`. It keeps the one clock every timing reads ([`clock`]), the sweep's steps
//! per core-second included.

mod annotate;
pub mod clock;
mod figure;
mod learning;
mod primitives;
mod raycast;
pub mod spread;
mod step;

pub use annotate::annotate;
pub use figure::Figure;
pub use learning::{LearnSettings, learn};
pub use primitives::{PrimitivesSettings, primitives};
pub use raycast::{RaycastSettings, raycast};
pub use step::{StepSettings, step};

/// A benchmark's output: lines of description and figures, in the order printed.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Measured {
    /// The lines.
    pub lines: Vec<Line>,
}

/// One line of a benchmark's output.
#[derive(Debug, Clone, PartialEq)]
pub enum Line {
    /// What was run, on what.
    Said(String),
    /// A measured figure.
    Figure(Figure),
}

impl Measured {
    /// Adds a line of description.
    fn say(&mut self, line: String) {
        self.lines.push(Line::Said(line));
    }

    /// Adds a figure.
    fn figure(&mut self, figure: Figure) {
        self.lines.push(Line::Figure(figure));
    }
}

impl std::fmt::Display for Measured {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        for line in &self.lines {
            match line {
                Line::Said(text) => writeln!(f, "{text}")?,
                Line::Figure(figure) => writeln!(f, "{figure}")?,
            }
        }
        Ok(())
    }
}

/// Why a benchmark could not run.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum BenchError {
    /// The map has no free cell to cast rays from.
    #[error("the map has no free cells to cast from")]
    NoFreeCells,
    /// No free start pose in the world.
    #[error("world {world}: {source}")]
    Start {
        /// The world's name.
        world: String,
        /// Why.
        source: sim::StartError,
    },
    /// The demonstration or the learning of the sweep's subsets failed.
    #[error(transparent)]
    Sweep(#[from] experiment::sweep::SweepError),
    /// The worker threads could not start.
    #[error("starting the worker threads: {0}")]
    Threads(#[from] rayon::ThreadPoolBuildError),
    /// Deriving the annotations failed.
    #[error(transparent)]
    Annotate(#[from] world::AnnotateError),
}

/// A controller built into the benchmarks: the example left-wall follower.
fn left_wall_follower() -> behaviors::Controller {
    behaviors::parse_controller(include_bytes!("../../../examples/left-wall.json"))
        .expect("the example controller is valid")
}

/// The method of the simulator's ray casting, as the benchmarks name it.
const RAY_METHOD: &str = "distance-field ray marching with exact grid traversal near obstacles";
