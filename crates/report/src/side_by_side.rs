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
    /// The paper's protocol, then each remedy (none unless asked for), over the same seeds.
    pub remedies: Vec<Remedy<'a>>,
}

/// A protocol's column in the remedies' table: its sweeps, one per demonstration seed, and
/// what they took.
pub struct Remedy<'a> {
    /// How it is asked for, e.g. `--dmax steady`.
    pub label: String,
    /// Its sweeps, each labelled with its seed.
    pub sweeps: Vec<Column<'a>>,
    /// Wall-clock seconds of its sweeps.
    pub seconds: f64,
    /// Whether its sweeps ran every controller now (else some came from the folder, and its
    /// time is not comparable).
    pub all_ran: bool,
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

/// A sweep's figures for one demonstration: successes, stalls among the failure reasons, and
/// (but for left-follow clockwise itself) agreement with left-follow clockwise over all
/// subsets with Cohen's kappa.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Figures {
    successes: (usize, usize),
    stalls: (usize, usize),
    agreement: Option<((usize, usize), Option<f64>)>,
}

impl Figures {
    /// `demo`'s figures in `results`, its agreement sample drawn with `seed`.
    fn of(results: &[ControllerResult], demo: &str, seed: u64) -> Figures {
        let o = Outcomes::of(results, demo);
        let reasons: Vec<&String> = sweep::results_of(results, demo)
            .flat_map(|r| r.runs.iter().flat_map(|x| &x.reasons))
            .collect();
        let stalls = reasons.iter().filter(|r| r.as_str() == "stall").count();
        let agreement = (demo != "left-cw").then(|| {
            let reference = Outcomes::of(results, "left-cw");
            let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
            let a = analysis::agreement(&reference, &o, demo, &mut rng);
            (a.all, a.kappa)
        });
        Figures {
            successes: (o.successes().len(), o.len()),
            stalls: (stalls, reasons.len()),
            agreement,
        }
    }

    /// The worst of `each` figure by figure (fewest successes, largest stall share, least
    /// agreement, smallest kappa), each possibly from another sweep; `None` if `each` is empty.
    fn worst(each: &[Figures]) -> Option<Figures> {
        fn ratio((a, n): (usize, usize)) -> f64 {
            if n == 0 { 0.0 } else { a as f64 / n as f64 }
        }
        let least = |shares: &mut dyn Iterator<Item = (usize, usize)>| {
            shares.min_by(|a, b| ratio(*a).total_cmp(&ratio(*b)))
        };
        let successes = least(&mut each.iter().map(|f| f.successes))?;
        let stalls = each
            .iter()
            .map(|f| f.stalls)
            .max_by(|a, b| ratio(*a).total_cmp(&ratio(*b)))?;
        let agreements: Vec<_> = each.iter().filter_map(|f| f.agreement).collect();
        let agreement = least(&mut agreements.iter().map(|a| a.0)).map(|share| {
            let kappa = agreements.iter().filter_map(|a| a.1).min_by(f64::total_cmp);
            (share, kappa)
        });
        Some(Figures {
            successes,
            stalls,
            agreement,
        })
    }

    /// `successes · stalls s · agreement a κ k`.
    fn cell(&self) -> String {
        let mut cell = format!(
            "{} · stalls {}",
            share(self.successes.0, self.successes.1),
            share(self.stalls.0, self.stalls.1)
        );
        if let Some(((agree, of), kappa)) = self.agreement {
            let _ = write!(
                cell,
                " · agreement {} κ {}",
                share(agree, of),
                kappa.map_or("–".into(), |k| format!("{k:.2}"))
            );
        }
        cell
    }
}

/// The remedies' table: a row per demonstration of `main`, each cell the worst seed's
/// figures, then a row of the time each column took and its ratio to the first's.
fn remedies_table(main: &Swept, remedies: &[Remedy]) -> Block {
    let mut head = vec!["demonstration".to_string()];
    head.extend(remedies.iter().map(|r| r.label.clone()));
    let mut rows: Vec<Vec<String>> = main
        .demos
        .iter()
        .map(|d| {
            let mut row = vec![d.name.clone()];
            row.extend(remedies.iter().map(|r| {
                let each: Vec<Figures> = r
                    .sweeps
                    .iter()
                    .map(|c| Figures::of(c.results, &d.name, c.seed))
                    .collect();
                Figures::worst(&each).map_or("–".into(), |f| f.cell())
            }));
            row
        })
        .collect();
    let paper = remedies.first().map_or(0.0, |r| r.seconds);
    let mut time = vec!["time".to_string()];
    time.extend(remedies.iter().map(|r| match (r.all_ran, paper > 0.0) {
        (true, true) => format!("{:.0} s ({:.1}×)", r.seconds, r.seconds / paper),
        _ => format!(
            "{:.0} s (partly from the folder: not comparable)",
            r.seconds
        ),
    }));
    rows.push(time);
    Block::Table { head, rows }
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
                    .map(|c| Figures::of(c.results, &d.name, c.seed).cell()),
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
        if let Some(paper) = self.remedies.first() {
            let seeds: Vec<&str> = paper.sweeps.iter().map(|c| c.label.as_str()).collect();
            b.push(Block::Heading("Remedies side by side".into()));
            b.push(Block::Para(format!(
                "Issue 29's remedies, each swept for demonstration seeds {} with the subsets, starts and judge of the paper's protocol (the first column). Each cell is the worst seed's, figure by figure: successful subsets · stalls among the failure reasons · agreement with left-follow clockwise over all subsets and Cohen's kappa. The last row is the wall-clock time of each column's sweeps, one after another on this machine, and its ratio to the paper's. `--method bfuse` is the setting recommended from these measurements in the 4 m office (docs/experiment.md, *Remedies side by side*).",
                seeds.join(", ")
            )));
            b.push(remedies_table(main, &self.remedies));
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

    #[test]
    fn the_worst_of_the_seeds_is_taken_figure_by_figure() {
        let f = |s, stalls, agree, kappa| Figures {
            successes: (s, 255),
            stalls: (stalls, 100),
            agreement: Some(((agree, 255), kappa)),
        };
        let each = [
            f(100, 10, 200, Some(0.5)),
            f(150, 30, 180, Some(0.6)),
            f(120, 20, 220, None),
        ];
        assert_eq!(
            Figures::worst(&each),
            Some(Figures {
                successes: (100, 255),
                stalls: (30, 100),
                agreement: Some(((180, 255), Some(0.5))),
            })
        );
        assert_eq!(Figures::worst(&[]), None);
        let left = Figures {
            agreement: None,
            ..each[0]
        };
        assert_eq!(Figures::worst(&[left]).unwrap().agreement, None);
        assert_eq!(
            each[1].cell(),
            "150/255 (59%) · stalls 30/100 (30%) · agreement 180/255 (71%) κ 0.60"
        );
    }
}
