//! ROS 1 serialisation of the message types bfuse reads and writes, and its conversion to
//! and from CDR (ROS 2's), so the rest of bfuse handles one encoding whatever the wire.
//!
//! ROS 1 lays fields out packed, little-endian, no alignment; strings and sequences carry a
//! `u32` length (a string's without a NUL); `std_msgs/Header` starts with a `seq` that ROS 2
//! dropped. One layout table per type drives both directions, so they cannot disagree.

use crate::cdr::{CdrReader, CdrWriter};

/// Why a message could not be converted.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("a {type_name} message: {reason}")]
pub struct Ros1Error {
    /// The ROS 1 type, e.g. `sensor_msgs/LaserScan`.
    pub type_name: String,
    /// What was wrong.
    pub reason: String,
}

/// The types bfuse converts, by ROS 1 name.
pub const TYPES: [&str; 11] = [
    "nav_msgs/OccupancyGrid",
    "sensor_msgs/LaserScan",
    "sensor_msgs/Range",
    "nav_msgs/Odometry",
    "geometry_msgs/Twist",
    "geometry_msgs/TwistStamped",
    "tf2_msgs/TFMessage",
    "rosgraph_msgs/Clock",
    "std_msgs/Bool",
    "std_msgs/String",
    "tf/tfMessage",
];

/// The ROS 2 spelling of a ROS 1 type name: `sensor_msgs/LaserScan` → `sensor_msgs/msg/LaserScan`
/// (`tf/tfMessage`, the old name of the same layout, becomes `tf2_msgs/msg/TFMessage`).
pub fn ros2_type_name(ros1: &str) -> String {
    if ros1 == "tf/tfMessage" {
        return "tf2_msgs/msg/TFMessage".to_string();
    }
    match ros1.split_once('/') {
        Some((package, name)) if !name.contains('/') => format!("{package}/msg/{name}"),
        _ => ros1.to_string(),
    }
}

/// Whether bfuse converts messages of this ROS 1 type.
pub fn converts(ros1: &str) -> bool {
    layout(ros1).is_some()
}

/// A ROS 1 message as CDR.
pub fn to_cdr(ros1: &str, data: &[u8]) -> Result<Vec<u8>, Ros1Error> {
    let fail = |reason: String| Ros1Error {
        type_name: ros1.to_string(),
        reason,
    };
    let layout = layout(ros1).ok_or_else(|| fail("not a type bfuse converts".into()))?;
    let mut from = Cursor::new(data);
    let mut to = CdrWriter::new();
    transcode(layout, &mut from, &mut to).map_err(fail)?;
    if from.left() > 0 {
        return Err(fail(format!("{} bytes left over", from.left())));
    }
    Ok(to.finish())
}

/// A CDR message as ROS 1 (the header's `seq`, which CDR lacks, is 0).
pub fn from_cdr(ros1: &str, cdr: &[u8]) -> Result<Vec<u8>, Ros1Error> {
    let fail = |reason: String| Ros1Error {
        type_name: ros1.to_string(),
        reason,
    };
    let layout = layout(ros1).ok_or_else(|| fail("not a type bfuse converts".into()))?;
    let mut from = CdrReader::new(cdr).map_err(|e| fail(e.to_string()))?;
    let mut to = Ros1Writer::default();
    transcode(layout, &mut from, &mut to).map_err(fail)?;
    Ok(to.buf)
}

/// The layout of a type, by its ROS 1 name.
fn layout(ros1: &str) -> Option<&'static [Field]> {
    Some(match ros1 {
        "sensor_msgs/LaserScan" => &[Field::Header, Field::F32(7), Field::F32Seq, Field::F32Seq],
        "geometry_msgs/Twist" => &[Field::F64(6)],
        "geometry_msgs/TwistStamped" => &[Field::Header, Field::F64(6)],
        "sensor_msgs/Range" => &[Field::Header, Field::U8, Field::F32(4)],
        "nav_msgs/Odometry" => &[Field::Header, Field::Str, Field::F64(7 + 36 + 6 + 36)],
        "tf2_msgs/TFMessage" | "tf/tfMessage" => {
            &[Field::Seq(&[Field::Header, Field::Str, Field::F64(7)])]
        }
        "rosgraph_msgs/Clock" => &[Field::Time],
        "nav_msgs/OccupancyGrid" => &[
            Field::Header,
            Field::Time,
            Field::F32(1),
            Field::U32(2),
            Field::F64(7),
            Field::ByteSeq,
        ],
        "std_msgs/Bool" => &[Field::U8],
        "std_msgs/String" => &[Field::Str],
        _ => return None,
    })
}

/// A field of a message layout.
enum Field {
    /// std_msgs/Header: ROS 1 `seq, stamp, frame_id`; ROS 2 `stamp, frame_id`.
    Header,
    /// A time: seconds and nanoseconds, 32 bits each.
    Time,
    /// `n` float32.
    F32(usize),
    /// `n` float64.
    F64(usize),
    /// A uint8 (or bool).
    U8,
    /// `n` uint32.
    U32(usize),
    /// A string.
    Str,
    /// A float32[].
    F32Seq,
    /// A uint8[] or int8[].
    ByteSeq,
    /// A sequence of a nested layout.
    Seq(&'static [Field]),
}

/// Where fields are read from: ROS 1 bytes or CDR.
trait Source {
    /// Skips the header's `seq` where the encoding has one.
    fn seq(&mut self) -> Result<(), String>;
    fn u8(&mut self) -> Result<u8, String>;
    fn u32(&mut self) -> Result<u32, String>;
    fn f32(&mut self) -> Result<f32, String>;
    fn f64(&mut self) -> Result<f64, String>;
    fn string(&mut self) -> Result<String, String>;
    /// A count of elements of at least `size` bytes each.
    fn count(&mut self, size: usize) -> Result<usize, String>;
}

/// Where fields are written to.
trait Sink {
    /// Writes a header's `seq` where the encoding has one.
    fn seq(&mut self);
    fn u8(&mut self, v: u8);
    fn u32(&mut self, v: u32);
    fn f32(&mut self, v: f32);
    fn f64(&mut self, v: f64);
    fn string(&mut self, s: &str);
    fn count(&mut self, n: usize);
}

fn transcode(layout: &[Field], from: &mut impl Source, to: &mut impl Sink) -> Result<(), String> {
    for f in layout {
        match f {
            Field::Header => {
                from.seq()?;
                to.seq();
                transcode(&[Field::Time, Field::Str], from, to)?;
            }
            Field::Time => {
                to.u32(from.u32()?);
                to.u32(from.u32()?);
            }
            Field::F32(n) => {
                for _ in 0..*n {
                    to.f32(from.f32()?);
                }
            }
            Field::F64(n) => {
                for _ in 0..*n {
                    to.f64(from.f64()?);
                }
            }
            Field::U8 => to.u8(from.u8()?),
            Field::U32(n) => {
                for _ in 0..*n {
                    to.u32(from.u32()?);
                }
            }
            Field::ByteSeq => {
                let n = from.count(1)?;
                to.count(n);
                for _ in 0..n {
                    to.u8(from.u8()?);
                }
            }
            Field::Str => to.string(&from.string()?),
            Field::F32Seq => {
                let n = from.count(4)?;
                to.count(n);
                for _ in 0..n {
                    to.f32(from.f32()?);
                }
            }
            Field::Seq(inner) => {
                let n = from.count(1)?;
                to.count(n);
                for _ in 0..n {
                    transcode(inner, from, to)?;
                }
            }
        }
    }
    Ok(())
}

impl Source for Cursor<'_> {
    fn seq(&mut self) -> Result<(), String> {
        self.u32().map(drop)
    }
    fn u8(&mut self) -> Result<u8, String> {
        Cursor::u8(self)
    }
    fn u32(&mut self) -> Result<u32, String> {
        Cursor::u32(self)
    }
    fn f32(&mut self) -> Result<f32, String> {
        Cursor::f32(self)
    }
    fn f64(&mut self) -> Result<f64, String> {
        Cursor::f64(self)
    }
    fn string(&mut self) -> Result<String, String> {
        Cursor::string(self)
    }
    fn count(&mut self, size: usize) -> Result<usize, String> {
        Cursor::count(self, size)
    }
}

impl Source for CdrReader<'_> {
    fn seq(&mut self) -> Result<(), String> {
        Ok(())
    }
    fn u8(&mut self) -> Result<u8, String> {
        CdrReader::u8(self).map_err(|e| e.to_string())
    }
    fn u32(&mut self) -> Result<u32, String> {
        CdrReader::u32(self).map_err(|e| e.to_string())
    }
    fn f32(&mut self) -> Result<f32, String> {
        CdrReader::f32(self).map_err(|e| e.to_string())
    }
    fn f64(&mut self) -> Result<f64, String> {
        CdrReader::f64(self).map_err(|e| e.to_string())
    }
    fn string(&mut self) -> Result<String, String> {
        CdrReader::string(self).map_err(|e| e.to_string())
    }
    fn count(&mut self, size: usize) -> Result<usize, String> {
        CdrReader::len(self, size).map_err(|e| e.to_string())
    }
}

impl Sink for CdrWriter {
    fn seq(&mut self) {}
    fn u8(&mut self, v: u8) {
        CdrWriter::u8(self, v);
    }
    fn u32(&mut self, v: u32) {
        CdrWriter::u32(self, v);
    }
    fn f32(&mut self, v: f32) {
        CdrWriter::f32(self, v);
    }
    fn f64(&mut self, v: f64) {
        CdrWriter::f64(self, v);
    }
    fn string(&mut self, s: &str) {
        CdrWriter::string(self, s);
    }
    fn count(&mut self, n: usize) {
        CdrWriter::len(self, n);
    }
}

/// Builds one ROS 1 message.
#[derive(Default)]
struct Ros1Writer {
    buf: Vec<u8>,
}

impl Sink for Ros1Writer {
    fn seq(&mut self) {
        self.u32(0);
    }
    fn u8(&mut self, v: u8) {
        self.buf.push(v);
    }
    fn u32(&mut self, v: u32) {
        self.buf.extend_from_slice(&v.to_le_bytes());
    }
    fn f32(&mut self, v: f32) {
        self.buf.extend_from_slice(&v.to_le_bytes());
    }
    fn f64(&mut self, v: f64) {
        self.buf.extend_from_slice(&v.to_le_bytes());
    }
    fn string(&mut self, s: &str) {
        self.count(s.len());
        self.buf.extend_from_slice(s.as_bytes());
    }
    fn count(&mut self, n: usize) {
        self.u32(u32::try_from(n).expect("sequence shorter than 4 G elements"));
    }
}

/// A bounded reader of little-endian fields.
pub(crate) struct Cursor<'a> {
    data: &'a [u8],
    pos: usize,
}

impl<'a> Cursor<'a> {
    pub(crate) fn new(data: &'a [u8]) -> Cursor<'a> {
        Cursor { data, pos: 0 }
    }

    pub(crate) fn left(&self) -> usize {
        self.data.len() - self.pos
    }

    pub(crate) fn take(&mut self, n: usize) -> Result<&'a [u8], String> {
        if n > self.left() {
            return Err(format!(
                "{n} bytes needed at offset {}, {} left",
                self.pos,
                self.left()
            ));
        }
        let out = &self.data[self.pos..self.pos + n];
        self.pos += n;
        Ok(out)
    }

    pub(crate) fn u32(&mut self) -> Result<u32, String> {
        let b = self.take(4)?;
        Ok(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    }

    pub(crate) fn f32(&mut self) -> Result<f32, String> {
        Ok(f32::from_bits(self.u32()?))
    }

    pub(crate) fn f64(&mut self) -> Result<f64, String> {
        let b = self.take(8)?;
        Ok(f64::from_le_bytes(b.try_into().map_err(|_| "8 bytes")?))
    }

    pub(crate) fn u8(&mut self) -> Result<u8, String> {
        Ok(self.take(1)?[0])
    }

    /// A length-prefixed block (a record's header or data, a string).
    pub(crate) fn block(&mut self) -> Result<&'a [u8], String> {
        let n = self.u32()? as usize;
        self.take(n)
    }

    pub(crate) fn string(&mut self) -> Result<String, String> {
        String::from_utf8(self.block()?.to_vec()).map_err(|_| "a string that is not UTF-8".into())
    }

    /// A count of elements that each take at least `size` bytes: never more than fit.
    pub(crate) fn count(&mut self, size: usize) -> Result<usize, String> {
        let n = self.u32()? as usize;
        if n.saturating_mul(size.max(1)) > self.left() {
            return Err(format!("{n} elements do not fit in {} bytes", self.left()));
        }
        Ok(n)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn type_names_gain_msg_in_ros2() {
        assert_eq!(
            ros2_type_name("sensor_msgs/LaserScan"),
            "sensor_msgs/msg/LaserScan"
        );
        assert_eq!(ros2_type_name("tf/tfMessage"), "tf2_msgs/msg/TFMessage");
        assert_eq!(ros2_type_name("odd"), "odd");
    }

    #[test]
    fn a_twist_is_six_packed_doubles() {
        let ros1: Vec<u8> = (1..=6).flat_map(|i| f64::from(i).to_le_bytes()).collect();
        let cdr = to_cdr("geometry_msgs/Twist", &ros1).unwrap();
        // CDR: the 4-byte header, then the doubles aligned to 8 from its end.
        assert_eq!(cdr.len(), 4 + 48);
        assert_eq!(from_cdr("geometry_msgs/Twist", &cdr).unwrap(), ros1);
    }

    #[test]
    fn unknown_types_and_short_messages_are_refused() {
        assert!(to_cdr("sensor_msgs/Image", &[]).is_err());
        assert!(to_cdr("geometry_msgs/Twist", &[0; 47]).is_err());
        assert!(to_cdr("geometry_msgs/Twist", &[0; 49]).is_err());
        assert!(from_cdr("std_msgs/Bool", &[0, 1]).is_err());
    }

    /// A LaserScan as ROS 1 lays it out.
    fn laser_scan(stamp: (u32, u32), frame: &str, floats: [f32; 7], ranges: &[f32]) -> Vec<u8> {
        let mut w = Ros1Writer::default();
        w.u32(7);
        w.u32(stamp.0);
        w.u32(stamp.1);
        w.string(frame);
        floats.iter().for_each(|&f| w.f32(f));
        w.count(ranges.len());
        ranges.iter().for_each(|&r| w.f32(r));
        w.count(0);
        w.buf
    }

    proptest! {
        /// ROS 1 → CDR → ROS 1 gives the same bytes, except the header's seq (CDR has none).
        #[test]
        fn a_scan_survives_the_round_trip(
            sec in any::<u32>(), nsec in any::<u32>(), frame in "[a-z_/]{0,12}",
            floats in any::<[f32; 7]>(), ranges in proptest::collection::vec(any::<f32>(), 0..50),
        ) {
            let ros1 = laser_scan((sec, nsec), &frame, floats, &ranges);
            let cdr = to_cdr("sensor_msgs/LaserScan", &ros1).unwrap();
            let back = from_cdr("sensor_msgs/LaserScan", &cdr).unwrap();
            prop_assert_eq!(&back[..4], &[0, 0, 0, 0]);
            prop_assert_eq!(&back[4..], &ros1[4..]);
        }

        /// Arbitrary bytes are converted or refused, never a panic; what converts comes back.
        #[test]
        fn arbitrary_bytes_never_panic(data in proptest::collection::vec(any::<u8>(), 0..200)) {
            for t in TYPES {
                let _ = from_cdr(t, &data);
                if let Ok(cdr) = to_cdr(t, &data) {
                    // CDR has no seq: CDR → ROS 1 → CDR is exact.
                    let back = from_cdr(t, &cdr).unwrap();
                    prop_assert_eq!(to_cdr(t, &back).unwrap(), cdr);
                }
            }
        }
    }
}
