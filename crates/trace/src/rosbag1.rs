//! ROS 1 bags (format 2.0): records read in file order, chunks uncompressed, bz2 or lz4.
//!
//! A bag is `#ROSBAG V2.0\n` then records: a header (length-prefixed `name=value` fields,
//! `op` saying which record) and data. Chunks hold connection and message records; the
//! index at the end is not needed for reading in order, so a bag cut short (a recorder
//! killed) is read up to its last whole chunk. Messages of the types bfuse reads are turned
//! into CDR, the encoding of ROS 2, so that the rest of the reader is the same for every
//! container: ROS 1 lays fields out packed (no alignment) and its `Header` has a `seq`.

use crate::cdr::CdrWriter;

/// The magic line of a ROS 1 bag of format 2.0.
pub(crate) const MAGIC: &[u8] = b"#ROSBAG V2.0\n";

/// A connection: topic and type.
#[derive(Debug, Clone)]
pub(crate) struct Connection {
    pub(crate) topic: String,
    pub(crate) type_name: String,
}

/// One message: its connection id, receive time (ns) and data (CDR, or the ROS 1 bytes of a
/// type bfuse does not read).
#[derive(Debug, Clone)]
pub(crate) struct Message {
    pub(crate) connection: u32,
    pub(crate) time: u64,
    pub(crate) data: Vec<u8>,
}

/// What a bag held, and why reading stopped early, if it did.
#[derive(Debug, Default)]
pub(crate) struct Bag {
    pub(crate) connections: Vec<(u32, Connection)>,
    pub(crate) messages: Vec<Message>,
    pub(crate) truncated: Option<String>,
}

/// A bounded reader of little-endian fields.
struct Cursor<'a> {
    data: &'a [u8],
    pos: usize,
}

impl<'a> Cursor<'a> {
    fn new(data: &'a [u8]) -> Cursor<'a> {
        Cursor { data, pos: 0 }
    }

    fn left(&self) -> usize {
        self.data.len() - self.pos
    }

    fn take(&mut self, n: usize) -> Result<&'a [u8], String> {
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

    fn u32(&mut self) -> Result<u32, String> {
        let b = self.take(4)?;
        Ok(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    }

    fn f32(&mut self) -> Result<f32, String> {
        Ok(f32::from_bits(self.u32()?))
    }

    fn f64(&mut self) -> Result<f64, String> {
        let b = self.take(8)?;
        Ok(f64::from_le_bytes(b.try_into().map_err(|_| "8 bytes")?))
    }

    fn u8(&mut self) -> Result<u8, String> {
        Ok(self.take(1)?[0])
    }

    /// A length-prefixed block (a record's header or data, a string).
    fn block(&mut self) -> Result<&'a [u8], String> {
        let n = self.u32()? as usize;
        self.take(n)
    }

    fn string(&mut self) -> Result<String, String> {
        String::from_utf8(self.block()?.to_vec()).map_err(|_| "a string that is not UTF-8".into())
    }

    /// A count of elements that each take at least `size` bytes: never more than fit.
    fn count(&mut self, size: usize) -> Result<usize, String> {
        let n = self.u32()? as usize;
        if n.saturating_mul(size.max(1)) > self.left() {
            return Err(format!("{n} elements do not fit in {} bytes", self.left()));
        }
        Ok(n)
    }
}

/// A record's header fields.
fn fields(header: &[u8]) -> Result<Vec<(&str, &[u8])>, String> {
    let mut c = Cursor::new(header);
    let mut out = Vec::new();
    while c.left() > 0 {
        let field = c.block()?;
        let eq = field
            .iter()
            .position(|&b| b == b'=')
            .ok_or("a header field without '='")?;
        let name =
            std::str::from_utf8(&field[..eq]).map_err(|_| "a field name that is not UTF-8")?;
        out.push((name, &field[eq + 1..]));
    }
    Ok(out)
}

fn field<'a>(fields: &[(&str, &'a [u8])], name: &str) -> Result<&'a [u8], String> {
    fields
        .iter()
        .find(|f| f.0 == name)
        .map(|f| f.1)
        .ok_or_else(|| format!("a record without its {name} field"))
}

fn u32_field(fields: &[(&str, &[u8])], name: &str) -> Result<u32, String> {
    let v = field(fields, name)?;
    Ok(u32::from_le_bytes(
        v.try_into().map_err(|_| format!("{name}: not 4 bytes"))?,
    ))
}

const OP_MESSAGE: u8 = 0x02;
const OP_CHUNK: u8 = 0x05;
const OP_CONNECTION: u8 = 0x07;

/// The largest chunk a bag may unpack to, bytes: a corrupt size must not allocate more.
const MAX_CHUNK: usize = 1 << 30;

/// Reads a bag's records in file order. An error after the magic ends the read there, with
/// what came before it and the reason in `truncated`.
pub(crate) fn read(bytes: &[u8]) -> Bag {
    let mut bag = Bag::default();
    let mut c = Cursor::new(&bytes[MAGIC.len().min(bytes.len())..]);
    while c.left() > 0 {
        if let Err(e) = record(&mut c, &mut bag, true) {
            bag.truncated = Some(e);
            break;
        }
    }
    bag
}

/// One record; chunks are unpacked and their records read (`outer`: chunks allowed).
fn record(c: &mut Cursor, bag: &mut Bag, outer: bool) -> Result<(), String> {
    let header = fields(c.block()?)?;
    let data = c.block()?;
    let op = *field(&header, "op")?.first().ok_or("an empty op field")?;
    match op {
        OP_CONNECTION => {
            let id = u32_field(&header, "conn")?;
            let topic = String::from_utf8_lossy(field(&header, "topic")?).into_owned();
            let inner = fields(data)?;
            let type_name = String::from_utf8_lossy(field(&inner, "type")?).into_owned();
            if !bag.connections.iter().any(|(c, _)| *c == id) {
                bag.connections.push((id, Connection { topic, type_name }));
            }
        }
        OP_MESSAGE => {
            let connection = u32_field(&header, "conn")?;
            let time = field(&header, "time")?;
            let time: [u8; 8] = time.try_into().map_err(|_| "time: not 8 bytes")?;
            let (sec, nsec) = (
                u32::from_le_bytes([time[0], time[1], time[2], time[3]]),
                u32::from_le_bytes([time[4], time[5], time[6], time[7]]),
            );
            let type_name = bag
                .connections
                .iter()
                .find(|(id, _)| *id == connection)
                .map(|(_, c)| c.type_name.as_str())
                .ok_or_else(|| {
                    format!("a message on connection {connection}, not declared before it")
                })?;
            let data = match to_cdr(type_name, data) {
                Some(converted) => converted?,
                None => data.to_vec(),
            };
            bag.messages.push(Message {
                connection,
                time: u64::from(sec) * 1_000_000_000 + u64::from(nsec),
                data,
            });
        }
        OP_CHUNK if outer => {
            let compression = field(&header, "compression")?;
            let size = u32_field(&header, "size")? as usize;
            if size > MAX_CHUNK {
                return Err(format!("a chunk of {size} bytes (at most {MAX_CHUNK})"));
            }
            let unpacked = unpack(compression, data, size)?;
            let mut inner = Cursor::new(&unpacked);
            while inner.left() > 0 {
                record(&mut inner, bag, false)?;
            }
        }
        OP_CHUNK => return Err("a chunk inside a chunk".into()),
        // The bag header, index data and chunk info: not needed to read in order.
        _ => {}
    }
    Ok(())
}

fn unpack(compression: &[u8], data: &[u8], size: usize) -> Result<Vec<u8>, String> {
    use std::io::Read;
    let mut out = Vec::with_capacity(size);
    let limit = size as u64 + 1;
    match compression {
        b"none" => out.extend_from_slice(data),
        b"bz2" => {
            bzip2::read::BzDecoder::new(data)
                .take(limit)
                .read_to_end(&mut out)
                .map_err(|e| format!("a bz2 chunk: {e}"))?;
        }
        b"lz4" => {
            lz4::Decoder::new(data)
                .map_err(|e| format!("an lz4 chunk: {e}"))?
                .take(limit)
                .read_to_end(&mut out)
                .map_err(|e| format!("an lz4 chunk: {e}"))?;
        }
        other => {
            return Err(format!(
                "a chunk compressed with {:?} (bfuse reads none, bz2 and lz4)",
                String::from_utf8_lossy(other)
            ));
        }
    }
    if out.len() != size {
        return Err(format!(
            "a chunk of {} bytes, its header says {size}",
            out.len()
        ));
    }
    Ok(out)
}

/// The layout of a type bfuse reads, by its ROS 1 name.
fn layout(type_name: &str) -> Option<&'static [Field]> {
    Some(match type_name {
        "sensor_msgs/LaserScan" => &[Field::Header, Field::F32(7), Field::F32Seq, Field::F32Seq],
        "geometry_msgs/Twist" => &[Field::F64(6)],
        "geometry_msgs/TwistStamped" => &[Field::Header, Field::F64(6)],
        "sensor_msgs/Range" => &[Field::Header, Field::U8, Field::F32(4)],
        "nav_msgs/Odometry" => &[Field::Header, Field::Str, Field::F64(7 + 36 + 6 + 36)],
        "tf2_msgs/TFMessage" | "tf/tfMessage" => {
            &[Field::Seq(&[Field::Header, Field::Str, Field::F64(7)])]
        }
        "std_msgs/String" => &[Field::Str],
        _ => return None,
    })
}

/// Whether messages of this type come out as CDR.
pub(crate) fn converts(type_name: &str) -> bool {
    layout(type_name).is_some()
}

/// ROS 1 → CDR for the types bfuse reads; `None` for any other type.
fn to_cdr(type_name: &str, data: &[u8]) -> Option<Result<Vec<u8>, String>> {
    let layout = layout(type_name)?;
    let mut from = Cursor::new(data);
    let mut to = CdrWriter::new();
    Some(transcode(layout, &mut from, &mut to).map(|()| to.finish()))
}

/// A field of a message layout.
enum Field {
    /// std_msgs/Header: ROS 1 `seq, stamp, frame_id`; ROS 2 `stamp, frame_id`.
    Header,
    /// `n` float32.
    F32(usize),
    /// `n` float64.
    F64(usize),
    /// A uint8.
    U8,
    /// A string.
    Str,
    /// A float32[].
    F32Seq,
    /// A sequence of a nested layout.
    Seq(&'static [Field]),
}

fn transcode(layout: &[Field], from: &mut Cursor, to: &mut CdrWriter) -> Result<(), String> {
    for f in layout {
        match f {
            Field::Header => {
                let _seq = from.u32()?;
                to.i32(from.u32()? as i32);
                to.u32(from.u32()?);
                to.string(&from.string()?);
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
            Field::Str => to.string(&from.string()?),
            Field::F32Seq => {
                let n = from.count(4)?;
                to.len(n);
                for _ in 0..n {
                    to.f32(from.f32()?);
                }
            }
            Field::Seq(inner) => {
                let n = from.count(1)?;
                to.len(n);
                for _ in 0..n {
                    transcode(inner, from, to)?;
                }
            }
        }
    }
    Ok(())
}
