//! The simulator standing in for a robot: it follows the velocity commands on `/cmd_vel`
//! and publishes what a trace records (`trace::StepEncoder`), in real time or faster.

use crate::types::TWIST;
use crate::{Ending, LiveError, Notice, ending, usable};
use link::{Link, Middleware, Outlet, Qos};
use rand::Rng;
use robot::{Command, Pose};
use sim::{Decision, Pilot, RobotState, Simulator};
use std::collections::BTreeMap;
use std::sync::atomic::AtomicBool;
use std::sync::mpsc::Receiver;
use std::time::{Duration, Instant};
use trace::{StepEncoder, StepRecord, Topic, TopicMessage, TraceHeader, live};

/// The latest command is obeyed until it is this old (simulated seconds), then zero.
const CMD_TIMEOUT_S: f64 = 0.5;

/// How the simulator runs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimSetup {
    /// Simulated seconds per wall-clock second; 0 runs as fast as the machine allows.
    pub rate: f64,
    /// Stop after this many simulated seconds, if set.
    pub duration: Option<f64>,
}

/// How a simulated run went.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimSummary {
    /// Why it ended.
    pub ending: Ending,
    /// Metres driven.
    pub distance: f64,
    /// Simulated seconds.
    pub time: f64,
    /// Times the robot stalled against an obstacle.
    pub stalls: u64,
    /// Moves refused while stalled.
    pub refused: u64,
    /// Where it ended.
    pub end: Pose,
}

impl std::fmt::Display for SimSummary {
    /// `stopped: 12.3 m in 60.0 simulated s, 0 stalls (0 refused moves), end (…)`
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{}: {:.1} m in {:.1} simulated s, {} stalls ({} refused moves), end ({:.2}, {:.2}, {:.0}°)",
            self.ending,
            self.distance,
            self.time,
            self.stalls,
            self.refused,
            self.end.x,
            self.end.y,
            self.end.theta.to_degrees()
        )
    }
}

/// The pilot of the simulated robot: the latest `/cmd_vel`, zero once it is stale.
struct TopicPilot<'n> {
    commands: Receiver<link::Delivery>,
    latest: Command,
    at: f64,
    notify: &'n mut dyn FnMut(Notice),
}

impl Pilot for TopicPilot<'_> {
    fn decide(&mut self, _: &robot::Percept, state: &RobotState) -> Decision {
        for delivery in self.commands.try_iter() {
            if let Some(c) = usable(delivery, "/cmd_vel", self.notify, |cdr| {
                live::read_twist(cdr, false)
            }) {
                self.latest = c;
                self.at = state.time;
            }
        }
        let command = if state.time - self.at > CMD_TIMEOUT_S {
            Command::default()
        } else {
            self.latest
        };
        Decision {
            command,
            used_fallback: false,
            events: Vec::new(),
        }
    }
}

/// Runs `simulator` from `start` as a robot on `link` until `stop`, the robot's side or the
/// duration ends it. `/tf_static` and `/map` are latched; the markers go out on links that
/// carry them as CDR (not ROS 1's, which has no conversion for them).
pub fn serve_sim(
    link: &dyn Link,
    simulator: &mut Simulator,
    header: &TraceHeader,
    setup: SimSetup,
    rng: &mut impl Rng,
    stop: &AtomicBool,
    notify: &mut dyn FnMut(Notice),
) -> Result<SimSummary, LiveError> {
    let start = header.simulated_start.unwrap_or_default();
    let mut encoder = StepEncoder::new(header);
    let mut outlets: BTreeMap<Topic, Box<dyn Outlet>> = BTreeMap::new();
    for topic in encoder.topics() {
        // The simulator follows /cmd_vel rather than publishing it.
        let skipped = topic == Topic::CmdVel
            || (topic == Topic::Markers && link.middleware() == Middleware::Ros1);
        if skipped {
            continue;
        }
        let qos = match topic {
            Topic::TfStatic | Topic::Map => Qos::Latched,
            Topic::Behaviors | Topic::Events => Qos::Reliable,
            _ => Qos::Sensor,
        };
        outlets.insert(topic, link.advertise(topic.name(), topic.type_name(), qos)?);
    }
    let publish = |messages: Vec<TopicMessage>| {
        messages
            .into_iter()
            .try_for_each(|(topic, cdr)| match outlets.get(&topic) {
                Some(o) => o.publish(&cdr),
                None => Ok(()),
            })
    };
    publish(encoder.opening())?;
    let mut pilot = TopicPilot {
        commands: link.subscribe("/cmd_vel", Some(TWIST), Qos::Reliable)?,
        latest: Command::default(),
        at: f64::NEG_INFINITY,
        notify,
    };
    let mut state = RobotState::at(start);
    let mut readings = sim::Readings::default();
    let (mut distance, mut stalls, mut refused) = (0.0, 0u64, 0u64);
    let wall_start = Instant::now();
    let ending = loop {
        let past = setup.duration.is_some_and(|d| state.time >= d - 1e-9);
        if let Some(why) = ending(stop, link, past) {
            break why;
        }
        let before = state;
        let messages = sim::step_pilot(
            simulator,
            &mut pilot,
            &mut state,
            &mut readings,
            rng,
            |step| encoder.step(&StepRecord::from(step)),
        );
        publish(messages)?;
        distance += (state.pose.x - before.pose.x).hypot(state.pose.y - before.pose.y);
        if state.stalled {
            refused += 1;
            stalls += u64::from(!before.stalled);
        }
        if setup.rate > 0.0 {
            let due = wall_start + Duration::from_secs_f64(state.time / setup.rate);
            if let Some(wait) = due.checked_duration_since(Instant::now()) {
                std::thread::sleep(wait);
            }
        }
    };
    Ok(SimSummary {
        ending,
        distance,
        time: state.time,
        stalls,
        refused,
        end: state.pose,
    })
}
