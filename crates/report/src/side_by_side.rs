//! Other estimators and demonstration seeds, each swept alike, set side by side with the
//! report's own sweep: successes, stalls among the failure reasons, and agreement with
//! left-follow clockwise over all subsets with Cohen's kappa.

use crate::blocks::Block;
use crate::words::share;
use experiment::analysis::{self, Outcomes};
use experiment::sweep::{self, ControllerResult, Swept};
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use std::fmt::Write;

/// One column: a sweep's label, its results and the seed its agreement sample is drawn with.
pub struct Column<'a> {
    /// E.g. `pf` or `2`.
    pub label: String,
    /// Its results.
    pub results: &'a [ControllerResult],
    /// Its seed.
    pub seed: u64,
}

/// The tables asked for; each's first column is the report's own sweep.
#[derive(Default)]
pub struct SideBySide<'a> {
    /// The estimators, at the report's seed (none unless two or more were asked for).
    pub estimators: Vec<Column<'a>>,
    /// The seed of the estimators' sweeps.
    pub estimator_seed: u64,
    /// The demonstration seeds, with the report's estimator (none unless two or more).
    pub seeds: Vec<Column<'a>>,
    /// That estimator's name.
    pub seeds_estimator: String,
}

impl<'a> SideBySide<'a> {
    /// The tables of the report's own sweep (its results `own`, with `estimator` at `seed`)
    /// beside the sweeps of the other `estimators` at that seed and of the other demonstration
    /// `seeds` with that estimator; a table with no other sweep is left empty (not shown).
    pub fn of(
        own: &'a [ControllerResult],
        (estimator, seed): (&str, u64),
        estimators: Vec<(String, &'a [ControllerResult])>,
        seeds: Vec<(u64, &'a [ControllerResult])>,
    ) -> SideBySide<'a> {
        let column = |label: String, results, seed| Column {
            label,
            results,
            seed,
        };
        let mut side = SideBySide {
            estimator_seed: seed,
            seeds_estimator: estimator.to_string(),
            ..SideBySide::default()
        };
        if !estimators.is_empty() {
            side.estimators
                .push(column(estimator.to_string(), own, seed));
            let others = estimators.into_iter();
            side.estimators
                .extend(others.map(|(name, results)| column(name, results, seed)));
        }
        if !seeds.is_empty() {
            side.seeds.push(column(seed.to_string(), own, seed));
            let others = seeds.into_iter();
            side.seeds
                .extend(others.map(|(s, results)| column(s.to_string(), results, s)));
        }
        side
    }
}

/// One row's figures for a sweep: successes per demonstration, stalls' share of the failure
/// reasons, and agreement with left-follow clockwise over all subsets with Cohen's kappa.
fn figures_of(results: &[ControllerResult], demo: &str, seed: u64) -> String {
    let o = Outcomes::of(results, demo);
    let reasons: Vec<&String> = sweep::results_of(results, demo)
        .flat_map(|r| r.runs.iter().flat_map(|x| &x.reasons))
        .collect();
    let stalls = reasons.iter().filter(|r| r.as_str() == "stall").count();
    let mut cell = format!(
        "{} · stalls {}",
        share(o.successes().len(), o.len()),
        share(stalls, reasons.len())
    );
    if demo != "left-cw" {
        let reference = Outcomes::of(results, "left-cw");
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let a = analysis::agreement(&reference, &o, demo, &mut rng);
        let _ = write!(
            cell,
            " · agreement {} κ {}",
            share(a.all.0, a.all.1),
            a.kappa.map_or("–".into(), |k| format!("{k:.2}"))
        );
    }
    cell
}

/// The table of `columns`, a row per demonstration of `main`.
fn table_of(main: &Swept, label: &str, columns: &[Column]) -> Block {
    let mut head = vec!["demonstration".to_string()];
    head.extend(columns.iter().map(|c| format!("{label} {}", c.label)));
    let rows = main
        .demos
        .iter()
        .map(|d| {
            let mut row = vec![d.name.clone()];
            row.extend(
                columns
                    .iter()
                    .map(|c| figures_of(c.results, &d.name, c.seed)),
            );
            row
        })
        .collect();
    Block::Table { head, rows }
}

impl SideBySide<'_> {
    /// The sections, estimators first.
    pub(crate) fn blocks(&self, main: &Swept) -> Vec<Block> {
        let mut b = Vec::new();
        if !self.estimators.is_empty() {
            b.push(Block::Heading("Estimators side by side".into()));
            b.push(Block::Para(format!(
                "The same demonstrations (seed {}), subsets, starts and judge; only the estimator differs: pf is the paper's particle filter with its likelihood α = (2 − D)/2, pf-gauss the same filter with a Gaussian likelihood (σ = {}), ls non-negative least squares, nm Nelder–Mead on the paper's likelihood. Each cell: successful subsets · stalls among the failure reasons · agreement with left-follow clockwise over all subsets and Cohen's kappa.",
                self.estimator_seed,
                sweep::GAUSSIAN_SIGMA
            )));
            b.push(table_of(main, "estimator", &self.estimators));
        }
        if !self.seeds.is_empty() {
            b.push(Block::Heading("Demonstration seeds side by side".into()));
            b.push(Block::Para(format!(
                "The experiment with estimator {} for each seed (of the teacher's imperfections, of learning and of the starts): how far the counts move with the demonstration is part of the result. Each cell as above.",
                self.seeds_estimator
            )));
            b.push(table_of(main, "seed", &self.seeds));
        }
        b
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nothing_asked_for_is_no_section() {
        let main = Swept {
            demos: Vec::new(),
            results: Vec::new(),
        };
        assert!(SideBySide::default().blocks(&main).is_empty());
        assert!(
            SideBySide::of(&[], ("pf", 1), Vec::new(), Vec::new())
                .blocks(&main)
                .is_empty()
        );
    }

    #[test]
    fn each_table_asked_for_starts_with_the_report_s_own_sweep() {
        let side = SideBySide::of(
            &[],
            ("pf", 1),
            vec![("ls".to_string(), &[][..])],
            vec![(2, &[][..])],
        );
        let labels = |columns: &[Column]| -> Vec<(String, u64)> {
            columns.iter().map(|c| (c.label.clone(), c.seed)).collect()
        };
        let (pf, ls) = (("pf".to_string(), 1), ("ls".to_string(), 1));
        assert_eq!(labels(&side.estimators), [pf, ls]);
        assert_eq!(
            labels(&side.seeds),
            [("1".to_string(), 1), ("2".to_string(), 2)]
        );
        assert_eq!(
            (side.estimator_seed, side.seeds_estimator.as_str()),
            (1, "pf")
        );
    }
}
