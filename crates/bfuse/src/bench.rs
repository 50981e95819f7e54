//! `bfuse bench`: speed of the simulator's own code paths, on one core.
//!
//! Each benchmark prints the method, the memory of any precomputed structure, and its
//! figure lines (in `M rays/s`, `steps/s`, `µs per scan`, `ms per filter` or `s`): the
//! minimum, median and maximum over its passes, with their count, counted in on-CPU time
//! (the on-CPU share of wall time is printed beside them). Inputs are generated before
//! timing starts. `--processes N` repeats the whole benchmark in N fresh processes
//! (see [`spread`]).

mod spread;

use crate::cli::{BehaviorsArgs, LearnBenchArgs, RaycastArgs, StepArgs, WorldArgs};
use crate::clock::Stopwatch;
use crate::scene::LoadedWorld;
use anyhow::{Context, Result, bail};
use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use sim::{Readings, RobotParams, RobotState, Simulator};
use spread::{Figure, share_figure};
use std::hint::black_box;
use world::Geometry;

use crate::bounds::count;

/// Timed repetitions past this are a slip: the best of a few already settles.
const MAX_REPEAT: usize = 1000;
/// 25 times the default; 32 bytes a ray (origin, heading, range): 320 MB at most.
const MAX_RAYS: usize = 10_000_000;
/// 50 times the default: about two minutes at 93,000 steps/s.
const MAX_STEPS: usize = 10_000_000;
/// 33 times the default; a recorded percept holds about 3 kB: 300 MB at most.
const MAX_SCANS: usize = 100_000;
const REPEAT_WHY: &str = "the best of a few already settles";

/// More fresh processes than this is a typing error, not a measurement.
const MAX_PROCESSES: usize = 100;

/// Runs the benchmark in `--processes` fresh processes when more than one is asked for (the
/// spread of their medians); whether it did.
fn in_fresh_processes(runs: &crate::cli::ProcessesArgs) -> Result<bool> {
    count(
        "processes",
        runs.processes,
        MAX_PROCESSES,
        "a fresh process a pass",
    )?;
    if runs.processes > 1 {
        spread::across_processes(runs.processes)?;
        return Ok(true);
    }
    Ok(false)
}

const METHOD: &str = "distance-field ray marching with exact grid traversal near obstacles";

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
    let built = std::time::Instant::now();
    let geometry = Geometry::new(&world.map, true);
    let build_time = built.elapsed();
    // Origins: free cells (map_server value 0, i.e. image value ≥ 230 on these maps).
    let free: Vec<(usize, usize)> = (0..world.map.height)
        .flat_map(|y| (0..world.map.width).map(move |x| (x, y)))
        .filter(|&(x, y)| world.map.data[y * world.map.width + x] == 0)
        .collect();
    if free.is_empty() {
        bail!("{}: the map has no free cells to cast from", args.map);
    }
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(args.seed);
    let rays: Vec<([f64; 2], f64)> = (0..args.rays)
        .map(|_| {
            let (x, y) = free[rng.random_range(0..free.len())];
            let angle = rng.random_range(0.0..std::f64::consts::TAU);
            (geometry.cell_centre(x, y), angle)
        })
        .collect();
    let mut passes = Vec::with_capacity(args.repeat);
    let mut ranges = vec![0.0; rays.len()];
    let mut checksum = 0.0;
    for _ in 0..args.repeat {
        let t = Stopwatch::start();
        geometry.cast_many(black_box(&rays), args.max_range, &mut ranges);
        let sum: f64 = ranges.iter().sum();
        passes.push(t.elapsed());
        checksum = sum;
    }
    println!("method: {METHOD}");
    println!(
        "map: {} ({} × {} cells at {} m), {} free cells",
        world.name,
        world.map.width,
        world.map.height,
        world.map.meta.resolution,
        free.len()
    );
    println!(
        "precomputed: {:.1} MiB (u8 march table + f32 distance field), built in {:.0} ms",
        geometry.table_bytes() as f64 / 1048576.0,
        build_time.as_secs_f64() * 1e3
    );
    println!(
        "rays: {}, max range {} m, seed {}, mean range {:.3} m",
        args.rays,
        args.max_range,
        args.seed,
        checksum / args.rays as f64
    );
    let figure = Figure {
        label: "ray casting",
        unit: "M rays/s",
        decimals: 2,
        values: passes
            .iter()
            .map(|p| args.rays as f64 / p.cpu / 1e6)
            .collect(),
    };
    println!("{figure}");
    println!("{}", share_figure(&passes));
    Ok(())
}

pub fn step(args: &StepArgs) -> Result<()> {
    if in_fresh_processes(&args.runs)? {
        return Ok(());
    }
    count("steps", args.steps, MAX_STEPS, "50 times the default")?;
    let scene = LoadedWorld::load(&args.world)?;
    let params = RobotParams {
        sonar: if args.no_sonar {
            None
        } else {
            RobotParams::default().sonar
        },
        ..RobotParams::default()
    };
    let sonars = params.sonar.clone().map_or_else(
        || "no sonar".to_string(),
        |s| format!("{} sonars × {} ray(s)", s.transducers.len(), s.cone_rays),
    );
    let heading_map = robot::HeadingMap::for_limits(&params.limits);
    let mut sim = Simulator::new(&scene.geometry, params);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(args.seed);
    // Start poses drawn ahead of timing; a run restarts every 600 steps (a minute).
    let starts: Vec<_> = (0..args.steps.div_ceil(600))
        .map(|_| scene.start(&sim, "random", &mut rng))
        .collect::<Result<_>>()?;
    // The example left-wall follower drives. A timed step is the closed loop a peer's step
    // runs: sensing, the percept, the primitives and their fusion, the heading map, and the
    // move with its collision test. Every pass drives the same runs (same starts, same
    // noise), so passes differ only in time.
    let mut readings = Readings::default();
    let (mut refused, mut distance) = (0usize, 0.0);
    let mut passes = Vec::new();
    for _ in 0..args.repeat {
        let mut driver = behaviors::BehaviorNetwork::new(left_wall_follower());
        let mut rng = rng.clone();
        let mut state = RobotState::at(starts[0]);
        (refused, distance) = (0, 0.0);
        let pass = Stopwatch::start();
        for i in 0..args.steps {
            if i % 600 == 0 {
                state = RobotState::at(starts[i / 600]);
            }
            let before = state.pose;
            sim.sense(&state.pose, &mut rng, &mut readings);
            let percept = sim.percept(&readings);
            let context = behaviors::StepContext {
                time: state.time,
                pose: None,
            };
            let command = heading_map.command_for_vector(driver.step(&percept, &context).heading);
            let moved = sim.step(&mut state, command);
            refused += usize::from(!moved);
            distance += (state.pose.x - before.x).hypot(state.pose.y - before.y);
        }
        passes.push(pass.elapsed());
    }
    println!("method: {METHOD}; footprint test on the same grid");
    println!(
        "world: {}, {} laser beams, {sonars}, {} steps driven by examples/left-wall.json ({:.0} m, {} refused moves)",
        scene.world.name,
        readings.laser.len(),
        args.steps,
        distance,
        refused
    );
    println!(
        "precomputed: {:.1} MiB",
        scene.geometry.table_bytes() as f64 / 1048576.0
    );
    let figure = Figure {
        label: "closed-loop step (sense, percept, primitives, fusion, move)",
        unit: "steps/s",
        decimals: 0,
        values: passes.iter().map(|p| args.steps as f64 / p.cpu).collect(),
    };
    println!("{figure}");
    println!("{}", share_figure(&passes));
    Ok(())
}

/// The example left-wall controller, built into the binary for the benchmarks.
fn left_wall_follower() -> behaviors::Controller {
    behaviors::parse_controller(include_bytes!("../../../examples/left-wall.json"))
        .expect("the example controller is valid")
}

/// A controller using all 14 primitives with equal hand-set weights in one full BAC, so
/// that every step fuses every active primitive.
fn all_primitives_controller() -> behaviors::Controller {
    let all = behaviors::PrimitiveSet::parse_types("ROF,ROR,AOS,AO,ROT,RONT,RON,AON")
        .expect("the 8 type names parse");
    let names: Vec<&str> = all.iter().map(|p| p.name()).collect();
    let json = format!(
        r#"{{"format":"bfuse-controller/1","primitives":{names:?},"nodes":[{{"goal":null,"bacs":{{"{}":{{"weights":{:?}}}}}}}]}}"#,
        names.join("+"),
        vec![1.0; names.len()]
    );
    behaviors::parse_controller(json.as_bytes()).expect("the benchmark controller is valid")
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
    let scene = LoadedWorld::load(&WorldArgs {
        world: "office".into(),
        unknown: crate::cli::UnknownArgs::default(),
    })?;
    let params = RobotParams::default();
    let heading_map = robot::HeadingMap::for_limits(&params.limits);
    let mut sim = Simulator::new(&scene.geometry, params);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(42);
    // Record real scans: the example left-wall weights drive the robot round the office.
    let mut driver = behaviors::BehaviorNetwork::new(left_wall_follower());
    let start = scene.start(&sim, "random", &mut rng)?;
    let mut state = RobotState::at(start);
    let mut readings = Readings::default();
    let mut percepts = Vec::with_capacity(args.scans);
    for _ in 0..args.scans {
        sim.sense(&state.pose, &mut rng, &mut readings);
        let percept = sim.percept(&readings);
        let step = driver.step(
            &percept,
            &behaviors::StepContext {
                time: state.time,
                pose: None,
            },
        );
        sim.step(&mut state, heading_map.command_for_vector(step.heading));
        percepts.push(percept);
    }
    let mut network = behaviors::BehaviorNetwork::new(all_primitives_controller());
    let context = behaviors::StepContext::default();
    let mut passes = Vec::with_capacity(args.repeat);
    let mut active = 0usize;
    for _ in 0..args.repeat {
        let t = Stopwatch::start();
        for p in &percepts {
            let step = network.step(black_box(p), &context);
            active += step.fused.bac.active().len();
            black_box(step);
        }
        passes.push(t.elapsed());
    }
    println!(
        "method: 14 primitives by angular sector (cached unit vectors), BAC, fusion by the network's one node"
    );
    println!(
        "scans: {} recorded in the office ({} laser beams + {} rear sonars), {:.1} primitives active on average",
        percepts.len(),
        percepts[0].front.readings.len(),
        percepts[0].rear.as_ref().map_or(0, |r| r.readings.len()),
        active as f64 / (percepts.len() * args.repeat) as f64
    );
    let figure = Figure {
        label: "behaviors",
        unit: "µs per scan",
        decimals: 3,
        values: passes
            .iter()
            .map(|p| p.cpu / percepts.len() as f64 * 1e6)
            .collect(),
    };
    println!("{figure}");
    println!("{}", share_figure(&passes));
    Ok(())
}

/// A BAC with all 14 primitives active and `steps` samples of random directions, whose
/// demonstrated heading is the fusion of known weights.
fn synthetic_bac(steps: usize, rng: &mut Xoshiro256PlusPlus) -> learn::BacData {
    use behaviors::{Bac, Primitive, PrimitiveSet};
    let truth: Vec<f64> = (0..Primitive::COUNT)
        .map(|_| rng.random_range(0.1..1.0))
        .collect();
    let samples: Vec<learn::Sample> = (0..steps)
        .map(|i| {
            let vectors: Vec<[f64; 2]> = (0..Primitive::COUNT)
                .map(|_| {
                    let a: f64 = rng.random_range(-std::f64::consts::PI..std::f64::consts::PI);
                    [a.cos(), a.sin()]
                })
                .collect();
            let target = learn::fused(&truth, &vectors).unwrap_or([1.0, 0.0]);
            learn::Sample {
                time: i as f64 * 0.1,
                vectors,
                target,
            }
        })
        .collect();
    learn::BacData {
        bac: Bac::new(PrimitiveSet::from_iter(Primitive::ALL)),
        sources: vec![samples.len()],
        samples,
        visits: 1,
    }
}

pub fn learn(args: &LearnBenchArgs) -> Result<()> {
    use learn::Estimator;
    if in_fresh_processes(&args.runs)? {
        return Ok(());
    }
    count("repeat", args.repeat, MAX_REPEAT, REPEAT_WHY)?;
    crate::bounds::threads(Some(args.threads))?;
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(42);
    let data = synthetic_bac(3000, &mut rng);
    let pf = learn::ParticleFilter {
        particles: 500,
        ..learn::ParticleFilter::default()
    };
    println!(
        "method: {}; one BAC of 3000 steps with all 14 primitives active",
        pf.name()
    );
    let mut passes = Vec::with_capacity(args.repeat);
    for _ in 0..args.repeat {
        let mut run_rng = Xoshiro256PlusPlus::seed_from_u64(1);
        let t = Stopwatch::start();
        black_box(pf.estimate(black_box(&data), &mut run_rng));
        passes.push(t.elapsed());
    }
    let figure = Figure {
        label: "particle filter",
        unit: "ms per filter",
        decimals: 1,
        values: passes.iter().map(|p| p.cpu * 1e3).collect(),
    };
    println!("{figure}");
    println!("{}", share_figure(&passes));
    if args.filter_only {
        return Ok(());
    }
    // Every type subset of the 5-minute scripted left-wall clockwise demonstration of the
    // experiment (the one `bfuse demo --seed 1` records).
    let world = world::World::builtin("office").expect("the office is built in");
    let annotations = world
        .annotations
        .as_ref()
        .expect("the office has annotations");
    let geometry = Geometry::new(&world.map, true);
    let scene = experiment::sweep::Scene {
        geometry: &geometry,
        map: &world.map,
        annotations,
    };
    let config = experiment::sweep::SweepConfig::default();
    let demo =
        experiment::sweep::demonstrate(&scene, teacher::Style::Left, world::Sense::Cw, &config)?;
    let estimator = config.estimator.as_estimator();
    // Work-stealing over the subsets (as the sweep): their costs differ tenfold.
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(args.threads)
        .build()
        .context("starting the worker threads")?;
    let t = Stopwatch::start();
    let bacs: usize = pool.install(|| {
        use rayon::prelude::*;
        let subsets: Vec<u8> = experiment::sweep::SUBSETS.collect();
        subsets
            .par_iter()
            .map(|&bits| {
                experiment::sweep::learn_controller(&demo, bits, &config).map(|(_, bacs)| bacs)
            })
            .sum::<Result<usize, _>>()
    })?;
    let elapsed = t.elapsed();
    println!(
        "255 type subsets of a 300 s left-wall demonstration ({bacs} BACs in all), {}, {} threads",
        estimator.name(),
        args.threads
    );
    // Wall time is what the threads buy; CPU time is what holds on a shared machine.
    for (label, seconds) in [
        ("255 subsets, wall", elapsed.wall),
        ("255 subsets, on-CPU", elapsed.cpu),
    ] {
        let figure = Figure {
            label,
            unit: "s",
            decimals: 2,
            values: vec![seconds],
        };
        println!("{figure}");
    }
    Ok(())
}
