//! `bfuse bench`: the speed of the simulator's own code paths, on one core. The workloads
//! and their figures are crate `bench`'s; this module checks the flags, loads the map,
//! prints, and for `--processes N` runs the benchmark again in N fresh processes (the spread
//! of their medians).

use crate::bounds::count;
use crate::cli::{
    AnnotateBenchArgs, BehaviorsArgs, LearnBenchArgs, ProcessesArgs, RaycastArgs, StepArgs,
};
use crate::scene::LoadedWorld;
use anyhow::{Context, Result, bail};
use bench::spread::{Spread, child_args};
use std::process::{Command, Stdio};

/// Timed repetitions past this are a slip: the best of a few already settles.
const MAX_REPEAT: usize = 1000;
const REPEAT_WHY: &str = "the best of a few already settles";
/// 25 times the default; 32 bytes a ray (origin, heading, range): 320 MB at most.
const MAX_RAYS: usize = 10_000_000;
/// 50 times the default: about two minutes at 93,000 steps/s.
const MAX_STEPS: usize = 10_000_000;
/// 33 times the default; a recorded percept holds about 3 kB: 300 MB at most.
const MAX_SCANS: usize = 100_000;
/// More fresh processes than this is a typing error, not a measurement.
const MAX_PROCESSES: usize = 100;

pub fn raycast(args: &RaycastArgs) -> Result<()> {
    if in_fresh_processes(&args.runs)? {
        return Ok(());
    }
    count(
        "rays",
        args.rays,
        MAX_RAYS,
        "25 times the default; 32 bytes a ray",
    )?;
    count("repeat", args.repeat, MAX_REPEAT, REPEAT_WHY)?;
    if !(args.max_range.is_finite() && args.max_range > 0.0) {
        bail!(
            "--max-range: must be a positive number of metres, got {}",
            args.max_range
        );
    }
    let world = crate::scene::load_world(&args.map)?;
    let settings = bench::RaycastSettings {
        rays: args.rays,
        max_range: args.max_range,
        seed: args.seed,
        repeat: args.repeat,
    };
    let measured = bench::raycast(&world, &settings).with_context(|| args.map.clone())?;
    print!("{measured}");
    Ok(())
}

pub fn step(args: &StepArgs) -> Result<()> {
    if in_fresh_processes(&args.runs)? {
        return Ok(());
    }
    count("steps", args.steps, MAX_STEPS, "50 times the default")?;
    count("repeat", args.repeat, MAX_REPEAT, REPEAT_WHY)?;
    let scene = LoadedWorld::load(&args.world)?;
    let settings = bench::StepSettings {
        steps: args.steps,
        no_sonar: args.no_sonar,
        seed: args.seed,
        repeat: args.repeat,
    };
    print!("{}", bench::step(&scene.world, &scene.geometry, &settings)?);
    Ok(())
}

pub fn behaviors(args: &BehaviorsArgs) -> Result<()> {
    if in_fresh_processes(&args.runs)? {
        return Ok(());
    }
    count(
        "scans",
        args.scans,
        MAX_SCANS,
        "33 times the default; 3 kB a scan",
    )?;
    count("repeat", args.repeat, MAX_REPEAT, REPEAT_WHY)?;
    let settings = bench::PrimitivesSettings {
        scans: args.scans,
        repeat: args.repeat,
    };
    print!("{}", bench::primitives(&settings)?);
    Ok(())
}

pub fn learn(args: &LearnBenchArgs) -> Result<()> {
    if in_fresh_processes(&args.runs)? {
        return Ok(());
    }
    count("repeat", args.repeat, MAX_REPEAT, REPEAT_WHY)?;
    crate::bounds::threads(Some(args.threads))?;
    let settings = bench::LearnSettings {
        repeat: args.repeat,
        threads: args.threads,
        filter_only: args.filter_only,
    };
    print!("{}", bench::learn(&settings)?);
    Ok(())
}

pub fn annotate(args: &AnnotateBenchArgs) -> Result<()> {
    if !(100..=4000).contains(&args.side) {
        bail!(
            "--side: must be between 100 and 4000 cells, got {}",
            args.side
        );
    }
    count("repeat", args.repeat, MAX_REPEAT, REPEAT_WHY)?;
    print!("{}", bench::annotate(args.side, args.seed, args.repeat)?);
    Ok(())
}

/// Runs the benchmark in `--processes` fresh processes when more than one is asked for;
/// whether it did.
fn in_fresh_processes(runs: &ProcessesArgs) -> Result<bool> {
    count(
        "processes",
        runs.processes,
        MAX_PROCESSES,
        "a fresh process a pass",
    )?;
    if runs.processes > 1 {
        across_processes(runs.processes)?;
        return Ok(true);
    }
    Ok(false)
}

/// Runs this very benchmark in `n` fresh processes, one after the other (each inherits this
/// process's CPU affinity, so `taskset -c 1 bfuse bench … --processes 10` pins them all),
/// printing the first one's description, each process's medians, then their spread.
fn across_processes(n: usize) -> Result<()> {
    let exe = std::env::current_exe().context("finding the bfuse executable to re-run")?;
    let args = child_args(std::env::args_os().skip(1));
    let mut spread = Spread::new(n);
    for i in 1..=n {
        let output = Command::new(&exe)
            .args(&args)
            .stdin(Stdio::null())
            .stderr(Stdio::inherit())
            .output()
            .with_context(|| format!("starting benchmark process {i} of {n}"))?;
        if !output.status.success() {
            bail!("benchmark process {i} of {n} failed ({})", output.status);
        }
        for line in spread.add(&String::from_utf8_lossy(&output.stdout))? {
            println!("{line}");
        }
    }
    for line in spread.summary() {
        println!("{line}");
    }
    Ok(())
}
