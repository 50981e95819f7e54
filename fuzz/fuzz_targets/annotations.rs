//! Any bytes into the annotations parser: no panic, and whatever parses writes back to itself.

#![no_main]

use libfuzzer_sys::fuzz_target;
use world::Annotations;

fuzz_target!(|bytes: &[u8]| {
    if let Ok(a) = Annotations::parse(bytes) {
        assert_eq!(Annotations::parse(a.to_json().as_bytes()).ok(), Some(a));
    }
});
