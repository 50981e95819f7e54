//! The live robot: `bfuse drive` (a controller driving a ROS 1 robot, safely), `bfuse record`
//! (a live demonstration into a trace) and `bfuse sim --ros1` (the simulator as a ROS node).
//!
//! The link (crate `link`) carries messages; what the robot is told is decided here, and
//! every way out of `drive` — the end, Ctrl-C, SIGTERM, a shutdown from the master, an error,
//! a panic — commands zero ([`ZeroOnExit`]).

use crate::cli::{DriveArgs, RecordArgs, SimArgs};
use anyhow::{Context, Result, bail};
use behaviors::{BehaviorNetwork, StepContext};
use link::{Delivery, Link, Outlet, Ros1Node, Ros1Options};
use robot::{Command, DriveLimits, HeadingMap};
use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError};
use std::time::{Duration, Instant, SystemTime};
use trace::live::{self, LivePercepts, MountingSource};
use trace::{Compression, StepEncoder, StepRecord, Topic, TopicRecorder, TraceHeader};

const LASER_SCAN: &str = "sensor_msgs/msg/LaserScan";
const RANGE: &str = "sensor_msgs/msg/Range";
const TWIST: &str = "geometry_msgs/msg/Twist";
const TWIST_STAMPED: &str = "geometry_msgs/msg/TwistStamped";

/// How long `drive` waits for the robot to subscribe to its commands before warning.
const UNHEARD_AFTER: Duration = Duration::from_secs(3);

/// How often the drive loop wakes without a scan, to run the watchdog and read switches.
const TICK: Duration = Duration::from_millis(20);

/// The node of a command, on the master `ROS_MASTER_URI` names, reachable as `ROS_IP` or
/// `ROS_HOSTNAME` (ROS's own defaults otherwise).
fn connect(name: &str) -> Result<Ros1Node> {
    let var = |k: &str| std::env::var(k).ok().filter(|v| !v.is_empty());
    let master_uri = var("ROS_MASTER_URI").unwrap_or_else(|| "http://localhost:11311/".into());
    let host = var("ROS_IP")
        .or_else(|| var("ROS_HOSTNAME"))
        .unwrap_or_else(|| "localhost".into());
    let options = Ros1Options {
        master_uri,
        host,
        name: format!("/{name}"),
    };
    Ok(Ros1Node::new(options)?)
}

/// A flag raised by Ctrl-C or SIGTERM.
fn stop_signal() -> Result<Arc<AtomicBool>> {
    let flag = Arc::new(AtomicBool::new(false));
    for signal in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register(signal, Arc::clone(&flag))
            .context("installing signal handlers")?;
    }
    Ok(flag)
}

/// Why a live loop ends now, if it does: a signal, the master, or its duration.
fn ending(stop: &AtomicBool, link: &dyn Link, duration_past: bool) -> Option<&'static str> {
    if stop.load(Ordering::SeqCst) {
        Some("stopped")
    } else if link.stop_requested() {
        Some("the master asked this node to shut down")
    } else if duration_past {
        Some("--duration reached")
    } else {
        None
    }
}

/// Whether `duration` wall-clock seconds (if any) have passed since `started`.
fn wall_past(started: Instant, duration: Option<f64>) -> bool {
    duration.is_some_and(|d| started.elapsed().as_secs_f64() >= d)
}

fn check_seconds(flag: &str, value: Option<f64>) -> Result<()> {
    match value {
        Some(s) if !(s.is_finite() && s > 0.0) => {
            bail!("--{flag}: must be a positive number of seconds, got {s}")
        }
        _ => Ok(()),
    }
}

/// Speed and acceleration limits.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Limits {
    speed: DriveLimits,
    /// m/s².
    accel: f64,
    /// rad/s².
    turn_accel: f64,
}

impl Limits {
    fn parse(text: &str) -> Result<Limits> {
        let [v, w, a, b] = crate::simulate::numbers::<4>("limits", text)?;
        if [v, w, a, b].iter().any(|x| *x <= 0.0) {
            bail!("--limits: every limit must be positive, got \"{text}\"");
        }
        Ok(Limits {
            speed: DriveLimits {
                v_max: v,
                omega_max: w.to_radians(),
            },
            accel: a,
            turn_accel: b.to_radians(),
        })
    }
}

/// What the robot is told: the controller's wish within the limits, zero when the scans stop
/// coming or the e-stop is on. Time is passed in, so the rules are tested without waiting.
#[derive(Debug)]
struct Governor {
    limits: Limits,
    watchdog: Duration,
    /// When driving began: the watchdog counts from here until the first scan.
    since: Instant,
    last_scan: Option<Instant>,
    last_stamp: Option<f64>,
    commanded: Command,
    estop: bool,
}

/// Why the governor commands zero.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Halt {
    /// No scan for the watchdog period.
    Stale,
    /// The e-stop is on.
    EStop,
}

impl Governor {
    fn new(limits: Limits, watchdog: Duration, now: Instant) -> Governor {
        Governor {
            limits,
            watchdog,
            since: now,
            last_scan: None,
            last_stamp: None,
            commanded: Command::default(),
            estop: false,
        }
    }

    /// A scan stamped `stamp` (seconds) arrived at `now` and the controller wants `wanted`:
    /// the command to send. Acceleration is limited over the time between the scans' stamps
    /// (the robot's clock, which a simulator may run faster than the wall's).
    fn on_scan(&mut self, now: Instant, stamp: f64, wanted: Command) -> Command {
        let since_last = self.last_stamp.map(|t| stamp - t);
        let wall = self.last_scan.map(|t| now.duration_since(t).as_secs_f64());
        self.last_scan = Some(now);
        self.last_stamp = Some(stamp);
        // A stamp that does not advance (a driver that leaves it 0) falls back on the wall.
        let dt = match (since_last, wall) {
            (Some(dt), _) if dt > 0.0 => dt,
            (_, Some(dt)) => dt,
            _ => 0.0,
        }
        .min(self.watchdog.as_secs_f64());
        if self.estop {
            self.commanded = Command::default();
            return self.commanded;
        }
        let wanted = self.limits.speed.clamp(wanted);
        let step = |from: f64, to: f64, rate: f64| from + (to - from).clamp(-rate * dt, rate * dt);
        self.commanded = Command {
            v: step(self.commanded.v, wanted.v, self.limits.accel),
            omega: step(self.commanded.omega, wanted.omega, self.limits.turn_accel),
        };
        self.commanded
    }

    /// The e-stop switched; `Some(zero)` to send at once when it went on.
    fn on_estop(&mut self, on: bool) -> Option<Command> {
        self.estop = on;
        on.then(|| self.halt())
    }

    /// At `now` with no scan: `Some(why)` when the robot must be held at zero.
    fn check(&mut self, now: Instant) -> Option<Halt> {
        let last = self.last_scan.unwrap_or(self.since);
        let stale = now.duration_since(last) >= self.watchdog;
        if self.estop {
            Some(Halt::EStop)
        } else if stale {
            self.halt();
            Some(Halt::Stale)
        } else {
            None
        }
    }

    /// How long until the watchdog fires, if it has not.
    fn until_stale(&self, now: Instant) -> Option<Duration> {
        // None once past the deadline: the loop then wakes every tick.
        let deadline = self.last_scan.unwrap_or(self.since) + self.watchdog;
        deadline.checked_duration_since(now)
    }

    /// Forgets the speed: after a halt the robot ramps up from zero again.
    fn halt(&mut self) -> Command {
        self.commanded = Command::default();
        self.commanded
    }
}

/// Publishes a zero command when dropped: on every way out of `drive`, unwinding included.
struct ZeroOnExit<'a>(&'a dyn Outlet);

impl Drop for ZeroOnExit<'_> {
    fn drop(&mut self) {
        if let Err(e) = self.0.publish(&live::twist(Command::default())) {
            eprintln!("error: the final zero command was not sent: {e}");
        }
    }
}

pub fn drive(args: &DriveArgs) -> Result<()> {
    check_seconds("watchdog", Some(args.watchdog))?;
    check_seconds("duration", args.duration)?;
    let limits = Limits::parse(&args.limits)?;
    let mounting = args.mounting.mounting()?;
    let controller = crate::controllers::load(&args.controller)?;
    let stop = stop_signal()?;
    let node = connect("bfuse_drive")?;
    let topic = if args.dry_run {
        &args.preview_topic
    } else {
        &args.cmd_topic
    };
    let outlet = node.advertise(topic, TWIST, false)?;
    let _zero = ZeroOnExit(&*outlet);
    let scans = node.subscribe(&args.topics.scan_topic, Some(LASER_SCAN))?;
    let sonar = match args.topics.sonar_topic.as_str() {
        "" => None,
        t => Some(node.subscribe(t, Some(RANGE))?),
    };
    let estop = node.subscribe(&args.estop_topic, Some("std_msgs/msg/Bool"))?;
    // The mounting comes from /tf_static unless the flags give it.
    let tf_static = match mounting {
        Some(_) => None,
        None => Some(node.subscribe("/tf_static", Some("tf2_msgs/msg/TFMessage"))?),
    };
    eprintln!(
        "driving: {} → {topic}{} (e-stop {}, watchdog {} s, limits {} m/s, {:.0}°/s, {} m/s², {:.0}°/s²); Ctrl-C stops",
        args.topics.scan_topic,
        if args.dry_run { " (dry run)" } else { "" },
        args.estop_topic,
        args.watchdog,
        limits.speed.v_max,
        limits.speed.omega_max.to_degrees(),
        limits.accel,
        limits.turn_accel.to_degrees()
    );
    let mut percepts = LivePercepts::new(mounting, args.watchdog);
    // /tf_static is latched: when the robot has one it comes at once; read it before the
    // first scan so that scan is read with the right mounting.
    if let Some(tf) = &tf_static
        && let Ok(delivery) = tf.recv_timeout(Duration::from_secs(1))
    {
        usable(delivery, "/tf_static", |cdr| percepts.transforms(cdr));
    }
    let mut pilot = LivePilot {
        network: BehaviorNetwork::new(controller),
        heading_map: HeadingMap::for_limits(&limits.speed),
        percepts,
        governor: Governor::new(
            limits,
            Duration::from_secs_f64(args.watchdog),
            Instant::now(),
        ),
        outlet: &*outlet,
        mounting_said: None,
    };
    let started = Instant::now();
    let mut halted: Option<Halt> = None;
    let mut scans_driven = 0u64;
    let mut last_report = Instant::now();
    let mut warned_unheard = false;
    let ended = loop {
        if let Some(why) = ending(&stop, &node, wall_past(started, args.duration)) {
            break why;
        }
        for delivery in estop.try_iter() {
            if let Some(on) = usable(delivery, &args.estop_topic, live::read_bool) {
                if on && !pilot.governor.estop {
                    eprintln!("e-stop on: commanding zero");
                } else if !on && pilot.governor.estop {
                    eprintln!("e-stop released");
                }
                if let Some(zero) = pilot.governor.on_estop(on) {
                    pilot.send(zero)?;
                }
            }
        }
        for delivery in tf_static.iter().flat_map(Receiver::try_iter) {
            usable(delivery, "/tf_static", |cdr| pilot.percepts.transforms(cdr));
        }
        if let Some(sonar) = &sonar {
            for delivery in sonar.try_iter() {
                usable(delivery, &args.topics.sonar_topic, |cdr| {
                    pilot.percepts.sonar(cdr)
                });
            }
        }
        // Wake at the watchdog's deadline, not a tick after it.
        let wait = pilot
            .governor
            .until_stale(Instant::now())
            .map_or(TICK, |w| w.min(TICK));
        match scans.recv_timeout(wait) {
            Ok(Ok(sample)) => scans_driven += u64::from(pilot.drive(&sample.cdr)?),
            Ok(Err(e)) => eprintln!("warning: {}: {e}", args.topics.scan_topic),
            Err(RecvTimeoutError::Timeout) => {}
            Err(RecvTimeoutError::Disconnected) => bail!("the link closed"),
        }
        let halt = pilot.governor.check(Instant::now());
        if halt == Some(Halt::Stale) {
            pilot.send(Command::default())?;
            if halted != Some(Halt::Stale) {
                let topic = &args.topics.scan_topic;
                if pilot.governor.last_scan.is_none() {
                    eprintln!(
                        "warning: no scan on {topic} in the first {} s: commanding zero (is --scan-topic right? `rostopic list` shows the topics)",
                        args.watchdog
                    );
                } else {
                    eprintln!(
                        "warning: no scan on {topic} for {} s: commanding zero until scans come again",
                        args.watchdog
                    );
                }
            }
        } else if halted == Some(Halt::Stale) && halt.is_none() {
            eprintln!("scans on {} again: driving", args.topics.scan_topic);
        }
        if !args.dry_run
            && !warned_unheard
            && started.elapsed() >= UNHEARD_AFTER
            && outlet.subscribers() == 0
        {
            warned_unheard = true;
            eprintln!(
                "warning: nobody subscribes to {topic} after {} s: the robot's base listens elsewhere (set --cmd-topic) or cannot reach this machine (set ROS_IP to this machine's address on the robot's network)",
                UNHEARD_AFTER.as_secs()
            );
        }
        halted = halt;
        if last_report.elapsed() >= Duration::from_secs(10) {
            last_report = Instant::now();
            let c = pilot.governor.commanded;
            eprintln!(
                "{:.0} s: {scans_driven} scans driven; now v {:.2} m/s, ω {:.0}°/s",
                started.elapsed().as_secs_f64(),
                c.v,
                c.omega.to_degrees()
            );
        }
    };
    eprintln!(
        "{ended}: {scans_driven} scans driven in {:.1} s; commanding zero",
        started.elapsed().as_secs_f64()
    );
    Ok(())
}

/// A delivery's content, or `None` after a warning (a broken message never stops the loop).
fn usable<T, E: std::fmt::Display>(
    delivery: Delivery,
    topic: &str,
    read: impl FnOnce(&[u8]) -> Result<T, E>,
) -> Option<T> {
    let sample = match delivery {
        Ok(s) => s,
        Err(e) => {
            eprintln!("warning: {topic}: {e}");
            return None;
        }
    };
    match read(&sample.cdr) {
        Ok(v) => Some(v),
        Err(e) => {
            eprintln!("warning: {topic}: a message bfuse cannot read ({e}); ignored");
            None
        }
    }
}

/// The controller on a live robot: scan → percept → network → governor → command.
struct LivePilot<'a> {
    network: BehaviorNetwork,
    heading_map: HeadingMap,
    percepts: LivePercepts,
    governor: Governor,
    outlet: &'a dyn Outlet,
    /// Where the mounting last reported came from (said again when that changes).
    mounting_said: Option<MountingSource>,
}

impl LivePilot<'_> {
    /// Drives on one scan; `false` when the scan could not be read.
    fn drive(&mut self, cdr: &[u8]) -> Result<bool> {
        let (stamp, percept) = match self.percepts.scan(cdr) {
            Ok(scan) => scan,
            Err(e) => {
                eprintln!("warning: a scan bfuse cannot read ({e}); ignored");
                return Ok(false);
            }
        };
        if let Some((m, source)) = self.percepts.mounting()
            && self.mounting_said != Some(source)
        {
            self.mounting_said = Some(source);
            let at = format!(
                "({:.3}, {:.3}) m, yaw {:.1}°{}",
                m.offset[0],
                m.offset[1],
                m.yaw.to_degrees(),
                if m.upside_down { ", upside down" } else { "" }
            );
            match source {
                MountingSource::Given => eprintln!("laser mounted at {at} (flags)"),
                MountingSource::Tf => eprintln!("laser mounted at {at} (from /tf_static)"),
                MountingSource::Assumed => eprintln!(
                    "warning: no /tf_static transform for the laser's frame: assuming it at the robot's centre, facing forward (set --laser-offset, --laser-yaw, --laser-upside-down as for learn)"
                ),
            }
        }
        let stamp = stamp as f64 * 1e-9;
        let context = StepContext {
            time: stamp,
            pose: None,
        };
        let heading = self.network.step(&percept, &context).heading;
        let wanted = self.heading_map.command_for_vector(heading);
        let command = self.governor.on_scan(Instant::now(), stamp, wanted);
        self.send(command)?;
        Ok(true)
    }

    fn send(&self, command: Command) -> Result<()> {
        Ok(self.outlet.publish(&live::twist(command))?)
    }
}

/// A topic to record: where it comes from, where it goes in the trace, which type.
struct Source<'a> {
    robot_topic: &'a str,
    trace_topic: &'static str,
    type_name: Option<&'static str>,
}

pub fn record(args: &RecordArgs) -> Result<()> {
    check_seconds("duration", args.duration)?;
    crate::worlds::check_parent(&args.output)?;
    let stop = stop_signal()?;
    let node = connect("bfuse_record")?;
    let sim_time = node.get_param("/use_sim_time")?.unwrap_or(false);
    let mut sources = vec![
        Source {
            robot_topic: &args.topics.scan_topic,
            trace_topic: "/scan",
            type_name: Some(LASER_SCAN),
        },
        Source {
            robot_topic: &args.cmd_topic,
            trace_topic: "/cmd_vel",
            type_name: None,
        },
        Source {
            robot_topic: "/tf",
            trace_topic: "/tf",
            type_name: Some("tf2_msgs/msg/TFMessage"),
        },
        Source {
            robot_topic: "/tf_static",
            trace_topic: "/tf_static",
            type_name: Some("tf2_msgs/msg/TFMessage"),
        },
    ];
    if !args.topics.sonar_topic.is_empty() {
        sources.push(Source {
            robot_topic: &args.topics.sonar_topic,
            trace_topic: "/sonar",
            type_name: Some(RANGE),
        });
    }
    if !args.odom_topic.is_empty() {
        sources.push(Source {
            robot_topic: &args.odom_topic,
            trace_topic: "/odom",
            type_name: Some("nav_msgs/msg/Odometry"),
        });
    }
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
        forward(Some(i), node.subscribe(s.robot_topic, s.type_name)?);
    }
    if sim_time {
        forward(
            None,
            node.subscribe("/clock", Some("rosgraph_msgs/msg/Clock"))?,
        );
    }
    let file = File::create(&args.output).with_context(|| args.output.display().to_string())?;
    let mut recorder = TopicRecorder::new(BufWriter::new(file), Compression::Zstd)
        .with_context(|| args.output.display().to_string())?;
    eprintln!(
        "recording {} and {} into {} ({}); Ctrl-C stops",
        args.topics.scan_topic,
        args.cmd_topic,
        args.output.display(),
        if sim_time {
            "simulated time from /clock"
        } else {
            "wall-clock time"
        }
    );
    let started = Instant::now();
    let mut clock: Option<u64> = None;
    let mut robot_clock = RobotClock::default();
    let mut counts: BTreeMap<&str, u64> = BTreeMap::new();
    let mut last_report = Instant::now();
    let ended = loop {
        if let Some(why) = ending(&stop, &node, wall_past(started, args.duration)) {
            break why;
        }
        let (tag, delivery) = match merged.recv_timeout(Duration::from_millis(100)) {
            Ok(m) => m,
            Err(RecvTimeoutError::Timeout) => continue,
            Err(RecvTimeoutError::Disconnected) => bail!("the link closed"),
        };
        let Some(i) = tag else {
            clock = usable(delivery, "/clock", live::read_stamp).or(clock);
            continue;
        };
        let source = &sources[i];
        let sample = match delivery {
            Ok(s) => s,
            Err(e) => {
                eprintln!("warning: {}: {e}", source.robot_topic);
                continue;
            }
        };
        if source.type_name.is_none()
            && ![TWIST, TWIST_STAMPED].contains(&sample.type_name.as_str())
        {
            bail!(
                "{}: carries {}, not geometry_msgs/Twist or TwistStamped (set --cmd-topic)",
                source.robot_topic,
                sample.type_name
            );
        }
        let arrival = if sim_time {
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
        recorder
            .record(source.trace_topic, &sample.type_name, time, &sample.cdr)
            .with_context(|| args.output.display().to_string())?;
        *counts.entry(source.trace_topic).or_default() += 1;
        if last_report.elapsed() >= Duration::from_secs(5) {
            last_report = Instant::now();
            eprintln!("{}", summary(&counts, started));
            warn_silent_topics(args, &counts);
        }
    };
    let messages = recorder.messages();
    let out = recorder
        .finish()
        .with_context(|| args.output.display().to_string())?;
    out.into_inner()
        .map_err(|e| e.into_error())
        .with_context(|| args.output.display().to_string())?;
    eprintln!("{ended}: {}", summary(&counts, started));
    println!("recorded {messages} messages in {}", args.output.display());
    warn_silent_topics(args, &counts);
    Ok(())
}

/// Warns about each of the two topics a demonstration needs that nothing came on.
fn warn_silent_topics(args: &RecordArgs, counts: &BTreeMap<&str, u64>) {
    for (flag, topic, trace_topic) in [
        ("--scan-topic", &args.topics.scan_topic, "/scan"),
        ("--cmd-topic", &args.cmd_topic, "/cmd_vel"),
    ] {
        if !counts.contains_key(trace_topic) {
            eprintln!(
                "warning: nothing has arrived on {topic}: is it published (rostopic list)? Set {flag} to the right topic"
            );
        }
    }
}

/// Arrival times on the robot's clock. The scans' stamps tell how far the robot's clock is
/// from the one arrivals are measured by (this machine's, or /clock), so that commands —
/// which carry no stamp — land on the scans' time line even when a laptop's clock is
/// seconds off the robot's. A scan stamped 0 (a driver that leaves it) changes nothing.
#[derive(Debug, Default)]
struct RobotClock {
    offset: Option<i128>,
}

impl RobotClock {
    fn scan(&mut self, stamp: u64, arrival: u64) {
        if stamp > 0 {
            self.offset = Some(i128::from(stamp) - i128::from(arrival));
        }
    }

    fn at(&self, arrival: u64) -> u64 {
        let t = i128::from(arrival) + self.offset.unwrap_or(0);
        t.clamp(0, i128::from(u64::MAX)) as u64
    }
}

fn summary(counts: &BTreeMap<&str, u64>, started: Instant) -> String {
    let parts: Vec<String> = counts.iter().map(|(t, n)| format!("{t} {n}")).collect();
    format!(
        "{:.0} s: {}",
        started.elapsed().as_secs_f64(),
        if parts.is_empty() {
            "nothing yet".to_string()
        } else {
            parts.join(", ")
        }
    )
}

/// The pilot of `bfuse sim --ros1`: the latest /cmd_vel, zero once it is older than this.
const CMD_TIMEOUT_S: f64 = 0.5;

struct TopicPilot {
    commands: Receiver<Delivery>,
    latest: Command,
    at: f64,
}

impl sim::Pilot for TopicPilot {
    fn decide(&mut self, _: &robot::Percept, state: &sim::RobotState) -> sim::Decision {
        for delivery in self.commands.try_iter() {
            if let Some(c) = usable(delivery, "/cmd_vel", |cdr| live::read_twist(cdr, false)) {
                self.latest = c;
                self.at = state.time;
            }
        }
        let command = if state.time - self.at > CMD_TIMEOUT_S {
            Command::default()
        } else {
            self.latest
        };
        sim::Decision {
            command,
            used_fallback: false,
            events: Vec::new(),
        }
    }
}

/// `bfuse sim --ros1`: the simulator as a ROS node, stepping at `--rate` × real time.
pub fn sim(args: &SimArgs, params: sim::RobotParams) -> Result<()> {
    let rate = args.rate.unwrap_or(1.0);
    if !(rate.is_finite() && rate >= 0.0) {
        bail!("--rate: must be 0 (as fast as possible) or a positive factor, got {rate}");
    }
    for (given, flag) in [
        (args.cmd.is_some(), "--cmd"),
        (args.setup.output.is_some(), "-o/--output"),
        (args.poses.is_some(), "--poses"),
    ] {
        if given {
            bail!(
                "{flag} does not apply with --ros1: the robot follows /cmd_vel and runs until stopped (record it with rosbag or bfuse record)"
            );
        }
    }
    if let Some(d) = args.duration {
        crate::simulate::check_duration(d)?;
    }
    let scene = crate::simulate::Scene::load(&args.setup.world)?;
    let mut simulator = sim::Simulator::new(&scene.geometry, params.clone());
    let (start, mut rng) = scene.place(&simulator, &args.setup.start)?;
    let stop = stop_signal()?;
    let node = connect("bfuse_sim")?;
    node.set_param("/use_sim_time", true)?;
    let header = TraceHeader {
        laser: &params.laser,
        sonar: params.sonar.as_ref(),
        map: Some(&scene.world.map),
        simulated_start: Some(start),
        dt: params.dt,
        compression: Compression::None,
    };
    let mut encoder = StepEncoder::new(&header);
    let mut outlets: BTreeMap<Topic, Box<dyn Outlet>> = BTreeMap::new();
    for topic in encoder.topics() {
        // The simulator follows /cmd_vel rather than publishing it; markers have no ROS 1
        // conversion here.
        if matches!(topic, Topic::CmdVel | Topic::Markers) {
            continue;
        }
        let latched = matches!(topic, Topic::TfStatic | Topic::Map);
        outlets.insert(
            topic,
            node.advertise(topic.name(), topic.type_name(), latched)?,
        );
    }
    let publish = |outlets: &BTreeMap<Topic, Box<dyn Outlet>>,
                   messages: Vec<trace::TopicMessage>| {
        messages
            .into_iter()
            .try_for_each(|(topic, cdr)| match outlets.get(&topic) {
                Some(o) => o.publish(&cdr),
                None => Ok(()),
            })
    };
    publish(&outlets, encoder.opening())?;
    let mut pilot = TopicPilot {
        commands: node.subscribe("/cmd_vel", Some(TWIST))?,
        latest: Command::default(),
        at: f64::NEG_INFINITY,
    };
    eprintln!(
        "simulating {} from ({:.2}, {:.2}, {:.0}°) at {}; following /cmd_vel; Ctrl-C stops",
        scene.world.name,
        start.x,
        start.y,
        start.theta.to_degrees(),
        if rate == 0.0 {
            "full speed".to_string()
        } else {
            format!("{}× real time", rate)
        }
    );
    let mut state = sim::RobotState::at(start);
    let mut readings = sim::Readings::default();
    let (mut distance, mut stalls, mut refused) = (0.0, 0u64, 0u64);
    let wall_start = Instant::now();
    let ended = loop {
        let past = args.duration.is_some_and(|d| state.time >= d - 1e-9);
        if let Some(why) = ending(&stop, &node, past) {
            break why;
        }
        let before = state;
        let messages = sim::step_pilot(
            &mut simulator,
            &mut pilot,
            &mut state,
            &mut readings,
            &mut rng,
            |step| encoder.step(&StepRecord::from(step)),
        );
        publish(&outlets, messages)?;
        distance += (state.pose.x - before.pose.x).hypot(state.pose.y - before.pose.y);
        if state.stalled {
            refused += 1;
            stalls += u64::from(!before.stalled);
        }
        if rate > 0.0 {
            let due = wall_start + Duration::from_secs_f64(state.time / rate);
            if let Some(wait) = due.checked_duration_since(Instant::now()) {
                std::thread::sleep(wait);
            }
        }
    };
    println!(
        "{ended}: {distance:.1} m in {:.1} simulated s, {stalls} stalls ({refused} refused moves), end ({:.2}, {:.2}, {:.0}°)",
        state.time,
        state.pose.x,
        state.pose.y,
        state.pose.theta.to_degrees()
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn governor_from(t0: Instant) -> Governor {
        Governor::new(
            Limits::parse("0.5,90,0.3,100").unwrap(),
            Duration::from_millis(500),
            t0,
        )
    }

    fn governor() -> Governor {
        governor_from(Instant::now())
    }

    #[test]
    fn no_scan_for_the_watchdog_period_means_zero() {
        let t0 = Instant::now();
        let mut g = governor_from(t0);
        assert_eq!(
            g.check(t0 + Duration::from_millis(100)),
            None,
            "counts from the start"
        );
        assert_eq!(
            g.check(t0 + Duration::from_millis(500)),
            Some(Halt::Stale),
            "no scan"
        );
        g.on_scan(t0, 0.0, Command { v: 0.4, omega: 0.0 });
        assert_eq!(g.check(t0 + Duration::from_millis(499)), None);
        assert_eq!(g.check(t0 + Duration::from_millis(500)), Some(Halt::Stale));
        // After a halt the robot ramps up from zero, not from the old speed.
        let c = g.on_scan(
            t0 + Duration::from_millis(600),
            0.6,
            Command { v: 0.4, omega: 0.0 },
        );
        assert!(c.v <= 0.3 * 0.5 + 1e-12, "{c:?}");
    }

    #[test]
    fn the_estop_holds_zero_until_released() {
        let mut g = governor();
        let t0 = Instant::now();
        for i in 0..20 {
            g.on_scan(t0, f64::from(i) * 0.1, Command { v: 0.5, omega: 0.0 });
        }
        assert!(g.commanded.v > 0.4);
        assert_eq!(g.on_estop(true), Some(Command::default()));
        let c = g.on_scan(t0, 2.1, Command { v: 0.5, omega: 0.0 });
        assert_eq!(c, Command::default());
        assert_eq!(g.check(t0), Some(Halt::EStop));
        assert_eq!(g.on_estop(false), None);
        assert!(g.on_scan(t0, 2.2, Command { v: 0.5, omega: 0.0 }).v > 0.0);
    }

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

    #[test]
    fn bad_limits_are_refused() {
        assert!(Limits::parse("0.5,90,0.3").is_err());
        assert!(Limits::parse("0.5,90,0,100").is_err());
        assert!(Limits::parse("0.5,x,0.3,100").is_err());
    }

    proptest! {
        /// Whatever the controller asks and however scans are spaced, the command stays
        /// within the speed limits and changes by at most acceleration × time.
        #[test]
        fn commands_respect_speed_and_acceleration(
            wishes in proptest::collection::vec((-2.0f64..2.0, -4.0f64..4.0, 0.001f64..0.3), 1..60)
        ) {
            let mut g = governor();
            let t0 = Instant::now();
            let (mut stamp, mut last) = (0.0, Command::default());
            for (i, (v, omega, dt)) in wishes.into_iter().enumerate() {
                stamp += dt;
                let c = g.on_scan(t0 + Duration::from_millis(i as u64), stamp, Command { v, omega });
                prop_assert!(c.v.abs() <= 0.5 + 1e-12 && c.omega.abs() <= 90f64.to_radians() + 1e-12);
                let dt = if i == 0 { 0.0 } else { dt.min(0.5) };
                prop_assert!((c.v - last.v).abs() <= 0.3 * dt + 1e-9, "{c:?} after {last:?} in {dt}");
                prop_assert!((c.omega - last.omega).abs() <= 100f64.to_radians() * dt + 1e-9);
                last = c;
            }
        }
    }
}
