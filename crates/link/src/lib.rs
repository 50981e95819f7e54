//! Robot links: a live robot's topics behind one trait, [`Link`], so that recording, driving
//! and standing in for a simulator are written once, whatever middleware the robot speaks.
//!
//! Across a link messages are CDR — ROS 2's encoding, the one a trace holds — and types are
//! spelled the ROS 2 way (`sensor_msgs/msg/LaserScan`). A backend converts at the wire. The
//! one backend here, [`Ros1Node`], is a ROS 1 node in pure Rust: the master's XML-RPC API,
//! its own XML-RPC slave API, and TCPROS for the messages. It needs no ROS install.
//!
//! This crate is at the edge with the binary and the server: it alone, beside them, opens
//! sockets. It reads no environment variables: the binary passes the master's URI and the
//! host name in. **Nothing here decides what a robot does: a link carries messages.**

mod ros1;

pub use ros1::{Ros1Node, Ros1Options};

use std::sync::mpsc::Receiver;
use std::time::Instant;

/// A message as it arrived.
#[derive(Debug, Clone, PartialEq)]
pub struct Sample {
    /// Its type, ROS 2 spelling.
    pub type_name: String,
    /// Its CDR bytes.
    pub cdr: Vec<u8>,
    /// When it arrived (this machine's monotonic clock).
    pub received: Instant,
}

/// What a subscription delivers: messages, or a problem with one publisher's connection
/// (the others go on).
pub type Delivery = Result<Sample, LinkError>;

/// Why the link failed.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum LinkError {
    /// The master (or discovery) could not be reached.
    #[error(
        "cannot reach the ROS master at {uri}: {reason} (is roscore running, and ROS_MASTER_URI right?)"
    )]
    Master {
        /// The master's URI.
        uri: String,
        /// What went wrong.
        reason: String,
    },
    /// The master or a peer refused a request.
    #[error("{0}")]
    Refused(String),
    /// A type the link cannot carry.
    #[error("bfuse does not speak {0} on a robot link")]
    UnsupportedType(String),
    /// A socket failed.
    #[error("network: {0}")]
    Network(String),
    /// A message could not be converted.
    #[error("{0}")]
    Message(String),
}

/// Sends messages on one topic.
pub trait Outlet: Send + Sync {
    /// Publishes one CDR message to every subscriber connected now.
    fn publish(&self, cdr: &[u8]) -> Result<(), LinkError>;
    /// Subscribers connected now.
    fn subscribers(&self) -> usize;
}

/// A node on the robot's network.
pub trait Link: Send + Sync {
    /// Subscribes to `topic`, of `type_name` (ROS 2 spelling), or of whatever type its
    /// publishers have when `None`. Publishers that appear later are connected too.
    fn subscribe(
        &self,
        topic: &str,
        type_name: Option<&str>,
    ) -> Result<Receiver<Delivery>, LinkError>;
    /// Starts publishing `topic` of `type_name`; a `latched` topic hands its last message to
    /// subscribers that connect later.
    fn advertise(
        &self,
        topic: &str,
        type_name: &str,
        latched: bool,
    ) -> Result<Box<dyn Outlet>, LinkError>;
    /// Whether the robot's side asked this node to stop (e.g. `rosnode kill`).
    fn stop_requested(&self) -> bool;
}
