//! Learning pays off: controllers learned by the sweep's path drive the demonstrated way when
//! judged from random starts, and the sweep's results are reproducible.

use experiment::judge::{Demonstrated, Judge, RunUntil, judged_run};
use experiment::sweep::{self, Scene, SweepConfig};
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use sim::{RobotParams, Simulator};
use teacher::Style;
use world::{Geometry, Sense, World};

fn office() -> (World, Geometry) {
    let world = World::builtin("office").unwrap();
    let geometry = Geometry::new(&world.map, true);
    (world, geometry)
}

fn scene<'a>(world: &'a World, geometry: &'a Geometry) -> Scene<'a> {
    Scene {
        geometry,
        map: &world.map,
        annotations: world.annotations.as_ref().unwrap(),
    }
}

/// Issue 5, item 5: the particle filter with all 8 types, from the scripted left-wall
/// clockwise demonstration (the paper's reference); 3 learning seeds × 10 random starts on the route,
/// 5 simulated minutes each. A run passes when it travels ≥ 100 m with no stall, keeps the
/// left wall closer, and takes the leftmost branch at every junction it reaches.
#[test]
fn all_eight_types_learned_from_the_left_wall_demonstration_drive_like_it() {
    let (world, geometry) = office();
    let scene = scene(&world, &geometry);
    let config = SweepConfig {
        starts: 10,
        ..SweepConfig::default()
    };
    let demo = sweep::demonstrate(&scene, Style::Left, Sense::Cw, &config).unwrap();
    let params = RobotParams::default();
    for learn_seed in 1..=3 {
        let config = SweepConfig {
            learn_seed,
            ..config.clone()
        };
        let (controller, _) = sweep::learn_controller(&demo, 255, &config).unwrap();
        let mut passed = 0;
        let mut seen = Vec::new();
        for (i, &start) in demo.starts.iter().enumerate() {
            let mut sim = Simulator::new(&geometry, params.clone());
            let judge = Judge::new(
                Demonstrated {
                    style: Style::Left,
                    rule: Style::Left.turn_rule(Sense::Cw),
                    route: &demo.route,
                },
                scene.annotations,
                sim.laser_angles(),
                params.laser.max_range,
                params.dt,
            );
            let mut pilot = experiment::NetworkPilot {
                network: behaviors::BehaviorNetwork::new(controller.clone()),
                heading_map: robot::HeadingMap::for_limits(&params.limits),
            };
            let mut rng = Xoshiro256PlusPlus::seed_from_u64(i as u64);
            let j = judged_run(
                &mut sim,
                &mut pilot,
                start,
                300.0,
                judge,
                RunUntil::Decided,
                &mut rng,
            );
            let m = &j.metrics;
            let ok = m.distance_m >= 100.0
                && m.stalls == 0
                && m.mlw_m < m.mrw_m
                && !j.passes.is_empty()
                && j.passes.iter().all(|p| p.correct());
            passed += usize::from(ok);
            seen.push((
                ok,
                m.distance_m.round(),
                m.stalls,
                j.passes.len(),
                j.failures.clone(),
            ));
        }
        assert!(
            passed >= 8,
            "learning seed {learn_seed}: {passed}/10 passed: {seen:?}"
        );
    }
}

#[test]
fn a_controller_s_result_depends_only_on_the_seeds() {
    let (world, geometry) = office();
    let scene = scene(&world, &geometry);
    let config = SweepConfig {
        run_duration_s: 30.0,
        ..SweepConfig::default()
    };
    let demo = sweep::demonstrate(&scene, Style::Right, Sense::Cw, &config).unwrap();
    let bits = 0b0000_1100; // AOS, AO
    let a = sweep::evaluate(&scene, &demo, bits, &config).unwrap();
    // Another job in between must not shift this one's random streams.
    let _ = sweep::evaluate(&scene, &demo, 0b1111_0000, &config).unwrap();
    let b = sweep::evaluate(&scene, &demo, bits, &config).unwrap();
    assert_eq!(a, b);
    assert_eq!(a.runs.len(), 5);
    assert_eq!(a.types, "AOS,AO");
}

/// The office mirrored left ↔ right about x = 0: cell column i becomes W − 1 − i, and the
/// origin moves so that world point (x, y) of the office is (−x, y) of the mirror.
fn mirrored_map(map: &world::OccupancyMap) -> world::OccupancyMap {
    let (w, h) = (map.width, map.height);
    let occupied = map.occupied(true);
    let cells: Vec<bool> = (0..w * h)
        .map(|i| occupied[(i / w) * w + (w - 1 - i % w)])
        .collect();
    let r = map.meta.resolution;
    let [ox, oy, _] = map.meta.origin;
    world::OccupancyMap::from_occupancy(w, h, r, [-(ox + w as f64 * r), oy, 0.0], &cells)
}

fn mirrored_pose(p: robot::Pose) -> robot::Pose {
    robot::Pose::new(-p.x, p.y, std::f64::consts::PI - p.theta)
}

/// Issue 15, mirror symmetry as a property: a learned controller (all eight types, many BACs
/// and fallbacks) and its mirror image, run from mirrored starts in the office and in the
/// office's mirror image, drive mirrored trajectories step for step.
#[test]
fn a_mirrored_controller_in_the_mirrored_world_drives_the_mirrored_trajectory() {
    let (world, geometry) = office();
    let scene = scene(&world, &geometry);
    let mirror_map = mirrored_map(&world.map);
    let mirror_geometry = Geometry::new(&mirror_map, true);
    let config = SweepConfig::default();
    let params = RobotParams::default();
    for (style, bits) in [(Style::Left, 255u8), (Style::Centre, 0b0000_1101)] {
        let demo = sweep::demonstrate(&scene, style, Sense::Cw, &config).unwrap();
        let (controller, _) = sweep::learn_controller(&demo, bits, &config).unwrap();
        let run = |geometry: &Geometry, controller: behaviors::Controller, start| {
            let mut sim = Simulator::new(geometry, params.clone());
            let mut pilot = experiment::NetworkPilot {
                network: behaviors::BehaviorNetwork::new(controller),
                heading_map: robot::HeadingMap::for_limits(&params.limits),
            };
            let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
            let mut fallbacks = 0;
            let episode = experiment::run_episode(
                &mut sim,
                &mut pilot,
                start,
                60.0,
                None,
                &mut rng,
                |step| {
                    fallbacks += usize::from(step.decision.used_fallback);
                    Ok::<(), ()>(())
                },
            )
            .unwrap();
            (episode, fallbacks)
        };
        for &start in &demo.starts {
            let (original, fallbacks) = run(&geometry, controller.clone(), start);
            let (mirror, mirror_fallbacks) = run(
                &mirror_geometry,
                controller.mirrored(),
                mirrored_pose(start),
            );
            assert_eq!(
                fallbacks, mirror_fallbacks,
                "{style} {bits}: fallback steps"
            );
            for (i, (a, b)) in original.states.iter().zip(&mirror.states).enumerate() {
                let m = mirrored_pose(a.pose);
                let turn = robot::wrap_angle(m.theta - b.pose.theta);
                assert!(
                    (m.x - b.pose.x).abs() < 1e-6
                        && (m.y - b.pose.y).abs() < 1e-6
                        && turn.abs() < 1e-6,
                    "{style} {bits}, step {i} from {start:?}: {:?} mirrors to {:?}, the mirror drove to {:?}",
                    a.pose,
                    m,
                    b.pose
                );
                assert_eq!(a.stalled, b.stalled, "step {i}");
            }
        }
    }
}
