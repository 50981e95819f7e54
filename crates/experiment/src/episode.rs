//! One run of a controller from one start, and its metrics.
//!
//! Metrics (SPEC §10): `distance_m` travelled; `collisions` = steps whose move was refused;
//! `stalls` = episodes of consecutive refused moves; `mlw_m` / `mrw_m` = mean range of the
//! laser beams nearest +90° / −90° over all steps (every reading kept, as the paper did);
//! `mlw_filtered_m` / `mrw_filtered_m` = the same without junction openings (steps inside an
//! annotated junction region, and readings at the laser's maximum range);
//! `fallback_share` = share of steps that ran on a neighbouring BAC's weights.

use behaviors::{BehaviorNetwork, StepContext};
use rand::Rng;
use robot::{HeadingMap, Pose};
use serde::Serialize;
use sim::{Readings, RobotState, Simulator};
use world::Annotations;

/// What a run did, in numbers.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RunMetrics {
    /// Simulated time, seconds.
    pub duration_s: f64,
    /// Control steps.
    pub steps: usize,
    /// Path length, metres.
    pub distance_m: f64,
    /// Steps whose move was refused.
    pub collisions: usize,
    /// Episodes of consecutive refused moves.
    pub stalls: usize,
    /// Mean left wall distance (+90° beam), metres, every reading kept.
    pub mlw_m: f64,
    /// Mean right wall distance (−90° beam), metres, every reading kept.
    pub mrw_m: f64,
    /// Mean left wall distance without junction openings, metres.
    pub mlw_filtered_m: f64,
    /// Mean right wall distance without junction openings, metres.
    pub mrw_filtered_m: f64,
    /// Share of steps that ran on a neighbouring BAC's weights.
    pub fallback_share: f64,
}

/// A finished run.
#[derive(Debug, Clone)]
pub struct Episode {
    /// The robot's state after every step, the start first.
    pub states: Vec<RobotState>,
    /// The sensor readings at the last step.
    pub last_readings: Readings,
    /// Its metrics.
    pub metrics: RunMetrics,
}

/// Running mean that can leave readings out.
#[derive(Debug, Default, Clone, Copy)]
struct Mean {
    sum: f64,
    count: usize,
}

impl Mean {
    fn add(&mut self, x: f64) {
        self.sum += x;
        self.count += 1;
    }

    fn value(self) -> f64 {
        if self.count == 0 {
            f64::NAN
        } else {
            self.sum / self.count as f64
        }
    }
}

/// Index of the beam whose angle is nearest `target` (radians).
fn nearest_beam(angles: &[f64], target: f64) -> usize {
    angles
        .iter()
        .enumerate()
        .min_by(|a, b| (a.1 - target).abs().total_cmp(&(b.1 - target).abs()))
        .map_or(0, |(i, _)| i)
}

/// Drives `network` from `start` for `duration_s` simulated seconds.
pub fn run_episode(
    sim: &mut Simulator,
    network: &mut BehaviorNetwork,
    heading_map: &HeadingMap,
    start: Pose,
    duration_s: f64,
    annotations: Option<&Annotations>,
    rng: &mut impl Rng,
) -> Episode {
    let steps = (duration_s / sim.params().dt).round().max(0.0) as usize;
    let left = nearest_beam(sim.laser_angles(), std::f64::consts::FRAC_PI_2);
    let right = nearest_beam(sim.laser_angles(), -std::f64::consts::FRAC_PI_2);
    let max_range = sim.params().laser.max_range;
    let in_junction = |p: &Pose| {
        annotations.is_some_and(|a| {
            a.junctions
                .iter()
                .any(|j| (p.x - j.centre[0]).hypot(p.y - j.centre[1]) < j.radius)
        })
    };

    network.reset();
    let mut state = RobotState::at(start);
    let mut states = Vec::with_capacity(steps + 1);
    states.push(state);
    let mut readings = Readings::default();
    let [mut mlw, mut mrw, mut mlw_f, mut mrw_f] = [Mean::default(); 4];
    let (mut distance, mut collisions, mut stalls, mut fallbacks) = (0.0, 0, 0, 0);
    for _ in 0..steps {
        sim.sense(&state.pose, rng, &mut readings);
        let (l, r) = (readings.laser[left], readings.laser[right]);
        mlw.add(l);
        mrw.add(r);
        if !in_junction(&state.pose) {
            if l < max_range {
                mlw_f.add(l);
            }
            if r < max_range {
                mrw_f.add(r);
            }
        }
        let percept = sim.percept(&readings);
        let context = StepContext {
            time: state.time,
            pose: Some(state.pose),
        };
        let step = network.step(&percept, &context);
        fallbacks += usize::from(step.used_fallback());
        let before = state;
        if !sim.step(&mut state, heading_map.command_for_vector(step.heading)) {
            collisions += 1;
            stalls += usize::from(!before.stalled);
        }
        distance += (state.pose.x - before.pose.x).hypot(state.pose.y - before.pose.y);
        states.push(state);
    }
    let metrics = RunMetrics {
        duration_s: state.time,
        steps,
        distance_m: distance,
        collisions,
        stalls,
        mlw_m: mlw.value(),
        mrw_m: mrw.value(),
        mlw_filtered_m: mlw_f.value(),
        mrw_filtered_m: mrw_f.value(),
        fallback_share: if steps == 0 {
            0.0
        } else {
            fallbacks as f64 / steps as f64
        },
    };
    Episode {
        states,
        last_readings: readings,
        metrics,
    }
}
