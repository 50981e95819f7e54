//! Any bytes into the trace reader (MCAP and .db3 bags): no panic. Seed the corpus with the
//! files in crates/trace/tests/data to start from real bags.

#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|bytes: &[u8]| {
    let _ = trace::read_trace(bytes, &trace::ReadOptions::default());
});
