//! The clock every timing reads: the process's on-CPU time (all its threads) beside the
//! wall clock, for the benchmarks and the sweep's steps per core-second.

use rustix::time::{ClockId, clock_gettime};
use std::time::Instant;

/// Wall time and on-CPU time since a start. Every benchmark counts the process's on-CPU
/// time (all its threads), as the peers do (`time.process_time()`): on a core shared with
/// other processes, wall time measures the scheduler's share (a process sharing its core
/// with one busy neighbour runs exactly half the time, which halves a wall-clock figure),
/// whereas on-CPU time measures the code. The share is printed beside the figures.
pub struct Stopwatch {
    wall: Instant,
    cpu: f64,
}

/// Seconds of a [`Stopwatch`].
#[derive(Debug, Clone, Copy)]
pub struct Elapsed {
    /// Wall seconds.
    pub wall: f64,
    /// On-CPU seconds of all the process's threads.
    pub cpu: f64,
}

/// The process's on-CPU seconds so far.
pub fn process_cpu_seconds() -> f64 {
    let t = clock_gettime(ClockId::ProcessCPUTime);
    t.tv_sec as f64 + t.tv_nsec as f64 * 1e-9
}

impl Stopwatch {
    /// Starts counting.
    pub fn start() -> Stopwatch {
        Stopwatch {
            wall: Instant::now(),
            cpu: process_cpu_seconds(),
        }
    }

    /// Time since the start.
    pub fn elapsed(&self) -> Elapsed {
        Elapsed {
            wall: self.wall.elapsed().as_secs_f64(),
            cpu: process_cpu_seconds() - self.cpu,
        }
    }
}

impl Elapsed {
    /// On-CPU share of the wall time, per cent (200 % is two busy threads).
    pub fn share(&self) -> f64 {
        100.0 * self.cpu / self.wall
    }
}
