//! `bfuse bench learn`: the particle filter on one synthetic BAC, and the sweep's learning
//! of all 255 type subsets from one demonstration.

use crate::clock::Stopwatch;
use crate::{BenchError, Figure, Measured};
use behaviors::{Bac, Primitive, PrimitiveSet};
use experiment::sweep::{self, SweepConfig};
use learn::Estimator;
use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use std::hint::black_box;
use world::Geometry;

/// What to learn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LearnSettings {
    /// Timed passes of the filter.
    pub repeat: usize,
    /// Threads learning the 255 subsets.
    pub threads: usize,
    /// Time the filter alone.
    pub filter_only: bool,
}

/// Times the particle filter `repeat` times, then (unless `filter_only`) the learning of
/// every type subset of the 5-minute scripted left-wall clockwise demonstration of the
/// experiment (the one `bfuse demo --seed 1` records).
pub fn learn(settings: &LearnSettings) -> Result<Measured, BenchError> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(42);
    let data = synthetic_bac(3000, &mut rng);
    let pf = learn::ParticleFilter {
        particles: 500,
        ..learn::ParticleFilter::default()
    };
    let mut measured = Measured::default();
    measured.say(format!(
        "method: {}; one BAC of 3000 steps with all 14 primitives active",
        pf.name()
    ));
    let mut passes = Vec::with_capacity(settings.repeat);
    for _ in 0..settings.repeat {
        let mut run_rng = Xoshiro256PlusPlus::seed_from_u64(1);
        let t = Stopwatch::start();
        black_box(pf.estimate(black_box(&data), &mut run_rng));
        passes.push(t.elapsed());
    }
    measured.figure(Figure {
        label: "particle filter",
        unit: "ms per filter",
        decimals: 1,
        values: passes.iter().map(|p| p.cpu * 1e3).collect(),
    });
    measured.figure(Figure::share(&passes));
    if !settings.filter_only {
        every_subset(settings.threads, &mut measured)?;
    }
    Ok(measured)
}

/// Learns the 255 subsets of the left-wall clockwise demonstration on `threads` threads.
fn every_subset(threads: usize, measured: &mut Measured) -> Result<(), BenchError> {
    let world = world::World::builtin("office").expect("the office is built in");
    let annotations = world
        .annotations
        .as_ref()
        .expect("the office has annotations");
    let geometry = Geometry::new(&world.map, true);
    let scene = sweep::Scene {
        geometry: &geometry,
        map: &world.map,
        annotations,
    };
    let config = SweepConfig::default();
    let demo = sweep::demonstrate(&scene, teacher::Style::Left, world::Sense::Cw, &config)?;
    let estimator = config.estimator.as_estimator();
    // Work-stealing over the subsets (as the sweep): their costs differ tenfold.
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()?;
    let t = Stopwatch::start();
    let bacs: usize = pool.install(|| {
        use rayon::prelude::*;
        let subsets: Vec<u8> = sweep::SUBSETS.collect();
        subsets
            .par_iter()
            .map(|&bits| sweep::learn_controller(&demo, bits, &config).map(|(_, bacs)| bacs))
            .sum::<Result<usize, _>>()
    })?;
    let elapsed = t.elapsed();
    measured.say(format!(
        "255 type subsets of a 300 s left-wall demonstration ({bacs} BACs in all), {}, {threads} threads",
        estimator.name(),
    ));
    // Wall time is what the threads buy; CPU time is what holds on a shared machine.
    for (label, seconds) in [
        ("255 subsets, wall", elapsed.wall),
        ("255 subsets, on-CPU", elapsed.cpu),
    ] {
        measured.figure(Figure {
            label,
            unit: "s",
            decimals: 2,
            values: vec![seconds],
        });
    }
    Ok(())
}

/// A BAC with all 14 primitives active and `steps` samples of random directions, whose
/// demonstrated heading is the fusion of known weights.
fn synthetic_bac(steps: usize, rng: &mut Xoshiro256PlusPlus) -> learn::BacData {
    let truth: Vec<f64> = (0..Primitive::COUNT)
        .map(|_| rng.random_range(0.1..1.0))
        .collect();
    let samples: Vec<learn::Sample> = (0..steps)
        .map(|i| {
            let vectors: Vec<[f64; 2]> = (0..Primitive::COUNT)
                .map(|_| {
                    let a: f64 = rng.random_range(-std::f64::consts::PI..std::f64::consts::PI);
                    [a.cos(), a.sin()]
                })
                .collect();
            let target = learn::fused(&truth, &vectors).unwrap_or([1.0, 0.0]);
            learn::Sample {
                time: i as f64 * 0.1,
                vectors,
                target,
            }
        })
        .collect();
    learn::BacData {
        bac: Bac::new(PrimitiveSet::from_iter(Primitive::ALL)),
        sources: vec![samples.len()],
        samples,
        visits: 1,
    }
}
