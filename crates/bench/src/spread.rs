//! The spread of a benchmark across fresh processes (`--processes N`): a process's memory
//! placement (pages, their alignment, huge pages or not) is decided once per process and can
//! move a figure more than any pass-to-pass noise. The binary runs the processes; this module
//! says what to run them with and reads what they print.

use crate::figure::{Printed, min_median_max};
use std::ffi::OsString;

/// The command line of this process without its `--processes` option, so a child runs the
/// same benchmark once.
pub fn child_args(args: impl Iterator<Item = OsString>) -> Vec<OsString> {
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

/// A process printed other figures than the first one.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("benchmark process {process} of {of} printed other figures than the first")]
pub struct OtherFigures {
    /// The process, from 1.
    pub process: usize,
    /// Of how many.
    pub of: usize,
}

/// The medians of every process so far, figure by figure.
#[derive(Debug)]
pub struct Spread {
    processes: usize,
    seen: usize,
    figures: Vec<(Printed, Vec<f64>)>,
}

impl Spread {
    /// Expects `processes` outputs.
    pub fn new(processes: usize) -> Spread {
        Spread {
            processes,
            seen: 0,
            figures: Vec::new(),
        }
    }

    /// Takes the next process's output; the lines to print for it: the first process's
    /// description, then each process's medians in one line.
    pub fn add(&mut self, output: &str) -> Result<Vec<String>, OtherFigures> {
        self.seen += 1;
        let (i, n) = (self.seen, self.processes);
        let mut lines = Vec::new();
        let mut medians = Vec::new();
        for line in output.lines() {
            match Printed::parse(line) {
                Some(printed) => medians.push(printed),
                None if i == 1 => lines.push(line.to_string()),
                None => {}
            }
        }
        if i == 1 {
            self.figures = medians.iter().map(|p| (p.clone(), Vec::new())).collect();
        }
        let same = medians.len() == self.figures.len()
            && medians
                .iter()
                .zip(&self.figures)
                .all(|(a, (b, _))| a.label == b.label);
        if !same {
            return Err(OtherFigures { process: i, of: n });
        }
        let summary: Vec<String> = medians
            .iter()
            .map(|p| format!("{} {:.*} {}", p.label, p.decimals, p.median, p.unit))
            .collect();
        lines.push(format!("process {i}/{n}: {} (medians)", summary.join(", ")));
        for (p, (_, values)) in medians.iter().zip(&mut self.figures) {
            values.push(p.median);
        }
        Ok(lines)
    }

    /// The spread of the medians, a line per figure.
    pub fn summary(&self) -> Vec<String> {
        let n = self.seen;
        self.figures
            .iter()
            .map(|(p, values)| {
                let (min, median, max) = min_median_max(values);
                let d = p.decimals;
                // Rates or times per item alike, min/max is the slowest's speed over the
                // fastest's.
                let ratio = if p.unit.starts_with('%') {
                    String::new()
                } else {
                    format!("; slowest/fastest {:.2}", min / max)
                };
                format!(
                    "{} across {n} processes: min {min:.d$}, median {median:.d$}, max {max:.d$} {}{ratio}",
                    p.label, p.unit,
                )
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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

    #[test]
    fn the_spread_is_of_each_process_s_median_and_a_changed_figure_is_refused() {
        let mut spread = Spread::new(2);
        let first = spread
            .add("method: m\nrays: min 1.00, median 2.00, max 3.00 M/s over 3 passes\n")
            .unwrap();
        assert_eq!(first, ["method: m", "process 1/2: rays 2.00 M/s (medians)"]);
        let second = spread
            .add("method: m\nrays: min 3.00, median 4.00, max 5.00 M/s over 3 passes\n")
            .unwrap();
        assert_eq!(second, ["process 2/2: rays 4.00 M/s (medians)"]);
        assert_eq!(
            spread.summary(),
            ["rays across 2 processes: min 2.00, median 3.00, max 4.00 M/s; slowest/fastest 0.50"]
        );
        let mut changed = Spread::new(2);
        changed
            .add("a: min 1, median 1, max 1 s over 1 pass")
            .unwrap();
        assert_eq!(
            changed.add("b: min 1, median 1, max 1 s over 1 pass"),
            Err(OtherFigures { process: 2, of: 2 })
        );
    }
}
