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
#[error("writing the trace: {0}")]
pub struct RecordError(#[from] mcap::McapError);

#[derive(Clone, Copy)]
struct Channels {
    scan: u16,
    sonar: u16,
    cmd_vel: u16,
    odom: u16,
    tf: u16,
    clock: u16,
    ground_truth: Option<u16>,
    behaviors: u16,
    markers: u16,
    events: u16,
}

/// Writes a trace step by step into `W` (a file, a pipe, a buffer).
pub struct Recorder<W: Write> {
    mcap: mcap::Writer<mcap::write::NoSeek<W>>,
    channels: Channels,
    sequence: u32,
    laser: LaserConfig,
    laser_angles: Vec<f64>,
    sonar: Option<SonarConfig>,
    start: Pose,
    dt: f64,
    evaluator: Evaluator,
    /// Trace time at which the open chunk's first step starts.
    chunk_start: f64,
    steps: u64,
}

impl<W: Write> Recorder<W> {
    /// Starts a trace: writes the schemas, the channels, `/tf_static` and `/map`.
    pub fn new(out: W, header: &TraceHeader) -> Result<Recorder<W>, RecordError> {
        let mut options = mcap::WriteOptions::new()
            .profile("ros2")
            .library(concat!("bfuse ", env!("CARGO_PKG_VERSION")))
            // Chunks are closed by time (FLUSH_INTERVAL_S), not by size.
            .chunk_size(None)
            .disable_seeking(true);
        options = match header.compression {
            Compression::None => options.compression(None),
            Compression::Zstd => options
                .compression(Some(mcap::Compression::Zstd))
                .compression_threads(0),
            Compression::Lz4 => options.compression(Some(mcap::Compression::Lz4)),
        };
        let mut mcap = options.create(mcap::write::NoSeek::new(out))?;
        let mut schema_ids = BTreeMap::new();
        for t in msgs::WRITTEN {
            let id = mcap.add_schema(t.name, "ros2msg", t.schema_text().as_bytes())?;
            schema_ids.insert(t.name, id);
        }
        let mut channel = |topic: &str, t: MessageType| {
            mcap.add_channel(schema_ids[t.name], topic, "cdr", &BTreeMap::new())
        };
        let channels = Channels {
            scan: channel("/scan", msgs::LASER_SCAN)?,
            sonar: channel("/sonar", msgs::RANGE)?,
            cmd_vel: channel("/cmd_vel", msgs::TWIST_MSG)?,
            odom: channel("/odom", msgs::ODOMETRY)?,
            tf: channel("/tf", msgs::TF_MESSAGE)?,
            clock: channel("/clock", msgs::CLOCK)?,
            ground_truth: match header.simulated_start {
                Some(_) => Some(channel("/ground_truth", msgs::ODOMETRY)?),
                None => None,
            },
            behaviors: channel("/bfuse/behaviors", msgs::STRING)?,
            markers: channel("/bfuse/markers", msgs::MARKER_ARRAY)?,
            events: channel("/bfuse/events", msgs::STRING)?,
        };
        let tf_static = channel("/tf_static", msgs::TF_MESSAGE)?;
        let map_channel = match header.map {
            Some(_) => Some(channel("/map", msgs::OCCUPANCY_GRID)?),
            None => None,
        };
        let mut recorder = Recorder {
            mcap,
            channels,
            sequence: 0,
            laser: header.laser.clone(),
            laser_angles: header.laser.angles(),
            sonar: header.sonar.cloned(),
            start: header.simulated_start.unwrap_or_default(),
            dt: header.dt,
            evaluator: Evaluator::new(PrimitiveConfig::default()),
            chunk_start: 0.0,
            steps: 0,
        };
        let statics = recorder.static_transforms(header.simulated_start);
        let transforms: Vec<TransformOut> = statics
            .iter()
            .map(|(parent, child, pose)| TransformOut {
                parent,
                child,
                pose: *pose,
            })
            .collect();
        recorder.put(tf_static, 0, &msgs::encode_tf(0, &transforms))?;
        if let (Some(map), Some(id)) = (header.map, map_channel) {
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
            recorder.put(id, 0, &msgs::encode_occupancy_grid(0, &grid))?;
        }
        Ok(recorder)
    }

    fn static_transforms(&self, start: Option<Pose>) -> Vec<(String, String, Pose2)> {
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
        if let Some(p) = start {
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

    fn put(&mut self, channel_id: u16, time: Nanos, data: &[u8]) -> Result<(), RecordError> {
        self.sequence = self.sequence.wrapping_add(1);
        let header = MessageHeader {
            channel_id,
            sequence: self.sequence,
            log_time: time,
            publish_time: time,
        };
        self.mcap.write_to_known_channel(&header, data)?;
        Ok(())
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

    /// Records one step; closes the chunk when a second of trace time has passed.
    pub fn record(&mut self, step: &StepRecord) -> Result<(), RecordError> {
        let t = msgs::nanos(step.time);
        let Channels {
            scan,
            sonar,
            cmd_vel,
            odom,
            tf,
            clock,
            ground_truth,
            behaviors,
            markers,
            events,
        } = self.channels;
        self.put(clock, t, &msgs::encode_clock(t))?;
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
        self.put(scan, t, &msgs::encode_laser_scan(&laser))?;
        if let Some(s) = self.sonar.clone() {
            for (i, &r) in step.sonar.iter().enumerate() {
                let frame = format!("sonar_{i}");
                self.put(
                    sonar,
                    t,
                    &msgs::encode_range(t, &frame, s.cone, s.max_range, r),
                )?;
            }
        }
        let Command { v, omega } = step.command;
        self.put(cmd_vel, t, &msgs::encode_twist(v, omega))?;

        let odom_pose = self.relative_to_start(step.pose);
        self.put(
            odom,
            t,
            &msgs::encode_odometry(t, "odom", "base_link", odom_pose, v, omega),
        )?;
        let transform = TransformOut {
            parent: "odom",
            child: "base_link",
            pose: odom_pose,
        };
        self.put(tf, t, &msgs::encode_tf(t, &[transform]))?;
        if let Some(gt) = ground_truth {
            let p = Pose2 {
                x: step.pose.x,
                y: step.pose.y,
                yaw: step.pose.theta,
            };
            self.put(
                gt,
                t,
                &msgs::encode_odometry(t, "map", "base_link", p, v, omega),
            )?;
        }

        let percept = self.percept(step);
        let outputs = *self.evaluator.evaluate(&percept);
        self.put(
            behaviors,
            t,
            &msgs::encode_string(&behaviors_json(step.time, &outputs)),
        )?;
        self.put(
            markers,
            t,
            &msgs::encode_arrows(t, "base_link", &arrows(&outputs)),
        )?;
        for e in step.events {
            self.put(events, t, &msgs::encode_string(e))?;
        }
        self.steps += 1;
        // The chunk covers its steps' periods [t, t + dt): close it once they span a second.
        let covered_until = step.time + self.dt;
        if covered_until - self.chunk_start >= FLUSH_INTERVAL_S - 1e-9 {
            self.flush()?;
            self.chunk_start = covered_until;
        }
        Ok(())
    }

    fn relative_to_start(&self, p: Pose) -> Pose2 {
        let (s, c) = self.start.theta.sin_cos();
        let (dx, dy) = (p.x - self.start.x, p.y - self.start.y);
        Pose2 {
            x: c * dx + s * dy,
            y: -s * dx + c * dy,
            yaw: robot::wrap_angle(p.theta - self.start.theta),
        }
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
