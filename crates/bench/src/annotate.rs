//! `bfuse bench annotate`: how long deriving the annotations of a large map takes, on a
//! generated lattice of corridors.

use crate::clock::Stopwatch;
use crate::{BenchError, Measured};
use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use world::{AnnotateOptions, OccupancyMap};

/// A `side` × `side` map at 5 cm: a lattice of 2 m corridors every 10 m round solid
/// blocks, one diagonal, and SLAM-like specks (seeded) in the corridors.
fn lattice(side: usize, seed: u64) -> OccupancyMap {
    const RES: f64 = 0.05;
    let cells_per = |m: f64| (m / RES).round() as usize;
    let (pitch, half) = (cells_per(10.0), cells_per(1.0));
    let mut occupied = vec![true; side * side];
    let margin = cells_per(2.0);
    let last = margin + ((side - 2 * margin) / pitch) * pitch;
    let corridor = |v: usize| {
        v >= margin - half.min(margin)
            && v <= last + half
            && ((v + half).saturating_sub(margin)) % pitch <= 2 * half
    };
    for y in 0..side {
        for x in 0..side {
            let inside = (margin - half..=last + half).contains(&x)
                && (margin - half..=last + half).contains(&y);
            let on_diagonal = x.abs_diff(y) <= half * 14 / 10 && x > margin && x < last;
            if inside && (corridor(x) || corridor(y) || on_diagonal) {
                occupied[y * side + x] = false;
            }
        }
    }
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    for _ in 0..side {
        let (x, y) = (rng.random_range(0..side), rng.random_range(0..side));
        occupied[y * side + x] = true;
    }
    OccupancyMap::from_occupancy(side, side, RES, [0.0, 0.0, 0.0], &occupied)
}

/// Annotates the lattice of `side` cells `repeat` times on one thread: what was found, and
/// the times of process CPU.
pub fn annotate(side: usize, seed: u64, repeat: usize) -> Result<Measured, BenchError> {
    let map = lattice(side, seed);
    let options = AnnotateOptions::default();
    let mut times = Vec::with_capacity(repeat);
    let mut summary = String::new();
    for _ in 0..repeat {
        let t = Stopwatch::start();
        let a = world::annotate(&map, &options)?;
        times.push(t.elapsed().cpu);
        summary = format!(
            "{} junctions, {} circuits, {:.0} m of corridor loops",
            a.annotations.junctions.len(),
            a.annotations.circuits.len(),
            a.report.skeleton_m
        );
    }
    times.sort_by(f64::total_cmp);
    let mut measured = Measured::default();
    measured.say(format!(
        "annotate: {side} x {side} cells (a lattice of 2 m corridors, 5 cm cells, {side} specks): {summary}"
    ));
    measured.say(format!(
            "  {} runs on one thread: median {:.3} s, range {:.3}–{:.3} s of process CPU time (pin to a core: taskset -c 1 bfuse bench annotate)",
            times.len(),
            times[times.len() / 2],
            times[0],
        times[times.len() - 1]
    ));
    Ok(measured)
}
