//! The closed loop: sense, let a pilot decide, move — one function for every pilot (a
//! behavior network, the scripted teacher, a person at the keyboard), so a demonstration
//! and a learned controller's run are stepped in exactly the same way.

use crate::{Readings, RobotState, Simulator};
use rand::Rng;
use robot::{Command, Percept, Pose};

/// A pilot's choice for one step.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Decision {
    /// The command (the simulator clamps it to the robot's limits).
    pub command: Command,
    /// Whether a controller ran on a neighbouring BAC's weights (SPEC §4).
    pub used_fallback: bool,
    /// Goal events of this step, as JSON objects (recorded on `/bfuse/events`).
    pub events: Vec<String>,
}

/// Anything that drives the robot.
pub trait Pilot {
    /// The command for the step that starts in `state` with `percept` sensed.
    fn decide(&mut self, percept: &Percept, state: &RobotState) -> Decision;
}

/// One step, as an observer sees it.
#[derive(Debug, Clone, Copy)]
pub struct StepView<'a> {
    /// The state the step started from (its pose is where the readings were taken).
    pub before: &'a RobotState,
    /// The readings at that pose.
    pub readings: &'a Readings,
    /// The percept built from them.
    pub percept: &'a Percept,
    /// What the pilot decided.
    pub decision: &'a Decision,
    /// The state after the move (or the refused move).
    pub after: &'a RobotState,
}

/// Drives `pilot` from `start` for `steps` steps, showing each step to `observe` (which may
/// stop the run with an error, e.g. when a recording cannot be written). Returns the last
/// state and the last readings.
pub fn drive<E>(
    sim: &mut Simulator,
    pilot: &mut impl Pilot,
    start: Pose,
    steps: usize,
    rng: &mut impl Rng,
    mut observe: impl FnMut(&StepView) -> Result<(), E>,
) -> Result<(RobotState, Readings), E> {
    let mut state = RobotState::at(start);
    let mut readings = Readings::default();
    for _ in 0..steps {
        step_pilot(sim, pilot, &mut state, &mut readings, rng, &mut observe)?;
    }
    Ok((state, readings))
}

/// One step of the loop of [`drive`] from `state` (advanced in place; `readings` is reused),
/// for callers that step at their own pace (a live session). Returns what `observe` returns.
pub fn step_pilot<T>(
    sim: &mut Simulator,
    pilot: &mut impl Pilot,
    state: &mut RobotState,
    readings: &mut Readings,
    rng: &mut impl Rng,
    observe: impl FnOnce(&StepView) -> T,
) -> T {
    sim.sense(&state.pose, rng, readings);
    let percept = sim.percept(readings);
    let decision = pilot.decide(&percept, state);
    let before = *state;
    sim.step(state, decision.command);
    observe(&StepView {
        before: &before,
        readings,
        percept: &percept,
        decision: &decision,
        after: state,
    })
}
