//! `bfuse reproduce`: the paper's experiment rerun, and its report.
//!
//! This module checks the flags, makes the folders, runs the sweeps (the report's own, and
//! any set beside it, each into a results folder of its own), shows progress, times what it
//! runs and writes the files. What the report computes and says is crate `report`'s.

use crate::cli::{ExperimentArgs, RemedyArgs, ReproduceArgs, WorldArgs};
use crate::results::{Planned, SweepRun};
use crate::scene::LoadedWorld;
use anyhow::{Context, Result};
use console::Bar;
use experiment::sweep::Swept;
use experiment::teach::{Round, TeachConfig, TransferTo};
use experiment::verdict::Transfer;
use report::side_by_side::{Column, Remedy, SideBySide};
use std::fmt::Write;
use std::path::Path;
use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

pub fn reproduce(args: &ReproduceArgs) -> Result<()> {
    let started = Instant::now();
    let (world, other, teach) = check(args)?;
    let args = &with_first_seed(args);
    let dir = &args.output;
    crate::files::create_folder(dir)?;
    remove_stale(dir, args)?;
    let (planned, run) =
        crate::results::sweep_into(&args.experiment, &dir.join("results"), None, &world)?;
    let (plan, swept) = (&planned.plan, &run.swept);
    let scene = world.experiment_scene()?;
    let trajectories = report::figures::trajectories(&scene, swept, &plan.config)?;
    let variants = Variants::sweep(args, &world)?;
    let evidence = report::evidence::Evidence::of(swept, &plan.config)?;
    let ceilings = report::ceilings::ceilings(&scene, &plan.config)?;
    let transfer = match &other {
        Some(other) => Some((other, judge_elsewhere(args, other, &planned, swept)?)),
        None => None,
    };
    let rounds = if args.rounds > 0 {
        Some(teach_all(
            args,
            &world,
            other.as_ref(),
            &planned,
            swept,
            &teach,
        )?)
    } else {
        None
    };
    let experiment = report::Experiment {
        world: &world.world,
        plan,
        meta: &planned.meta,
        swept,
        ran: run.took.ran,
        seconds: run.took.seconds,
        rerun: rerun_command(args),
    };
    let extras = report::Extras {
        trajectories,
        evidence,
        ceilings,
        side_by_side: variants.side_by_side(args, &run),
        transfer: transfer
            .as_ref()
            .map(|(other, (transfers, seconds))| report::transfer::Shown {
                world: &other.world.name,
                transfers,
                seconds: *seconds,
            }),
        rounds: rounds
            .as_ref()
            .map(|(taught, seconds)| report::rounds::Shown {
                taught,
                teach: &teach,
                transfer_world: other.as_ref().map(|o| o.world.name.as_str()),
                seconds: *seconds,
            }),
    };
    let report = report::render(&experiment, &extras);
    let claims = report.claims().to_vec();
    write_report(dir, report)?;
    println!(
        "report in {} (report.md, index.html, results.csv, results.json, summary.json, trajectories and plots as .svg/.png, demos/); {:.1} s",
        dir.display(),
        started.elapsed().as_secs_f64()
    );
    println!("the paper's claims, as this run finds them:");
    for claim in claims {
        println!("- {claim}");
    }
    Ok(())
}

/// Checks every flag, and loads the worlds, before the folder is made or anything runs: a
/// mistake costs neither an empty folder nor a whole experiment.
fn check(args: &ReproduceArgs) -> Result<(LoadedWorld, Option<LoadedWorld>, TeachConfig)> {
    let world = LoadedWorld::load(&args.experiment.world)?;
    for name in &args.experiment.estimator {
        crate::results::estimator(name)?;
    }
    world
        .experiment_scene()
        .with_context(|| format!("--world {}", args.experiment.world.world))?;
    crate::results::plan(&args.experiment)?;
    let paper = RemedyArgs::default();
    if args.remedies && crate::results::as_paper_flags(&args.experiment.remedies)? != paper {
        anyhow::bail!(
            "--remedies: sweeps the paper's protocol and each remedy itself; leave --method, --dmax, --hysteresis and --recoveries out"
        );
    }
    crate::bounds::threads(args.experiment.threads)?;
    let other = args
        .transfer_world
        .as_ref()
        .map(|name| transfer_world(args, name))
        .transpose()?;
    let teach = TeachConfig {
        rounds: args.rounds,
        budget_s: args.budget,
        ..Default::default()
    };
    if args.rounds > 0 {
        teach.check().context("--budget")?;
    }
    Ok((world, other, teach))
}

/// The flags with the first of `--seeds` (if given) in place of `--seed`: the report's own.
fn with_first_seed(args: &ReproduceArgs) -> ReproduceArgs {
    let mut experiment = args.experiment.clone();
    if let Some(&first) = args.seeds.first() {
        experiment.seed = first;
    }
    ReproduceArgs {
        experiment,
        seeds: args.seeds.clone(),
        remedies: args.remedies,
        output: args.output.clone(),
        transfer_world: args.transfer_world.clone(),
        rounds: args.rounds,
        budget: args.budget,
    }
}

/// The world of `--transfer-world NAME`, which must be annotated.
fn transfer_world(args: &ReproduceArgs, name: &str) -> Result<LoadedWorld> {
    let world = LoadedWorld::load(&WorldArgs {
        world: name.to_string(),
        unknown: args.experiment.world.unknown.clone(),
    })
    .with_context(|| format!("--transfer-world {name}"))?;
    world
        .experiment_scene()
        .with_context(|| format!("--transfer-world {name} (annotate it: bfuse world annotate)"))?;
    Ok(world)
}

/// The folder beside `results/` that the side-by-side sweep of `seed` and `estimator` uses.
fn side_folder(seed: u64, estimator: &str) -> String {
    format!("results-seed{seed}-{estimator}")
}

/// The remedies `--remedies` sweeps beside the paper's protocol (issue 29), as `--method
/// paper`'s flags, each with the suffix of its folders.
fn remedies() -> [(&'static str, RemedyArgs); 6] {
    let with = |dmax: &str, recoveries, sensed_goals| RemedyArgs {
        dmax: dmax.to_string(),
        recoveries,
        sensed_goals,
        ..RemedyArgs::default()
    };
    [
        ("recoveries4", with("2", 4.0, false)),
        ("dmax-auto", with("auto", 0.0, false)),
        ("dmax-steady", with("steady", 0.0, false)),
        ("dmax-steady-recoveries4", with("steady", 4.0, false)),
        ("sensed-goals", with("2", 0.0, true)),
        ("dmax-steady-sensed-goals", with("steady", 0.0, true)),
    ]
}

/// The seeds `--remedies` sweeps each remedy for: `--seeds`, or `--seed`.
fn remedy_seeds(args: &ReproduceArgs) -> Vec<u64> {
    if args.seeds.is_empty() {
        vec![args.experiment.seed]
    } else {
        args.seeds.clone()
    }
}

/// The folder beside `results/` that `remedy`'s sweep of `seed` and `estimator` uses.
fn remedy_folder(seed: u64, estimator: &str, suffix: &str) -> String {
    format!("{}-{suffix}", side_folder(seed, estimator))
}

/// The side-by-side folders this run sweeps into ([`Variants::sweep`]).
fn side_folders(args: &ReproduceArgs) -> Vec<String> {
    let e = &args.experiment;
    let first = e.estimator.first().map_or("pf", String::as_str);
    let estimators = e
        .estimator
        .iter()
        .skip(1)
        .map(|name| side_folder(e.seed, name));
    let seeds = args
        .seeds
        .iter()
        .skip(1)
        .map(|&seed| side_folder(seed, first));
    let mut folders: Vec<String> = estimators.chain(seeds).collect();
    if args.remedies {
        for (suffix, _) in remedies() {
            let each = remedy_seeds(args).into_iter();
            folders.extend(each.map(|seed| remedy_folder(seed, first, suffix)));
        }
    }
    folders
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
/// own beside `results/`.
struct Variants {
    estimators: Vec<SweepRun>,
    seeds: Vec<SweepRun>,
    /// Each remedy's sweeps, a seed each (none without `--remedies`).
    remedies: Vec<(String, Vec<(u64, SweepRun)>)>,
}

impl Variants {
    fn sweep(args: &ReproduceArgs, world: &LoadedWorld) -> Result<Variants> {
        let e = &args.experiment;
        let sweep_in = |folder: String, seed: u64, estimator: &str, remedies: &RemedyArgs| {
            let variant = ExperimentArgs {
                seed,
                estimator: vec![estimator.to_string()],
                remedies: remedies.clone(),
                ..e.clone()
            };
            let folder = args.output.join(folder);
            Ok::<_, anyhow::Error>(crate::results::sweep_into(&variant, &folder, None, world)?.1)
        };
        let sweep_with = |seed: u64, estimator: &str| {
            sweep_in(side_folder(seed, estimator), seed, estimator, &e.remedies)
        };
        let estimators = match e.estimator.get(1..) {
            Some(others) => others
                .iter()
                .map(|name| sweep_with(e.seed, name))
                .collect::<Result<_>>()?,
            None => Vec::new(),
        };
        let seeds = match args.seeds.get(1..) {
            Some(others) => others
                .iter()
                .map(|&seed| sweep_with(seed, &e.estimator[0]))
                .collect::<Result<_>>()?,
            None => Vec::new(),
        };
        let mut swept_remedies = Vec::new();
        if args.remedies {
            let bfuse = crate::results::bfuse_protocol();
            for (suffix, remedy) in remedies() {
                println!(
                    "remedy {}, seeds {:?}",
                    flags_of(&remedy).trim(),
                    remedy_seeds(args)
                );
                let sweeps = remedy_seeds(args)
                    .into_iter()
                    .map(|seed| {
                        let folder = remedy_folder(seed, &e.estimator[0], suffix);
                        Ok((seed, sweep_in(folder, seed, &e.estimator[0], &remedy)?))
                    })
                    .collect::<Result<_>>()?;
                let mut label = flags_of(&remedy).trim().to_string();
                if remedy == bfuse {
                    label.push_str(" (= --method bfuse)");
                }
                swept_remedies.push((label, sweeps));
            }
        }
        Ok(Variants {
            estimators,
            seeds,
            remedies: swept_remedies,
        })
    }

    /// The tables' columns, the report's own sweep first in each.
    fn side_by_side<'a>(&'a self, args: &'a ReproduceArgs, main: &'a SweepRun) -> SideBySide<'a> {
        let e = &args.experiment;
        let results = |run: &'a SweepRun| run.swept.results.as_slice();
        let estimators = e.estimator[1..].iter().cloned();
        let seeds = args.seeds.iter().skip(1).copied();
        let mut side = SideBySide::of(
            results(main),
            (&e.estimator[0], e.seed),
            estimators
                .zip(self.estimators.iter().map(results))
                .collect(),
            seeds.zip(self.seeds.iter().map(results)).collect(),
        );
        if !self.remedies.is_empty() {
            let paper: Vec<(u64, &SweepRun)> = remedy_seeds(args)
                .into_iter()
                .zip(std::iter::once(main).chain(&self.seeds))
                .collect();
            side.remedies
                .push(remedy_column("the paper's protocol".into(), &paper));
            for (label, sweeps) in &self.remedies {
                let sweeps: Vec<(u64, &SweepRun)> = sweeps.iter().map(|(s, r)| (*s, r)).collect();
                side.remedies.push(remedy_column(label.clone(), &sweeps));
            }
        }
        side
    }
}

/// A protocol's column of the remedies' table: `sweeps`, one per seed.
fn remedy_column<'a>(label: String, sweeps: &[(u64, &'a SweepRun)]) -> Remedy<'a> {
    Remedy {
        label,
        sweeps: sweeps
            .iter()
            .map(|&(seed, run)| Column {
                label: seed.to_string(),
                results: &run.swept.results,
                seed,
            })
            .collect(),
        seconds: sweeps.iter().map(|(_, run)| run.took.seconds).sum(),
        all_ran: sweeps
            .iter()
            .all(|(_, run)| run.took.ran == run.swept.results.len()),
    }
}

/// Judges, in `other`, every controller that succeeded where it was learned; with the
/// seconds it took.
fn judge_elsewhere(
    args: &ReproduceArgs,
    other: &LoadedWorld,
    planned: &Planned,
    swept: &Swept,
) -> Result<(Vec<Transfer>, f64)> {
    let name = args.transfer_world.as_deref().unwrap_or_default();
    let scene = other.experiment_scene()?;
    let total = swept.results.iter().filter(|r| r.success).count();
    let bar = Mutex::new((Bar::new(total as u64, "transfer"), 0u64));
    let started = Instant::now();
    let config = &planned.plan.config;
    let transfers =
        experiment::verdict::transfer(&scene, &swept.demos, &swept.results, config, || {
            let mut b = bar.lock().unwrap_or_else(|e| e.into_inner());
            b.1 += 1;
            b.0.tick(b.1);
        })
        .with_context(|| format!("--transfer-world {name}"))?;
    bar.into_inner()
        .unwrap_or_else(|e| e.into_inner())
        .0
        .finish();
    Ok((transfers, started.elapsed().as_secs_f64()))
}

/// Teaches every controller of the plan by correction (and judges it in `other` too, if
/// given); with the seconds it took.
fn teach_all(
    args: &ReproduceArgs,
    world: &LoadedWorld,
    other: Option<&LoadedWorld>,
    planned: &Planned,
    swept: &Swept,
    teach: &TeachConfig,
) -> Result<(Vec<Vec<Round>>, f64)> {
    let plan = &planned.plan;
    let scene = world.experiment_scene()?;
    let started = Instant::now();
    let bar = Bar::new((swept.demos.len() * plan.subsets.len()) as u64, "teaching");
    let done = AtomicU64::new(0);
    let pool = crate::results::thread_pool(args.experiment.threads)?;
    let other_scene = other
        .map(LoadedWorld::experiment_scene)
        .transpose()
        .context("--transfer-world")?;
    let carried = other_scene
        .as_ref()
        .map(|o| report::rounds::carried(o, swept, &plan.config))
        .transpose()
        .context("--transfer-world")?;
    let transfer = other_scene
        .as_ref()
        .zip(carried.as_deref())
        .map(|(scene, demos)| TransferTo { scene, demos });
    let taught = pool.install(|| {
        report::rounds::teach(&scene, swept, plan, teach, transfer, || {
            bar.tick(done.fetch_add(1, Ordering::Relaxed) + 1)
        })
    })?;
    bar.finish();
    Ok((taught, started.elapsed().as_secs_f64()))
}

/// Writes every file of the report into `dir`, making the folders they are in.
fn write_report(dir: &Path, report: report::Report) -> Result<()> {
    for (name, bytes) in report.into_files() {
        let path = dir.join(name);
        if let Some(folder) = path.parent() {
            crate::files::create_folder(folder)?;
        }
        crate::files::write_file(&path, &bytes)?;
    }
    Ok(())
}

/// The arguments of `bfuse` that make this report again.
fn rerun_command(args: &ReproduceArgs) -> String {
    let mut rerun = format!(
        "reproduce -o {} --seed {}",
        args.output.display(),
        args.experiment.seed
    );
    if args.experiment.quick {
        rerun.push_str(" --quick");
    }
    if args.experiment.world.world != "office" {
        let _ = write!(rerun, " --world {}", args.experiment.world.world);
    }
    let unknown = args.experiment.world.unknown.cells();
    if unknown != world::UnknownCells::default() {
        let _ = write!(rerun, " --unknown {unknown}");
    }
    if args.experiment.estimator != ["pf"] {
        let _ = write!(
            rerun,
            " --estimator {}",
            args.experiment.estimator.join(",")
        );
    }
    rerun.push_str(&flags_of(&args.experiment.remedies));
    if !args.seeds.is_empty() {
        let seeds: Vec<String> = args.seeds.iter().map(u64::to_string).collect();
        let _ = write!(rerun, " --seeds {}", seeds.join(","));
    }
    if let Some(world) = &args.transfer_world {
        let _ = write!(rerun, " --transfer-world {world}");
    }
    if args.remedies {
        rerun.push_str(" --remedies");
    }
    if args.rounds > 0 {
        let _ = write!(rerun, " --rounds {} --budget {}", args.rounds, args.budget);
    }
    rerun
}

/// The flags that ask for `remedies`, each after a space: none for the paper's protocol.
fn flags_of(remedies: &RemedyArgs) -> String {
    let mut flags = String::new();
    if remedies.method != "paper" {
        let _ = write!(flags, " --method {}", remedies.method);
    }
    let paper = learn::DmaxSetting::Fixed(behaviors::PrimitiveConfig::default().dmax);
    if remedies.dmax.parse().ok() != Some(paper) {
        let _ = write!(flags, " --dmax {}", remedies.dmax);
    }
    if remedies.hysteresis != 0.0 {
        let _ = write!(flags, " --hysteresis {}", remedies.hysteresis);
    }
    if remedies.recoveries != 0.0 {
        let _ = write!(flags, " --recoveries {}", remedies.recoveries);
    }
    if remedies.sensed_goals {
        flags.push_str(" --sensed-goals");
    }
    flags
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
        format!("bfuse {}", rerun_command(&args))
    }

    #[test]
    fn the_rerun_line_keeps_every_option_that_changes_the_report() {
        let line = "bfuse reproduce -o r --seed 1 --quick --world office:corridor=3.5 \
                    --unknown free --estimator pf,ls --dmax 2.25 --hysteresis 0.25 --recoveries 4 --seeds 1,2 --transfer-world w.yaml \
                    --remedies --rounds 2 --budget 30";
        let line = line.split_whitespace().collect::<Vec<_>>().join(" ");
        assert_eq!(rerun_of(&line), line);
        assert_eq!(
            rerun_of("bfuse reproduce"),
            "bfuse reproduce -o report --seed 1"
        );
        assert_eq!(
            rerun_of("bfuse reproduce --method bfuse --seed 2"),
            "bfuse reproduce -o report --seed 2 --method bfuse"
        );
    }
}
