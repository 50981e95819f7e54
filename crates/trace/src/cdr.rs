//! OMG CDR (XCDR1, as ROS 2 serialises messages): a 4-byte encapsulation header, then the
//! fields in order, each primitive aligned to its own size counted from the end of the header.
//! Strings are a `u32` length that includes the terminating NUL; sequences are a `u32` count.

use std::fmt;

/// Little-endian plain CDR, the representation ROS 2 writes.
const HEADER_LE: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

/// Builds one CDR message.
pub(crate) struct CdrWriter {
    buf: Vec<u8>,
}

impl CdrWriter {
    pub(crate) fn new() -> CdrWriter {
        CdrWriter {
            buf: HEADER_LE.to_vec(),
        }
    }

    fn align(&mut self, size: usize) {
        while !(self.buf.len() - 4).is_multiple_of(size) {
            self.buf.push(0);
        }
    }

    pub(crate) fn u8(&mut self, v: u8) {
        self.buf.push(v);
    }

    pub(crate) fn bool(&mut self, v: bool) {
        self.buf.push(u8::from(v));
    }

    pub(crate) fn i32(&mut self, v: i32) {
        self.align(4);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    pub(crate) fn u32(&mut self, v: u32) {
        self.align(4);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    pub(crate) fn f32(&mut self, v: f32) {
        self.align(4);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    pub(crate) fn f64(&mut self, v: f64) {
        self.align(8);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    pub(crate) fn len(&mut self, n: usize) {
        self.u32(u32::try_from(n).expect("sequence shorter than 4 G elements"));
    }

    pub(crate) fn string(&mut self, s: &str) {
        self.len(s.len() + 1);
        self.buf.extend_from_slice(s.as_bytes());
        self.buf.push(0);
    }

    pub(crate) fn bytes(&mut self, data: &[u8]) {
        self.len(data.len());
        self.buf.extend_from_slice(data);
    }

    pub(crate) fn finish(self) -> Vec<u8> {
        self.buf
    }
}

/// Why a message could not be decoded.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CdrError {
    /// Byte offset in the message where decoding stopped.
    pub offset: usize,
    /// What was wrong there.
    pub reason: &'static str,
}

impl fmt::Display for CdrError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} at byte {}", self.reason, self.offset)
    }
}

/// Reads one CDR message, either byte order, every read bounds-checked.
pub(crate) struct CdrReader<'a> {
    data: &'a [u8],
    pos: usize,
    little: bool,
}

impl<'a> CdrReader<'a> {
    pub(crate) fn new(data: &'a [u8]) -> Result<CdrReader<'a>, CdrError> {
        let fail = |reason| CdrError { offset: 0, reason };
        if data.len() < 4 {
            return Err(fail("shorter than the 4-byte CDR header"));
        }
        let little = match data[1] {
            0x00 => false,
            0x01 => true,
            _ => return Err(fail("not plain CDR (unknown representation identifier)")),
        };
        if data[0] != 0 {
            return Err(fail("not plain CDR (unknown representation identifier)"));
        }
        Ok(CdrReader {
            data,
            pos: 4,
            little,
        })
    }

    pub(crate) fn fail(&self, reason: &'static str) -> CdrError {
        CdrError {
            offset: self.pos,
            reason,
        }
    }

    fn take<const N: usize>(&mut self) -> Result<[u8; N], CdrError> {
        // Alignment counts from the end of the header.
        let pad = (N - (self.pos - 4) % N) % N;
        let start = self.pos + pad;
        let bytes = self
            .data
            .get(start..start + N)
            .ok_or_else(|| self.fail("message ends early"))?;
        self.pos = start + N;
        Ok(bytes.try_into().expect("slice of length N"))
    }

    pub(crate) fn u8(&mut self) -> Result<u8, CdrError> {
        Ok(self.take::<1>()?[0])
    }

    pub(crate) fn i32(&mut self) -> Result<i32, CdrError> {
        let b = self.take::<4>()?;
        Ok(if self.little {
            i32::from_le_bytes(b)
        } else {
            i32::from_be_bytes(b)
        })
    }

    pub(crate) fn u32(&mut self) -> Result<u32, CdrError> {
        let b = self.take::<4>()?;
        Ok(if self.little {
            u32::from_le_bytes(b)
        } else {
            u32::from_be_bytes(b)
        })
    }

    pub(crate) fn f32(&mut self) -> Result<f32, CdrError> {
        Ok(f32::from_bits(self.u32()?))
    }

    pub(crate) fn f64(&mut self) -> Result<f64, CdrError> {
        let b = self.take::<8>()?;
        Ok(if self.little {
            f64::from_le_bytes(b)
        } else {
            f64::from_be_bytes(b)
        })
    }

    /// A sequence length, refused when the rest of the message cannot hold that many
    /// elements of `min_size` bytes (so a corrupt count cannot make us allocate gigabytes).
    pub(crate) fn len(&mut self, min_size: usize) -> Result<usize, CdrError> {
        let n = self.u32()? as usize;
        if n.saturating_mul(min_size) > self.data.len() - self.pos {
            return Err(self.fail("sequence longer than the message"));
        }
        Ok(n)
    }

    pub(crate) fn string(&mut self) -> Result<String, CdrError> {
        let n = self.len(1)?;
        let bytes = &self.data[self.pos..self.pos + n];
        self.pos += n;
        // The length counts the terminating NUL; tolerate writers that leave it out.
        let text = bytes.strip_suffix(&[0]).unwrap_or(bytes);
        String::from_utf8(text.to_vec()).map_err(|_| self.fail("string is not UTF-8"))
    }

    pub(crate) fn f32_seq(&mut self) -> Result<Vec<f32>, CdrError> {
        let n = self.len(4)?;
        (0..n).map(|_| self.f32()).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fields_are_aligned_from_the_end_of_the_header() {
        let mut w = CdrWriter::new();
        w.u8(7);
        w.f64(1.5);
        w.string("ab");
        w.i32(-3);
        let bytes = w.finish();
        // header 4, u8 at 4, pad to 12, f64 12..20, len 20..24, "ab\0" 24..27, pad, i32 28..32
        assert_eq!(bytes.len(), 32);
        assert_eq!(&bytes[20..27], &[3, 0, 0, 0, b'a', b'b', 0]);
        let mut r = CdrReader::new(&bytes).unwrap();
        assert_eq!(r.u8().unwrap(), 7);
        assert_eq!(r.f64().unwrap(), 1.5);
        assert_eq!(r.string().unwrap(), "ab");
        assert_eq!(r.i32().unwrap(), -3);
        assert!(r.u8().is_err());
    }

    #[test]
    fn big_endian_messages_are_read_too() {
        let bytes = [
            0, 0, 0, 0, 0, 0, 0, 5, 0, 0, 0, 0, 0x3f, 0xf0, 0, 0, 0, 0, 0, 0,
        ];
        let mut r = CdrReader::new(&bytes).unwrap();
        assert_eq!(r.u32().unwrap(), 5);
        assert_eq!(r.f64().unwrap(), 1.0);
    }

    #[test]
    fn a_huge_sequence_count_is_refused_before_allocating() {
        let bytes = [0, 1, 0, 0, 0xff, 0xff, 0xff, 0x7f];
        let mut r = CdrReader::new(&bytes).unwrap();
        assert!(r.f32_seq().is_err());
    }
}
