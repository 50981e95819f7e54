//! `bfuse bench raycast`: the laser's ray casting on any map, from random free cells.

use crate::clock::Stopwatch;
use crate::{BenchError, Figure, Measured, RAY_METHOD};
use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use std::hint::black_box;
use world::{Geometry, World};

/// What to cast.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RaycastSettings {
    /// Rays per pass.
    pub rays: usize,
    /// Their range, metres.
    pub max_range: f64,
    /// The seed of their origins and headings.
    pub seed: u64,
    /// Timed passes.
    pub repeat: usize,
}

/// Casts the same random rays `repeat` times, from free cells in random headings.
pub fn raycast(world: &World, settings: &RaycastSettings) -> Result<Measured, BenchError> {
    let map = &world.map;
    let built = std::time::Instant::now();
    let geometry = Geometry::new(map, true);
    let build_time = built.elapsed();
    // Origins: free cells (map_server value 0, i.e. image value ≥ 230 on these maps).
    let free: Vec<(usize, usize)> = (0..map.height)
        .flat_map(|y| (0..map.width).map(move |x| (x, y)))
        .filter(|&(x, y)| map.data[y * map.width + x] == 0)
        .collect();
    if free.is_empty() {
        return Err(BenchError::NoFreeCells);
    }
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(settings.seed);
    let rays: Vec<([f64; 2], f64)> = (0..settings.rays)
        .map(|_| {
            let (x, y) = free[rng.random_range(0..free.len())];
            let angle = rng.random_range(0.0..std::f64::consts::TAU);
            (geometry.cell_centre(x, y), angle)
        })
        .collect();
    let mut passes = Vec::with_capacity(settings.repeat);
    let mut ranges = vec![0.0; rays.len()];
    let mut checksum = 0.0;
    for _ in 0..settings.repeat {
        let t = Stopwatch::start();
        geometry.cast_many(black_box(&rays), settings.max_range, &mut ranges);
        let sum: f64 = ranges.iter().sum();
        passes.push(t.elapsed());
        checksum = sum;
    }
    let mut measured = Measured::default();
    measured.say(format!("method: {RAY_METHOD}"));
    measured.say(format!(
        "map: {} ({} × {} cells at {} m), {} free cells",
        world.name,
        map.width,
        map.height,
        map.meta.resolution,
        free.len()
    ));
    measured.say(format!(
        "precomputed: {:.1} MiB (u8 march table + f32 distance field), built in {:.0} ms",
        geometry.table_bytes() as f64 / 1048576.0,
        build_time.as_secs_f64() * 1e3
    ));
    measured.say(format!(
        "rays: {}, max range {} m, seed {}, mean range {:.3} m",
        settings.rays,
        settings.max_range,
        settings.seed,
        checksum / settings.rays as f64
    ));
    measured.figure(Figure {
        label: "ray casting",
        unit: "M rays/s",
        decimals: 2,
        values: passes
            .iter()
            .map(|p| settings.rays as f64 / p.cpu / 1e6)
            .collect(),
    });
    measured.figure(Figure::share(&passes));
    Ok(measured)
}
