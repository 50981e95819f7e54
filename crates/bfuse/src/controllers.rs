//! `bfuse run`: a controller file driving the simulated robot.

use crate::cli::RunArgs;
use crate::simulate::{Scene, check_duration};
use anyhow::{Context, Result};
use behaviors::{BehaviorNetwork, Controller};
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use robot::HeadingMap;
use sim::{RobotParams, Simulator};
use std::path::Path;

/// Reads and validates a controller file.
pub fn load(path: &Path) -> Result<Controller> {
    let bytes = std::fs::read(path).with_context(|| format!("{}", path.display()))?;
    behaviors::parse_controller(&bytes).with_context(|| format!("{}", path.display()))
}

pub fn run(args: &RunArgs) -> Result<()> {
    check_duration(args.duration)?;
    crate::simulate::check_outputs(args.setup.output.as_deref(), &[args.metrics.as_deref()])?;
    let controller = load(&args.controller)?;
    let scene = Scene::load(&args.setup.world)?;
    let params = RobotParams::default();
    let heading_map = HeadingMap::for_limits(&params.limits);
    let mut sim = Simulator::new(&scene.geometry, params);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(args.setup.seed);
    let start = scene.start(&sim, &args.setup.start, &mut rng)?;
    let mut network = BehaviorNetwork::new(controller);
    let episode = experiment::run_episode(
        &mut sim,
        &mut network,
        &heading_map,
        start,
        args.duration,
        scene.world.annotations.as_ref(),
        &mut rng,
    );
    let m = &episode.metrics;
    println!(
        "{:.1} m in {:.1} s from ({:.2}, {:.2}, {:.1}°): {} stalls, {} collisions (refused moves), MLW {:.2} m, MRW {:.2} m, fallback {:.1}% of steps",
        m.distance_m,
        m.duration_s,
        start.x,
        start.y,
        start.theta.to_degrees(),
        m.stalls,
        m.collisions,
        m.mlw_m,
        m.mrw_m,
        100.0 * m.fallback_share
    );
    if let Some(path) = &args.setup.output {
        let title = crate::simulate::command_line();
        let (states, last) = (&episode.states, &episode.last_readings);
        crate::picture::write_run(path, &scene.world.map, title, &sim, states, last)?;
        println!("wrote {}", path.display());
    }
    if let Some(path) = &args.metrics {
        let json = serde_json::to_string_pretty(m).context("metrics")?;
        crate::worlds::write_file(path, json.as_bytes())?;
        println!("wrote {}", path.display());
    }
    Ok(())
}
