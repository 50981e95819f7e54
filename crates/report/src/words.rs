//! Numbers in words, as every table and message writes them: "1 step", "2 steps",
//! "3/5 (60%)", "1.25".

/// `n` and the noun, with an "s" unless `n` is 1 (every noun bfuse counts takes one).
pub fn count<N: TryInto<u64>>(n: N, noun: &str) -> String {
    let n: u64 = n.try_into().unwrap_or(u64::MAX);
    if n == 1 {
        format!("1 {noun}")
    } else {
        format!("{n} {noun}s")
    }
}

/// `a/n (p%)`, or `–` of nothing.
pub fn share(a: usize, n: usize) -> String {
    if n == 0 {
        "–".to_string()
    } else {
        format!("{a}/{n} ({:.0}%)", 100.0 * a as f64 / n as f64)
    }
}

/// Metres to the centimetre, or `–` where not measured.
pub fn metres(x: Option<f64>) -> String {
    x.map_or("–".to_string(), |v| format!("{v:.2}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_is_singular_and_every_other_count_plural() {
        assert_eq!(count(1usize, "step"), "1 step");
        assert_eq!(count(0u32, "step"), "0 steps");
        assert_eq!(count(2u64, "BAC"), "2 BACs");
    }

    #[test]
    fn shares_round_to_whole_percent_and_nothing_is_a_dash() {
        assert_eq!(share(2, 3), "2/3 (67%)");
        assert_eq!(share(0, 0), "–");
        assert_eq!(metres(None), "–");
    }
}
