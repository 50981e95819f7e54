//! Any bytes into the image decoder under fuzzer-chosen settings: no panic, cell values in
//! range, and a decoded map written back (PNG, and PGM outside scale mode) reads back
//! identically. The thresholds are multiples of 1/255, under which every value that any
//! image yields also has a grey level, so exactness is the right oracle.
//!
//! Input: byte 0 = mode (bits 0–1) and negate (bit 2); bytes 1, 2 = thresholds × 255;
//! the rest = the image.

#![no_main]

use libfuzzer_sys::fuzz_target;
use world::mapfile::{MapMeta, Mode, OccupancyMap};

fuzz_target!(|input: &[u8]| {
    let [settings, a, b, image @ ..] = input else {
        return;
    };
    let mode = match settings & 3 {
        0 | 3 => Mode::Trinary,
        1 => Mode::Scale,
        _ => Mode::Raw,
    };
    let (a, b) = (f64::from(*a) / 255.0, f64::from(*b) / 255.0);
    let meta = MapMeta {
        image: "fuzz.png".into(),
        resolution: 0.05,
        origin: [0.0; 3],
        negate: settings & 4 != 0,
        occupied_thresh: a.max(b),
        free_thresh: a.min(b),
        mode,
    };
    let Ok(map) = OccupancyMap::from_image(meta.clone(), image) else {
        return;
    };
    assert_eq!(map.data.len(), map.width * map.height);
    assert!(map.data.iter().all(|v| (-1..=100).contains(v)));
    if mode == Mode::Trinary {
        assert!(map.data.iter().all(|v| [-1, 0, 100].contains(v)));
    }
    let png = map.to_png().expect("a decoded map has cells");
    assert_eq!(
        OccupancyMap::from_image(meta.clone(), &png).as_ref(),
        Ok(&map)
    );
    if mode != Mode::Scale {
        assert_eq!(
            OccupancyMap::from_image(meta, &map.to_pgm()).as_ref(),
            Ok(&map)
        );
    }
});
