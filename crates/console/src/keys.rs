//! The person at the keyboard, as a pilot of the closed loop: key events read between
//! real-time ticks and ramped into commands (`live::teleop`'s model), and the terminal's
//! modes for reading them (raw mode, key release reports, the alternate screen), always
//! restored.

use experiment::teach::PersonPilot;
use live::teleop::{DriveKey, KeyRamp, ramped_command};
use ratatui::crossterm::event::{
    self, Event, KeyCode, KeyEvent, KeyEventKind, KeyModifiers, KeyboardEnhancementFlags,
    PopKeyboardEnhancementFlags, PushKeyboardEnhancementFlags,
};
use ratatui::crossterm::{cursor, execute, terminal};
use robot::{HeadingMap, Percept};
use sim::{Decision, Pilot, RobotParams, RobotState};
use std::cell::Cell;
use std::io;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// Why the closed loop stops early: a quit is a success, a failure is not.
pub(super) enum Stop {
    /// The person pressed q (or Esc, or Ctrl-C).
    Quit,
    /// Recording, drawing or reading the keyboard failed.
    Failed(crate::ConsoleError),
}

/// What the keyboard pilot hands the observer between steps.
#[derive(Default)]
pub(super) struct Controls {
    pub(super) heading: Cell<f64>,
    pub(super) speed: Cell<f64>,
    /// Set when the person quits or the keyboard cannot be read.
    pub(super) stop: Cell<Option<Stop>>,
}

/// Each decision waits for the next real-time tick, reading keys meanwhile.
pub(super) struct KeyboardPilot<'c> {
    controls: &'c Controls,
    pub(super) ramp: KeyRamp,
    heading_map: HeadingMap,
    dt: f64,
    tick: Duration,
    clock: Instant,
    next_tick: Instant,
}

impl<'c> KeyboardPilot<'c> {
    pub(super) fn new(
        controls: &'c Controls,
        releases_reported: bool,
        params: &RobotParams,
    ) -> Self {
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
                let error = crate::ConsoleError::Keyboard(e);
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
pub(super) struct TerminalSession {
    /// Whether key releases are reported (the kitty keyboard protocol is on).
    pub(super) releases_reported: bool,
    previous_hook: Option<Arc<PanicHook>>,
}

impl TerminalSession {
    /// Raw mode (keys one by one, no echo), key releases where the terminal can report them,
    /// and, for the live view, the alternate screen without a cursor.
    pub(super) fn enter(view: bool) -> io::Result<TerminalSession> {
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
}
