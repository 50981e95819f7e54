//! `bfuse reproduce`: the paper's experiment rerun, and its report.
//!
//! The report is built once as a list of blocks (headings, paragraphs, tables, figures) and
//! written twice, as Markdown and as HTML, so both always say the same.

use crate::cli::ReproduceArgs;
use crate::sweeping::{Plan, Swept};
use anyhow::{Context, Result};
use behaviors::PrimitiveType;
use experiment::analysis::{self, Outcomes};
use experiment::summary::{Summary, counted, readable};
use experiment::sweep::{self, ControllerResult};
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use std::fmt::Write;
use std::path::Path;

/// The paper's figures (SPEC §9), for the report to set ours beside.
mod paper {
    /// Table I: two-type and three-type subsets that learned left-follow clockwise, and the
    /// "14 others of 4 or more".
    pub const PAIRS: usize = 2;
    pub const TRIPLES: usize = 3;
    pub const FOUR_OR_MORE: usize = 14;
    /// Agreement of the other five demonstrations with left-follow clockwise.
    pub const AGREEMENT: f64 = 0.95;
    /// MLW / MRW by demonstration (clockwise and counter-clockwise are not told apart for the
    /// wall-followers; centre-right is centre clockwise).
    pub fn walls(demo: &str) -> Option<(f64, f64)> {
        match demo {
            "centre-cw" => Some((1.99, 2.13)),
            "centre-ccw" => Some((1.80, 2.03)),
            "right-cw" | "right-ccw" => Some((2.81, 1.68)),
            "left-cw" | "left-ccw" => Some((1.41, 3.13)),
            _ => None,
        }
    }
}

enum Block {
    Heading(String),
    Para(String),
    Table {
        head: Vec<String>,
        rows: Vec<Vec<String>>,
    },
    /// A figure: its files, its caption and its SVG, inlined in the HTML.
    Figure {
        svg: String,
        png: String,
        caption: String,
        inline: String,
    },
    Code(String),
}

fn table(head: &[&str], rows: Vec<Vec<String>>) -> Block {
    Block::Table {
        head: head.iter().map(|h| h.to_string()).collect(),
        rows,
    }
}

fn metres(x: Option<f64>) -> String {
    x.map_or("–".to_string(), |v| format!("{v:.2}"))
}

fn share(a: usize, n: usize) -> String {
    if n == 0 {
        "–".to_string()
    } else {
        format!("{a}/{n} ({:.0}%)", 100.0 * a as f64 / n as f64)
    }
}

fn markdown(blocks: &[Block]) -> String {
    let mut s = String::new();
    for b in blocks {
        match b {
            Block::Heading(t) => {
                let _ = writeln!(s, "## {t}\n");
            }
            Block::Para(t) => {
                let _ = writeln!(s, "{t}\n");
            }
            Block::Table { head, rows } => {
                let _ = writeln!(s, "| {} |", head.join(" | "));
                let _ = writeln!(s, "|{}", "---|".repeat(head.len()));
                for r in rows {
                    let _ = writeln!(s, "| {} |", r.join(" | "));
                }
                s.push('\n');
            }
            Block::Figure {
                svg, png, caption, ..
            } => {
                let _ = writeln!(
                    s,
                    "![{caption}]({svg})\n\n*{caption}* (also [{png}]({png}))\n"
                );
            }
            Block::Code(t) => {
                let _ = writeln!(s, "```sh\n{t}\n```\n");
            }
        }
    }
    s
}

fn escape(t: &str) -> String {
    t.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// Markdown's inline `code` and **bold** as HTML, the rest escaped.
fn inline(t: &str) -> String {
    let mut out = String::new();
    for (i, part) in escape(t).split('`').enumerate() {
        if i % 2 == 1 {
            let _ = write!(out, "<code>{part}</code>");
        } else {
            for (j, p) in part.split("**").enumerate() {
                if j % 2 == 1 {
                    let _ = write!(out, "<strong>{p}</strong>");
                } else {
                    out.push_str(p);
                }
            }
        }
    }
    out
}

fn html(title: &str, blocks: &[Block]) -> String {
    let mut s = format!(
        "<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{}</title>\n<style>body{{font-family:sans-serif;max-width:60em;margin:2em auto;padding:0 1em;line-height:1.4}}table{{border-collapse:collapse;margin:1em 0}}td,th{{border:1px solid #ccc;padding:.2em .6em;text-align:left}}img,figure svg{{max-width:100%;height:auto}}pre{{background:#f4f4f4;padding:.6em}}</style></head><body>\n<h1>{}</h1>\n",
        escape(title),
        escape(title)
    );
    for b in blocks {
        match b {
            Block::Heading(t) => {
                let _ = writeln!(s, "<h2>{}</h2>", inline(t));
            }
            Block::Para(t) => {
                let _ = writeln!(s, "<p>{}</p>", inline(t));
            }
            Block::Table { head, rows } => {
                s.push_str("<table><tr>");
                for h in head {
                    let _ = write!(s, "<th>{}</th>", inline(h));
                }
                s.push_str("</tr>\n");
                for r in rows {
                    s.push_str("<tr>");
                    for c in r {
                        let _ = write!(s, "<td>{}</td>", inline(c));
                    }
                    s.push_str("</tr>\n");
                }
                s.push_str("</table>\n");
            }
            Block::Figure {
                png,
                caption,
                inline: figure,
                ..
            } => {
                let _ = writeln!(
                    s,
                    "<figure>{figure}<figcaption>{c} (also <a href=\"{png}\">{png}</a>)</figcaption></figure>",
                    c = inline(caption)
                );
            }
            Block::Code(t) => {
                let _ = writeln!(s, "<pre><code>{}</code></pre>", escape(t));
            }
        }
    }
    s.push_str("</body></html>\n");
    s
}

/// The subset whose weights, convergence and held-out errors the report plots: the full set
/// for every demonstration, a rule that ignores the judge, so that the evidence is not
/// shown only where the verdict was good.
const EVIDENCE_SUBSET: u8 = 255;

/// The successful controller a trajectory panel shows (picked by the verdict, and its
/// caption says so): the full set if it succeeded, else the one with the most successful
/// runs, then the most types.
fn showcase(results: &[ControllerResult], demo: &str) -> Option<u8> {
    sweep::results_of(results, demo)
        .filter(|r| r.success)
        .max_by_key(|r| (r.bits == 255, r.successes, r.bits.count_ones(), r.bits))
        .map(|r| r.bits)
}

/// The paper's Fig. 4: centre clockwise, centre counter-clockwise, right and left.
fn figure(
    dir: &Path,
    swept: &Swept,
    plan: &Plan,
    world: &crate::simulate::Scene,
) -> Result<Option<Block>> {
    let scene = crate::sweeping::scene_of(world)?;
    let mut pictures = Vec::new();
    let mut shown = Vec::new();
    for name in ["centre-cw", "centre-ccw", "right-cw", "left-cw"] {
        let Some(demo) = swept.demos.iter().find(|d| d.name == name) else {
            continue;
        };
        let mut picture = draw::Picture::new(&world.world.map);
        match showcase(&swept.results, name) {
            Some(bits) => {
                let poses = sweep::trajectory(
                    &scene,
                    demo,
                    bits,
                    &plan.config,
                    plan.config.run_duration_s,
                )?;
                let path: Vec<[f64; 2]> = poses.iter().map(|p| [p.x, p.y]).collect();
                if let Some(&start) = path.first() {
                    picture.push(draw::Shape::Circle {
                        centre: start,
                        radius: 0.5,
                        colour: draw::Colour::RED,
                        filled: true,
                    });
                }
                picture.path(path, draw::Colour::RED, 0.12);
                picture.title = format!("{name}: {}", sweep::subset_name(bits));
                shown.push(format!("{name} learned with {}", sweep::subset_name(bits)));
            }
            None => {
                picture.title = format!("{name}: no successful controller");
                shown.push(format!("{name}: no successful controller to show"));
            }
        }
        pictures.push(picture);
    }
    if pictures.is_empty() {
        return Ok(None);
    }
    let svg = draw::panels_svg(&pictures, 2);
    crate::worlds::write_file(&dir.join("trajectories.svg"), svg.as_bytes())?;
    crate::worlds::write_file(
        &dir.join("trajectories.png"),
        &draw::panels_png(&pictures, 2, 2),
    )?;
    Ok(Some(Block::Figure {
        inline: svg,
        svg: "trajectories.svg".into(),
        png: "trajectories.png".into(),
        caption: format!(
            "Trajectories of learned controllers over one judged run ({:.0} simulated seconds) from a random start (red disc) on each demonstration's route, as the paper's Fig. 4 (panels left to right, top to bottom): {}. Each panel's controller was picked by the judge's verdict, as the paper's figure shows successful ones: the full set if it succeeded, else the one with the most successful runs.",
            plan.config.run_duration_s,
            shown.join("; ")
        ),
    }))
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

fn blocks(
    args: &ReproduceArgs,
    plan: &Plan,
    swept: &Swept,
    summary: &Summary,
    figure: Option<Block>,
) -> Vec<Block> {
    let mut b = Vec::new();
    let reference = "left-cw";
    let outcomes: Vec<(String, Outcomes)> = swept
        .demos
        .iter()
        .map(|d| (d.name.clone(), Outcomes::of(&swept.results, &d.name)))
        .collect();
    let left = outcomes
        .iter()
        .find(|(n, _)| n == reference)
        .map(|(_, o)| o);
    let c = &plan.config;
    b.push(Block::Heading("The bottom line".into()));
    b.push(Block::Para(format!(
        "The paper claims that a fusion of generic primitives, weighted by a particle filter from one demonstration, learns each of six navigation styles (left, right and centre following, clockwise and counter-clockwise) with many subsets of the eight behavior types: for left-follow clockwise 2 subsets of two types, 3 of three and 14 of four or more, no single type, and about 95% agreement of the other styles with it. {}",
        summary.findings()
    )));
    b.push(Block::Heading("What was run".into()));
    let quick = if plan.meta.quick {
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
    if c.dmax != paper.dmax || c.hysteresis != paper.hysteresis {
        b.push(Block::Para(format!(
            "**Preconditions: dmax = {} m, hysteresis ±{} m** (`--dmax`, `--hysteresis`, SPEC §4; the paper's setting is dmax = {} m without hysteresis): every controller was learned with them and carries them (`dmax_m`, `hysteresis_m`) into its judged runs.",
            c.dmax, c.hysteresis, paper.dmax
        )));
    }
    b.push(Block::Para(format!(
        "bfuse {}; to rerun exactly (the result does not depend on the thread count):",
        env!("CARGO_PKG_VERSION")
    )));
    b.push(Block::Code(rerun_command(args)));

    b.push(Block::Heading("Success per demonstration".into()));
    let rows = swept
        .demos
        .iter()
        .zip(&outcomes)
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

    if let Some(o) = left {
        let t = analysis::table_one(o);
        b.push(Block::Heading("Table I: left-follow clockwise".into()));
        b.push(table(
            &["", "ours", "the paper's"],
            vec![
                vec![
                    "two-type subsets".into(),
                    format!("{}: {}", t.pairs.len(), t.pairs.join("; ")),
                    paper::PAIRS.to_string(),
                ],
                vec![
                    "three-type subsets".into(),
                    format!("{}: {}", t.triples.len(), t.triples.join("; ")),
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

    if let Some(reference_outcomes) = left {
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
                let a = analysis::agreement(reference_outcomes, o, n, &mut rng);
                vec![
                    n.clone(),
                    share(a.sampled.0, a.sampled.1),
                    share(a.all.0, a.all.1),
                    a.kappa.map_or("–".into(), |k| format!("{k:.2}")),
                ]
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

    b.push(Block::Heading("Wall distances (MLW / MRW)".into()));
    b.push(Block::Para(format!(
        "Mean distance to the left / right wall from the ±90° laser beams over one full lap of the route by each successful controller (at most {:.0} simulated minutes), every reading kept as the paper did (junction openings read up to {:.0} m), and filtered (openings left out); only laps that closed count. A successful controller's lap can still end early: its judged runs were {:.0} s from {} starts, a lap is longer and starts elsewhere. The teacher's column is its own {:.0} s demonstration, and it is **calibrated, not found**: the teacher's wall distance was tuned so that its own MLW / MRW land near the paper's (SPEC §10), so it agrees with the paper by construction. The learned controllers' columns are the finding. The paper gives one pair per style, not per direction.",
        c.lap_limit_s / 60.0,
        sim::RobotParams::default().laser.max_range,
        c.run_duration_s,
        c.starts,
        c.demo_duration_s
    )));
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
            "teacher (calibrated to the paper), m",
            "the paper's, m",
        ],
        rows,
    ));

    if let Some(fig) = figure {
        b.push(Block::Heading("Trajectories (the paper's Fig. 4)".into()));
        b.push(fig);
    }

    if let Some(o) = left {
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

    b.push(Block::Heading("Why controllers failed".into()));
    b.push(Block::Para(
        "Where our counts differ from the paper's, the failures say why: the judge's reasons over every judged run of every subset (a run can fail for several). The paper judged by eye; here every threshold is written down (the judge's documentation in `crates/experiment/src/judge.rs`)."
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

    b.push(Block::Heading("How the runs ended".into()));
    let runs: Vec<_> = swept.results.iter().flat_map(|r| &r.runs).collect();
    let early = runs.iter().filter(|r| r.stopped_early).count();
    let steps: u64 = runs.iter().map(|r| r.steps).sum();
    let reused = swept.results.len() - swept.ran;
    b.push(Block::Para(format!(
        "{} controllers: {} simulated steps in {} judged runs, {:.0}% of them stopped early once their verdict could no longer change. This report ran {} of them now in {:.1} s wall{}. Every controller's runs are in `results.csv` and `results.json`.",
        swept.results.len(),
        steps,
        runs.len(),
        if runs.is_empty() { 0.0 } else { 100.0 * early as f64 / runs.len() as f64 },
        swept.ran,
        swept.seconds,
        if reused == 0 {
            String::new()
        } else {
            format!(
                "; {reused} were in the results folder, swept by the same code (verdict code `{}`), with the same settings (`{}`) in the same world (`{}`), so their verdicts are the ones this bfuse gives",
                plan.meta.code, plan.meta.settings, plan.meta.world
            )
        }
    )));
    b
}

/// Writes `chart` as DIR/`stem`.svg and .png, as a figure of the report.
fn chart_figure(
    dir: &Path,
    stem: &str,
    chart: &draw::chart::Chart,
    caption: String,
) -> Result<Block> {
    let inline = crate::plots::write(chart, &dir.join(stem))?;
    Ok(Block::Figure {
        svg: format!("{stem}.svg"),
        png: format!("{stem}.png"),
        caption,
        inline,
    })
}

/// The report's plots: success by subset size, each type's effect, the learned weights of
/// one controller with their spread, the filter's convergence on its busiest BAC, and
/// held-out heading errors per demonstration.
fn plots(dir: &Path, swept: &Swept, plan: &Plan) -> Result<Vec<Block>> {
    use crate::plots;
    use experiment::evidence;
    let c = &plan.config;
    let names: Vec<String> = swept.demos.iter().map(|d| d.name.clone()).collect();
    let mut b = vec![Block::Heading("Plots".into())];
    b.push(chart_figure(
        dir,
        "success-by-size",
        &plots::success_by_size(&swept.results, &names),
        format!(
            "Share of each demonstration's type subsets that learn a successful controller, by how many of the 8 types a subset holds ({} subsets in all).",
            swept.results.len()
        ),
    )?);
    b.push(chart_figure(
        dir,
        "type-effect",
        &plots::type_effect(&swept.results),
        "For each behavior type, the share of successful controllers among the subsets that hold it and among those that do not, over every demonstration swept.".into(),
    )?);
    let reference = swept
        .demos
        .iter()
        .find(|d| d.name == "left-cw")
        .or(swept.demos.first());
    if let Some(demo) = reference {
        let bits = EVIDENCE_SUBSET;
        let types = sweep::subset_name(bits);
        let learned =
            sweep::learn_subset(&demo.name, std::slice::from_ref(&demo.recorded), bits, c)?;
        b.push(chart_figure(
            dir,
            "weights",
            &plots::weights(
                &learned.report,
                &format!("Learned weights, {} with {types}", demo.name),
            ),
            format!(
                "The weights learned from {} with {types} (the full set, whatever the judge found of it) for its BACs with the most steps, each with the particle filter's posterior spread. Weights are known up to scale: the largest of a BAC is 1.",
                demo.name
            ),
        )?);
        let counts = [10, 20, 50, 100, 200, 500, 1000, 2000, 5000];
        if let Some(conv) = evidence::convergence(demo, bits, c, &counts)? {
            let most = conv.estimates.last().map_or(0, |e| e.0);
            b.push(chart_figure(
                dir,
                "convergence",
                &plots::convergence(
                    &conv,
                    &format!("Convergence on {} ({}, {types})", conv.bac, demo.name),
                ),
                format!(
                    "The estimator's weights for {}, the BAC of {} with the most steps ({most}), learned from its first 10, 20, 50, … steps with the sweep's settings ({}, seed {}).",
                    conv.bac, demo.name, c.estimator.as_estimator().name(), c.learn_seed
                ),
            )?);
        }
    }
    let mut errors = Vec::new();
    for demo in &swept.demos {
        let bits = EVIDENCE_SUBSET;
        errors.push((
            format!("{} ({})", demo.name, sweep::subset_name(bits)),
            evidence::held_out_errors(demo, bits, c, 0.7)?,
        ));
    }
    b.push(chart_figure(
        dir,
        "held-out",
        &plots::held_out(
            &errors,
            "Heading errors on held-out steps (learned from the first 70%, run on the last 30%)",
        ),
        "Per demonstration, the full set (whatever the judge found of it) learned again from the first 70% of the demonstration's steps; the histogram of the angle between its fused heading and the demonstrated one on the remaining 30%, steps whose BAC has two or more active primitives.".into(),
    )?);
    Ok(b)
}

/// Writes the demonstrations the controllers were learned from into DIR/demos/, the very
/// bytes the learner read, so a reader can render them or learn from them again; with the
/// report's paragraph that says so.
fn write_demonstrations(dir: &Path, swept: &Swept, args: &ReproduceArgs) -> Result<Block> {
    let folder = dir.join("demos");
    crate::sweeping::create_folder(&folder)?;
    for demo in &swept.demos {
        let path = folder.join(format!("{}.mcap", demo.name));
        crate::worlds::write_file(&path, &demo.trace_file)?;
    }
    Ok(Block::Para(format!(
        "The demonstrations learned from are in `demos/` ({}), as recorded; `bfuse demo --all --seed {} -o demos/` records the same, and `bfuse learn demos/left-cw.mcap --types … --seed {}` learns a subset's controller again.",
        swept
            .demos
            .iter()
            .map(|d| format!("{}.mcap", d.name))
            .collect::<Vec<_>>()
            .join(", "),
        args.experiment.seed,
        args.experiment.seed
    )))
}

pub fn reproduce(args: &ReproduceArgs) -> Result<()> {
    let started = std::time::Instant::now();
    let dir = &args.output;
    let world = crate::sweeping::world_of(&args.experiment)?;
    // Every flag is checked, and the transfer world loaded, before the folder is made or
    // anything runs: a mistake costs neither an empty folder nor a whole experiment.
    for name in &args.experiment.estimator {
        crate::sweeping::estimator(name)?;
    }
    crate::sweeping::scene_of(&world)
        .with_context(|| format!("--world {}", args.experiment.world.world))?;
    crate::sweeping::plan(&args.experiment)?;
    crate::bounds::threads(args.experiment.threads)?;
    let other = args
        .transfer_world
        .as_ref()
        .map(|name| transfer_world(args, name))
        .transpose()?;
    let mut main = args.experiment.clone();
    if let Some(&first) = args.seeds.first() {
        main.seed = first;
    }
    let args = &ReproduceArgs {
        experiment: main,
        seeds: args.seeds.clone(),
        output: args.output.clone(),
        transfer_world: args.transfer_world.clone(),
        rounds: args.rounds,
        budget: args.budget,
    };
    let teach = experiment::teach::TeachConfig {
        rounds: args.rounds,
        budget_s: args.budget,
        ..Default::default()
    };
    if args.rounds > 0 {
        teach.check().context("--budget")?;
    }
    crate::sweeping::create_folder(dir)?;
    remove_stale(dir, args)?;
    let (plan, swept) =
        crate::sweeping::sweep_into(&args.experiment, &dir.join("results"), None, &world)?;
    let fig = figure(dir, &swept, &plan, &world)?;
    let names: Vec<String> = swept.demos.iter().map(|d| d.name.clone()).collect();
    let summary = Summary::of(
        &swept.results,
        &names,
        args.experiment.seed,
        args.experiment.quick,
        &world.world.name,
        &mut Xoshiro256PlusPlus::seed_from_u64(plan.config.eval_seed),
    );
    let mut blocks = blocks(args, &plan, &swept, &summary, fig);
    // The world is said where the report says what was run.
    let run_at = blocks
        .iter()
        .position(|b| matches!(b, Block::Heading(h) if h == "What was run"))
        .map_or(0, |i| i + 1);
    blocks.insert(run_at, Block::Para(world_sentence(&world.world)));
    blocks.extend(side_by_side(args, &swept, &world)?);
    blocks.extend(stall_section(dir, &swept)?);
    blocks.extend(plots(dir, &swept, &plan)?);
    blocks.push(write_demonstrations(dir, &swept, args)?);
    if let Some(other) = &other {
        blocks.extend(transfer_blocks(args, other, &plan, &swept)?);
    }
    if args.rounds > 0 {
        let other = other.as_ref();
        blocks.extend(rounds_blocks(
            dir, &world, other, args, &plan, &swept, &teach,
        )?);
    }
    let title = "bfuse: the paper's experiment, rerun";
    crate::worlds::write_file(
        &dir.join("report.md"),
        format!("# {title}\n\n{}", markdown(&blocks)).as_bytes(),
    )?;
    crate::worlds::write_file(&dir.join("index.html"), html(title, &blocks).as_bytes())?;
    crate::worlds::write_file(
        &dir.join("results.csv"),
        results_csv(&swept.results).as_bytes(),
    )?;
    let json = serde_json::to_string_pretty(&swept.results).context("results")?;
    crate::worlds::write_file(&dir.join("results.json"), json.as_bytes())?;
    let json = serde_json::to_string_pretty(&summary).context("summary")? + "\n";
    crate::worlds::write_file(&dir.join("summary.json"), json.as_bytes())?;
    println!(
        "report in {} (report.md, index.html, results.csv, results.json, summary.json, trajectories and plots as .svg/.png, demos/); {:.1} s",
        dir.display(),
        started.elapsed().as_secs_f64()
    );
    Ok(())
}

/// A table cell: how many of the failed runs of `results` failed first for each reason.
fn first_failures(results: &[experiment::sweep::ControllerResult]) -> String {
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

/// A table cell for the scripted teacher's own run: `yes`, or `no` and the judge's reasons.
fn teacher_verdict(judgement: &experiment::Judgement) -> String {
    if judgement.success() {
        return "yes".to_string();
    }
    let reasons: Vec<String> = judgement
        .failures
        .iter()
        .map(crate::judging::reason)
        .collect();
    format!("no: {}", reasons.join(", "))
}

/// The world of `--transfer-world NAME`, which must be annotated.
fn transfer_world(args: &ReproduceArgs, name: &str) -> Result<crate::simulate::Scene> {
    let world = crate::simulate::Scene::load(&crate::cli::WorldArgs {
        world: name.to_string(),
        unknown_free: args.experiment.world.unknown_free,
    })
    .with_context(|| format!("--transfer-world {name}"))?;
    crate::sweeping::scene_of(&world)
        .with_context(|| format!("--transfer-world {name} (annotate it: bfuse world annotate)"))?;
    Ok(world)
}

/// The transfer section: each demonstration's controllers that succeeded in the learning
/// world, judged in `world` as there (same demonstration and seeds, the route and random
/// starts of that world), beside the teacher's own run there.
fn transfer_blocks(
    args: &ReproduceArgs,
    world: &crate::simulate::Scene,
    plan: &Plan,
    swept: &Swept,
) -> Result<Vec<Block>> {
    let other = args.transfer_world.as_deref().unwrap_or_default();
    let scene = crate::sweeping::scene_of(world)?;
    let total = swept.results.iter().filter(|r| r.success).count();
    let bar = std::sync::Mutex::new((crate::progress::Bar::new(total as u64, "transfer"), 0u64));
    let started = std::time::Instant::now();
    let transfers =
        experiment::verdict::transfer(&scene, &swept.demos, &swept.results, &plan.config, || {
            let mut b = bar.lock().unwrap_or_else(|e| e.into_inner());
            b.1 += 1;
            b.0.tick(b.1);
        })
        .with_context(|| format!("--transfer-world {other}"))?;
    bar.into_inner()
        .unwrap_or_else(|e| e.into_inner())
        .0
        .finish();
    let rows = transfers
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
    let unseen: Vec<&str> = transfers
        .iter()
        .filter(|t| !t.teacher_there.success())
        .map(|t| t.demo.as_str())
        .collect();
    let learned_in = &args.experiment.world.world;
    let mut b = vec![Block::Heading(format!(
        "Transfer: learned in {learned_in}, judged in {}",
        world.world.name
    ))];
    b.push(Block::Para(format!(
        "Every controller that succeeded in {learned_in} was judged again in {} ({:.1} s): the same controller (same demonstration, subset and seed), on the route of its demonstration's style and sense there, from {} random starts drawn as in the learning world, by the same judge and the same success rule.",
        world.world.name,
        started.elapsed().as_secs_f64(),
        plan.config.starts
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
            "In {} the judge does not pass the scripted teacher's own run of {}: a controller that drove there as the teacher does would not be judged a success either. For those rows the failed runs' first reasons say more than the count.",
            world.world.name,
            unseen.join(", ")
        )));
    }
    Ok(b)
}

/// Teaching by correction for every controller of the plan: successes after 0, 1, … R
/// rounds per demonstration, the takeover seconds, the stall share; `rounds.csv` per
/// controller and round.
fn rounds_blocks(
    dir: &Path,
    world: &crate::simulate::Scene,
    other: Option<&crate::simulate::Scene>,
    args: &ReproduceArgs,
    plan: &Plan,
    swept: &Swept,
    teach: &experiment::teach::TeachConfig,
) -> Result<Vec<Block>> {
    use experiment::teach::stall_share;
    let scene = crate::sweeping::scene_of(world)?;
    let jobs: Vec<sweep::Job> = (0..swept.demos.len())
        .flat_map(|demo| {
            plan.subsets
                .iter()
                .map(move |&bits| sweep::Job { demo, bits })
        })
        .collect();
    let started = std::time::Instant::now();
    let bar = crate::progress::Bar::new(jobs.len() as u64, "teaching");
    let done = std::sync::atomic::AtomicU64::new(0);
    let pool = crate::sweeping::thread_pool(args.experiment.threads)?;
    let other_scene = other
        .map(crate::sweeping::scene_of)
        .transpose()
        .context("--transfer-world")?;
    let carried = other_scene
        .as_ref()
        .map(|o| {
            swept
                .demos
                .iter()
                .map(|d| experiment::verdict::carried_to(d, o, &plan.config))
                .collect::<Result<Vec<_>, _>>()
        })
        .transpose()
        .context("--transfer-world")?;
    let transfer = other_scene
        .as_ref()
        .zip(carried.as_deref())
        .map(|(scene, demos)| experiment::teach::TransferTo { scene, demos });
    let taught = pool.install(|| {
        experiment::teach::teach_jobs(
            &scene,
            &swept.demos,
            &jobs,
            &plan.config,
            teach,
            transfer,
            || bar.tick(done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1),
        )
    })?;
    bar.finish();
    let mut csv = String::from(
        "demo,types,round,success,successes,stalls,takeover_s,takeovers,correction_fallback_share\n",
    );
    for rounds in &taught {
        for r in rounds {
            csv.push_str(&format!(
                "{},\"{}\",{},{},{},{},{:.1},{},{:.4}\n",
                r.result.demo,
                r.result.types,
                r.round,
                r.result.success,
                r.result.successes,
                r.stalls(),
                r.takeover_s,
                r.takeovers,
                r.correction_fallback_share
            ));
        }
    }
    crate::worlds::write_file(&dir.join("rounds.csv"), csv.as_bytes())?;
    let percent = |x: f64| {
        if x.is_nan() {
            "—".to_string()
        } else {
            format!("{:.0}%", 100.0 * x)
        }
    };
    let mut rows = Vec::new();
    for demo in &swept.demos {
        let of_demo: Vec<&Vec<experiment::teach::Round>> = jobs
            .iter()
            .zip(&taught)
            .filter(|(j, _)| swept.demos[j.demo].name == demo.name)
            .map(|(_, r)| r)
            .collect();
        let n = of_demo.len().max(1) as f64;
        let mut row = vec![demo.name.clone()];
        for round in 0..=teach.rounds {
            let at = || of_demo.iter().map(move |rs| &rs[round]);
            let successes = at().filter(|r| r.result.success).count();
            let takeover = at().map(|r| r.takeover_s).sum::<f64>() / n;
            let stalls = stall_share(at().map(|r| &r.result));
            let moved = match (&other, transfer) {
                (Some(o), Some(_)) => format!(
                    ", {} also in {}",
                    at().filter(|r| r.transferred == Some(true)).count(),
                    o.world.name
                ),
                _ => String::new(),
            };
            row.push(format!(
                "{successes} (stalls {}, {takeover:.0} s taken over{moved})",
                percent(stalls)
            ));
        }
        rows.push(row);
    }
    let mut head = vec!["demonstration".to_string()];
    head.extend((0..=teach.rounds).map(|r| match r {
        0 => "0 rounds: the paper's protocol".to_string(),
        1 => "after 1 round".to_string(),
        r => format!("after {r} rounds"),
    }));
    let head: Vec<&str> = head.iter().map(String::as_str).collect();
    Ok(vec![
        Block::Heading("Teaching by correction".to_string()),
        Block::Para(format!(
            "Every controller was taught by correction for {} (as `bfuse teach`, {:.1} s): it drove from {} random route starts of its own per round (never the judge's), the scripted teacher took over wherever it saw the robot off its way — more than {} m off its line, heading more than {}° off, a wall within {} m ahead, or stalled — until the robot was back on its line, for at most {} s per round, and a candidate was learned again from the demonstration and every correction. Each candidate is measured by its own correction pass, and the one the teacher took over least from is kept (DAgger's best policy; the newer on a tie). Each cell: subsets whose kept controller succeeds, the stall share of the failed runs' first reasons, and the teacher's mean takeover seconds with that round's candidate; with --transfer-world, how many of the successful ones also succeed there (judged as in the transfer section). Per controller and round: rounds.csv.",
            crate::words::count(teach.rounds, "round"),
            started.elapsed().as_secs_f64(),
            plan.config.starts,
            teach.rule.off_line_m,
            teach.rule.heading_deg,
            teach.rule.wall_ahead_m,
            teach.budget_s
        )),
        table(&head, rows),
    ])
}

/// The stall classification (issue 15): every stalled run at its first refused move (kept
/// by the sweep); a table per demonstration and `stalls.csv` with every case.
fn stall_section(dir: &Path, swept: &Swept) -> Result<Vec<Block>> {
    use experiment::stalls::{StallCase, StallClass};
    let cases: Vec<&StallCase> = swept
        .results
        .iter()
        .flat_map(|r| r.runs.iter().filter_map(|run| run.stall.as_ref()))
        .collect();
    let mut csv = String::from(
        "demo,types,run,time_s,x,y,theta_deg,bac,bac_steps,fallback_from,fallback_distance,mean_weighted,heading_deg,zero_fused,obstacle_deg,obstacle_m,v,omega_deg_s,class\n",
    );
    for c in &cases {
        let _ = writeln!(
            csv,
            "{},\"{}\",{},{:.1},{:.2},{:.2},{:.1},{},{},{},{},{},{:.1},{},{:.1},{:.2},{:.3},{:.1},{}",
            c.demo,
            sweep::subset_name(c.bits),
            c.run,
            c.time_s,
            c.pose.x,
            c.pose.y,
            c.pose.theta.to_degrees(),
            c.bac,
            c.bac_steps.map_or(String::new(), |s| s.to_string()),
            c.fallback_from.as_deref().unwrap_or(""),
            c.fallback_distance.map_or(String::new(), |s| s.to_string()),
            c.mean_weighted.join("+"),
            c.heading_deg,
            c.zero_fused,
            c.obstacle_deg,
            c.obstacle_m,
            c.v,
            c.omega_deg_s,
            c.class.name().replace(' ', "_"),
        );
    }
    crate::worlds::write_file(&dir.join("stalls.csv"), csv.as_bytes())?;
    let mut b = vec![Block::Heading("Why runs stalled".into())];
    b.push(Block::Para(format!(
        "Every stalled run ({} of them) at its first refused move, where the judged run stopped. At that step: was the BAC in force learned for itself, or did it fall back to a neighbour (SPEC §4; primitives the neighbour lacks take their mean weight, §10)? Where did the fused heading point against the nearest reading (laser or rear sonar), and what was the command? **Into the obstacle**: forward with the heading within 90° of the nearest reading; **turning on the spot**: v = 0, the turn swept a corner of the body into the wall; **grazing**: forward, heading away, the body clipped. Every case is in `stalls.csv`.",
        cases.len()
    )));
    let rows = swept
        .demos
        .iter()
        .filter_map(|d| {
            let of: Vec<&StallCase> = cases.iter().copied().filter(|c| c.demo == d.name).collect();
            if of.is_empty() {
                return None;
            }
            let n = of.len();
            let count = |f: &dyn Fn(&StallCase) -> bool| of.iter().filter(|c| f(c)).count();
            let class = |k: StallClass| count(&|c: &StallCase| c.class == k);
            let mut near: Vec<f64> = of.iter().map(|c| c.obstacle_m).collect();
            near.sort_by(f64::total_cmp);
            let top = |items: Vec<String>| {
                counted(items.into_iter())
                    .into_iter()
                    .take(2)
                    .map(|(k, c)| format!("{k} ({c})"))
                    .collect::<Vec<_>>()
                    .join("; ")
            };
            Some(vec![
                d.name.clone(),
                n.to_string(),
                share(count(&|c: &StallCase| c.fell_back()), n),
                share(count(&|c: &StallCase| !c.mean_weighted.is_empty()), n),
                format!(
                    "{} / {} / {}",
                    class(StallClass::IntoObstacle),
                    class(StallClass::TurningOnTheSpot),
                    class(StallClass::Grazing)
                ),
                format!("{:.2}", near[n / 2]),
                top(of.iter().map(|c| c.bac.clone()).collect()),
                top(of.iter().filter_map(|c| c.fallback_from.clone()).collect()),
            ])
        })
        .collect();
    b.push(table(
        &[
            "demonstration",
            "stalled runs",
            "on a neighbour's weights",
            "with mean-weighted primitives",
            "into / turning / grazing",
            "median nearest reading, m",
            "commonest BACs",
            "commonest neighbours",
        ],
        rows,
    ));
    Ok(b)
}

/// The command that makes this report again.
fn rerun_command(args: &ReproduceArgs) -> String {
    let mut rerun = format!(
        "bfuse reproduce -o {} --seed {}",
        args.output.display(),
        args.experiment.seed
    );
    if args.experiment.quick {
        rerun.push_str(" --quick");
    }
    if args.experiment.world.world != "office" {
        let _ = write!(rerun, " --world {}", args.experiment.world.world);
    }
    if args.experiment.world.unknown_free {
        rerun.push_str(" --unknown-free");
    }
    if args.experiment.estimator != ["pf"] {
        let _ = write!(
            rerun,
            " --estimator {}",
            args.experiment.estimator.join(",")
        );
    }
    if args.experiment.dmax != behaviors::PrimitiveConfig::default().dmax {
        let _ = write!(rerun, " --dmax {}", args.experiment.dmax);
    }
    if args.experiment.hysteresis != 0.0 {
        let _ = write!(rerun, " --hysteresis {}", args.experiment.hysteresis);
    }
    if !args.seeds.is_empty() {
        let seeds: Vec<String> = args.seeds.iter().map(u64::to_string).collect();
        let _ = write!(rerun, " --seeds {}", seeds.join(","));
    }
    if let Some(world) = &args.transfer_world {
        let _ = write!(rerun, " --transfer-world {world}");
    }
    if args.rounds > 0 {
        let _ = write!(rerun, " --rounds {} --budget {}", args.rounds, args.budget);
    }
    rerun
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

/// One row's figures for a sweep: successes per demonstration, stalls' share of the failure
/// reasons, and agreement with left-follow clockwise over all subsets with Cohen's kappa.
fn figures_of(swept: &Swept, demo: &str, seed: u64) -> String {
    let o = Outcomes::of(&swept.results, demo);
    let reasons: Vec<&String> = sweep::results_of(&swept.results, demo)
        .flat_map(|r| r.runs.iter().flat_map(|x| &x.reasons))
        .collect();
    let stalls = reasons.iter().filter(|r| r.as_str() == "stall").count();
    let mut cell = format!(
        "{} · stalls {}",
        share(o.successes().len(), o.len()),
        share(stalls, reasons.len())
    );
    if demo != "left-cw" {
        let reference = Outcomes::of(&swept.results, "left-cw");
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

/// The folder beside `results/` that the side-by-side sweep of `seed` and `estimator` uses.
fn side_folder(seed: u64, estimator: &str) -> String {
    format!("results-seed{seed}-{estimator}")
}

/// The side-by-side folders this run sweeps into ([`side_by_side`]).
fn side_folders(args: &ReproduceArgs) -> Vec<String> {
    let e = &args.experiment;
    let estimators = e.estimator.iter().skip(1).map(|name| (e.seed, name));
    let first = e.estimator.first().map_or("pf", String::as_str);
    let seeds = args.seeds.iter().skip(1).map(|&seed| (seed, first));
    estimators
        .map(|(seed, name)| side_folder(seed, name))
        .chain(seeds.map(|(seed, name)| side_folder(seed, name)))
        .collect()
}

/// Removes what an earlier run left in `dir` that this run will not make again, so that
/// nothing in the folder outlives the run it describes: `rounds.csv` without `--rounds`, and
/// side-by-side results folders of seeds or estimators not asked for now (the ones asked
/// for are kept: a rerun resumes them).
fn remove_stale(dir: &Path, args: &ReproduceArgs) -> Result<()> {
    let rounds = dir.join("rounds.csv");
    if args.rounds == 0 && rounds.is_file() {
        std::fs::remove_file(&rounds).with_context(|| format!("{}", rounds.display()))?;
        println!(
            "removed {} (an earlier run's teaching rounds)",
            rounds.display()
        );
    }
    let wanted = side_folders(args);
    let entries = std::fs::read_dir(dir).with_context(|| format!("{}", dir.display()))?;
    for entry in entries {
        let entry = entry.with_context(|| format!("{}", dir.display()))?;
        let name = entry.file_name().to_string_lossy().into_owned();
        let side = name.starts_with("results-seed") && entry.path().join("sweep.json").is_file();
        if side && !wanted.contains(&name) {
            let path = entry.path();
            std::fs::remove_dir_all(&path).with_context(|| format!("{}", path.display()))?;
            println!(
                "removed {} (an earlier run's side-by-side results)",
                path.display()
            );
        }
    }
    Ok(())
}

/// The other estimators and demonstration seeds asked for, each swept into a folder of its
/// own beside `results/`, set side by side with the report's own sweep.
fn side_by_side(
    args: &ReproduceArgs,
    main: &Swept,
    world: &crate::simulate::Scene,
) -> Result<Vec<Block>> {
    let dir = &args.output;
    let e = &args.experiment;
    let mut b = Vec::new();
    let sweep_with = |seed: u64, estimator: &str| -> Result<Swept> {
        let variant = crate::cli::ExperimentArgs {
            seed,
            estimator: vec![estimator.to_string()],
            ..e.clone()
        };
        let folder = dir.join(side_folder(seed, estimator));
        Ok(crate::sweeping::sweep_into(&variant, &folder, None, world)?.1)
    };
    let table_of = |label: &str, columns: &[(String, &Swept, u64)]| {
        let mut head = vec!["demonstration".to_string()];
        head.extend(columns.iter().map(|(name, _, _)| format!("{label} {name}")));
        let rows = main
            .demos
            .iter()
            .map(|d| {
                let mut row = vec![d.name.clone()];
                row.extend(
                    columns
                        .iter()
                        .map(|(_, swept, seed)| figures_of(swept, &d.name, *seed)),
                );
                row
            })
            .collect();
        Block::Table { head, rows }
    };
    if e.estimator.len() > 1 {
        let others: Vec<Swept> = e.estimator[1..]
            .iter()
            .map(|name| sweep_with(e.seed, name))
            .collect::<Result<_>>()?;
        let mut columns = vec![(e.estimator[0].clone(), main, e.seed)];
        columns.extend(
            e.estimator[1..]
                .iter()
                .cloned()
                .zip(&others)
                .map(|(n, s)| (n, s, e.seed)),
        );
        b.push(Block::Heading("Estimators side by side".into()));
        b.push(Block::Para(format!(
            "The same demonstrations (seed {}), subsets, starts and judge; only the estimator differs: pf is the paper's particle filter with its likelihood α = (2 − D)/2, pf-gauss the same filter with a Gaussian likelihood (σ = {}), ls non-negative least squares, nm Nelder–Mead on the paper's likelihood. Each cell: successful subsets · stalls among the failure reasons · agreement with left-follow clockwise over all subsets and Cohen's kappa.",
            e.seed,
            sweep::GAUSSIAN_SIGMA
        )));
        b.push(table_of("estimator", &columns));
    }
    if args.seeds.len() > 1 {
        let estimator = &e.estimator[0];
        let others: Vec<Swept> = args.seeds[1..]
            .iter()
            .map(|&seed| sweep_with(seed, estimator))
            .collect::<Result<_>>()?;
        let mut columns = vec![(args.seeds[0].to_string(), main, args.seeds[0])];
        columns.extend(
            args.seeds[1..]
                .iter()
                .zip(&others)
                .map(|(seed, s)| (seed.to_string(), s, *seed)),
        );
        b.push(Block::Heading("Demonstration seeds side by side".into()));
        b.push(Block::Para(format!(
            "The experiment with estimator {estimator} for each seed (of the teacher's imperfections, of learning and of the starts): how far the counts move with the demonstration is part of the result. Each cell as above."
        )));
        b.push(table_of("seed", &columns));
    }
    Ok(b)
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    fn rerun_of(line: &str) -> String {
        let cli = crate::cli::Cli::try_parse_from(line.split(' ')).unwrap();
        let crate::cli::Command::Reproduce(args) = cli.command else {
            panic!("not reproduce: {line}")
        };
        rerun_command(&args)
    }

    #[test]
    fn the_rerun_line_keeps_every_option_that_changes_the_report() {
        let line = "bfuse reproduce -o r --seed 1 --quick --world office:corridor=3.5 \
                    --unknown-free --estimator pf,ls --dmax 2.25 --hysteresis 0.25 --seeds 1,2 --transfer-world w.yaml \
                    --rounds 2 --budget 30";
        let line = line.split_whitespace().collect::<Vec<_>>().join(" ");
        assert_eq!(rerun_of(&line), line);
        assert_eq!(
            rerun_of("bfuse reproduce"),
            "bfuse reproduce -o report --seed 1"
        );
    }
}
