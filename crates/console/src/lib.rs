//! The terminal app of bfuse, at the edge: [`drive`] lets a person drive the simulated robot
//! from the keyboard, in real time at 10 Hz (one command per simulator step), each step
//! recorded as it goes (`bfuse teleop`); [`Bar`] shows long work's progress on stderr.
//!
//! The terminal shows a live view (ratatui): the walls round the robot, the robot, its laser
//! hits and each active primitive's heading as a 1 m arrow; beside it the time, pose,
//! command, heading and speed factor, the BAC and the 14 primitives. `--no-view` prints one
//! status line a second on stderr instead.
//!
//! Keys:
//!
//! | key | does |
//! |---|---|
//! | ← / A, → / D | steer left / right while held |
//! | ↑ / W | go: the speed factor ramps to 1 and stays there |
//! | ↓ / S / space | stop: the speed factor ramps to 0 and stays there |
//! | q, Esc, Ctrl-C | stop, save the trace and quit |
//!
//! There is no reverse: the heading map never drives backwards (v = v_max·max(0, cos φ)), so
//! a learned controller could not reproduce it. Steering while stopped turns on the spot.
//!
//! **Ramping law (SPEC §5).** A person commands in the controller's form: a desired heading
//! φ (robot frame, + = left) and a speed factor s ∈ [0, 1]; the command is
//! `HeadingMap::command(φ)` with its v scaled by s, so v falls as the turn grows
//! (v = s·v_max·cos φ, ω = k·φ). Keys only say held or not, so both are ramped:
//! - while a steering key is held, φ moves toward ±90° at 180°/s (18° a step, the full
//!   turn on the spot after 0.5 s);
//! - once it is released, φ decays back to 0 with a time constant of 0.4 s (× 0.78 a step);
//! - ↑ / ↓ move s toward 1 / 0 at 2 per second (full speed, or a stop, in 0.5 s).
//!
//! Why: bang-bang keys would give only the headings −90°, 0° and +90° to learn from; a
//! ramp makes the demonstration pass through every heading in between, as a controller's
//! fused heading does, and a tap steers a little rather than all the way.
//!
//! **Key releases.** Where the terminal reports them (the kitty keyboard protocol: kitty,
//! foot, WezTerm, Ghostty, …), a steering key is held from its press to its release.
//! Elsewhere (tmux, xterm, most terminals) only presses and auto-repeats arrive: a key
//! counts as held for 0.25 s after its last press or repeat; after a first press, φ keeps
//! its value (neither ramps nor decays) for up to 0.75 s while the keyboard's repeat delay
//! (typically 0.5–0.66 s) passes, so holding an arrow ramps φ smoothly and letting go
//! decays it.
//!
//! **Correcting a learned controller.** With a controller ([`Session::controller`]) it drives
//! and you watch; any steering key takes over (you drive, at the speed factor ↑/↓ set, full
//! speed to begin with), and a second without one hands back. Every step is recorded, the
//! takeovers marked by takeover events (`"by": "person"`), so the trace is a correction:
//! `bfuse learn demo.mcap this.mcap` learns from the steps you drove, the controller's
//! steps before them being the lead-in. The view says who drives.
//!
//! The terminal is restored on every way out (q, an error, a panic). **This crate touches
//! the terminal and nothing else**: the trace it records into is the caller's.

mod keys;
mod progress;
mod view;

pub use progress::Bar;

use behaviors::{Controller, Evaluator, PrimitiveConfig};
use experiment::teach::PersonCorrector;
use keys::{Controls, KeyboardPilot, Stop, TerminalSession};
use live::teleop::DriveKey;
use rand::Rng;
use robot::{HeadingMap, Pose};
use sim::{Simulator, StepView};
use std::io::Write;
use std::path::Path;
use trace::takeover::{HAND_BACK_S, Takeover, takeover_switch};
use trace::{RecordError, Recorder, StepRecord};
use view::{Display, Snapshot, View};

/// What a session drives in and shows.
pub struct Session<'a> {
    /// The world's geometry, for the view's walls.
    pub geometry: &'a world::Geometry,
    /// The world's name.
    pub world: &'a str,
    /// Where the trace goes, as the view names it.
    pub output: &'a Path,
    /// The live view; else a status line a second on stderr.
    pub live_view: bool,
    /// Steps after which the session stops by itself.
    pub max_steps: usize,
    /// The learned controller a person corrects, if any: it drives until they steer.
    pub controller: Option<Controller>,
}

/// How a session ended well.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ending {
    /// The person quit.
    Quit,
    /// [`Session::max_steps`] were driven.
    TimeUp,
}

/// How a session went.
#[derive(Debug)]
pub struct Outcome {
    /// How it ended, or why it stopped before its end.
    pub ended: Result<Ending, ConsoleError>,
    /// The person's takeovers, when they corrected a controller (however it ended).
    pub takeovers: Option<usize>,
}

/// Why a session stopped before its end.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ConsoleError {
    /// The terminal's modes or the live view could not be set up.
    #[error("setting up the terminal")]
    Terminal(#[source] std::io::Error),
    /// The keyboard could not be read.
    #[error("reading the keyboard")]
    Keyboard(#[source] std::io::Error),
    /// The view could not be drawn.
    #[error("drawing the view")]
    Drawing(#[source] std::io::Error),
    /// A step could not be recorded.
    #[error(transparent)]
    Record(#[from] RecordError),
}

/// Sets the terminal up, drives `sim`'s robot from `start` until the person quits or the
/// session's steps are driven, recording every step into `recorder`, and restores the
/// terminal before returning, whatever happened.
pub fn drive<W: Write>(
    session: Session,
    sim: &mut Simulator,
    start: Pose,
    rng: &mut impl Rng,
    recorder: &mut Recorder<W>,
) -> Outcome {
    let terminal = match TerminalSession::enter(session.live_view) {
        Ok(terminal) => terminal,
        Err(e) => return Outcome::failed(ConsoleError::Terminal(e)),
    };
    let mut display = match Display::new(session.live_view) {
        Ok(display) => display,
        Err(e) => return Outcome::failed(ConsoleError::Terminal(e)),
    };
    let params = sim.params().clone();
    let view = View::new(session.geometry, session.world, sim, session.output);
    let controls = Controls::default();
    let mut pilot = KeyboardPilot::new(&controls, terminal.releases_reported, &params);
    let mut learner = session.controller.map(|c| experiment::NetworkPilot {
        network: behaviors::BehaviorNetwork::new(c),
        heading_map: HeadingMap::for_limits(&params.limits),
    });
    // Correcting: the person takes over at full speed unless ↓ said otherwise.
    if learner.is_some() {
        pilot.ramp.press(DriveKey::Go, 0.0);
    }
    let mut takeover = Takeover::new("person", HAND_BACK_S);
    // Who drives, as the trace's takeover events say (None: no controller, the person).
    let mut person_drives = learner.as_ref().map(|_| false);
    let mut takeovers = 0;
    let mut evaluator = Evaluator::new(PrimitiveConfig::default());
    let mut observe = |step: &StepView| {
        recorder
            .record(&StepRecord::from(step))
            .map_err(|e| Stop::Failed(e.into()))?;
        if let Some(stop) = controls.stop.take() {
            return Err(stop);
        }
        for event in &step.decision.events {
            if let (Some(on), Some(drives)) = (takeover_switch(event), &mut person_drives) {
                *drives = on;
                takeovers += usize::from(on);
            }
        }
        let now = Snapshot {
            step,
            outputs: *evaluator.evaluate(step.percept),
            heading: controls.heading.get(),
            speed: controls.speed.get(),
            person_drives,
        };
        display
            .show(&view, &now)
            .map_err(|e| Stop::Failed(ConsoleError::Drawing(e)))
    };
    let result = match &mut learner {
        Some(learner) => {
            let mut corrected = PersonCorrector {
                learner,
                person: &mut pilot,
                takeover: &mut takeover,
            };
            sim::drive(
                sim,
                &mut corrected,
                start,
                session.max_steps,
                rng,
                &mut observe,
            )
        }
        None => sim::drive(sim, &mut pilot, start, session.max_steps, rng, &mut observe),
    };
    // The terminal is back to normal before the caller prints anything.
    drop(display);
    drop(terminal);
    Outcome {
        ended: match result {
            Ok(_) => Ok(Ending::TimeUp),
            Err(Stop::Quit) => Ok(Ending::Quit),
            Err(Stop::Failed(e)) => Err(e),
        },
        takeovers: learner.is_some().then_some(takeovers),
    }
}

impl Outcome {
    /// A session that could not start.
    fn failed(e: ConsoleError) -> Outcome {
        Outcome {
            ended: Err(e),
            takeovers: None,
        }
    }
}
