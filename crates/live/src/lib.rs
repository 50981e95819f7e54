//! A live robot, on whatever link it speaks (ROS 1, ROS 2, or one within this process for
//! tests): what bfuse does with it, written once.
//!
//! - [`drive()`]: a controller drives the robot — scan → percept → behavior network →
//!   [`Governor`] → velocity command — and every way out commands zero; a person's teleop
//!   topic takes over while it commands;
//! - [`Recording`]: a person's demonstration on the robot, into a trace; a drive records
//!   one too ([`DriveRecording`]), the person's takeovers marked;
//! - [`serve_sim()`]: the simulator stands in for a robot, publishing what a trace records;
//! - [`teleop`]: the model of a person at the keyboard (keys → ramped heading and speed).
//!
//! **The [`Governor`] decides what the robot is told; a link only carries it.** Its rules
//! and the [`Driver`]'s are tested with time passed in; the loops that wait for messages
//! run on a [`link::MemoryLink`] in the tests, so no network is needed. What a person should
//! hear — warnings, progress — comes out as [`Notice`]s; the binary prints them.

mod drive;
pub mod gaps;
mod governor;
mod record;
mod simnode;
pub mod teleop;

pub use drive::{Decided, DriveRecording, DriveSetup, DriveSummary, DriveTopics, Driver, drive};
pub use governor::{Governor, Halt, Limits};
pub use record::{RecordSetup, RecordSummary, Recording, RobotClock, Written};
pub use simnode::{SimSetup, SimSummary, serve_sim};

use link::{Delivery, Link, LinkError, Sample};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;
use trace::takeover::HAND_BACK_S;

/// The message types the live loops speak, ROS 2 spelling.
pub mod types {
    /// sensor_msgs/LaserScan.
    pub const LASER_SCAN: &str = "sensor_msgs/msg/LaserScan";
    /// sensor_msgs/Range.
    pub const RANGE: &str = "sensor_msgs/msg/Range";
    /// geometry_msgs/Twist.
    pub const TWIST: &str = "geometry_msgs/msg/Twist";
    /// geometry_msgs/TwistStamped.
    pub const TWIST_STAMPED: &str = "geometry_msgs/msg/TwistStamped";
    /// std_msgs/Bool.
    pub const BOOL: &str = "std_msgs/msg/Bool";
    /// std_msgs/String.
    pub const STRING: &str = "std_msgs/msg/String";
    /// tf2_msgs/TFMessage.
    pub const TF: &str = "tf2_msgs/msg/TFMessage";
    /// nav_msgs/Odometry.
    pub const ODOMETRY: &str = "nav_msgs/msg/Odometry";
    /// rosgraph_msgs/Clock.
    pub const CLOCK: &str = "rosgraph_msgs/msg/Clock";
}

/// Why a live loop failed.
#[derive(Debug, thiserror::Error)]
pub enum LiveError {
    /// The link failed.
    #[error(transparent)]
    Link(#[from] LinkError),
    /// The trace could not be written.
    #[error(transparent)]
    Record(#[from] trace::RecordError),
    /// The link stopped delivering (its threads ended).
    #[error("the link closed")]
    Closed,
    /// The command topic carries something other than a velocity command.
    #[error("{topic}: carries {found}, not geometry_msgs/Twist or TwistStamped (set --cmd-topic)")]
    NotACommand {
        /// The topic.
        topic: String,
        /// The type it carries.
        found: String,
    },
}

/// Why a live loop ended well.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ending {
    /// Ctrl-C or SIGTERM.
    Stopped,
    /// The robot's side asked the node to stop (a ROS 1 master's shutdown).
    Shutdown,
    /// The duration asked for has passed.
    Duration,
}

impl std::fmt::Display for Ending {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Ending::Stopped => "stopped",
            Ending::Shutdown => "the master asked this node to shut down",
            Ending::Duration => "--duration reached",
        })
    }
}

/// Why a live loop ends now, if it does: a signal, the robot's side, or its duration.
fn ending(stop: &AtomicBool, link: &dyn Link, duration_past: bool) -> Option<Ending> {
    if stop.load(Ordering::SeqCst) {
        Some(Ending::Stopped)
    } else if link.stop_requested() {
        Some(Ending::Shutdown)
    } else if duration_past {
        Some(Ending::Duration)
    } else {
        None
    }
}

/// Whether `duration` (if any) has passed since `started`.
fn past(started: std::time::Instant, duration: Option<Duration>) -> bool {
    duration.is_some_and(|d| started.elapsed() >= d)
}

/// What a person watching a live loop should hear. Each reads as one line (`Display`);
/// warnings start with `warning:`.
#[derive(Debug, Clone, PartialEq)]
pub enum Notice {
    /// A message on `topic` could not be used.
    Unreadable {
        /// The topic.
        topic: String,
        /// Why.
        reason: String,
    },
    /// A publisher's connection failed (the others go on).
    LinkTrouble {
        /// The topic.
        topic: String,
        /// What happened.
        error: String,
    },
    /// Where the laser is taken to sit, and from what.
    Mounting {
        /// The mounting.
        mounting: trace::Mounting,
        /// Its source.
        source: trace::live::MountingSource,
    },
    /// The e-stop switched.
    EStop {
        /// On or released.
        on: bool,
    },
    /// No scan for the watchdog period.
    Stale {
        /// The scan topic.
        topic: String,
        /// The watchdog, seconds.
        watchdog: f64,
        /// Whether no scan has come at all yet.
        never: bool,
        /// How to list the robot's topics.
        topic_list: &'static str,
    },
    /// The person took over from the controller (`on`) or handed back.
    Takeover {
        /// Taken over, or handed back.
        on: bool,
    },
    /// Scans came again after the watchdog fired.
    ScansBack {
        /// The scan topic.
        topic: String,
    },
    /// Nobody subscribes to the commands.
    Unheard {
        /// The command topic.
        topic: String,
        /// Seconds waited.
        after: u64,
        /// What to check.
        hint: &'static str,
    },
    /// Progress: seconds since the start and a summary.
    Progress {
        /// Seconds.
        elapsed: f64,
        /// What happened so far.
        what: String,
    },
    /// A topic a demonstration needs has carried nothing.
    Silent {
        /// The flag that sets it.
        flag: &'static str,
        /// The topic.
        topic: String,
        /// How to list the robot's topics.
        topic_list: &'static str,
    },
}

impl std::fmt::Display for Notice {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Notice::Unreadable { topic, reason } => write!(
                f,
                "warning: {topic}: a message bfuse cannot read ({reason}); ignored"
            ),
            Notice::LinkTrouble { topic, error } => write!(f, "warning: {topic}: {error}"),
            Notice::Mounting {
                mounting: m,
                source,
            } => {
                let at = format!(
                    "({:.3}, {:.3}) m, yaw {:.1}°{}",
                    m.offset[0],
                    m.offset[1],
                    m.yaw.to_degrees(),
                    if m.upside_down { ", upside down" } else { "" }
                );
                use trace::live::MountingSource;
                match source {
                    MountingSource::Given => write!(f, "laser mounted at {at} (flags)"),
                    MountingSource::Tf => write!(f, "laser mounted at {at} (from /tf_static)"),
                    MountingSource::Assumed => write!(
                        f,
                        "warning: no /tf_static transform for the laser's frame: assuming it at the robot's centre, facing forward (set --laser-offset, --laser-yaw, --laser-upside-down as for learn)"
                    ),
                }
            }
            Notice::EStop { on: true } => write!(f, "e-stop on: commanding zero"),
            Notice::EStop { on: false } => write!(f, "e-stop released"),
            Notice::Stale {
                topic,
                watchdog,
                never: true,
                topic_list,
            } => write!(
                f,
                "warning: no scan on {topic} in the first {watchdog} s: commanding zero (is --scan-topic right? `{topic_list}` shows the topics)"
            ),
            Notice::Stale {
                topic, watchdog, ..
            } => write!(
                f,
                "warning: no scan on {topic} for {watchdog} s: commanding zero until scans come again"
            ),
            Notice::ScansBack { topic } => write!(f, "scans on {topic} again: driving"),
            Notice::Takeover { on: true } => {
                write!(f, "you drive: took over from the controller")
            }
            Notice::Takeover { on: false } => write!(
                f,
                "the controller drives: handed back after {HAND_BACK_S} s without a command from you"
            ),
            Notice::Unheard { topic, after, hint } => write!(
                f,
                "warning: nobody subscribes to {topic} after {after} s: the robot's base listens elsewhere (set --cmd-topic) {hint}"
            ),
            Notice::Progress { elapsed, what } => write!(f, "{elapsed:.0} s: {what}"),
            Notice::Silent {
                flag,
                topic,
                topic_list,
            } => write!(
                f,
                "warning: nothing has arrived on {topic}: is it published ({topic_list})? Set {flag} to the right topic"
            ),
        }
    }
}

/// A delivery's content, or `None` after a notice (a broken message never stops a loop).
fn usable<T, E: std::fmt::Display>(
    delivery: Delivery,
    topic: &str,
    notify: &mut dyn FnMut(Notice),
    read: impl FnOnce(&[u8]) -> Result<T, E>,
) -> Option<T> {
    let sample = received(delivery, topic, notify)?;
    readable(&sample, topic, notify, read)
}

/// A delivery's sample, or `None` after a notice that the link failed.
fn received(delivery: Delivery, topic: &str, notify: &mut dyn FnMut(Notice)) -> Option<Sample> {
    match delivery {
        Ok(s) => Some(s),
        Err(e) => {
            notify(Notice::LinkTrouble {
                topic: topic.to_string(),
                error: e.to_string(),
            });
            None
        }
    }
}

/// A sample read by `read`, or `None` after a notice that it could not be.
fn readable<T, E: std::fmt::Display>(
    sample: &Sample,
    topic: &str,
    notify: &mut dyn FnMut(Notice),
    read: impl FnOnce(&[u8]) -> Result<T, E>,
) -> Option<T> {
    match read(&sample.cdr) {
        Ok(v) => Some(v),
        Err(e) => {
            notify(Notice::Unreadable {
                topic: topic.to_string(),
                reason: e.to_string(),
            });
            None
        }
    }
}
