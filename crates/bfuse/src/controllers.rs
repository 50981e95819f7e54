//! `bfuse run`: a controller file driving the simulated robot.

use crate::bounds::check_duration;
use crate::cli::{PrimitivesArgs, RunArgs};
use crate::picture::{check_outputs, command_line};
use crate::recording::TraceFile;
use crate::scene::LoadedWorld;
use anyhow::{Context, Result};
use behaviors::BehaviorNetwork;
use report::words::count;
use robot::HeadingMap;
use sim::{RobotParams, Simulator};

pub fn run(args: &RunArgs) -> Result<()> {
    check_duration(args.duration)?;
    check_outputs(args.setup.output.as_deref(), &[args.metrics.as_deref()])?;
    let controller = crate::files::read_controller(&args.controller)?;
    let scene = LoadedWorld::load(&args.setup.world)?;
    let params = RobotParams::default();
    let heading_map = HeadingMap::for_limits(&params.limits);
    let mut sim = Simulator::new(&scene.geometry, params.clone());
    let (start, mut rng) = scene.place(&sim, &args.setup.start)?;
    let mut pilot = experiment::NetworkPilot {
        network: BehaviorNetwork::new(controller),
        heading_map,
    };
    let mut recording = match &args.record {
        Some(path) => Some(TraceFile::create(path, &params, &scene.world.map, start)?),
        None => None,
    };
    let bar = console::Bar::new((args.duration / params.dt).round() as u64, "run");
    let episode = experiment::run_episode(
        &mut sim,
        &mut pilot,
        start,
        args.duration,
        scene.world.annotations.as_ref(),
        &mut rng,
        |step| {
            bar.tick(step.after.steps);
            match &mut recording {
                Some(file) => file.record(step),
                None => Ok(()),
            }
        },
    )?;
    bar.finish();
    if let (Some(file), Some(path)) = (recording, &args.record) {
        let steps = file.finish()?;
        println!("recorded {} in {}", count(steps, "step"), path.display());
    }
    let m = &episode.metrics;
    println!("{}", report::runs::metrics_line(&start, m));
    if let Some(path) = &args.setup.output {
        let title = command_line();
        let (states, last) = (&episode.states, &episode.last_readings);
        crate::picture::write_run(path, &scene.world.map, title, &sim, states, last)?;
        println!("wrote {}", path.display());
    }
    if let Some(path) = &args.metrics {
        let json = serde_json::to_string_pretty(m).context("metrics")?;
        crate::files::write_file(path, json.as_bytes())?;
        println!("wrote {}", path.display());
    }
    Ok(())
}

pub fn primitives(args: &PrimitivesArgs) -> Result<()> {
    let types = behaviors::PrimitiveSet::parse_types(&args.selection.types).context("--types")?;
    let config = crate::bounds::preconditions(args.dmax, 0.0)?;
    check_outputs(args.setup.output.as_deref(), &[])?;
    let scene = LoadedWorld::load(&args.setup.world)?;
    let mut sim = Simulator::new(&scene.geometry, RobotParams::default());
    let (pose, mut rng) = scene.place(&sim, &args.setup.start)?;
    let mut readings = sim::Readings::default();
    sim.sense(&pose, &mut rng, &mut readings);
    let mut evaluator = behaviors::Evaluator::new(config);
    let outputs = evaluator.evaluate(&sim.percept(&readings));
    let listing = report::runs::primitives(&pose, args.dmax, outputs, types);
    print!("{listing}");
    let arrows: Vec<[f64; 2]> = outputs
        .iter()
        .filter(|o| o.active && types.contains(o.primitive))
        .map(|o| o.vector)
        .collect();
    if let Some(path) = &args.setup.output {
        let map = &scene.world.map;
        let pic =
            report::runs::primitives_picture(map, command_line(), &sim, &pose, &readings, &arrows);
        crate::picture::write(&pic, path)?;
        println!("wrote {}", path.display());
    }
    Ok(())
}
