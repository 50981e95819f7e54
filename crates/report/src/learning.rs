//! A learning report in words (`bfuse learn`): what the estimator learned, node by node and
//! BAC by BAC, with the weights' spread and the heading errors.

use crate::words::count;
use learn::Report;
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
