//! The experiment's results folder, shared by `sweep`, `merge` and `reproduce`: made, or
//! checked against the sweep asked for, its results read back and appended as each
//! controller finishes. A rerun drops a last line cut short by a kill and runs only what is
//! missing. What the files hold is `experiment::store`'s.

use crate::cli::{ExperimentArgs, RemedyArgs};
use crate::scene::LoadedWorld;
use anyhow::{Context, Result, bail};
use console::Bar;
use experiment::store::{self, META_FILE, RESULTS_FILE, SweepMeta};
use experiment::sweep::{
    self, ControllerResult, Effort, JobError, Plan, RecordedDemo, Scene, SweepConfig,
    SweepEstimator, Swept,
};
use rayon::prelude::*;
use report::sweeps::Took;
use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::Path;
use std::sync::Mutex;

/// The sweep the flags ask for, and the description its results folder must hold.
pub struct Planned {
    pub plan: Plan,
    pub meta: SweepMeta,
}

/// A sweep run into its folder: its outcome, and what running it took.
pub struct SweepRun {
    pub swept: Swept,
    pub took: Took,
}

/// The estimator `name` stands for, or a one-line error.
pub fn estimator(name: &str) -> Result<SweepEstimator> {
    name.parse().context("--estimator")
}

/// What `--method bfuse` sets, as `--method paper`'s flags would: dmax where each
/// demonstration's BAC holds (docs/experiment.md, *Remedies side by side*).
pub fn bfuse_protocol() -> RemedyArgs {
    RemedyArgs {
        dmax: "steady".to_string(),
        ..RemedyArgs::default()
    }
}

/// `remedies` as `--method paper`'s flags (`--method bfuse` replaced by what it sets),
/// checked: a one-line error naming the flag.
pub fn as_paper_flags(remedies: &RemedyArgs) -> Result<RemedyArgs> {
    match remedies.method.as_str() {
        "paper" => Ok(remedies.clone()),
        "bfuse" if *remedies != RemedyArgs::bfuse() => bail!(
            "--method bfuse: sets --dmax, --hysteresis, --recoveries and --sensed-goals itself; leave them out, or use --method paper with them"
        ),
        "bfuse" => Ok(bfuse_protocol()),
        other => bail!("--method: expected paper or bfuse, got {other:?}"),
    }
}

/// `base` with the remedies `remedies` names, checked: a one-line error naming the flag.
pub fn with_remedies(base: SweepConfig, remedies: &RemedyArgs) -> Result<SweepConfig> {
    let remedies = as_paper_flags(remedies)?;
    let dmax = crate::bounds::dmax(&remedies.dmax)?;
    let preconditions = crate::bounds::preconditions(dmax.metres(), remedies.hysteresis)?;
    Ok(SweepConfig {
        dmax: preconditions.dmax,
        hysteresis: preconditions.hysteresis,
        dmax_rule: dmax.into(),
        recoveries: crate::bounds::recoveries(remedies.recoveries)?,
        sensed_goals: remedies.sensed_goals,
        ..base
    })
}

/// The full experiment, or its quick subset, with the first estimator named.
pub fn plan(args: &ExperimentArgs) -> Result<Planned> {
    let name = args.estimator.first().map_or("pf", String::as_str);
    let config = with_remedies(
        SweepConfig {
            demo_seed: args.seed,
            learn_seed: args.seed,
            eval_seed: args.seed,
            estimator: estimator(name)?,
            ..SweepConfig::default()
        },
        &args.remedies,
    )?;
    let plan = if args.quick {
        Plan::quick(config)
    } else {
        Plan::full(config)
    };
    let meta = SweepMeta::of(&plan, args.seed, args.quick, name, &args.world.world);
    Ok(Planned { plan, meta })
}

/// Reads a results folder's lines; a last line cut short (a killed sweep) is dropped and
/// the file truncated to the whole lines, so appending goes on cleanly.
pub fn read_results(dir: &Path) -> Result<Vec<ControllerResult>> {
    let path = dir.join(RESULTS_FILE);
    let text = match std::fs::read_to_string(&path) {
        Ok(text) => text,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => return Err(e).with_context(|| format!("{}", path.display())),
    };
    let (results, whole) =
        store::parse_results(&text).with_context(|| format!("{}", path.display()))?;
    if whole < text.len() {
        let file = OpenOptions::new()
            .write(true)
            .open(&path)
            .with_context(|| format!("{}", path.display()))?;
        file.set_len(whole as u64)
            .with_context(|| format!("{}", path.display()))?;
    }
    Ok(results)
}

/// What a results folder says it was swept with, if it says.
pub fn read_meta(dir: &Path) -> Result<Option<SweepMeta>> {
    let path = dir.join(META_FILE);
    match std::fs::read(&path) {
        Ok(bytes) => {
            let meta = SweepMeta::parse(&bytes)
                .with_context(|| format!("{}: not a bfuse sweep description", path.display()))?;
            Ok(Some(meta))
        }
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(e).with_context(|| format!("{}", path.display())),
    }
}

/// Makes `dir` a results folder of `meta`, or checks that it is one.
pub fn prepare(dir: &Path, meta: &SweepMeta) -> Result<()> {
    crate::files::create_folder(dir)?;
    match read_meta(dir)? {
        Some(found) => match found.mismatch(meta) {
            None => Ok(()),
            Some(why) => bail!("{}: {why}; use another folder or delete it", dir.display()),
        },
        // Results with no description of what made them cannot be checked, so they are not
        // taken (a description lost, or results copied in by hand).
        None if !read_results(dir)?.is_empty() => bail!(
            "{}: holds {RESULTS_FILE} but no {META_FILE}, so what swept its results cannot be checked; use another folder or delete it",
            dir.display()
        ),
        None => crate::files::write_file(&dir.join(META_FILE), meta.to_json().as_bytes()),
    }
}

/// The results file of `dir`, opened to append to.
pub fn append_to(dir: &Path) -> Result<File> {
    let path = dir.join(RESULTS_FILE);
    OpenOptions::new()
        .create(true)
        .append(true)
        .open(&path)
        .with_context(|| format!("{}", path.display()))
}

pub fn thread_pool(threads: Option<usize>) -> Result<rayon::ThreadPool> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(crate::bounds::threads(threads)?)
        .build()
        .context("starting the worker threads")
}

/// Runs the plan's missing controllers (of one shard) into `dir`.
pub fn run(
    scene: &Scene,
    planned: &Planned,
    dir: &Path,
    shard: Option<(usize, usize)>,
    threads: Option<usize>,
) -> Result<SweepRun> {
    let started = bench::clock::Stopwatch::start();
    let plan = &planned.plan;
    prepare(dir, &planned.meta)?;
    let mut results = read_results(dir)?;
    let pool = thread_pool(threads)?;
    let demos: Vec<RecordedDemo> = pool.install(|| {
        plan.demos
            .par_iter()
            .map(|&(style, sense)| sweep::demonstrate(scene, style, sense, &plan.config))
            .collect::<Result<_, _>>()
    })?;
    let todo = sweep::missing_jobs(plan, &demos, &results, shard);
    let path = dir.join(RESULTS_FILE);
    let file = append_to(dir)?;
    let bar = Bar::new(todo.len() as u64, "controllers");
    let sink = Mutex::new((file, Vec::new(), bar));
    let outcome = pool.install(|| {
        sweep::run_jobs(scene, &demos, &todo, &plan.config, |result| {
            let line = store::result_line(&result);
            let mut sink = sink.lock().unwrap_or_else(|e| e.into_inner());
            let (file, fresh, bar): &mut (File, Vec<ControllerResult>, Bar) = &mut sink;
            // One write per line: a kill leaves whole lines and at most one cut short.
            file.write_all(line.as_bytes())
                .with_context(|| format!("{}", path.display()))?;
            fresh.push(result);
            bar.tick(fresh.len() as u64);
            Ok::<(), anyhow::Error>(())
        })
    });
    let (_, fresh, bar) = sink.into_inner().unwrap_or_else(|e| e.into_inner());
    bar.finish();
    match outcome {
        Ok(()) => {}
        Err(JobError::Sweep(e)) => return Err(e.into()),
        Err(JobError::Done(e)) => return Err(e),
    }
    let elapsed = started.elapsed();
    let took = Took {
        ran: fresh.len(),
        effort: Effort::of(&fresh),
        seconds: elapsed.wall,
        cpu_seconds: elapsed.cpu,
    };
    results.extend(fresh);
    sweep::in_report_order(&demos, &mut results);
    Ok(SweepRun {
        swept: Swept { demos, results },
        took,
    })
}

/// Runs the experiment into a results folder, printing its summary.
pub fn sweep_into(
    args: &ExperimentArgs,
    dir: &Path,
    shard: Option<(usize, usize)>,
    world: &LoadedWorld,
) -> Result<(Planned, SweepRun)> {
    let scene = world
        .experiment_scene()
        .with_context(|| format!("--world {}", args.world.world))?;
    let mut planned = plan(args)?;
    planned.meta.map = store::world_fingerprint(&world.world, &world.geometry);
    planned.plan.demos.retain(|&(style, sense)| {
        match teacher::route(scene.annotations, style, sense) {
            Ok(_) => true,
            Err(e) => {
                eprintln!(
                    "warning: --world {}: left out {}: {e}",
                    args.world.world,
                    sweep::demo_name(style, sense)
                );
                false
            }
        }
    });
    if planned.plan.demos.is_empty() {
        bail!(
            "--world {}: no demonstration has a route (the annotations hold no circuit)",
            args.world.world
        );
    }
    let run = run(&scene, &planned, dir, shard, args.threads)?;
    let subsets = planned.plan.subsets.len();
    print!(
        "{}",
        report::sweeps::summary(&run.swept, subsets, &run.took)
    );
    Ok((planned, run))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `--unknown` reads a SLAM map's unknown cells another way: another world for the
    /// simulator, so another key for its results (it once was keyed on the map file alone).
    #[test]
    fn reading_unknown_cells_another_way_makes_another_world() {
        let map = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../world/tests/data/basement_hallways_10cm.yaml"
        );
        let key = |unknown: world::UnknownCells| {
            let world = LoadedWorld::load(&crate::cli::WorldArgs {
                world: map.to_string(),
                unknown: crate::cli::UnknownArgs {
                    unknown,
                    unknown_free: false,
                },
            })
            .unwrap();
            store::world_fingerprint(&world.world, &world.geometry)
        };
        let band = world::UnknownCells::default();
        assert_ne!(key(band), key(world::UnknownCells::Free));
        assert_ne!(key(band), key(world::UnknownCells::Obstacle));
        assert_eq!(key(band), key(band));
    }
}
