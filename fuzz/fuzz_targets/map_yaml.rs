//! Any text into the map YAML parser: no panic, and whatever parses writes back to itself.

#![no_main]

use libfuzzer_sys::fuzz_target;
use world::mapfile::{MapMeta, OccupancyMap};

fuzz_target!(|text: &str| {
    let Ok(meta) = MapMeta::parse_yaml(text) else {
        return;
    };
    let map = OccupancyMap {
        meta,
        width: 0,
        height: 0,
        data: Vec::new(),
    };
    assert_eq!(MapMeta::parse_yaml(&map.to_yaml()), Ok(map.meta));
});
