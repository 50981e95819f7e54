//! `bfuse sim`: a constant command from a start pose, drawn and logged.

use crate::bounds::{check_duration, numbers};
use crate::cli::SimArgs;
use crate::picture::check_outputs;
use crate::scene::{LoadedWorld, robot_params};
use anyhow::{Context, Result};
use robot::Command;
use sim::{Readings, RobotState, Simulator};

pub fn sim(args: &SimArgs) -> Result<()> {
    let params = robot_params(args.noise.as_deref())?;
    let duration = args.duration.unwrap_or(60.0);
    check_duration(duration)?;
    check_outputs(args.setup.output.as_deref(), &[args.poses.as_deref()])?;
    let [v, omega] = numbers::<2>("cmd", args.cmd.as_deref().unwrap_or("0.4,0"))?;
    let scene = LoadedWorld::load(&args.setup.world)?;
    let mut sim = Simulator::new(&scene.geometry, params);
    let (start, mut rng) = scene.place(&sim, &args.setup.start)?;

    let mut state = RobotState::at(start);
    let steps = (duration / sim.params().dt).round() as usize;
    let mut poses = vec![state];
    let mut readings = Readings::default();
    let (mut distance, mut refused) = (0.0, 0usize);
    for _ in 0..steps {
        let before = state.pose;
        if !sim.step(&mut state, Command { v, omega }) {
            refused += 1;
        }
        distance += (state.pose.x - before.x).hypot(state.pose.y - before.y);
        poses.push(state);
    }
    sim.sense(&state.pose, &mut rng, &mut readings);

    println!(
        "start ({:.2}, {:.2}, {:.1}°) → end ({:.2}, {:.2}, {:.1}°): {:.1} m in {:.1} s, {}",
        start.x,
        start.y,
        start.theta.to_degrees(),
        state.pose.x,
        state.pose.y,
        state.pose.theta.to_degrees(),
        distance,
        state.time,
        report::words::count(refused, "refused move")
    );
    if let Some(path) = &args.setup.output {
        let title = crate::picture::command_line();
        crate::picture::write_run(path, &scene.world.map, title, &sim, &poses, &readings)?;
        println!("wrote {}", path.display());
    }
    if let Some(path) = &args.poses {
        let csv = report::runs::poses_csv(&poses);
        crate::files::write_file(path, csv.as_bytes()).context("--poses")?;
        println!("wrote {}", path.display());
    }
    Ok(())
}
