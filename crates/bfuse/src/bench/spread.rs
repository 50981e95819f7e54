//! The spread of a benchmark: every figure is reported as the minimum, median and maximum
//! of its passes, and `--processes N` runs the benchmark in N fresh processes, because a
//! process's memory placement (pages, their alignment, huge pages or not) is decided once
//! per process and can move a figure more than any pass-to-pass noise.

use crate::clock::Elapsed;
use anyhow::{Context, Result, bail};
use std::ffi::OsString;
use std::process::{Command, Stdio};

/// The figure of the on-CPU shares of a benchmark's passes.
pub fn share_figure(passes: &[Elapsed]) -> Figure {
    Figure {
        label: "on-CPU share",
        unit: "% of wall time",
        decimals: 0,
        values: passes.iter().map(Elapsed::share).collect(),
    }
}

/// One measured quantity over a benchmark's passes.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// What was measured, e.g. `ray casting`.
    pub label: &'static str,
    /// Its unit, e.g. `M rays/s`.
    pub unit: &'static str,
    /// Decimals printed.
    pub decimals: usize,
    /// One value per pass, in the unit.
    pub values: Vec<f64>,
}

/// Minimum, median and maximum of a non-empty list.
fn min_median_max(values: &[f64]) -> (f64, f64, f64) {
    let mut sorted = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    let n = sorted.len();
    let median = if n % 2 == 1 {
        sorted[n / 2]
    } else {
        0.5 * (sorted[n / 2 - 1] + sorted[n / 2])
    };
    (sorted[0], median, sorted[n - 1])
}

fn passes(n: usize) -> &'static str {
    if n == 1 { "pass" } else { "passes" }
}

impl std::fmt::Display for Figure {
    /// `ray casting: min 9.80, median 10.05, max 10.20 M rays/s over 5 passes`
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let (min, median, max) = min_median_max(&self.values);
        let d = self.decimals;
        write!(
            f,
            "{}: min {min:.d$}, median {median:.d$}, max {max:.d$} {} over {} {}",
            self.label,
            self.unit,
            self.values.len(),
            passes(self.values.len())
        )
    }
}

/// A figure line as a child process printed it: label, unit, median and its decimals.
#[derive(Debug, Clone, PartialEq)]
struct Printed {
    label: String,
    unit: String,
    median: f64,
    decimals: usize,
}

/// Reads back a line [`Figure`]'s `Display` wrote; `None` for any other line.
fn parse_figure(line: &str) -> Option<Printed> {
    let (label, rest) = line.split_once(": min ")?;
    let (_, rest) = rest.split_once(", median ")?;
    let (median, rest) = rest.split_once(", max ")?;
    let (_max, rest) = rest.split_once(' ')?;
    let (unit, _count) = rest.rsplit_once(" over ")?;
    Some(Printed {
        label: label.to_string(),
        unit: unit.to_string(),
        median: median.parse().ok()?,
        decimals: median.split_once('.').map_or(0, |(_, frac)| frac.len()),
    })
}

/// The command line of this process without its `--processes` option, so a child runs the
/// same benchmark once.
fn child_args(args: impl Iterator<Item = OsString>) -> Vec<OsString> {
    let mut out = Vec::new();
    let mut args = args.peekable();
    while let Some(arg) = args.next() {
        if arg == "--processes" {
            args.next();
        } else if !arg.to_string_lossy().starts_with("--processes=") {
            out.push(arg);
        }
    }
    out
}

/// Runs this very benchmark in `n` fresh processes, one after the other (each inherits this
/// process's CPU affinity, so `taskset -c 1 bfuse bench … --processes 10` pins them all),
/// prints the first one's description, each process's medians, then their spread.
pub fn across_processes(n: usize) -> Result<()> {
    let exe = std::env::current_exe().context("finding the bfuse executable to re-run")?;
    let args = child_args(std::env::args_os().skip(1));
    let mut figures: Vec<(Printed, Vec<f64>)> = Vec::new();
    for i in 1..=n {
        let output = Command::new(&exe)
            .args(&args)
            .stdin(Stdio::null())
            .stderr(Stdio::inherit())
            .output()
            .with_context(|| format!("starting benchmark process {i} of {n}"))?;
        if !output.status.success() {
            bail!("benchmark process {i} of {n} failed ({})", output.status);
        }
        let text = String::from_utf8_lossy(&output.stdout);
        let mut medians = Vec::new();
        for line in text.lines() {
            match parse_figure(line) {
                Some(printed) => medians.push(printed),
                None if i == 1 => println!("{line}"),
                None => {}
            }
        }
        if i == 1 {
            figures = medians.iter().map(|p| (p.clone(), Vec::new())).collect();
        }
        let same = medians.len() == figures.len()
            && medians
                .iter()
                .zip(&figures)
                .all(|(a, (b, _))| a.label == b.label);
        if !same {
            bail!("benchmark process {i} of {n} printed other figures than the first");
        }
        let summary: Vec<String> = medians
            .iter()
            .map(|p| format!("{} {:.*} {}", p.label, p.decimals, p.median, p.unit))
            .collect();
        println!("process {i}/{n}: {} (medians)", summary.join(", "));
        for (p, (_, values)) in medians.iter().zip(&mut figures) {
            values.push(p.median);
        }
    }
    for (p, values) in &figures {
        let (min, median, max) = min_median_max(values);
        let d = p.decimals;
        // Rates or times per item alike, min/max is the slowest's speed over the fastest's.
        let ratio = if p.unit.starts_with('%') {
            String::new()
        } else {
            format!("; slowest/fastest {:.2}", min / max)
        };
        println!(
            "{} across {n} processes: min {min:.d$}, median {median:.d$}, max {max:.d$} {}{ratio}",
            p.label, p.unit,
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_figure_line_reads_back_with_its_median_and_unit() {
        let figure = Figure {
            label: "ray casting",
            unit: "M rays/s",
            decimals: 2,
            values: vec![10.2, 9.8, 10.05, 2.6],
        };
        let line = figure.to_string();
        assert_eq!(
            line,
            "ray casting: min 2.60, median 9.93, max 10.20 M rays/s over 4 passes"
        );
        let printed = parse_figure(&line).expect("a figure line");
        assert_eq!(printed.label, "ray casting");
        assert_eq!(printed.unit, "M rays/s");
        assert_eq!(printed.decimals, 2);
        assert!((printed.median - 9.93).abs() < 1e-12);
        assert_eq!(
            parse_figure("map: office (400 × 300 cells at 0.05 m)"),
            None
        );
    }

    #[test]
    fn the_median_of_an_odd_count_is_the_middle_value() {
        assert_eq!(min_median_max(&[3.0, 1.0, 2.0]), (1.0, 2.0, 3.0));
        assert_eq!(min_median_max(&[5.0]), (5.0, 5.0, 5.0));
    }

    #[test]
    fn children_run_without_the_processes_option() {
        let args = ["bench", "raycast", "--processes", "10", "--map", "office"]
            .map(OsString::from)
            .into_iter();
        assert_eq!(child_args(args), ["bench", "raycast", "--map", "office"]);
        let args = ["bench", "step", "--processes=3"]
            .map(OsString::from)
            .into_iter();
        assert_eq!(child_args(args), ["bench", "step"]);
    }
}
