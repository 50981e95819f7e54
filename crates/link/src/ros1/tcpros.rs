//! TCPROS: a connection header (length-prefixed `key=value` fields) each way, then messages,
//! each a little-endian `u32` length and the ROS 1 serialised bytes.

use std::io::{self, Read, Write};

/// The most a connection header may hold, bytes (a message definition is a few kB).
const MAX_HEADER: usize = 1 << 20;

/// The largest message accepted, bytes: a scan is a few kB, a map a few MB.
pub(crate) const MAX_MESSAGE: usize = 64 << 20;

/// Encodes a connection header.
pub(crate) fn header(fields: &[(&str, &str)]) -> Vec<u8> {
    let mut body = Vec::new();
    for (k, v) in fields {
        let field = format!("{k}={v}");
        body.extend_from_slice(&(field.len() as u32).to_le_bytes());
        body.extend_from_slice(field.as_bytes());
    }
    let mut out = (body.len() as u32).to_le_bytes().to_vec();
    out.extend(body);
    out
}

/// Decodes a connection header's body (after its length).
pub(crate) fn parse_header(body: &[u8]) -> Result<Vec<(String, String)>, String> {
    let mut out = Vec::new();
    let mut rest = body;
    while !rest.is_empty() {
        let (len, after) = rest
            .split_first_chunk::<4>()
            .ok_or("a header field cut short")?;
        let len = u32::from_le_bytes(*len) as usize;
        if len > after.len() {
            return Err("a header field longer than the header".into());
        }
        let field = String::from_utf8_lossy(&after[..len]);
        let (k, v) = field.split_once('=').ok_or("a header field without '='")?;
        out.push((k.to_string(), v.to_string()));
        rest = &after[len..];
    }
    Ok(out)
}

/// One length-prefixed block from the stream, at most `max` bytes.
pub(crate) fn read_block(stream: &mut impl Read, max: usize) -> io::Result<Vec<u8>> {
    let mut len = [0u8; 4];
    stream.read_exact(&mut len)?;
    let len = u32::from_le_bytes(len) as usize;
    if len > max {
        return Err(io::Error::new(
            io::ErrorKind::InvalidData,
            format!("a block of {len} bytes (at most {max})"),
        ));
    }
    let mut data = vec![0u8; len];
    stream.read_exact(&mut data)?;
    Ok(data)
}

/// Reads a connection header.
pub(crate) fn read_header(stream: &mut impl Read) -> io::Result<Vec<(String, String)>> {
    let body = read_block(stream, MAX_HEADER)?;
    parse_header(&body).map_err(|e| io::Error::new(io::ErrorKind::InvalidData, e))
}

/// Writes one message.
pub(crate) fn write_message(stream: &mut impl Write, data: &[u8]) -> io::Result<()> {
    let mut framed = Vec::with_capacity(4 + data.len());
    framed.extend_from_slice(&(data.len() as u32).to_le_bytes());
    framed.extend_from_slice(data);
    stream.write_all(&framed)
}

/// The value of a header field.
pub(crate) fn field<'a>(fields: &'a [(String, String)], name: &str) -> Option<&'a str> {
    fields
        .iter()
        .find(|(k, _)| k == name)
        .map(|(_, v)| v.as_str())
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn a_header_round_trips() {
        let bytes = header(&[
            ("topic", "/scan"),
            ("md5sum", "*"),
            ("message_definition", "a=b\nc"),
        ]);
        let fields = read_header(&mut &bytes[..]).unwrap();
        assert_eq!(field(&fields, "topic"), Some("/scan"));
        assert_eq!(field(&fields, "message_definition"), Some("a=b\nc"));
        assert_eq!(field(&fields, "type"), None);
    }

    #[test]
    fn oversized_blocks_are_refused_before_allocating() {
        let bytes = [0xff, 0xff, 0xff, 0x7f, 1, 2];
        assert!(read_block(&mut &bytes[..], MAX_MESSAGE).is_err());
    }

    proptest! {
        #[test]
        fn arbitrary_headers_never_panic(data in proptest::collection::vec(any::<u8>(), 0..200)) {
            let _ = parse_header(&data);
            let _ = read_header(&mut &data[..]);
        }
    }
}
