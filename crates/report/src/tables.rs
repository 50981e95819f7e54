//! The report's tables of every controller (`results.csv`, `results.json`), its findings
//! (`summary.json`), and the demonstrations learned from (`demos/`), each as the file a
//! reader takes away.

use crate::{Block, Report};
use experiment::summary::Summary;
use experiment::sweep::{ControllerResult, Swept};
use std::fmt::Write;

/// `results.csv`, `results.json` and `summary.json`.
pub(crate) fn results(report: &mut Report, results: &[ControllerResult], summary: &Summary) {
    report.file("results.csv", results_csv(results));
    let json = serde_json::to_string_pretty(results).expect("results are plain data");
    report.file("results.json", json);
    let json = serde_json::to_string_pretty(summary).expect("a summary is plain data") + "\n";
    report.file("summary.json", json);
}

/// The demonstrations the controllers were learned from, into `demos/` as the very bytes the
/// learner read, so a reader can render them or learn from them again; with the report's
/// paragraph that says so.
pub(crate) fn demonstrations(report: &mut Report, swept: &Swept, seed: u64) {
    for demo in &swept.demos {
        report.file(format!("demos/{}.mcap", demo.name), demo.trace_file.clone());
    }
    report.push(Block::Para(format!(
        "The demonstrations learned from are in `demos/` ({}), as recorded; `bfuse demo --all --seed {seed} -o demos/` records the same, and `bfuse learn demos/left-cw.mcap --types … --seed {seed}` learns a subset's controller again.",
        swept
            .demos
            .iter()
            .map(|d| format!("{}.mcap", d.name))
            .collect::<Vec<_>>()
            .join(", "),
    )));
}

fn results_csv(results: &[ControllerResult]) -> String {
    let mut s = String::from(
        "demo,types,size,success,successful_runs,runs,mean_progress_m,lap_closed,lap_mlw_m,lap_mrw_m,lap_mlw_filtered_m,lap_mrw_filtered_m,bacs,reasons\n",
    );
    for r in results {
        let progress =
            r.runs.iter().map(|x| x.progress_m).sum::<f64>() / r.runs.len().max(1) as f64;
        let lap = r.lap.as_ref();
        let opt = |x: Option<f64>| x.map_or(String::new(), |v| format!("{v:.3}"));
        let mut reasons: Vec<&str> = r
            .runs
            .iter()
            .flat_map(|x| x.reasons.iter().map(String::as_str))
            .collect();
        reasons.sort_unstable();
        reasons.dedup();
        let _ = writeln!(
            s,
            "{},\"{}\",{},{},{},{},{progress:.2},{},{},{},{},{},{},{}",
            r.demo,
            r.types,
            r.bits.count_ones(),
            r.success,
            r.successes,
            r.runs.len(),
            lap.is_some_and(|l| l.closed),
            opt(lap.and_then(|l| l.mlw_m)),
            opt(lap.and_then(|l| l.mrw_m)),
            opt(lap.and_then(|l| l.mlw_filtered_m)),
            opt(lap.and_then(|l| l.mrw_filtered_m)),
            r.bacs,
            reasons.join(" ")
        );
    }
    s
}
