//! A stable 64-bit fingerprint (FNV-1a) for keying results on what decided them.
//!
//! Shared, as one source, by the crate and its build script (`include!`), which fingerprints
//! the code of every crate that decides a verdict.

/// FNV-1a's offset basis: the fingerprint of nothing.
pub const EMPTY: u64 = 0xcbf2_9ce4_8422_2325;

/// Folds `bytes` into the fingerprint `hash`.
pub fn fold(hash: u64, bytes: &[u8]) -> u64 {
    bytes.iter().fold(hash, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}

/// The fingerprint of `bytes`, as 16 hex digits.
pub fn hex(bytes: &[u8]) -> String {
    format!("{:016x}", fold(EMPTY, bytes))
}
