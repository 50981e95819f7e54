//! A progress bar on stderr for long work, drawn only when stderr is a terminal.

use std::io::{IsTerminal, Write};
use std::time::{Duration, Instant};

/// A simple bar: `label [=====     ] 45%`.
pub struct Bar {
    total: u64,
    label: String,
    shown: bool,
    last: std::cell::Cell<Instant>,
}

impl Bar {
    /// A bar over `total` units of work.
    pub fn new(total: u64, label: &str) -> Bar {
        Bar {
            total: total.max(1),
            label: label.to_string(),
            shown: std::io::stderr().is_terminal(),
            last: std::cell::Cell::new(Instant::now()),
        }
    }

    /// Shows `done` units finished (redrawn at most ten times a second).
    pub fn tick(&self, done: u64) {
        if !self.shown || self.last.get().elapsed() < Duration::from_millis(100) {
            return;
        }
        self.last.set(Instant::now());
        self.draw(done);
    }

    fn draw(&self, done: u64) {
        const WIDTH: u64 = 30;
        let filled = (done.min(self.total) * WIDTH / self.total) as usize;
        let percent = done.min(self.total) * 100 / self.total;
        let mut err = std::io::stderr();
        let _ = write!(
            err,
            "\r{} [{}{}] {percent:3}%",
            self.label,
            "=".repeat(filled),
            " ".repeat(WIDTH as usize - filled)
        );
        let _ = err.flush();
    }

    /// Clears the bar.
    pub fn finish(&self) {
        if self.shown {
            let _ = write!(
                std::io::stderr(),
                "\r{}\r",
                " ".repeat(self.label.len() + 40)
            );
        }
    }
}
