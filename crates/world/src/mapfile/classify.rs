//! Pixel samples → cell values exactly as nav2_map_server computes them, and the grey
//! levels that read back as each cell value when a map is written.

use super::{MAX_SIDE, MapError, MapMeta, Mode};

/// GraphicsMagick's `MaxRGB` in the 16-bit-quantum build that ROS distributions ship:
/// every sample is scaled to 0…`MAX_RGB` before nav2 looks at it.
const MAX_RGB: u16 = u16::MAX;

/// Cell values of a decoded image, top row first (the image's order).
#[derive(Debug)]
pub(super) struct Decoded {
    pub(super) width: usize,
    pub(super) height: usize,
    pub(super) cells: Vec<i8>,
}

/// Checks a declared image size before anything is allocated for it.
pub(super) fn check_size(width: u64, height: u64) -> Result<(usize, usize), MapError> {
    if width == 0 || height == 0 {
        return Err(MapError::ZeroSize { width, height });
    }
    match (usize::try_from(width), usize::try_from(height)) {
        (Ok(w), Ok(h)) if w <= MAX_SIDE && h <= MAX_SIDE => Ok((w, h)),
        _ => Err(MapError::TooLarge {
            width,
            height,
            max: MAX_SIDE as u64,
        }),
    }
}

/// Scales a sample of `0..=maxval` to a quantum, rounding (8-bit `v` becomes `257 v`).
pub(super) fn to_quantum(sample: u16, maxval: u16) -> u16 {
    let max = u32::from(maxval.max(1));
    let q = (u32::from(sample) * u32::from(MAX_RGB) + max / 2) / max;
    u16::try_from(q).unwrap_or(MAX_RGB)
}

/// nav2's per-pixel rule for one map's YAML settings.
#[derive(Debug, Clone, Copy)]
pub(super) struct Classifier {
    mode: Mode,
    negate: bool,
    occupied: f64,
    free: f64,
    /// Whether the image has an alpha channel (GraphicsMagick's `matte`).
    matte: bool,
}

impl Classifier {
    pub(super) fn new(meta: &MapMeta, matte: bool) -> Self {
        Self {
            mode: meta.mode,
            negate: meta.negate,
            occupied: meta.occupied_thresh,
            free: meta.free_thresh,
            matte,
        }
    }

    /// The cell value of a pixel whose red + green + blue quanta sum to `rgb_sum`, with
    /// alpha quantum `alpha` (`MAX_RGB` = opaque).
    pub(super) fn cell(&self, rgb_sum: u32, alpha: u16) -> i8 {
        // nav2 averages alpha in with the colours in trinary mode only, "to preserve
        // existing behavior".
        let (sum, channels) = if self.mode == Mode::Trinary && self.matte {
            (rgb_sum + u32::from(alpha), 4.0)
        } else {
            (rgb_sum, 3.0)
        };
        // Same operations in the same order as map_io.cpp, so thresholds compare alike.
        let shade = f64::from(sum) / channels / f64::from(MAX_RGB);
        let occ = if self.negate { shade } else { 1.0 - shade };
        match self.mode {
            Mode::Trinary => self.threshold(occ).unwrap_or(-1),
            Mode::Scale if alpha != MAX_RGB => -1,
            Mode::Scale => self.threshold(occ).unwrap_or_else(|| {
                // With equal thresholds this is 0/0; `as` turns NaN into 0, which is also
                // what the C++ double → int8_t conversion yields on x86-64.
                ((occ - self.free) / (self.occupied - self.free) * 100.0).round_ties_even() as i8
            }),
            Mode::Raw => {
                let v = (shade * 255.0).round();
                if (0.0..=100.0).contains(&v) {
                    v as i8
                } else {
                    -1
                }
            }
        }
    }

    fn threshold(&self, occ: f64) -> Option<i8> {
        if self.occupied < occ {
            Some(100)
        } else if occ < self.free {
            Some(0)
        } else {
            None
        }
    }

    /// The cell value of an opaque grey pixel of quantum `q`.
    pub(super) fn grey(&self, q: u16) -> i8 {
        self.cell(3 * u32::from(q), MAX_RGB)
    }

    /// Cell values of opaque grey samples `0..=maxval`, indexed by sample.
    pub(super) fn grey_table(&self, maxval: u16) -> Vec<i8> {
        (0..=maxval)
            .map(|v| self.grey(to_quantum(v, maxval)))
            .collect()
    }
}

/// Cell values as written: anything outside 0…100 is unknown.
pub(super) fn normalise(v: i8) -> i8 {
    if (0..=100).contains(&v) { v } else { -1 }
}

/// Index of a normalised cell value in per-value tables.
fn slot(v: i8) -> usize {
    usize::try_from(i16::from(v) + 1).unwrap_or(0)
}

/// The grey sample to write for each cell value, at a bit depth that reproduces the map.
pub(super) struct Levels {
    /// 255 or 65535.
    pub(super) maxval: u16,
    /// Sample per [`slot`].
    samples: [u16; 102],
}

impl Levels {
    /// Levels for `data` under `meta`. With `unknown_has_alpha` unknown cells are written
    /// transparent, so they need no grey level.
    pub(super) fn new(meta: &MapMeta, data: &[i8], unknown_has_alpha: bool) -> Self {
        let mut needed = [false; 102];
        for &v in data {
            needed[slot(normalise(v))] = true;
        }
        if unknown_has_alpha {
            needed[0] = false;
        }
        let classifier = Classifier::new(meta, false);
        let eight = Self::at_depth(meta, &classifier, 255);
        if needed
            .iter()
            .zip(&eight.exact)
            .all(|(&need, &exact)| !need || exact)
        {
            return eight.levels;
        }
        Self::at_depth(meta, &classifier, u16::MAX).levels
    }

    fn at_depth(meta: &MapMeta, classifier: &Classifier, maxval: u16) -> Chosen {
        let table = classifier.grey_table(maxval);
        // First and last sample reading back as each value (each one's samples are
        // contiguous: the value only grows, or only shrinks, with brightness).
        let mut range: [Option<(u16, u16)>; 102] = [None; 102];
        for (sample, &v) in (0..=maxval).zip(&table) {
            let r = &mut range[slot(v)];
            *r = Some(r.map_or((sample, sample), |(first, _)| (first, sample)));
        }
        let decodes_to = |sample: u16, v: i8| table.get(usize::from(sample)) == Some(&v);
        let pick = |v: i8| -> Option<u16> {
            let preferred = preferred(meta, v).map(|p| u16::from(p) * (maxval / 255));
            if let Some(p) = preferred.filter(|&p| decodes_to(p, v)) {
                return Some(p);
            }
            let (first, last) = range[slot(v)]?;
            let middle = first + (last - first) / 2;
            Some(if decodes_to(middle, v) { middle } else { first })
        };
        let mut samples = [0; 102];
        let mut exact = [false; 102];
        for v in -1..=100 {
            let (found, sample) = match pick(v) {
                Some(s) => (true, s),
                None => (
                    false,
                    pick(substitute(v, |w| range[slot(w)].is_some())).unwrap_or(0),
                ),
            };
            samples[slot(v)] = sample;
            exact[slot(v)] = found;
        }
        Chosen {
            levels: Levels { maxval, samples },
            exact,
        }
    }

    /// The sample to write for cell value `v`.
    pub(super) fn sample(&self, v: i8) -> u16 {
        self.samples[slot(normalise(v))]
    }
}

struct Chosen {
    levels: Levels,
    /// Whether each value's sample reads back as that value.
    exact: [bool; 102],
}

/// The 8-bit level written for `v` when it reads back right (see the module docs' table).
fn preferred(meta: &MapMeta, v: i8) -> Option<u8> {
    let mirror = |p: u8| if meta.negate { 255 - p } else { p };
    match (meta.mode, v) {
        (Mode::Trinary | Mode::Scale, 100) => Some(mirror(0)),
        (Mode::Trinary, 0) => Some(mirror(254)),
        (Mode::Trinary, -1) => Some(mirror(205)),
        (Mode::Scale, 0) => Some(mirror(255)),
        (Mode::Raw, -1) => Some(255),
        (Mode::Raw, v) => u8::try_from(v).ok(),
        (Mode::Trinary | Mode::Scale, _) => None,
    }
}

/// The value written instead of `v` when no pixel reads back as `v`. Unknown where it
/// exists, rather than a guess that could turn an obstacle free; otherwise the nearest
/// value (ties to the more occupied), and for unknown itself the most occupied one.
fn substitute(v: i8, exists: impl Fn(i8) -> bool) -> i8 {
    (-1..=100)
        .filter(|&w| exists(w))
        .min_by_key(|&w| {
            let (v, w) = (i32::from(v), i32::from(w));
            if v == -1 {
                (0, 0, -w)
            } else {
                (i32::from(w != -1), (w - v).abs(), -w)
            }
        })
        .unwrap_or(-1)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn meta(mode: Mode, negate: bool, occupied: f64, free: f64) -> MapMeta {
        MapMeta {
            image: "m.pgm".into(),
            resolution: 0.05,
            origin: [0.0; 3],
            negate,
            occupied_thresh: occupied,
            free_thresh: free,
            mode,
        }
    }

    #[test]
    fn eight_bit_quanta_are_257_apart() {
        assert_eq!(to_quantum(0, 255), 0);
        assert_eq!(to_quantum(1, 255), 257);
        assert_eq!(to_quantum(255, 255), u16::MAX);
        assert_eq!(to_quantum(1, 1), u16::MAX);
        assert_eq!(to_quantum(1000, 65535), 1000);
    }

    #[test]
    fn trinary_matches_map_saver_levels() {
        let c = Classifier::new(&meta(Mode::Trinary, false, 0.65, 0.196), false);
        let t = c.grey_table(255);
        assert_eq!((t[0], t[254], t[205]), (100, 0, -1));
        // Alpha is averaged in: opaque black has shade 0.25, occ 0.75.
        let matte = Classifier::new(&meta(Mode::Trinary, false, 0.65, 0.196), true);
        assert_eq!(matte.cell(0, MAX_RGB), 100);
        assert_eq!(matte.cell(0, 0), 100);
        let white = 3 * u32::from(MAX_RGB);
        assert_eq!(matte.cell(white, MAX_RGB), 0);
        // Transparent white: shade 0.75, occ 0.25, between the thresholds.
        assert_eq!(matte.cell(white, 0), -1);
    }

    #[test]
    fn scale_levels_and_alpha() {
        let c = Classifier::new(&meta(Mode::Scale, false, 0.65, 0.196), true);
        assert_eq!(c.cell(3 * 40000, MAX_RGB - 1), -1);
        assert_eq!(c.grey(0), 100);
        assert_eq!(c.grey(MAX_RGB), 0);
        let q = to_quantum(140, 255); // occ ≈ 0.451
        assert_eq!(
            c.grey(q),
            ((1.0 - 140.0 / 255.0 - 0.196) / (0.65 - 0.196) * 100.0_f64).round() as i8
        );
        let equal = Classifier::new(&meta(Mode::Scale, true, 0.0, 0.0), false);
        assert_eq!(equal.grey(0), 0);
    }

    #[test]
    fn raw_reads_the_sample() {
        let c = Classifier::new(&meta(Mode::Raw, true, 0.65, 0.196), false);
        let t = c.grey_table(255);
        assert!((0..=100).all(|v| t[v] == v as i8));
        assert!(t[101..].iter().all(|&v| v == -1));
    }

    #[test]
    fn levels_fall_back_to_sixteen_bits_and_substitutes() {
        let m = meta(Mode::Trinary, false, 0.5 + 1e-5, 0.5 - 1e-5);
        let levels = Levels::new(&m, &[-1, 0, 100], false);
        assert_eq!(levels.maxval, u16::MAX);
        let c = Classifier::new(&m, false);
        assert_eq!(c.grey(levels.sample(-1)), -1);
        // occupied_thresh = 1: nothing is occupied, 100 is written as unknown.
        let m = meta(Mode::Trinary, false, 1.0, 0.2);
        let levels = Levels::new(&m, &[100], false);
        let c = Classifier::new(&m, false);
        assert_eq!(c.grey(to_quantum(levels.sample(100), levels.maxval)), -1);
        assert_eq!(substitute(-1, |w| w >= 0), 100);
        assert_eq!(substitute(50, |w| w == -1 || w == 0 || w == 100), -1);
        assert_eq!(substitute(50, |w| w == 0 || w == 49 || w == 51), 51);
    }
}
