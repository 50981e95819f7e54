//! Teaching by correction for every controller of the sweep (`reproduce --rounds`):
//! successes after 0, 1, … R rounds per demonstration, the takeover seconds, the stall share;
//! `rounds.csv` per controller and round; and one round in a line, as `bfuse teach` says it.

use crate::blocks::{Block, table};
use crate::words::count;
use crate::{Experiment, Report};
use experiment::sweep::{Plan, RecordedDemo, Scene, SweepConfig, SweepError, Swept};
use experiment::teach::{Round, TeachConfig, TransferTo, stall_share};
use std::fmt::Write;

/// The sweep's demonstrations carried to `other` (their routes and starts there), for
/// [`teach`] to judge the taught controllers there too.
pub fn carried(
    other: &Scene,
    swept: &Swept,
    config: &SweepConfig,
) -> Result<Vec<RecordedDemo>, SweepError> {
    swept
        .demos
        .iter()
        .map(|d| experiment::verdict::carried_to(d, other, config))
        .collect()
}

/// Teaches every controller of `plan` for `swept`'s demonstrations by correction, in job
/// order; each round's successful controllers are judged in `transfer`'s world too, if given.
/// `tick` is called as each controller is done.
pub fn teach(
    scene: &Scene,
    swept: &Swept,
    plan: &Plan,
    teach: &TeachConfig,
    transfer: Option<TransferTo>,
    tick: impl Fn() + Sync,
) -> Result<Vec<Vec<Round>>, SweepError> {
    let jobs = plan.jobs(swept.demos.len());
    experiment::teach::teach_jobs(
        scene,
        &swept.demos,
        &jobs,
        &plan.config,
        teach,
        transfer,
        tick,
    )
}

/// Every controller's rounds, as the section shows them.
pub struct Shown<'a> {
    /// Each controller's rounds, in job order ([`teach`]'s).
    pub taught: &'a [Vec<Round>],
    /// How they were taught.
    pub teach: &'a TeachConfig,
    /// The transfer world's name, when the taught controllers were judged there too.
    pub transfer_world: Option<&'a str>,
    /// Wall-clock seconds the teaching took.
    pub seconds: f64,
}

/// A share as a whole percentage, `—` when there is none.
fn percent(x: f64) -> String {
    if x.is_nan() {
        "—".to_string()
    } else {
        format!("{:.0}%", 100.0 * x)
    }
}

impl Shown<'_> {
    /// The section, and `rounds.csv`.
    pub(crate) fn section(&self, report: &mut Report, e: &Experiment) {
        report.file("rounds.csv", self.csv());
        let teach = self.teach;
        let mut head = vec!["demonstration".to_string()];
        // Regression: `--method bfuse --rounds 2` called its untaught column the paper's.
        let untaught = match e.plan.config.departures().as_slice() {
            [] => "0 rounds: the paper's protocol".to_string(),
            flags => format!("0 rounds: learned with {}", flags.join(" ")),
        };
        head.extend((0..=teach.rounds).map(|r| match r {
            0 => untaught.clone(),
            1 => "after 1 round".to_string(),
            r => format!("after {r} rounds"),
        }));
        let head: Vec<&str> = head.iter().map(String::as_str).collect();
        report.push(Block::Heading("Teaching by correction".to_string()));
        report.push(Block::Para(format!(
            "Every controller was taught by correction for {} (as `bfuse teach`, {:.1} s): it drove from {} random route starts of its own per round (never the judge's), the scripted teacher took over wherever it saw the robot off its way — more than {} m off its line, heading more than {}° off, a wall within {} m ahead, or stalled — until the robot was back on its line, for at most {} s per round, and a candidate was learned again from the demonstration and every correction. Each candidate is measured by its own correction pass, every round's pass from the same correction starts, and the one the teacher took over least from is kept (DAgger's best policy; the newer on a tie). Each cell: subsets whose kept controller succeeds, the stall share of the failed runs' first reasons, and the teacher's mean takeover seconds with that round's candidate; with --transfer-world, how many of the successful ones also succeed there (judged as in the transfer section). Per controller and round: rounds.csv.",
            crate::words::count(teach.rounds, "round"),
            self.seconds,
            e.plan.config.starts,
            teach.rule.off_line_m,
            teach.rule.heading_deg,
            teach.rule.wall_ahead_m,
            teach.budget_s
        )));
        report.push(table(&head, self.rows(e)));
    }

    /// The bottom line's sentence on teaching: successes before and after the last round.
    pub(crate) fn opening(&self, e: &Experiment) -> String {
        let last = self.teach.rounds;
        let changes: Vec<String> = e
            .swept
            .demos
            .iter()
            .map(|d| {
                let of_demo = self.of_demo(e, &d.name);
                let successes =
                    |round: usize| of_demo.iter().filter(|rs| rs[round].result.success).count();
                format!("{} from {} to {}", d.name, successes(0), successes(last))
            })
            .collect();
        format!(
            "Beyond the paper, every controller was also taught by correction for {} (`--rounds {last}`): its successful subsets went {} (section *Teaching by correction*).",
            crate::words::count(last, "round"),
            changes.join(", ")
        )
    }

    /// The rounds of every controller learned from the demonstration `demo`.
    fn of_demo(&self, e: &Experiment, demo: &str) -> Vec<&Vec<Round>> {
        let demos = &e.swept.demos;
        e.plan
            .jobs(demos.len())
            .iter()
            .zip(self.taught)
            .filter(|(j, _)| demos[j.demo].name == demo)
            .map(|(_, r)| r)
            .collect()
    }

    /// A row per demonstration: a cell per round.
    fn rows(&self, e: &Experiment) -> Vec<Vec<String>> {
        let mut rows = Vec::new();
        for demo in &e.swept.demos {
            let of_demo = self.of_demo(e, &demo.name);
            let n = of_demo.len().max(1) as f64;
            let mut row = vec![demo.name.clone()];
            for round in 0..=self.teach.rounds {
                let at = || of_demo.iter().map(move |rs| &rs[round]);
                let successes = at().filter(|r| r.result.success).count();
                let takeover = at().map(|r| r.takeover_s).sum::<f64>() / n;
                let stalls = stall_share(at().map(|r| &r.result));
                let moved = match self.transfer_world {
                    Some(there) => format!(
                        ", {} also in {there}",
                        at().filter(|r| r.transferred == Some(true)).count(),
                    ),
                    None => String::new(),
                };
                row.push(format!(
                    "{successes} (stalls {}, {takeover:.0} s taken over{moved})",
                    percent(stalls)
                ));
            }
            rows.push(row);
        }
        rows
    }

    /// `rounds.csv`: a line per controller and round.
    fn csv(&self) -> String {
        let mut csv = String::from(
            "demo,types,round,success,successes,stalls,takeover_s,takeovers,correction_fallback_share\n",
        );
        for r in self.taught.iter().flatten() {
            let _ = writeln!(
                csv,
                "{},\"{}\",{},{},{},{},{:.1},{},{:.4}",
                r.result.demo,
                r.result.types,
                r.round,
                r.result.success,
                r.result.successes,
                r.stalls(),
                r.takeover_s,
                r.takeovers,
                r.correction_fallback_share
            );
        }
        csv
    }
}

/// One round of `bfuse teach` in a line: what the teacher spent on the round's candidate,
/// which controller is kept, and how the judge rates the kept one (`needed` runs of its
/// judged runs must succeed).
pub fn round_line(round: &Round, needed: usize) -> String {
    let r = &round.result;
    let kept = if round.kept == round.round {
        "kept".to_string()
    } else {
        format!(
            "round {}'s kept (the teacher took over less there)",
            round.kept
        )
    };
    let fallback = r.runs.iter().map(|run| run.fallback_share).sum::<f64>() / r.runs.len() as f64;
    format!(
        "round {}: the teacher took over {:.1} s in {} (the candidate drove {:.0}% of its steps on a neighbour's weights); {kept}; judged: {} of {} runs succeed ({}, {} needed), {} stalled, fallback {:.0}%",
        round.round,
        round.takeover_s,
        count(round.takeovers, "takeover"),
        100.0 * round.correction_fallback_share,
        r.successes,
        r.runs.len(),
        if r.success { "success" } else { "failure" },
        needed,
        round.stalls(),
        100.0 * fallback
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use experiment::sweep::{ControllerResult, RunResult};

    fn run(reasons: &[&str], fallback_share: f64) -> RunResult {
        RunResult {
            success: reasons.is_empty(),
            reasons: reasons.iter().map(ToString::to_string).collect(),
            progress_m: 10.0,
            distance_m: 10.0,
            seconds: 60.0,
            steps: 600,
            stopped_early: false,
            junctions: 0,
            junctions_correct: 0,
            shown: None,
            fallback_share,
            stall: None,
        }
    }

    #[test]
    fn a_round_s_line_says_what_the_teacher_spent_and_which_controller_is_kept() {
        let round = Round {
            round: 2,
            kept: 1,
            result: ControllerResult {
                demo: "left-cw".to_string(),
                bits: 255,
                types: String::new(),
                success: false,
                successes: 1,
                runs: vec![run(&[], 0.1), run(&["stall", "trap"], 0.3)],
                lap: None,
                bacs: 9,
            },
            takeover_s: 3.3,
            takeovers: 1,
            correction_fallback_share: 0.5,
            transferred: None,
        };
        assert_eq!(
            round_line(&round, 2),
            "round 2: the teacher took over 3.3 s in 1 takeover (the candidate drove 50% of its steps on a neighbour's weights); round 1's kept (the teacher took over less there); judged: 1 of 2 runs succeed (failure, 2 needed), 1 stalled, fallback 20%"
        );
    }
}
