//! Reading a trace — ours, or any ROS 2 bag with a scan and a velocity topic.
//!
//! Containers: MCAP (plain, zstd or lz4 chunks; a file cut short by a kill is read up to its
//! last complete chunk, with a warning) and the sqlite3 `.db3` bags of ROS 2 Humble. Messages
//! must be CDR (ROS 2).
//!
//! From the messages to [`TraceStep`]s, one per scan:
//! - the scan is taken by angle: each reading is moved from the laser's frame into the robot
//!   frame (mounting offset, yaw, upside-down) and sorted by angle; readings within ±90° form
//!   the front scan; `inf` reads as the maximum range, NaN and readings below `range_min`
//!   are dropped;
//! - the rear: the rear sonar ring when `/sonar` has transducers behind the centre, else the
//!   scanner's beams beyond ±90°, else none — and then ROR is *unavailable*, said in a
//!   warning, never silently zero;
//! - the command in force at the scan's stamp (the latest at or before it, Twist or
//!   TwistStamped), if it is at most `max_command_age` old; scans without one are skipped and
//!   counted in a warning;
//! - odometry and ground truth at the scan's stamp, where recorded, and the pose in the map
//!   from the transforms (`map → odom → base_link` on `/tf` and `/tf_static`).
//!
//! The laser's mounting comes from the flags if given, else from `/tf_static` (the chain from
//! the scan's frame up to `base_link` or `base_footprint`), else the laser is taken to sit at
//! the centre facing forward, with a warning.

use crate::cdr::CdrError;
use crate::frames::FrameTree;
use crate::msgs::{self, LaserScanIn, Nanos, Pose2, TransformIn};
use robot::{Command, Percept, Pose, Reading, Scan, SonarConfig};
use std::collections::BTreeMap;
use std::f64::consts::FRAC_PI_2;
use std::fmt;

/// Where the laser sits on the robot.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Mounting {
    /// Position in the robot frame, metres.
    pub offset: [f64; 2],
    /// Yaw in the robot frame, radians.
    pub yaw: f64,
    /// Mounted upside down (beam angles mirrored).
    pub upside_down: bool,
}

/// How to read a bag.
#[derive(Debug, Clone, PartialEq)]
pub struct ReadOptions {
    /// The LaserScan topic.
    pub scan_topic: String,
    /// The Twist or TwistStamped topic.
    pub cmd_topic: String,
    /// The laser's mounting; `None` reads it from `/tf_static`.
    pub mounting: Option<Mounting>,
    /// The oldest command, seconds, that still counts as in force at a scan.
    pub max_command_age: f64,
}

impl Default for ReadOptions {
    fn default() -> Self {
        ReadOptions {
            scan_topic: "/scan".to_string(),
            cmd_topic: "/cmd_vel".to_string(),
            mounting: None,
            max_command_age: 0.5,
        }
    }
}

/// One step of a demonstration: what the robot saw and what it was told to do.
#[derive(Debug, Clone, PartialEq)]
pub struct TraceStep {
    /// Seconds since the first scan.
    pub time: f64,
    /// The scan (and rear readings) in the robot frame.
    pub percept: Percept,
    /// The command in force.
    pub command: Command,
    /// Odometry pose, if recorded.
    pub odom: Option<Pose>,
    /// Ground-truth pose, if simulated.
    pub ground_truth: Option<Pose>,
    /// Pose in the map from the transforms (a localiser's map → odom and odometry), if
    /// they link the robot to the map at this scan.
    pub map_pose: Option<Pose>,
}

/// A topic found in the file.
#[derive(Debug, Clone, PartialEq)]
pub struct TopicSummary {
    /// Topic name.
    pub name: String,
    /// Message type, e.g. `sensor_msgs/msg/LaserScan`.
    pub message_type: String,
    /// Messages on it.
    pub messages: usize,
}

/// What covers the rear.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RearSource {
    /// The rear sonar ring.
    Sonar,
    /// The scanner's beams beyond ±90°.
    RearBeams,
    /// Nothing: ROR is unavailable.
    Unavailable,
}

/// A goal event recorded on `/bfuse/events`.
#[derive(Debug, Clone, PartialEq)]
pub struct TraceEvent {
    /// Seconds since the first scan.
    pub time: f64,
    /// The event as JSON.
    pub json: String,
}

/// A demonstration read from a file.
#[derive(Debug, Clone, PartialEq)]
pub struct Trace {
    /// `MCAP` or `ROS 2 sqlite3 bag`, with compression.
    pub container: String,
    /// One step per usable scan, in time order.
    pub steps: Vec<TraceStep>,
    /// Goal events, in time order.
    pub events: Vec<TraceEvent>,
    /// Every topic in the file.
    pub topics: Vec<TopicSummary>,
    /// The laser's mounting used.
    pub mounting: Mounting,
    /// What covers the rear.
    pub rear: RearSource,
    /// The map recorded on `/map`, if any.
    pub map: Option<world::OccupancyMap>,
    /// Whether the file ended early (an interrupted recording).
    pub truncated: bool,
    /// Laser readings dropped: NaN, or below the scanner's `range_min`.
    pub invalid_readings: usize,
    /// Laser readings with no return (infinite or beyond `range_max`), read as the
    /// maximum range.
    pub no_return_readings: usize,
    /// Things the user should know, one sentence each.
    pub warnings: Vec<String>,
}

impl Trace {
    /// Seconds from the first to the last step.
    pub fn duration(&self) -> f64 {
        span(
            self.steps.first().map(|s| s.time),
            self.steps.last().map(|s| s.time),
        )
    }

    /// What a real robot could have recorded of this trace: no pose, neither odometry nor
    /// ground truth. The learner takes only this, so that reading a pose cannot compile.
    pub fn demonstration(&self) -> Demonstration {
        Demonstration {
            steps: self
                .steps
                .iter()
                .map(|s| DemonstrationStep {
                    time: s.time,
                    percept: s.percept.clone(),
                    command: s.command,
                })
                .collect(),
            events: self.events.clone(),
            rear: self.rear,
            invalid_readings: self.invalid_readings,
            no_return_readings: self.no_return_readings,
        }
    }
}

/// Seconds from `first` to `last`; none without both.
fn span(first: Option<f64>, last: Option<f64>) -> f64 {
    match (first, last) {
        (Some(a), Some(b)) => b - a,
        _ => 0.0,
    }
}

/// A demonstration as a real robot records it: what it sensed, what it was commanded and the
/// goal events, with no pose of any kind (see [`Trace::demonstration`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Demonstration {
    /// One step per usable scan, in time order.
    pub steps: Vec<DemonstrationStep>,
    /// Goal events, in time order.
    pub events: Vec<TraceEvent>,
    /// What covers the rear.
    pub rear: RearSource,
    /// Laser readings dropped: NaN, or below the scanner's `range_min`.
    pub invalid_readings: usize,
    /// Laser readings with no return, read as the maximum range.
    pub no_return_readings: usize,
}

/// One step of a [`Demonstration`].
#[derive(Debug, Clone, PartialEq)]
pub struct DemonstrationStep {
    /// Seconds since the first scan.
    pub time: f64,
    /// The scan (and rear readings) in the robot frame.
    pub percept: Percept,
    /// The command in force.
    pub command: Command,
}

impl Demonstration {
    /// Seconds from the first to the last step.
    pub fn duration(&self) -> f64 {
        span(
            self.steps.first().map(|s| s.time),
            self.steps.last().map(|s| s.time),
        )
    }
}

/// A file's first bytes for a person: as hex, marked as such, and as text where printable
/// (`the bytes 0x68 0x65 0x6c 0x6c 0x6f, "hello"`).
fn first_bytes(bytes: &[u8]) -> String {
    if bytes.is_empty() {
        return "nothing: it is empty".to_string();
    }
    let hex: Vec<String> = bytes.iter().map(|b| format!("0x{b:02x}")).collect();
    let text: String = bytes
        .iter()
        .map(|&b| {
            if b.is_ascii_graphic() || b == b' ' {
                b as char
            } else {
                '.'
            }
        })
        .collect();
    format!("the bytes {}, {text:?} as text", hex.join(" "))
}

/// Why a file could not be read as a trace.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum TraceError {
    /// Neither MCAP, a sqlite3 bag nor a ROS 1 bag.
    #[error(
        "not a trace: expected an MCAP file, a ROS 2 .db3 bag or a ROS 1 .bag (the file starts with {})",
        first_bytes(.0)
    )]
    UnknownFormat(Vec<u8>),
    /// The MCAP container is broken before any channel.
    #[error("MCAP: {0}")]
    Mcap(String),
    /// The sqlite3 bag cannot be read.
    #[error("ROS 2 bag: {0}")]
    Bag(String),
    /// A topic the options name is not there.
    #[error("no topic {topic} in the file (topics: {available}); choose one with {flag}")]
    MissingTopic {
        /// The topic looked for.
        topic: String,
        /// The topics present.
        available: String,
        /// The flag that chooses it.
        flag: &'static str,
    },
    /// A topic has another type than expected.
    #[error("topic {topic} has type {found}, expected {expected}")]
    WrongType {
        /// The topic.
        topic: String,
        /// Its type.
        found: String,
        /// What would do.
        expected: &'static str,
    },
    /// A topic is not CDR-encoded.
    #[error("topic {topic} is encoded as {encoding:?}; bfuse reads ROS 2 (CDR) messages")]
    Encoding {
        /// The topic.
        topic: String,
        /// Its encoding.
        encoding: String,
    },
    /// A message does not decode.
    #[error("topic {topic}, message {index}: {error}")]
    Decode {
        /// The topic.
        topic: String,
        /// Index of the message on the topic, from 0.
        index: usize,
        /// What went wrong.
        error: CdrError,
    },
    /// Nothing to learn from.
    #[error("no usable steps: {0}")]
    NoSteps(String),
}

/// One message as the containers give it.
struct RawMessage {
    topic: usize,
    log_time: Nanos,
    data: Vec<u8>,
}

/// What the container held.
struct Raw {
    container: String,
    /// Per topic: name, type, encoding.
    topics: Vec<(String, String, String)>,
    messages: Vec<RawMessage>,
    truncated: Option<String>,
}

const MCAP_MAGIC: &[u8] = b"\x89MCAP0\r\n";
const SQLITE_MAGIC: &[u8] = b"SQLite format 3\0";

/// Reads a trace from the bytes of an MCAP file or a `.db3` bag.
pub fn read_trace(bytes: &[u8], options: &ReadOptions) -> Result<Trace, TraceError> {
    let raw = if bytes.starts_with(MCAP_MAGIC) {
        read_mcap(bytes)?
    } else if bytes.starts_with(SQLITE_MAGIC) {
        read_db3(bytes)?
    } else if bytes.starts_with(crate::rosbag1::MAGIC) {
        read_rosbag1(bytes)
    } else {
        return Err(TraceError::UnknownFormat(
            bytes.iter().take(8).copied().collect(),
        ));
    };
    assemble(raw, options)
}

/// The largest record (or decompressed chunk) a reader accepts, bytes: a corrupt length
/// field must not make it allocate more. Real chunks are a few megabytes.
const MAX_RECORD: usize = 1 << 30;

/// Reads every message of an MCAP file in order with the `mcap` crate's sans-io reader,
/// bounding every allocation by [`MAX_RECORD`]. An error after the header (a cut or corrupt
/// file) ends the read with what came before it, said in `truncated`.
/// Where the first uncompressed chunk whose inner records overrun it starts, if one does.
/// The `mcap` crate's reader subtracts such a record's length from what is left of the chunk
/// without checking (an overflow panic in debug builds, garbage in release): the file is read
/// as if it ended there.
fn first_overrunning_chunk(bytes: &[u8]) -> Option<usize> {
    const CHUNK: u8 = op::CHUNK;
    let u64_at = |b: &[u8], at: usize| -> Option<u64> {
        Some(u64::from_le_bytes(b.get(at..at + 8)?.try_into().ok()?))
    };
    let mut pos = MCAP_MAGIC.len();
    while pos + 9 <= bytes.len() {
        let opcode = bytes[pos];
        let len = usize::try_from(u64_at(bytes, pos + 1)?).ok()?;
        let body = bytes.get(pos + 9..pos + 9usize.checked_add(len)?)?;
        if opcode == CHUNK {
            // start, end, uncompressed size (8 each), crc (4), compression (4 + n), size (8).
            let name_len = u32::from_le_bytes(body.get(28..32)?.try_into().ok()?) as usize;
            let compression = body.get(32..32 + name_len)?;
            let records_len = usize::try_from(u64_at(body, 32 + name_len)?).ok()?;
            let start = 40 + name_len;
            let records = body.get(start..start.checked_add(records_len)?)?;
            if compression.is_empty() {
                let mut at = 0;
                while at < records.len() {
                    let inner = u64_at(records, at + 1).and_then(|l| usize::try_from(l).ok());
                    match inner.and_then(|l| l.checked_add(9)) {
                        Some(size) if size <= records.len() - at => at += size,
                        _ => return Some(pos),
                    }
                }
            }
        }
        pos += 9 + len;
    }
    None
}

/// The MCAP opcodes the reader parses.
mod op {
    pub const SCHEMA: u8 = 0x03;
    pub const CHANNEL: u8 = 0x04;
    pub const MESSAGE: u8 = 0x05;
    pub const CHUNK: u8 = 0x06;
    pub const DATA_END: u8 = 0x0F;
}

/// Whether every length a Schema or Channel record declares for its strings, bytes and
/// metadata fits in what is left of the record. The `mcap` crate's parser reserves what a
/// length says before it reads: a 23-byte record declaring a 2.7 GB string made it ask for
/// 2.7 GB (found by fuzzing, 2026-12-22). Other records read have no length fields.
fn lengths_fit(opcode: u8, data: &[u8]) -> bool {
    /// Skips a u32-length-prefixed field at `at`: where the next starts, if it fits.
    fn field(data: &[u8], at: usize) -> Option<usize> {
        let len = u32::from_le_bytes(data.get(at..at.checked_add(4)?)?.try_into().ok()?);
        let end = (at + 4).checked_add(usize::try_from(len).ok()?)?;
        (end <= data.len()).then_some(end)
    }
    let fits = || -> Option<()> {
        match opcode {
            // id, name, encoding, data.
            op::SCHEMA => {
                let at = field(data, 2)?;
                let at = field(data, at)?;
                field(data, at)?;
            }
            // id, schema id, topic, message encoding, metadata (a byte length, then pairs).
            op::CHANNEL => {
                let at = field(data, 4)?;
                let at = field(data, at)?;
                let end = field(data, at)?;
                let map = &data[at + 4..end];
                let mut pair = 0;
                while pair < map.len() {
                    pair = field(map, field(map, pair)?)?;
                }
            }
            _ => {}
        }
        Some(())
    };
    fits().is_some()
}

/// The compression the first chunk names (`zstd`, `lz4`), if a chunk names one: from the
/// file-level records' own bytes, nothing parsed or decompressed.
fn first_chunk_compression(bytes: &[u8]) -> Option<String> {
    let u64_at = |b: &[u8], at: usize| -> Option<u64> {
        Some(u64::from_le_bytes(b.get(at..at + 8)?.try_into().ok()?))
    };
    let mut pos = MCAP_MAGIC.len();
    while pos + 9 <= bytes.len() {
        let len = usize::try_from(u64_at(bytes, pos + 1)?).ok()?;
        let body = bytes.get(pos + 9..pos + 9usize.checked_add(len)?)?;
        if bytes[pos] == op::CHUNK {
            // start, end, uncompressed size (8 each), crc (4), compression (4 + n).
            let name_len = u32::from_le_bytes(body.get(28..32)?.try_into().ok()?) as usize;
            let name = body.get(32..32usize.checked_add(name_len)?)?;
            return Some(String::from_utf8_lossy(name).into_owned()).filter(|c| !c.is_empty());
        }
        pos += 9 + len;
    }
    None
}

fn read_mcap(bytes: &[u8]) -> Result<Raw, TraceError> {
    use mcap::records::Record;
    let bytes = match first_overrunning_chunk(bytes) {
        Some(cut) => &bytes[..cut],
        None => bytes,
    };
    use mcap::sans_io::linear_reader::{LinearReadEvent, LinearReader, LinearReaderOptions};
    let options = LinearReaderOptions::default()
        .with_skip_end_magic(true)
        .with_record_length_limit(MAX_RECORD.min(bytes.len().saturating_mul(64).max(1 << 24)));
    let mut reader = LinearReader::new_with_options(options);
    let mut rest = bytes;
    let mut schemas: BTreeMap<u16, String> = BTreeMap::new();
    let mut channels: BTreeMap<u16, usize> = BTreeMap::new();
    let mut topics: Vec<(String, String, String)> = Vec::new();
    let mut messages = Vec::new();
    let mut truncated = None;
    let mut footer = false;
    while let Some(event) = reader.next_event() {
        let (opcode, data) = match event {
            Ok(LinearReadEvent::ReadRequest(need)) => {
                let n = need.min(rest.len());
                reader.insert(n).copy_from_slice(&rest[..n]);
                reader.notify_read(n);
                rest = &rest[n..];
                continue;
            }
            Ok(LinearReadEvent::Record { opcode, data }) => (opcode, data),
            Err(e) => {
                truncated = Some(e.to_string());
                break;
            }
        };
        // Only the records read are parsed, and only once their lengths fit (the parser
        // reserves what a length says before reading it).
        if !matches!(
            opcode,
            op::SCHEMA | op::CHANNEL | op::MESSAGE | op::DATA_END
        ) {
            continue;
        }
        if !lengths_fit(opcode, data) {
            truncated = Some(format!(
                "record {opcode:#04x} declares a field longer than the record"
            ));
            break;
        }
        match mcap::parse_record(opcode, data) {
            Ok(Record::Schema { header, .. }) => {
                schemas.insert(header.id, header.name);
            }
            // The summary section repeats every channel: keep the first.
            Ok(Record::Channel(c)) if !channels.contains_key(&c.id) => {
                let type_name = schemas.get(&c.schema_id).cloned().unwrap_or_default();
                channels.insert(c.id, topics.len());
                topics.push((c.topic, type_name, c.message_encoding));
            }
            Ok(Record::Message { header, data }) => match channels.get(&header.channel_id) {
                Some(&topic) => messages.push(RawMessage {
                    topic,
                    log_time: header.log_time,
                    data: data.into_owned(),
                }),
                None => {
                    truncated = Some(format!(
                        "a message on channel {} comes before that channel's definition",
                        header.channel_id
                    ));
                    break;
                }
            },
            Ok(Record::DataEnd(_)) => footer = true,
            Ok(_) => {}
            Err(e) => {
                truncated = Some(e.to_string());
                break;
            }
        }
    }
    if let (Some(reason), true) = (&truncated, topics.is_empty()) {
        return Err(TraceError::Mcap(reason.clone()));
    }
    // Compression, from the first chunk's header (file-level records only, no decompressing).
    let compression = first_chunk_compression(bytes);
    // A recording that was killed has no footer: it may end cleanly between chunks.
    if truncated.is_none() && !(footer && bytes.ends_with(MCAP_MAGIC)) {
        truncated = Some("no footer".to_string());
    }
    Ok(Raw {
        container: match compression {
            Some(c) => format!("MCAP ({c} chunks)"),
            None => "MCAP".to_string(),
        },
        topics,
        messages,
        truncated,
    })
}

fn read_db3(bytes: &[u8]) -> Result<Raw, TraceError> {
    let bag = |e: rusqlite::Error| TraceError::Bag(e.to_string());
    let mut db = rusqlite::Connection::open_in_memory().map_err(bag)?;
    db.deserialize_read_exact(rusqlite::MAIN_DB, bytes, bytes.len(), true)
        .map_err(bag)?;
    let mut topics = Vec::new();
    let mut ids = BTreeMap::new();
    {
        let mut query = db
            .prepare("SELECT id, name, type, serialization_format FROM topics ORDER BY id")
            .map_err(bag)?;
        let rows = query
            .query_map([], |r| {
                Ok((
                    r.get::<_, i64>(0)?,
                    r.get::<_, String>(1)?,
                    r.get::<_, String>(2)?,
                    r.get::<_, String>(3)?,
                ))
            })
            .map_err(bag)?;
        for row in rows {
            let (id, name, type_name, format) = row.map_err(bag)?;
            ids.insert(id, topics.len());
            topics.push((name, type_name, format));
        }
    }
    let mut messages = Vec::new();
    let mut query = db
        .prepare("SELECT topic_id, timestamp, data FROM messages ORDER BY timestamp, id")
        .map_err(bag)?;
    let rows = query
        .query_map([], |r| {
            Ok((
                r.get::<_, i64>(0)?,
                r.get::<_, i64>(1)?,
                r.get::<_, Vec<u8>>(2)?,
            ))
        })
        .map_err(bag)?;
    for row in rows {
        let (topic_id, timestamp, data) = row.map_err(bag)?;
        let Some(&topic) = ids.get(&topic_id) else {
            return Err(TraceError::Bag(format!(
                "a message refers to topic id {topic_id}, which the topics table lacks"
            )));
        };
        messages.push(RawMessage {
            topic,
            log_time: timestamp.max(0) as Nanos,
            data,
        });
    }
    Ok(Raw {
        container: "ROS 2 sqlite3 bag".to_string(),
        topics,
        messages,
        truncated: None,
    })
}

/// A ROS 1 bag: connections become topics (several connections of one topic and type are
/// one topic), messages of the types bfuse reads come as CDR, others keep their ROS 1 bytes
/// (encoding `ros1`, never decoded).
fn read_rosbag1(bytes: &[u8]) -> Raw {
    let bag = crate::rosbag1::read(bytes);
    let mut topics: Vec<(String, String, String)> = Vec::new();
    let mut index = BTreeMap::new();
    for (id, c) in &bag.connections {
        let encoding = if crate::ros1::converts(&c.type_name) {
            "cdr"
        } else {
            "ros1"
        };
        let at = match topics
            .iter()
            .position(|t| t.0 == c.topic && t.1 == c.type_name)
        {
            Some(at) => at,
            None => {
                topics.push((c.topic.clone(), c.type_name.clone(), encoding.to_string()));
                topics.len() - 1
            }
        };
        index.insert(*id, at);
    }
    let mut messages: Vec<RawMessage> = bag
        .messages
        .into_iter()
        .filter_map(|m| {
            Some(RawMessage {
                topic: *index.get(&m.connection)?,
                log_time: m.time,
                data: m.data,
            })
        })
        .collect();
    // Chunks are in time order, but messages need not be within one.
    messages.sort_by_key(|m| m.log_time);
    Raw {
        container: "ROS 1 bag (format 2.0)".to_string(),
        topics,
        messages,
        truncated: bag.truncated,
    }
}

/// Type names as MCAP writes them (`pkg/msg/Type`) or as ROS 1 habits spell them
/// (`pkg/Type`).
fn is_type(found: &str, full: &str) -> bool {
    found == full || found == full.replace("/msg/", "/")
}

fn decode<T>(topic: &str, index: usize, result: Result<T, CdrError>) -> Result<T, TraceError> {
    result.map_err(|error| TraceError::Decode {
        topic: topic.to_string(),
        index,
        error,
    })
}

/// A time series of values, looked up by "latest at or before".
struct Series<T> {
    stamps: Vec<Nanos>,
    values: Vec<T>,
}

impl<T: Clone> Series<T> {
    fn new(mut items: Vec<(Nanos, T)>) -> Series<T> {
        items.sort_by_key(|(t, _)| *t);
        let (stamps, values) = items.into_iter().unzip();
        Series { stamps, values }
    }

    /// The latest value at or before `t`, with its age.
    fn at(&self, t: Nanos) -> Option<(T, Nanos)> {
        let i = self.stamps.partition_point(|&s| s <= t);
        (i > 0).then(|| (self.values[i - 1].clone(), t - self.stamps[i - 1]))
    }
}

/// The topics a trace is read from: the scan and command topics the options name (their
/// types and encodings checked), and the optional ones found, read only when they are ROS 2
/// messages of the expected type.
struct Chosen {
    scan: usize,
    cmd: usize,
    /// Whether the commands are `TwistStamped`.
    stamped: bool,
    sonar: Option<usize>,
    odom: Option<usize>,
    truth: Option<usize>,
    tf_static: Option<usize>,
    tf: Option<usize>,
    events: Option<usize>,
    map: Option<usize>,
}

impl Chosen {
    fn of(
        topics: &[(String, String, String)],
        options: &ReadOptions,
    ) -> Result<Chosen, TraceError> {
        let available = || {
            topics
                .iter()
                .map(|t| t.0.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        };
        let find = |name: &str, flag: &'static str| {
            topics
                .iter()
                .position(|t| t.0 == name)
                .ok_or_else(|| TraceError::MissingTopic {
                    topic: name.to_string(),
                    available: if topics.is_empty() {
                        "none".to_string()
                    } else {
                        available()
                    },
                    flag,
                })
        };
        let scan = find(&options.scan_topic, "--scan-topic")?;
        let cmd = find(&options.cmd_topic, "--cmd-topic")?;
        let check_encoding = |i: usize| {
            let (name, _, encoding) = &topics[i];
            if encoding != "cdr" {
                return Err(TraceError::Encoding {
                    topic: name.clone(),
                    encoding: encoding.clone(),
                });
            }
            Ok(())
        };
        if !is_type(&topics[scan].1, msgs::LASER_SCAN.name) {
            return Err(TraceError::WrongType {
                topic: options.scan_topic.clone(),
                found: topics[scan].1.clone(),
                expected: "sensor_msgs/msg/LaserScan",
            });
        }
        let cmd_type = &topics[cmd].1;
        let stamped = if is_type(cmd_type, "geometry_msgs/msg/TwistStamped") {
            true
        } else if is_type(cmd_type, msgs::TWIST_MSG.name) {
            false
        } else {
            return Err(TraceError::WrongType {
                topic: options.cmd_topic.clone(),
                found: cmd_type.clone(),
                expected: "geometry_msgs/msg/Twist or geometry_msgs/msg/TwistStamped",
            });
        };
        check_encoding(scan)?;
        check_encoding(cmd)?;
        let optional = |name: &str, full: &str| {
            topics
                .iter()
                .position(|t| t.0 == name && is_type(&t.1, full) && t.2 == "cdr")
        };
        Ok(Chosen {
            scan,
            cmd,
            stamped,
            sonar: optional("/sonar", msgs::RANGE.name),
            odom: optional("/odom", msgs::ODOMETRY.name),
            truth: optional("/ground_truth", msgs::ODOMETRY.name),
            tf_static: optional("/tf_static", msgs::TF_MESSAGE.name),
            tf: optional("/tf", msgs::TF_MESSAGE.name),
            events: optional("/bfuse/events", msgs::STRING.name),
            map: optional("/map", msgs::OCCUPANCY_GRID.name),
        })
    }
}

/// The chosen topics' messages, decoded, each at its header's stamp (else when it was
/// logged); and how many messages each topic has.
struct Decoded {
    counts: Vec<usize>,
    scans: Vec<(Nanos, LaserScanIn)>,
    commands: Vec<(Nanos, Command)>,
    /// Per sonar transducer, its readings; and the ring's maximum range.
    sonar: BTreeMap<usize, Vec<(Nanos, f64)>>,
    sonar_max: f64,
    odom: Vec<(Nanos, Pose)>,
    truth: Vec<(Nanos, Pose)>,
    statics: Vec<TransformIn>,
    transforms: Vec<(Nanos, TransformIn)>,
    events: Vec<(Nanos, String)>,
    map: Option<world::OccupancyMap>,
}

impl Decoded {
    fn of(
        messages: &[RawMessage],
        topics: &[(String, String, String)],
        chosen: &Chosen,
    ) -> Result<Decoded, TraceError> {
        let mut d = Decoded {
            counts: vec![0usize; topics.len()],
            scans: Vec::new(),
            commands: Vec::new(),
            sonar: BTreeMap::new(),
            sonar_max: 5.0,
            odom: Vec::new(),
            truth: Vec::new(),
            statics: Vec::new(),
            transforms: Vec::new(),
            events: Vec::new(),
            map: None,
        };
        for m in messages {
            let index = d.counts[m.topic];
            d.counts[m.topic] += 1;
            d.take(m, &topics[m.topic].0, index, chosen)?;
        }
        Ok(d)
    }

    /// Decodes message number `index` of the topic `name`, if it is one of the chosen.
    fn take(
        &mut self,
        m: &RawMessage,
        name: &str,
        index: usize,
        chosen: &Chosen,
    ) -> Result<(), TraceError> {
        let stamp_or_log = |s: Nanos| if s == 0 { m.log_time } else { s };
        let topic = Some(m.topic);
        if m.topic == chosen.scan {
            let scan = decode(name, index, msgs::decode_laser_scan(&m.data))?;
            self.scans.push((stamp_or_log(scan.header.stamp), scan));
        } else if m.topic == chosen.cmd {
            let twist = msgs::decode_twist(&m.data, chosen.stamped);
            let (stamp, v, omega) = decode(name, index, twist)?;
            let at = stamp.map_or(m.log_time, stamp_or_log);
            self.commands.push((at, Command { v, omega }));
        } else if topic == chosen.sonar {
            let r = decode(name, index, msgs::decode_range(&m.data))?;
            if let Some(n) = sonar_number(&r.header.frame) {
                self.sonar_max = r.max_range;
                self.sonar
                    .entry(n)
                    .or_default()
                    .push((stamp_or_log(r.header.stamp), r.range));
            }
        } else if topic == chosen.odom || topic == chosen.truth {
            let (header, p) = decode(name, index, msgs::decode_odometry(&m.data))?;
            let pose = Pose::new(p.x, p.y, p.yaw);
            let series = if topic == chosen.odom {
                &mut self.odom
            } else {
                &mut self.truth
            };
            series.push((stamp_or_log(header.stamp), pose));
        } else if topic == chosen.tf_static {
            self.statics
                .extend(decode(name, index, msgs::decode_tf(&m.data))?);
        } else if topic == chosen.tf {
            let message = decode(name, index, msgs::decode_tf(&m.data))?;
            self.transforms
                .extend(message.into_iter().map(|t| (stamp_or_log(t.stamp), t)));
        } else if topic == chosen.map {
            let g = decode(name, index, msgs::decode_occupancy_grid(&m.data))?;
            self.map = grid_to_map(g);
        } else if topic == chosen.events {
            let json = decode(name, index, msgs::decode_string(&m.data))?;
            self.events.push((m.log_time, json));
        }
        Ok(())
    }
}

/// A trace's steps: every scan with the command in force at its stamp (at most
/// `max_command_age` old; others are counted and skipped), read in the robot's frame, with
/// the rear ring's readings of that moment and the poses known then.
struct Stepped {
    steps: Vec<TraceStep>,
    without_command: usize,
    readings: ReadingCounts,
    any_rear_beams: bool,
}

/// The steps of `d`'s scans (sorted by stamp, the first at time 0).
fn steps_of(
    d: &Decoded,
    mounting: &Mounting,
    rear_sonar: &[(f64, Series<f64>)],
    commands: &Series<Command>,
    max_age: Nanos,
) -> Stepped {
    let odom = Series::new(d.odom.clone());
    let truth = Series::new(d.truth.clone());
    let frames = FrameTree::new(&d.statics, &d.transforms);
    let first = d.scans[0].0;
    let mut out = Stepped {
        steps: Vec::with_capacity(d.scans.len()),
        without_command: 0,
        readings: ReadingCounts::default(),
        any_rear_beams: false,
    };
    for (stamp, scan) in &d.scans {
        let Some((command, age)) = commands.at(*stamp) else {
            out.without_command += 1;
            continue;
        };
        if age > max_age {
            out.without_command += 1;
            continue;
        }
        let (front, mut rear_scan) = to_robot_frame(scan, mounting, &mut out.readings);
        out.any_rear_beams |= rear_scan.is_some();
        if !rear_sonar.is_empty() {
            let readings = rear_sonar
                .iter()
                .filter_map(|(yaw, series)| {
                    let (range, age) = series.at(*stamp)?;
                    (age <= max_age).then_some(Reading { angle: *yaw, range })
                })
                .collect();
            rear_scan = Some(Scan {
                readings,
                max_range: d.sonar_max,
            });
        }
        out.steps.push(TraceStep {
            time: seconds_since(first, *stamp),
            percept: Percept {
                front,
                rear: rear_scan,
            },
            command,
            odom: odom.at(*stamp).map(|(p, _)| p),
            ground_truth: truth.at(*stamp).map(|(p, _)| p),
            map_pose: frames.robot_in_map(*stamp),
        });
    }
    out
}

/// Seconds from `first` to `t` (0 before it).
fn seconds_since(first: Nanos, t: Nanos) -> f64 {
    t.saturating_sub(first) as f64 * 1e-9
}

fn assemble(raw: Raw, options: &ReadOptions) -> Result<Trace, TraceError> {
    let mut warnings = Vec::new();
    let Raw {
        container,
        topics,
        messages,
        truncated,
    } = raw;
    let chosen = Chosen::of(&topics, options)?;
    let mut d = Decoded::of(&messages, &topics, &chosen)?;
    if let Some(reason) = &truncated {
        warnings.push(format!(
            "the file ends early ({reason}): an interrupted recording; read up to its last complete chunk"
        ));
    }
    if d.scans.is_empty() {
        return Err(TraceError::NoSteps(format!(
            "topic {} has no messages",
            options.scan_topic
        )));
    }
    d.scans.sort_by_key(|(t, _)| *t);
    let frame = d.scans[0].1.header.frame.clone();
    let mounting = match options.mounting {
        Some(m) => m,
        None => match mounting_from_tf(&d.statics, &frame) {
            Some(m) => m,
            None => {
                warnings.push(format!(
                    "no /tf_static transform for the laser frame {frame:?}: assuming the laser at the robot's centre, facing forward (set --laser-offset, --laser-yaw, --laser-upside-down)"
                ));
                Mounting::default()
            }
        },
    };
    let rear_sonar: Vec<(f64, Series<f64>)> = std::mem::take(&mut d.sonar)
        .into_iter()
        .filter_map(|(n, readings)| {
            Some((rear_transducer_yaw(n, &d.statics)?, Series::new(readings)))
        })
        .collect();
    let commands = Series::new(std::mem::take(&mut d.commands));
    let max_age = msgs::nanos(options.max_command_age);
    let stepped = steps_of(&d, &mounting, &rear_sonar, &commands, max_age);
    // The rear ring when there is one, else the scanner's beams behind, else nothing.
    let rear = if !rear_sonar.is_empty() {
        RearSource::Sonar
    } else if stepped.any_rear_beams {
        RearSource::RearBeams
    } else {
        warnings
            .push("ROR is unavailable: no rear sonar and no laser beams beyond ±90°".to_string());
        RearSource::Unavailable
    };
    if stepped.without_command > 0 {
        warnings.push(format!(
            "{} of {} scans had no command on {} at most {} s old and were skipped",
            stepped.without_command,
            d.scans.len(),
            options.cmd_topic,
            options.max_command_age
        ));
    }
    let ReadingCounts { invalid, no_return } = stepped.readings;
    if invalid > 0 {
        warnings.push(format!(
            "{invalid} laser readings were NaN or below range_min and were left out"
        ));
    }
    if stepped.steps.is_empty() {
        return Err(TraceError::NoSteps(format!(
            "no scan on {} had a command on {} at most {} s old ({} commands)",
            options.scan_topic,
            options.cmd_topic,
            options.max_command_age,
            commands.stamps.len()
        )));
    }
    let first = d.scans[0].0;
    let events = std::mem::take(&mut d.events)
        .into_iter()
        .map(|(t, json)| TraceEvent {
            time: seconds_since(first, t),
            json,
        })
        .collect();
    let topics = topics
        .into_iter()
        .zip(d.counts)
        .map(|((name, message_type, _), messages)| TopicSummary {
            name,
            message_type,
            messages,
        })
        .collect();
    Ok(Trace {
        container,
        steps: stepped.steps,
        events,
        topics,
        mounting,
        rear,
        map: d.map,
        truncated: truncated.is_some(),
        invalid_readings: invalid,
        no_return_readings: no_return,
        warnings,
    })
}

/// The yaw of sonar transducer `n` (frame `sonar_N`) if it faces the rear ring — sits behind
/// the centre —, its pose from `/tf_static` or else the Pioneer layout.
pub(crate) fn rear_transducer_yaw(n: usize, statics: &[TransformIn]) -> Option<f64> {
    let pose = statics
        .iter()
        .find(|t| t.child == format!("sonar_{n}"))
        .map(|t| t.pose)
        .or_else(|| {
            SonarConfig::default().transducers.get(n).map(|t| Pose2 {
                x: t.offset[0],
                y: t.offset[1],
                yaw: t.yaw,
            })
        })?;
    (pose.x < 0.0).then_some(pose.yaw)
}

/// The transducer number of a sonar frame `sonar_N`.
pub(crate) fn sonar_number(frame: &str) -> Option<usize> {
    frame.strip_prefix("sonar_").and_then(|n| n.parse().ok())
}

/// A recorded grid as a map (`None` for a grid that no map can be: empty, or not a
/// positive finite resolution).
fn grid_to_map(g: msgs::GridIn) -> Option<world::OccupancyMap> {
    let usable = g.width > 0
        && g.height > 0
        && g.width <= world::mapfile::MAX_SIDE
        && g.height <= world::mapfile::MAX_SIDE
        && g.resolution.is_finite()
        && g.resolution > 0.0;
    if !usable {
        return None;
    }
    let mut map = world::OccupancyMap::from_occupancy(
        g.width,
        g.height,
        g.resolution,
        [g.origin.x, g.origin.y, g.origin.yaw],
        &vec![false; g.width * g.height],
    );
    map.data = g.data;
    Some(map)
}

/// The laser frame's pose in the robot, composed along `/tf_static` up to the base frame.
pub(crate) fn mounting_from_tf(statics: &[TransformIn], frame: &str) -> Option<Mounting> {
    const BASES: [&str; 2] = ["base_link", "base_footprint"];
    if BASES.contains(&frame) {
        return Some(Mounting::default());
    }
    let mut child = frame;
    let mut m = Mounting::default();
    for _ in 0..statics.len() {
        let t = statics.iter().find(|t| t.child == child)?;
        // Express the child's mounting in the parent: p_parent = t ∘ p_child.
        let (s, c) = t.pose.yaw.sin_cos();
        let flip = if t.flipped { -1.0 } else { 1.0 };
        let [x, y] = m.offset;
        let y = flip * y;
        m = Mounting {
            offset: [t.pose.x + c * x - s * y, t.pose.y + s * x + c * y],
            yaw: t.pose.yaw + flip * m.yaw,
            upside_down: m.upside_down != t.flipped,
        };
        if BASES.contains(&t.parent.as_str()) {
            return Some(m);
        }
        child = &t.parent;
    }
    None
}

/// LaserScan angles are `float32`: a beam meant to be at 0° or ±90° lands up to about
/// 2e-7 rad off (more after 180 increments), which would move it out of its sector.
const F32_ANGLE_SNAP: f64 = 1e-6;

/// Beam directions in the robot frame, before the offset is applied; angles within
/// [`F32_ANGLE_SNAP`] of a multiple of 90° are put exactly there.
fn beam_angles<'a>(scan: &'a LaserScanIn, m: &'a Mounting) -> impl Iterator<Item = f64> + 'a {
    let flip = if m.upside_down { -1.0 } else { 1.0 };
    (0..scan.ranges.len()).map(move |i| {
        let a =
            robot::wrap_angle(m.yaw + flip * (scan.angle_min + i as f64 * scan.angle_increment));
        let quarter = (a / FRAC_PI_2).round();
        if (a - quarter * FRAC_PI_2).abs() < F32_ANGLE_SNAP {
            quarter * FRAC_PI_2
        } else {
            a
        }
    })
}

/// Readings that were not plain ranges.
#[derive(Debug, Default, Clone, Copy)]
pub(crate) struct ReadingCounts {
    /// NaN or below `range_min`: dropped.
    invalid: usize,
    /// Infinite or beyond `range_max`: read as the maximum range.
    no_return: usize,
}

/// The scan's readings in the robot frame, sorted by angle: the front (±90°) and, when the
/// scanner has beams behind, the rear.
pub(crate) fn to_robot_frame(
    scan: &LaserScanIn,
    m: &Mounting,
    counts: &mut ReadingCounts,
) -> (Scan, Option<Scan>) {
    let max = scan.range_max;
    let mut front = Vec::with_capacity(scan.ranges.len());
    let mut rear = Vec::new();
    for (angle, &r) in beam_angles(scan, m).zip(&scan.ranges) {
        let r = f64::from(r);
        if r.is_nan() || r < scan.range_min {
            counts.invalid += 1;
            continue;
        }
        if r > max {
            counts.no_return += 1;
        }
        let r = r.min(max);
        let (s, c) = angle.sin_cos();
        let (x, y) = (m.offset[0] + r * c, m.offset[1] + r * s);
        let reading = if m.offset == [0.0, 0.0] {
            Reading { angle, range: r }
        } else {
            Reading {
                angle: y.atan2(x),
                range: x.hypot(y),
            }
        };
        if reading.angle.abs() <= FRAC_PI_2 + 1e-9 {
            front.push(reading);
        } else {
            rear.push(reading);
        }
    }
    let by_angle = |a: &Reading, b: &Reading| a.angle.total_cmp(&b.angle);
    front.sort_by(by_angle);
    rear.sort_by(by_angle);
    let front = Scan {
        readings: front,
        max_range: max,
    };
    let rear = (!rear.is_empty()).then_some(Scan {
        readings: rear,
        max_range: max,
    });
    (front, rear)
}

impl fmt::Display for RearSource {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            RearSource::Sonar => "rear sonar ring",
            RearSource::RearBeams => "laser beams beyond ±90°",
            RearSource::Unavailable => "unavailable (ROR off)",
        })
    }
}
