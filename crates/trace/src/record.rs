//! Writing a trace as it happens: [`Recorder`] turns each step into ROS 2 messages in an
//! MCAP file and closes a chunk every second of trace time, so a recording killed mid-way
//! keeps everything but its last second.
//!
//! Channels (SPEC §6 and §10): `/scan`, `/sonar` (one Range per transducer, frame
//! `sonar_N`), `/cmd_vel`, `/odom` (pose since the start, frame `odom`), `/tf` (odom →
//! base_link), `/tf_static` (base_link → laser and sonar_N; map → odom in simulation),
//! `/clock`, `/map`, `/ground_truth` (simulation only), `/bfuse/behaviors` (JSON: every
//! primitive's vector and activity, the BAC), `/bfuse/markers` (one arrow per primitive) and
//! `/bfuse/events` (JSON goal events).

use crate::msgs::{self, ArrowOut, GridOut, LaserScanOut, MessageType, Nanos, Pose2, TransformOut};
use behaviors::{Evaluator, Outputs, Primitive, PrimitiveConfig, PrimitiveSet};
use mcap::records::MessageHeader;
use robot::{Command, LaserConfig, Percept, Pose, Scan, SonarConfig};
use std::collections::BTreeMap;
use std::io::Write;

/// Trace time between two closed chunks, seconds: the most a killed recording loses.
pub const FLUSH_INTERVAL_S: f64 = 1.0;

/// How chunks are compressed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Compression {
    /// Not compressed.
    None,
    /// Zstandard (what `ros2 bag record` uses with MCAP).
    #[default]
    Zstd,
    /// LZ4 frames.
    Lz4,
}

/// What stays the same for the whole trace.
#[derive(Debug, Clone)]
pub struct TraceHeader<'a> {
    /// The laser.
    pub laser: &'a LaserConfig,
    /// The sonar ring, if the robot has one.
    pub sonar: Option<&'a SonarConfig>,
    /// The map, written once on `/map` (simulation, or a map the user gave).
    pub map: Option<&'a world::OccupancyMap>,
    /// The start pose in the map frame when simulated: `/ground_truth` is written and the
    /// map → odom transform is this pose.
    pub simulated_start: Option<Pose>,
    /// Seconds between scans (the step).
    pub dt: f64,
    /// Chunk compression.
    pub compression: Compression,
}

impl<'a> TraceHeader<'a> {
    /// The header of a simulated run of the robot of `params` from `start` in `map` (which
    /// the trace carries, with the ground truth).
    pub fn simulated(
        params: &'a sim::RobotParams,
        map: Option<&'a world::OccupancyMap>,
        start: Pose,
        compression: Compression,
    ) -> TraceHeader<'a> {
        TraceHeader {
            laser: &params.laser,
            sonar: params.sonar.as_ref(),
            map,
            simulated_start: Some(start),
            dt: params.dt,
            compression,
        }
    }
}

/// One step as recorded.
#[derive(Debug, Clone, Copy)]
pub struct StepRecord<'a> {
    /// Trace time, seconds from the start.
    pub time: f64,
    /// Laser ranges in beam order (right to left), metres.
    pub laser: &'a [f64],
    /// Sonar ranges in transducer order, metres (empty without sonar).
    pub sonar: &'a [f64],
    /// The command in force from this step on.
    pub command: Command,
    /// The robot's pose: ground truth in simulation (odometry is derived from it), odometry
    /// on a real robot.
    pub pose: Pose,
    /// Goal events of this step, as JSON objects.
    pub events: &'a [String],
}

impl<'a> From<&'a sim::StepView<'a>> for StepRecord<'a> {
    /// A simulated step as recorded: the readings at its start, the command decided there.
    fn from(step: &'a sim::StepView<'a>) -> StepRecord<'a> {
        StepRecord {
            time: step.before.time,
            laser: &step.readings.laser,
            sonar: &step.readings.sonar,
            command: step.decision.command,
            pose: step.before.pose,
            events: &step.decision.events,
        }
    }
}

/// Why a trace could not be written.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    /// The MCAP writer failed (most often: the output could not be written). The I/O error
    /// itself is said, once: the MCAP error's own words only name its kind.
    #[error("writing the trace: {}", mcap_words(.0))]
    Mcap(mcap::McapError),
    /// A message of a type a trace has no schema for.
    #[error("a trace cannot hold {0} messages")]
    UnknownType(String),
}

impl From<mcap::McapError> for RecordError {
    fn from(e: mcap::McapError) -> RecordError {
        RecordError::Mcap(e)
    }
}

/// An MCAP error in one phrase: the I/O error under it (`No space left on device`), or its
/// own words.
fn mcap_words(e: &mcap::McapError) -> String {
    match e {
        mcap::McapError::Io(io) => io.to_string(),
        other => other.to_string(),
    }
}

/// A topic of a trace.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Topic {
    /// `/scan`, sensor_msgs/LaserScan.
    Scan,
    /// `/sonar`, one sensor_msgs/Range per transducer.
    Sonar,
    /// `/cmd_vel`, geometry_msgs/Twist.
    CmdVel,
    /// `/odom`, nav_msgs/Odometry.
    Odom,
    /// `/tf`, odom → base_link.
    Tf,
    /// `/tf_static`, base_link → sensors (and map → odom in simulation).
    TfStatic,
    /// `/clock`, rosgraph_msgs/Clock.
    Clock,
    /// `/map`, nav_msgs/OccupancyGrid.
    Map,
    /// `/ground_truth`, nav_msgs/Odometry in the map frame (simulation only).
    GroundTruth,
    /// `/bfuse/behaviors`, JSON in std_msgs/String.
    Behaviors,
    /// `/bfuse/markers`, visualization_msgs/MarkerArray.
    Markers,
    /// `/bfuse/events`, JSON in std_msgs/String.
    Events,
}

impl Topic {
    /// The topic's name.
    pub fn name(self) -> &'static str {
        match self {
            Topic::Scan => "/scan",
            Topic::Sonar => "/sonar",
            Topic::CmdVel => "/cmd_vel",
            Topic::Odom => "/odom",
            Topic::Tf => "/tf",
            Topic::TfStatic => "/tf_static",
            Topic::Clock => "/clock",
            Topic::Map => "/map",
            Topic::GroundTruth => "/ground_truth",
            Topic::Behaviors => "/bfuse/behaviors",
            Topic::Markers => "/bfuse/markers",
            Topic::Events => "/bfuse/events",
        }
    }

    fn message_type(self) -> MessageType {
        match self {
            Topic::Scan => msgs::LASER_SCAN,
            Topic::Sonar => msgs::RANGE,
            Topic::CmdVel => msgs::TWIST_MSG,
            Topic::Odom | Topic::GroundTruth => msgs::ODOMETRY,
            Topic::Tf | Topic::TfStatic => msgs::TF_MESSAGE,
            Topic::Clock => msgs::CLOCK,
            Topic::Map => msgs::OCCUPANCY_GRID,
            Topic::Behaviors | Topic::Events => msgs::STRING,
            Topic::Markers => msgs::MARKER_ARRAY,
        }
    }

    /// The message type, ROS 2 spelling (`sensor_msgs/msg/LaserScan`).
    pub fn type_name(self) -> &'static str {
        self.message_type().name
    }
}

/// One message of a trace: its topic and CDR bytes.
pub type TopicMessage = (Topic, Vec<u8>);

/// Turns steps into the messages of a trace: what [`Recorder`] writes and what a ROS node
/// standing in for the simulator publishes, so the two cannot differ.
pub struct StepEncoder {
    laser: LaserConfig,
    laser_angles: Vec<f64>,
    sonar: Option<SonarConfig>,
    map: Option<world::OccupancyMap>,
    simulated_start: Option<Pose>,
    dt: f64,
    evaluator: Evaluator,
}

impl StepEncoder {
    /// An encoder for a trace with this header.
    pub fn new(header: &TraceHeader) -> StepEncoder {
        StepEncoder {
            laser: header.laser.clone(),
            laser_angles: header.laser.angles(),
            sonar: header.sonar.cloned(),
            map: header.map.cloned(),
            simulated_start: header.simulated_start,
            dt: header.dt,
            evaluator: Evaluator::new(PrimitiveConfig::default()),
        }
    }

    /// The topics this trace has.
    pub fn topics(&self) -> Vec<Topic> {
        use Topic::*;
        let mut topics = vec![Scan, Sonar, CmdVel, Odom, Tf, TfStatic, Clock];
        if self.map.is_some() {
            topics.push(Map);
        }
        if self.simulated_start.is_some() {
            topics.push(GroundTruth);
        }
        topics.extend([Behaviors, Markers, Events]);
        topics
    }

    /// The messages sent once, at time 0: `/tf_static`, and `/map` when there is one.
    pub fn opening(&self) -> Vec<TopicMessage> {
        let statics = self.static_transforms();
        let transforms: Vec<TransformOut> = statics
            .iter()
            .map(|(parent, child, pose)| TransformOut {
                parent,
                child,
                pose: *pose,
            })
            .collect();
        let mut out = vec![(Topic::TfStatic, msgs::encode_tf(0, &transforms))];
        if let Some(map) = &self.map {
            let grid = GridOut {
                resolution: map.meta.resolution,
                width: map.width,
                height: map.height,
                origin: Pose2 {
                    x: map.meta.origin[0],
                    y: map.meta.origin[1],
                    yaw: map.meta.origin[2],
                },
                data: &map.data,
            };
            out.push((Topic::Map, msgs::encode_occupancy_grid(0, &grid)));
        }
        out
    }

    fn static_transforms(&self) -> Vec<(String, String, Pose2)> {
        let mut out = vec![(
            "base_link".to_string(),
            "laser".to_string(),
            Pose2 {
                x: self.laser.offset[0],
                y: self.laser.offset[1],
                yaw: self.laser.yaw,
            },
        )];
        if let Some(sonar) = &self.sonar {
            for (i, t) in sonar.transducers.iter().enumerate() {
                out.push((
                    "base_link".to_string(),
                    format!("sonar_{i}"),
                    Pose2 {
                        x: t.offset[0],
                        y: t.offset[1],
                        yaw: t.yaw,
                    },
                ));
            }
        }
        if let Some(p) = self.simulated_start {
            out.push((
                "map".to_string(),
                "odom".to_string(),
                Pose2 {
                    x: p.x,
                    y: p.y,
                    yaw: p.theta,
                },
            ));
        }
        out
    }

    /// The percept of a step, as the behaviors see it.
    fn percept(&self, step: &StepRecord) -> Percept {
        let front = Scan::from_parts(&self.laser_angles, step.laser, self.laser.max_range);
        let rear = self
            .sonar
            .as_ref()
            .filter(|_| !step.sonar.is_empty())
            .map(|s| {
                let angles: Vec<f64> = s.rear.iter().map(|&i| s.transducers[i].yaw).collect();
                let ranges: Vec<f64> = s.rear.iter().map(|&i| step.sonar[i]).collect();
                Scan::from_parts(&angles, &ranges, s.max_range)
            });
        Percept { front, rear }
    }

    /// The messages of one step, stamped with its time.
    pub fn step(&mut self, step: &StepRecord) -> Vec<TopicMessage> {
        let t = msgs::nanos(step.time);
        let mut out = vec![(Topic::Clock, msgs::encode_clock(t))];
        let increment = if self.laser_angles.len() > 1 {
            self.laser.fov / (self.laser_angles.len() - 1) as f64
        } else {
            0.0
        };
        let laser = LaserScanOut {
            stamp: t,
            frame: "laser",
            angle_min: -self.laser.fov / 2.0,
            angle_increment: increment,
            range_max: self.laser.max_range,
            scan_time: self.dt,
            ranges: step.laser,
        };
        out.push((Topic::Scan, msgs::encode_laser_scan(&laser)));
        if let Some(s) = &self.sonar {
            for (i, &r) in step.sonar.iter().enumerate() {
                let frame = format!("sonar_{i}");
                let range = msgs::encode_range(t, &frame, s.cone, s.max_range, r);
                out.push((Topic::Sonar, range));
            }
        }
        let Command { v, omega } = step.command;
        out.push((Topic::CmdVel, msgs::encode_twist(v, omega)));
        let start = self.simulated_start.unwrap_or_default();
        let odom_pose = relative_to(start, step.pose);
        out.push((
            Topic::Odom,
            msgs::encode_odometry(t, "odom", "base_link", odom_pose, v, omega),
        ));
        let transform = TransformOut {
            parent: "odom",
            child: "base_link",
            pose: odom_pose,
        };
        out.push((Topic::Tf, msgs::encode_tf(t, &[transform])));
        if self.simulated_start.is_some() {
            let p = Pose2 {
                x: step.pose.x,
                y: step.pose.y,
                yaw: step.pose.theta,
            };
            out.push((
                Topic::GroundTruth,
                msgs::encode_odometry(t, "map", "base_link", p, v, omega),
            ));
        }
        let percept = self.percept(step);
        let outputs = *self.evaluator.evaluate(&percept);
        let behaviors = behaviors_json(step.time, &outputs);
        out.push((Topic::Behaviors, msgs::encode_string(&behaviors)));
        out.push((
            Topic::Markers,
            msgs::encode_arrows(t, "base_link", &arrows(&outputs)),
        ));
        for e in step.events {
            out.push((Topic::Events, msgs::encode_string(e)));
        }
        out
    }
}

/// A pose relative to a start pose (odometry since the start).
fn relative_to(start: Pose, p: Pose) -> Pose2 {
    let (s, c) = start.theta.sin_cos();
    let (dx, dy) = (p.x - start.x, p.y - start.y);
    Pose2 {
        x: c * dx + s * dy,
        y: -s * dx + c * dy,
        yaw: robot::wrap_angle(p.theta - start.theta),
    }
}

/// Writes a trace step by step into `W` (a file, a pipe, a buffer).
pub struct Recorder<W: Write> {
    mcap: mcap::Writer<mcap::write::NoSeek<W>>,
    channels: BTreeMap<Topic, u16>,
    sequence: u32,
    encoder: StepEncoder,
    /// Trace time at which the open chunk's first step starts.
    chunk_start: f64,
    steps: u64,
}

/// An MCAP writer with the ROS 2 profile, chunks closed by the caller.
fn mcap_writer<W: Write>(
    out: W,
    compression: Compression,
) -> Result<mcap::Writer<mcap::write::NoSeek<W>>, RecordError> {
    let options = mcap::WriteOptions::new()
        .profile("ros2")
        .library(concat!("bfuse ", env!("CARGO_PKG_VERSION")))
        // Chunks are closed by time (FLUSH_INTERVAL_S), not by size.
        .chunk_size(None)
        .disable_seeking(true);
    let options = match compression {
        Compression::None => options.compression(None),
        Compression::Zstd => options
            .compression(Some(mcap::Compression::Zstd))
            .compression_threads(0),
        Compression::Lz4 => options.compression(Some(mcap::Compression::Lz4)),
    };
    Ok(options.create(mcap::write::NoSeek::new(out))?)
}

fn add_channel<W: Write>(
    mcap: &mut mcap::Writer<mcap::write::NoSeek<W>>,
    topic: &str,
    t: MessageType,
) -> Result<u16, RecordError> {
    let schema = mcap.add_schema(t.name, "ros2msg", t.schema_text().as_bytes())?;
    Ok(mcap.add_channel(schema, topic, "cdr", &BTreeMap::new())?)
}

fn write_message<W: Write>(
    mcap: &mut mcap::Writer<mcap::write::NoSeek<W>>,
    sequence: &mut u32,
    channel_id: u16,
    time: Nanos,
    data: &[u8],
) -> Result<(), RecordError> {
    *sequence = sequence.wrapping_add(1);
    let header = MessageHeader {
        channel_id,
        sequence: *sequence,
        log_time: time,
        publish_time: time,
    };
    mcap.write_to_known_channel(&header, data)?;
    Ok(())
}

impl<W: Write> Recorder<W> {
    /// Starts a trace: writes the schemas, the channels, `/tf_static` and `/map`.
    pub fn new(out: W, header: &TraceHeader) -> Result<Recorder<W>, RecordError> {
        let mut mcap = mcap_writer(out, header.compression)?;
        let encoder = StepEncoder::new(header);
        let mut channels = BTreeMap::new();
        for topic in encoder.topics() {
            channels.insert(
                topic,
                add_channel(&mut mcap, topic.name(), topic.message_type())?,
            );
        }
        let mut recorder = Recorder {
            mcap,
            channels,
            sequence: 0,
            encoder,
            chunk_start: 0.0,
            steps: 0,
        };
        for (topic, data) in recorder.encoder.opening() {
            recorder.put(topic, 0, &data)?;
        }
        Ok(recorder)
    }

    fn put(&mut self, topic: Topic, time: Nanos, data: &[u8]) -> Result<(), RecordError> {
        let channel = self.channels[&topic];
        write_message(&mut self.mcap, &mut self.sequence, channel, time, data)
    }

    /// Records one step; closes the chunk when a second of trace time has passed.
    pub fn record(&mut self, step: &StepRecord) -> Result<(), RecordError> {
        let t = msgs::nanos(step.time);
        for (topic, data) in self.encoder.step(step) {
            self.put(topic, t, &data)?;
        }
        self.steps += 1;
        // The chunk covers its steps' periods [t, t + dt): close it once they span a second.
        let covered_until = step.time + self.encoder.dt;
        if covered_until - self.chunk_start >= FLUSH_INTERVAL_S - 1e-9 {
            self.flush()?;
            self.chunk_start = covered_until;
        }
        Ok(())
    }

    /// Closes the current chunk and hands it to the output (so it survives a kill).
    pub fn flush(&mut self) -> Result<(), RecordError> {
        self.mcap.flush()?;
        Ok(())
    }

    /// Steps recorded so far.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Writes the summary and footer and returns the output.
    pub fn finish(mut self) -> Result<W, RecordError> {
        self.mcap.finish()?;
        Ok(self.mcap.into_inner().into_inner())
    }
}

/// Writes a live robot's topics as they arrive, each message on a channel of its topic and
/// type, chunks closed every [`FLUSH_INTERVAL_S`] of receive time, so a recording that is
/// killed keeps all but its last second. Types are those a trace has schemas for.
pub struct TopicRecorder<W: Write> {
    mcap: mcap::Writer<mcap::write::NoSeek<W>>,
    channels: BTreeMap<(String, &'static str), u16>,
    sequence: u32,
    chunk_start: Option<Nanos>,
    messages: u64,
}

impl<W: Write> TopicRecorder<W> {
    /// Starts a recording.
    pub fn new(out: W, compression: Compression) -> Result<TopicRecorder<W>, RecordError> {
        Ok(TopicRecorder {
            mcap: mcap_writer(out, compression)?,
            channels: BTreeMap::new(),
            sequence: 0,
            chunk_start: None,
            messages: 0,
        })
    }

    /// Records one CDR message of `type_name` (ROS 2 spelling) received on `topic` at
    /// `time` (nanoseconds, the robot's clock).
    pub fn record(
        &mut self,
        topic: &str,
        type_name: &str,
        time: Nanos,
        cdr: &[u8],
    ) -> Result<(), RecordError> {
        let t = msgs::WRITTEN
            .into_iter()
            .find(|t| t.name == type_name)
            .ok_or_else(|| RecordError::UnknownType(type_name.to_string()))?;
        let key = (topic.to_string(), t.name);
        let channel = match self.channels.get(&key) {
            Some(&id) => id,
            None => {
                let id = add_channel(&mut self.mcap, topic, t)?;
                self.channels.insert(key, id);
                id
            }
        };
        write_message(&mut self.mcap, &mut self.sequence, channel, time, cdr)?;
        self.messages += 1;
        let start = *self.chunk_start.get_or_insert(time);
        if time.saturating_sub(start) >= msgs::nanos(FLUSH_INTERVAL_S) {
            self.mcap.flush()?;
            self.chunk_start = Some(time);
        }
        Ok(())
    }

    /// Messages recorded so far.
    pub fn messages(&self) -> u64 {
        self.messages
    }

    /// Writes the summary and footer and returns the output.
    pub fn finish(mut self) -> Result<W, RecordError> {
        self.mcap.finish()?;
        Ok(self.mcap.into_inner().into_inner())
    }
}

/// `/bfuse/behaviors`: every primitive's vector and activity, and the BAC over all 14.
fn behaviors_json(time: f64, outputs: &Outputs) -> String {
    let primitives: Vec<serde_json::Value> = outputs
        .iter()
        .map(|o| {
            serde_json::json!({
                "name": o.primitive.name(),
                "active": o.active,
                "available": o.available,
                "vector": o.vector,
            })
        })
        .collect();
    serde_json::json!({
        "time": time,
        "bac": outputs.bac(PrimitiveSet::from_iter(Primitive::ALL)).to_string(),
        "primitives": primitives,
    })
    .to_string()
}

fn arrows(outputs: &Outputs) -> Vec<ArrowOut<'static>> {
    outputs
        .iter()
        .map(|o| ArrowOut {
            ns: o.primitive.name(),
            id: o.primitive.index() as i32,
            vector: o.active.then_some(o.vector),
            colour: primitive_colour(o.primitive),
        })
        .collect()
}

/// One colour per type, lighter for the right version.
fn primitive_colour(p: Primitive) -> [f32; 4] {
    let hue = p.kind() as usize as f32 / 8.0;
    let light = if p.side() == Some(behaviors::Side::Right) {
        0.35
    } else {
        0.0
    };
    let (r, g, b) = hsv(hue, 0.8 - light, 0.9);
    [r, g, b, 1.0]
}

fn hsv(h: f32, s: f32, v: f32) -> (f32, f32, f32) {
    let i = (h * 6.0).floor();
    let f = h * 6.0 - i;
    let (p, q, t) = (v * (1.0 - s), v * (1.0 - f * s), v * (1.0 - (1.0 - f) * s));
    match i as i32 % 6 {
        0 => (v, t, p),
        1 => (q, v, p),
        2 => (p, v, t),
        3 => (p, q, v),
        4 => (t, p, v),
        _ => (v, p, q),
    }
}
