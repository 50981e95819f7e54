//! `bfuse bench step`: the simulator's closed-loop step, driven by the example left-wall
//! follower.

use crate::clock::Stopwatch;
use crate::{BenchError, Figure, Measured, RAY_METHOD, left_wall_follower};
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use sim::{Readings, RobotParams, RobotState, Simulator};
use world::{Geometry, World};

/// What to drive.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepSettings {
    /// Steps per pass.
    pub steps: usize,
    /// Leave the sonar ring out.
    pub no_sonar: bool,
    /// The seed of the starts and the sensor noise.
    pub seed: u64,
    /// Timed passes.
    pub repeat: usize,
}

/// Steps between restarts from a fresh random pose (a minute).
const RUN_STEPS: usize = 600;

/// Drives `steps` closed-loop steps `repeat` times: the same runs (same starts, same noise)
/// in every pass, so passes differ only in time.
pub fn step(
    world: &World,
    geometry: &Geometry,
    settings: &StepSettings,
) -> Result<Measured, BenchError> {
    let params = RobotParams {
        sonar: if settings.no_sonar {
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
    let mut sim = Simulator::new(geometry, params);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(settings.seed);
    // Start poses drawn ahead of timing.
    let starts: Vec<_> = (0..settings.steps.div_ceil(RUN_STEPS))
        .map(|_| {
            let random = sim::Start::Random(None);
            let annotations = world.annotations.as_ref();
            sim::resolve_start(
                &random,
                geometry,
                annotations,
                |p| sim.collides(p),
                &mut rng,
            )
        })
        .collect::<Result<_, _>>()
        .map_err(|source| BenchError::Start {
            world: world.name.clone(),
            source,
        })?;
    // A timed step is the closed loop a peer's step runs: sensing, the percept, the
    // primitives and their fusion, the heading map, and the move with its collision test.
    let mut readings = Readings::default();
    let (mut refused, mut distance) = (0usize, 0.0);
    let mut passes = Vec::new();
    for _ in 0..settings.repeat {
        let mut driver = behaviors::BehaviorNetwork::new(left_wall_follower());
        let mut rng = rng.clone();
        let mut state = RobotState::at(starts[0]);
        (refused, distance) = (0, 0.0);
        let pass = Stopwatch::start();
        for i in 0..settings.steps {
            if i % RUN_STEPS == 0 {
                state = RobotState::at(starts[i / RUN_STEPS]);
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
    let mut measured = Measured::default();
    measured.say(format!(
        "method: {RAY_METHOD}; footprint test on the same grid"
    ));
    measured.say(format!(
        "world: {}, {} laser beams, {sonars}, {} steps driven by examples/left-wall.json ({:.0} m, {} refused moves)",
        world.name,
        readings.laser.len(),
        settings.steps,
        distance,
        refused
    ));
    measured.say(format!(
        "precomputed: {:.1} MiB",
        geometry.table_bytes() as f64 / 1048576.0
    ));
    measured.figure(Figure {
        label: "closed-loop step (sense, percept, primitives, fusion, move)",
        unit: "steps/s",
        decimals: 0,
        values: passes
            .iter()
            .map(|p| settings.steps as f64 / p.cpu)
            .collect(),
    });
    measured.figure(Figure::share(&passes));
    Ok(measured)
}
