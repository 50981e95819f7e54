//! Running controllers in the simulator and measuring what they do.
//!
//! [`run_episode`] drives a behavior network from a start pose for a number of simulated
//! seconds: each step the simulator senses, the network turns the percept into a heading,
//! the heading map of the robot turns that into a command, and the simulator moves. The
//! [`Episode`] keeps the trajectory and the [`RunMetrics`] of SPEC §10.
//!
//! [`teach`] closes the loop: the scripted teacher takes over where a learned controller errs,
//! and the controller learns again from the demonstration and the corrections.
//!
//! This crate reads no files and draws nothing; the binary does both.

pub mod analysis;
mod episode;
pub mod evidence;
pub mod fingerprint;
pub mod judge;
pub mod stalls;
pub mod store;
pub mod summary;
pub mod sweep;
pub mod teach;
pub mod verdict;

/// The fingerprint of the code that decides a verdict (the source of world, robot, sim,
/// behaviors, trace, learn, teacher and experiment, and the lock file), made at build time:
/// results computed by other code are stale.
pub const VERDICT_CODE: &str = env!("BFUSE_VERDICT_CODE");

pub use episode::{Episode, NetworkPilot, RunMetrics, run_episode};
pub use judge::{
    Failure, Judge, Judgement, JunctionPass, RunUntil, Task, Turn, judged_run, shown_style,
};
