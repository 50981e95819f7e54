//! `bfuse teleop`: a person drives the simulated robot from the keyboard, in real time at
//! 10 Hz (one command per simulator step), and the run is recorded as a demonstration trace
//! (MCAP, the same recording as `bfuse demo`). Example:
//! `bfuse teleop --world office --start south -o mine.mcap`.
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
//! **Correcting a learned controller.** With `--controller FILE.json` the controller drives
//! and you watch; any steering key takes over (you drive, at the speed factor ↑/↓ set, full
//! speed to begin with), and a second without one hands back. Every step is recorded, the
//! takeovers marked by takeover events (`"by": "person"`), so the trace is a correction:
//! `bfuse learn demo.mcap this.mcap` learns from the steps you drove, the controller's
//! steps before them being the lead-in. The view says who drives.
//!
//! The terminal is restored on every way out (q, an error, a panic); the trace is finished
//! on q and on errors, and it is written a chunk per second, so even a killed session keeps
//! all but its last second.

mod keys;
mod view;

use crate::bounds::check_duration;
use crate::cli::TeleopArgs;
use crate::recording::TraceFile;
use crate::scene::LoadedWorld;
use anyhow::{Context, Result, anyhow, bail};
use behaviors::{Evaluator, PrimitiveConfig};
use experiment::teach::PersonCorrector;
use keys::{Controls, KeyboardPilot, Stop, TerminalSession};
use live::teleop::DriveKey;
use rand_xoshiro::Xoshiro256PlusPlus;
use robot::{HeadingMap, Pose};
use sim::{RobotParams, Simulator, StepView};
use std::io::{self, IsTerminal};
use trace::takeover::{HAND_BACK_S, Takeover, takeover_switch};
use view::{Display, Snapshot, View};

/// Runs `bfuse teleop`: drives until q (or `--max-duration`), then saves the trace.
pub fn teleop(args: &TeleopArgs) -> Result<()> {
    check_args(args)?;
    let controller = args
        .controller
        .as_deref()
        .map(crate::files::read_controller)
        .transpose()?;
    let scene = LoadedWorld::load(&args.world)?;
    let params = RobotParams::default();
    let mut sim = Simulator::new(&scene.geometry, params.clone());
    let (start, mut rng) = scene.place(&sim, &args.start)?;
    check_terminal(args)?;
    let mut file = TraceFile::create(&args.output, &params, &scene.world.map, start)?;
    let ending = drive_session(
        args, &scene, &mut sim, start, &mut rng, &mut file, controller,
    );
    // Finished on every way out, so a session that fails still leaves a readable trace.
    let saved = file.finish();
    let path = args.output.display();
    let steps = match (ending, saved) {
        (Ok(ending), Ok(steps)) => {
            if ending == Ending::TimeUp {
                eprintln!("stopped at --max-duration {} s", args.max_duration);
            }
            steps
        }
        (Ok(_), Err(e)) => return Err(e),
        (Err(e), Ok(steps)) => {
            return Err(e.context(format!(
                "teleop stopped after {steps} steps (saved in {path})"
            )));
        }
        (Err(e), Err(finish)) => {
            return Err(e.context(format!(
                "teleop stopped, and {path} could not be finished ({finish:#})"
            )));
        }
    };
    println!(
        "recorded {steps} steps ({:.1} s) in {path}",
        steps as f64 * params.dt
    );
    Ok(())
}

/// Refuses bad flags before any work is done.
fn check_args(args: &TeleopArgs) -> Result<()> {
    // check_duration names the flag --duration; here it is --max-duration.
    check_duration(args.max_duration)
        .map_err(|e| anyhow!(e.to_string().replacen("--duration", "--max-duration", 1)))?;
    crate::files::check_parent(&args.output)
}

/// Refuses to start without a terminal to read keys from (and to draw on).
fn check_terminal(args: &TeleopArgs) -> Result<()> {
    if !io::stdin().is_terminal() {
        bail!("bfuse teleop needs a terminal to read keys from (run it in a terminal, or in tmux)");
    }
    if !args.no_view && !io::stdout().is_terminal() {
        bail!(
            "bfuse teleop: the live view needs stdout to be a terminal; add --no-view to drive with a status line on stderr"
        );
    }
    Ok(())
}

/// How a session ended well.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Ending {
    /// The person quit.
    Quit,
    /// `--max-duration` was reached.
    TimeUp,
}

/// Sets the terminal up, drives until the person quits, and restores the terminal before
/// returning, whatever happened.
fn drive_session(
    args: &TeleopArgs,
    scene: &LoadedWorld,
    sim: &mut Simulator,
    start: Pose,
    rng: &mut Xoshiro256PlusPlus,
    file: &mut TraceFile,
    controller: Option<behaviors::Controller>,
) -> Result<Ending> {
    let session = TerminalSession::enter(!args.no_view).context("setting up the terminal")?;
    let mut display = Display::new(!args.no_view).context("setting up the terminal")?;
    let params = sim.params().clone();
    let view = View::new(scene, sim, &args.output);
    let controls = Controls::default();
    let mut pilot = KeyboardPilot::new(&controls, session.releases_reported, &params);
    let mut learner = controller.map(|c| experiment::NetworkPilot {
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
    let steps = (args.max_duration / params.dt).round() as usize;
    let mut observe = |step: &StepView| {
        file.record(step).map_err(Stop::Failed)?;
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
            .map_err(|e| Stop::Failed(anyhow::Error::new(e).context("drawing the view")))
    };
    let result = match &mut learner {
        Some(learner) => {
            let mut corrected = PersonCorrector {
                learner,
                person: &mut pilot,
                takeover: &mut takeover,
            };
            sim::drive(sim, &mut corrected, start, steps, rng, &mut observe)
        }
        None => sim::drive(sim, &mut pilot, start, steps, rng, &mut observe),
    };
    // The terminal is back to normal before the caller prints anything.
    drop(display);
    drop(session);
    if learner.is_some() {
        match takeovers {
            0 => eprintln!(
                "warning: you never took over: the trace holds only the controller's driving, which learning from it would learn back"
            ),
            n => eprintln!(
                "{} recorded: bfuse learn DEMO.mcap {} learns from the steps you drove",
                report::words::count(n, "takeover"),
                args.output.display()
            ),
        }
    }
    match result {
        Ok(_) => Ok(Ending::TimeUp),
        Err(Stop::Quit) => Ok(Ending::Quit),
        Err(Stop::Failed(e)) => Err(e),
    }
}
