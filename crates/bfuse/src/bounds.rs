//! Flag values checked before any work starts: numbers, durations, counts, threads, the
//! preconditions, and the memory work would take.
//!
//! A count far past any use is a typing slip (`--particles 100000000`), and it should be
//! refused in one line before any work starts, not found out 20 GB later. Each limit says
//! its reason where it is defined.

use anyhow::{Result, anyhow, bail};
use behaviors::{PreconditionError, PrimitiveConfig};

/// More threads than this is a typing error, not a machine.
pub const MAX_THREADS: usize = 1024;

/// Refuses a count below 1 or above `max`, naming the flag and why the limit is there.
pub fn count(flag: &str, value: usize, max: usize, why: &str) -> Result<usize> {
    if value == 0 {
        bail!("--{flag}: must be at least 1, got 0");
    }
    if value > max {
        bail!("--{flag}: {value} is more than {max} ({why})");
    }
    Ok(value)
}

/// Parses "A,B" or "A,B,C" into finite numbers, naming the flag on error.
pub fn numbers<const N: usize>(flag: &str, text: &str) -> Result<[f64; N]> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    if parts.len() != N {
        bail!("--{flag}: expected {N} comma-separated numbers, got \"{text}\"");
    }
    let mut values = [0.0; N];
    for (value, part) in values.iter_mut().zip(&parts) {
        *value = match part.parse::<f64>() {
            Ok(v) if v.is_finite() => v,
            // "1e309" parses as infinity: a number, but too large for a double.
            Ok(v) if !v.is_nan() && !part.to_ascii_lowercase().contains("inf") => {
                bail!("--{flag}: {part} is out of range (at most about 1.8e308), in \"{text}\"")
            }
            _ => bail!("--{flag}: {part:?} is not a finite number, in \"{text}\""),
        };
    }
    Ok(values)
}

/// The longest run a command accepts, simulated seconds (a day: the run's poses and
/// metrics still fit comfortably in memory).
const MAX_DURATION: f64 = 86_400.0;

/// Refuses a duration shorter than one step, longer than [`MAX_DURATION`] or not a number.
pub fn check_duration(seconds: f64) -> Result<()> {
    if (robot::DT..=MAX_DURATION).contains(&seconds) {
        Ok(())
    } else {
        bail!(
            "--duration: must be between {} and {MAX_DURATION} simulated seconds, got {seconds}",
            robot::DT
        )
    }
}

/// `--dmax`'s setting, or a one-line error naming the flag.
pub fn dmax(text: &str) -> Result<learn::DmaxSetting> {
    text.parse().map_err(|e| anyhow!("--dmax: {e}"))
}

/// The preconditions `--dmax` and `--hysteresis` give, or a one-line error naming the flag.
pub fn preconditions(dmax: f64, hysteresis: f64) -> Result<PrimitiveConfig> {
    PrimitiveConfig::new(dmax, hysteresis).map_err(|e| {
        let flag = match e {
            PreconditionError::Hysteresis { .. } => "--hysteresis",
            _ => "--dmax",
        };
        anyhow!("{flag}: {e}")
    })
}

/// The perturbations `--recoveries RATE` asks for, or a one-line error naming the flag.
pub fn recoveries(rate: f64) -> Result<teacher::Recoveries> {
    teacher::Recoveries::per_minute(rate).map_err(|e| anyhow!("--recoveries: {e}"))
}

/// The cores of this machine.
pub fn cores() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// The threads to use: `--threads` checked (1 to [`MAX_THREADS`]), or all cores.
pub fn threads(requested: Option<usize>) -> Result<usize> {
    match requested {
        None => Ok(cores()),
        Some(n) => count(
            "threads",
            n,
            MAX_THREADS,
            &format!("this machine has {} cores", cores()),
        ),
    }
}

/// Memory this machine can still give, bytes, if the system says (Linux: MemAvailable).
fn available_memory() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

/// Refuses work that would need more than half the memory this machine has free (the
/// other half for the rest of the machine and for the estimate's slack).
pub fn check_memory(flag: &str, needed_bytes: u64) -> Result<()> {
    let Some(free) = available_memory() else {
        return Ok(());
    };
    if needed_bytes > free / 2 {
        bail!(
            "{flag}: would need about {}, more than half of the {} this machine has free; use fewer",
            gib(needed_bytes),
            gib(free)
        );
    }
    Ok(())
}

fn gib(bytes: u64) -> String {
    format!("{:.1} GiB", bytes as f64 / (1u64 << 30) as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_are_refused_at_zero_and_past_the_limit_with_the_reason() {
        assert_eq!(count("rays", 5, 10, "why").unwrap(), 5);
        assert_eq!(count("rays", 10, 10, "why").unwrap(), 10);
        let zero = count("rays", 0, 10, "why").unwrap_err().to_string();
        assert!(
            zero.contains("--rays") && zero.contains("at least 1"),
            "{zero}"
        );
        let big = count("rays", 11, 10, "the reason").unwrap_err().to_string();
        assert!(big.contains("11 is more than 10 (the reason)"), "{big}");
    }

    #[test]
    fn threads_default_to_the_cores_and_refuse_zero() {
        assert_eq!(threads(None).unwrap(), cores());
        assert!(threads(Some(0)).is_err());
        assert!(threads(Some(MAX_THREADS + 1)).is_err());
        assert_eq!(threads(Some(3)).unwrap(), 3);
    }

    #[test]
    fn memory_past_the_machine_is_refused() {
        if available_memory().is_some() {
            let e = check_memory("--particles", u64::MAX / 2).unwrap_err();
            assert!(e.to_string().contains("GiB"), "{e}");
            check_memory("--particles", 1024).unwrap();
        }
    }
}
