//! A judging in words and as a file (`bfuse judge`): each run's verdict in a line and the
//! count against the runs needed, the teacher's from the same starts with its failures
//! counted by their first reason, and the `--report` file.

use experiment::Judgement;
use experiment::verdict::JudgedRun;
use serde::Serialize;
use std::fmt::Write;

/// The `--report` file of `bfuse judge` (format [`Report::FORMAT`]).
#[derive(Debug, Serialize)]
pub struct Report<'a> {
    /// Always [`Report::FORMAT`].
    pub format: &'static str,
    /// The world judged in, by name.
    pub world: &'a str,
    /// The demonstrated style.
    pub style: &'a str,
    /// The sense it goes round in.
    pub direction: &'a str,
    /// The controller or the trace judged.
    pub judged: String,
    /// The route's name.
    pub route: &'a str,
    /// How many runs succeeded.
    pub successes: usize,
    /// Each run judged.
    pub runs: Vec<JudgedRun>,
    /// The scripted teacher judged from the same starts (a controller's judging only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub teacher_from_the_same_starts: Option<Ceiling>,
}

impl Report<'_> {
    /// The file's format.
    pub const FORMAT: &'static str = "bfuse-judge/1";

    /// The report as `--report` writes it.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("a judging report is plain data")
    }
}

/// The teacher's runs from a controller's starts: the most a controller learned from it
/// can be expected to reach there.
#[derive(Debug, Serialize)]
pub struct Ceiling {
    /// How many of them succeeded.
    pub successes: usize,
    /// Each run judged.
    pub runs: Vec<JudgedRun>,
}

impl Ceiling {
    /// The teacher's judged `runs`, their successes counted.
    pub fn of(runs: Vec<JudgedRun>) -> Ceiling {
        Ceiling {
            successes: successes(&runs),
            runs,
        }
    }
}

/// The judged runs in words, a line each (`  run 1: success — …`), then how many succeed of
/// the `needed`: the verdict, which `bfuse judge` exits with.
pub fn runs_text(runs: &[JudgedRun], needed: usize) -> String {
    let mut s = String::new();
    for (i, run) in runs.iter().enumerate() {
        let _ = writeln!(s, "  run {}: {}", i + 1, describe(run));
    }
    let successes = successes(runs);
    let _ = writeln!(
        s,
        "{successes} of {} run(s) succeed, {needed} needed: {}",
        runs.len(),
        if successes >= needed {
            "success"
        } else {
            "failure (exit code 1)"
        }
    );
    s
}

/// The teacher's runs from a controller's starts in a line: how many succeed, and the
/// failed ones by their first reason.
pub fn ceiling_line(ceiling: &Ceiling) -> String {
    format!(
        "the scripted teacher from the same starts (the ceiling here): {} of {} succeed{}",
        ceiling.successes,
        ceiling.runs.len(),
        first_reasons(&ceiling.runs)
    )
}

/// How many of `runs` succeeded.
pub fn successes(runs: &[JudgedRun]) -> usize {
    runs.iter().filter(|r| r.judgement.success()).count()
}

/// The failed runs counted by their first reason (`; failed first: trapped 3, stall 1`),
/// empty when none failed.
fn first_reasons(runs: &[JudgedRun]) -> String {
    let mut counts: Vec<(String, usize)> = Vec::new();
    for j in runs.iter().map(|r| &r.judgement).filter(|j| !j.success()) {
        let reason = j
            .failures
            .first()
            .map_or("none", |f| f.reason())
            .to_string();
        match counts.iter_mut().find(|(r, _)| *r == reason) {
            Some((_, n)) => *n += 1,
            None => counts.push((reason, 1)),
        }
    }
    if counts.is_empty() {
        return String::new();
    }
    let listed: Vec<String> = counts.iter().map(|(r, n)| format!("{r} {n}")).collect();
    format!("; failed first: {}", listed.join(", "))
}

/// One run's verdict in a line.
fn describe(run: &JudgedRun) -> String {
    let j: &Judgement = &run.judgement;
    let correct = j.passes.iter().filter(|p| p.correct()).count();
    let facts = format!(
        "from ({:.2}, {:.2}, {:.0}°), {:.1} m along the route in {:.0} s, {} junction(s) passed ({correct} the demonstrated way), style shown {}",
        run.start[0],
        run.start[1],
        run.start[2],
        j.progress_m,
        j.metrics.duration_s,
        j.passes.len(),
        j.shown.as_deref().unwrap_or("none"),
    );
    if j.success() {
        format!(
            "success{} — {facts}",
            if j.lap_closed { ", lap closed" } else { "" }
        )
    } else {
        let reasons: Vec<String> = j.failures.iter().map(ToString::to_string).collect();
        format!("failed: {} — {facts}", reasons.join("; "))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use experiment::RunMetrics;
    use experiment::judge::Failure;

    fn run(failures: Vec<Failure>) -> JudgedRun {
        let metrics = RunMetrics {
            duration_s: 60.0,
            steps: 600,
            distance_m: 20.0,
            collisions: 0,
            stalls: 0,
            mlw_m: 0.5,
            mrw_m: 1.0,
            mlw_filtered_m: 0.5,
            mrw_filtered_m: 1.0,
            fallback_share: 0.0,
        };
        JudgedRun {
            start: [1.0, 2.0, 90.0],
            judgement: Judgement {
                metrics,
                progress_m: 12.3,
                lap_closed: false,
                passes: Vec::new(),
                oscillations_per_min: 0.0,
                shown: Some("left".to_string()),
                failures,
                stopped_early: false,
            },
        }
    }

    #[test]
    fn failed_runs_are_counted_by_their_first_reason_in_the_order_met() {
        let runs = [
            run(vec![
                Failure::Trap { time: 3.0 },
                Failure::Stall { time: 4.0 },
            ]),
            run(Vec::new()),
            run(vec![Failure::Stall { time: 1.0 }]),
            run(vec![Failure::Trap { time: 5.0 }]),
        ];
        assert_eq!(first_reasons(&runs), "; failed first: trap 2, stall 1");
        assert_eq!(successes(&runs), 1);
        assert_eq!(first_reasons(&runs[1..2]), "");
        let text = runs_text(&runs, 4);
        assert!(text.starts_with("  run 1: failed: trapped"), "{text}");
        assert!(
            text.ends_with("\n1 of 4 run(s) succeed, 4 needed: failure (exit code 1)\n"),
            "{text}"
        );
        let ceiling = ceiling_line(&Ceiling::of(runs.to_vec()));
        assert!(
            ceiling.ends_with(": 1 of 4 succeed; failed first: trap 2, stall 1"),
            "{ceiling}"
        );
    }

    #[test]
    fn a_run_s_line_says_its_verdict_then_its_facts() {
        let facts = "from (1.00, 2.00, 90°), 12.3 m along the route in 60 s, 0 junction(s) passed (0 the demonstrated way), style shown left";
        assert_eq!(describe(&run(Vec::new())), format!("success — {facts}"));
        let failed = run(vec![Failure::Stall { time: 1.3 }, Failure::NoJunction]);
        assert_eq!(
            describe(&failed),
            format!("failed: stall at 1.3 s; no junction passed the demonstrated way — {facts}")
        );
    }
}
