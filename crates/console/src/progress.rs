//! Progress of long work on stderr: a bar with an ETA on a terminal, otherwise (a log, a CI
//! job, `bfuse reproduce > log 2>&1`) a line now and then with done/total and the ETA.
//!
//! Hand-written rather than `indicatif`: indicatif draws nothing when stderr is not a
//! terminal, and the log lines are the half a batch job needs, so they would be written here
//! anyway; the bar itself is a few lines more, without a dependency.

use std::io::{IsTerminal, Write};
use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

/// How often the bar is redrawn on a terminal.
const REDRAW: Duration = Duration::from_millis(100);
/// Work shorter than this prints no log line; then a line every `LINE_EVERY`, every
/// `LINE_EVERY_LATER` after the first minute (an hour's sweep: about 120 lines).
const LINE_EVERY: Duration = Duration::from_secs(5);
const LINE_EVERY_LATER: Duration = Duration::from_secs(30);

/// A bar over some units of work: `label [=====     ]  45% 123/270, ETA 1:23`.
pub struct Bar {
    total: AtomicU64,
    label: String,
    terminal: bool,
    started: Instant,
    /// When it was last drawn or logged, and whether a log line was written.
    last: Mutex<(Instant, bool)>,
}

impl Bar {
    /// A bar over `total` units of work.
    pub fn new(total: u64, label: &str) -> Bar {
        let now = Instant::now();
        Bar {
            total: AtomicU64::new(total.max(1)),
            label: label.to_string(),
            terminal: std::io::stderr().is_terminal(),
            started: now,
            last: Mutex::new((now, false)),
        }
    }

    /// Shows `done` of `total` units, for work whose size is known only once it runs.
    pub fn tick_of(&self, done: u64, total: u64) {
        self.total.store(total.max(1), Ordering::Relaxed);
        self.tick(done);
    }

    fn total(&self) -> u64 {
        self.total.load(Ordering::Relaxed)
    }

    /// Shows `done` units finished: on a terminal at most ten times a second, in a log every
    /// few seconds. Safe to call from several threads.
    pub fn tick(&self, done: u64) {
        let mut last = self.last.lock().unwrap_or_else(|e| e.into_inner());
        let since = last.0.elapsed();
        if self.terminal {
            if since >= REDRAW {
                *last = (Instant::now(), last.1);
                self.draw(done);
            }
            return;
        }
        let every = if self.started.elapsed() < Duration::from_secs(60) {
            LINE_EVERY
        } else {
            LINE_EVERY_LATER
        };
        if since >= every {
            *last = (Instant::now(), true);
            eprintln!("{}", self.line(done));
        }
    }

    /// `label: 123/270 (45%), 0:40 so far, ETA 1:23`.
    fn line(&self, done: u64) -> String {
        let total = self.total();
        let done = done.min(total);
        format!(
            "{}: {done}/{total} ({}%), {} so far{}",
            self.label,
            done * 100 / total,
            clock(self.started.elapsed()),
            self.eta(done)
                .map_or(String::new(), |eta| format!(", ETA {}", clock(eta)))
        )
    }

    /// Time left, in proportion to the time so far; none before the first unit is done.
    fn eta(&self, done: u64) -> Option<Duration> {
        let total = self.total();
        (done > 0).then(|| {
            self.started
                .elapsed()
                .mul_f64((total - done.min(total)) as f64 / done as f64)
        })
    }

    fn draw(&self, done: u64) {
        const WIDTH: u64 = 30;
        let total = self.total();
        let done = done.min(total);
        let filled = (done * WIDTH / total) as usize;
        let eta = self
            .eta(done)
            .map_or("ETA –".to_string(), |e| format!("ETA {}", clock(e)));
        let mut err = std::io::stderr();
        let _ = write!(
            err,
            "\r{} [{}{}] {:3}% {done}/{total}, {eta}  ",
            self.label,
            "=".repeat(filled),
            " ".repeat(WIDTH as usize - filled),
            done * 100 / total,
        );
        let _ = err.flush();
    }

    /// Clears the bar; in a log, closes with the time taken if any line was written.
    pub fn finish(&self) {
        let logged = self.last.lock().unwrap_or_else(|e| e.into_inner()).1;
        if self.terminal {
            let _ = write!(
                std::io::stderr(),
                "\r{}\r",
                " ".repeat(self.label.chars().count() + 60)
            );
        } else if logged {
            eprintln!("{}: done in {}", self.label, clock(self.started.elapsed()));
        }
    }
}

/// `m:ss`, or `h:mm:ss` from an hour.
fn clock(d: Duration) -> String {
    let s = d.as_secs();
    if s >= 3600 {
        format!("{}:{:02}:{:02}", s / 3600, s / 60 % 60, s % 60)
    } else {
        format!("{}:{:02}", s / 60, s % 60)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_clock_reads_minutes_and_hours() {
        assert_eq!(clock(Duration::from_secs(83)), "1:23");
        assert_eq!(clock(Duration::from_secs(3723)), "1:02:03");
    }

    #[test]
    fn a_log_line_says_done_total_and_the_eta() {
        let mut bar = Bar::new(200, "controllers");
        bar.started = Instant::now() - Duration::from_secs(10);
        let line = bar.line(50);
        assert!(
            line.starts_with("controllers: 50/200 (25%), 0:10 so far, ETA 0:"),
            "{line}"
        );
        let eta = bar.eta(50).unwrap().as_secs_f64();
        assert!(
            (29.0..32.0).contains(&eta),
            "three times the 10 s so far: {eta}"
        );
        assert!(!bar.line(0).contains("ETA"), "no ETA before the first unit");
    }
}
