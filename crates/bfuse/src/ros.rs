//! The live robot at the command line: `bfuse drive`, `bfuse record` and `bfuse sim --ros1 |
//! --ros2`. This module reads the flags and the ROS environment, connects the link and
//! prints; the loops and their safety rules are crate `live`'s.

use crate::cli::{DriveArgs, LinkArgs, RecordArgs, SimArgs};
use anyhow::{Context, Result, anyhow, bail};
use link::{RosNode, RosTarget, RosVersion};
use live::{DriveSetup, DriveTopics, Limits, Notice, RecordSetup, Recording, SimSetup};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::time::Duration;
use trace::{Compression, TraceHeader};

fn var(key: &str) -> Option<String> {
    std::env::var(key).ok().filter(|v| !v.is_empty())
}

/// The node `name` on the ROS the flags ask for (else as the environment says), connected.
fn connect(args: &LinkArgs, name: &str) -> Result<(RosNode, Arc<AtomicBool>)> {
    let asked = match (args.ros1, args.ros2) {
        (true, _) => Some(RosVersion::Ros1),
        (_, true) => Some(RosVersion::Ros2),
        _ => None,
    };
    connect_to(RosTarget::choose(asked, name, var)?)
}

/// Connects once the settings are known to be good, with Ctrl-C and SIGTERM caught first.
fn connect_to(target: RosTarget) -> Result<(RosNode, Arc<AtomicBool>)> {
    let stop = stop_signal()?;
    Ok((target.connect()?, stop))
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

fn print(notice: Notice) {
    eprintln!("{notice}");
}

fn check_seconds(flag: &str, value: Option<f64>) -> Result<()> {
    match value {
        Some(s) if !(s.is_finite() && s > 0.0) => {
            bail!("--{flag}: must be a positive number of seconds, got {s}")
        }
        _ => Ok(()),
    }
}

fn parse_limits(text: &str) -> Result<Limits> {
    let [v, w, a, b] = crate::bounds::numbers::<4>("limits", text)?;
    Limits::new(v, w, a, b).map_err(|e| anyhow!("--limits: {e} (\"{text}\")"))
}

pub fn drive(args: &DriveArgs) -> Result<()> {
    check_seconds("watchdog", Some(args.watchdog))?;
    check_seconds("duration", args.duration)?;
    let limits = parse_limits(&args.limits)?;
    let mounting = args.mounting.mounting()?;
    if let Some(path) = &args.record {
        crate::files::check_parent(path).context("--record")?;
    }
    let controller = crate::files::read_controller(&args.controller)?;
    let command = if args.dry_run {
        &args.preview_topic
    } else {
        &args.cmd_topic
    };
    if args.teleop_topic.as_ref() == Some(command) {
        bail!(
            "--teleop-topic {command}: drive publishes its commands there, so it would hear itself; remap the teleop node's output to a topic of its own"
        );
    }
    let (node, stop) = connect(&args.link, "bfuse_drive")?;
    let setup = DriveSetup {
        controller,
        limits,
        watchdog: Duration::from_secs_f64(args.watchdog),
        mounting,
        topics: DriveTopics {
            scan: args.topics.scan_topic.clone(),
            sonar: Some(args.topics.sonar_topic.clone()).filter(|t| !t.is_empty()),
            estop: args.estop_topic.clone(),
            command: command.clone(),
            teleop: args.teleop_topic.clone(),
        },
        duration: args.duration.map(Duration::from_secs_f64),
        expect_listener: !args.dry_run,
    };
    eprintln!("{setup}");
    let mut out = match &args.record {
        Some(path) => {
            let sim_time = node.uses_sim_time(args.trace.use_sim_time)?;
            let file =
                File::create(path).with_context(|| format!("--record {}", path.display()))?;
            eprintln!(
                "recording the drive into {} ({})",
                path.display(),
                clock_words(sim_time)
            );
            Some((path, BufWriter::new(file), sim_time))
        }
        None => None,
    };
    let recording = out.as_mut().map(|(_, out, sim_time)| live::DriveRecording {
        out,
        odom: Some(args.trace.odom_topic.clone()).filter(|t| !t.is_empty()),
        sim_time: *sim_time,
    });
    let drove = live::drive(node.link(), &setup, recording, &stop, &mut print);
    // What was recorded reaches the file however the drive ended.
    let flushed = match &mut out {
        Some((path, out, _)) => out
            .flush()
            .with_context(|| format!("--record {}", path.display())),
        None => Ok(()),
    };
    let summary = drove.map_err(|e| match (&e, &out) {
        (live::LiveError::Record(_), Some((path, _, _))) => {
            anyhow::Error::from(e).context(format!("--record {}", path.display()))
        }
        _ => e.into(),
    })?;
    flushed?;
    eprintln!(
        "{}: {} scans driven in {:.1} s{}{}; commanding zero",
        summary.ending,
        summary.scans_driven,
        summary.seconds,
        match summary.stale_scans {
            0 => String::new(),
            n => format!(" ({n} stale scans not driven: duplicated or overtaken on the link)"),
        },
        match (&args.teleop_topic, summary.takeovers) {
            (None, _) => String::new(),
            (Some(_), n) => format!(", {}", report::words::count(n as usize, "takeover")),
        }
    );
    if let (Some((path, _, _)), Some(written)) = (&out, &summary.recorded) {
        eprintln!("recorded: {}", written.counts_line());
        println!(
            "recorded {} messages in {}",
            written.messages,
            path.display()
        );
    }
    Ok(())
}

fn clock_words(sim_time: bool) -> &'static str {
    if sim_time {
        "simulated time from /clock"
    } else {
        "wall-clock time"
    }
}

pub fn record(args: &RecordArgs) -> Result<()> {
    check_seconds("duration", args.duration)?;
    crate::files::check_parent(&args.output)?;
    let (node, stop) = connect(&args.link, "bfuse_record")?;
    let sim_time = node.uses_sim_time(args.trace.use_sim_time)?;
    let setup = RecordSetup {
        scan: args.topics.scan_topic.clone(),
        command: args.cmd_topic.clone(),
        sonar: Some(args.topics.sonar_topic.clone()).filter(|t| !t.is_empty()),
        odom: Some(args.trace.odom_topic.clone()).filter(|t| !t.is_empty()),
        sim_time,
        duration: args.duration.map(Duration::from_secs_f64),
    };
    let recording = Recording::start(node.link(), &setup)?;
    let path = args.output.display();
    let file = File::create(&args.output).with_context(|| path.to_string())?;
    eprintln!(
        "recording {} and {} into {path} ({}); Ctrl-C stops",
        args.topics.scan_topic,
        args.cmd_topic,
        clock_words(sim_time)
    );
    let (summary, out) = recording
        .run(BufWriter::new(file), &stop, &mut print)
        .with_context(|| path.to_string())?;
    out.into_inner()
        .map_err(|e| e.into_error())
        .with_context(|| path.to_string())?;
    eprintln!(
        "{}: {:.0} s: {}",
        summary.ending,
        summary.seconds,
        summary.written.counts_line()
    );
    eprintln!("scans: {}", summary.written.scans);
    println!("recorded {} messages in {path}", summary.written.messages);
    Ok(())
}

/// `bfuse sim --ros1 | --ros2`: the simulator as a robot, stepping at `--rate` × real time.
pub fn sim(args: &SimArgs) -> Result<()> {
    let params = crate::scene::robot_params(args.noise.as_deref())?;
    let (version, flag) = if args.ros1 {
        (RosVersion::Ros1, "--ros1")
    } else {
        (RosVersion::Ros2, "--ros2")
    };
    let rate = args.rate.unwrap_or(1.0);
    if !(rate.is_finite() && rate >= 0.0) {
        bail!("--rate: must be 0 (as fast as possible) or a positive factor, got {rate}");
    }
    for (given, name) in [
        (args.cmd.is_some(), "--cmd"),
        (args.setup.output.is_some(), "-o/--output"),
        (args.poses.is_some(), "--poses"),
    ] {
        if given {
            bail!(
                "{name} does not apply with {flag}: the robot follows /cmd_vel and runs until stopped (record it with a bag recorder or bfuse record)"
            );
        }
    }
    if let Some(d) = args.duration {
        crate::bounds::check_duration(d)?;
    }
    let scene = crate::scene::LoadedWorld::load(&args.setup.world)?;
    let mut simulator = sim::Simulator::new(&scene.geometry, params.clone());
    let (start, mut rng) = scene.place(&simulator, &args.setup.start)?;
    let (node, stop) = connect_to(RosTarget::choose(Some(version), "bfuse_sim", var)?)?;
    node.announce_sim_time()?;
    let header = TraceHeader::simulated(&params, Some(&scene.world.map), start, Compression::None);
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
    let setup = SimSetup {
        rate,
        duration: args.duration,
    };
    let s = live::serve_sim(
        node.link(),
        &mut simulator,
        &header,
        setup,
        &mut rng,
        &stop,
        &mut print,
    )?;
    println!("{s}");
    Ok(())
}
