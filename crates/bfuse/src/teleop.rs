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

use crate::cli::WorldArgs;
use crate::recording::TraceFile;
use crate::simulate::{Scene, check_duration};
use anyhow::{Context, Result, anyhow, bail};
use behaviors::{Evaluator, Outputs, Primitive, PrimitiveConfig, PrimitiveSet, PrimitiveType};
use experiment::teach::{Corrected, PersonPilot};
use live::teleop::{DriveKey, KeyRamp, TURN_LIMIT, ramped_command};
use rand_xoshiro::Xoshiro256PlusPlus;
use ratatui::Terminal;
use ratatui::backend::CrosstermBackend;
use ratatui::crossterm::event::{
    self, Event, KeyCode, KeyEvent, KeyEventKind, KeyModifiers, KeyboardEnhancementFlags,
    PopKeyboardEnhancementFlags, PushKeyboardEnhancementFlags,
};
use ratatui::crossterm::{cursor, execute, terminal};
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::{Color, Modifier, Style};
use ratatui::symbols::Marker;
use ratatui::text::{Line, Span};
use ratatui::widgets::canvas::{Canvas, Line as Segment, Points};
use ratatui::widgets::{Block, Paragraph, Wrap};
use robot::{Body, HeadingMap, Percept, Pose};
use sim::{Decision, Pilot, RobotParams, RobotState, Simulator, StepView};
use std::cell::Cell;
use std::f64::consts::PI;
use std::io::{self, IsTerminal, Stdout, Write};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};
use trace::takeover::{HAND_BACK_S, Takeover, takeover_switch};

/// Drive the simulated robot from the keyboard in real time and record the demonstration.
///
/// ←/→ or A/D steer while held, ↑/W go, ↓/S stop, q saves and quits. Key presses are ramped
/// into analog commands (never bang-bang), in the controller's form: v falls as the turn
/// grows. Example: bfuse teleop --world office --start south -o mine.mcap
#[derive(Debug, clap::Args)]
pub struct TeleopArgs {
    /// The world to drive in.
    #[command(flatten)]
    pub world: WorldArgs,
    #[command(flatten)]
    pub start: crate::cli::StartArgs,
    /// The demonstration trace to write (MCAP; `bfuse trace info FILE` reads it).
    #[arg(short, long, value_name = "FILE.mcap")]
    pub output: PathBuf,
    /// Stop and save after this many seconds (real time, which is simulated time here);
    /// at most 86400.
    #[arg(long, default_value_t = 1800.0, value_name = "SECONDS")]
    pub max_duration: f64,
    /// No live view: one status line a second on stderr (keys are read all the same).
    #[arg(long)]
    pub no_view: bool,
    /// Correct this learned controller (bfuse-controller/1): it drives, a steering key takes
    /// over, a second without one hands back; the takeovers are marked in the trace.
    #[arg(long, value_name = "FILE.json")]
    pub controller: Option<PathBuf>,
}

/// Runs `bfuse teleop`: drives until q (or `--max-duration`), then saves the trace.
pub fn teleop(args: &TeleopArgs) -> Result<()> {
    check_args(args)?;
    let controller = args
        .controller
        .as_deref()
        .map(crate::controllers::load)
        .transpose()?;
    let scene = Scene::load(&args.world)?;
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
    crate::worlds::check_parent(&args.output)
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

/// Why the closed loop stops early: a quit is a success, a failure is not.
enum Stop {
    /// The person pressed q (or Esc, or Ctrl-C).
    Quit,
    /// Recording, drawing or reading the keyboard failed.
    Failed(anyhow::Error),
}

/// Sets the terminal up, drives until the person quits, and restores the terminal before
/// returning, whatever happened.
fn drive_session(
    args: &TeleopArgs,
    scene: &Scene,
    sim: &mut Simulator,
    start: Pose,
    rng: &mut Xoshiro256PlusPlus,
    file: &mut TraceFile,
    controller: Option<behaviors::Controller>,
) -> Result<Ending> {
    let session = TerminalSession::enter(!args.no_view).context("setting up the terminal")?;
    let mut display = if args.no_view {
        Display::Status
    } else {
        let backend = CrosstermBackend::new(io::stdout());
        Display::Live(Terminal::new(backend).context("setting up the terminal")?)
    };
    let params = sim.params().clone();
    let view = View {
        geometry: &scene.geometry,
        world: &scene.world.name,
        output: &args.output,
        body: params.body,
        laser_offset: params.laser.offset,
        laser_angles: sim.laser_angles().to_vec(),
        laser_max_range: params.laser.max_range,
        steps_per_second: (1.0 / params.dt).round().max(1.0) as u64,
    };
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
            let mut corrected = Corrected {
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
                crate::words::count(n, "takeover"),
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

// ---------------------------------------------------------------------------------------
// The person at the keyboard, as a pilot of the closed loop.

/// What the keyboard pilot hands the observer between steps.
#[derive(Default)]
struct Controls {
    heading: Cell<f64>,
    speed: Cell<f64>,
    /// Set when the person quits or the keyboard cannot be read.
    stop: Cell<Option<Stop>>,
}

/// Each decision waits for the next real-time tick, reading keys meanwhile.
struct KeyboardPilot<'c> {
    controls: &'c Controls,
    ramp: KeyRamp,
    heading_map: HeadingMap,
    dt: f64,
    tick: Duration,
    clock: Instant,
    next_tick: Instant,
}

impl<'c> KeyboardPilot<'c> {
    fn new(controls: &'c Controls, releases_reported: bool, params: &RobotParams) -> Self {
        let tick = Duration::from_secs_f64(params.dt);
        let clock = Instant::now();
        KeyboardPilot {
            controls,
            ramp: KeyRamp::new(releases_reported),
            heading_map: HeadingMap::for_limits(&params.limits),
            dt: params.dt,
            tick,
            clock,
            next_tick: clock + tick,
        }
    }

    /// Seconds since the session began.
    fn seconds(&self) -> f64 {
        self.clock.elapsed().as_secs_f64()
    }

    /// Handles key events until the next tick; true when the person quits.
    fn read_keys_until_tick(&mut self) -> io::Result<bool> {
        loop {
            let now = Instant::now();
            if now >= self.next_tick {
                break;
            }
            if event::poll(self.next_tick - now)? && self.handle(event::read()?) {
                return Ok(true);
            }
        }
        // After a hold-up longer than a tick (a stalled terminal), restart the schedule
        // rather than run the missed steps in a burst.
        let now = Instant::now();
        self.next_tick += self.tick;
        if self.next_tick < now {
            self.next_tick = now + self.tick;
        }
        Ok(false)
    }

    /// Applies one terminal event; true when it asks to quit.
    fn handle(&mut self, event: Event) -> bool {
        let Event::Key(key) = event else {
            return false;
        };
        if key.kind == KeyEventKind::Press && is_quit(&key) {
            return true;
        }
        if let Some(drive) = drive_key(key.code) {
            match key.kind {
                KeyEventKind::Release => self.ramp.release(drive),
                KeyEventKind::Press | KeyEventKind::Repeat => {
                    let now = self.seconds();
                    self.ramp.press(drive, now);
                }
            }
        }
        false
    }
}

impl Pilot for KeyboardPilot<'_> {
    fn decide(&mut self, _percept: &Percept, _state: &RobotState) -> Decision {
        match self.read_keys_until_tick() {
            Ok(false) => {}
            Ok(true) => self.controls.stop.set(Some(Stop::Quit)),
            Err(e) => {
                let error = anyhow::Error::new(e).context("reading the keyboard");
                self.controls.stop.set(Some(Stop::Failed(error)));
            }
        }
        let (heading, speed) = self.ramp.step(self.seconds(), self.dt);
        self.controls.heading.set(heading);
        self.controls.speed.set(speed);
        Decision {
            command: ramped_command(&self.heading_map, heading, speed),
            ..Decision::default()
        }
    }
}

impl PersonPilot for KeyboardPilot<'_> {
    fn input(&self) -> bool {
        self.ramp.steering()
    }
}

/// q, Esc, or Ctrl-C (raw mode turns Ctrl-C into a key instead of SIGINT).
fn is_quit(key: &KeyEvent) -> bool {
    match key.code {
        KeyCode::Esc => true,
        KeyCode::Char(c) if key.modifiers.contains(KeyModifiers::CONTROL) => {
            c.eq_ignore_ascii_case(&'c')
        }
        KeyCode::Char(c) => c.eq_ignore_ascii_case(&'q'),
        _ => false,
    }
}

/// The drive key a key code stands for, if any.
fn drive_key(code: KeyCode) -> Option<DriveKey> {
    match code {
        KeyCode::Left => Some(DriveKey::Left),
        KeyCode::Right => Some(DriveKey::Right),
        KeyCode::Up => Some(DriveKey::Go),
        KeyCode::Down => Some(DriveKey::Stop),
        KeyCode::Char(c) => match c.to_ascii_lowercase() {
            'a' => Some(DriveKey::Left),
            'd' => Some(DriveKey::Right),
            'w' => Some(DriveKey::Go),
            's' | ' ' => Some(DriveKey::Stop),
            _ => None,
        },
        _ => None,
    }
}

// ---------------------------------------------------------------------------------------
// The terminal: raw mode, the alternate screen, key release reports; always restored.

/// Which terminal modes are on; process-wide, because a panic hook must undo them too, and
/// each is undone once however many ways out are taken.
static RAW_MODE: AtomicBool = AtomicBool::new(false);
static ALTERNATE_SCREEN: AtomicBool = AtomicBool::new(false);
static KEYBOARD_FLAGS: AtomicBool = AtomicBool::new(false);

/// Undoes every mode teleop turned on (errors are ignored: this is the way out).
fn restore_terminal() {
    let mut out = io::stdout();
    if KEYBOARD_FLAGS.swap(false, Ordering::SeqCst) {
        let _ = execute!(out, PopKeyboardEnhancementFlags);
    }
    if ALTERNATE_SCREEN.swap(false, Ordering::SeqCst) {
        let _ = execute!(out, terminal::LeaveAlternateScreen, cursor::Show);
    }
    if RAW_MODE.swap(false, Ordering::SeqCst) {
        let _ = terminal::disable_raw_mode();
    }
}

type PanicHook = dyn Fn(&std::panic::PanicHookInfo<'_>) + Sync + Send + 'static;

/// The terminal in teleop's modes; dropping it restores the terminal and the panic hook.
struct TerminalSession {
    /// Whether key releases are reported (the kitty keyboard protocol is on).
    releases_reported: bool,
    previous_hook: Option<Arc<PanicHook>>,
}

impl TerminalSession {
    /// Raw mode (keys one by one, no echo), key releases where the terminal can report them,
    /// and, for the live view, the alternate screen without a cursor.
    fn enter(view: bool) -> io::Result<TerminalSession> {
        terminal::enable_raw_mode()?;
        RAW_MODE.store(true, Ordering::SeqCst);
        let mut session = TerminalSession {
            releases_reported: false,
            previous_hook: None,
        };
        session.install_panic_hook();
        let mut out = io::stdout();
        if terminal::supports_keyboard_enhancement().unwrap_or(false) {
            // Text keys (WASD) report releases only when all keys come as escape codes.
            let flags = KeyboardEnhancementFlags::DISAMBIGUATE_ESCAPE_CODES
                | KeyboardEnhancementFlags::REPORT_EVENT_TYPES
                | KeyboardEnhancementFlags::REPORT_ALL_KEYS_AS_ESCAPE_CODES;
            execute!(out, PushKeyboardEnhancementFlags(flags))?;
            KEYBOARD_FLAGS.store(true, Ordering::SeqCst);
            session.releases_reported = true;
        }
        if view {
            ALTERNATE_SCREEN.store(true, Ordering::SeqCst);
            execute!(out, terminal::EnterAlternateScreen, cursor::Hide)?;
        }
        Ok(session)
    }

    /// A panic restores the terminal first, so its message lands on a usable screen.
    fn install_panic_hook(&mut self) {
        let previous: Arc<PanicHook> = Arc::from(std::panic::take_hook());
        self.previous_hook = Some(Arc::clone(&previous));
        std::panic::set_hook(Box::new(move |info| {
            restore_terminal();
            previous(info);
        }));
    }
}

impl Drop for TerminalSession {
    fn drop(&mut self) {
        restore_terminal();
        // The hook cannot be changed while panicking (that would abort).
        if !std::thread::panicking()
            && let Some(previous) = self.previous_hook.take()
        {
            drop(std::panic::take_hook());
            std::panic::set_hook(Box::new(move |info| previous(info)));
        }
    }
}

// ---------------------------------------------------------------------------------------
// The view.

/// Side of the square round the robot that the map pane shows at least, metres.
const VIEW_SPAN: f64 = 16.0;
/// Length of a primitive's arrow, metres.
const ARROW_LENGTH: f64 = 1.0;
/// Length of an arrow's head strokes, metres.
const ARROW_HEAD: f64 = 0.25;
/// Width of the information pane, columns.
const INFO_WIDTH: u16 = 46;
/// The key help, in two lines that fit the information pane.
const KEY_HELP: [&str; 2] = ["←/→ or A/D turn, ↑/W go,", "↓/S stop, q save and quit"];

const WALL_COLOUR: Color = Color::Gray;
const WALL_INSIDE_COLOUR: Color = Color::DarkGray;
const LASER_COLOUR: Color = Color::LightRed;
const ROBOT_COLOUR: Color = Color::White;

/// The colour of a primitive's arrow and list entry (both versions of a type share one).
fn primitive_colour(primitive: Primitive) -> Color {
    match primitive.kind() {
        PrimitiveType::Rof => Color::Yellow,
        PrimitiveType::Ror => Color::LightYellow,
        PrimitiveType::Aos => Color::Green,
        PrimitiveType::Ao => Color::Cyan,
        PrimitiveType::Rot => Color::LightGreen,
        PrimitiveType::Ront => Color::Magenta,
        PrimitiveType::Ron => Color::LightBlue,
        PrimitiveType::Aon => Color::LightMagenta,
    }
}

/// Where the frames go.
enum Display {
    /// The live view, redrawn every step.
    Live(Terminal<CrosstermBackend<Stdout>>),
    /// One status line a second on stderr.
    Status,
}

impl Display {
    fn show(&mut self, view: &View, now: &Snapshot) -> io::Result<()> {
        match self {
            Display::Live(terminal) => terminal.draw(|frame| view.draw(frame, now)).map(drop),
            Display::Status => {
                if now.step.after.steps.is_multiple_of(view.steps_per_second) {
                    let mut err = io::stderr();
                    // Raw mode: a line feed does not return the carriage.
                    write!(err, "{}\r\n", view.status_line(now))?;
                    err.flush()?;
                }
                Ok(())
            }
        }
    }
}

/// What the view shows that stays the same all session.
struct View<'a> {
    geometry: &'a world::Geometry,
    world: &'a str,
    output: &'a Path,
    body: Body,
    laser_offset: [f64; 2],
    laser_angles: Vec<f64>,
    laser_max_range: f64,
    steps_per_second: u64,
}

/// One step as the view shows it: where the readings were taken, what they made the
/// primitives say and what the person commanded there.
struct Snapshot<'s> {
    step: &'s StepView<'s>,
    outputs: Outputs,
    heading: f64,
    speed: f64,
    /// While correcting a controller: whether the person drives (`None`: no controller).
    person_drives: Option<bool>,
}

impl Snapshot<'_> {
    /// Who drives, in words, while correcting a controller.
    fn driver(&self) -> Option<&'static str> {
        self.person_drives.map(|person| {
            if person {
                "you (let go to hand back)"
            } else {
                "learned controller (steer to take over)"
            }
        })
    }

    fn pose(&self) -> Pose {
        self.step.before.pose
    }

    fn bac(&self) -> String {
        self.outputs.bac(PrimitiveSet::ALL).to_string()
    }
}

impl View<'_> {
    fn draw(&self, frame: &mut ratatui::Frame, now: &Snapshot) {
        let [map, info] = Layout::horizontal([Constraint::Min(10), Constraint::Length(INFO_WIDTH)])
            .areas(frame.area());
        self.draw_map(frame, map, now);
        frame.render_widget(self.info(now, info.width), info);
    }

    /// The map pane: walls, laser hits, primitive arrows and the robot, north up, with
    /// square braille dots centred on the robot.
    fn draw_map(&self, frame: &mut ratatui::Frame, area: Rect, now: &Snapshot) {
        let block = Block::bordered().title(format!(" {} ", self.world));
        let inner = block.inner(area);
        // Braille: 2 × 4 dots a cell; a cell is about twice as tall as wide, so dots are square.
        let (cols, rows) = (usize::from(inner.width) * 2, usize::from(inner.height) * 4);
        if cols < 2 || rows < 2 {
            frame.render_widget(block, area);
            return;
        }
        let pose = now.pose();
        let grid = DotGrid::around(pose, VIEW_SPAN, cols, rows);
        let walls = grid.walls(self.geometry);
        let laser = self.laser_hits(now);
        let arrows = primitive_arrows(pose, &now.outputs);
        let robot = robot_outline(pose, self.body);
        let canvas = Canvas::default()
            .block(block)
            .marker(Marker::Braille)
            .x_bounds(grid.x_bounds())
            .y_bounds(grid.y_bounds())
            .paint(|ctx| {
                ctx.draw(&Points::new(&walls.inside, WALL_INSIDE_COLOUR));
                ctx.draw(&Points::new(&walls.faces, WALL_COLOUR));
                ctx.draw(&Points::new(&laser, LASER_COLOUR));
                // A layer of its own, so the robot and arrows stay readable over walls.
                ctx.layer();
                for segment in arrows.iter().chain(&robot) {
                    ctx.draw(segment);
                }
            });
        frame.render_widget(canvas, area);
    }

    /// World points where laser beams hit something (beams at maximum range hit nothing).
    fn laser_hits(&self, now: &Snapshot) -> Vec<(f64, f64)> {
        let pose = now.pose();
        let [ox, oy] = pose.transform(self.laser_offset);
        self.laser_angles
            .iter()
            .zip(&now.step.readings.laser)
            .filter(|&(_, &range)| range < self.laser_max_range)
            .map(|(angle, range)| {
                let (s, c) = (pose.theta + angle).sin_cos();
                (ox + range * c, oy + range * s)
            })
            .collect()
    }

    /// The information pane.
    fn info(&self, now: &Snapshot, width: u16) -> Paragraph<'static> {
        let step = now.step;
        let pose = now.pose();
        let command = step.decision.command;
        let mut lines = vec![
            field("time", format!("{:.1} s", step.before.time)),
            field("driving", now.driver().unwrap_or("you").to_string()),
            field(
                "pose",
                format!(
                    "{:.2}, {:.2} m  {:.1}°",
                    pose.x,
                    pose.y,
                    pose.theta.to_degrees()
                ),
            ),
            field(
                "command",
                format!(
                    "v {:.2} m/s  ω {:+.1}°/s",
                    command.v,
                    command.omega.to_degrees() + 0.0
                ),
            ),
            field(
                "heading φ",
                format!(
                    "{:+.1}°  {}",
                    now.heading.to_degrees() + 0.0,
                    heading_bar(now.heading)
                ),
            ),
            field(
                "speed",
                format!("×{:.2}  {}", now.speed, speed_bar(now.speed)),
            ),
        ];
        if step.after.stalled {
            lines.push(Line::styled(
                "  bumped: the move was refused",
                Style::new().fg(Color::LightRed),
            ));
        }
        lines.push(Line::default());
        lines.push(heading_line("BAC (active primitives)"));
        let key_width = usize::from(width.saturating_sub(6)).max(10);
        for part in wrap_key(&now.bac(), key_width) {
            lines.push(Line::raw(format!("  {part}")));
        }
        lines.push(Line::default());
        lines.push(heading_line("primitives  ● active ○ inactive · no data"));
        lines.extend(Primitive::ALL.chunks(2).map(|pair| {
            let mut spans = vec![Span::raw("  ")];
            spans.extend(pair.iter().map(|&p| primitive_entry(p, &now.outputs)));
            Line::from(spans)
        }));
        lines.push(Line::default());
        lines.push(field("recorded", format!("{} steps", step.after.steps)));
        lines.push(field("output", self.output.display().to_string()));
        lines.push(Line::default());
        lines.push(heading_line("keys"));
        lines.extend(KEY_HELP.iter().map(|help| Line::raw(format!("  {help}"))));
        Paragraph::new(lines)
            .block(Block::bordered().title(" bfuse teleop "))
            .wrap(Wrap { trim: false })
    }

    /// The `--no-view` line.
    fn status_line(&self, now: &Snapshot) -> String {
        let pose = now.pose();
        let command = now.step.decision.command;
        let driver = now
            .driver()
            .map_or(String::new(), |d| format!("  driving: {d}"));
        format!(
            "{:7.1} s  ({:.2}, {:.2}, {:.0}°)  v {:.2} m/s  ω {:+.0}°/s  φ {:+.0}°  speed {:.2}  BAC {}  {} steps → {}{driver}",
            now.step.before.time,
            pose.x,
            pose.y,
            pose.theta.to_degrees(),
            command.v,
            command.omega.to_degrees() + 0.0,
            now.heading.to_degrees() + 0.0,
            now.speed,
            now.bac(),
            now.step.after.steps,
            self.output.display()
        )
    }
}

/// The map pane's dots in world metres: dot (i, j) sits at (left + i·dot, bottom + j·dot),
/// exactly where the canvas puts it. The dots lie on a world grid of pitch `dot`, so walls
/// move in whole dots while the robot drives, rather than shimmer.
struct DotGrid {
    /// World index of the first column and row (position / dot).
    first: (i64, i64),
    dot: f64,
    cols: usize,
    rows: usize,
}

impl DotGrid {
    /// `cols` × `rows` square dots covering at least `span` metres each way round `centre`.
    fn around(centre: Pose, span: f64, cols: usize, rows: usize) -> DotGrid {
        let dot = span / cols.min(rows) as f64;
        let first = |c: f64, n: usize| ((c - dot * (n - 1) as f64 / 2.0) / dot).round() as i64;
        DotGrid {
            first: (first(centre.x, cols), first(centre.y, rows)),
            dot,
            cols,
            rows,
        }
    }

    fn left(&self) -> f64 {
        self.first.0 as f64 * self.dot
    }

    fn bottom(&self) -> f64 {
        self.first.1 as f64 * self.dot
    }

    fn x_bounds(&self) -> [f64; 2] {
        [self.left(), self.left() + (self.cols - 1) as f64 * self.dot]
    }

    fn y_bounds(&self) -> [f64; 2] {
        [
            self.bottom(),
            self.bottom() + (self.rows - 1) as f64 * self.dot,
        ]
    }

    fn point(&self, i: usize, j: usize) -> (f64, f64) {
        (
            self.left() + i as f64 * self.dot,
            self.bottom() + j as f64 * self.dot,
        )
    }

    /// The obstacle dots: those next to free space (the walls' faces, drawn solid) and
    /// every other one of the rest (the walls' insides, hatched, so they read as solid
    /// without hiding laser hits and arrows). The map is sampled once per dot, not once
    /// per cell, to stay fast.
    fn walls(&self, geometry: &world::Geometry) -> Walls {
        let (cols, rows) = (self.cols, self.rows);
        let mut obstacle = Vec::with_capacity(cols * rows);
        for j in 0..rows {
            for i in 0..cols {
                let (x, y) = self.point(i, j);
                obstacle.push(geometry.is_obstacle([x, y]));
            }
        }
        // Beyond the pane's edge counts as unknown, not free, so the edge is not a face.
        let free = |i: usize, j: usize| i < cols && j < rows && !obstacle[j * cols + i];
        let mut walls = Walls::default();
        for j in 0..rows {
            for i in 0..cols {
                if !obstacle[j * cols + i] {
                    continue;
                }
                let face = free(i + 1, j)
                    || free(i, j + 1)
                    || (i > 0 && free(i - 1, j))
                    || (j > 0 && free(i, j - 1));
                // The hatch follows the world grid, so it stays put as the view moves.
                let (wi, wj) = (self.first.0 + i as i64, self.first.1 + j as i64);
                if face {
                    walls.faces.push(self.point(i, j));
                } else if (wi + wj).rem_euclid(2) == 0 {
                    walls.inside.push(self.point(i, j));
                }
            }
        }
        walls
    }
}

/// Obstacle dots of the map pane.
#[derive(Default)]
struct Walls {
    faces: Vec<(f64, f64)>,
    inside: Vec<(f64, f64)>,
}

/// Each active primitive's heading as an arrow from the robot, in the primitive's colour.
fn primitive_arrows(pose: Pose, outputs: &Outputs) -> Vec<Segment> {
    let mut segments = Vec::new();
    for output in outputs.iter().filter(|o| o.active) {
        let [vx, vy] = output.vector;
        let direction = pose.theta + vy.atan2(vx);
        let colour = primitive_colour(output.primitive);
        let tip = (
            pose.x + ARROW_LENGTH * direction.cos(),
            pose.y + ARROW_LENGTH * direction.sin(),
        );
        segments.push(Segment::new(pose.x, pose.y, tip.0, tip.1, colour));
        for side in [-1.0, 1.0] {
            let back = direction + PI + side * PI / 6.0;
            segments.push(Segment::new(
                tip.0,
                tip.1,
                tip.0 + ARROW_HEAD * back.cos(),
                tip.1 + ARROW_HEAD * back.sin(),
                colour,
            ));
        }
    }
    segments
}

/// The robot as a triangle in its footprint, pointing where it heads.
fn robot_outline(pose: Pose, body: Body) -> Vec<Segment> {
    let (half_length, half_width) = (body.length / 2.0, body.width / 2.0);
    let corners = [
        pose.transform([half_length, 0.0]),
        pose.transform([-half_length, half_width]),
        pose.transform([-half_length, -half_width]),
    ];
    (0..3)
        .map(|k| {
            let (a, b) = (corners[k], corners[(k + 1) % 3]);
            Segment::new(a[0], a[1], b[0], b[1], ROBOT_COLOUR)
        })
        .collect()
}

/// "name   value", the name dimmed.
fn field(name: &str, value: String) -> Line<'static> {
    Line::from(vec![
        Span::styled(format!("{name:<10} "), Style::new().fg(Color::DarkGray)),
        Span::raw(value),
    ])
}

fn heading_line(text: &str) -> Line<'static> {
    Line::styled(text.to_string(), Style::new().add_modifier(Modifier::BOLD))
}

/// One primitive in the list: its colour and ● when active.
fn primitive_entry(primitive: Primitive, outputs: &Outputs) -> Span<'static> {
    let (mark, style) = if !outputs.is_available(primitive) {
        ("·", Style::new().fg(Color::DarkGray))
    } else if outputs.is_active(primitive) {
        ("●", Style::new().fg(primitive_colour(primitive)))
    } else {
        ("○", Style::new().fg(Color::DarkGray))
    };
    Span::styled(format!("{mark} {:<8}  ", primitive.name()), style)
}

/// Where φ lies between full left (L) and full right (R).
fn heading_bar(heading: f64) -> String {
    const WIDTH: usize = 15;
    let at = ((TURN_LIMIT - heading.clamp(-TURN_LIMIT, TURN_LIMIT)) / (2.0 * TURN_LIMIT)
        * (WIDTH - 1) as f64)
        .round() as usize;
    let bar: String = (0..WIDTH)
        .map(|k| match k {
            _ if k == at => '●',
            _ if k == WIDTH / 2 => '┼',
            _ => '─',
        })
        .collect();
    format!("L{bar}R")
}

/// The speed factor as a filled bar.
fn speed_bar(speed: f64) -> String {
    const WIDTH: usize = 10;
    let filled = (speed.clamp(0.0, 1.0) * WIDTH as f64).round() as usize;
    format!("{}{}", "█".repeat(filled), "░".repeat(WIDTH - filled))
}

/// A BAC key broken into lines of at most `width` characters, at its `+` joins.
fn wrap_key(key: &str, width: usize) -> Vec<String> {
    let mut lines = vec![String::new()];
    for (k, name) in key.split('+').enumerate() {
        let piece = if k == 0 {
            name.to_string()
        } else {
            format!("+{name}")
        };
        let line = lines.last_mut().expect("never empty");
        if !line.is_empty() && line.chars().count() + piece.chars().count() > width {
            lines.push(piece);
        } else {
            line.push_str(&piece);
        }
    }
    lines
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_map_to_drive_keys_and_quit() {
        assert_eq!(drive_key(KeyCode::Left), Some(DriveKey::Left));
        assert_eq!(drive_key(KeyCode::Char('D')), Some(DriveKey::Right));
        assert_eq!(drive_key(KeyCode::Char('w')), Some(DriveKey::Go));
        assert_eq!(drive_key(KeyCode::Char(' ')), Some(DriveKey::Stop));
        assert_eq!(drive_key(KeyCode::Char('x')), None);
        let key = |code, modifiers| KeyEvent::new(code, modifiers);
        assert!(is_quit(&key(KeyCode::Char('q'), KeyModifiers::NONE)));
        assert!(is_quit(&key(KeyCode::Esc, KeyModifiers::NONE)));
        assert!(is_quit(&key(KeyCode::Char('c'), KeyModifiers::CONTROL)));
        assert!(!is_quit(&key(KeyCode::Char('c'), KeyModifiers::NONE)));
        assert!(!is_quit(&key(KeyCode::Char('q'), KeyModifiers::CONTROL)));
    }

    #[test]
    fn bac_keys_wrap_at_their_joins() {
        let key = "ROF+AOS_L+AOS_R+AO_L+ROT_L+RONT_L+RON_L+AON_L";
        let lines = wrap_key(key, 20);
        assert!(lines.iter().all(|l| l.chars().count() <= 20), "{lines:?}");
        assert_eq!(lines.concat(), key);
        assert_eq!(wrap_key("none", 20), ["none"]);
    }
}
