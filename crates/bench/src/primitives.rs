//! `bfuse bench behaviors`: the 14 primitives, the BAC and fusion, on scans recorded in the
//! office.

use crate::clock::Stopwatch;
use crate::{BenchError, Figure, Measured, left_wall_follower};
use behaviors::{BehaviorNetwork, StepContext};
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use sim::{Readings, RobotParams, RobotState, Simulator};
use std::hint::black_box;
use world::{Geometry, World};

/// What to evaluate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PrimitivesSettings {
    /// Scans recorded, then evaluated in every pass.
    pub scans: usize,
    /// Timed passes.
    pub repeat: usize,
}

/// Records real scans (the example left-wall weights drive the robot round the office), then
/// evaluates them `repeat` times with all 14 primitives in one full BAC.
pub fn primitives(settings: &PrimitivesSettings) -> Result<Measured, BenchError> {
    let office = World::builtin("office").expect("the office is built in");
    let geometry = Geometry::new(&office.map, true);
    let percepts = recorded_percepts(&office, &geometry, settings.scans)?;
    let mut network = BehaviorNetwork::new(all_primitives_controller());
    let context = StepContext::default();
    let mut passes = Vec::with_capacity(settings.repeat);
    let mut active = 0usize;
    for _ in 0..settings.repeat {
        let t = Stopwatch::start();
        for p in &percepts {
            let step = network.step(black_box(p), &context);
            active += step.fused.bac.active().len();
            black_box(step);
        }
        passes.push(t.elapsed());
    }
    let mut measured = Measured::default();
    measured.say(
        "method: 14 primitives by angular sector (cached unit vectors), BAC, fusion by the network's one node"
            .to_string(),
    );
    measured.say(format!(
        "scans: {} recorded in the office ({} laser beams + {} rear sonars), {:.1} primitives active on average",
        percepts.len(),
        percepts[0].front.readings.len(),
        percepts[0].rear.as_ref().map_or(0, |r| r.readings.len()),
        active as f64 / (percepts.len() * settings.repeat) as f64
    ));
    measured.figure(Figure {
        label: "behaviors",
        unit: "µs per scan",
        decimals: 3,
        values: passes
            .iter()
            .map(|p| p.cpu / percepts.len() as f64 * 1e6)
            .collect(),
    });
    measured.figure(Figure::share(&passes));
    Ok(measured)
}

/// `scans` percepts of the left-wall follower driving from a random start.
fn recorded_percepts(
    office: &World,
    geometry: &Geometry,
    scans: usize,
) -> Result<Vec<robot::Percept>, BenchError> {
    let params = RobotParams::default();
    let heading_map = robot::HeadingMap::for_limits(&params.limits);
    let mut sim = Simulator::new(geometry, params);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(42);
    let mut driver = BehaviorNetwork::new(left_wall_follower());
    let random = sim::Start::Random(None);
    let annotations = office.annotations.as_ref();
    let start = sim::resolve_start(
        &random,
        geometry,
        annotations,
        |p| sim.collides(p),
        &mut rng,
    )
    .map_err(|source| BenchError::Start {
        world: office.name.clone(),
        source,
    })?;
    let mut state = RobotState::at(start);
    let mut readings = Readings::default();
    let mut percepts = Vec::with_capacity(scans);
    for _ in 0..scans {
        sim.sense(&state.pose, &mut rng, &mut readings);
        let percept = sim.percept(&readings);
        let context = StepContext {
            time: state.time,
            pose: None,
        };
        let step = driver.step(&percept, &context);
        sim.step(&mut state, heading_map.command_for_vector(step.heading));
        percepts.push(percept);
    }
    Ok(percepts)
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
