//! The experiment's headline figures, as one value: what the README says it found.
//!
//! `bfuse reproduce` writes a [`Summary`] beside its report; the project commits the one of
//! its full run (`docs/results/summary.json`), and the README's findings paragraph is
//! [`Summary::findings`] of it, checked by a test, so a figure cannot drift from the run that
//! made it. Counting is [`crate::analysis`]'s; this module only gathers and words it.

use crate::analysis::{self, Outcomes};
use crate::sweep::{ControllerResult, SweepConfig, results_of, subset_name};
use rand::Rng;
use serde::{Deserialize, Serialize};

/// The format tag of a summary file.
pub const FORMAT: &str = "bfuse-summary/1";

/// The demonstration every other is compared with (the paper's Table I).
pub const REFERENCE: &str = "left-cw";

/// What one run of the experiment found.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// Always [`FORMAT`].
    pub format: String,
    /// The seed of demonstrations, learning and starts.
    pub seed: u64,
    /// Whether it is the quick subset.
    pub quick: bool,
    /// The world's name.
    pub world: String,
    /// Per demonstration, in the report's order.
    pub demos: Vec<DemoSummary>,
    /// The paper's Table I for [`REFERENCE`], if it was swept.
    pub table_one: Option<TableOneCounts>,
    /// Agreement of each other demonstration with [`REFERENCE`], over all subsets.
    pub agreement: Vec<AgreementSummary>,
    /// The flags that set the run apart from the paper's protocol
    /// ([`crate::sweep::SweepConfig::departures`]); none, and not written, for it.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub departures: Vec<String>,
}

/// One demonstration's figures.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DemoSummary {
    /// E.g. `left-cw`.
    pub name: String,
    /// Successful subsets.
    pub successes: usize,
    /// Subsets swept.
    pub subsets: usize,
    /// The single types that succeed.
    pub single_types: Vec<String>,
    /// The first reason of every failed judged run, counted, most frequent first.
    pub first_reasons: Vec<(String, usize)>,
}

/// The counts of the paper's Table I.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TableOneCounts {
    /// Successful two-type subsets.
    pub pairs: usize,
    /// Successful three-type subsets.
    pub triples: usize,
    /// Successful subsets of four or more types that hold no successful pair or triple.
    pub four_or_more_minimal: usize,
    /// All successful subsets of four or more types.
    pub four_or_more_total: usize,
    /// Whether the full set succeeds.
    pub full_set: bool,
}

/// One demonstration's agreement with [`REFERENCE`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AgreementSummary {
    /// The demonstration.
    pub demo: String,
    /// Subsets on which both agree.
    pub agreeing: usize,
    /// Subsets swept in both.
    pub subsets: usize,
    /// Cohen's kappa; none when chance agreement is total.
    pub kappa: Option<f64>,
}

/// The counts of `items`, most frequent first (ties by name).
pub fn counted(items: impl Iterator<Item = String>) -> Vec<(String, usize)> {
    let mut counts: Vec<(String, usize)> = Vec::new();
    for item in items {
        match counts.iter_mut().find(|(n, _)| *n == item) {
            Some((_, c)) => *c += 1,
            None => counts.push((item, 1)),
        }
    }
    counts.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(&b.0)));
    counts
}

/// A judge's reason as words: `wrong_turn` → `wrong turn`.
pub fn readable(reason: &str) -> String {
    reason.replace('_', " ")
}

impl Summary {
    /// The summary of `results` for the demonstrations `demos` (in order), swept with
    /// `config`. `rng` draws the paper's sample of failures for the agreement, as the report
    /// does.
    pub fn of(
        results: &[ControllerResult],
        demos: &[String],
        config: &SweepConfig,
        quick: bool,
        world: &str,
        rng: &mut impl Rng,
    ) -> Summary {
        let demo_summaries = demos
            .iter()
            .map(|name| {
                let o = Outcomes::of(results, name);
                DemoSummary {
                    name: name.clone(),
                    successes: o.successes().len(),
                    subsets: o.len(),
                    single_types: o
                        .successes_of_size(1)
                        .into_iter()
                        .map(subset_name)
                        .collect(),
                    first_reasons: counted(
                        results_of(results, name)
                            .flat_map(|r| &r.runs)
                            .filter_map(|run| run.reasons.first().map(|r| readable(r))),
                    ),
                }
            })
            .collect();
        let reference = demos
            .iter()
            .any(|d| d == REFERENCE)
            .then(|| Outcomes::of(results, REFERENCE));
        let table_one = reference.as_ref().map(|o| {
            let t = analysis::table_one(o);
            TableOneCounts {
                pairs: t.pairs.len(),
                triples: t.triples.len(),
                four_or_more_minimal: t.four_or_more_minimal,
                four_or_more_total: t.four_or_more_total,
                full_set: t.full_set,
            }
        });
        let agreement = match &reference {
            Some(r) => demos
                .iter()
                .filter(|d| *d != REFERENCE)
                .map(|d| {
                    let a = analysis::agreement(r, &Outcomes::of(results, d), d, rng);
                    AgreementSummary {
                        demo: d.clone(),
                        agreeing: a.all.0,
                        subsets: a.all.1,
                        kappa: a.kappa,
                    }
                })
                .collect(),
            None => Vec::new(),
        };
        Summary {
            format: FORMAT.to_string(),
            seed: config.demo_seed,
            quick,
            world: world.to_string(),
            demos: demo_summaries,
            table_one,
            agreement,
            departures: config.departures(),
        }
    }

    /// What the run found, in a paragraph of plain words with every number from the summary
    /// (the README's findings, the report's bottom line).
    pub fn findings(&self) -> String {
        let with = match self.departures.as_slice() {
            [] => String::new(),
            flags => format!(", with `{}`", flags.join(" ")),
        };
        let mut s = format!(
            "What bfuse finds ({}, seed {}, world `{}`{with}):",
            if self.quick {
                "the quick subset"
            } else {
                "the full experiment"
            },
            self.seed,
            self.world
        );
        s.push_str(&self.table_one_sentence());
        s.push_str(&self.per_demo_sentence());
        s.push_str(&self.single_types_sentence());
        s.push_str(&self.agreement_sentences());
        s
    }

    /// The findings' sentence on left-follow clockwise and Table I (empty without it).
    fn table_one_sentence(&self) -> String {
        let (Some(t), Some(r)) = (
            &self.table_one,
            self.demos.iter().find(|d| d.name == REFERENCE),
        ) else {
            return String::new();
        };
        format!(
            " left-follow clockwise is learned by {} of {} subsets: {} of two types and {} of three (the paper: 2 and 3), and {} of four or more, of which {} {} no successful pair or triple (the paper counted 14 such sets, the full set among them although it holds its pairs); the full set {}.",
            r.successes,
            r.subsets,
            t.pairs,
            t.triples,
            t.four_or_more_total,
            t.four_or_more_minimal,
            if t.four_or_more_minimal == 1 {
                "holds"
            } else {
                "hold"
            },
            if t.full_set {
                "succeeds, as in the paper"
            } else {
                "fails, unlike in the paper"
            }
        )
    }

    /// The findings' sentence on each demonstration's successful subsets.
    fn per_demo_sentence(&self) -> String {
        let same_size = self
            .demos
            .first()
            .map(|d| d.subsets)
            .filter(|&n| self.demos.iter().all(|d| d.subsets == n));
        let per_demo: Vec<String> = self
            .demos
            .iter()
            .map(|d| {
                let reasons: Vec<String> = d
                    .first_reasons
                    .iter()
                    .take(2)
                    .map(|(r, n)| format!("{r} {n}"))
                    .collect();
                let of = match same_size {
                    Some(_) => String::new(),
                    None => format!(" of {}", d.subsets),
                };
                let why = if reasons.is_empty() {
                    String::new()
                } else {
                    format!(" (failed runs by first reason: {})", reasons.join(", "))
                };
                format!("{} {}{of}{why}", d.name, d.successes)
            })
            .collect();
        match same_size {
            Some(n) => format!(
                " Of the {n} subsets, each demonstration is learned by: {}.",
                per_demo.join("; ")
            ),
            None => format!(
                " Subsets learned per demonstration: {}.",
                per_demo.join("; ")
            ),
        }
    }

    /// The findings' sentence on single types that succeed alone.
    fn single_types_sentence(&self) -> String {
        let mut singles: Vec<(String, Vec<String>)> = Vec::new();
        for d in &self.demos {
            for t in &d.single_types {
                match singles.iter_mut().find(|(name, _)| name == t) {
                    Some((_, demos)) => demos.push(d.name.clone()),
                    None => singles.push((t.clone(), vec![d.name.clone()])),
                }
            }
        }
        if singles.is_empty() {
            return " No single type succeeds alone (the paper: none).".to_string();
        }
        let alone: Vec<String> = singles
            .iter()
            .map(|(t, demos)| format!("{t} alone learns {}", demos.join(", ")))
            .collect();
        format!(" {} (the paper: no single type).", alone.join("; "))
    }

    /// The findings' sentences on agreement with left-follow clockwise: its range where it
    /// means something, and why where it does not.
    fn agreement_sentences(&self) -> String {
        let mut s = String::new();
        let (meaningful, meaningless): (Vec<_>, Vec<_>) = self
            .agreement
            .iter()
            .partition(|a| self.agreement_means_nothing(a).is_none());
        if !meaningful.is_empty() {
            let shares: Vec<f64> = meaningful.iter().map(|a| a.share()).collect();
            let kappas: Vec<f64> = meaningful.iter().filter_map(|a| a.kappa).collect();
            s.push_str(&format!(
                " Agreement with left-follow clockwise, subset by subset: {}% (Cohen's kappa {}; the paper: about 95%).",
                span(&shares, 0),
                span(&kappas, 2)
            ));
        }
        if !meaningless.is_empty() {
            let mut why: Vec<String> = meaningless
                .iter()
                .filter_map(|a| self.agreement_means_nothing(a))
                .collect();
            why.dedup();
            s.push_str(&format!(
                " Agreement with left-follow clockwise means nothing for {}: {}.",
                meaningless
                    .iter()
                    .map(|a| a.demo.as_str())
                    .collect::<Vec<_>>()
                    .join(", "),
                why.join("; ")
            ));
        }
        s
    }

    /// Why `a`'s agreement with [`REFERENCE`] says nothing, if it does not: when either
    /// demonstration succeeds on no subset, agreeing is only failing alike; when Cohen's
    /// kappa is undefined, the outcomes agree by chance alone.
    pub fn agreement_means_nothing(&self, a: &AgreementSummary) -> Option<String> {
        let successes = |name: &str| {
            self.demos
                .iter()
                .find(|d| d.name == name)
                .map_or(0, |d| d.successes)
        };
        if successes(REFERENCE) == 0 {
            Some(format!("{REFERENCE} succeeds on no subset"))
        } else if successes(&a.demo) == 0 {
            Some(format!("{} succeeds on no subset", a.demo))
        } else if a.kappa.is_none() {
            Some(format!(
                "Cohen's kappa is undefined for {} (chance agreement is total)",
                a.demo
            ))
        } else {
            None
        }
    }
}

/// `values` as a range at `digits` decimals (`29–81`), one figure when they agree there, `–`
/// for none.
fn span(values: &[f64], digits: usize) -> String {
    let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if values.is_empty() {
        "–".to_string()
    } else if (hi - lo).abs() < 0.5 * 10f64.powi(-(digits as i32)) {
        format!("{lo:.digits$}")
    } else {
        format!("{lo:.digits$}–{hi:.digits$}")
    }
}

impl AgreementSummary {
    /// The share of subsets on which both agree, per cent.
    pub fn share(&self) -> f64 {
        100.0 * self.agreeing as f64 / self.subsets.max(1) as f64
    }
}

/// `text` wrapped at `width` characters, words kept whole.
pub fn wrapped(text: &str, width: usize) -> String {
    let mut lines: Vec<String> = Vec::new();
    let mut line = String::new();
    for word in text.split_whitespace() {
        if !line.is_empty() && line.chars().count() + 1 + word.chars().count() > width {
            lines.push(std::mem::take(&mut line));
        }
        if !line.is_empty() {
            line.push(' ');
        }
        line.push_str(word);
    }
    if !line.is_empty() {
        lines.push(line);
    }
    lines.join("\n")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn demo(name: &str, successes: usize) -> DemoSummary {
        DemoSummary {
            name: name.to_string(),
            successes,
            subsets: 93,
            single_types: Vec::new(),
            first_reasons: vec![("stall".to_string(), 40)],
        }
    }

    fn summary(left: usize, centre: usize, kappa: Option<f64>) -> Summary {
        Summary {
            format: FORMAT.to_string(),
            seed: 1,
            quick: true,
            world: "m".to_string(),
            demos: vec![demo("left-cw", left), demo("centre-cw", centre)],
            table_one: None,
            agreement: vec![AgreementSummary {
                demo: "centre-cw".to_string(),
                agreeing: 93,
                subsets: 93,
                kappa,
            }],
            departures: Vec::new(),
        }
    }

    #[test]
    fn findings_name_the_flags_that_set_a_run_apart_from_the_paper_s_protocol() {
        let paper = summary(20, 3, Some(0.2));
        assert!(
            paper
                .findings()
                .starts_with("What bfuse finds (the quick subset, seed 1, world `m`):")
        );
        let steady = Summary {
            departures: vec!["--dmax steady".to_string(), "--recoveries 4".to_string()],
            ..paper
        };
        assert!(steady.findings().starts_with(
            "What bfuse finds (the quick subset, seed 1, world `m`, with `--dmax steady --recoveries 4`):"
        ));
        let json = serde_json::to_string(&steady).unwrap();
        assert_eq!(serde_json::from_str::<Summary>(&json).unwrap(), steady);
    }

    /// Regression: a run on a map where no subset succeeds in either style opened with
    /// "Agreement … 100% (Cohen's kappa –; the paper: about 95%)".
    #[test]
    fn agreement_is_not_given_as_a_share_when_it_means_nothing() {
        let nothing = summary(0, 0, None).findings();
        assert!(!nothing.contains("100%"), "{nothing}");
        assert!(
            nothing.contains(
                "Agreement with left-follow clockwise means nothing for centre-cw: left-cw succeeds on no subset."
            ),
            "{nothing}"
        );
        let one_side = summary(5, 0, Some(0.0)).findings();
        assert!(
            one_side.contains("centre-cw succeeds on no subset"),
            "{one_side}"
        );
        let undefined = summary(93, 93, None).findings();
        assert!(undefined.contains("kappa is undefined"), "{undefined}");
        let meaningful = summary(40, 30, Some(0.4)).findings();
        assert!(
            meaningful.contains("subset by subset: 100% (Cohen's kappa 0.40"),
            "{meaningful}"
        );
    }

    /// The opening counts each failed run once, by its first reason, and says so (the
    /// failure table counts every reason, so its counts can be larger).
    #[test]
    fn the_opening_says_its_failure_counts_are_first_reasons() {
        let text = summary(40, 30, Some(0.4)).findings();
        assert!(
            text.contains("(failed runs by first reason: stall 40)"),
            "{text}"
        );
    }
}
