//! The ROS 2 messages of a trace: their `ros2msg` schema texts (embedded in every MCAP file so
//! that any reader can decode it without a ROS install) and their CDR encoding and decoding.
//!
//! Only the fields bfuse reads are decoded; writing always produces complete messages.

use crate::cdr::{CdrError, CdrReader, CdrWriter};

/// Separates a schema's dependencies in a `ros2msg` text.
const SEPARATOR: &str =
    "================================================================================\n";

const TIME: &str = "int32 sec\nuint32 nanosec\n";
const HEADER: &str = "builtin_interfaces/Time stamp\nstring frame_id\n";
const VECTOR3: &str = "float64 x\nfloat64 y\nfloat64 z\n";
const POINT: &str = "float64 x\nfloat64 y\nfloat64 z\n";
const QUATERNION: &str = "float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n";
const POSE: &str = "Point position\nQuaternion orientation\n";
const TWIST: &str = "Vector3  linear\nVector3  angular\n";
const COLOR: &str = "float32 r\nfloat32 g\nfloat32 b\nfloat32 a\n";

/// A message type bfuse writes: its full name and its schema text.
#[derive(Debug, Clone, Copy)]
pub(crate) struct MessageType {
    pub name: &'static str,
    definition: &'static str,
    dependencies: &'static [(&'static str, &'static str)],
}

impl MessageType {
    /// The `ros2msg` text: the definition, then each dependency under a `MSG:` line.
    pub(crate) fn schema_text(&self) -> String {
        let mut text = self.definition.to_string();
        for (name, body) in self.dependencies {
            text.push_str(SEPARATOR);
            text.push_str(&format!("MSG: {name}\n{body}"));
        }
        text
    }
}

pub(crate) const LASER_SCAN: MessageType = MessageType {
    name: "sensor_msgs/msg/LaserScan",
    definition: "std_msgs/Header header\nfloat32 angle_min\nfloat32 angle_max\n\
                 float32 angle_increment\nfloat32 time_increment\nfloat32 scan_time\n\
                 float32 range_min\nfloat32 range_max\nfloat32[] ranges\nfloat32[] intensities\n",
    dependencies: &[
        ("std_msgs/Header", HEADER),
        ("builtin_interfaces/Time", TIME),
    ],
};

pub(crate) const RANGE: MessageType = MessageType {
    name: "sensor_msgs/msg/Range",
    definition: "uint8 ULTRASOUND=0\nuint8 INFRARED=1\nstd_msgs/Header header\n\
                 uint8 radiation_type\nfloat32 field_of_view\nfloat32 min_range\n\
                 float32 max_range\nfloat32 range\n",
    dependencies: &[
        ("std_msgs/Header", HEADER),
        ("builtin_interfaces/Time", TIME),
    ],
};

pub(crate) const TWIST_MSG: MessageType = MessageType {
    name: "geometry_msgs/msg/Twist",
    definition: TWIST,
    dependencies: &[("geometry_msgs/Vector3", VECTOR3)],
};

pub(crate) const TWIST_STAMPED: MessageType = MessageType {
    name: "geometry_msgs/msg/TwistStamped",
    definition: "std_msgs/Header header\nTwist twist\n",
    dependencies: &[
        ("std_msgs/Header", HEADER),
        ("builtin_interfaces/Time", TIME),
        ("geometry_msgs/Twist", TWIST),
        ("geometry_msgs/Vector3", VECTOR3),
    ],
};

pub(crate) const ODOMETRY: MessageType = MessageType {
    name: "nav_msgs/msg/Odometry",
    definition: "std_msgs/Header header\nstring child_frame_id\n\
                 geometry_msgs/PoseWithCovariance pose\ngeometry_msgs/TwistWithCovariance twist\n",
    dependencies: &[
        ("std_msgs/Header", HEADER),
        ("builtin_interfaces/Time", TIME),
        (
            "geometry_msgs/PoseWithCovariance",
            "Pose pose\nfloat64[36] covariance\n",
        ),
        ("geometry_msgs/Pose", POSE),
        ("geometry_msgs/Point", POINT),
        ("geometry_msgs/Quaternion", QUATERNION),
        (
            "geometry_msgs/TwistWithCovariance",
            "Twist twist\nfloat64[36] covariance\n",
        ),
        ("geometry_msgs/Twist", TWIST),
        ("geometry_msgs/Vector3", VECTOR3),
    ],
};

pub(crate) const TF_MESSAGE: MessageType = MessageType {
    name: "tf2_msgs/msg/TFMessage",
    definition: "geometry_msgs/TransformStamped[] transforms\n",
    dependencies: &[
        (
            "geometry_msgs/TransformStamped",
            "std_msgs/Header header\nstring child_frame_id\nTransform transform\n",
        ),
        ("std_msgs/Header", HEADER),
        ("builtin_interfaces/Time", TIME),
        (
            "geometry_msgs/Transform",
            "Vector3 translation\nQuaternion rotation\n",
        ),
        ("geometry_msgs/Vector3", VECTOR3),
        ("geometry_msgs/Quaternion", QUATERNION),
    ],
};

pub(crate) const CLOCK: MessageType = MessageType {
    name: "rosgraph_msgs/msg/Clock",
    definition: "builtin_interfaces/Time clock\n",
    dependencies: &[("builtin_interfaces/Time", TIME)],
};

pub(crate) const OCCUPANCY_GRID: MessageType = MessageType {
    name: "nav_msgs/msg/OccupancyGrid",
    definition: "std_msgs/Header header\nMapMetaData info\nint8[] data\n",
    dependencies: &[
        ("std_msgs/Header", HEADER),
        ("builtin_interfaces/Time", TIME),
        (
            "nav_msgs/MapMetaData",
            "builtin_interfaces/Time map_load_time\nfloat32 resolution\nuint32 width\n\
             uint32 height\ngeometry_msgs/Pose origin\n",
        ),
        ("geometry_msgs/Pose", POSE),
        ("geometry_msgs/Point", POINT),
        ("geometry_msgs/Quaternion", QUATERNION),
    ],
};

pub(crate) const STRING: MessageType = MessageType {
    name: "std_msgs/msg/String",
    definition: "string data\n",
    dependencies: &[],
};

pub(crate) const MARKER_ARRAY: MessageType = MessageType {
    name: "visualization_msgs/msg/MarkerArray",
    definition: "Marker[] markers\n",
    dependencies: &[
        (
            "visualization_msgs/Marker",
            "int32 ARROW=0\nint32 CUBE=1\nint32 SPHERE=2\nint32 CYLINDER=3\n\
             int32 LINE_STRIP=4\nint32 LINE_LIST=5\nint32 CUBE_LIST=6\nint32 SPHERE_LIST=7\n\
             int32 POINTS=8\nint32 TEXT_VIEW_FACING=9\nint32 MESH_RESOURCE=10\n\
             int32 TRIANGLE_LIST=11\nint32 ADD=0\nint32 MODIFY=0\nint32 DELETE=2\n\
             int32 DELETEALL=3\nstd_msgs/Header header\nstring ns\nint32 id\nint32 type\n\
             int32 action\ngeometry_msgs/Pose pose\ngeometry_msgs/Vector3 scale\n\
             std_msgs/ColorRGBA color\nbuiltin_interfaces/Duration lifetime\nbool frame_locked\n\
             geometry_msgs/Point[] points\nstd_msgs/ColorRGBA[] colors\n\
             string texture_resource\nsensor_msgs/CompressedImage texture\n\
             UVCoordinate[] uv_coordinates\nstring text\nstring mesh_resource\n\
             MeshFile mesh_file\nbool mesh_use_embedded_materials\n",
        ),
        ("std_msgs/Header", HEADER),
        ("builtin_interfaces/Time", TIME),
        ("geometry_msgs/Pose", POSE),
        ("geometry_msgs/Point", POINT),
        ("geometry_msgs/Quaternion", QUATERNION),
        ("geometry_msgs/Vector3", VECTOR3),
        ("std_msgs/ColorRGBA", COLOR),
        ("builtin_interfaces/Duration", TIME),
        (
            "sensor_msgs/CompressedImage",
            "std_msgs/Header header\nstring format\nuint8[] data\n",
        ),
        ("visualization_msgs/UVCoordinate", "float32 u\nfloat32 v\n"),
        (
            "visualization_msgs/MeshFile",
            "string filename\nuint8[] data\n",
        ),
    ],
};

/// Every type bfuse writes.
pub(crate) const WRITTEN: [MessageType; 10] = [
    LASER_SCAN,
    RANGE,
    TWIST_MSG,
    TWIST_STAMPED,
    ODOMETRY,
    TF_MESSAGE,
    CLOCK,
    OCCUPANCY_GRID,
    STRING,
    MARKER_ARRAY,
];

/// A planar pose as ROS carries it: position and a yaw quaternion.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct Pose2 {
    pub x: f64,
    pub y: f64,
    pub yaw: f64,
}

/// A timestamp in nanoseconds since the trace's epoch.
pub(crate) type Nanos = u64;

/// Nanoseconds from seconds, saturating at the type's ends.
pub(crate) fn nanos(seconds: f64) -> Nanos {
    (seconds * 1e9).round().clamp(0.0, u64::MAX as f64) as Nanos
}

fn write_time(w: &mut CdrWriter, t: Nanos) {
    w.i32(i32::try_from(t / 1_000_000_000).unwrap_or(i32::MAX));
    w.u32((t % 1_000_000_000) as u32);
}

fn write_header(w: &mut CdrWriter, t: Nanos, frame: &str) {
    write_time(w, t);
    w.string(frame);
}

fn write_pose(w: &mut CdrWriter, p: Pose2) {
    for v in [p.x, p.y, 0.0] {
        w.f64(v);
    }
    write_yaw(w, p.yaw);
}

fn write_yaw(w: &mut CdrWriter, yaw: f64) {
    let (s, c) = (yaw / 2.0).sin_cos();
    for v in [0.0, 0.0, s, c] {
        w.f64(v);
    }
}

fn write_vector3(w: &mut CdrWriter, v: [f64; 3]) {
    for x in v {
        w.f64(x);
    }
}

fn write_twist(w: &mut CdrWriter, v: f64, omega: f64) {
    write_vector3(w, [v, 0.0, 0.0]);
    write_vector3(w, [0.0, 0.0, omega]);
}

/// A laser scan whose beams are evenly spaced from `angle_min`.
pub(crate) struct LaserScanOut<'a> {
    pub stamp: Nanos,
    pub frame: &'a str,
    pub angle_min: f64,
    pub angle_increment: f64,
    pub range_max: f64,
    pub scan_time: f64,
    pub ranges: &'a [f64],
}

pub(crate) fn encode_laser_scan(s: &LaserScanOut) -> Vec<u8> {
    let mut w = CdrWriter::new();
    write_header(&mut w, s.stamp, s.frame);
    let n = s.ranges.len().max(1) - 1;
    w.f32(s.angle_min as f32);
    w.f32((s.angle_min + n as f64 * s.angle_increment) as f32);
    w.f32(s.angle_increment as f32);
    w.f32(0.0);
    w.f32(s.scan_time as f32);
    w.f32(0.0);
    w.f32(s.range_max as f32);
    w.len(s.ranges.len());
    for &r in s.ranges {
        w.f32(r as f32);
    }
    w.len(0);
    w.finish()
}

pub(crate) fn encode_range(stamp: Nanos, frame: &str, fov: f64, max: f64, range: f64) -> Vec<u8> {
    let mut w = CdrWriter::new();
    write_header(&mut w, stamp, frame);
    w.u8(0);
    w.f32(fov as f32);
    w.f32(0.0);
    w.f32(max as f32);
    w.f32(range as f32);
    w.finish()
}

pub(crate) fn encode_twist(v: f64, omega: f64) -> Vec<u8> {
    let mut w = CdrWriter::new();
    write_twist(&mut w, v, omega);
    w.finish()
}

pub(crate) fn encode_odometry(
    stamp: Nanos,
    frame: &str,
    child: &str,
    pose: Pose2,
    v: f64,
    omega: f64,
) -> Vec<u8> {
    let mut w = CdrWriter::new();
    write_header(&mut w, stamp, frame);
    w.string(child);
    write_pose(&mut w, pose);
    for _ in 0..36 {
        w.f64(0.0);
    }
    write_twist(&mut w, v, omega);
    for _ in 0..36 {
        w.f64(0.0);
    }
    w.finish()
}

/// One transform: `child` in `parent`'s frame.
pub(crate) struct TransformOut<'a> {
    pub parent: &'a str,
    pub child: &'a str,
    pub pose: Pose2,
}

pub(crate) fn encode_tf(stamp: Nanos, transforms: &[TransformOut]) -> Vec<u8> {
    let mut w = CdrWriter::new();
    w.len(transforms.len());
    for t in transforms {
        write_header(&mut w, stamp, t.parent);
        w.string(t.child);
        write_vector3(&mut w, [t.pose.x, t.pose.y, 0.0]);
        write_yaw(&mut w, t.pose.yaw);
    }
    w.finish()
}

pub(crate) fn encode_clock(stamp: Nanos) -> Vec<u8> {
    let mut w = CdrWriter::new();
    write_time(&mut w, stamp);
    w.finish()
}

/// An occupancy grid in ROS order: row-major from the lower-left cell, −1 unknown, 0..=100.
pub(crate) struct GridOut<'a> {
    pub resolution: f64,
    pub width: usize,
    pub height: usize,
    pub origin: Pose2,
    pub data: &'a [i8],
}

pub(crate) fn encode_occupancy_grid(stamp: Nanos, g: &GridOut) -> Vec<u8> {
    let mut w = CdrWriter::new();
    write_header(&mut w, stamp, "map");
    write_time(&mut w, stamp);
    w.f32(g.resolution as f32);
    w.len(g.width);
    w.len(g.height);
    write_pose(&mut w, g.origin);
    let bytes: Vec<u8> = g.data.iter().map(|&v| v as u8).collect();
    w.bytes(&bytes);
    w.finish()
}

pub(crate) fn encode_string(text: &str) -> Vec<u8> {
    let mut w = CdrWriter::new();
    w.string(text);
    w.finish()
}

/// An arrow from the robot along a unit vector (robot frame), or a deletion when `None`.
pub(crate) struct ArrowOut<'a> {
    pub ns: &'a str,
    pub id: i32,
    pub vector: Option<[f64; 2]>,
    pub colour: [f32; 4],
}

pub(crate) fn encode_arrows(stamp: Nanos, frame: &str, arrows: &[ArrowOut]) -> Vec<u8> {
    const ARROW: i32 = 0;
    const ADD: i32 = 0;
    const DELETE: i32 = 2;
    let mut w = CdrWriter::new();
    w.len(arrows.len());
    for a in arrows {
        write_header(&mut w, stamp, frame);
        w.string(a.ns);
        w.i32(a.id);
        w.i32(ARROW);
        w.i32(if a.vector.is_some() { ADD } else { DELETE });
        let [x, y] = a.vector.unwrap_or([1.0, 0.0]);
        write_pose(&mut w, Pose2::default());
        write_vector3(&mut w, [0.05, 0.1, 0.1]);
        for c in a.colour {
            w.f32(c);
        }
        write_time(&mut w, 0);
        w.bool(true);
        // Arrow from the robot's centre to one metre along the vector.
        w.len(2);
        write_vector3(&mut w, [0.0, 0.0, 0.0]);
        write_vector3(&mut w, [x, y, 0.0]);
        w.len(0);
        w.string("");
        write_header(&mut w, 0, "");
        w.string("");
        w.bytes(&[]);
        w.len(0);
        w.string("");
        w.string("");
        w.string("");
        w.bytes(&[]);
        w.bool(false);
    }
    w.finish()
}

/// A decoded header.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct HeaderIn {
    pub stamp: Nanos,
    pub frame: String,
}

fn read_time(r: &mut CdrReader) -> Result<Nanos, CdrError> {
    let sec = r.i32()?;
    let nsec = r.u32()?;
    Ok((sec.max(0) as u64) * 1_000_000_000 + u64::from(nsec.min(999_999_999)))
}

fn read_header(r: &mut CdrReader) -> Result<HeaderIn, CdrError> {
    Ok(HeaderIn {
        stamp: read_time(r)?,
        frame: r.string()?,
    })
}

fn read_vector3(r: &mut CdrReader) -> Result<[f64; 3], CdrError> {
    Ok([r.f64()?, r.f64()?, r.f64()?])
}

/// Position and the yaw of a quaternion (rotation about z; roll and pitch ignored).
fn read_pose(r: &mut CdrReader) -> Result<Pose2, CdrError> {
    let [x, y, _] = read_vector3(r)?;
    let yaw = read_yaw(r)?;
    Ok(Pose2 { x, y, yaw })
}

fn read_yaw(r: &mut CdrReader) -> Result<f64, CdrError> {
    let (qx, qy, qz, qw) = (r.f64()?, r.f64()?, r.f64()?, r.f64()?);
    Ok((2.0 * (qw * qz + qx * qy)).atan2(1.0 - 2.0 * (qy * qy + qz * qz)))
}

/// The fields of a LaserScan that bfuse uses.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct LaserScanIn {
    pub header: HeaderIn,
    pub angle_min: f64,
    pub angle_increment: f64,
    pub range_min: f64,
    pub range_max: f64,
    pub ranges: Vec<f32>,
}

pub(crate) fn decode_laser_scan(data: &[u8]) -> Result<LaserScanIn, CdrError> {
    let mut r = CdrReader::new(data)?;
    let header = read_header(&mut r)?;
    let angle_min = f64::from(r.f32()?);
    let _angle_max = r.f32()?;
    let angle_increment = f64::from(r.f32()?);
    let _time_increment = r.f32()?;
    let _scan_time = r.f32()?;
    let range_min = f64::from(r.f32()?);
    let range_max = f64::from(r.f32()?);
    let ranges = r.f32_seq()?;
    Ok(LaserScanIn {
        header,
        angle_min,
        angle_increment,
        range_min,
        range_max,
        ranges,
    })
}

/// The fields of a Range that bfuse uses.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct RangeIn {
    pub header: HeaderIn,
    pub max_range: f64,
    pub range: f64,
}

pub(crate) fn decode_range(data: &[u8]) -> Result<RangeIn, CdrError> {
    let mut r = CdrReader::new(data)?;
    let header = read_header(&mut r)?;
    let _radiation = r.u8()?;
    let _fov = r.f32()?;
    let _min = r.f32()?;
    let max_range = f64::from(r.f32()?);
    let range = f64::from(r.f32()?);
    Ok(RangeIn {
        header,
        max_range,
        range,
    })
}

/// Forward speed and turn rate of a Twist, with the stamp of a TwistStamped if it had one.
pub(crate) fn decode_twist(
    data: &[u8],
    stamped: bool,
) -> Result<(Option<Nanos>, f64, f64), CdrError> {
    let mut r = CdrReader::new(data)?;
    let stamp = if stamped {
        Some(read_header(&mut r)?.stamp)
    } else {
        None
    };
    let [v, _, _] = read_vector3(&mut r)?;
    let [_, _, omega] = read_vector3(&mut r)?;
    Ok((stamp, v, omega))
}

/// The header and pose of an Odometry.
pub(crate) fn decode_odometry(data: &[u8]) -> Result<(HeaderIn, Pose2), CdrError> {
    let mut r = CdrReader::new(data)?;
    let header = read_header(&mut r)?;
    let _child = r.string()?;
    let pose = read_pose(&mut r)?;
    Ok((header, pose))
}

/// A decoded transform.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct TransformIn {
    /// The header's stamp (0 when the sender left it unset).
    pub stamp: Nanos,
    pub parent: String,
    pub child: String,
    pub pose: Pose2,
    /// Whether the rotation turns the child upside down (its z axis points down).
    pub flipped: bool,
}

pub(crate) fn decode_tf(data: &[u8]) -> Result<Vec<TransformIn>, CdrError> {
    let mut r = CdrReader::new(data)?;
    let n = r.len(8)?;
    let mut out = Vec::with_capacity(n);
    for _ in 0..n {
        let header = read_header(&mut r)?;
        let child = r.string()?;
        let [x, y, _] = read_vector3(&mut r)?;
        let (qx, qy, qz, qw) = (r.f64()?, r.f64()?, r.f64()?, r.f64()?);
        // z axis of the child in the parent: third column of the rotation matrix.
        let zz = 1.0 - 2.0 * (qx * qx + qy * qy);
        // Upside down: yaw of the mirrored frame, read from the child's x axis.
        let xx = 1.0 - 2.0 * (qy * qy + qz * qz);
        let xy = 2.0 * (qx * qy + qw * qz);
        out.push(TransformIn {
            stamp: header.stamp,
            parent: header.frame,
            child,
            pose: Pose2 {
                x,
                y,
                yaw: xy.atan2(xx),
            },
            flipped: zz < 0.0,
        });
    }
    Ok(out)
}

pub(crate) fn decode_string(data: &[u8]) -> Result<String, CdrError> {
    CdrReader::new(data)?.string()
}

/// A decoded occupancy grid.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct GridIn {
    pub resolution: f64,
    pub width: usize,
    pub height: usize,
    pub origin: Pose2,
    pub data: Vec<i8>,
}

pub(crate) fn decode_occupancy_grid(data: &[u8]) -> Result<GridIn, CdrError> {
    let mut r = CdrReader::new(data)?;
    let _header = read_header(&mut r)?;
    let _load_time = read_time(&mut r)?;
    let resolution = f64::from(r.f32()?);
    let width = r.u32()? as usize;
    let height = r.u32()? as usize;
    let origin = read_pose(&mut r)?;
    let n = r.len(1)?;
    let cells: Vec<i8> = (0..n)
        .map(|_| r.u8().map(|b| b as i8))
        .collect::<Result<_, _>>()?;
    if width.checked_mul(height) != Some(n) {
        return Err(r.fail("data does not hold width × height cells"));
    }
    Ok(GridIn {
        resolution,
        width,
        height,
        origin,
        data: cells,
    })
}
