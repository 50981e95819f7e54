//! The report's charts and `bfuse learn --plot`'s: numbers from results and learning
//! reports, drawn by `draw::chart` in one style.

use behaviors::PrimitiveType;
use draw::chart::{Bars, Chart, Line, SERIES};
use experiment::evidence::Convergence;
use experiment::sweep::{self, ControllerResult};

/// Share of `a` in `n`, NaN when `n` is 0 (no bar).
fn ratio(a: usize, n: usize) -> f64 {
    if n == 0 {
        f64::NAN
    } else {
        a as f64 / n as f64
    }
}

/// For each demonstration, the share of its subsets of each size that succeed.
pub fn success_by_size(results: &[ControllerResult], demos: &[String]) -> Chart {
    let series = demos
        .iter()
        .zip(SERIES.iter().cycle())
        .map(|(demo, &colour)| Bars {
            label: demo.clone(),
            colour,
            values: (1..=8)
                .map(|size| {
                    let of_size: Vec<_> = sweep::results_of(results, demo)
                        .filter(|r| r.bits.count_ones() == size)
                        .collect();
                    ratio(of_size.iter().filter(|r| r.success).count(), of_size.len())
                })
                .collect(),
            spread: Vec::new(),
        })
        .collect();
    Chart::bars(
        "Success by subset size, per demonstration",
        "types in the subset",
        "share of subsets that succeed",
        (1..=8).map(|n| n.to_string()).collect(),
        series,
    )
    .y_range(0.0, 1.0)
}

/// For each type, the share of subsets holding it that succeed, against those without it
/// (over every demonstration swept).
pub fn type_effect(results: &[ControllerResult]) -> Chart {
    let share = |with: bool, i: usize| {
        let of: Vec<_> = results
            .iter()
            .filter(|r| (r.bits >> i & 1 == 1) == with)
            .collect();
        ratio(of.iter().filter(|r| r.success).count(), of.len())
    };
    let series = [(true, "with the type"), (false, "without it")]
        .into_iter()
        .zip(SERIES)
        .map(|((with, label), colour)| Bars {
            label: label.to_string(),
            colour,
            values: (0..PrimitiveType::ALL.len())
                .map(|i| share(with, i))
                .collect(),
            spread: Vec::new(),
        })
        .collect();
    Chart::bars(
        "Each type's effect: success of the subsets with it against those without it (all demonstrations)",
        "behavior type",
        "share of subsets that succeed",
        PrimitiveType::ALL
            .iter()
            .map(|t| t.name().to_string())
            .collect(),
        series,
    )
    .y_range(0.0, 1.0)
}

/// The learned weights of the BACs with the most steps (at most six, two or more active
/// primitives), each bar with its posterior spread.
pub fn weights(report: &learn::Report, title: &str) -> Chart {
    let mut bacs: Vec<&learn::BacReport> = report
        .nodes
        .iter()
        .flat_map(|n| &n.bacs)
        .filter(|b| b.weights.len() >= 2 && b.falls_back_to.is_none())
        .collect();
    bacs.sort_by(|a, b| b.steps.cmp(&a.steps).then(a.bac.cmp(&b.bac)));
    bacs.truncate(6);
    let mut primitives: Vec<String> = Vec::new();
    for p in behaviors::Primitive::ALL {
        if bacs
            .iter()
            .any(|b| b.weights.iter().any(|w| w.primitive == p.name()))
        {
            primitives.push(p.name().to_string());
        }
    }
    let series = bacs
        .iter()
        .zip(SERIES.iter().cycle())
        .map(|(b, &colour)| {
            let find = |p: &str| b.weights.iter().find(|w| w.primitive == p);
            Bars {
                label: format!("{} ({})", b.bac, crate::words::count(b.steps, "step")),
                colour,
                values: primitives
                    .iter()
                    .map(|p| find(p).map_or(f64::NAN, |w| w.weight))
                    .collect(),
                spread: primitives
                    .iter()
                    .map(|p| find(p).and_then(|w| w.spread).unwrap_or(0.0))
                    .collect(),
            }
        })
        .collect();
    Chart::bars(
        title,
        "primitive",
        "weight (± posterior spread; largest = 1)",
        primitives,
        series,
    )
}

/// The filter's weights for one BAC against the steps it was given.
pub fn convergence(c: &Convergence, title: &str) -> Chart {
    let lines = c
        .primitives
        .iter()
        .enumerate()
        .zip(SERIES.iter().cycle())
        .map(|((i, p), &colour)| Line {
            label: p.clone(),
            colour,
            points: c
                .estimates
                .iter()
                .map(|(n, w)| [*n as f64, w.get(i).copied().unwrap_or(f64::NAN)])
                .collect(),
        })
        .collect();
    Chart::lines(
        title,
        "steps of the BAC given to the filter",
        "learned weight (largest = 1)",
        lines,
        true,
    )
    .y_range(0.0, 1.0)
}

/// Upper edges of the heading error bins, degrees; the last bin is open.
const BINS: [f64; 8] = [1.0, 2.0, 4.0, 8.0, 16.0, 32.0, 64.0, 180.0];

/// Histograms of held-out heading errors, one series per demonstration.
pub fn held_out(errors: &[(String, Vec<f64>)], title: &str) -> Chart {
    let categories = BINS
        .iter()
        .scan(0.0, |low, &high| {
            let label = format!("{low:.0}–{high:.0}°");
            *low = high;
            Some(label)
        })
        .collect();
    let series = errors
        .iter()
        .zip(SERIES.iter().cycle())
        .map(|((demo, e), &colour)| Bars {
            label: format!("{demo} ({})", crate::words::count(e.len(), "held-out step")),
            colour,
            values: BINS
                .iter()
                .scan(0.0, |low, &high| {
                    let n = e.iter().filter(|&&x| x >= *low && x < high).count();
                    *low = high;
                    Some(ratio(n, e.len()))
                })
                .collect(),
            spread: Vec::new(),
        })
        .collect();
    Chart::bars(
        title,
        "heading error, learned against demonstrated",
        "share of held-out steps",
        categories,
        series,
    )
}
