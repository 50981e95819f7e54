//! The map_server format: real maps, every image encoding, nav2's value rules, writing
//! back, and malformed input.

use std::path::Path;

use png::{BitDepth, ColorType};
use proptest::prelude::*;
use world::mapfile::{ImageFormat, MAX_SIDE, MapError, MapMeta, Mode, OccupancyMap};

const MAPS: [&str; 3] = [
    "basement_hallways_5cm",
    "basement_hallways_10cm",
    "hospital_section",
];
const MODES: [Mode; 3] = [Mode::Trinary, Mode::Scale, Mode::Raw];

fn data(name: &str) -> Vec<u8> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name);
    std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn load(stem: &str) -> OccupancyMap {
    let yaml = String::from_utf8(data(&format!("{stem}.yaml"))).unwrap();
    let meta = MapMeta::parse_yaml(&yaml).unwrap();
    let image = data(&meta.image);
    OccupancyMap::from_image(meta, &image).unwrap()
}

fn meta(mode: Mode, negate: bool, occupied_thresh: f64, free_thresh: f64) -> MapMeta {
    MapMeta {
        image: "test.pgm".into(),
        resolution: 0.05,
        origin: [0.0, 0.0, 0.0],
        negate,
        occupied_thresh,
        free_thresh,
        mode,
    }
}

fn trinary() -> MapMeta {
    meta(Mode::Trinary, false, 0.65, 0.196)
}

fn fraction(map: &OccupancyMap, value: i8) -> f64 {
    map.data.iter().filter(|&&v| v == value).count() as f64 / map.data.len() as f64
}

/// The cells as the image shows them: top row first.
fn image_order(map: &OccupancyMap) -> Vec<Vec<i8>> {
    map.data
        .chunks(map.width)
        .rev()
        .map(<[i8]>::to_vec)
        .collect()
}

fn decode(meta: MapMeta, bytes: &[u8]) -> OccupancyMap {
    OccupancyMap::from_image(meta, bytes).unwrap()
}

fn pgm_p5(width: usize, height: usize, maxval: u16, samples: &[u16]) -> Vec<u8> {
    let mut out = format!("P5\n# written by a test\n{width} {height}\n{maxval}\n").into_bytes();
    for &s in samples {
        if maxval > 255 {
            out.extend_from_slice(&s.to_be_bytes());
        } else {
            out.push(s as u8);
        }
    }
    out
}

fn pgm_p2(width: usize, height: usize, maxval: u16, samples: &[u16]) -> Vec<u8> {
    let mut out = format!("P2\n# comment\n{width} # the width\n{height}\n{maxval}\n");
    for row in samples.chunks(width) {
        let row: Vec<String> = row.iter().map(u16::to_string).collect();
        out.push_str(&row.join(" "));
        out.push_str("\n# a comment between rows\n");
    }
    out.into_bytes()
}

/// A PNG of the given format; `rows` hold the raw (packed) sample bytes.
fn png_bytes(
    width: u32,
    height: u32,
    color: ColorType,
    depth: BitDepth,
    rows: &[u8],
    palette: Option<&[u8]>,
    trns: Option<&[u8]>,
) -> Vec<u8> {
    let mut out = Vec::new();
    {
        let mut encoder = png::Encoder::new(&mut out, width, height);
        encoder.set_color(color);
        encoder.set_depth(depth);
        if let Some(p) = palette {
            encoder.set_palette(p.to_vec());
        }
        if let Some(t) = trns {
            encoder.set_trns(t.to_vec());
        }
        let mut writer = encoder.write_header().unwrap();
        writer.write_image_data(rows).unwrap();
        writer.finish().unwrap();
    }
    out
}

fn grey_png(width: u32, height: u32, samples: &[u8]) -> Vec<u8> {
    png_bytes(
        width,
        height,
        ColorType::Grayscale,
        BitDepth::Eight,
        samples,
        None,
        None,
    )
}

/// Packs one row of samples of `bits` bits each, most significant first.
fn pack(row: &[u8], bits: u8) -> Vec<u8> {
    let per_byte = 8 / bits as usize;
    row.chunks(per_byte)
        .map(|chunk| {
            chunk
                .iter()
                .enumerate()
                .fold(0u8, |acc, (i, &s)| acc | s << (8 - bits as usize * (i + 1)))
        })
        .collect()
}

fn round_trip(map: &OccupancyMap, image: &[u8]) -> OccupancyMap {
    let meta = MapMeta::parse_yaml(&map.to_yaml()).unwrap();
    decode(meta, image)
}

// ---- real maps ----------------------------------------------------------------------

#[test]
fn real_maps_load_with_their_yaml() {
    let sizes = [(1200, 1200, 0.05), (600, 600, 0.1), (1086, 443, 0.0368)];
    for (stem, (w, h, res)) in MAPS.iter().zip(sizes) {
        let map = load(stem);
        assert_eq!((map.width, map.height), (w, h), "{stem}");
        assert_eq!(map.data.len(), w * h);
        assert_eq!(map.meta.resolution, res);
        assert_eq!(map.meta.image, format!("{stem}.png"));
        assert_eq!(
            (map.meta.occupied_thresh, map.meta.free_thresh),
            (0.65, 0.196)
        );
        assert!(!map.meta.negate);
        assert_eq!(map.meta.mode, Mode::Trinary);
    }
    assert_eq!(load("hospital_section").meta.origin, [-20.0, -8.15, 0.0]);
}

#[test]
fn basement_has_free_occupied_and_unknown_cells() {
    for stem in &MAPS[..2] {
        let map = load(stem);
        let (free, occupied, unknown) =
            (fraction(&map, 0), fraction(&map, 100), fraction(&map, -1));
        // A SLAM map of corridors: mostly unexplored, thin walls around the free space.
        assert!((0.10..0.30).contains(&free), "{stem}: free {free}");
        assert!(
            (0.003..0.05).contains(&occupied),
            "{stem}: occupied {occupied}"
        );
        assert!((0.6..0.9).contains(&unknown), "{stem}: unknown {unknown}");
        assert!((free + occupied + unknown - 1.0).abs() < 1e-12);
    }
    let (fine, coarse) = (load(MAPS[0]), load(MAPS[1]));
    assert!((fraction(&fine, 0) - fraction(&coarse, 0)).abs() < 0.02);
}

#[test]
fn hospital_is_a_line_drawing() {
    let map = load("hospital_section");
    assert_eq!(fraction(&map, -1), 0.0);
    assert!(fraction(&map, 0) > 0.9);
    assert!(fraction(&map, 100) > 0.01);
}

#[test]
fn real_maps_round_trip_in_every_mode() {
    for stem in MAPS {
        let yaml = String::from_utf8(data(&format!("{stem}.yaml"))).unwrap();
        let image = data(&format!("{stem}.png"));
        for mode in MODES {
            for negate in [false, true] {
                let mut meta = MapMeta::parse_yaml(&yaml).unwrap();
                meta.mode = mode;
                meta.negate = negate;
                let map = decode(meta, &image);
                // A grey PNG has no alpha, so even scale mode has no unknown cells here
                // and the PGM holds everything.
                assert_eq!(
                    round_trip(&map, &map.to_pgm()),
                    map,
                    "{stem} {mode:?} {negate} pgm"
                );
                assert_eq!(
                    round_trip(&map, &map.to_png().unwrap()),
                    map,
                    "{stem} {mode:?} png"
                );
            }
        }
    }
}

#[test]
fn written_real_map_uses_map_saver_levels() {
    let map = load("basement_hallways_10cm");
    let pgm = map.to_pgm();
    let header = b"P5\n600 600\n255\n";
    assert_eq!(&pgm[..header.len()], header);
    let mut levels: Vec<u8> = pgm[header.len()..].to_vec();
    levels.sort_unstable();
    levels.dedup();
    assert_eq!(levels, [0, 205, 254]);
}

// ---- encodings ----------------------------------------------------------------------

/// A 16 × 4 picture with every 16th grey level plus black and white.
fn test_picture() -> (usize, usize, Vec<u8>) {
    let mut samples: Vec<u8> = (0..=255u8).step_by(5).collect();
    samples.extend([0, 1, 89, 90, 204, 205, 254, 255, 100, 101, 127, 128]);
    samples.truncate(64);
    (16, 4, samples)
}

#[test]
fn p2_p5_and_png_of_one_picture_decode_alike() {
    let (w, h, samples) = test_picture();
    let wide: Vec<u16> = samples.iter().map(|&s| u16::from(s)).collect();
    let as_16: Vec<u16> = samples.iter().map(|&s| u16::from(s) * 257).collect();
    let images = [
        pgm_p2(w, h, 255, &wide),
        pgm_p5(w, h, 255, &wide),
        grey_png(w as u32, h as u32, &samples),
        pgm_p5(w, h, 65535, &as_16),
        pgm_p2(w, h, 65535, &as_16),
    ];
    for mode in MODES {
        for negate in [false, true] {
            let m = meta(mode, negate, 0.65, 0.196);
            let maps: Vec<OccupancyMap> = images.iter().map(|i| decode(m.clone(), i)).collect();
            for other in &maps[1..] {
                assert_eq!(other, &maps[0], "{mode:?} {negate}");
            }
        }
    }
}

#[test]
fn value_rules_follow_nav2() {
    let (w, h, samples) = test_picture();
    let png = grey_png(w as u32, h as u32, &samples);
    for mode in MODES {
        for negate in [false, true] {
            let (occupied_thresh, free_thresh) = (0.65, 0.196);
            let map = decode(meta(mode, negate, occupied_thresh, free_thresh), &png);
            let cells: Vec<i8> = image_order(&map).concat();
            for (&s, &cell) in samples.iter().zip(&cells) {
                let shade = f64::from(s) / 255.0;
                let occ = if negate { shade } else { 1.0 - shade };
                let expected = match mode {
                    Mode::Raw if s <= 100 => s as i8,
                    Mode::Raw => -1,
                    _ if occ > occupied_thresh => 100,
                    _ if occ < free_thresh => 0,
                    Mode::Trinary => -1,
                    _ => ((occ - free_thresh) / (occupied_thresh - free_thresh) * 100.0).round()
                        as i8,
                };
                assert_eq!(cell, expected, "{mode:?} negate {negate} sample {s}");
            }
        }
    }
}

#[test]
fn sixteen_bit_pgm_resolves_what_eight_bits_cannot() {
    // occ = 1 − v/65535 crosses 0.65 between 22937 and 22938.
    let samples = [0, 22937, 22938, 30000, 52000, 52694, 65535, 12345];
    let expected = [100, 100, -1, -1, -1, 0, 0, 100];
    for image in [pgm_p5(4, 2, 65535, &samples), pgm_p2(4, 2, 65535, &samples)] {
        let map = decode(trinary(), &image);
        assert_eq!(image_order(&map).concat(), expected);
    }
    let rows: Vec<u8> = samples.iter().flat_map(|s| s.to_be_bytes()).collect();
    let png = png_bytes(
        4,
        2,
        ColorType::Grayscale,
        BitDepth::Sixteen,
        &rows,
        None,
        None,
    );
    assert_eq!(image_order(&decode(trinary(), &png)).concat(), expected);
}

#[test]
fn pgm_with_a_small_maxval_is_scaled() {
    // maxval 4: samples 0…4 are shades 0, .25, .5, .75, 1 (occ 1, .75, .5, .25, 0).
    let map = decode(trinary(), &pgm_p2(5, 1, 4, &[0, 1, 2, 3, 4]));
    assert_eq!(map.data, [100, 100, -1, -1, 0]);
}

#[test]
fn png_colour_types_decode_like_nav2() {
    let m = trinary();
    // RGB: the mean of the channels. Red has shade 1/3 (occ 0.67), cyan 2/3.
    let rgb = [255, 0, 0, 0, 255, 255, 255, 255, 255, 0, 0, 0];
    let png = png_bytes(4, 1, ColorType::Rgb, BitDepth::Eight, &rgb, None, None);
    assert_eq!(decode(m.clone(), &png).data, [100, -1, 0, 100]);

    // RGBA in trinary: alpha is averaged in (nav2: "to preserve existing behavior").
    let rgba = [
        255, 255, 255, 255, 255, 255, 255, 0, 0, 0, 0, 255, 0, 0, 0, 0,
    ];
    let png = png_bytes(4, 1, ColorType::Rgba, BitDepth::Eight, &rgba, None, None);
    assert_eq!(decode(m.clone(), &png).data, [0, -1, 100, 100]);
    // In scale mode any transparency is unknown, and alpha is not averaged.
    let scale = meta(Mode::Scale, false, 0.65, 0.196);
    assert_eq!(decode(scale.clone(), &png).data, [0, -1, 100, -1]);

    // Grey + alpha behaves as RGBA with equal channels.
    let ga = [255, 255, 255, 0, 0, 255, 0, 0];
    let png = png_bytes(
        4,
        1,
        ColorType::GrayscaleAlpha,
        BitDepth::Eight,
        &ga,
        None,
        None,
    );
    assert_eq!(decode(m.clone(), &png).data, [0, -1, 100, 100]);
    assert_eq!(decode(scale.clone(), &png).data, [0, -1, 100, -1]);
    let ga16: Vec<u8> = [65535u16, 65535, 65535, 65534]
        .iter()
        .flat_map(|s| s.to_be_bytes())
        .collect();
    let png = png_bytes(
        2,
        1,
        ColorType::GrayscaleAlpha,
        BitDepth::Sixteen,
        &ga16,
        None,
        None,
    );
    assert_eq!(decode(scale.clone(), &png).data, [0, -1]);

    // 1-bit: 0 black, 1 white. 2-bit: 0, 85, 170, 255. 4-bit: steps of 17.
    let low_depths: [(BitDepth, u8, &[u8], &[i8]); 3] = [
        (BitDepth::One, 1, &[0, 1, 0], &[100, 0, 100]),
        (BitDepth::Two, 2, &[0, 1, 2, 3], &[100, 100, -1, 0]),
        (BitDepth::Four, 4, &[0, 5, 9, 15], &[100, 100, -1, 0]),
    ];
    let mut png = Vec::new();
    for (depth, bits, levels, expected) in low_depths {
        let width = levels.len() as u32;
        png = png_bytes(
            width,
            1,
            ColorType::Grayscale,
            depth,
            &pack(levels, bits),
            None,
            None,
        );
        assert_eq!(decode(m.clone(), &png).data, expected, "{depth:?}");
    }
    // Raw mode on 4-bit grey: 5 × 17 = 85.
    let raw = meta(Mode::Raw, false, 0.65, 0.196);
    assert_eq!(decode(raw, &png).data, [0, 85, -1, -1]);

    // A palette: entries black, white, mid grey.
    let palette = [0, 0, 0, 255, 255, 255, 128, 128, 128];
    let png = png_bytes(
        3,
        1,
        ColorType::Indexed,
        BitDepth::Eight,
        &[2, 1, 0],
        Some(&palette),
        None,
    );
    assert_eq!(decode(m.clone(), &png).data, [-1, 0, 100]);
    // tRNS on grey becomes an alpha channel (GraphicsMagick's matte) as well.
    let png = png_bytes(
        2,
        1,
        ColorType::Grayscale,
        BitDepth::Eight,
        &[255, 0],
        None,
        Some(&[0, 0]),
    );
    assert_eq!(decode(scale, &png).data, [0, -1]);
}

/// CRC-32 as PNG chunks use it.
fn crc32(bytes: &[u8]) -> u32 {
    let mut crc = !0u32;
    for &b in bytes {
        crc ^= u32::from(b);
        for _ in 0..8 {
            crc = if crc & 1 == 1 {
                (crc >> 1) ^ 0xedb8_8320
            } else {
                crc >> 1
            };
        }
    }
    !crc
}

fn chunk(out: &mut Vec<u8>, kind: &[u8; 4], body: &[u8]) {
    out.extend((body.len() as u32).to_be_bytes());
    let start = out.len();
    out.extend(kind);
    out.extend(body);
    let crc = crc32(&out[start..]);
    out.extend(crc.to_be_bytes());
}

/// An Adam7-interlaced 8-bit grey PNG (the png crate writes none), its zlib stream made
/// of stored blocks.
fn interlaced_png(width: usize, height: usize, samples: &[u8]) -> Vec<u8> {
    const PASSES: [(usize, usize, usize, usize); 7] = [
        (0, 0, 8, 8),
        (4, 0, 8, 8),
        (0, 4, 4, 8),
        (2, 0, 4, 4),
        (0, 2, 2, 4),
        (1, 0, 2, 2),
        (0, 1, 1, 2),
    ];
    let mut raw = Vec::new();
    for (x0, y0, dx, dy) in PASSES {
        if x0 >= width || y0 >= height {
            continue;
        }
        for y in (y0..height).step_by(dy) {
            raw.push(0); // filter: none
            raw.extend((x0..width).step_by(dx).map(|x| samples[y * width + x]));
        }
    }
    let mut zlib = vec![0x78, 0x01];
    let blocks: Vec<&[u8]> = raw.chunks(65535).collect();
    for (i, block) in blocks.iter().enumerate() {
        zlib.push(u8::from(i + 1 == blocks.len()));
        let len = block.len() as u16;
        zlib.extend(len.to_le_bytes());
        zlib.extend((!len).to_le_bytes());
        zlib.extend(*block);
    }
    let (mut a, mut b) = (1u32, 0u32);
    for &byte in &raw {
        a = (a + u32::from(byte)) % 65521;
        b = (b + a) % 65521;
    }
    zlib.extend(((b << 16) | a).to_be_bytes());
    let mut out = b"\x89PNG\r\n\x1a\n".to_vec();
    let mut ihdr = Vec::new();
    ihdr.extend((width as u32).to_be_bytes());
    ihdr.extend((height as u32).to_be_bytes());
    ihdr.extend([8, 0, 0, 0, 1]); // 8-bit grey, deflate, adaptive filtering, Adam7
    chunk(&mut out, b"IHDR", &ihdr);
    chunk(&mut out, b"IDAT", &zlib);
    chunk(&mut out, b"IEND", &[]);
    out
}

#[test]
fn interlaced_png_decodes_like_a_plain_one() {
    for (w, h) in [(11, 9), (1, 1), (3, 17), (8, 8)] {
        let samples: Vec<u8> = (0..w * h).map(|i| (i * 37 % 256) as u8).collect();
        let interlaced = interlaced_png(w, h, &samples);
        let plain = grey_png(w as u32, h as u32, &samples);
        for mode in MODES {
            let m = meta(mode, false, 0.65, 0.196);
            assert_eq!(
                decode(m.clone(), &interlaced),
                decode(m, &plain),
                "{w} x {h} {mode:?}"
            );
        }
    }
}

#[test]
fn negate_swaps_black_and_white_but_not_raw() {
    let png = grey_png(3, 1, &[0, 255, 205]);
    assert_eq!(decode(trinary(), &png).data, [100, 0, -1]);
    assert_eq!(
        decode(meta(Mode::Trinary, true, 0.65, 0.196), &png).data,
        [0, 100, 100]
    );
    let raw_png = grey_png(2, 1, &[40, 255]);
    for negate in [false, true] {
        assert_eq!(
            decode(meta(Mode::Raw, negate, 0.65, 0.196), &raw_png).data,
            [40, -1]
        );
    }
}

#[test]
fn row_zero_is_the_bottom_of_the_picture() {
    // Only the top-left pixel is black.
    let mut samples = vec![255u8; 4 * 3];
    samples[0] = 0;
    let wide: Vec<u16> = samples.iter().map(|&s| u16::from(s)).collect();
    for image in [
        grey_png(4, 3, &samples),
        pgm_p5(4, 3, 255, &wide),
        pgm_p2(4, 3, 255, &wide),
    ] {
        let map = decode(trinary(), &image);
        let (x, y) = (0, map.height - 1);
        assert_eq!(map.data[y * map.width + x], 100);
        assert_eq!(map.data.iter().filter(|&&v| v == 100).count(), 1);
        // Writing keeps the picture the right way up.
        assert_eq!(map.to_pgm()[b"P5\n4 3\n255\n".len()], 0);
    }
}

// ---- writing ------------------------------------------------------------------------

#[test]
fn from_occupancy_round_trips_and_reports_obstacles() {
    let cells = [true, false, false, true, true, false];
    let map = OccupancyMap::from_occupancy(3, 2, 0.1, [1.0, 2.0, 0.5], &cells);
    assert_eq!(map.meta.mode, Mode::Trinary);
    assert_eq!(
        (map.meta.occupied_thresh, map.meta.free_thresh),
        (0.65, 0.196)
    );
    assert_eq!(map.occupied(false), cells);
    assert_eq!(round_trip(&map, &map.to_pgm()), map);
    assert_eq!(round_trip(&map, &map.to_png().unwrap()), map);
    // Unknown follows the policy; a scale-mode level blocks from 50 up, whatever the policy.
    let mut unknown = map.clone();
    unknown.data[1] = -1;
    unknown.data[2] = 50;
    unknown.data[5] = 49;
    assert_eq!(
        unknown.occupied(true),
        [true, true, true, true, true, false]
    );
    assert_eq!(
        unknown.occupied(false),
        [true, false, true, true, true, false]
    );
}

#[test]
fn yaml_is_written_in_map_saver_order() {
    let mut map = OccupancyMap::from_occupancy(1, 1, 0.05, [-20.0, -8.15, 0.0], &[false]);
    map.meta.image = "office.pgm".into();
    assert_eq!(
        map.to_yaml(),
        "image: \"office.pgm\"\nmode: trinary\nresolution: 0.05\norigin: [-20.0, -8.15, 0.0]\n\
         negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n"
    );
}

#[test]
fn scale_maps_keep_unknown_cells_in_png_only() {
    let mut m = meta(Mode::Scale, false, 0.65, 0.196);
    m.image = "scale.png".into();
    let map = OccupancyMap {
        meta: m,
        width: 4,
        height: 1,
        data: vec![-1, 0, 37, 100],
    };
    let png = map.to_png().unwrap();
    assert_eq!(round_trip(&map, &png), map);
    // A PGM has no alpha: unknown comes back as the most occupied value.
    assert_eq!(round_trip(&map, &map.to_pgm()).data, [100, 0, 37, 100]);
}

#[test]
fn scale_levels_need_sixteen_bits_when_thresholds_are_close() {
    let m = meta(Mode::Scale, false, 0.5, 0.49);
    let map = OccupancyMap {
        meta: m,
        width: 101,
        height: 1,
        data: (0..=100).collect(),
    };
    let pgm = map.to_pgm();
    assert!(pgm.starts_with(b"P5\n101 1\n65535\n"));
    assert_eq!(round_trip(&map, &pgm), map);
    assert_eq!(round_trip(&map, &map.to_png().unwrap()), map);
}

#[test]
fn unreachable_values_are_written_conservatively() {
    // occupied_thresh = 1: no pixel is "more than 1" occupied, so 100 becomes unknown.
    let map = OccupancyMap {
        meta: meta(Mode::Trinary, false, 1.0, 0.196),
        width: 3,
        height: 1,
        data: vec![100, 0, -1],
    };
    assert_eq!(round_trip(&map, &map.to_pgm()).data, [-1, 0, -1]);
    // Values outside −1…100 are unknown.
    let odd = OccupancyMap {
        data: vec![-7, 101, 0],
        ..map.clone()
    };
    assert_eq!(round_trip(&odd, &map.to_pgm()).data, [-1, 0, -1]);
    assert_eq!(round_trip(&odd, &odd.to_pgm()).data, [-1, -1, 0]);
}

#[test]
fn empty_maps_have_no_png() {
    let map = OccupancyMap::from_occupancy(0, 3, 1.0, [0.0; 3], &[]);
    assert!(matches!(
        map.to_png(),
        Err(MapError::ZeroSize {
            width: 0,
            height: 3
        })
    ));
}

// ---- malformed input ----------------------------------------------------------------

const GOOD_YAML: &str = "image: map.pgm\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\nnegate: 0\n\
                         occupied_thresh: 0.65\nfree_thresh: 0.196\n";

fn yaml_error(text: &str) -> MapError {
    MapMeta::parse_yaml(text).expect_err(text)
}

#[test]
fn yaml_accepts_map_server_variants() {
    let mut expected = trinary();
    expected.image = "map.pgm".into();
    assert_eq!(MapMeta::parse_yaml(GOOD_YAML).unwrap(), expected);
    // Booleans, quoted numbers, a mode in capitals (nav2 lower-cases it), unknown keys.
    let v = MapMeta::parse_yaml(&format!(
        "{}mode: Scale\nextra_key: [1, 2]\n",
        GOOD_YAML
            .replace("negate: 0", "negate: true")
            .replace("0.05", "\"0.05\"")
    ))
    .unwrap();
    assert_eq!((v.mode, v.negate, v.resolution), (Mode::Scale, true, 0.05));
    let raw = MapMeta::parse_yaml(&format!("{GOOD_YAML}mode: raw\n")).unwrap();
    assert_eq!(raw.mode, Mode::Raw);
    let quoted = MapMeta::parse_yaml(&GOOD_YAML.replace("negate: 0", "negate: \"1\"")).unwrap();
    assert!(quoted.negate);
    let ints = MapMeta::parse_yaml(&GOOD_YAML.replace("[0.0, 0.0, 0.0]", "[1, -2, 3]")).unwrap();
    assert_eq!(ints.origin, [1.0, -2.0, 3.0]);
    let flow = "{image: m.png, resolution: 1, origin: [0, 0, 0], negate: false, \
                occupied_thresh: 1, free_thresh: 0}";
    assert_eq!(MapMeta::parse_yaml(flow).unwrap().occupied_thresh, 1.0);
}

#[test]
fn missing_keys_are_named() {
    for key in [
        "image",
        "resolution",
        "origin",
        "negate",
        "occupied_thresh",
        "free_thresh",
    ] {
        let text: String = GOOD_YAML
            .lines()
            .filter(|l| !l.starts_with(&format!("{key}:")))
            .map(|l| format!("{l}\n"))
            .collect();
        let e = yaml_error(&text);
        assert_eq!(e, MapError::MissingField { field: key });
        assert_eq!(e.to_string(), format!("{key}: required key is missing"));
    }
}

#[test]
fn bad_values_are_named() {
    let cases = [
        ("0.05", "-0.05", "resolution: must be positive, got -0.05"),
        ("0.05", "0", "resolution: must be positive, got 0.0"),
        ("0.05", "abc", "resolution: expected a number, got \"abc\""),
        ("0.05", ".inf", "resolution: must be finite, got inf"),
        (
            "[0.0, 0.0, 0.0]",
            "[0.0, 0.0]",
            "origin: expected [x, y, yaw], got a sequence of 2",
        ),
        (
            "[0.0, 0.0, 0.0]",
            "[0.0, x, 0.0]",
            "origin: element 1: expected a number, got \"x\"",
        ),
        (
            "[0.0, 0.0, 0.0]",
            "{x: 1}",
            "origin: expected [x, y, yaw], got a mapping",
        ),
        (
            "negate: 0",
            "negate: 2",
            "negate: expected 0, 1, true or false, got 2",
        ),
        (
            "0.65",
            "1.5",
            "occupied_thresh: must be between 0 and 1, got 1.5",
        ),
        (
            "0.196",
            "-0.1",
            "free_thresh: must be between 0 and 1, got -0.1",
        ),
        (
            "0.196",
            "0.7",
            "free_thresh: must not exceed occupied_thresh (0.65), got 0.7",
        ),
        ("image: map.pgm", "image: \"\"", "image: must not be empty"),
        (
            "image: map.pgm",
            "image: 3",
            "image: expected a file name, got 3",
        ),
    ];
    for (from, to, message) in cases {
        let e = yaml_error(&GOOD_YAML.replacen(from, to, 1));
        assert!(matches!(e, MapError::InvalidField { .. }), "{e:?}");
        assert_eq!(e.to_string(), message);
    }
    let e = yaml_error(&format!("{GOOD_YAML}mode: ternary\n"));
    assert_eq!(
        e.to_string(),
        "mode: expected trinary, scale or raw, got \"ternary\""
    );
}

#[test]
fn text_that_is_not_a_mapping_is_a_yaml_error() {
    for text in [
        "just text",
        "- 1\n- 2",
        "{{{",
        "image: a\n---\nimage: b\n",
        "a: 1\na: 2\n",
    ] {
        let e = yaml_error(text);
        assert!(matches!(e, MapError::Yaml { .. }), "{text:?}: {e:?}");
        assert!(e.to_string().starts_with("yaml: "), "{e}");
    }
}

fn image_error(bytes: &[u8]) -> MapError {
    OccupancyMap::from_image(trinary(), bytes).expect_err("bad image accepted")
}

#[test]
fn unknown_formats_are_refused() {
    for bytes in [&b"GIF89a..."[..], b"", b"P6 1 1 255\n...", b"\x89PNX"] {
        let e = image_error(bytes);
        assert!(matches!(e, MapError::UnknownFormat { .. }), "{e:?}");
        assert!(e.to_string().starts_with("image: unknown format"), "{e}");
    }
    assert_eq!(
        image_error(b"GIF89a").to_string(),
        "image: unknown format: expected a PGM (P2, P5) or PNG signature, found [47 49 46 38 39 61]"
    );
}

#[test]
fn truncated_images_say_how_much_is_missing() {
    let mut p5 = b"P5\n1200 1200\n255\n".to_vec();
    p5.extend([0u8; 1000]);
    let e = image_error(&p5);
    assert_eq!(
        e,
        MapError::Truncated {
            format: ImageFormat::PgmBinary,
            expected: 1_440_000,
            found: 1000
        }
    );
    assert_eq!(
        e.to_string(),
        "image: truncated PGM: expected 1440000 bytes of pixels, found 1000"
    );

    let e = image_error(b"P5 2 2 65535\n\0\0\0\0\0\0\0");
    assert!(
        matches!(
            e,
            MapError::Truncated {
                expected: 8,
                found: 7,
                ..
            }
        ),
        "{e:?}"
    );

    let e = image_error(b"P2 3 2 255\n1 2 3\n4 5");
    assert_eq!(
        e.to_string(),
        "image: truncated ASCII PGM: expected 6 pixel values, found 5"
    );

    let png = data("basement_hallways_10cm.png");
    let e = image_error(&png[..png.len() / 2]);
    assert!(
        matches!(e, MapError::Truncated { format: ImageFormat::Png, expected: 360_000, found } if found < 360_000),
        "{e:?}"
    );
    // Cut inside the header chunks: the PNG decoder's own words.
    let e = image_error(&png[..40]);
    assert!(matches!(e, MapError::Png { .. }), "{e:?}");
    assert!(e.to_string().starts_with("image: invalid PNG: "), "{e}");
}

/// A PNG signature and an IHDR chunk claiming the given size (the CRC is not checked:
/// the size is refused before the decoder reads the chunk).
fn png_header(width: u32, height: u32) -> Vec<u8> {
    let mut out = b"\x89PNG\r\n\x1a\n\0\0\0\x0dIHDR".to_vec();
    out.extend(width.to_be_bytes());
    out.extend(height.to_be_bytes());
    out.extend([8, 0, 0, 0, 0, 0, 0, 0, 0]);
    out
}

#[test]
fn zero_size_is_refused() {
    for bytes in [&b"P5 0 5 255\n"[..], b"P2\n4 0\n255\n"] {
        let e = image_error(bytes);
        assert!(matches!(e, MapError::ZeroSize { .. }), "{e:?}");
        assert!(e.to_string().starts_with("image: zero size"), "{e}");
    }
    assert_eq!(
        image_error(&png_header(0, 7)),
        MapError::ZeroSize {
            width: 0,
            height: 7
        }
    );
}

#[test]
fn oversized_images_are_refused_before_allocating() {
    let max = MAX_SIDE as u64;
    let e = image_error(b"P5 20001 10 255\n");
    assert_eq!(
        e,
        MapError::TooLarge {
            width: 20001,
            height: 10,
            max
        }
    );
    assert_eq!(
        e.to_string(),
        "image: 20001 x 10 pixels exceeds the limit of 20000 x 20000"
    );
    let e = image_error(b"P2 10 99999999999999999999999999 255\n");
    assert!(matches!(e, MapError::TooLarge { .. }), "{e:?}");
    let e = image_error(&png_header(30_000, 30_000));
    assert_eq!(
        e,
        MapError::TooLarge {
            width: 30_000,
            height: 30_000,
            max
        }
    );
    // The largest size allowed, with no pixels: refused as truncated, allocating nothing.
    let e = image_error(b"P5 20000 20000 65535\n");
    assert!(
        matches!(
            e,
            MapError::Truncated {
                expected: 800_000_000,
                found: 0,
                ..
            }
        ),
        "{e:?}"
    );
}

#[test]
fn bad_headers_and_pixels_are_named() {
    let cases: [(&[u8], &str); 6] = [
        (b"P5", "image: bad PGM header: ends before the width"),
        (
            b"P5 3 x 255\n",
            "image: bad PGM header: height: expected a decimal number, found 'x'",
        ),
        (
            b"P2 3 3",
            "image: bad ASCII PGM header: ends before the maxval",
        ),
        (
            b"P5 1 1 70000\n\0",
            "image: bad PGM header: maxval must be 1…65535, got 70000",
        ),
        (
            b"P5x 1 1 255\n\0",
            "image: bad PGM header: the magic number must be followed by whitespace",
        ),
        (
            b"P5 1 1 255",
            "image: bad PGM header: expected one whitespace byte after maxval",
        ),
    ];
    for (bytes, message) in cases {
        let e = image_error(bytes);
        assert!(matches!(e, MapError::BadHeader { .. }), "{e:?}");
        assert_eq!(e.to_string(), message);
    }
    let e = image_error(b"P2 2 1 100\n50 101\n");
    assert_eq!(
        e.to_string(),
        "image: bad ASCII PGM pixel at column 1, row 0: value 101 exceeds maxval 100"
    );
    let e = image_error(b"P2 2 1 100\n50 z\n");
    assert!(matches!(e, MapError::BadPixel { x: 1, y: 0, .. }), "{e:?}");
    let e = image_error(b"P5 2 1 100\n\x05\xff");
    assert!(matches!(e, MapError::BadPixel { x: 1, .. }), "{e:?}");
    let mut png = grey_png(2, 2, &[0, 1, 2, 3]);
    let last = png.len() - 20;
    png[last] ^= 0xff;
    let e = image_error(&png);
    assert!(
        matches!(e, MapError::Png { .. } | MapError::Truncated { .. }),
        "{e:?}"
    );
}

// ---- properties ---------------------------------------------------------------------

fn any_mode() -> impl Strategy<Value = Mode> {
    prop_oneof![Just(Mode::Trinary), Just(Mode::Scale), Just(Mode::Raw)]
}

/// Any valid pair of thresholds, the edges 0 and 1 and equal ones included.
fn any_thresholds() -> impl Strategy<Value = (f64, f64)> {
    let p = prop_oneof![Just(0.0), Just(1.0), Just(0.5), 0.0..=1.0f64];
    (p.clone(), p).prop_map(|(a, b)| if a >= b { (a, b) } else { (b, a) })
}

/// Thresholds under which every cell value has a pixel (at 16 bits).
fn roomy_thresholds() -> impl Strategy<Value = (f64, f64)> {
    (0.51..0.99f64, 0.01..0.49f64)
}

fn any_meta(thresholds: impl Strategy<Value = (f64, f64)>) -> impl Strategy<Value = MapMeta> {
    (any_mode(), any::<bool>(), thresholds).prop_map(|(mode, negate, (occ, free))| {
        let mut m = meta(mode, negate, occ, free);
        m.image = "random.png".into();
        m
    })
}

const YAML_KEYS: [&str; 8] = [
    "image",
    "resolution",
    "origin",
    "negate",
    "occupied_thresh",
    "free_thresh",
    "mode",
    "x",
];

fn yamlish() -> impl Strategy<Value = String> {
    let value = prop_oneof![
        Just("0".to_string()),
        Just("[0, 1, 2]".to_string()),
        Just("[[[[[]]]]]".to_string()),
        Just("&a [*a]".to_string()),
        Just("scale".to_string()),
        Just(".nan".to_string()),
        "\\PC{0,12}",
        any::<f64>().prop_map(|x| format!("{x:?}")),
        any::<i64>().prop_map(|x| x.to_string()),
    ];
    prop::collection::vec((prop::sample::select(YAML_KEYS.to_vec()), value), 0..9)
        .prop_map(|kv| kv.into_iter().map(|(k, v)| format!("{k}: {v}\n")).collect())
}

fn small_png() -> Vec<u8> {
    png_bytes(3, 2, ColorType::Rgba, BitDepth::Eight, &[7; 24], None, None)
}

proptest! {
    // No regression files beside the test: a failure prints its minimal input.
    #![proptest_config(ProptestConfig { failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn yaml_parser_never_panics(text in "\\PC{0,200}", structured in yamlish()) {
        let _ = MapMeta::parse_yaml(&text);
        let _ = MapMeta::parse_yaml(&structured);
    }

    #[test]
    fn image_decoder_never_panics(
        tail in prop::collection::vec(any::<u8>(), 0..300),
        prefix in prop::sample::select(vec![&b""[..], b"P2 ", b"P5 ", b"P5 3 2 255\n", b"P2 3 2 65535\n", b"\x89PNG\r\n\x1a\n"]),
        flips in prop::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 0..4),
        m in any_meta(any_thresholds()),
    ) {
        let mut bytes = prefix.to_vec();
        bytes.extend(&tail);
        let _ = OccupancyMap::from_image(m.clone(), &bytes);
        // A real PNG with a few bytes changed reaches deeper into the decoder.
        let mut png = small_png();
        for (at, b) in &flips {
            let i = at.index(png.len());
            png[i] ^= b;
        }
        let _ = OccupancyMap::from_image(m, &png);
    }

    #[test]
    fn random_maps_round_trip(
        m in any_meta(roomy_thresholds()),
        (width, height, data) in (1usize..12, 1usize..12).prop_flat_map(|(w, h)| {
            (Just(w), Just(h), prop::collection::vec(-1i8..=100, w * h))
        }),
    ) {
        let mut map = OccupancyMap { meta: m, width, height, data };
        if map.meta.mode == Mode::Trinary {
            // Trinary holds only three values; others come back as one of them.
            let back = round_trip(&map, &map.to_pgm());
            prop_assert!(back.data.iter().all(|v| [-1, 0, 100].contains(v)));
            for v in &mut map.data {
                *v = [-1, 0, 100][v.rem_euclid(3) as usize];
            }
        }
        let png = map.to_png().unwrap();
        prop_assert_eq!(&round_trip(&map, &png), &map);
        if map.meta.mode != Mode::Scale || !map.data.contains(&-1) {
            prop_assert_eq!(&round_trip(&map, &map.to_pgm()), &map);
        }
    }

    #[test]
    fn decoded_images_round_trip_under_any_thresholds(
        m in any_meta(any_thresholds()),
        sixteen in any::<bool>(),
        (width, height, samples) in (1usize..10, 1usize..10).prop_flat_map(|(w, h)| {
            (Just(w), Just(h), prop::collection::vec(any::<u16>(), w * h))
        }),
    ) {
        let maxval = if sixteen { 65535 } else { 255 };
        let samples: Vec<u16> = samples.iter().map(|s| if sixteen { *s } else { s % 256 }).collect();
        let map = decode(m, &pgm_p5(width, height, maxval, &samples));
        prop_assert_eq!(&round_trip(&map, &map.to_pgm()), &map);
        prop_assert_eq!(&round_trip(&map, &map.to_png().unwrap()), &map);
    }

    #[test]
    fn meta_round_trips_through_yaml(
        m in any_meta(any_thresholds()),
        image in "\\PC{1,20}",
        resolution in prop_oneof![1e-300..1e300f64, Just(f64::MIN_POSITIVE), Just(5e-324)],
        origin in prop::array::uniform3(prop_oneof![any::<f64>().prop_filter("finite", |x| x.is_finite()), Just(-0.0)]),
    ) {
        let map = OccupancyMap {
            meta: MapMeta { image, resolution, origin, ..m },
            width: 0,
            height: 0,
            data: Vec::new(),
        };
        prop_assert_eq!(MapMeta::parse_yaml(&map.to_yaml()), Ok(map.meta.clone()));
    }
}
