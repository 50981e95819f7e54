//! Running controllers in the simulator and measuring what they do.
//!
//! [`run_episode`] drives a behavior network from a start pose for a number of simulated
//! seconds: each step the simulator senses, the network turns the percept into a heading,
//! the heading map of the robot turns that into a command, and the simulator moves. The
//! [`Episode`] keeps the trajectory and the [`RunMetrics`] of SPEC §10.
//!
//! [`teach`] closes the loop: the scripted teacher takes over where a learned controller errs,
//! and the controller learns again from the demonstration and the corrections.
//!
//! This crate reads no files and draws nothing; the binary does both.

pub mod analysis;
mod episode;
pub mod evidence;
pub mod fingerprint;
pub mod judge;
pub mod routes;
pub mod stalls;
pub mod store;
pub mod summary;
pub mod sweep;
pub mod teach;
pub mod verdict;

/// The fingerprint of the source that decides a verdict (world, robot, sim, behaviors,
/// trace, learn, teacher and experiment, and the lock file), made at build time.
const VERDICT_SOURCE: &str = env!("BFUSE_VERDICT_CODE");

/// The fingerprint of the code that decides a verdict: its source ([`VERDICT_SOURCE`]) and
/// the platform's math library, as it answers here. Results computed by other code are
/// stale; `f64::sin`, `atan2`, `exp` … come from the system's libm at run time, which the
/// lock file does not pin, so shards swept on nodes with another libc must not merge
/// unchecked.
pub fn verdict_code() -> &'static str {
    static CODE: std::sync::OnceLock<String> = std::sync::OnceLock::new();
    CODE.get_or_init(|| code_of(VERDICT_SOURCE, &libm_answers()))
}

/// The source fingerprint folded with the bits of the math library's answers.
fn code_of(source: &str, answers: &[f64]) -> String {
    let bits: Vec<u8> = answers
        .iter()
        .flat_map(|a| a.to_bits().to_le_bytes())
        .collect();
    fingerprint::hex(format!("{source} {}", fingerprint::hex(&bits)).as_bytes())
}

/// The platform's answers, on fixed arguments, for every libm function the verdict crates
/// call (`hypot`, `atan2`, `sin`, `cos`, `sin_cos`, `exp`, `ln`, `powf`; `powi` is
/// compiled in). The arguments pass through `black_box`, so the compiler cannot fold them
/// with its own libm at build time.
fn libm_answers() -> Vec<f64> {
    let mut answers = Vec::new();
    for i in 0..64 {
        let x = std::hint::black_box(i as f64 * 0.738_1 - 23.0);
        let y = std::hint::black_box(i as f64 * 0.311 + 0.05);
        let (s, c) = (x * 1e3).sin_cos();
        answers.extend([
            x.hypot(y),
            x.atan2(y),
            y.atan2(x),
            x.sin(),
            x.cos(),
            s,
            c,
            (x / 8.0).exp(),
            y.ln(),
            y.powf(x / 16.0),
        ]);
    }
    answers
}

pub use episode::{Episode, NetworkPilot, RunMetrics, run_episode};
pub use judge::{
    Failure, Judge, Judgement, JunctionPass, RunUntil, Task, Turn, judged_run, shown_style,
};

#[cfg(test)]
mod tests {
    use super::*;

    /// Results swept on a node whose libm answers one bit differently are refused: the
    /// verdict code covers the math library, not only the source.
    #[test]
    fn the_verdict_code_covers_the_platform_s_math_library() {
        let answers = libm_answers();
        assert_eq!(verdict_code(), code_of(VERDICT_SOURCE, &answers));
        assert_ne!(verdict_code(), VERDICT_SOURCE);
        for i in [0, answers.len() / 2, answers.len() - 1] {
            let mut other = answers.clone();
            other[i] = f64::from_bits(other[i].to_bits() ^ 1);
            assert_ne!(
                code_of(VERDICT_SOURCE, &other),
                verdict_code(),
                "answer {i}"
            );
        }
    }
}
