//! The routes section: for each of the paper's six demonstrations, whether the world has a
//! route for it, the scripted teacher judged from the judge's own starts there (the ceiling:
//! a controller learned from the teacher drives at best as it does) and the subsets that
//! succeed. Its data is [`experiment::verdict::judge_teacher_on_route`]'s, from the sweep's
//! starts, seed and run length.

use crate::Experiment;
use crate::blocks::{Block, table};
use experiment::summary::Summary;
use experiment::sweep::{self, Scene, SweepConfig, SweepError};

/// One demonstration's row.
struct Row {
    demo: String,
    /// Its route's name and length, metres, and whether it is open; or why there is none.
    route: Result<(String, f64, bool), String>,
    /// The teacher's successful runs of those judged, where there is a route.
    teacher: Option<(usize, usize)>,
}

/// Every demonstration's route and ceiling in one world.
pub struct Ceilings {
    rows: Vec<Row>,
}

/// The route and the teacher's ceiling of every demonstration in `scene`, judged as the sweep
/// judges a controller (`config`'s starts, evaluation seed and run length).
pub fn ceilings(scene: &Scene, config: &SweepConfig) -> Result<Ceilings, SweepError> {
    let mut rows = Vec::new();
    for (style, sense) in sweep::DEMONSTRATIONS {
        let demo = sweep::demo_name(style, sense);
        let Ok(route) = teacher::route(scene.annotations, style, sense) else {
            let why = experiment::verdict::task(scene, style, sense)
                .err()
                .map_or_else(String::new, |e| e.to_string());
            rows.push(Row {
                demo,
                route: Err(why),
                teacher: None,
            });
            continue;
        };
        let on = experiment::verdict::RouteRuns {
            style,
            sense,
            runs: config.starts,
            seed: config.eval_seed,
            duration_s: config.run_duration_s,
        };
        let runs = experiment::verdict::judge_teacher_on_route(scene, &on)?;
        let passed = runs.iter().filter(|r| r.judgement.success()).count();
        rows.push(Row {
            demo,
            route: Ok((route.name.clone(), route.length(), route.open)),
            teacher: Some((passed, runs.len())),
        });
    }
    Ok(Ceilings { rows })
}

impl Ceilings {
    /// The section's blocks; `summary` gives the counts of the demonstrations swept.
    pub(crate) fn blocks(&self, e: &Experiment, summary: &Summary) -> Vec<Block> {
        let rows = self
            .rows
            .iter()
            .map(|row| {
                let route = match &row.route {
                    Ok((name, length, open)) => {
                        let kind = if *open { "open route" } else { "loop" };
                        format!("{kind} {name} ({length:.0} m)")
                    }
                    Err(why) => format!("none: {why}"),
                };
                let teacher = row
                    .teacher
                    .map_or("–".to_string(), |(k, n)| format!("{k} of {n}"));
                let swept = summary
                    .demos
                    .iter()
                    .find(|d| d.name == row.demo)
                    .map_or("not swept".to_string(), |d| {
                        format!("{} of {}", d.successes, d.subsets)
                    });
                vec![row.demo.clone(), route, teacher, swept]
            })
            .collect();
        vec![
            Block::Heading("Routes and the teacher's ceiling".to_string()),
            Block::Para(format!(
                "Each demonstration's route in {} (in a map annotated by `bfuse world annotate`, a way its style's follower takes there: docs/annotate.md), and the scripted teacher, with a person's imperfections, judged from the same {} starts and for the same {:.0} s as each controller: the most a controller learned from it can be expected to reach. A controller needs {} of {} runs.",
                e.world.name,
                e.plan.config.starts,
                e.plan.config.run_duration_s,
                e.plan.config.needed(),
                e.plan.config.starts
            )),
            table(
                &[
                    "demonstration",
                    "route",
                    "the teacher's runs that succeed (the ceiling)",
                    "subsets succeeding",
                ],
                rows,
            ),
        ]
    }
}
