//! Demonstration traces (SPEC §6): what the robot saw and what it was told, step by step.
//!
//! A trace is an MCAP file with the ROS 2 profile: every channel CDR-encoded with its
//! `ros2msg` schema embedded, so ROS 2 tools, Foxglove and plain Python read it as well as
//! bfuse does. [`Recorder`] writes one as the robot runs; [`read_trace`] reads ours and any
//! ROS 2 bag (MCAP or `.db3`) or ROS 1 bag (`.bag`, its messages converted to CDR) that has
//! a LaserScan and a Twist topic, turning each scan into a [`TraceStep`] — the scan in the
//! robot frame and the command in force.
//!
//! For live robots: [`ros1`] converts ROS 1 messages to and from CDR, [`live`] reads a live
//! scan as a trace reads one, [`TopicRecorder`] writes a robot's topics as they arrive, and
//! [`StepEncoder`] gives the messages of a simulated step to whoever publishes them.
//! [`takeover`] writes and reads the events that mark a correction, and holds the rule of a
//! person taking over from a controller.
//!
//! This crate touches no files: it writes to any `Write` and reads from bytes. **Primitive
//! outputs in a trace are for viewers only; readers recompute them from the scan**, so a real
//! robot's bag and ours are learned from in the same way. **No input bytes make
//! [`read_trace`] panic.**

mod cdr;
mod frames;
pub mod live;
mod msgs;
mod read;
mod record;
pub mod ros1;
mod rosbag1;
pub mod takeover;

pub use cdr::CdrError;
pub use read::{
    Demonstration, DemonstrationStep, Mounting, ReadOptions, RearSource, TopicSummary, Trace,
    TraceError, TraceEvent, TraceStep, read_trace,
};
pub use record::{
    Compression, FLUSH_INTERVAL_S, RecordError, Recorder, StepEncoder, StepRecord, Topic,
    TopicMessage, TopicRecorder, TraceHeader,
};
