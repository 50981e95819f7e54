//! Maps in the ROS map_server format: a YAML description beside a PGM or PNG image.
//!
//! YAML keys: `image` (path relative to the YAML), `resolution` (m/cell), `origin`
//! `[x, y, yaw]` (pose of the lower-left cell), `negate` (0/1), `occupied_thresh`,
//! `free_thresh`, `mode` (`trinary` default | `scale` | `raw`). Cell values follow
//! nav_msgs/OccupancyGrid: −1 unknown, 0 free … 100 occupied, row 0 at the bottom.
//!
//! This module parses and writes bytes; reading and writing files is the caller's job:
//!
//! ```
//! use world::mapfile::{MapMeta, OccupancyMap};
//!
//! let map = OccupancyMap::from_occupancy(2, 1, 0.05, [0.0, 0.0, 0.0], &[true, false]);
//! let (yaml, image) = (map.to_yaml(), map.to_pgm());
//! let back = OccupancyMap::from_image(MapMeta::parse_yaml(&yaml)?, &image)?;
//! assert_eq!(back, map);
//! # Ok::<(), world::mapfile::MapError>(())
//! ```
//!
//! # Reading
//!
//! Images are PGM (`P2` ASCII or `P5` binary, maxval up to 65535) or PNG (any colour type
//! and bit depth), told apart by their first bytes. Cell values follow ROS 2
//! nav2_map_server's `loadMapFromFile`, which reads images with GraphicsMagick (16-bit
//! quantum): every sample is scaled to 0…65535, `shade` is the mean of the red, green and
//! blue samples divided by 65535, and `occ = negate ? shade : 1 − shade`.
//!
//! - `trinary`: `occupied_thresh < occ` ⇒ 100, `occ < free_thresh` ⇒ 0, else −1. As in
//!   nav2, an image with an alpha channel averages the alpha sample in with the colours
//!   (so a fully transparent black pixel is as bright as an opaque mid grey).
//! - `scale`: a pixel that is not fully opaque ⇒ −1; otherwise the trinary thresholds, and
//!   between them `rint((occ − free_thresh) / (occupied_thresh − free_thresh) × 100)`.
//! - `raw`: `v = round(shade × 255)`; 0…100 ⇒ `v`, anything else ⇒ −1 (`negate` is ignored).
//!
//! The image's first row is the top of the map: it becomes the last row of
//! [`OccupancyMap::data`].
//!
//! # Writing
//!
//! [`OccupancyMap::to_pgm`] and [`OccupancyMap::to_png`] choose, for each cell value, a grey
//! level that reads back as that value under the map's own `mode`, `negate` and thresholds:
//!
//! | mode | 100 | 0 | −1 | 1…99 |
//! |---|---|---|---|---|
//! | trinary | 0 (black) | 254 | 205 | — |
//! | trinary, negate | 255 | 1 | 50 | — |
//! | scale | 0 | 255 | transparent (PNG only) | middle of the grey range that reads back as the value |
//! | scale, negate | 255 | 0 | transparent (PNG only) | same |
//! | raw | 100 | 0 | 255 | the value itself |
//!
//! The trinary levels are map_saver's. Where the thresholds make a listed level read back as
//! something else, the middle of the range that reads back right is used instead; where no
//! 8-bit level does (thresholds closer than 1/255, or scale levels finer than that), the
//! image is written with 16-bit samples (maxval 65535). A value that no pixel at all can
//! produce under the thresholds (100 when `occupied_thresh` = 1, 0 when `free_thresh` = 0,
//! −1 in a scale-mode PGM, which has no alpha) is written as unknown where unknown exists,
//! else as the nearest value that does (unknown as the most occupied one): never as a
//! freer value than unknown. Values outside −1…100 are written as unknown.

mod classify;
mod pgm;
mod png_codec;
mod yaml;

use thiserror::Error;

/// Largest width and height accepted, in cells: a bigger image is refused before any
/// pixel memory is allocated.
pub const MAX_SIDE: usize = 20_000;

/// How image values become cell values (map_server's `mode`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Mode {
    /// Occupied, free or unknown by the thresholds.
    #[default]
    Trinary,
    /// Like trinary, but values between the thresholds are scaled to 1…99.
    Scale,
    /// The image value is the cell value; values outside 0…100 are unknown.
    Raw,
}

impl Mode {
    /// The name used in the YAML `mode` key.
    pub fn as_str(self) -> &'static str {
        match self {
            Mode::Trinary => "trinary",
            Mode::Scale => "scale",
            Mode::Raw => "raw",
        }
    }
}

/// The YAML part of a map: everything but the cells.
#[derive(Debug, Clone, PartialEq)]
pub struct MapMeta {
    /// The image file named by the YAML, relative to the YAML's folder.
    pub image: String,
    /// Cell size, metres.
    pub resolution: f64,
    /// Pose of the lower-left corner of cell (0, 0): x, y in metres, yaw in radians.
    pub origin: [f64; 3],
    /// Whether black means free instead of occupied.
    pub negate: bool,
    /// Occupancy probability above which a cell is occupied.
    pub occupied_thresh: f64,
    /// Occupancy probability below which a cell is free.
    pub free_thresh: f64,
    /// How image values map to cell values.
    pub mode: Mode,
}

impl MapMeta {
    /// Parses a map_server YAML file's text.
    ///
    /// `image`, `resolution`, `origin`, `negate`, `occupied_thresh` and `free_thresh` are
    /// required; `mode` defaults to trinary; other keys are ignored. `negate` is 0, 1, or a
    /// boolean. Numbers may be written as integers or quoted. The values are checked: a
    /// non-empty `image`, a positive finite `resolution`, three finite `origin` numbers,
    /// thresholds in \[0, 1\] with `free_thresh` ≤ `occupied_thresh`.
    ///
    /// # Errors
    ///
    /// [`MapError::Yaml`] for text that is not a YAML mapping, [`MapError::MissingField`]
    /// and [`MapError::InvalidField`] naming the key otherwise.
    pub fn parse_yaml(text: &str) -> Result<MapMeta, MapError> {
        yaml::parse(text)
    }
}

/// A loaded map: the YAML fields and the cells as nav_msgs/OccupancyGrid holds them.
#[derive(Debug, Clone, PartialEq)]
pub struct OccupancyMap {
    /// The YAML fields.
    pub meta: MapMeta,
    /// Cells per row.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// Row-major cell values, row 0 at the bottom (the image's last row): −1 unknown,
    /// 0…100 occupancy.
    pub data: Vec<i8>,
}

impl OccupancyMap {
    /// Decodes an image (PGM or PNG bytes) into cells by `meta`'s mode, negate and
    /// thresholds, exactly as nav2_map_server does (see the [module docs](self)).
    ///
    /// # Errors
    ///
    /// An image error ([`MapError::UnknownFormat`], [`MapError::BadHeader`],
    /// [`MapError::ZeroSize`], [`MapError::TooLarge`], [`MapError::Truncated`],
    /// [`MapError::BadPixel`], [`MapError::Png`]); never a panic, whatever the bytes.
    pub fn from_image(meta: MapMeta, image_bytes: &[u8]) -> Result<OccupancyMap, MapError> {
        let decoded = if image_bytes.starts_with(png_codec::SIGNATURE) {
            png_codec::decode(image_bytes, &meta)?
        } else if image_bytes.starts_with(b"P2") || image_bytes.starts_with(b"P5") {
            pgm::decode(image_bytes, &meta)?
        } else {
            return Err(MapError::UnknownFormat {
                found: image_bytes
                    .iter()
                    .take(8)
                    .map(|b| format!("{b:02x}"))
                    .collect::<Vec<_>>()
                    .join(" "),
            });
        };
        let classify::Decoded {
            width,
            height,
            mut cells,
        } = decoded;
        flip_rows(&mut cells, width);
        Ok(OccupancyMap {
            meta,
            width,
            height,
            data: cells,
        })
    }

    /// A trinary map from a grid of obstacles (`true`) and free cells (`false`), row-major
    /// with row 0 at the bottom, with map_server's default thresholds (0.65, 0.196), no
    /// negation and the image name `map.pgm`.
    ///
    /// # Panics
    ///
    /// If `cells.len()` is not `width × height`.
    pub fn from_occupancy(
        width: usize,
        height: usize,
        resolution: f64,
        origin: [f64; 3],
        cells: &[bool],
    ) -> OccupancyMap {
        assert_eq!(
            cells.len(),
            width * height,
            "from_occupancy: {width} x {height} map needs as many cells"
        );
        OccupancyMap {
            meta: MapMeta {
                image: "map.pgm".to_owned(),
                resolution,
                origin,
                negate: false,
                occupied_thresh: 0.65,
                free_thresh: 0.196,
                mode: Mode::Trinary,
            },
            width,
            height,
            data: cells.iter().map(|&o| if o { 100 } else { 0 }).collect(),
        }
    }

    /// Whether each cell (in [`data`](Self::data)'s order) blocks the robot: occupancy
    /// 50…100 does (a scale-mode level is a probability, and more likely occupied than not
    /// blocks), 0…49 does not, and unknown (−1) counts as `unknown_is_obstacle`.
    pub fn occupied(&self, unknown_is_obstacle: bool) -> Vec<bool> {
        self.data
            .iter()
            .map(|&v| match v {
                50..=100 => true,
                0..50 => false,
                _ => unknown_is_obstacle,
            })
            .collect()
    }

    /// The YAML file describing this map; [`MapMeta::parse_yaml`] reads back the same
    /// [`MapMeta`] (numbers are written in Rust's shortest exact form).
    pub fn to_yaml(&self) -> String {
        yaml::write(&self.meta)
    }

    /// The map as a binary PGM (`P5`) that [`from_image`](Self::from_image) reads back to
    /// the same cells, 8-bit unless the thresholds need 16 bits (see the
    /// [module docs](self) for the grey levels). A PGM has no alpha channel, so unknown cells
    /// of a scale-mode map come back occupied: use [`to_png`](Self::to_png) for those.
    /// Cells missing from a `data` shorter than `width × height` are written as unknown.
    pub fn to_pgm(&self) -> Vec<u8> {
        pgm::encode(self)
    }

    /// The map as a PNG that [`from_image`](Self::from_image) reads back to the same cells:
    /// grey, or grey with alpha in scale mode (unknown cells transparent), 8 or 16 bits.
    ///
    /// # Errors
    ///
    /// [`MapError::ZeroSize`] for a map without cells (PNG cannot hold one),
    /// [`MapError::TooLarge`] for one wider or higher than 2³¹ − 1.
    pub fn to_png(&self) -> Result<Vec<u8>, MapError> {
        png_codec::encode(self)
    }
}

/// Reverses the order of the rows in place: image rows run top-down, map rows bottom-up.
fn flip_rows(cells: &mut [i8], width: usize) {
    if width == 0 {
        return;
    }
    let rows = cells.len() / width;
    for top in 0..rows / 2 {
        let (upper, lower) = cells.split_at_mut((rows - 1 - top) * width);
        upper[top * width..(top + 1) * width].swap_with_slice(&mut lower[..width]);
    }
}

/// An image encoding that [`OccupancyMap::from_image`] reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ImageFormat {
    /// PGM with ASCII samples (magic `P2`).
    PgmAscii,
    /// PGM with binary samples (magic `P5`).
    PgmBinary,
    /// PNG.
    Png,
}

impl ImageFormat {
    /// What [`MapError::Truncated`] counts for this format.
    fn pixel_unit(self) -> &'static str {
        match self {
            ImageFormat::PgmAscii => "pixel values",
            ImageFormat::PgmBinary | ImageFormat::Png => "bytes of pixels",
        }
    }
}

impl std::fmt::Display for ImageFormat {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            ImageFormat::PgmAscii => "ASCII PGM",
            ImageFormat::PgmBinary => "PGM",
            ImageFormat::Png => "PNG",
        })
    }
}

/// Why a map's YAML or image was refused. The message starts with the YAML key or
/// `image:`, then says what was wrong and with which value.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[non_exhaustive]
pub enum MapError {
    /// The text is not YAML, or not a mapping of keys.
    #[error("yaml: {reason}")]
    Yaml {
        /// The parser's message.
        reason: String,
    },
    /// A required key is absent or null.
    #[error("{field}: required key is missing")]
    MissingField {
        /// The key.
        field: &'static str,
    },
    /// A key's value has the wrong type or is out of range.
    #[error("{field}: {reason}")]
    InvalidField {
        /// The key.
        field: &'static str,
        /// What is wrong, with the value found.
        reason: String,
    },
    /// The image is neither PGM (`P2`, `P5`) nor PNG.
    #[error("image: unknown format: expected a PGM (P2, P5) or PNG signature, found [{found}]")]
    UnknownFormat {
        /// The first bytes, in hex.
        found: String,
    },
    /// The image header is malformed.
    #[error("image: bad {format} header: {reason}")]
    BadHeader {
        /// The format the magic bytes announced.
        format: ImageFormat,
        /// What is wrong.
        reason: String,
    },
    /// The image has no pixels.
    #[error("image: zero size: {width} x {height} pixels")]
    ZeroSize {
        /// Declared width.
        width: u64,
        /// Declared height.
        height: u64,
    },
    /// The image is wider or higher than allowed.
    #[error("image: {width} x {height} pixels exceeds the limit of {max} x {max}")]
    TooLarge {
        /// Declared width.
        width: u64,
        /// Declared height.
        height: u64,
        /// The limit on either side.
        max: u64,
    },
    /// The pixel data ends before the declared size is filled.
    #[error(
        "image: truncated {format}: expected {expected} {unit}, found {found}",
        unit = .format.pixel_unit()
    )]
    Truncated {
        /// The image format.
        format: ImageFormat,
        /// Bytes (PGM P5, decoded PNG) or sample values (PGM P2) the header announces.
        expected: u64,
        /// How many there are.
        found: u64,
    },
    /// A PGM sample is not a number or exceeds maxval.
    #[error("image: bad {format} pixel at column {x}, row {y}: {reason}")]
    BadPixel {
        /// The image format.
        format: ImageFormat,
        /// Column, from the left.
        x: usize,
        /// Row, from the top.
        y: usize,
        /// What is wrong, with the value found.
        reason: String,
    },
    /// The PNG decoder or encoder refused the data.
    #[error("image: invalid PNG: {reason}")]
    Png {
        /// The png crate's message.
        reason: String,
    },
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flip_rows_reverses_rows() {
        let mut cells = vec![1, 2, 3, 4, 5, 6];
        flip_rows(&mut cells, 2);
        assert_eq!(cells, [5, 6, 3, 4, 1, 2]);
        let mut even = vec![1, 2, 3, 4];
        flip_rows(&mut even, 1);
        assert_eq!(even, [4, 3, 2, 1]);
    }

    #[test]
    fn occupied_applies_the_unknown_policy() {
        let mut map = OccupancyMap::from_occupancy(2, 2, 1.0, [0.0; 3], &[true, false, true, true]);
        map.data[3] = -1;
        assert_eq!(map.occupied(false), [true, false, true, false]);
        assert_eq!(map.occupied(true), [true, false, true, true]);
    }
}
