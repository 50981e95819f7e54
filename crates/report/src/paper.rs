//! The paper's figures (SPEC §9), for the report to set ours beside.

/// Table I: two-type and three-type subsets that learned left-follow clockwise, and the
/// "14 others of 4 or more".
pub const PAIRS: usize = 2;
/// Table I's three-type subsets.
pub const TRIPLES: usize = 3;
/// Table I's "others of 4 or more".
pub const FOUR_OR_MORE: usize = 14;
/// Agreement of the other five demonstrations with left-follow clockwise.
pub const AGREEMENT: f64 = 0.95;

/// MLW / MRW by demonstration (clockwise and counter-clockwise are not told apart for the
/// wall-followers; centre-right is centre clockwise).
pub fn walls(demo: &str) -> Option<(f64, f64)> {
    match demo {
        "centre-cw" => Some((1.99, 2.13)),
        "centre-ccw" => Some((1.80, 2.03)),
        "right-cw" | "right-ccw" => Some((2.81, 1.68)),
        "left-cw" | "left-ccw" => Some((1.41, 3.13)),
        _ => None,
    }
}
