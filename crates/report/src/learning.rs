//! A learning report in words (`bfuse learn`): what the estimator learned, node by node and
//! BAC by BAC, with the weights' spread and the heading errors; and how `--dmax auto` chose.

use crate::words::count;
use learn::{DmaxChoice, Report, SteadyChoice};
use std::fmt::Write;

/// The learning report as `bfuse learn` prints it: the estimator, the steps learned from
/// (per trace when there are several, `traces` naming them), the readings left out, and per
/// node a line per BAC with its weights and their spread.
pub fn text(report: &Report, traces: &[String]) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "estimator: {}", report.estimator);
    let perturbed = match report.perturbed_steps {
        0 => String::new(),
        n => format!(
            ", {} driven by the teacher's perturbations, whose recoveries are learned",
            count(n, "step")
        ),
    };
    let _ = writeln!(
        s,
        "primitives: {}; {} learned from ({} left out{perturbed})",
        report.primitives.join(", "),
        count(report.steps, "step"),
        count(report.idle_steps, "idle step")
    );
    if traces.len() > 1 {
        for (path, t) in traces.iter().zip(&report.traces) {
            let lead_in = match t.lead_in_steps {
                0 => String::new(),
                n => format!(
                    ", {} of lead-in before takeovers left out",
                    count(n, "step")
                ),
            };
            let _ = writeln!(
                s,
                "  {}: {} learned from, {} idle{lead_in}",
                path,
                count(t.steps, "step"),
                t.idle_steps
            );
        }
    }
    if report.invalid_readings + report.no_return_readings > 0 {
        let _ = writeln!(
            s,
            "laser readings: {} with no return (taken as the maximum range), {} invalid (NaN or below range_min, left out)",
            report.no_return_readings, report.invalid_readings
        );
    }
    for node in &report.nodes {
        let goal = node
            .goal
            .as_ref()
            .map_or("none (last node)".to_string(), |g| g.to_string());
        let _ = writeln!(
            s,
            "node {}: {} in {}, {}; goal {goal}",
            node.node,
            count(node.steps, "step"),
            count(node.subsegments, "sub-segment"),
            count(node.bacs.len(), "BAC")
        );
        let _ = writeln!(
            s,
            "  {:>6} {:>6}  {:>7} {:>7}  BAC: weights (± spread)",
            "steps", "visits", "med °", "p90 °"
        );
        for b in &node.bacs {
            let weights: Vec<String> = b
                .weights
                .iter()
                .map(|w| match w.spread {
                    Some(s) => format!("{} {:.3} ±{:.3}", w.primitive, w.weight, s),
                    None => format!("{} {:.3}", w.primitive, w.weight),
                })
                .collect();
            let mut line = format!(
                "  {:>6} {:>6}  {:>7.2} {:>7.2}  {}: {}",
                b.steps,
                b.visits,
                b.heading_error_median_deg,
                b.heading_error_p90_deg,
                b.bac,
                weights.join(", ")
            );
            if b.steps_per_trace.len() > 1 {
                let per: Vec<String> = b.steps_per_trace.iter().map(usize::to_string).collect();
                line.push_str(&format!("  [steps per trace: {}]", per.join("+")));
            }
            if let Some(n) = &b.falls_back_to {
                line.push_str(&format!("  [too few steps: runs on {n}]"));
            }
            if let Some(note) = &b.note {
                line.push_str(&format!("  ({note})"));
            }
            let _ = writeln!(s, "{line}");
        }
    }
    s
}

/// `--dmax auto`'s choice in words: how it was fitted, then a line per candidate dmax with
/// its held-out heading error and its gain over the paper's 2 m, the chosen one marked.
pub fn dmax_fit(choice: &DmaxChoice) -> String {
    let mut s = format!(
        "dmax fitted by {}-fold blocked cross-validation of the held-out heading error (the demonstration alone; another than the paper's 2 m only where it is better by more than one standard error):\n",
        learn::FOLDS
    );
    for score in &choice.curve {
        let mark = if score.dmax == choice.chosen {
            "  ← chosen"
        } else {
            ""
        };
        let _ = writeln!(
            s,
            "  dmax {:.2} m: {:.2}° mean over {} held-out steps, {:+.2} ± {:.2}° better than 2 m{mark}",
            score.dmax, score.error_deg, score.steps, score.gain_deg, score.gain_se_deg
        );
    }
    s
}

/// `--dmax steady`'s choice in words: the rule, then a line per candidate dmax with the BAC
/// runs it gives, the chosen one marked.
pub fn dmax_steady(choice: &SteadyChoice) -> String {
    let mut s = format!(
        "dmax where the demonstration's BAC changes least (the paper's 2 m unless another has {:.0}% fewer BAC runs):\n",
        100.0 * learn::STEADY_MIN_CUT
    );
    for score in &choice.counts {
        let mark = if score.dmax == choice.chosen {
            "  ← chosen"
        } else {
            ""
        };
        let runs = count(score.bac_runs, "BAC run");
        let _ = writeln!(s, "  dmax {:.2} m: {runs}{mark}", score.dmax);
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use learn::{FoldScore, SteadyScore};

    #[test]
    fn the_steady_choice_marks_the_dmax_with_the_fewest_runs() {
        let score = |dmax, bac_runs| SteadyScore { dmax, bac_runs };
        let choice = SteadyChoice {
            chosen: 2.75,
            counts: vec![score(2.0, 122), score(2.75, 74)],
        };
        let text = dmax_steady(&choice);
        let lines: Vec<&str> = text.lines().collect();
        assert!(lines[0].contains("25% fewer BAC runs"), "{text}");
        assert_eq!(lines[1], "  dmax 2.00 m: 122 BAC runs");
        assert_eq!(lines[2], "  dmax 2.75 m: 74 BAC runs  ← chosen");
    }

    #[test]
    fn the_dmax_fit_marks_the_chosen_dmax_among_the_scored() {
        let score = |dmax: f64, gain_deg: f64| FoldScore {
            dmax,
            error_deg: 10.0 - gain_deg,
            steps: 400,
            fold_errors_deg: Vec::new(),
            gain_deg,
            gain_se_deg: 0.5,
        };
        let choice = DmaxChoice {
            chosen: 1.5,
            curve: vec![score(1.5, 2.0), score(2.0, 0.0)],
        };
        let text = dmax_fit(&choice);
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 3, "{text}");
        assert!(lines[0].starts_with("dmax fitted by "), "{text}");
        assert_eq!(
            lines[1],
            "  dmax 1.50 m: 8.00° mean over 400 held-out steps, +2.00 ± 0.50° better than 2 m  ← chosen"
        );
        assert!(lines[2].ends_with("better than 2 m"), "{text}");
    }
}
