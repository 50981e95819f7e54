//! Any bytes into the controller-file parser: no panic, and whatever parses writes back to
//! itself.

#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|bytes: &[u8]| {
    if let Ok(c) = behaviors::parse_controller(bytes) {
        assert_eq!(behaviors::parse_controller(c.to_json().as_bytes()).ok(), Some(c));
    }
});
