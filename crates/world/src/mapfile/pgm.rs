//! PGM (Netpbm greymap) reading, `P2` and `P5`, and writing (`P5`).

use super::classify::{Classifier, Decoded, Levels, check_size};
use super::{ImageFormat, MapError, MapMeta, OccupancyMap};

/// Decodes a PGM whose first two bytes are `P2` or `P5`.
pub(super) fn decode(bytes: &[u8], meta: &MapMeta) -> Result<Decoded, MapError> {
    let format = if bytes.get(1) == Some(&b'2') {
        ImageFormat::PgmAscii
    } else {
        ImageFormat::PgmBinary
    };
    let mut cur = Cursor {
        bytes,
        pos: 2,
        format,
    };
    if cur.peek().is_some_and(|b| !is_space(b) && b != b'#') {
        return Err(cur.bad_header("the magic number must be followed by whitespace".into()));
    }
    let width = cur.header_number("width")?;
    let height = cur.header_number("height")?;
    let maxval = cur.header_number("maxval")?;
    let (width, height) = check_size(width, height)?;
    let maxval = match u16::try_from(maxval) {
        Ok(m) if m > 0 => m,
        _ => return Err(cur.bad_header(format!("maxval must be 1…65535, got {maxval}"))),
    };
    let table = Classifier::new(meta, false).grey_table(maxval);
    let cells = match format {
        ImageFormat::PgmAscii => cur.ascii_raster(width, height, &table)?,
        _ => cur.binary_raster(width, height, &table)?,
    };
    Ok(Decoded {
        width,
        height,
        cells,
    })
}

/// Writes `map` as a `P5` PGM, top row first.
pub(super) fn encode(map: &OccupancyMap) -> Vec<u8> {
    let levels = Levels::new(&map.meta, &map.data, false);
    let mut out = format!("P5\n{} {}\n{}\n", map.width, map.height, levels.maxval).into_bytes();
    let wide = levels.maxval > 255;
    out.reserve(map.width * map.height * if wide { 2 } else { 1 });
    for y in (0..map.height).rev() {
        for x in 0..map.width {
            let sample = levels.sample(map.data.get(y * map.width + x).copied().unwrap_or(-1));
            if wide {
                out.extend_from_slice(&sample.to_be_bytes());
            } else {
                out.push(u8::try_from(sample).unwrap_or(u8::MAX));
            }
        }
    }
    out
}

/// Netpbm whitespace.
fn is_space(b: u8) -> bool {
    matches!(b, b' ' | b'\t' | b'\n' | b'\r' | b'\x0b' | b'\x0c')
}

/// A byte for an error message.
fn shown(b: u8) -> String {
    format!("'{}'", b.escape_ascii())
}

struct Cursor<'a> {
    bytes: &'a [u8],
    pos: usize,
    format: ImageFormat,
}

/// Why [`Cursor::number`] found no number.
enum NotANumber {
    End,
    Byte(u8),
}

impl Cursor<'_> {
    fn peek(&self) -> Option<u8> {
        self.bytes.get(self.pos).copied()
    }

    fn bad_header(&self, reason: String) -> MapError {
        MapError::BadHeader {
            format: self.format,
            reason,
        }
    }

    /// Skips whitespace and `#` comments (to the end of the line).
    fn skip_space(&mut self) {
        while let Some(b) = self.peek() {
            if b == b'#' {
                while self.peek().is_some_and(|b| b != b'\n' && b != b'\r') {
                    self.pos += 1;
                }
            } else if is_space(b) {
                self.pos += 1;
            } else {
                break;
            }
        }
    }

    /// Reads a decimal number (saturating) after optional whitespace; it must end at
    /// whitespace, a comment or the end of the data.
    fn number(&mut self) -> Result<u64, NotANumber> {
        self.skip_space();
        let start = self.pos;
        let mut value: u64 = 0;
        while let Some(b) = self.peek().filter(u8::is_ascii_digit) {
            value = value.saturating_mul(10).saturating_add(u64::from(b - b'0'));
            self.pos += 1;
        }
        match self.peek() {
            None if self.pos == start => Err(NotANumber::End),
            Some(b) if !is_space(b) && b != b'#' => Err(NotANumber::Byte(b)),
            _ => Ok(value),
        }
    }

    fn header_number(&mut self, name: &str) -> Result<u64, MapError> {
        self.number().map_err(|e| match e {
            NotANumber::End => self.bad_header(format!("ends before the {name}")),
            NotANumber::Byte(b) => self.bad_header(format!(
                "{name}: expected a decimal number, found {}",
                shown(b)
            )),
        })
    }

    fn ascii_raster(
        &mut self,
        width: usize,
        height: usize,
        table: &[i8],
    ) -> Result<Vec<i8>, MapError> {
        let total = width * height;
        let format = self.format;
        // Each value takes a digit and a separator: the data bounds how many there are.
        let left = self.bytes.len().saturating_sub(self.pos);
        let mut cells = Vec::with_capacity(total.min(left / 2 + 1));
        for i in 0..total {
            let bad = |reason: String| MapError::BadPixel {
                format,
                x: i % width,
                y: i / width,
                reason,
            };
            let value = match self.number() {
                Ok(v) => v,
                Err(NotANumber::End) => {
                    return Err(MapError::Truncated {
                        format,
                        expected: total as u64,
                        found: i as u64,
                    });
                }
                Err(NotANumber::Byte(b)) => {
                    return Err(bad(format!(
                        "expected a decimal number, found {}",
                        shown(b)
                    )));
                }
            };
            let cell = usize::try_from(value).ok().and_then(|v| table.get(v));
            match cell {
                Some(&c) => cells.push(c),
                None => return Err(bad(out_of_range(value, table))),
            }
        }
        Ok(cells)
    }

    fn binary_raster(
        &mut self,
        width: usize,
        height: usize,
        table: &[i8],
    ) -> Result<Vec<i8>, MapError> {
        // Exactly one whitespace byte separates maxval from the samples.
        match self.peek() {
            Some(b) if is_space(b) => self.pos += 1,
            _ => {
                return Err(self.bad_header("expected one whitespace byte after maxval".into()));
            }
        }
        let bytes_per_sample = if table.len() > 256 { 2 } else { 1 };
        let total = width * height;
        let expected = total * bytes_per_sample;
        let raster = self.bytes.get(self.pos..).unwrap_or_default();
        let Some(raster) = raster.get(..expected) else {
            return Err(MapError::Truncated {
                format: self.format,
                expected: expected as u64,
                found: raster.len() as u64,
            });
        };
        let mut cells = Vec::with_capacity(total);
        for (i, sample) in raster.chunks_exact(bytes_per_sample).enumerate() {
            let value = match *sample {
                [hi, lo] => u16::from_be_bytes([hi, lo]),
                [v] => u16::from(v),
                _ => 0,
            };
            match table.get(usize::from(value)) {
                Some(&c) => cells.push(c),
                None => {
                    return Err(MapError::BadPixel {
                        format: self.format,
                        x: i % width,
                        y: i / width,
                        reason: out_of_range(u64::from(value), table),
                    });
                }
            }
        }
        Ok(cells)
    }
}

fn out_of_range(value: u64, table: &[i8]) -> String {
    format!(
        "value {value} exceeds maxval {}",
        table.len().saturating_sub(1)
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mapfile::Mode;

    fn meta() -> MapMeta {
        MapMeta {
            image: "m.pgm".into(),
            resolution: 1.0,
            origin: [0.0; 3],
            negate: false,
            occupied_thresh: 0.65,
            free_thresh: 0.196,
            mode: Mode::Trinary,
        }
    }

    #[test]
    fn ascii_with_comments() {
        let d = decode(b"P2\n# c\n2 # w\n1\n255\n0 # black\n#x\n254", &meta()).unwrap();
        assert_eq!((d.width, d.height, d.cells), (2, 1, vec![100, 0]));
    }

    #[test]
    fn header_errors_name_the_field() {
        let e = decode(b"P5\n2 x\n255\n", &meta()).unwrap_err();
        assert!(e.to_string().contains("height"), "{e}");
        let e = decode(b"P5 2 2", &meta()).unwrap_err();
        assert!(e.to_string().contains("maxval"), "{e}");
        let e = decode(b"P5 2 2 0\n", &meta()).unwrap_err();
        assert!(e.to_string().contains("maxval must be"), "{e}");
        let e = decode(b"P5 2 2 255#", &meta()).unwrap_err();
        assert!(matches!(e, MapError::BadHeader { .. }), "{e}");
        let e = decode(b"P2 1 1 7 8", &meta()).unwrap_err();
        assert_eq!(
            e.to_string(),
            "image: bad ASCII PGM pixel at column 0, row 0: value 8 exceeds maxval 7"
        );
    }
}
