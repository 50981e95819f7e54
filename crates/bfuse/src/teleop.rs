//! `bfuse teleop`: a person drives the simulated robot from the keyboard, in real time at
//! 10 Hz, and the run is recorded as a demonstration trace (MCAP, the same recording as
//! `bfuse demo`); with `--controller`, a learned controller drives and the person corrects
//! it. Example: `bfuse teleop --world office --start south -o mine.mcap`. The session, its
//! keys and its view are crate `console`'s.
//!
//! The trace is finished on q and on errors, and it is written a chunk per second, so even a
//! killed session keeps all but its last second.

use crate::bounds::check_duration;
use crate::cli::TeleopArgs;
use crate::recording::TraceFile;
use crate::scene::LoadedWorld;
use anyhow::{Result, anyhow, bail};
use console::{ConsoleError, Ending, Session};
use sim::{RobotParams, Simulator};
use std::io::{self, IsTerminal};
use std::path::Path;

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
    let session = Session {
        geometry: &scene.geometry,
        world: &scene.world.name,
        output: &args.output,
        live_view: !args.no_view,
        max_steps: (args.max_duration / params.dt).round() as usize,
        controller,
    };
    let outcome = console::drive(session, &mut sim, start, &mut rng, file.recorder());
    if let Some(takeovers) = outcome.takeovers {
        say_takeovers(takeovers, &args.output);
    }
    let ending = outcome.ended.map_err(|e| match e {
        ConsoleError::Record(e) => anyhow::Error::new(e).context(args.output.display().to_string()),
        e => e.into(),
    });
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

/// What the person's takeovers of a controller make of the trace.
fn say_takeovers(takeovers: usize, output: &Path) {
    match takeovers {
        0 => eprintln!(
            "warning: you never took over: the trace holds only the controller's driving, which learning from it would learn back"
        ),
        n => eprintln!(
            "{} recorded: bfuse learn DEMO.mcap {} learns from the steps you drove",
            report::words::count(n, "takeover"),
            output.display()
        ),
    }
}
