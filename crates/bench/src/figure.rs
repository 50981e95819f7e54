//! A benchmark's figure: one measured quantity over its passes, printed as the minimum,
//! median and maximum, and read back from a line so printed (for [`crate::spread`]).

use crate::clock::Elapsed;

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

impl Figure {
    /// The figure of the on-CPU shares of a benchmark's passes.
    pub fn share(passes: &[Elapsed]) -> Figure {
        Figure {
            label: "on-CPU share",
            unit: "% of wall time",
            decimals: 0,
            values: passes.iter().map(Elapsed::share).collect(),
        }
    }
}

/// Minimum, median and maximum of a non-empty list.
pub(crate) fn min_median_max(values: &[f64]) -> (f64, f64, f64) {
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

/// A figure line as a process printed it: label, unit, median and its decimals.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Printed {
    pub label: String,
    pub unit: String,
    pub median: f64,
    pub decimals: usize,
}

impl Printed {
    /// Reads back a line [`Figure`]'s `Display` wrote; `None` for any other line.
    pub fn parse(line: &str) -> Option<Printed> {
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
        let printed = Printed::parse(&line).expect("a figure line");
        assert_eq!(printed.label, "ray casting");
        assert_eq!(printed.unit, "M rays/s");
        assert_eq!(printed.decimals, 2);
        assert!((printed.median - 9.93).abs() < 1e-12);
        assert_eq!(
            Printed::parse("map: office (400 × 300 cells at 0.05 m)"),
            None
        );
    }

    #[test]
    fn the_median_of_an_odd_count_is_the_middle_value() {
        assert_eq!(min_median_max(&[3.0, 1.0, 2.0]), (1.0, 2.0, 3.0));
        assert_eq!(min_median_max(&[5.0]), (5.0, 5.0, 5.0));
    }
}
