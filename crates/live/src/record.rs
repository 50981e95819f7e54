//! A live demonstration into a trace: the robot's scans, the person's commands, tf and
//! odometry, written as they arrive (a chunk a second, so a killed recorder loses at most
//! that second), stamped on the robot's clock. A scan is written only if its stamp is newer
//! than every scan's before it (a [`ScanStream`]): a link that duplicates or reorders never
//! makes a step twice or out of order, and the gaps a lossy link leaves are counted
//! ([`Written::scans`]), never filled in. The writer, [`LiveTrace`], and the merged
//! subscriptions ([`subscribe`]) serve `drive --record` too.

use crate::gaps::{GapReport, ScanStream, ScanVerdict};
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
    /// What was written.
    pub written: Written,
    /// Seconds it ran.
    pub seconds: f64,
}

/// What a live trace holds.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Written {
    /// Messages written.
    pub messages: u64,
    /// Messages on each trace topic.
    pub counts: BTreeMap<&'static str, u64>,
    /// The scans' gaps, and the scans dropped as duplicates or late.
    pub scans: GapReport,
}

impl Written {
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
pub(crate) struct Source {
    robot_topic: String,
    trace_topic: &'static str,
    /// `None`: a velocity command, Twist or TwistStamped as the publisher has it.
    type_name: Option<&'static str>,
    qos: Qos,
}

impl Source {
    pub(crate) fn new(
        robot_topic: &str,
        trace_topic: &'static str,
        type_name: Option<&'static str>,
        qos: Qos,
    ) -> Source {
        Source {
            robot_topic: robot_topic.to_string(),
            trace_topic,
            type_name,
            qos,
        }
    }

    /// `/tf` and `/tf_static` (when `tf_static`), and the odometry if any: what a trace keeps
    /// beside the scans and commands.
    pub(crate) fn frames(tf_static: bool, odom: Option<&str>) -> Vec<Source> {
        let mut sources = vec![Source::new("/tf", "/tf", Some(TF), Qos::Sensor)];
        if tf_static {
            sources.push(Source::new(
                "/tf_static",
                "/tf_static",
                Some(TF),
                Qos::Latched,
            ));
        }
        if let Some(t) = odom {
            sources.push(Source::new(t, "/odom", Some(ODOMETRY), Qos::Sensor));
        }
        sources
    }
}

/// Messages of several sources merged into one channel, tagged by the source's index; the
/// clock, when simulated, is tag `None`.
pub(crate) type Merged = Receiver<(Option<usize>, Delivery)>;

/// Subscribes to every source on `link`, and to `/clock` when `sim_time`.
pub(crate) fn subscribe(
    link: &dyn Link,
    sources: &[Source],
    sim_time: bool,
) -> Result<Merged, LiveError> {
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
    if sim_time {
        forward(None, link.subscribe("/clock", Some(CLOCK), Qos::Sensor)?);
    }
    Ok(merged)
}

impl RecordSetup {
    fn sources(&self) -> Vec<Source> {
        let mut sources = vec![
            Source::new(&self.scan, "/scan", Some(LASER_SCAN), Qos::Sensor),
            Source::new(&self.command, "/cmd_vel", None, Qos::Reliable),
        ];
        if let Some(t) = &self.sonar {
            sources.push(Source::new(t, "/sonar", Some(RANGE), Qos::Sensor));
        }
        sources.extend(Source::frames(true, self.odom.as_deref()));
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

/// A trace written as a live loop goes, `record`'s and `drive`'s alike: each message stamped
/// on the robot's clock as it arrives ([`RobotClock`], or `/clock` when simulated), counted
/// by trace topic, a chunk closed every second.
pub(crate) struct LiveTrace<W: Write> {
    recorder: TopicRecorder<W>,
    sim_time: bool,
    /// The last `/clock` time, when simulated.
    clock: Option<u64>,
    robot_clock: RobotClock,
    counts: BTreeMap<&'static str, u64>,
    scans: ScanStream,
}

impl<W: Write> LiveTrace<W> {
    /// Starts a trace into `out` (MCAP, zstd).
    pub(crate) fn new(out: W, sim_time: bool) -> Result<LiveTrace<W>, LiveError> {
        Ok(LiveTrace {
            recorder: TopicRecorder::new(out, Compression::Zstd)?,
            sim_time,
            clock: None,
            robot_clock: RobotClock::default(),
            counts: BTreeMap::new(),
            scans: ScanStream::new(),
        })
    }

    /// Messages on each trace topic so far.
    pub(crate) fn counts(&self) -> &BTreeMap<&'static str, u64> {
        &self.counts
    }

    /// Now, on the clock arrivals are measured by.
    fn arrival(&self) -> u64 {
        if self.sim_time {
            // Before the first /clock message, simulated time is 0 in ROS.
            self.clock.unwrap_or(0)
        } else {
            SystemTime::now()
                .duration_since(SystemTime::UNIX_EPOCH)
                .map_or(0, |d| d.as_nanos() as u64)
        }
    }

    /// Now, on the robot's clock.
    pub(crate) fn now(&self) -> u64 {
        self.robot_clock.at(self.arrival())
    }

    /// Writes `cdr`, arrived now, on `trace_topic`; a scan's stamp sets the robot's clock.
    /// A scan whose stamp is not newer than the last written one's (a duplicate, or overtaken
    /// on the link) is counted and not written. Returns its time on the robot's clock.
    pub(crate) fn arrived(
        &mut self,
        trace_topic: &'static str,
        type_name: &str,
        cdr: &[u8],
    ) -> Result<u64, LiveError> {
        let arrival = self.arrival();
        if trace_topic == "/scan"
            && let Ok(stamp) = live::read_stamp(cdr)
        {
            if self.scans.offer(stamp) != ScanVerdict::Kept {
                return Ok(self.robot_clock.at(arrival));
            }
            self.robot_clock.scan(stamp, arrival);
        }
        // A scan's time is its stamp, exactly: what answers it is written at the same time.
        let time = self.robot_clock.at(arrival);
        self.write(trace_topic, type_name, time, cdr)?;
        Ok(time)
    }

    /// Writes `cdr` on `trace_topic` at `time` (the robot's clock).
    pub(crate) fn write(
        &mut self,
        trace_topic: &'static str,
        type_name: &str,
        time: u64,
        cdr: &[u8],
    ) -> Result<(), LiveError> {
        self.recorder.record(trace_topic, type_name, time, cdr)?;
        *self.counts.entry(trace_topic).or_default() += 1;
        Ok(())
    }

    /// Takes a message of `sources` (tag `None`: the clock) and writes it.
    pub(crate) fn take(
        &mut self,
        sources: &[Source],
        (tag, delivery): (Option<usize>, Delivery),
        notify: &mut dyn FnMut(Notice),
    ) -> Result<(), LiveError> {
        let Some(i) = tag else {
            self.clock = usable(delivery, "/clock", notify, live::read_stamp).or(self.clock);
            return Ok(());
        };
        let source = &sources[i];
        let sample = match delivery {
            Ok(s) => s,
            Err(e) => {
                notify(Notice::LinkTrouble {
                    topic: source.robot_topic.clone(),
                    error: e.to_string(),
                });
                return Ok(());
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
        self.arrived(source.trace_topic, &sample.type_name, &sample.cdr)?;
        Ok(())
    }

    /// Writes the summary and footer: what was written, and `out`.
    pub(crate) fn finish(self) -> Result<(Written, W), LiveError> {
        let written = Written {
            messages: self.recorder.messages(),
            counts: self.counts,
            scans: self.scans.report(),
        };
        Ok((written, self.recorder.finish()?))
    }
}

/// A recording subscribed to its topics, not yet writing: the output is opened only once
/// the link has accepted the subscriptions, so a failed start leaves no empty file behind.
pub struct Recording<'l> {
    link: &'l dyn Link,
    setup: RecordSetup,
    sources: Vec<Source>,
    merged: Merged,
}

impl<'l> Recording<'l> {
    /// Subscribes to every topic of `setup` on `link`.
    pub fn start(link: &'l dyn Link, setup: &RecordSetup) -> Result<Recording<'l>, LiveError> {
        let sources = setup.sources();
        let merged = subscribe(link, &sources, setup.sim_time)?;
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
        let mut trace = LiveTrace::new(out, setup.sim_time)?;
        let started = Instant::now();
        let mut last_report = started;
        let ending = loop {
            if let Some(why) = ending(stop, link, past(started, setup.duration)) {
                break why;
            }
            if last_report.elapsed() >= REPORT_EVERY {
                last_report = Instant::now();
                notify(Notice::Progress {
                    elapsed: started.elapsed().as_secs_f64(),
                    what: counts_line(trace.counts()),
                });
                setup
                    .silent(trace.counts(), topic_list)
                    .into_iter()
                    .for_each(&mut *notify);
            }
            match merged.recv_timeout(Duration::from_millis(100)) {
                Ok(message) => trace.take(&sources, message, notify)?,
                Err(RecvTimeoutError::Timeout) => continue,
                Err(RecvTimeoutError::Disconnected) => return Err(LiveError::Closed),
            }
        };
        let (written, out) = trace.finish()?;
        setup
            .silent(&written.counts, topic_list)
            .into_iter()
            .for_each(&mut *notify);
        Ok((
            RecordSummary {
                ending,
                written,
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
