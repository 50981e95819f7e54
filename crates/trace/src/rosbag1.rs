//! ROS 1 bags (format 2.0): records read in file order, chunks uncompressed, bz2 or lz4.
//!
//! A bag is `#ROSBAG V2.0\n` then records: a header (length-prefixed `name=value` fields,
//! `op` saying which record) and data. Chunks hold connection and message records; the
//! index at the end is not needed for reading in order, so a bag cut short (a recorder
//! killed) is read up to its last whole chunk. Messages of the types bfuse reads are turned
//! into CDR, the encoding of ROS 2, so that the rest of the reader is the same for every
//! container: ROS 1 lays fields out packed (no alignment) and its `Header` has a `seq`.

use crate::ros1::Cursor;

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
            let data = if crate::ros1::converts(type_name) {
                crate::ros1::to_cdr(type_name, data).map_err(|e| e.to_string())?
            } else {
                data.to_vec()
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
