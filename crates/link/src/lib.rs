//! Robot links: a live robot's topics behind one trait, [`Link`], so that recording, driving
//! and standing in for a simulator are written once, whatever middleware the robot speaks.
//!
//! Across a link messages are CDR — ROS 2's encoding, the one a trace holds — and types are
//! spelled the ROS 2 way (`sensor_msgs/msg/LaserScan`). A backend converts at the wire. Two
//! backends, both pure Rust, need no ROS install:
//! - [`Ros1Node`], a ROS 1 node: the master's XML-RPC API, its own XML-RPC slave API, and
//!   TCPROS for the messages;
//! - [`Ros2Node`], a ROS 2 node on DDS (`ros2-client` on RustDDS): `rt/` topics,
//!   `pkg::msg::dds_::Type_` type names, QoS as ROS 2's defaults expect ([`Qos`]).
//!
//! [`MemoryLink`] carries messages within one process, for tests of what runs on a link.
//!
//! This crate is at the edge with the binary and the server: it alone, beside them, opens
//! sockets. It reads no environment variables: the binary passes the master's URI, the host
//! name, the domain id and the discovery range in. **Nothing here decides what a robot does:
//! a link carries messages.**

mod memory;
mod node;
mod ros1;
mod ros2;

pub use memory::MemoryLink;
pub use node::{RosNode, RosTarget, RosVersion};
pub use ros1::{Ros1Node, Ros1Options};
pub use ros2::{Discovery, EnvironmentError, Ros2Node, Ros2Options, dds_topic_name, dds_type_name};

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
    /// The ROS 1 master could not be reached.
    #[error(
        "cannot reach the ROS master at {uri}: {reason} (is roscore running, and ROS_MASTER_URI right?)"
    )]
    Master {
        /// The master's URI.
        uri: String,
        /// What went wrong.
        reason: String,
    },
    /// The ROS 2 (DDS) domain could not be joined.
    #[error("cannot join DDS domain {domain_id}: {reason}")]
    Domain {
        /// The domain (`ROS_DOMAIN_ID`).
        domain_id: u16,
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

/// What a topic's messages need from the middleware: ROS 2's QoS, chosen so that the
/// defaults of ROS 2's publishers and subscribers match. ROS 1's TCPROS is always reliable;
/// there only [`Qos::Latched`] matters.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Qos {
    /// Sensor data, where the newest matters more than every one: a subscriber is best
    /// effort, so it hears best-effort publishers (sensor drivers) and reliable ones alike.
    Sensor,
    /// Every message counts (commands): reliable, volatile, the last 10 kept.
    Reliable,
    /// The last message reaches subscribers that join later (`/tf_static`, `/map`):
    /// reliable and transient-local, as ROS 2's latched topics are.
    Latched,
}

/// Which middleware a link speaks, so that messages to a person can name its tools.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Middleware {
    /// ROS 1 (a master, TCPROS).
    Ros1,
    /// ROS 2 (DDS).
    Ros2,
    /// Within this process (tests).
    Memory,
}

impl Middleware {
    /// The command that lists the robot's topics.
    pub fn topic_list(self) -> &'static str {
        match self {
            Middleware::Ros1 => "rostopic list",
            Middleware::Ros2 => "ros2 topic list",
            Middleware::Memory => "the test's topics",
        }
    }

    /// What to check when the robot does not hear this machine.
    pub fn unheard_hint(self) -> &'static str {
        match self {
            Middleware::Ros1 => {
                "or cannot reach this machine (set ROS_IP to this machine's address on the robot's network)"
            }
            Middleware::Ros2 => {
                "or does not discover this machine (the same ROS_DOMAIN_ID on both, ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET, multicast allowed on the network)"
            }
            Middleware::Memory => "",
        }
    }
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
    /// publishers have when `None`, with `qos`. Publishers that appear later are connected too.
    fn subscribe(
        &self,
        topic: &str,
        type_name: Option<&str>,
        qos: Qos,
    ) -> Result<Receiver<Delivery>, LinkError>;
    /// Starts publishing `topic` of `type_name` with `qos`; a [`Qos::Latched`] topic hands
    /// its last message to subscribers that connect later.
    fn advertise(
        &self,
        topic: &str,
        type_name: &str,
        qos: Qos,
    ) -> Result<Box<dyn Outlet>, LinkError>;
    /// Whether the robot's side asked this node to stop (e.g. `rosnode kill`).
    fn stop_requested(&self) -> bool;
    /// The middleware it speaks.
    fn middleware(&self) -> Middleware;
}
