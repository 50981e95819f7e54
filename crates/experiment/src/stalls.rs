//! Why judged runs stall (issue 15): what the controller was doing at a run's first refused
//! move.
//!
//! A judged run stops at its first refused move (a stall decides the verdict), so the last
//! step a [`Watched`] pilot saw is that move. From it we keep the BAC in force, whether its weights were learned for it or borrowed from a neighbouring BAC (and
//! which, how many of the active primitives that neighbour lacked: those take their mean
//! weight, SPEC §10), the fused heading against the direction of the nearest reading, and
//! the command. The class says what kind of move was refused:
//! - **into the obstacle**: the robot drove forward (v > 0) with its heading within 90° of
//!   the nearest reading — the fusion pointed at the wall;
//! - **turning on the spot**: v = 0 (the heading was 90° or more off, SPEC §5), so the
//!   turn itself swept the body's corners into the wall;
//! - **grazing**: forward, heading away from the nearest reading, yet the body clipped an
//!   obstacle (a corner of the rectangle, or an obstacle beyond the laser's 180° field).

use crate::NetworkPilot;
use behaviors::{NetworkStep, WeightsFrom};
use robot::{Percept, Pose};
use serde::{Deserialize, Serialize};
use sim::{Decision, Pilot, RobotState};

/// What kind of move was refused (see the module header).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StallClass {
    /// Forward, heading within 90° of the nearest reading.
    IntoObstacle,
    /// No forward speed: the turn was refused.
    TurningOnTheSpot,
    /// Forward, heading away from the nearest reading.
    Grazing,
}

impl StallClass {
    /// Its name in reports.
    pub fn name(self) -> &'static str {
        match self {
            StallClass::IntoObstacle => "into the obstacle",
            StallClass::TurningOnTheSpot => "turning on the spot",
            StallClass::Grazing => "grazing",
        }
    }
}

/// One stalled run at its first refused move.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StallCase {
    /// The demonstration, e.g. `left-cw`.
    pub demo: String,
    /// The subset mask.
    pub bits: u8,
    /// The judged run (0-based).
    pub run: usize,
    /// When the move was refused, simulated seconds.
    pub time_s: f64,
    /// Where the robot was.
    pub pose: Pose,
    /// The BAC in force, e.g. `ROF+AOS_L+AO_L`.
    pub bac: String,
    /// Training steps of that BAC (none: never seen in the demonstration).
    pub bac_steps: Option<u64>,
    /// The BAC whose weights were used instead of its own, if any.
    pub fallback_from: Option<String>,
    /// Hamming distance to that neighbour.
    pub fallback_distance: Option<u32>,
    /// Active primitives the neighbour lacked (they took their mean weight, SPEC §10).
    pub mean_weighted: Vec<String>,
    /// The fused heading, degrees, robot frame (0 = ahead, positive = left); zero fused
    /// vectors drive straight on and read 0.
    pub heading_deg: f64,
    /// Whether fusion gave a zero vector.
    pub zero_fused: bool,
    /// Direction of the nearest reading (laser or rear sonar), degrees, robot frame.
    pub obstacle_deg: f64,
    /// Its range, metres.
    pub obstacle_m: f64,
    /// The command: forward speed, m/s.
    pub v: f64,
    /// The command: turn rate, degrees per second.
    pub omega_deg_s: f64,
    /// The kind of refused move.
    pub class: StallClass,
}

impl StallCase {
    /// Whether the step ran on a neighbour's weights.
    pub fn fell_back(&self) -> bool {
        self.fallback_from.is_some()
    }

    /// Angle between the fused heading and the nearest reading, degrees, 0…180.
    pub fn heading_to_obstacle_deg(&self) -> f64 {
        (self.heading_deg - self.obstacle_deg + 180.0).rem_euclid(360.0) - 180.0
    }
}

/// A network pilot that keeps its last step: the state it started from, what the network did
/// and the nearest reading.
pub(crate) struct Watched {
    pub(crate) pilot: NetworkPilot,
    last: Option<(RobotState, NetworkStep, Nearest, robot::Command)>,
}

/// The nearest reading of a percept: direction (radians) and range.
#[derive(Debug, Clone, Copy)]
struct Nearest {
    angle: f64,
    range: f64,
}

fn nearest(percept: &Percept) -> Nearest {
    let readings = percept
        .front
        .readings
        .iter()
        .chain(percept.rear.iter().flat_map(|r| &r.readings))
        .filter(|r| r.range.is_finite() && r.range >= 0.0);
    readings.fold(
        Nearest {
            angle: 0.0,
            range: f64::INFINITY,
        },
        |best, r| {
            if r.range < best.range {
                Nearest {
                    angle: r.angle,
                    range: r.range,
                }
            } else {
                best
            }
        },
    )
}

impl Pilot for Watched {
    fn decide(&mut self, percept: &Percept, state: &RobotState) -> Decision {
        let (decision, step) = self.pilot.decide_step(percept, state);
        self.last = Some((*state, step, nearest(percept), decision.command));
        decision
    }
}

impl Watched {
    /// A watched pilot.
    pub(crate) fn new(pilot: NetworkPilot) -> Watched {
        Watched { pilot, last: None }
    }

    /// The stall case of the last step, for a run that stopped at a refused move: `demo`
    /// and `bits` name the controller, `run` the judged run.
    pub(crate) fn stall_case(&self, demo: &str, bits: u8, run: usize) -> Option<StallCase> {
        let (before, step, near, command) = self.last?;
        let node = &self.pilot.network.controller().nodes()[step.node];
        let bac = step.fused.bac;
        let (fallback_from, fallback_distance, mean_weighted) = match step.fused.weights_from {
            WeightsFrom::Neighbour(other) => (
                Some(other.to_string()),
                Some(other.hamming_distance(bac)),
                bac.active()
                    .difference(other.active())
                    .iter()
                    .map(|p| p.name().to_string())
                    .collect(),
            ),
            WeightsFrom::Untrained => (
                Some("nothing (untrained)".to_string()),
                None,
                bac.active().iter().map(|p| p.name().to_string()).collect(),
            ),
            WeightsFrom::Own => (None, None, Vec::new()),
        };
        let v = command.v;
        let heading = step.heading[1].atan2(step.heading[0]);
        let off = (heading - near.angle + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
            - std::f64::consts::PI;
        let class = if v <= 1e-9 {
            StallClass::TurningOnTheSpot
        } else if off.abs() < std::f64::consts::FRAC_PI_2 {
            StallClass::IntoObstacle
        } else {
            StallClass::Grazing
        };
        Some(StallCase {
            demo: demo.to_string(),
            bits,
            run,
            time_s: before.time,
            pose: before.pose,
            bac: bac.to_string(),
            bac_steps: node.get(bac).and_then(|w| w.steps),
            fallback_from,
            fallback_distance,
            mean_weighted,
            heading_deg: heading.to_degrees(),
            zero_fused: step.went_straight_on_zero(),
            obstacle_deg: near.angle.to_degrees(),
            obstacle_m: near.range,
            v,
            omega_deg_s: command.omega.to_degrees(),
            class,
        })
    }
}
