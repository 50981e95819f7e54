//! The paper's claims, each with a plain verdict — reproduced, partly or not — and the
//! figures behind it, in one sentence: the report's bottom line opens with them and
//! `bfuse reproduce` ends with them.
//!
//! A style counts as learned when at least as many subsets succeed as learned left-follow
//! clockwise in the paper's Table I (its pairs, triples and sets of four or more; the quick
//! subset sweeps only the full set of those). "About 95%" agreement counts from 90%, and only
//! where agreement means something ([`Summary::agreement_means_nothing`]). A centre
//! follower's walls are in order when they are within the judge's style margin
//! ([`STYLE_MARGIN_M`]) of each other, as the paper's 1.99 / 2.13 m are.

use crate::paper;
use experiment::analysis::WallMeans;
use experiment::judge::STYLE_MARGIN_M;
use experiment::summary::{REFERENCE, Summary};

/// Agreement from this share counts as the paper's "about 95%", per cent.
const ABOUT_95: f64 = 90.0;

/// How a claim fared.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// As the paper says.
    Reproduced,
    /// Some of it.
    Partly,
    /// Not as the paper says.
    Not,
    /// This run cannot say.
    Untested,
}

impl std::fmt::Display for Verdict {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Verdict::Reproduced => "reproduced",
            Verdict::Partly => "partly reproduced",
            Verdict::Not => "not reproduced",
            Verdict::Untested => "not tested",
        })
    }
}

/// One claim of the paper and what this run says of it.
#[derive(Debug, Clone, PartialEq)]
pub struct Claim {
    /// The claim, as the paper makes it.
    pub claim: &'static str,
    /// How it fared.
    pub verdict: Verdict,
    /// The figures that decide it, in words.
    pub because: String,
}

impl std::fmt::Display for Claim {
    /// `No single type learns a style alone: not reproduced — AOS alone learns left-cw.`
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {} — {}.", self.claim, self.verdict, self.because)
    }
}

/// Reproduced when every item holds, partly when some do, not when none does.
fn tally(held: usize, of: usize) -> Verdict {
    match held {
        _ if of == 0 => Verdict::Untested,
        0 => Verdict::Not,
        n if n == of => Verdict::Reproduced,
        _ => Verdict::Partly,
    }
}

/// `a`, `a and b`, `a, b and c`.
fn listed<S: AsRef<str>>(items: &[S]) -> String {
    let items: Vec<&str> = items.iter().map(AsRef::as_ref).collect();
    match items.split_last() {
        None => String::new(),
        Some((last, [])) => last.to_string(),
        Some((last, rest)) => format!("{} and {last}", rest.join(", ")),
    }
}

/// The five claims, judged on `summary` and the wall means of each demonstration's
/// successful controllers (in the summary's order).
pub fn claims(summary: &Summary, walls: &[(String, WallMeans)]) -> Vec<Claim> {
    vec![
        styles_learned(summary),
        table_one(summary),
        no_single_type(summary),
        agreement(summary),
        wall_order(walls),
    ]
}

fn styles_learned(summary: &Summary) -> Claim {
    let needed = if summary.quick {
        paper::PAIRS + paper::TRIPLES + 1
    } else {
        paper::PAIRS + paper::TRIPLES + paper::FOUR_OR_MORE
    };
    let (learned, short): (Vec<_>, Vec<_>) =
        summary.demos.iter().partition(|d| d.successes >= needed);
    let names = |ds: &[&experiment::summary::DemoSummary]| {
        listed(&ds.iter().map(|d| d.name.as_str()).collect::<Vec<_>>())
    };
    let mut because = Vec::new();
    if !learned.is_empty() {
        because.push(format!(
            "{} {} learned by at least {needed} subsets, as many as learned left-follow clockwise in the paper{}",
            names(&learned),
            if learned.len() == 1 { "is" } else { "are" },
            if summary.quick {
                " among these subsets"
            } else {
                ""
            }
        ));
    }
    if !short.is_empty() {
        let counts: Vec<String> = short
            .iter()
            .map(|d| format!("{} by {}", d.name, d.successes))
            .collect();
        because.push(format!("only {}", listed(&counts)));
    }
    let mut verdict = tally(learned.len(), summary.demos.len());
    if summary.demos.len() < 6 && verdict == Verdict::Reproduced {
        verdict = Verdict::Partly;
        because.push(format!(
            "{} of the six styles were swept",
            summary.demos.len()
        ));
    }
    Claim {
        claim: "Every one of the six styles is learned by many subsets",
        verdict,
        because: because.join("; "),
    }
}

fn table_one(summary: &Summary) -> Claim {
    let claim = "Table I's counts for left-follow clockwise (2 pairs, 3 triples, 14 larger sets, the full set)";
    let Some(t) = &summary.table_one else {
        return Claim {
            claim,
            verdict: Verdict::Untested,
            because: format!("{REFERENCE} was not swept"),
        };
    };
    let small = t.pairs == paper::PAIRS && t.triples == paper::TRIPLES;
    let larger = summary.quick || t.four_or_more_minimal == paper::FOUR_OR_MORE;
    let verdict = if small && larger && t.full_set {
        Verdict::Reproduced
    } else if t.full_set && t.pairs + t.triples > 0 {
        Verdict::Partly
    } else {
        Verdict::Not
    };
    let larger = if summary.quick {
        " (the quick subset sweeps no set of four or more but the full set)".to_string()
    } else {
        format!(
            ", {} of four or more without a successful pair or triple where it found {}",
            t.four_or_more_minimal,
            paper::FOUR_OR_MORE
        )
    };
    Claim {
        claim,
        verdict,
        because: format!(
            "{} two-type and {} three-type subsets succeed where the paper found {} and {}{larger}; the full set {}",
            t.pairs,
            t.triples,
            paper::PAIRS,
            paper::TRIPLES,
            if t.full_set {
                "succeeds, as in the paper"
            } else {
                "fails"
            }
        ),
    }
}

fn no_single_type(summary: &Summary) -> Claim {
    let mut alone: Vec<(String, Vec<&str>)> = Vec::new();
    for d in &summary.demos {
        for t in &d.single_types {
            match alone.iter_mut().find(|(name, _)| name == t) {
                Some((_, demos)) => demos.push(&d.name),
                None => alone.push((t.clone(), vec![&d.name])),
            }
        }
    }
    if summary.demos.iter().all(|d| d.successes == 0) {
        return Claim {
            claim: "No single type learns a style alone",
            verdict: Verdict::Untested,
            because: "no subset at all succeeds".to_string(),
        };
    }
    let because = if alone.is_empty() {
        format!(
            "no single type succeeds in any of the {} styles swept",
            summary.demos.len()
        )
    } else {
        let each: Vec<String> = alone
            .iter()
            .map(|(t, demos)| format!("{t} alone learns {}", listed(demos)))
            .collect();
        each.join("; ")
    };
    Claim {
        claim: "No single type learns a style alone",
        verdict: if alone.is_empty() {
            Verdict::Reproduced
        } else {
            Verdict::Not
        },
        because,
    }
}

fn agreement(summary: &Summary) -> Claim {
    let claim = "About 95% agreement of the other styles with left-follow clockwise";
    if summary.agreement.is_empty() {
        return Claim {
            claim,
            verdict: Verdict::Untested,
            because: format!("{REFERENCE} and another style were not both swept"),
        };
    }
    let (meaningful, meaningless): (Vec<_>, Vec<_>) = summary
        .agreement
        .iter()
        .partition(|a| summary.agreement_means_nothing(a).is_none());
    let mut why_not: Vec<String> = meaningless
        .iter()
        .filter_map(|a| summary.agreement_means_nothing(a))
        .collect();
    why_not.dedup();
    if meaningful.is_empty() {
        return Claim {
            claim,
            verdict: Verdict::Untested,
            because: format!("agreement means nothing here: {}", why_not.join("; ")),
        };
    }
    let near: Vec<&str> = meaningful
        .iter()
        .filter(|a| a.share() >= ABOUT_95)
        .map(|a| a.demo.as_str())
        .collect();
    let shares: Vec<String> = meaningful
        .iter()
        .enumerate()
        .map(|(i, a)| {
            let on = if i == 0 { "agrees on " } else { "on " };
            format!("{} {on}{:.0}%", a.demo, a.share())
        })
        .collect();
    let mut because = format!("{} of subsets", listed(&shares));
    if near.is_empty() && meaningful.len() > 1 {
        because.push_str(&format!(", none on {ABOUT_95:.0}% or more"));
    }
    if !why_not.is_empty() {
        because.push_str(&format!(
            " ({} left out: {})",
            meaningless.len(),
            why_not.join("; ")
        ));
    }
    Claim {
        claim,
        verdict: tally(near.len(), meaningful.len()),
        because,
    }
}

fn wall_order(walls: &[(String, WallMeans)]) -> Claim {
    let measured: Vec<(&str, f64, f64)> = walls
        .iter()
        .filter_map(|(name, w)| Some((name.as_str(), w.mlw_m?, w.mrw_m?)))
        .collect();
    let in_order = |(name, left, right): &(&str, f64, f64)| match name.split('-').next() {
        Some("left") => left < right,
        Some("right") => right < left,
        _ => (left - right).abs() <= STYLE_MARGIN_M,
    };
    let (held, broke): (Vec<_>, Vec<_>) = measured.iter().partition(|m| in_order(m));
    let pair = |(name, left, right): &&(&str, f64, f64)| {
        let apart = if name.starts_with("centre") {
            format!(", {:.2} m apart", (left - right).abs())
        } else {
            String::new()
        };
        format!("{name} {left:.2} / {right:.2} m{apart}")
    };
    let mut because = Vec::new();
    if !held.is_empty() {
        because.push(format!(
            "in order: {}",
            listed(&held.iter().map(pair).collect::<Vec<_>>())
        ));
    }
    if !broke.is_empty() {
        because.push(format!(
            "out of order: {}",
            listed(&broke.iter().map(pair).collect::<Vec<_>>())
        ));
    }
    if measured
        .iter()
        .any(|(name, _, _)| name.starts_with("centre"))
    {
        because.push(format!(
            "a centre follower's walls are alike within {STYLE_MARGIN_M} m, the judge's style margin"
        ));
    }
    if measured.is_empty() {
        because.push("no successful controller closed a lap".to_string());
    }
    Claim {
        claim: "MLW / MRW order as the style (a left follower nearer its left wall, a right follower nearer its right, a centre follower alike)",
        verdict: tally(held.len(), measured.len()),
        because: because.join("; "),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use experiment::summary::{AgreementSummary, DemoSummary, TableOneCounts};

    fn demo(name: &str, successes: usize, single: &[&str]) -> DemoSummary {
        DemoSummary {
            name: name.to_string(),
            successes,
            subsets: 255,
            single_types: single.iter().map(|s| s.to_string()).collect(),
            first_reasons: Vec::new(),
        }
    }

    fn walls(name: &str, mlw: f64, mrw: f64) -> (String, WallMeans) {
        (
            name.to_string(),
            WallMeans {
                laps: 3,
                mlw_m: Some(mlw),
                mrw_m: Some(mrw),
                mlw_filtered_m: None,
                mrw_filtered_m: None,
            },
        )
    }

    fn full_run() -> Summary {
        Summary {
            format: experiment::summary::FORMAT.to_string(),
            seed: 1,
            quick: false,
            world: "office".to_string(),
            departures: Vec::new(),
            demos: vec![
                demo("left-cw", 145, &["AOS"]),
                demo("left-ccw", 82, &[]),
                demo("right-cw", 112, &["AOS"]),
                demo("right-ccw", 71, &["AOS"]),
                demo("centre-cw", 4, &[]),
                demo("centre-ccw", 4, &[]),
            ],
            table_one: Some(TableOneCounts {
                pairs: 3,
                triples: 22,
                four_or_more_minimal: 0,
                four_or_more_total: 119,
                full_set: true,
            }),
            agreement: ["left-ccw", "right-cw", "centre-cw"]
                .iter()
                .zip([(164, Some(0.32)), (198, Some(0.56)), (114, Some(0.02))])
                .map(|(demo, (agreeing, kappa))| AgreementSummary {
                    demo: demo.to_string(),
                    agreeing,
                    subsets: 255,
                    kappa,
                })
                .collect(),
        }
    }

    #[test]
    fn each_claim_gets_one_sentence_with_its_verdict() {
        let walls = [walls("left-cw", 1.41, 4.86), walls("centre-cw", 3.60, 2.91)];
        let said: Vec<String> = claims(&full_run(), &walls)
            .iter()
            .map(ToString::to_string)
            .collect();
        assert_eq!(said.len(), 5);
        assert!(
            said[0].starts_with("Every one of the six styles is learned by many subsets: partly reproduced — left-cw, left-ccw, right-cw and right-ccw are learned by at least 19 subsets, as many as learned left-follow clockwise in the paper;")
                && said[0].contains("only centre-cw by 4 and centre-ccw by 4"),
            "{}",
            said[0]
        );
        assert!(said[1].contains(": partly reproduced — 3 two-type and 22 three-type subsets succeed where the paper found 2 and 3, 0 of four or more"), "{}", said[1]);
        assert!(
            said[2].ends_with("not reproduced — AOS alone learns left-cw, right-cw and right-ccw."),
            "{}",
            said[2]
        );
        assert!(said[3].contains(": not reproduced — left-ccw agrees on 64%, right-cw on 78% and centre-cw on 45% of subsets, none on 90% or more."), "{}", said[3]);
        assert!(said[4].contains(": partly reproduced — in order: left-cw 1.41 / 4.86 m; out of order: centre-cw 3.60 / 2.91 m, 0.69 m apart; a centre follower's walls are alike within 0.5 m"), "{}", said[4]);
    }

    #[test]
    fn a_run_that_learned_nothing_tests_no_agreement_and_reproduces_no_style() {
        let mut nothing = full_run();
        nothing.quick = true;
        nothing.demos.truncate(1);
        nothing.demos[0].successes = 0;
        nothing.demos[0].single_types.clear();
        nothing.demos.push(demo("centre-cw", 0, &[]));
        nothing.table_one = Some(TableOneCounts {
            pairs: 0,
            triples: 0,
            four_or_more_minimal: 0,
            four_or_more_total: 0,
            full_set: false,
        });
        nothing.agreement = vec![AgreementSummary {
            demo: "centre-cw".to_string(),
            agreeing: 93,
            subsets: 93,
            kappa: None,
        }];
        let c = claims(&nothing, &[]);
        let verdicts: Vec<Verdict> = c.iter().map(|c| c.verdict).collect();
        assert_eq!(
            verdicts,
            [
                Verdict::Not,
                Verdict::Not,
                Verdict::Untested,
                Verdict::Untested,
                Verdict::Untested
            ]
        );
        assert!(
            c[3].because.contains("left-cw succeeds on no subset"),
            "{}",
            c[3]
        );
        assert!(
            c[0].because
                .contains("only left-cw by 0 and centre-cw by 0"),
            "{}",
            c[0]
        );
    }
}
