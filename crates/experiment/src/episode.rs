//! One run of a controller from one start, and its metrics.
//!
//! Metrics (SPEC §10): `distance_m` travelled; `collisions` = steps whose move was refused;
//! `stalls` = episodes of consecutive refused moves; `mlw_m` / `mrw_m` = mean range of the
//! laser beams nearest +90° / −90° over all steps (every reading kept, as the paper did);
//! `mlw_filtered_m` / `mrw_filtered_m` = the same without junction openings (steps inside an
//! annotated junction region, and readings at the laser's maximum range);
//! `fallback_share` = share of steps that ran on a neighbouring BAC's weights. A mean with no
//! reading (a run too short, or with only openings) is NaN, written `null` in JSON.

use behaviors::{BehaviorNetwork, NetworkStep, StepContext};
use rand::Rng;
use robot::{HeadingMap, Percept, Pose};
use serde::Serialize;
use sim::{Decision, Pilot, Readings, RobotState, Simulator, StepView};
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

/// The laser beams nearest ±90° and the laser's range: where the wall means come from.
#[derive(Debug, Clone, Copy)]
pub(crate) struct SideBeams {
    left: usize,
    right: usize,
    max_range: f64,
}

impl SideBeams {
    pub(crate) fn new(laser_angles: &[f64], max_range: f64) -> SideBeams {
        SideBeams {
            left: nearest_beam(laser_angles, std::f64::consts::FRAC_PI_2),
            right: nearest_beam(laser_angles, -std::f64::consts::FRAC_PI_2),
            max_range,
        }
    }

    /// The beams' indices, left then right.
    pub(crate) fn indices(&self) -> [usize; 2] {
        [self.left, self.right]
    }

    /// Adds a step's side readings to `tally`, and gives them (left, right).
    pub(crate) fn tally(
        &self,
        tally: &mut Tally,
        readings: &Readings,
        in_junction: bool,
    ) -> (f64, f64) {
        let (l, r) = (readings.laser[self.left], readings.laser[self.right]);
        tally.sides(l, r, self.max_range, in_junction);
        (l, r)
    }
}

/// What a run's metrics are made of, gathered step by step.
#[derive(Debug, Default)]
pub(crate) struct Tally {
    steps: usize,
    distance: f64,
    collisions: usize,
    stalls: usize,
    left: Mean,
    right: Mean,
    left_filtered: Mean,
    right_filtered: Mean,
}

impl Tally {
    /// The side readings (±90° beams) sensed at a step's start, and whether the robot was in
    /// a junction region then (openings are left out of the filtered means).
    fn sides(&mut self, left: f64, right: f64, max_range: f64, in_junction: bool) {
        self.left.add(left);
        self.right.add(right);
        if !in_junction {
            if left < max_range {
                self.left_filtered.add(left);
            }
            if right < max_range {
                self.right_filtered.add(right);
            }
        }
    }

    /// A step's move: a refused move is a collision, and a run of them one stall.
    pub(crate) fn moved(&mut self, before: &RobotState, after: &RobotState) {
        self.steps += 1;
        if after.stalled {
            self.collisions += 1;
            self.stalls += usize::from(!before.stalled);
        }
        self.distance += (after.pose.x - before.pose.x).hypot(after.pose.y - before.pose.y);
    }

    pub(crate) fn metrics(&self, duration_s: f64) -> RunMetrics {
        RunMetrics {
            duration_s,
            steps: self.steps,
            distance_m: self.distance,
            collisions: self.collisions,
            stalls: self.stalls,
            mlw_m: self.left.value(),
            mrw_m: self.right.value(),
            mlw_filtered_m: self.left_filtered.value(),
            mrw_filtered_m: self.right_filtered.value(),
            fallback_share: 0.0,
        }
    }
}

/// Counts the steps a pilot ran on a neighbouring BAC's weights. Kept apart from [`Tally`],
/// which the judge shares: what the pilot says of its own weights is the runner's to count,
/// never the judge's (the judge never sees the controller).
#[derive(Debug, Default, Clone, Copy)]
pub(crate) struct Fallbacks {
    steps: usize,
    fallbacks: usize,
}

impl Fallbacks {
    /// One step's decision.
    pub(crate) fn add(&mut self, decision: &Decision) {
        self.steps += 1;
        self.fallbacks += usize::from(decision.used_fallback);
    }

    /// The share of the steps counted that ran on a neighbour's weights (0 with none).
    pub(crate) fn share(self) -> f64 {
        if self.steps == 0 {
            0.0
        } else {
            self.fallbacks as f64 / self.steps as f64
        }
    }
}

/// A behavior network driving through the robot's heading map.
#[derive(Debug, Clone)]
pub struct NetworkPilot {
    /// The network.
    pub network: BehaviorNetwork,
    /// Heading → command.
    pub heading_map: HeadingMap,
}

impl NetworkPilot {
    /// [`Pilot::decide`], with the network's step (BAC, fused vector, where the weights came
    /// from) for callers that look inside, such as the stall classification.
    pub fn decide_step(
        &mut self,
        percept: &Percept,
        state: &RobotState,
    ) -> (Decision, NetworkStep) {
        let context = StepContext {
            time: state.time,
            pose: Some(state.pose),
        };
        let before = self.network.node();
        let step = self.network.step(percept, &context);
        let events = match self.network.controller().nodes()[before].goal() {
            // The event names the node whose goal was met and the goal itself, so a learner
            // can rebuild the network from the trace.
            Some(goal) if step.goal_met => vec![format!(
                "{{\"time\": {}, \"goal_met\": true, \"node\": {before}, \"goal\": {}}}",
                state.time,
                goal.to_json()
            )],
            _ => Vec::new(),
        };
        let decision = Decision {
            command: self.heading_map.command_for_vector(step.heading),
            used_fallback: step.used_fallback(),
            events,
        };
        (decision, step)
    }
}

impl Pilot for NetworkPilot {
    fn decide(&mut self, percept: &Percept, state: &RobotState) -> Decision {
        self.decide_step(percept, state).0
    }
}

/// Drives `pilot` from `start` for `duration_s` simulated seconds, showing every step to
/// `observe` (a recorder, or nothing).
pub fn run_episode<E>(
    sim: &mut Simulator,
    pilot: &mut impl Pilot,
    start: Pose,
    duration_s: f64,
    annotations: Option<&Annotations>,
    rng: &mut impl Rng,
    mut observe: impl FnMut(&StepView) -> Result<(), E>,
) -> Result<Episode, E> {
    let steps = (duration_s / sim.params().dt).round().max(0.0) as usize;
    let beams = SideBeams::new(sim.laser_angles(), sim.params().laser.max_range);
    let in_junction = |p: &Pose| {
        annotations.is_some_and(|a| {
            a.junctions
                .iter()
                .any(|j| (p.x - j.centre[0]).hypot(p.y - j.centre[1]) < j.radius)
        })
    };

    let mut states = Vec::with_capacity(steps + 1);
    states.push(RobotState::at(start));
    let mut tally = Tally::default();
    let mut fallbacks = Fallbacks::default();
    let (last, last_readings) = sim::drive(sim, pilot, start, steps, rng, |step| {
        beams.tally(&mut tally, step.readings, in_junction(&step.before.pose));
        tally.moved(step.before, step.after);
        fallbacks.add(step.decision);
        states.push(*step.after);
        observe(step)
    })?;
    Ok(Episode {
        states,
        last_readings,
        metrics: RunMetrics {
            fallback_share: fallbacks.share(),
            ..tally.metrics(last.time)
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn state(x: f64, stalled: bool) -> RobotState {
        RobotState {
            stalled,
            ..RobotState::at(Pose::new(x, 0.0, 0.0))
        }
    }

    #[test]
    fn refused_moves_are_collisions_and_each_run_of_them_one_stall() {
        let mut t = Tally::default();
        // Moves, then three refused, a move, two refused.
        let track = [
            (0.0, false),
            (0.1, false),
            (0.1, true),
            (0.1, true),
            (0.1, true),
            (0.2, false),
            (0.2, true),
            (0.2, true),
        ];
        for w in track.windows(2) {
            t.moved(&state(w[0].0, w[0].1), &state(w[1].0, w[1].1));
        }
        let m = t.metrics(0.7);
        assert_eq!((m.steps, m.collisions, m.stalls), (7, 5, 2));
        assert!((m.distance_m - 0.2).abs() < 1e-12);
    }

    #[test]
    fn the_fallback_share_counts_the_pilot_s_decisions() {
        let mut f = Fallbacks::default();
        for used_fallback in [true, false, true, true] {
            f.add(&Decision {
                used_fallback,
                ..Decision::default()
            });
        }
        assert!((f.share() - 0.75).abs() < 1e-12);
        assert_eq!(Fallbacks::default().share(), 0.0);
    }

    #[test]
    fn filtered_wall_means_leave_out_openings_and_junctions() {
        let mut t = Tally::default();
        t.sides(1.0, 3.0, 8.0, false);
        t.sides(8.0, 3.0, 8.0, false); // an opening on the left
        t.sides(0.5, 0.5, 8.0, true); // inside a junction
        let m = t.metrics(0.3);
        assert!((m.mlw_m - 9.5 / 3.0).abs() < 1e-12 && (m.mrw_m - 6.5 / 3.0).abs() < 1e-12);
        assert_eq!((m.mlw_filtered_m, m.mrw_filtered_m), (1.0, 3.0));
    }

    #[test]
    fn a_run_with_no_readings_has_no_wall_means() {
        let m = Tally::default().metrics(0.0);
        assert!(m.mlw_m.is_nan() && m.mlw_filtered_m.is_nan());
        assert_eq!(m.fallback_share, 0.0);
    }
}
