//! The transfer section: each demonstration's controllers that succeeded in the learning
//! world, judged in another as there (same demonstration and seeds, the route and random
//! starts of that world), beside the teacher's own run there. Its data is
//! [`experiment::verdict::transfer`]'s.

use crate::Experiment;
use crate::blocks::{Block, table};
use crate::sections::teacher_verdict;
use crate::words::share;
use experiment::summary::{counted, readable};
use experiment::sweep::ControllerResult;
use experiment::verdict::Transfer;

/// The successful controllers judged in another world, as the section shows them.
pub struct Shown<'a> {
    /// The other world's name.
    pub world: &'a str,
    /// Each demonstration's controllers there.
    pub transfers: &'a [Transfer],
    /// Wall-clock seconds the judging took.
    pub seconds: f64,
}

/// A table cell: how many of the failed runs of `results` failed first for each reason.
fn first_failures(results: &[ControllerResult]) -> String {
    let counts = counted(
        results
            .iter()
            .flat_map(|r| &r.runs)
            .filter_map(|run| run.reasons.first().map(|r| readable(r))),
    );
    if counts.is_empty() {
        return "none".to_string();
    }
    let cells: Vec<String> = counts.iter().map(|(r, n)| format!("{r} {n}")).collect();
    cells.join(", ")
}

impl Shown<'_> {
    /// The section's blocks.
    pub(crate) fn blocks(&self, e: &Experiment) -> Vec<Block> {
        let rows = self
            .transfers
            .iter()
            .map(|t| {
                vec![
                    t.demo.clone(),
                    t.learned_successes.to_string(),
                    t.transferred_successes.to_string(),
                    share(t.transferred_successes, t.learned_successes),
                    first_failures(&t.results),
                    teacher_verdict(&t.teacher_there),
                ]
            })
            .collect();
        let unseen: Vec<&str> = self
            .transfers
            .iter()
            .filter(|t| !t.teacher_there.success())
            .map(|t| t.demo.as_str())
            .collect();
        let learned_in = &e.meta.world;
        let there = self.world;
        let mut b = vec![Block::Heading(format!(
            "Transfer: learned in {learned_in}, judged in {there}"
        ))];
        b.push(Block::Para(format!(
            "Every controller that succeeded in {learned_in} was judged again in {there} ({:.1} s): the same controller (same demonstration, subset and seed), on the route of its demonstration's style and sense there, from {} random starts drawn as in the learning world, by the same judge and the same success rule.",
            self.seconds, e.plan.config.starts
        )));
        b.push(table(
            &[
                "demonstration",
                "subsets succeeding where learned",
                "of those, succeeding in the other world",
                "share",
                "failed runs there, by first reason",
                "the teacher's own run there judged a success",
            ],
            rows,
        ));
        if !unseen.is_empty() {
            b.push(Block::Para(format!(
                "In {there} the judge does not pass the scripted teacher's own run of {}: a controller that drove there as the teacher does would not be judged a success either. For those rows the failed runs' first reasons say more than the count.",
                unseen.join(", ")
            )));
        }
        b
    }
}
