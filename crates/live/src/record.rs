//! A live demonstration into a trace: the robot's scans, the person's commands, tf and
//! odometry, written as they arrive (a chunk a second, so a killed recorder loses at most
//! that second), stamped on the robot's clock.

use crate::types::{CLOCK, LASER_SCAN, ODOMETRY, RANGE, TF, TWIST, TWIST_STAMPED};
use crate::{Ending, LiveError, Notice, ending, past, usable};
use link::{Delivery, Link, Qos};
use std::collections::BTreeMap;
use std::io::Write;
use std::sync::atomic::AtomicBool;
use std::sync::mpsc::{self, Receiver, RecvTimeoutError};
use std::time::{Duration, Instant, SystemTime};
use trace::{Compression, TopicRecorder, live};

/// How often `record` says how it goes.
const REPORT_EVERY: Duration = Duration::from_secs(5);

/// What `record` listens to.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RecordSetup {
    /// The robot's sensor_msgs/LaserScan topic (recorded as `/scan`).
    pub scan: String,
    /// The person's velocity commands, Twist or TwistStamped (recorded as `/cmd_vel`).
    pub command: String,
    /// The sonar ring's sensor_msgs/Range topic, if any (recorded as `/sonar`).
    pub sonar: Option<String>,
    /// nav_msgs/Odometry, if any (recorded as `/odom`).
    pub odom: Option<String>,
    /// Whether the robot runs on simulated time (`/clock`).
    pub sim_time: bool,
    /// Stop after this long (wall clock), if set.
    pub duration: Option<Duration>,
}

/// How a recording went.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordSummary {
    /// Why it ended.
    pub ending: Ending,
    /// Messages written.
    pub messages: u64,
    /// What came on each trace topic.
    pub counts: BTreeMap<&'static str, u64>,
    /// Seconds it ran.
    pub seconds: f64,
}

impl RecordSummary {
    /// "/cmd_vel 12, /scan 40".
    pub fn counts_line(&self) -> String {
        counts_line(&self.counts)
    }
}

fn counts_line(counts: &BTreeMap<&str, u64>) -> String {
    if counts.is_empty() {
        return "nothing yet".to_string();
    }
    let parts: Vec<String> = counts.iter().map(|(t, n)| format!("{t} {n}")).collect();
    parts.join(", ")
}

/// A topic to record: where it comes from, where it goes in the trace, which type, which QoS.
struct Source {
    robot_topic: String,
    trace_topic: &'static str,
    type_name: Option<&'static str>,
    qos: Qos,
}

impl RecordSetup {
    fn sources(&self) -> Vec<Source> {
        let source = |robot_topic: &str, trace_topic, type_name, qos| Source {
            robot_topic: robot_topic.to_string(),
            trace_topic,
            type_name,
            qos,
        };
        let mut sources = vec![
            source(&self.scan, "/scan", Some(LASER_SCAN), Qos::Sensor),
            // The type is the publisher's: Twist or TwistStamped.
            source(&self.command, "/cmd_vel", None, Qos::Reliable),
            source("/tf", "/tf", Some(TF), Qos::Sensor),
            source("/tf_static", "/tf_static", Some(TF), Qos::Latched),
        ];
        if let Some(t) = &self.sonar {
            sources.push(source(t, "/sonar", Some(RANGE), Qos::Sensor));
        }
        if let Some(t) = &self.odom {
            sources.push(source(t, "/odom", Some(ODOMETRY), Qos::Sensor));
        }
        sources
    }

    /// A notice for each of the two topics a demonstration needs that nothing came on.
    fn silent(&self, counts: &BTreeMap<&str, u64>, topic_list: &'static str) -> Vec<Notice> {
        [
            ("--scan-topic", &self.scan, "/scan"),
            ("--cmd-topic", &self.command, "/cmd_vel"),
        ]
        .into_iter()
        .filter(|(_, _, trace_topic)| !counts.contains_key(trace_topic))
        .map(|(flag, topic, _)| Notice::Silent {
            flag,
            topic: topic.clone(),
            topic_list,
        })
        .collect()
    }
}

/// A recording subscribed to its topics, not yet writing: the output is opened only once
/// the link has accepted the subscriptions, so a failed start leaves no empty file behind.
pub struct Recording<'l> {
    link: &'l dyn Link,
    setup: RecordSetup,
    sources: Vec<Source>,
    merged: Receiver<(Option<usize>, Delivery)>,
}

impl<'l> Recording<'l> {
    /// Subscribes to every topic of `setup` on `link`.
    pub fn start(link: &'l dyn Link, setup: &RecordSetup) -> Result<Recording<'l>, LiveError> {
        let sources = setup.sources();
        // One channel for all, tagged by source; the clock, when simulated, is source None.
        let (sender, merged) = mpsc::channel::<(Option<usize>, Delivery)>();
        let forward = |tag: Option<usize>, receiver: Receiver<Delivery>| {
            let sender = sender.clone();
            std::thread::spawn(move || {
                for d in receiver {
                    if sender.send((tag, d)).is_err() {
                        break;
                    }
                }
            });
        };
        for (i, s) in sources.iter().enumerate() {
            forward(Some(i), link.subscribe(&s.robot_topic, s.type_name, s.qos)?);
        }
        if setup.sim_time {
            forward(None, link.subscribe("/clock", Some(CLOCK), Qos::Sensor)?);
        }
        Ok(Recording {
            link,
            setup: setup.clone(),
            sources,
            merged,
        })
    }

    /// Records into `out` (MCAP, zstd) until `stop`, the robot's side or the duration ends
    /// it; returns the summary and `out`, finished.
    pub fn run<W: Write>(
        self,
        out: W,
        stop: &AtomicBool,
        notify: &mut dyn FnMut(Notice),
    ) -> Result<(RecordSummary, W), LiveError> {
        let Recording {
            link,
            setup,
            sources,
            merged,
        } = self;
        let topic_list = link.middleware().topic_list();
        let mut recorder = TopicRecorder::new(out, Compression::Zstd)?;
        let started = Instant::now();
        let mut clock: Option<u64> = None;
        let mut robot_clock = RobotClock::default();
        let mut counts: BTreeMap<&'static str, u64> = BTreeMap::new();
        let mut last_report = started;
        let ending = loop {
            if let Some(why) = ending(stop, link, past(started, setup.duration)) {
                break why;
            }
            if last_report.elapsed() >= REPORT_EVERY {
                last_report = Instant::now();
                notify(Notice::Progress {
                    elapsed: started.elapsed().as_secs_f64(),
                    what: counts_line(&counts),
                });
                setup
                    .silent(&counts, topic_list)
                    .into_iter()
                    .for_each(&mut *notify);
            }
            let (tag, delivery) = match merged.recv_timeout(Duration::from_millis(100)) {
                Ok(m) => m,
                Err(RecvTimeoutError::Timeout) => continue,
                Err(RecvTimeoutError::Disconnected) => return Err(LiveError::Closed),
            };
            let Some(i) = tag else {
                clock = usable(delivery, "/clock", notify, live::read_stamp).or(clock);
                continue;
            };
            let source = &sources[i];
            let sample = match delivery {
                Ok(s) => s,
                Err(e) => {
                    notify(Notice::LinkTrouble {
                        topic: source.robot_topic.clone(),
                        error: e.to_string(),
                    });
                    continue;
                }
            };
            if source.type_name.is_none()
                && ![TWIST, TWIST_STAMPED].contains(&sample.type_name.as_str())
            {
                return Err(LiveError::NotACommand {
                    topic: source.robot_topic.clone(),
                    found: sample.type_name,
                });
            }
            let arrival = if setup.sim_time {
                // Before the first /clock message, simulated time is 0 in ROS.
                clock.unwrap_or(0)
            } else {
                SystemTime::now()
                    .duration_since(SystemTime::UNIX_EPOCH)
                    .map_or(0, |d| d.as_nanos() as u64)
            };
            if source.trace_topic == "/scan"
                && let Ok(stamp) = live::read_stamp(&sample.cdr)
            {
                robot_clock.scan(stamp, arrival);
            }
            let time = robot_clock.at(arrival);
            recorder.record(source.trace_topic, &sample.type_name, time, &sample.cdr)?;
            *counts.entry(source.trace_topic).or_default() += 1;
        };
        let messages = recorder.messages();
        let out = recorder.finish()?;
        setup
            .silent(&counts, topic_list)
            .into_iter()
            .for_each(&mut *notify);
        Ok((
            RecordSummary {
                ending,
                messages,
                counts,
                seconds: started.elapsed().as_secs_f64(),
            },
            out,
        ))
    }
}

/// Arrival times on the robot's clock. The scans' stamps tell how far the robot's clock is
/// from the one arrivals are measured by (this machine's, or /clock), so that commands —
/// which carry no stamp — land on the scans' time line even when a laptop's clock is
/// seconds off the robot's. A scan stamped 0 (a driver that leaves it) changes nothing.
#[derive(Debug, Default)]
pub struct RobotClock {
    offset: Option<i128>,
}

impl RobotClock {
    /// A scan stamped `stamp` arrived at `arrival` (nanoseconds).
    pub fn scan(&mut self, stamp: u64, arrival: u64) {
        if stamp > 0 {
            self.offset = Some(i128::from(stamp) - i128::from(arrival));
        }
    }

    /// The robot's time of an arrival at `arrival`.
    pub fn at(&self, arrival: u64) -> u64 {
        let t = i128::from(arrival) + self.offset.unwrap_or(0);
        t.clamp(0, i128::from(u64::MAX)) as u64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn commands_land_on_the_scans_clock() {
        let mut clock = RobotClock::default();
        assert_eq!(clock.at(5_000), 5_000, "no scan yet: arrival time");
        // The robot's clock runs 3 s behind this machine's.
        clock.scan(10_000_000_000, 13_000_000_000);
        assert_eq!(clock.at(13_050_000_000), 10_050_000_000);
        clock.scan(0, 20_000_000_000);
        assert_eq!(
            clock.at(20_000_000_000),
            17_000_000_000,
            "a zero stamp changes nothing"
        );
    }
}
