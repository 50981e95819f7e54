//! JSON literals as a controller file writes them, through serde_json: strings escaped,
//! numbers in the shortest form that reads back to the same bits.

/// A JSON string literal.
pub(crate) fn text(s: &str) -> String {
    serde_json::Value::from(s).to_string()
}

/// A JSON number in shortest round-trip form (a controller holds only finite numbers).
pub(crate) fn number(x: f64) -> String {
    serde_json::Value::from(x).to_string()
}
