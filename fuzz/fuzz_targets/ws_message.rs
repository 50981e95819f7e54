//! Any text into the web app's message check: no panic, and an accepted drive message is in
//! range.

#![no_main]

use libfuzzer_sys::fuzz_target;
use serve::protocol::ClientMessage;

fuzz_target!(|bytes: &[u8]| {
    if let Ok(text) = std::str::from_utf8(bytes)
        && let Ok(ClientMessage::Drive { forward, turn }) = ClientMessage::parse(text)
    {
        assert!((0.0..=1.0).contains(&forward) && (-1.0..=1.0).contains(&turn));
    }
});
