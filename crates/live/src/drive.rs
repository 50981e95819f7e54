//! A controller driving a live robot: scan → percept (read as from a file) → behavior
//! network → heading map → [`Governor`] → velocity command. The [`Driver`] holds the rules
//! with time passed in; [`drive`] is the loop around it on a link, and commands zero on every
//! way out ([`ZeroOnExit`]).
//!
//! A person corrects the controller through a teleop node's topic
//! ([`DriveTopics::teleop`]): a non-zero command on it takes over, and the robot gets the
//! person's command (through the same governor) while it is fresh — younger than the watchdog;
//! zero when it is not. [`HAND_BACK_S`] without a fresh non-zero command hands back. The
//! network steps on every scan all the same, so it takes over again where it is.
//!
//! With a [`DriveRecording`] the drive is also a trace, written as `record` writes one
//! (`LiveTrace`): the scans, sonar, tf and odometry as they come, and as `/cmd_vel` the
//! command sent (the governor's, whoever drives), stamped with the scan it answers; each
//! takeover and hand-back is an event on `/bfuse/events`, so the trace is a correction that
//! `learn` learns from only where the person drove.

use crate::governor::{Governor, Halt, Limits};
use crate::record::{LiveTrace, Merged, Source, Written, subscribe};
use crate::types::{BOOL, LASER_SCAN, RANGE, STRING, TF, TWIST};
use crate::{Ending, LiveError, Notice, ending, past, readable, received, usable};
use behaviors::{BehaviorNetwork, Controller, StepContext};
use link::{Link, Outlet, Qos};
use robot::{Command, HeadingMap};
use std::io::Write;
use std::sync::atomic::AtomicBool;
use std::sync::mpsc::{Receiver, RecvTimeoutError};
use std::time::{Duration, Instant};
use trace::live::{self, LivePercepts, MountingSource};
use trace::takeover::{HAND_BACK_S, Takeover};

/// How long `drive` waits for the robot to subscribe to its commands before warning.
const UNHEARD_AFTER: Duration = Duration::from_secs(3);

/// How often the drive loop wakes without a scan, to run the watchdog and read switches.
const TICK: Duration = Duration::from_millis(20);

/// How often the drive loop says how it goes.
const REPORT_EVERY: Duration = Duration::from_secs(10);

/// The robot's topics `drive` uses.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DriveTopics {
    /// sensor_msgs/LaserScan in.
    pub scan: String,
    /// sensor_msgs/Range in (the sonar ring), if any.
    pub sonar: Option<String>,
    /// std_msgs/Bool in: true holds the robot at zero.
    pub estop: String,
    /// geometry_msgs/Twist out.
    pub command: String,
    /// geometry_msgs/Twist in from a person's teleop node, if any: its commands take over.
    pub teleop: Option<String>,
}

/// What `drive` needs.
#[derive(Debug, Clone)]
pub struct DriveSetup {
    /// The controller.
    pub controller: Controller,
    /// Speed and acceleration limits.
    pub limits: Limits,
    /// Zero after this long without a scan.
    pub watchdog: Duration,
    /// The laser's mounting; `None` reads it from `/tf_static`.
    pub mounting: Option<trace::Mounting>,
    /// The topics.
    pub topics: DriveTopics,
    /// Stop after this long (wall clock), if set.
    pub duration: Option<Duration>,
    /// Warn when nobody subscribes to the commands (off for a dry run's preview topic).
    pub expect_listener: bool,
}

impl std::fmt::Display for DriveSetup {
    /// What the drive will do, as the person beside the robot hears it before it starts.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let t = &self.topics;
        write!(
            f,
            "driving: {} → {}{} (e-stop {}, watchdog {} s, limits {}); Ctrl-C stops",
            t.scan,
            t.command,
            if self.expect_listener {
                ""
            } else {
                " (dry run)"
            },
            t.estop,
            self.watchdog.as_secs_f64(),
            self.limits
        )?;
        if let Some(teleop) = &t.teleop {
            write!(
                f,
                "\na non-zero command on {teleop} takes over; {HAND_BACK_S} s without one hands back to the controller"
            )?;
        }
        Ok(())
    }
}

/// Where a drive writes its trace, and what else it records.
pub struct DriveRecording<'w> {
    /// The trace (MCAP, zstd), written as the drive goes.
    pub out: &'w mut dyn Write,
    /// nav_msgs/Odometry to record as `/odom`, if any.
    pub odom: Option<String>,
    /// Whether the robot runs on simulated time (`/clock`).
    pub sim_time: bool,
}

/// How a drive went.
#[derive(Debug, Clone, PartialEq)]
pub struct DriveSummary {
    /// Why it ended.
    pub ending: Ending,
    /// Scans that produced a command.
    pub scans_driven: u64,
    /// Scans not driven because stale (duplicated, or overtaken on the link).
    pub stale_scans: u64,
    /// Seconds it ran.
    pub seconds: f64,
    /// Times the person took over.
    pub takeovers: u64,
    /// What the trace holds, when recording.
    pub recorded: Option<Written>,
}

/// What a scan decided.
#[derive(Debug, Clone, PartialEq)]
pub struct Decided {
    /// The command to send.
    pub command: Command,
    /// The takeover event (`trace::takeover`) when who drives changed at this scan.
    pub takeover: Option<String>,
}

/// The rules of a drive, message by message, with time passed in.
pub struct Driver {
    network: BehaviorNetwork,
    heading_map: HeadingMap,
    percepts: LivePercepts,
    governor: Governor,
    scan_topic: String,
    watchdog: Duration,
    topic_list: &'static str,
    /// Where the mounting last reported came from (said again when that changes).
    mounting_said: Option<MountingSource>,
    halted: Option<Halt>,
    scans_driven: u64,
    /// The stamp of the last scan driven.
    last_stamp: Option<u64>,
    /// Scans not driven because stale ([`crate::gaps::stale`]).
    stale_scans: u64,
    /// When the drive began: takeover time counts from here.
    since: Instant,
    /// The person's last command on the teleop topic, and when it came.
    person: Option<(Instant, Command)>,
    takeover: Takeover,
    takeovers: u64,
}

impl Driver {
    /// A drive that begins at `now`; `topic_list` names the tool that lists the topics.
    pub fn new(setup: &DriveSetup, now: Instant, topic_list: &'static str) -> Driver {
        Driver {
            network: BehaviorNetwork::new(setup.controller.clone()),
            heading_map: HeadingMap::for_limits(&setup.limits.speed),
            percepts: LivePercepts::new(setup.mounting, setup.watchdog.as_secs_f64()),
            governor: Governor::new(setup.limits, setup.watchdog, now),
            scan_topic: setup.topics.scan.clone(),
            watchdog: setup.watchdog,
            topic_list,
            mounting_said: None,
            halted: None,
            scans_driven: 0,
            last_stamp: None,
            stale_scans: 0,
            since: now,
            person: None,
            takeover: Takeover::new("person", HAND_BACK_S),
            takeovers: 0,
        }
    }

    /// Whether the person drives.
    pub fn taken_over(&self) -> bool {
        self.takeover.taken_over()
    }

    /// Times the person took over.
    pub fn takeovers(&self) -> u64 {
        self.takeovers
    }

    /// Takes the person's command from the teleop topic, arrived at `now`.
    pub fn teleop(&mut self, cdr: &[u8], now: Instant) -> Result<(), trace::CdrError> {
        self.person = Some((now, live::read_twist(cdr, false)?));
        Ok(())
    }

    /// The person's command at `now` if it is fresh (younger than the watchdog).
    fn fresh_person(&self, now: Instant) -> Option<Command> {
        self.person
            .filter(|(at, _)| now.duration_since(*at) < self.watchdog)
            .map(|(_, command)| command)
    }

    /// The governor (what was commanded, whether the e-stop is on).
    pub fn governor(&self) -> &Governor {
        &self.governor
    }

    /// Scans that produced a command.
    pub fn scans_driven(&self) -> u64 {
        self.scans_driven
    }

    /// Scans not driven because they were stale: a duplicate of one driven, or older than
    /// the last driven by at most [`crate::gaps::REWIND`] (overtaken on the link).
    pub fn stale_scans(&self) -> u64 {
        self.stale_scans
    }

    /// Takes `/tf_static`.
    pub fn transforms(&mut self, cdr: &[u8]) -> Result<(), trace::CdrError> {
        self.percepts.transforms(cdr)
    }

    /// Takes a sonar reading.
    pub fn sonar(&mut self, cdr: &[u8]) -> Result<(), trace::CdrError> {
        self.percepts.sonar(cdr)
    }

    /// The e-stop says `on`: the command to send at once, if any.
    pub fn estop(&mut self, on: bool, notify: &mut dyn FnMut(Notice)) -> Option<Command> {
        if on != self.governor.estopped() {
            notify(Notice::EStop { on });
        }
        self.governor.on_estop(on)
    }

    /// A scan arrived at `now`: the command to send, or `None` when it could not be read or
    /// is stale ([`crate::gaps::stale`]: it neither commands nor renews the watchdog).
    pub fn scan(
        &mut self,
        cdr: &[u8],
        now: Instant,
        notify: &mut dyn FnMut(Notice),
    ) -> Option<Decided> {
        let (stamp, percept) = match self.percepts.scan(cdr) {
            Ok(scan) => scan,
            Err(e) => {
                notify(Notice::Unreadable {
                    topic: self.scan_topic.clone(),
                    reason: e.to_string(),
                });
                return None;
            }
        };
        if let Some((mounting, source)) = self.percepts.mounting()
            && self.mounting_said != Some(source)
        {
            self.mounting_said = Some(source);
            notify(Notice::Mounting { mounting, source });
        }
        if self
            .last_stamp
            .is_some_and(|last| crate::gaps::stale(stamp, last))
        {
            self.stale_scans += 1;
            return None;
        }
        self.last_stamp = Some(stamp);
        let stamp = stamp as f64 * 1e-9;
        let context = StepContext {
            time: stamp,
            pose: None,
        };
        let heading = self.network.step(&percept, &context).heading;
        let person = self.fresh_person(now);
        let input = person.is_some_and(|c| c.v != 0.0 || c.omega != 0.0);
        let time = now.duration_since(self.since).as_secs_f64();
        let takeover = self.takeover.update(time, input);
        if takeover.is_some() {
            let on = self.takeover.taken_over();
            self.takeovers += u64::from(on);
            notify(Notice::Takeover { on });
        }
        let wanted = if self.takeover.taken_over() {
            person.unwrap_or_default()
        } else {
            self.heading_map.command_for_vector(heading)
        };
        self.scans_driven += 1;
        Some(Decided {
            command: self.governor.on_scan(now, stamp, wanted),
            takeover,
        })
    }

    /// The watchdog at `now`: `Some(zero)` to send while no scan comes; says when it fires
    /// and when scans return.
    pub fn watch(&mut self, now: Instant, notify: &mut dyn FnMut(Notice)) -> Option<Command> {
        let halt = self.governor.check(now);
        let was = std::mem::replace(&mut self.halted, halt);
        match halt {
            Some(Halt::Stale) => {
                if was != Some(Halt::Stale) {
                    notify(Notice::Stale {
                        topic: self.scan_topic.clone(),
                        watchdog: self.watchdog.as_secs_f64(),
                        never: !self.governor.has_scanned(),
                        topic_list: self.topic_list,
                    });
                }
                Some(Command::default())
            }
            None if was == Some(Halt::Stale) => {
                notify(Notice::ScansBack {
                    topic: self.scan_topic.clone(),
                });
                None
            }
            _ => None,
        }
    }

    /// How long the loop may wait for a scan before the watchdog must be run.
    pub fn wait(&self, now: Instant) -> Duration {
        // Wake at the watchdog's deadline, not a tick after it.
        self.governor.until_stale(now).map_or(TICK, |w| w.min(TICK))
    }
}

/// Publishes a zero command when dropped: on every way out of `drive`, unwinding included.
pub struct ZeroOnExit<'a>(pub &'a dyn Outlet);

impl Drop for ZeroOnExit<'_> {
    fn drop(&mut self) {
        if let Err(e) = self.0.publish(&live::twist(Command::default())) {
            eprintln!("error: the final zero command was not sent: {e}");
        }
    }
}

/// A drive's trace: what the driver reads, written as it reads it, and what only the trace
/// keeps (tf, odometry) from subscriptions of its own.
struct DriveTrace<'w> {
    trace: LiveTrace<&'w mut dyn Write>,
    sources: Vec<Source>,
    merged: Merged,
}

impl<'w> DriveTrace<'w> {
    /// Subscribes to what the trace keeps beside the driver's topics (`/tf_static` too
    /// unless the driver reads it).
    fn start(
        link: &dyn Link,
        recording: DriveRecording<'w>,
        driver_reads_tf_static: bool,
    ) -> Result<DriveTrace<'w>, LiveError> {
        let sources = Source::frames(!driver_reads_tf_static, recording.odom.as_deref());
        let merged = subscribe(link, &sources, recording.sim_time)?;
        Ok(DriveTrace {
            trace: LiveTrace::new(recording.out, recording.sim_time)?,
            sources,
            merged,
        })
    }

    /// Writes what came on the trace's own subscriptions.
    fn take_own(&mut self, notify: &mut dyn FnMut(Notice)) -> Result<(), LiveError> {
        for message in self.merged.try_iter() {
            self.trace.take(&self.sources, message, notify)?;
        }
        Ok(())
    }

    /// Writes the final zero command (the one [`ZeroOnExit`] sends) and finishes the trace.
    fn finish(mut self) -> Result<Written, LiveError> {
        let now = self.trace.now();
        let zero = live::twist(Command::default());
        self.trace.write("/cmd_vel", TWIST, now, &zero)?;
        Ok(self.trace.finish()?.0)
    }
}

/// Sends `command` to the robot and, when recording, writes it on `/cmd_vel` at `time` (the
/// time of the scan it answers), else now.
fn send(
    outlet: &dyn Outlet,
    trace: &mut Option<DriveTrace>,
    command: Command,
    time: Option<u64>,
) -> Result<(), LiveError> {
    let cdr = live::twist(command);
    outlet.publish(&cdr)?;
    if let Some(t) = trace {
        let time = time.unwrap_or_else(|| t.trace.now());
        t.trace.write("/cmd_vel", TWIST, time, &cdr)?;
    }
    Ok(())
}

/// Gives the driver a message from `topic` through `read`; when recording, writes it on
/// `trace_topic` first.
fn take(
    delivery: link::Delivery,
    topic: &str,
    trace_topic: &'static str,
    trace: &mut Option<DriveTrace>,
    notify: &mut dyn FnMut(Notice),
    read: impl FnOnce(&[u8]) -> Result<(), trace::CdrError>,
) -> Result<(), LiveError> {
    let Some(sample) = received(delivery, topic, notify) else {
        return Ok(());
    };
    if let Some(t) = trace {
        t.trace
            .arrived(trace_topic, &sample.type_name, &sample.cdr)?;
    }
    readable(&sample, topic, notify, read);
    Ok(())
}

/// [`take`] for `/tf_static`: the laser's mounting, read before the first scan and after.
fn take_tf_static(
    delivery: link::Delivery,
    trace: &mut Option<DriveTrace>,
    notify: &mut dyn FnMut(Notice),
    driver: &mut Driver,
) -> Result<(), LiveError> {
    take(delivery, "/tf_static", "/tf_static", trace, notify, |cdr| {
        driver.transforms(cdr)
    })
}

/// What a drive listens to beside the scans: the e-stop, a person's teleop, the laser's
/// mounting (unless the setup gives it) and the sonar.
struct Listening<'t> {
    topics: &'t DriveTopics,
    sonar: Option<(&'t String, Receiver<link::Delivery>)>,
    estop: Receiver<link::Delivery>,
    teleop: Option<(&'t String, Receiver<link::Delivery>)>,
    tf_static: Option<Receiver<link::Delivery>>,
}

impl<'t> Listening<'t> {
    fn subscribe(link: &dyn Link, setup: &'t DriveSetup) -> Result<Listening<'t>, LiveError> {
        let topics = &setup.topics;
        let sonar = match &topics.sonar {
            Some(t) => Some((t, link.subscribe(t, Some(RANGE), Qos::Sensor)?)),
            None => None,
        };
        // Best effort hears an e-stop from publishers of either reliability.
        let estop = link.subscribe(&topics.estop, Some(BOOL), Qos::Sensor)?;
        let teleop = match &topics.teleop {
            Some(t) => Some((t, link.subscribe(t, Some(TWIST), Qos::Sensor)?)),
            None => None,
        };
        // The mounting comes from /tf_static unless the setup gives it.
        let tf_static = match setup.mounting {
            Some(_) => None,
            None => Some(link.subscribe("/tf_static", Some(TF), Qos::Latched)?),
        };
        Ok(Listening {
            topics,
            sonar,
            estop,
            teleop,
            tf_static,
        })
    }

    /// Takes what came while waiting for a scan, so that the scan is driven with the
    /// person's latest command and the e-stop's latest word: an e-stop commands zero at once.
    fn take_waiting(
        &self,
        outlet: &dyn Outlet,
        trace: &mut Option<DriveTrace>,
        driver: &mut Driver,
        notify: &mut dyn FnMut(Notice),
    ) -> Result<(), LiveError> {
        for delivery in self.estop.try_iter() {
            if let Some(on) = usable(delivery, &self.topics.estop, notify, live::read_bool)
                && let Some(zero) = driver.estop(on, notify)
            {
                send(outlet, trace, zero, None)?;
            }
        }
        if let Some((topic, person)) = &self.teleop {
            for delivery in person.try_iter() {
                usable(delivery, topic, notify, |cdr| {
                    driver.teleop(cdr, Instant::now())
                });
            }
        }
        for delivery in self.tf_static.iter().flat_map(Receiver::try_iter) {
            take_tf_static(delivery, trace, notify, driver)?;
        }
        if let Some((topic, sonar)) = &self.sonar {
            for delivery in sonar.try_iter() {
                take(delivery, topic, "/sonar", trace, notify, |cdr| {
                    driver.sonar(cdr)
                })?;
            }
        }
        if let Some(t) = trace {
            t.take_own(notify)?;
        }
        Ok(())
    }
}

/// Drives one scan: recorded, turned into a command (and a takeover event, if any), sent.
fn drive_scan(
    scan: Result<link::Delivery, RecvTimeoutError>,
    scan_topic: &str,
    outlet: &dyn Outlet,
    trace: &mut Option<DriveTrace>,
    driver: &mut Driver,
    notify: &mut dyn FnMut(Notice),
) -> Result<(), LiveError> {
    match scan {
        Ok(Ok(sample)) => {
            let time = match trace {
                Some(t) => Some(t.trace.arrived("/scan", &sample.type_name, &sample.cdr)?),
                None => None,
            };
            if let Some(decided) = driver.scan(&sample.cdr, Instant::now(), notify) {
                if let (Some(t), Some(time), Some(event)) = (&mut *trace, time, &decided.takeover) {
                    t.trace
                        .write("/bfuse/events", STRING, time, &live::string(event))?;
                }
                send(outlet, trace, decided.command, time)?;
            }
        }
        Ok(Err(e)) => notify(Notice::LinkTrouble {
            topic: scan_topic.to_string(),
            error: e.to_string(),
        }),
        Err(RecvTimeoutError::Timeout) => {}
        Err(RecvTimeoutError::Disconnected) => return Err(LiveError::Closed),
    }
    Ok(())
}

/// What a drive tells as it goes: that nobody hears its commands (once), and its progress
/// every [`REPORT_EVERY`].
struct Telling {
    started: Instant,
    last_report: Instant,
    warned_unheard: bool,
}

impl Telling {
    fn tell(
        &mut self,
        setup: &DriveSetup,
        outlet: &dyn Outlet,
        driver: &Driver,
        middleware: link::Middleware,
        notify: &mut dyn FnMut(Notice),
    ) {
        if setup.expect_listener
            && !self.warned_unheard
            && self.started.elapsed() >= UNHEARD_AFTER
            && outlet.subscribers() == 0
        {
            self.warned_unheard = true;
            notify(Notice::Unheard {
                topic: setup.topics.command.clone(),
                after: UNHEARD_AFTER.as_secs(),
                hint: middleware.unheard_hint(),
            });
        }
        if self.last_report.elapsed() >= REPORT_EVERY {
            self.last_report = Instant::now();
            let c = driver.governor().commanded();
            notify(Notice::Progress {
                elapsed: self.started.elapsed().as_secs_f64(),
                what: format!(
                    "{} scans driven; now v {:.2} m/s, ω {:.0}°/s{}",
                    driver.scans_driven(),
                    c.v,
                    c.omega.to_degrees(),
                    if driver.taken_over() {
                        " (you drive)"
                    } else {
                        ""
                    }
                ),
            });
        }
    }
}

/// Drives the robot on `link` until `stop` is raised, the robot's side asks, or the
/// duration passes; commands zero on the way out, whichever it is. With `recording`, writes
/// the drive as a trace and finishes it on every way out but a panic, an error included.
pub fn drive(
    link: &dyn Link,
    setup: &DriveSetup,
    recording: Option<DriveRecording<'_>>,
    stop: &AtomicBool,
    notify: &mut dyn FnMut(Notice),
) -> Result<DriveSummary, LiveError> {
    let topics = &setup.topics;
    let outlet = link.advertise(&topics.command, TWIST, Qos::Reliable)?;
    let _zero = ZeroOnExit(&*outlet);
    let scans = link.subscribe(&topics.scan, Some(LASER_SCAN), Qos::Sensor)?;
    let listening = Listening::subscribe(link, setup)?;
    let mut trace = match recording {
        Some(r) => Some(DriveTrace::start(link, r, listening.tf_static.is_some())?),
        None => None,
    };
    let middleware = link.middleware();
    let mut driver = Driver::new(setup, Instant::now(), middleware.topic_list());
    // /tf_static is latched: when the robot has one it comes at once; read it before the
    // first scan so that scan is read with the right mounting.
    if let Some(tf) = &listening.tf_static
        && let Ok(delivery) = tf.recv_timeout(Duration::from_secs(1))
    {
        take_tf_static(delivery, &mut trace, notify, &mut driver)?;
    }
    let started = Instant::now();
    let mut telling = Telling {
        started,
        last_report: started,
        warned_unheard: false,
    };
    let mut steer = || -> Result<Ending, LiveError> {
        loop {
            if let Some(why) = ending(stop, link, past(started, setup.duration)) {
                return Ok(why);
            }
            // The scan first, then what came while waiting for it.
            let scan = scans.recv_timeout(driver.wait(Instant::now()));
            listening.take_waiting(&*outlet, &mut trace, &mut driver, notify)?;
            drive_scan(
                scan,
                &topics.scan,
                &*outlet,
                &mut trace,
                &mut driver,
                notify,
            )?;
            if let Some(zero) = driver.watch(Instant::now(), notify) {
                send(&*outlet, &mut trace, zero, None)?;
            }
            telling.tell(setup, &*outlet, &driver, middleware, notify);
        }
    };
    let steered = steer();
    // What was written is kept however the drive ended.
    let recorded = trace.map(DriveTrace::finish).transpose();
    let ending = steered?;
    Ok(DriveSummary {
        ending,
        scans_driven: driver.scans_driven(),
        stale_scans: driver.stale_scans(),
        seconds: started.elapsed().as_secs_f64(),
        takeovers: driver.takeovers(),
        recorded: recorded?,
    })
}
