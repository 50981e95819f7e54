//! `bfuse sweep` and `bfuse merge`: the experiment's results folder.
//!
//! A results folder holds `sweep.json` (what was swept: seed, quick or full, version) and
//! `results.jsonl`, one controller per line, appended and flushed as each finishes. A rerun
//! reads the lines, drops a last line cut short by a kill, and runs only what is missing.

use crate::cli::{ExperimentArgs, MergeArgs, SweepArgs};
use crate::progress::Bar;
use anyhow::{Context, Result, bail};
use experiment::sweep::{
    self, ControllerResult, DEMONSTRATIONS, Demonstration, Job, JobError, Scene, SweepConfig,
};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::HashSet;
use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use teacher::Style;
use world::Sense;

/// What a results folder was swept with: everything that decides a verdict. A rerun, a
/// resume or a merge must match it, or its results would be stale.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepMeta {
    /// Always [`FORMAT`].
    pub format: String,
    /// bfuse's version.
    pub version: String,
    /// The fingerprint of the code that decides verdicts ([`experiment::verdict_code`]).
    #[serde(default)]
    pub code: String,
    /// The fingerprint of the settings: the sweep's configuration (teacher, learner, judge,
    /// runs), its demonstrations and subsets.
    #[serde(default)]
    pub settings: String,
    /// The world swept in, by name.
    #[serde(default)]
    pub world: String,
    /// The fingerprint of the world's map: its cells and its annotations.
    #[serde(default)]
    pub map: String,
    /// The seed.
    pub seed: u64,
    /// Whether it is the quick subset.
    pub quick: bool,
    /// The estimator's short name.
    #[serde(default)]
    pub estimator: String,
}

const META: &str = "sweep.json";
const RESULTS: &str = "results.jsonl";
/// A results folder's format; `bfuse-sweep/1` folders were keyed on the seed alone.
const FORMAT: &str = "bfuse-sweep/2";

impl SweepMeta {
    /// Why a folder swept as `self` cannot take the results of `wanted`; `None` if it can.
    fn mismatch(&self, wanted: &SweepMeta) -> Option<String> {
        if self.format != wanted.format {
            return Some(format!(
                "was swept by an older bfuse (format {:?}, not {:?}), whose results are not keyed on the code and settings that decide them",
                self.format, wanted.format
            ));
        }
        if self.code != wanted.code {
            return Some(format!(
                "was swept by other code (verdict code {}, this bfuse {}): the simulator, behaviors, learner, teacher or judge changed since, so its verdicts are stale",
                self.code, wanted.code
            ));
        }
        if self.seed != wanted.seed || self.quick != wanted.quick {
            return Some(format!(
                "holds the results of another sweep (seed {}, {})",
                self.seed,
                if self.quick { "quick" } else { "full" }
            ));
        }
        if self.estimator != wanted.estimator {
            return Some(format!(
                "was swept with another estimator ({})",
                self.estimator
            ));
        }
        if self.world != wanted.world || self.map != wanted.map {
            return Some(format!(
                "was swept in another world ({}, map {})",
                self.world, self.map
            ));
        }
        if self.settings != wanted.settings {
            return Some(
                "was swept with other settings (estimator, dmax, hysteresis, judged runs, demonstrations or subsets)"
                    .to_string(),
            );
        }
        None
    }
}

/// The fingerprint of a world: its cells as the simulator reads them (so `--unknown-free`
/// and any other reading of the map's unknown cells make another world), and annotations.
pub fn world_fingerprint(world: &crate::simulate::Scene) -> String {
    let map = &world.world.map;
    let cells: Vec<u8> = world
        .geometry
        .obstacle_cells()
        .into_iter()
        .map(u8::from)
        .collect();
    let described = format!(
        "{}x{} {:?} {:?}",
        map.width, map.height, map.meta, world.world.annotations
    );
    let hash = experiment::fingerprint::fold(experiment::fingerprint::EMPTY, &cells);
    format!(
        "{:016x}",
        experiment::fingerprint::fold(hash, described.as_bytes())
    )
}

/// What to sweep.
pub struct Plan {
    pub config: SweepConfig,
    pub demos: Vec<(Style, Sense)>,
    pub subsets: Vec<u8>,
    pub meta: SweepMeta,
}

/// The estimator `name` stands for, or a one-line error.
pub fn estimator(name: &str) -> Result<sweep::SweepEstimator> {
    match sweep::SweepEstimator::from_name(&name.to_ascii_lowercase()) {
        Some(e) => Ok(e),
        None => bail!(
            "--estimator: expected {}, got {name:?}",
            sweep::SweepEstimator::NAMES.join(", ")
        ),
    }
}

/// The full experiment, or its quick subset, with the first estimator named.
pub fn plan(args: &ExperimentArgs) -> Result<Plan> {
    let name = args.estimator.first().map_or("pf", String::as_str);
    let dmax = crate::bounds::dmax(args.dmax)?;
    let mut config = SweepConfig {
        demo_seed: args.seed,
        learn_seed: args.seed,
        eval_seed: args.seed,
        estimator: estimator(name)?,
        dmax,
        hysteresis: crate::bounds::hysteresis(args.hysteresis, dmax)?,
        ..SweepConfig::default()
    };
    let (demos, subsets) = if args.quick {
        config.run_duration_s = 60.0;
        let demos = vec![DEMONSTRATIONS[0], DEMONSTRATIONS[4]];
        let subsets = sweep::SUBSETS
            .filter(|b| b.count_ones() <= 3 || *b == 255)
            .collect();
        (demos, subsets)
    } else {
        (DEMONSTRATIONS.to_vec(), sweep::SUBSETS.collect())
    };
    let settings =
        experiment::fingerprint::hex(format!("{config:?} {demos:?} {subsets:?}").as_bytes());
    Ok(Plan {
        meta: SweepMeta {
            format: FORMAT.to_string(),
            version: env!("CARGO_PKG_VERSION").to_string(),
            code: experiment::verdict_code().to_string(),
            settings,
            world: args.world.world.clone(),
            map: String::new(),
            seed: args.seed,
            quick: args.quick,
            estimator: name.to_string(),
        },
        config,
        demos,
        subsets,
    })
}

/// A sweep's results and its demonstrations.
pub struct Swept {
    pub demos: Vec<Demonstration>,
    pub results: Vec<ControllerResult>,
    /// Controllers run now (the rest were in the folder already).
    pub ran: usize,
    /// Simulated steps of the controllers run now, and how many of their runs stopped early.
    pub steps: u64,
    pub runs: usize,
    pub stopped_early: usize,
    pub seconds: f64,
    /// The process's CPU seconds over the sweep, every thread (demonstrations and learning
    /// included).
    pub cpu_seconds: f64,
}

/// `K/N` with 1 ≤ K ≤ N.
fn parse_shard(text: &str) -> Result<(usize, usize)> {
    let parsed = text
        .split_once('/')
        .and_then(|(k, n)| Some((k.trim().parse().ok()?, n.trim().parse().ok()?)));
    match parsed {
        Some((k, n)) if (1..=n).contains(&k) => Ok((k, n)),
        _ => bail!("--shard: expected K/N with 1 ≤ K ≤ N (e.g. 2/4), got {text:?}"),
    }
}

/// Reads a results folder's lines; a last line cut short (a killed sweep) is dropped and
/// the file truncated to the whole lines, so appending goes on cleanly.
fn read_results(dir: &Path) -> Result<Vec<ControllerResult>> {
    let path = dir.join(RESULTS);
    let text = match std::fs::read_to_string(&path) {
        Ok(text) => text,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => return Err(e).with_context(|| format!("{}", path.display())),
    };
    let mut results = Vec::new();
    let mut whole = 0;
    for (i, line) in text.split_inclusive('\n').enumerate() {
        if !line.ends_with('\n') {
            break; // cut short
        }
        let result: ControllerResult = serde_json::from_str(line)
            .with_context(|| format!("{}: line {}", path.display(), i + 1))?;
        results.push(result);
        whole += line.len();
    }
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

fn read_meta(dir: &Path) -> Result<Option<SweepMeta>> {
    let path = dir.join(META);
    match std::fs::read(&path) {
        Ok(bytes) => {
            let meta: SweepMeta = serde_json::from_slice(&bytes)
                .with_context(|| format!("{}: not a bfuse sweep description", path.display()))?;
            Ok(Some(meta))
        }
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(e).with_context(|| format!("{}", path.display())),
    }
}

/// Makes `dir` a results folder of `meta`, or checks that it is one.
/// Creates the folder `dir` (and its parents) unless it exists; a file in the way is named.
pub fn create_folder(dir: &Path) -> Result<()> {
    if let Some(file) = dir.ancestors().find(|a| a.is_file()) {
        bail!("{}: is a file, not a folder", file.display());
    }
    std::fs::create_dir_all(dir).with_context(|| format!("{}", dir.display()))
}

fn prepare(dir: &Path, meta: &SweepMeta) -> Result<()> {
    create_folder(dir)?;
    match read_meta(dir)? {
        Some(found) => match found.mismatch(meta) {
            None => Ok(()),
            Some(why) => bail!("{}: {why}; use another folder or delete it", dir.display()),
        },
        // Results with no description of what made them cannot be checked, so they are not
        // taken (a description lost, or results copied in by hand).
        None if !read_results(dir)?.is_empty() => bail!(
            "{}: holds {RESULTS} but no {META}, so what swept its results cannot be checked; use another folder or delete it",
            dir.display()
        ),
        None => {
            let json = serde_json::to_string_pretty(meta).context("sweep description")?;
            crate::worlds::write_file(&dir.join(META), json.as_bytes())
        }
    }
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
    plan: &Plan,
    dir: &Path,
    shard: Option<(usize, usize)>,
    threads: Option<usize>,
) -> Result<Swept> {
    let started = crate::bench::Stopwatch::start();
    prepare(dir, &plan.meta)?;
    let mut results = read_results(dir)?;
    let pool = thread_pool(threads)?;
    let demos: Vec<Demonstration> = pool.install(|| {
        plan.demos
            .par_iter()
            .map(|&(style, sense)| sweep::demonstrate(scene, style, sense, &plan.config))
            .collect::<Result<_, _>>()
    })?;
    let done: HashSet<(String, u8)> = results.iter().map(|r| (r.demo.clone(), r.bits)).collect();
    let all: Vec<Job> = (0..demos.len())
        .flat_map(|demo| plan.subsets.iter().map(move |&bits| Job { demo, bits }))
        .collect();
    let mine = match shard {
        Some((k, n)) => sweep::shard(&all, k, n),
        None => all,
    };
    let todo: Vec<Job> = mine
        .into_iter()
        .filter(|j| !done.contains(&(demos[j.demo].name.clone(), j.bits)))
        .collect();
    let path = dir.join(RESULTS);
    let file = OpenOptions::new()
        .create(true)
        .append(true)
        .open(&path)
        .with_context(|| format!("{}", path.display()))?;
    let bar = Bar::new(todo.len() as u64, "controllers");
    let sink = Mutex::new((file, Vec::new(), bar));
    let outcome = pool.install(|| {
        sweep::run_jobs(scene, &demos, &todo, &plan.config, |result| {
            let mut line = serde_json::to_string(&result).map_err(anyhow::Error::new)?;
            line.push('\n');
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
    let runs = fresh.iter().map(|r| r.runs.len()).sum();
    let stopped_early = fresh
        .iter()
        .flat_map(|r| &r.runs)
        .filter(|r| r.stopped_early)
        .count();
    let steps = fresh.iter().map(ControllerResult::steps).sum();
    let ran = fresh.len();
    let elapsed = started.elapsed();
    results.extend(fresh);
    results.sort_by_key(|r| (order(&demos, &r.demo), r.bits));
    Ok(Swept {
        demos,
        results,
        ran,
        steps,
        runs,
        stopped_early,
        seconds: elapsed.wall,
        cpu_seconds: elapsed.cpu,
    })
}

/// A demonstration's place in the report's order.
fn order(demos: &[Demonstration], name: &str) -> usize {
    demos
        .iter()
        .position(|d| d.name == name)
        .unwrap_or(usize::MAX)
}

/// Prints what a sweep did.
pub fn summary(swept: &Swept, plan: &Plan) {
    let total = swept.demos.len() * plan.subsets.len();
    println!(
        "{} controllers run now, {} of {total} in the folder; {:.1} s",
        swept.ran,
        swept.results.len(),
        swept.seconds
    );
    if swept.runs > 0 {
        println!(
            "simulated {} steps in {} judged runs; {:.0}% of runs stopped early (verdict decided: stall, trap, spin or wrong turn)",
            swept.steps,
            swept.runs,
            100.0 * swept.stopped_early as f64 / swept.runs as f64
        );
        println!(
            "{:.0} simulated steps per core-second ({:.1} s of process CPU time, demonstrations and learning included)",
            swept.steps as f64 / swept.cpu_seconds,
            swept.cpu_seconds
        );
    }
    for demo in &swept.demos {
        let of_demo: Vec<_> = sweep::results_of(&swept.results, &demo.name).collect();
        let ok = of_demo.iter().filter(|r| r.success).count();
        println!(
            "  {:<11} {ok:>3} of {:>3} subsets succeed",
            demo.name,
            of_demo.len()
        );
    }
}

pub fn scene_of(world: &crate::simulate::Scene) -> Result<Scene<'_>> {
    let Some(annotations) = world.world.annotations.as_ref() else {
        bail!("the experiment needs a world with annotations (junctions and circuits)");
    };
    Ok(Scene {
        geometry: &world.geometry,
        map: &world.world.map,
        annotations,
    })
}

/// The world an experiment runs in (`--world`: the office unless told otherwise), through
/// the one world-resolving function every command uses.
pub fn world_of(args: &ExperimentArgs) -> Result<crate::simulate::Scene> {
    crate::simulate::Scene::load(&args.world)
}

/// Runs the experiment into a results folder, printing its summary.
pub fn sweep_into(
    args: &ExperimentArgs,
    dir: &Path,
    shard: Option<(usize, usize)>,
    world: &crate::simulate::Scene,
) -> Result<(Plan, Swept)> {
    let scene = scene_of(world).with_context(|| format!("--world {}", args.world.world))?;
    let mut plan = plan(args)?;
    plan.meta.map = world_fingerprint(world);
    plan.demos.retain(
        |&(style, sense)| match teacher::route(scene.annotations, style, sense) {
            Ok(_) => true,
            Err(e) => {
                eprintln!(
                    "warning: --world {}: left out {}: {e}",
                    args.world.world,
                    sweep::demo_name(style, sense)
                );
                false
            }
        },
    );
    if plan.demos.is_empty() {
        bail!(
            "--world {}: no demonstration has a route (the annotations hold no circuit)",
            args.world.world
        );
    }
    let swept = run(&scene, &plan, dir, shard, args.threads)?;
    summary(&swept, &plan);
    Ok((plan, swept))
}

pub fn sweep(args: &SweepArgs) -> Result<()> {
    if args.experiment.estimator.len() > 1 {
        bail!("--estimator: sweep takes one estimator (reproduce sets several side by side)");
    }
    let shard = args.shard.as_deref().map(parse_shard).transpose()?;
    sweep_into(
        &args.experiment,
        &args.output,
        shard,
        &world_of(&args.experiment)?,
    )?;
    println!("results in {}", args.output.join(RESULTS).display());
    Ok(())
}

pub fn merge(args: &MergeArgs) -> Result<()> {
    let mut meta: Option<(SweepMeta, PathBuf)> = None;
    let mut merged: Vec<ControllerResult> = Vec::new();
    let mut seen = HashSet::new();
    for dir in &args.shards {
        if !dir.is_dir() {
            bail!("{}: no such folder", dir.display());
        }
        let Some(found) = read_meta(dir)? else {
            bail!("{}: not a results folder (no {META})", dir.display());
        };
        match &meta {
            Some((first, from)) => {
                if let Some(why) = found.mismatch(first) {
                    bail!("{}: {why}, unlike {}", dir.display(), from.display());
                }
            }
            None => {
                let this = SweepMeta {
                    format: FORMAT.to_string(),
                    code: experiment::verdict_code().to_string(),
                    ..found.clone()
                };
                if let Some(why) = found.mismatch(&this) {
                    bail!("{}: {why}", dir.display());
                }
                meta = Some((found, dir.clone()));
            }
        }
        for r in read_results(dir)? {
            if seen.insert((r.demo.clone(), r.bits)) {
                merged.push(r);
            }
        }
    }
    let Some((meta, _)) = meta else {
        bail!("no results folders given");
    };
    prepare(&args.output, &meta)?;
    let already: HashSet<(String, u8)> = read_results(&args.output)?
        .into_iter()
        .map(|r| (r.demo, r.bits))
        .collect();
    let path = args.output.join(RESULTS);
    let mut file = OpenOptions::new()
        .create(true)
        .append(true)
        .open(&path)
        .with_context(|| format!("{}", path.display()))?;
    let mut added = 0;
    for r in merged
        .iter()
        .filter(|r| !already.contains(&(r.demo.clone(), r.bits)))
    {
        let mut line = serde_json::to_string(r).context("a result")?;
        line.push('\n');
        file.write_all(line.as_bytes())
            .with_context(|| format!("{}", path.display()))?;
        added += 1;
    }
    let expected = {
        let quick = ExperimentArgs {
            seed: meta.seed,
            quick: meta.quick,
            threads: None,
            world: crate::cli::WorldArgs {
                world: meta.world.clone(),
                unknown_free: false,
            },
            estimator: vec![meta.estimator.clone()],
            // Only the number of controllers is read, which the preconditions do not change.
            dmax: behaviors::PrimitiveConfig::default().dmax,
            hysteresis: 0.0,
        };
        let plan = plan(&quick)?;
        plan.demos.len() * plan.subsets.len()
    };
    let total = already.len() + added;
    println!(
        "{} controllers from {} folder{} ({added} new) → {}: {}",
        merged.len(),
        args.shards.len(),
        if args.shards.len() == 1 { "" } else { "s" },
        path.display(),
        if total >= expected {
            format!("complete ({total} of {expected})")
        } else {
            format!(
                "{total} of {expected}: {} still to sweep (any missing shard; `bfuse sweep` on this folder runs them)",
                expected - total
            )
        }
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `--unknown-free` reads a SLAM map's unknown cells as free: another world for the
    /// simulator, so another key for its results (it once was keyed on the map file alone).
    #[test]
    fn reading_unknown_cells_another_way_makes_another_world() {
        let map = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../world/tests/data/basement_hallways_10cm.yaml"
        );
        let key = |unknown_free| {
            let scene = crate::simulate::Scene::load(&crate::cli::WorldArgs {
                world: map.to_string(),
                unknown_free,
            })
            .unwrap();
            world_fingerprint(&scene)
        };
        assert_ne!(key(false), key(true));
        assert_eq!(key(false), key(false));
    }
}
