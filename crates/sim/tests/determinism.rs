//! Same seed and inputs ⇒ bit-identical poses and scans, whatever the thread count.

use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use robot::Command;
use sim::{Noise, Readings, RobotParams, RobotState, Simulator, Start};
use world::{Geometry, World};

/// Bits of every pose and every laser and sonar reading of one noisy 30-second run.
fn run_bits(geometry: &Geometry, world: &World, seed: u64) -> Vec<u64> {
    let params = RobotParams {
        noise: Noise {
            range_const: 0.01,
            range_prop: 0.01,
            angular: 0.5f64.to_radians(),
        },
        ..RobotParams::default()
    };
    let mut sim = Simulator::new(geometry, params);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let start = sim::resolve_start(
        &Start::Random(None),
        geometry,
        world.annotations.as_ref(),
        |p| sim.collides(p),
        &mut rng,
    )
    .unwrap();
    let mut state = RobotState::at(start);
    let mut readings = Readings::default();
    let mut bits = Vec::new();
    for step in 0..300 {
        sim.sense(&state.pose, &mut rng, &mut readings);
        let n = readings.laser.len();
        let turn = if readings.laser[n / 4] < readings.laser[3 * n / 4] {
            0.5
        } else {
            -0.5
        };
        let v = if readings.laser[n / 2] < 1.0 {
            0.0
        } else {
            0.4
        };
        sim.step(
            &mut state,
            Command {
                v,
                omega: turn * (step % 7) as f64 / 7.0,
            },
        );
        bits.extend([state.pose.x, state.pose.y, state.pose.theta].map(f64::to_bits));
        bits.extend(
            readings
                .laser
                .iter()
                .chain(&readings.sonar)
                .map(|r| r.to_bits()),
        );
    }
    bits
}

#[test]
fn runs_are_bit_identical_on_one_thread_and_on_many() {
    let world = World::builtin("office").unwrap();
    let geometry = Geometry::new(&world.map, true);
    let seeds: Vec<u64> = (0..6).collect();
    let sequential: Vec<Vec<u64>> = seeds
        .iter()
        .map(|&s| run_bits(&geometry, &world, s))
        .collect();
    let parallel: Vec<Vec<u64>> = std::thread::scope(|scope| {
        let handles: Vec<_> = seeds
            .iter()
            .map(|&s| {
                let (g, w) = (&geometry, &world);
                scope.spawn(move || run_bits(g, w, s))
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    assert_eq!(sequential, parallel);
    assert_ne!(sequential[0], sequential[1], "different seeds must differ");
}
