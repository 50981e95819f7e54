//! `bfuse sim`: a constant command from a start pose, drawn and logged.

use crate::cli::{SimArgs, StartArgs, WorldArgs};
use anyhow::{Context, Result, bail};
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use robot::{Command, Pose};
use sim::{Noise, Readings, RobotParams, RobotState, Simulator, Start};
use std::fmt::Write;
use world::{Geometry, World};

/// A world loaded with its geometry, as the flags ask.
pub struct Scene {
    pub world: World,
    pub geometry: Geometry,
}

impl Scene {
    pub fn load(args: &WorldArgs) -> Result<Scene> {
        let world = crate::worlds::load(&args.world)?;
        let geometry = Geometry::new(&world.map, !args.unknown_free);
        Ok(Scene { world, geometry })
    }

    /// The start pose the user asked for, checked against the map, and the generator of
    /// the run's random choices after drawing it.
    pub fn place(&self, sim: &Simulator, args: &StartArgs) -> Result<(Pose, Xoshiro256PlusPlus)> {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(args.seed);
        let start = self.start(sim, &args.pose, &mut rng)?;
        Ok((start, rng))
    }

    /// The start pose `text` names, checked against the map.
    pub fn start(&self, sim: &Simulator, text: &str, rng: &mut Xoshiro256PlusPlus) -> Result<Pose> {
        let start: Start = text.parse()?;
        sim::resolve_start(
            &start,
            &self.geometry,
            self.world.annotations.as_ref(),
            |p| sim.collides(p),
            rng,
        )
        .with_context(|| format!("world {}", self.world.name))
    }
}

/// Parses "A,B" or "A,B,C" into finite numbers, naming the flag on error.
pub fn numbers<const N: usize>(flag: &str, text: &str) -> Result<[f64; N]> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    if parts.len() != N {
        bail!("--{flag}: expected {N} comma-separated numbers, got \"{text}\"");
    }
    let mut values = [0.0; N];
    for (value, part) in values.iter_mut().zip(&parts) {
        *value = match part.parse::<f64>() {
            Ok(v) if v.is_finite() => v,
            // "1e309" parses as infinity: a number, but too large for a double.
            Ok(v) if !v.is_nan() && !part.to_ascii_lowercase().contains("inf") => {
                bail!("--{flag}: {part} is out of range (at most about 1.8e308), in \"{text}\"")
            }
            _ => bail!("--{flag}: {part:?} is not a finite number, in \"{text}\""),
        };
    }
    Ok(values)
}

/// The longest run a command accepts, simulated seconds (a day: the run's poses and
/// metrics still fit comfortably in memory).
const MAX_DURATION: f64 = 86_400.0;

/// Refuses a duration shorter than one step, longer than [`MAX_DURATION`] or not a number.
pub fn check_duration(seconds: f64) -> Result<()> {
    if (robot::DT..=MAX_DURATION).contains(&seconds) {
        Ok(())
    } else {
        bail!(
            "--duration: must be between {} and {MAX_DURATION} simulated seconds, got {seconds}",
            robot::DT
        )
    }
}

/// Refuses, before any work is done, output paths that could not be written.
pub fn check_outputs(
    picture: Option<&std::path::Path>,
    files: &[Option<&std::path::Path>],
) -> Result<()> {
    if let Some(p) = picture {
        crate::picture::check_output(p)?;
    }
    files
        .iter()
        .flatten()
        .try_for_each(|p| crate::worlds::check_parent(p))
}

/// The command line that reproduces this run, for picture titles.
pub fn command_line() -> String {
    let args: Vec<String> = std::env::args().skip(1).collect();
    format!("bfuse {}", args.join(" "))
}

pub fn sim(args: &SimArgs) -> Result<()> {
    let params = params(args)?;
    if args.ros1 || args.ros2 {
        return crate::ros::sim(args, params);
    }
    let duration = args.duration.unwrap_or(60.0);
    check_duration(duration)?;
    check_outputs(args.setup.output.as_deref(), &[args.poses.as_deref()])?;
    let [v, omega] = numbers::<2>("cmd", args.cmd.as_deref().unwrap_or("0.4,0"))?;
    let scene = Scene::load(&args.setup.world)?;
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
        crate::words::count(refused, "refused move")
    );
    if let Some(path) = &args.setup.output {
        let title = command_line();
        crate::picture::write_run(path, &scene.world.map, title, &sim, &poses, &readings)?;
        println!("wrote {}", path.display());
    }
    if let Some(path) = &args.poses {
        let mut csv = String::from("t,x,y,theta_deg,v,omega,stalled\n");
        for s in &poses {
            let _ = writeln!(
                csv,
                "{:.1},{:.4},{:.4},{:.3},{:.4},{:.4},{}",
                s.time,
                s.pose.x,
                s.pose.y,
                s.pose.theta.to_degrees(),
                s.command.v,
                s.command.omega,
                u8::from(s.stalled)
            );
        }
        crate::worlds::write_file(path, csv.as_bytes()).context("--poses")?;
        println!("wrote {}", path.display());
    }
    Ok(())
}

/// The robot the flags ask for (sensor noise).
fn params(args: &SimArgs) -> Result<RobotParams> {
    let mut params = RobotParams::default();
    if let Some(n) = &args.noise {
        let [c, p, deg] = numbers::<3>("noise", n)?;
        if c < 0.0 || p < 0.0 || deg < 0.0 {
            bail!("--noise: standard deviations must not be negative, got \"{n}\"");
        }
        params.noise = Noise {
            range_const: c,
            range_prop: p,
            angular: deg.to_radians(),
        };
    }
    Ok(params)
}
