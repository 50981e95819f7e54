//! A sweep run into its results folder, in words (`bfuse sweep`, `reproduce`): how many
//! controllers ran now and were there already, what their judged runs took, and each
//! demonstration's successes.

use experiment::sweep::{self, Effort, Swept};
use std::fmt::Write;

/// What running a sweep into its folder took.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Took {
    /// Controllers run now (the rest were in the folder already).
    pub ran: usize,
    /// What the judged runs of the controllers run now took.
    pub effort: Effort,
    /// Wall-clock seconds.
    pub seconds: f64,
    /// The process's CPU seconds, every thread (demonstrations and learning included).
    pub cpu_seconds: f64,
}

/// The sweep's summary, a line each: the controllers run now of the `subsets` per
/// demonstration, the simulated steps and the share of runs stopped early (if any ran),
/// then each demonstration's successes.
pub fn summary(swept: &Swept, subsets: usize, took: &Took) -> String {
    let mut s = String::new();
    let total = swept.demos.len() * subsets;
    let _ = writeln!(
        s,
        "{} controllers run now, {} of {total} in the folder; {:.1} s",
        took.ran,
        swept.results.len(),
        took.seconds
    );
    let effort = &took.effort;
    if effort.runs > 0 {
        let _ = writeln!(
            s,
            "simulated {} steps in {} judged runs; {:.0}% of runs stopped early (verdict decided: stall, trap, spin or wrong turn)",
            effort.steps,
            effort.runs,
            100.0 * effort.stopped_early as f64 / effort.runs as f64
        );
        let _ = writeln!(
            s,
            "{:.0} simulated steps per core-second ({:.1} s of process CPU time, demonstrations and learning included)",
            effort.steps as f64 / took.cpu_seconds,
            took.cpu_seconds
        );
    }
    for demo in &swept.demos {
        let of_demo: Vec<_> = sweep::results_of(&swept.results, &demo.name).collect();
        let ok = of_demo.iter().filter(|r| r.success).count();
        let _ = writeln!(
            s,
            "  {:<11} {ok:>3} of {:>3} subsets succeed",
            demo.name,
            of_demo.len()
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_sweep_with_nothing_run_says_so_in_one_line() {
        let swept = Swept {
            demos: Vec::new(),
            results: Vec::new(),
        };
        let took = Took {
            ran: 0,
            effort: Effort::default(),
            seconds: 0.5,
            cpu_seconds: 0.5,
        };
        assert_eq!(
            summary(&swept, 93, &took),
            "0 controllers run now, 0 of 0 in the folder; 0.5 s\n"
        );
    }
}
