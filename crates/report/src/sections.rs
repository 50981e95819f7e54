//! The paper's experiment in the report's words: the bottom line, what was run, success per
//! demonstration, Table I, agreement, wall distances, behavior correlations, why controllers
//! failed and how the runs ended; every figure the paper gives set beside ours.

use crate::Experiment;
use crate::blocks::{Block, table};
use crate::claims::Claim;
use crate::paper;
use crate::words::{metres, share};
use behaviors::PrimitiveType;
use experiment::analysis::{self, Outcomes};
use experiment::summary::{Summary, counted, readable};
use experiment::sweep::{self, DmaxRule};
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

/// The demonstration every other is set beside (the paper's Table I).
const REFERENCE: &str = "left-cw";

/// The report's sections on the paper's experiment, with the trajectory figure (if any) in
/// its place after the wall distances.
pub(crate) fn paper_sections(
    e: &Experiment,
    summary: &Summary,
    claims: &[Claim],
    teaching: Option<String>,
    trajectories: Option<Block>,
) -> Vec<Block> {
    let outcomes: Vec<(String, Outcomes)> = e
        .swept
        .demos
        .iter()
        .map(|d| (d.name.clone(), Outcomes::of(&e.swept.results, &d.name)))
        .collect();
    let left = outcomes
        .iter()
        .find(|(n, _)| n == REFERENCE)
        .map(|(_, o)| o);
    let mut b = Vec::new();
    bottom_line(&mut b, summary, claims, teaching);
    what_was_run(&mut b, e);
    success(&mut b, e, &outcomes);
    if let Some(o) = left {
        table_one(&mut b, o);
        agreement(&mut b, e, summary, &outcomes, o);
    }
    walls(&mut b, e);
    if let Some(fig) = trajectories {
        b.push(Block::Heading("Trajectories (the paper's Fig. 4)".into()));
        b.push(fig);
    }
    if let Some(o) = left {
        correlations(&mut b, o);
    }
    failures(&mut b, e);
    runs_ended(&mut b, e);
    b
}

/// The paper's claims, a sentence each with its verdict; teaching, if it ran; then the
/// numbers.
fn bottom_line(b: &mut Vec<Block>, summary: &Summary, claims: &[Claim], teaching: Option<String>) {
    b.push(Block::Heading("The bottom line".into()));
    b.push(Block::List(
        claims
            .iter()
            .map(|c| format!("{}: **{}** — {}.", c.claim, c.verdict, c.because))
            .collect(),
    ));
    b.extend(teaching.map(Block::Para));
    b.push(Block::Para(summary.findings()));
}

/// The wall distances of every demonstration's successful controllers, in order.
pub(crate) fn wall_means(e: &Experiment) -> Vec<(String, analysis::WallMeans)> {
    e.swept
        .demos
        .iter()
        .map(|d| {
            (
                d.name.clone(),
                analysis::wall_means(&e.swept.results, &d.name),
            )
        })
        .collect()
}

fn what_was_run(b: &mut Vec<Block>, e: &Experiment) {
    let (plan, swept) = (e.plan, e.swept);
    let c = &plan.config;
    b.push(Block::Heading("What was run".into()));
    // The world is said where the report says what was run.
    b.push(Block::Para(world_sentence(e.world)));
    let quick = if e.meta.quick {
        format!(
            "**This is the quick subset** (`--quick`): {} of the six demonstrations ({}), the {} subsets of up to three types and the full set, judged runs of {:.0} s instead of the full experiment's {:.0} s; counts over all 255 subsets need the full run.",
            swept.demos.len(),
            swept
                .demos
                .iter()
                .map(|d| d.name.as_str())
                .collect::<Vec<_>>()
                .join(", "),
            plan.subsets.len(),
            c.run_duration_s,
            experiment::sweep::SweepConfig::default().run_duration_s
        )
    } else {
        "This is the full experiment.".to_string()
    };
    b.push(Block::Para(format!(
        "Each of {} demonstrations ({:.0} simulated seconds of the scripted teacher, seed {}) was learned with {} type subsets by {} (seed {}); each controller was judged from {} random starts on the demonstrated route for {:.0} simulated seconds, and succeeds when at least {} of its runs do. {quick}",
        swept.demos.len(),
        c.demo_duration_s,
        c.demo_seed,
        plan.subsets.len(),
        c.estimator.as_estimator().name(),
        c.learn_seed,
        c.starts,
        c.run_duration_s,
        c.needed(),
    )));
    let paper = behaviors::PrimitiveConfig::default();
    let chosen = || {
        let each: Vec<String> = swept
            .demos
            .iter()
            .map(|d| format!("{} {} m", d.name, d.dmax))
            .collect();
        each.join(", ")
    };
    let carried = "each demonstration's controllers were learned with its own and carry it (`dmax_m`) into their judged runs";
    if c.dmax_rule == DmaxRule::CrossValidated {
        b.push(Block::Para(format!(
            "**Preconditions fitted to each demonstration** (`--dmax auto`; the paper's setting is dmax = {} m): dmax chosen from {} to {} m by {}-fold blocked cross-validation of the held-out heading error of the all-types controller on the demonstration alone (never the judge), hysteresis ±{} m; {carried}: {}.",
            paper.dmax,
            learn::DMAX_GRID[0],
            learn::DMAX_GRID[learn::DMAX_GRID.len() - 1],
            learn::FOLDS,
            c.hysteresis,
            chosen()
        )));
    } else if c.dmax_rule == DmaxRule::Steadiest {
        b.push(Block::Para(format!(
            "**Preconditions where each demonstration's BAC holds** (`--dmax steady`; the paper's setting is dmax = {} m): dmax chosen from {} to {} m as the one with the fewest BAC runs over the demonstration with all eight types (the paper's unless another has at least {:.0}% fewer; the demonstration alone, never the judge), hysteresis ±{} m; {carried}: {}.",
            paper.dmax,
            learn::STEADY_GRID[0],
            learn::STEADY_GRID[learn::STEADY_GRID.len() - 1],
            100.0 * learn::STEADY_MIN_CUT,
            c.hysteresis,
            chosen()
        )));
    } else if c.dmax != paper.dmax || c.hysteresis != paper.hysteresis {
        b.push(Block::Para(format!(
            "**Preconditions: dmax = {} m, hysteresis ±{} m** (`--dmax`, `--hysteresis`, SPEC §4; the paper's setting is dmax = {} m without hysteresis): every controller was learned with them and carries them (`dmax_m`, `hysteresis_m`) into its judged runs.",
            c.dmax, c.hysteresis, paper.dmax
        )));
    }
    if c.recoveries.per_min > 0.0 {
        b.push(Block::Para(format!(
            "**Demonstrations that show recoveries** (`--recoveries {}`, DART; the paper's demonstrations have none): the teacher's drive was perturbed in short seeded episodes ({}–{} s: a {}–{}° push toward the wall, or its turn withheld) at that chance per minute, with at least {} s of its own driving after each; the perturbed steps were left out of learning and the recoveries learned.",
            c.recoveries.per_min,
            teacher::perturb::EPISODE_S.0,
            teacher::perturb::EPISODE_S.1,
            teacher::perturb::OFFSET_DEG.0,
            teacher::perturb::OFFSET_DEG.1,
            teacher::perturb::RECOVER_S,
        )));
    }
    b.push(Block::Para(format!(
        "bfuse {}; to rerun exactly, in the repository's folder (the result does not depend on the thread count; once built, `target/release/bfuse {}` is the same):",
        env!("CARGO_PKG_VERSION"),
        e.rerun
    )));
    b.push(Block::Code(format!(
        "cargo run --release -p bfuse -- {}",
        e.rerun
    )));
}

fn success(b: &mut Vec<Block>, e: &Experiment, outcomes: &[(String, Outcomes)]) {
    let swept = e.swept;
    b.push(Block::Heading("Success per demonstration".into()));
    let rows = swept
        .demos
        .iter()
        .zip(outcomes)
        .map(|(d, (_, o))| {
            let single = o.successes_of_size(1);
            vec![
                d.name.clone(),
                share(o.successes().len(), o.len()),
                if single.is_empty() {
                    "none".to_string()
                } else {
                    single
                        .into_iter()
                        .map(sweep::subset_name)
                        .collect::<Vec<_>>()
                        .join(", ")
                },
                teacher_verdict(&d.teacher_judgement),
            ]
        })
        .collect();
    b.push(table(
        &[
            "demonstration",
            "successful subsets",
            "single types that succeed (the paper: none)",
            "the teacher's own run judged a success",
        ],
        rows,
    ));
}

fn table_one(b: &mut Vec<Block>, o: &Outcomes) {
    let t = analysis::table_one(o);
    b.push(Block::Heading("Table I: left-follow clockwise".into()));
    b.push(table(
        &["", "ours", "the paper's"],
        vec![
            vec![
                "two-type subsets".into(),
                counted_list(&t.pairs),
                paper::PAIRS.to_string(),
            ],
            vec![
                "three-type subsets".into(),
                counted_list(&t.triples),
                paper::TRIPLES.to_string(),
            ],
            vec![
                "four or more types, leaving out every set that holds a successful pair or triple".into(),
                t.four_or_more_minimal.to_string(),
                format!(
                    "{} (the paper counted the full set among them, although it holds the pairs above)",
                    paper::FOUR_OR_MORE
                ),
            ],
            vec![
                "four or more types, all of them".into(),
                t.four_or_more_total.to_string(),
                "–".into(),
            ],
            vec![
                "the full set succeeds".into(),
                if t.full_set { "yes" } else { "no" }.into(),
                "yes".into(),
            ],
        ],
    ));
}

/// `2: ROF,AOS; ROR,AOS`, or `0` when there are none.
fn counted_list(names: &[String]) -> String {
    if names.is_empty() {
        "0".to_string()
    } else {
        format!("{}: {}", names.len(), names.join("; "))
    }
}

/// A row of the agreement table: its shares and kappa, or why they mean nothing.
fn agreement_row(demo: &str, a: &analysis::Agreement, nothing: Option<String>) -> Vec<String> {
    match nothing {
        Some(why) => vec![
            demo.to_string(),
            "–".into(),
            format!("means nothing: {why}"),
            "–".into(),
        ],
        None => vec![
            demo.to_string(),
            share(a.sampled.0, a.sampled.1),
            share(a.all.0, a.all.1),
            a.kappa.map_or("–".into(), |k| format!("{k:.2}")),
        ],
    }
}

fn agreement(
    b: &mut Vec<Block>,
    e: &Experiment,
    summary: &Summary,
    outcomes: &[(String, Outcomes)],
    reference_outcomes: &Outcomes,
) {
    let plan = e.plan;
    let reference = REFERENCE;
    b.push(Block::Heading(
        "Agreement with left-follow clockwise".into(),
    ));
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(plan.config.eval_seed);
    let reference_successes = reference_outcomes.successes().len();
    let reference_failures = reference_outcomes.len() - reference_successes;
    let rows = outcomes
        .iter()
        .filter(|(n, _)| n != reference)
        .map(|(n, o)| {
            // Every row draws its sample, so that each row's draw stays the same.
            let a = analysis::agreement(reference_outcomes, o, n, &mut rng);
            let nothing = summary
                .agreement
                .iter()
                .find(|s| s.demo == *n)
                .and_then(|s| summary.agreement_means_nothing(s));
            agreement_row(n, &a, nothing)
        })
        .collect();
    b.push(Block::Para(format!(
        "Subset by subset, does the controller learned from another demonstration succeed (in that demonstration's own style) exactly when left-follow clockwise's does? The paper's figure, about {:.0}%, was taken over left-follow clockwise's successes plus a random sample of its failures; ours is computed the same way (as many failures as successes, drawn with the seed), over all subsets, and as Cohen's kappa (agreement beyond chance).",
        paper::AGREEMENT * 100.0
    )));
    if reference_failures <= reference_successes {
        b.push(Block::Para(format!(
            "Here left-follow clockwise has {reference_successes} successes and only {reference_failures} failures, so the paper's sample takes every failure: its column equals the one over all subsets."
        )));
    }
    b.push(table(
        &[
            "demonstration",
            "paper's sampling",
            "all subsets",
            "Cohen's kappa",
        ],
        rows,
    ));
}

fn walls(b: &mut Vec<Block>, e: &Experiment) {
    let (plan, swept) = (e.plan, e.swept);
    let c = &plan.config;
    b.push(Block::Heading("Wall distances (MLW / MRW)".into()));
    b.push(Block::Para(format!(
        "Mean distance to the left / right wall from the ±90° laser beams over one full lap of the route by each successful controller (at most {:.0} simulated minutes), every reading kept as the paper did (junction openings read up to {:.0} m), and filtered (openings left out); only laps that closed count. A successful controller's lap can still end early: its judged runs were {:.0} s from {} starts, a lap is longer and starts elsewhere. The learned controllers' columns are the finding. The paper gives one pair per style, not per direction.",
        c.lap_limit_s / 60.0,
        sim::RobotParams::default().laser.max_range,
        c.run_duration_s,
        c.starts,
    )));
    b.push(Block::Para(teacher_calibration(e)));
    let rows = swept
        .demos
        .iter()
        .map(|d| {
            let w = analysis::wall_means(&swept.results, &d.name);
            let paper = paper::walls(&d.name);
            let laps: Vec<_> = sweep::results_of(&swept.results, &d.name)
                .filter_map(|r| r.lap.as_ref())
                .collect();
            let why = counted(laps.iter().filter(|l| !l.closed).map(|l| {
                l.reasons
                    .first()
                    .map_or("time limit".to_string(), |r| readable(r))
            }));
            let why: Vec<String> = why.iter().map(|(r, n)| format!("{n} {r}")).collect();
            vec![
                d.name.clone(),
                if why.is_empty() {
                    format!("{} of {}", w.laps, laps.len())
                } else {
                    format!(
                        "{} of {} (the rest: {})",
                        w.laps,
                        laps.len(),
                        why.join(", ")
                    )
                },
                format!("{} / {}", metres(w.mlw_m), metres(w.mrw_m)),
                format!(
                    "{} / {}",
                    metres(w.mlw_filtered_m),
                    metres(w.mrw_filtered_m)
                ),
                format!("{:.2} / {:.2}", d.metrics.mlw_m, d.metrics.mrw_m),
                paper.map_or("–".into(), |(l, r)| format!("{l:.2} / {r:.2}")),
            ]
        })
        .collect();
    b.push(table(
        &[
            "demonstration",
            "closed laps of the successful controllers",
            "MLW / MRW, m",
            "filtered, m",
            "teacher, m",
            "the paper's, m",
        ],
        rows,
    ));
}

/// The teacher's wall distances (demonstration, MLW, MRW) more than [`DIFFERS_M`] from the
/// paper's, each saying whether it was calibrated.
fn teacher_differences(walls: &[(&str, f64, f64)]) -> Vec<String> {
    let mut differ = Vec::new();
    for &(name, mlw, mrw) in walls {
        let Some((paper_left, paper_right)) = paper::walls(name) else {
            continue;
        };
        let style = name.split('-').next().unwrap_or_default();
        for (wall, ours, theirs, calibrated) in [
            ("MLW", mlw, paper_left, style == "left"),
            ("MRW", mrw, paper_right, style == "right"),
        ] {
            if (ours - theirs).abs() > DIFFERS_M {
                let note = if calibrated {
                    ", although calibrated"
                } else {
                    ""
                };
                differ.push(format!(
                    "{name} {wall} {ours:.2} m (the paper's {theirs:.2} m{note})"
                ));
            }
        }
    }
    differ
}

/// A teacher's figure this far from the paper's is said to differ, metres.
const DIFFERS_M: f64 = 0.3;

/// What of the teacher was calibrated to the paper, and where its figures differ from the
/// paper's all the same.
fn teacher_calibration(e: &Experiment) -> String {
    let walls: Vec<(&str, f64, f64)> = e
        .swept
        .demos
        .iter()
        .map(|d| (d.name.as_str(), d.metrics.mlw_m, d.metrics.mrw_m))
        .collect();
    let differ = teacher_differences(&walls);
    let differ = if differ.is_empty() {
        format!("here all the teacher's figures lie within {DIFFERS_M} m of the paper's")
    } else {
        format!(
            "these of the teacher's figures differ from the paper's by more than {DIFFERS_M} m: {}",
            differ.join(", ")
        )
    };
    format!(
        "The teacher's column is its own {:.0} s demonstration, and only part of it is calibrated (SPEC §10): the left follower keeps its left wall at {} m, chosen so that its full-lap MLW lands near the paper's 1.41 m, and the right follower its right wall at {} m, so that its MRW lands near the paper's 1.68 m. Nothing else was tuned to the paper: the far wall of a wall follower (the left follower's MRW, the right follower's MLW) and both walls of the centre follower, which keeps the corridor's middle, follow from the building's openings and corridor widths; {differ}.",
        e.plan.config.demo_duration_s,
        teacher::LEFT_WALL_M,
        teacher::RIGHT_WALL_M,
    )
}

fn correlations(b: &mut Vec<Block>, o: &Outcomes) {
    b.push(Block::Heading(
        "Behavior correlations (left-follow clockwise)".into(),
    ));
    let given = [PrimitiveType::Rot, PrimitiveType::Ront];
    let rows = [PrimitiveType::Ron, PrimitiveType::Aon, PrimitiveType::Ror]
        .into_iter()
        .map(|t| {
            let (same, pairs) = analysis::unchanged_by(o, t, &given);
            let cell = if pairs < analysis::MIN_PAIRS {
                format!("too few subsets swept ({pairs})")
            } else {
                share(same, pairs)
            };
            vec![t.name().to_string(), cell]
        })
        .collect();
    b.push(Block::Para(
        "The paper saw that once ROT and RONT are in, RON, AON and ROR do not change success. Ours: the share of subsets holding ROT and RONT whose success stays the same when the type is added."
            .into(),
    ));
    b.push(table(
        &["type", "success unchanged by adding it, given ROT and RONT"],
        rows,
    ));
    let found = analysis::indifferences(o);
    let list = if found.is_empty() {
        "no type is indifferent in any such context".to_string()
    } else {
        found
            .iter()
            .map(|f| format!("{} given {} ({} pairs)", f.kind, f.given.join("+"), f.pairs))
            .collect::<Vec<_>>()
            .join("; ")
    };
    b.push(Block::Para(format!(
        "Searching every context of one or two other types (tested on at least {} subset pairs; the smallest context only): {list}.",
        analysis::MIN_PAIRS
    )));
    b.push(Block::Para(
        "Some of this follows from the primitives' definitions (SPEC §3), not from learning: RON ≡ −AON, so with non-negative weights a subset holding one of them can express the other only through the pair; RONT is AO turned by 90° (same activation); where only one side has near beams, ROF ≡ −AO of that side; and a single active primitive's weight never changes the heading, so single-type controllers follow that primitive alone.".into(),
    ));
}

fn failures(b: &mut Vec<Block>, e: &Experiment) {
    let swept = e.swept;
    b.push(Block::Heading("Why controllers failed".into()));
    b.push(Block::Para(
        "Where our counts differ from the paper's, the failures say why: the judge's reasons over every judged run of every subset. A run can fail for several reasons and each counts here, so a reason can count more runs than in the bottom line, which counts each failed run once, by its first reason. The paper judged by eye; here every threshold is written down (the judge's documentation in `crates/experiment/src/judge.rs`)."
            .into(),
    ));
    let rows = swept
        .demos
        .iter()
        .map(|d| {
            let runs: Vec<_> = sweep::results_of(&swept.results, &d.name)
                .flat_map(|r| &r.runs)
                .collect();
            let counts = counted(
                runs.iter()
                    .flat_map(|r| r.reasons.iter().map(|x| readable(x))),
            );
            let ok = runs.iter().filter(|r| r.success).count();
            vec![
                d.name.clone(),
                share(ok, runs.len()),
                counts
                    .iter()
                    .map(|(n, c)| format!("{n} {c}"))
                    .collect::<Vec<_>>()
                    .join(", "),
            ]
        })
        .collect();
    b.push(table(
        &[
            "demonstration",
            "successful runs",
            "reasons of the failed runs",
        ],
        rows,
    ));
}

fn runs_ended(b: &mut Vec<Block>, e: &Experiment) {
    let swept = e.swept;
    b.push(Block::Heading("How the runs ended".into()));
    let runs: Vec<_> = swept.results.iter().flat_map(|r| &r.runs).collect();
    let early = runs.iter().filter(|r| r.stopped_early).count();
    let steps: u64 = runs.iter().map(|r| r.steps).sum();
    let reused = swept.results.len() - e.ran;
    b.push(Block::Para(format!(
        "{} controllers: {} simulated steps in {} judged runs, {:.0}% of them stopped early once their verdict could no longer change. This report ran {} of them now in {:.1} s wall{}. Every controller's runs are in `results.csv` and `results.json`.",
        swept.results.len(),
        steps,
        runs.len(),
        if runs.is_empty() { 0.0 } else { 100.0 * early as f64 / runs.len() as f64 },
        e.ran,
        e.seconds,
        if reused == 0 {
            String::new()
        } else {
            format!(
                "; {reused} were in the results folder, swept by the same code (verdict code `{}`), with the same settings (`{}`) in the same world (`{}`), so their verdicts are the ones this bfuse gives",
                e.meta.code, e.meta.settings, e.meta.world
            )
        }
    )));
}

/// A table cell for the scripted teacher's own run: `yes`, or `no` and the judge's reasons.
pub(crate) fn teacher_verdict(judgement: &experiment::Judgement) -> String {
    if judgement.success() {
        return "yes".to_string();
    }
    let reasons: Vec<String> = judgement.failures.iter().map(ToString::to_string).collect();
    format!("no: {}", reasons.join(", "))
}

/// The world the report's experiment ran in, with its dimensions.
fn world_sentence(world: &world::World) -> String {
    let size = format!(
        "{:.1} × {:.1} m at {} cm cells",
        world.map.width as f64 * world.map.meta.resolution,
        world.map.height as f64 * world.map.meta.resolution,
        world.map.meta.resolution * 100.0
    );
    let junctions = world.annotations.as_ref().map_or(0, |a| a.junctions.len());
    match world.office_dimensions() {
        Some(d) => format!(
            "World: `{}`, the built-in office with **{} m corridors** ({size}, {junctions} junctions); the first office, with 4 m corridors, is `office-4m`.",
            world.name, d.corridor_width
        ),
        None => format!("World: `{}` ({size}, {junctions} junctions).", world.name),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Regression: the report said the teacher agrees with the paper "by construction"
    /// beside its own left-cw 1.42 / 4.60 m against the paper's 1.41 / 3.13 m.
    #[test]
    fn the_teacher_s_figures_that_differ_from_the_paper_are_named_calibrated_or_not() {
        let walls = [
            ("left-cw", 1.42, 4.60),
            ("centre-cw", 3.80, 2.57),
            ("right-ccw", 3.5, 1.7),
        ];
        assert_eq!(
            teacher_differences(&walls),
            [
                "left-cw MRW 4.60 m (the paper's 3.13 m)",
                "centre-cw MLW 3.80 m (the paper's 1.99 m)",
                "centre-cw MRW 2.57 m (the paper's 2.13 m)",
                "right-ccw MLW 3.50 m (the paper's 2.81 m)",
            ]
        );
        assert_eq!(
            teacher_differences(&[("left-cw", 2.0, 3.1)]),
            ["left-cw MLW 2.00 m (the paper's 1.41 m, although calibrated)"]
        );
    }

    /// Regression: a quick report's Table I printed `0:` with an empty list.
    #[test]
    fn an_empty_table_one_row_is_a_plain_zero() {
        assert_eq!(counted_list(&[]), "0");
        let two = ["ROF,AOS".to_string(), "ROR,AOS".to_string()];
        assert_eq!(counted_list(&two), "2: ROF,AOS; ROR,AOS");
    }

    /// Regression: a run where no subset succeeds gave "100%" agreement.
    #[test]
    fn an_agreement_that_means_nothing_has_no_share() {
        let a = analysis::Agreement {
            demo: "centre-cw".into(),
            sampled: (93, 93),
            all: (93, 93),
            kappa: None,
        };
        let why = Some("left-cw succeeds on no subset".to_string());
        let row = agreement_row("centre-cw", &a, why);
        assert_eq!(row[2], "means nothing: left-cw succeeds on no subset");
        assert!(row.iter().all(|cell| !cell.contains('%')), "{row:?}");
        assert_eq!(agreement_row("centre-cw", &a, None)[2], "93/93 (100%)");
    }
}
