//! PNG reading (every colour type and bit depth, interlaced or not) and writing.

use std::io::Cursor;

use png::{BitDepth, ColorType, InterlaceInfo, Transformations};

use super::classify::{Classifier, Decoded, Levels, check_size, normalise, to_quantum};
use super::{ImageFormat, MapError, MapMeta, Mode, OccupancyMap};

/// The eight bytes every PNG starts with.
pub(super) const SIGNATURE: &[u8] = b"\x89PNG\r\n\x1a\n";

fn png_error(e: impl std::fmt::Display) -> MapError {
    MapError::Png {
        reason: e.to_string(),
    }
}

/// Decodes a PNG row by row into cell values, never holding more than the cells and one
/// row of pixels.
pub(super) fn decode(bytes: &[u8], meta: &MapMeta) -> Result<Decoded, MapError> {
    // The size is checked from IHDR (always the first chunk) before the decoder sizes
    // its buffers by it.
    if let (Some(b"IHDR"), Some(w), Some(h)) =
        (bytes.get(12..16), be_u32(bytes, 16), be_u32(bytes, 20))
    {
        check_size(w.into(), h.into())?;
    }
    let mut decoder = png::Decoder::new(Cursor::new(bytes));
    // Palettes become RGB(A), 1/2/4-bit grey becomes 8-bit, tRNS becomes alpha.
    decoder.set_transformations(Transformations::EXPAND);
    let mut reader = decoder.read_info().map_err(png_error)?;
    let (width, height) = check_size(reader.info().width.into(), reader.info().height.into())?;
    let (color, depth) = reader.output_color_type();
    let sixteen = depth == BitDepth::Sixteen;
    let classifier = Classifier::new(
        meta,
        matches!(color, ColorType::GrayscaleAlpha | ColorType::Rgba),
    );
    let grey = if color == ColorType::Grayscale {
        classifier.grey_table(if sixteen { u16::MAX } else { 255 })
    } else {
        Vec::new()
    };
    let bytes_per_pixel = color.samples() * if sixteen { 2 } else { 1 };
    let expected = reader.output_buffer_size().unwrap_or(usize::MAX) as u64;
    let total = width * height;
    // Interlaced passes land all over the image; plain rows arrive in order, and no more
    // of them than the data can inflate to (deflate expands at most 1032:1).
    let mut cells: Vec<u8> = if reader.info().interlaced {
        vec![0; total]
    } else {
        Vec::with_capacity(total.min(bytes.len().saturating_mul(1032)))
    };
    let mut row_cells = Vec::with_capacity(width);
    let mut found = 0u64;
    loop {
        let row = match reader.next_interlaced_row() {
            Ok(Some(row)) => row,
            Ok(None) => break,
            Err(e) => return Err(row_error(e, expected, found)),
        };
        found += row.data().len() as u64;
        row_cells.clear();
        for px in row.data().chunks_exact(bytes_per_pixel) {
            let sample = |i: usize| {
                if sixteen {
                    u16::from_be_bytes([px[2 * i], px[2 * i + 1]])
                } else {
                    to_quantum(u16::from(px[i]), 255)
                }
            };
            let cell = match color {
                ColorType::Grayscale => {
                    let raw = if sixteen { sample(0) } else { u16::from(px[0]) };
                    grey.get(usize::from(raw)).copied().unwrap_or(-1)
                }
                ColorType::GrayscaleAlpha => classifier.cell(3 * u32::from(sample(0)), sample(1)),
                ColorType::Rgb => classifier.cell(rgb_sum(sample), u16::MAX),
                ColorType::Rgba => classifier.cell(rgb_sum(sample), sample(3)),
                ColorType::Indexed => return Err(png_error("palette was not expanded")),
            };
            row_cells.push(cell.cast_unsigned());
        }
        match row.interlace() {
            InterlaceInfo::Adam7(pass) => {
                png::expand_interlaced_row(&mut cells, width, &row_cells, pass, 8);
            }
            InterlaceInfo::Null(_) => cells.extend_from_slice(&row_cells),
        }
    }
    if cells.len() != total {
        return Err(MapError::Truncated {
            format: ImageFormat::Png,
            expected,
            found,
        });
    }
    Ok(Decoded {
        width,
        height,
        cells: cells.into_iter().map(u8::cast_signed).collect(),
    })
}

fn be_u32(bytes: &[u8], at: usize) -> Option<u32> {
    let b = bytes.get(at..at + 4)?;
    Some(u32::from_be_bytes([b[0], b[1], b[2], b[3]]))
}

fn rgb_sum(sample: impl Fn(usize) -> u16) -> u32 {
    (0..3).map(|i| u32::from(sample(i))).sum()
}

/// A decoding error after the header: running out of data is a truncated image.
fn row_error(e: png::DecodingError, expected: u64, found: u64) -> MapError {
    let eof = match &e {
        png::DecodingError::IoError(io) => io.kind() == std::io::ErrorKind::UnexpectedEof,
        _ => false,
    };
    if eof {
        MapError::Truncated {
            format: ImageFormat::Png,
            expected,
            found,
        }
    } else {
        png_error(e)
    }
}

/// Writes `map` as a grey PNG, with alpha in scale mode so that unknown cells survive.
pub(super) fn encode(map: &OccupancyMap) -> Result<Vec<u8>, MapError> {
    if map.width == 0 || map.height == 0 {
        return Err(MapError::ZeroSize {
            width: map.width as u64,
            height: map.height as u64,
        });
    }
    let side = |n: usize| u32::try_from(n).ok().filter(|&n| n <= i32::MAX as u32);
    let (Some(width), Some(height)) = (side(map.width), side(map.height)) else {
        return Err(MapError::TooLarge {
            width: map.width as u64,
            height: map.height as u64,
            max: i32::MAX as u64,
        });
    };
    let alpha = map.meta.mode == Mode::Scale;
    let levels = Levels::new(&map.meta, &map.data, alpha);
    let depth = if levels.maxval > 255 {
        BitDepth::Sixteen
    } else {
        BitDepth::Eight
    };
    let mut raw = Vec::new();
    let mut put = |sample: u16| match depth {
        BitDepth::Sixteen => raw.extend_from_slice(&sample.to_be_bytes()),
        _ => raw.push(u8::try_from(sample).unwrap_or(u8::MAX)),
    };
    for y in (0..map.height).rev() {
        for x in 0..map.width {
            let v = normalise(map.data.get(y * map.width + x).copied().unwrap_or(-1));
            if alpha && v == -1 {
                // map_saver's transparent mid grey.
                put(levels.maxval / 2 + 1);
                put(0);
            } else {
                put(levels.sample(v));
                if alpha {
                    put(levels.maxval);
                }
            }
        }
    }
    let mut out = Vec::new();
    {
        let mut encoder = png::Encoder::new(&mut out, width, height);
        encoder.set_color(if alpha {
            ColorType::GrayscaleAlpha
        } else {
            ColorType::Grayscale
        });
        encoder.set_depth(depth);
        let mut writer = encoder.write_header().map_err(png_error)?;
        writer.write_image_data(&raw).map_err(png_error)?;
        writer.finish().map_err(png_error)?;
    }
    Ok(out)
}
