//! Learning pays off: controllers learned by the sweep's path drive the demonstrated way when
//! judged from random starts, the sweep's results are reproducible, and teaching by
//! correction improves a controller where it erred.

use experiment::judge::{Judge, RunUntil, Task, judged_run};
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
            let judge = Judge::for_simulator(
                Task {
                    style: Style::Left,
                    rule: Style::Left.turn_rule(Sense::Cw),
                    route: &demo.route,
                },
                scene.annotations,
                &sim,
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
fn a_controller_s_result_depends_on_its_seeds_not_on_job_order_or_threads() {
    let (world, geometry) = office();
    let scene = scene(&world, &geometry);
    let config = SweepConfig {
        run_duration_s: 30.0,
        ..SweepConfig::default()
    };
    let demo = sweep::demonstrate(&scene, Style::Right, Sense::Cw, &config).unwrap();
    let demos = [demo];
    let jobs: Vec<sweep::Job> = [0b0000_1100, 0b1111_0000, 0b1000_0001, 255]
        .map(|bits| sweep::Job { demo: 0, bits })
        .to_vec();
    let results = |threads: usize, jobs: &[sweep::Job], config: &SweepConfig| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let out = std::sync::Mutex::new(Vec::new());
        pool.install(|| {
            sweep::run_jobs(&scene, &demos, jobs, config, |r| {
                out.lock().unwrap().push(r);
                Ok::<(), ()>(())
            })
        })
        .unwrap();
        let mut out = out.into_inner().unwrap();
        out.sort_by_key(|r| r.bits);
        out
    };
    let one_thread = results(1, &jobs, &config);
    let reversed: Vec<sweep::Job> = jobs.iter().rev().copied().collect();
    assert_eq!(one_thread, results(2, &reversed, &config));
    assert_eq!(one_thread[0].runs.len(), 5);
    assert_eq!(one_thread[0].types, "AOS,AO");
    // The seeds do decide: another learning seed moves some run of some controller.
    let reseeded = results(
        2,
        &jobs,
        &SweepConfig {
            learn_seed: 2,
            ..config.clone()
        },
    );
    assert_ne!(one_thread, reseeded);
    // And another evaluation seed draws other starts.
    let other = SweepConfig {
        eval_seed: 2,
        ..config.clone()
    };
    let moved = sweep::demonstrate(&scene, Style::Right, Sense::Cw, &other).unwrap();
    assert_ne!(demos[0].starts, moved.starts);
}

/// A resumed sweep runs only the controllers its shard still lacks, and its results come
/// back in the report's order whatever order they finished in.
#[test]
fn a_resumed_shard_runs_only_what_it_lacks_and_results_come_in_the_report_s_order() {
    let (world, geometry) = office();
    let scene = scene(&world, &geometry);
    let config = SweepConfig::default().quick();
    let demos = [Style::Left, Style::Right]
        .map(|style| sweep::demonstrate(&scene, style, Sense::Cw, &config).unwrap());
    let plan = sweep::Plan {
        config,
        demos: Vec::new(),
        subsets: vec![1, 2, 255],
    };
    let result = |demo: &str, bits: u8| sweep::ControllerResult {
        demo: demo.to_string(),
        bits,
        types: sweep::subset_name(bits),
        success: false,
        successes: 0,
        runs: Vec::new(),
        lap: None,
        bacs: 0,
    };
    let job = |demo, bits| sweep::Job { demo, bits };
    let done = [result("right-cw", 2), result("left-cw", 1)];
    let missing = sweep::missing_jobs(&plan, &demos, &done, None);
    assert_eq!(missing, [job(0, 2), job(0, 255), job(1, 1), job(1, 255)]);
    // Shard 1 of 2 holds every other job: (0, 1), (0, 255) and (1, 2).
    let mine = sweep::missing_jobs(&plan, &demos, &done, Some((1, 2)));
    assert_eq!(mine, [job(0, 255)]);
    let mut results = vec![
        result("right-cw", 1),
        result("left-cw", 255),
        result("right-cw", 2),
        result("left-cw", 1),
    ];
    sweep::in_report_order(&demos, &mut results);
    let order: Vec<(&str, u8)> = results.iter().map(|r| (r.demo.as_str(), r.bits)).collect();
    assert_eq!(
        order,
        [
            ("left-cw", 1),
            ("left-cw", 255),
            ("right-cw", 1),
            ("right-cw", 2)
        ]
    );
    assert_eq!(sweep::Effort::of(&results), sweep::Effort::default());
}

/// Issue 16, item 5: judged again in the world it was learned in, on the same route from the
/// same starts, every controller that succeeded succeeds again, and the teacher's own run
/// there is the demonstration's own verdict.
#[test]
fn transfer_to_the_learning_world_itself_keeps_every_success_and_the_teacher_s_verdict() {
    let (world, geometry) = office();
    let scene = scene(&world, &geometry);
    let config = SweepConfig {
        run_duration_s: 60.0,
        ..SweepConfig::default()
    };
    let demos = [sweep::demonstrate(&scene, Style::Left, Sense::Cw, &config).unwrap()];
    let jobs: Vec<sweep::Job> = [0b0000_0111, 0b0011_0101, 255]
        .map(|bits| sweep::Job { demo: 0, bits })
        .to_vec();
    let results = std::sync::Mutex::new(Vec::new());
    sweep::run_jobs(&scene, &demos, &jobs, &config, |r| {
        results.lock().unwrap().push(r);
        Ok::<(), ()>(())
    })
    .unwrap();
    let mut results = results.into_inner().unwrap();
    results.sort_by_key(|r| r.bits);
    let succeeded: Vec<u8> = results
        .iter()
        .filter(|r| r.success)
        .map(|r| r.bits)
        .collect();
    assert!(!succeeded.is_empty(), "nothing succeeded to carry");
    let done = std::sync::atomic::AtomicUsize::new(0);
    let transfers = experiment::verdict::transfer(&scene, &demos, &results, &config, || {
        done.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    })
    .unwrap();
    assert_eq!(transfers.len(), 1);
    let t = &transfers[0];
    assert_eq!(t.learned_successes, succeeded.len());
    assert_eq!(t.transferred_successes, succeeded.len());
    let judged: Vec<u8> = t.results.iter().map(|r| r.bits).collect();
    assert_eq!(judged, succeeded, "only the successes are judged again");
    assert_eq!(
        done.into_inner(),
        succeeded.len(),
        "one tick per controller"
    );
    assert_eq!(t.teacher_there, demos[0].teacher_judgement);
    assert!(t.teacher_there.success());
}

/// Transfer between two worlds: controllers learned in the 4 m office, judged in the office
/// with 3 m corridors. Every success there is judged on that world's route from that world's
/// starts (the same controller, so the same verdict as judging it there directly), and the
/// teacher's own run there is a run of that world, not the demonstration's.
#[test]
fn transfer_to_another_world_judges_each_success_on_that_world_s_route() {
    let (world, geometry) = office();
    let scene = scene(&world, &geometry);
    let narrow = World::builtin("office:corridor=3.0").unwrap();
    let narrow_geometry = Geometry::new(&narrow.map, true);
    let other = Scene {
        geometry: &narrow_geometry,
        map: &narrow.map,
        annotations: narrow.annotations.as_ref().unwrap(),
    };
    let config = SweepConfig {
        run_duration_s: 60.0,
        ..SweepConfig::default()
    };
    let demos = [sweep::demonstrate(&scene, Style::Left, Sense::Cw, &config).unwrap()];
    let jobs: Vec<sweep::Job> = [0b0000_0111, 0b0011_0101, 0b0101_0101, 255]
        .map(|bits| sweep::Job { demo: 0, bits })
        .to_vec();
    let judged_in = |scene: &Scene, demos: &[sweep::RecordedDemo]| {
        let results = std::sync::Mutex::new(Vec::new());
        sweep::run_jobs(scene, demos, &jobs, &config, |r| {
            results.lock().unwrap().push(r);
            Ok::<(), ()>(())
        })
        .unwrap();
        let mut results = results.into_inner().unwrap();
        results.sort_by_key(|r| r.bits);
        results
    };
    let here = judged_in(&scene, &demos);
    // The office's corridors keep their centre lines at any width: the same route there, but
    // other walls.
    let carried = [experiment::verdict::carried_to(&demos[0], &other, &config).unwrap()];
    let there = judged_in(&other, &carried);
    let transfers = experiment::verdict::transfer(&other, &demos, &here, &config, || {}).unwrap();
    let t = &transfers[0];
    let succeeded: Vec<&sweep::ControllerResult> = here.iter().filter(|r| r.success).collect();
    assert!(!succeeded.is_empty(), "nothing succeeded to carry");
    assert_eq!(t.learned_successes, succeeded.len());
    for (r, learned) in t.results.iter().zip(&succeeded) {
        let direct = there.iter().find(|d| d.bits == r.bits).unwrap();
        assert_eq!(r, direct, "{}: transfer is judging there", r.bits);
        assert_ne!(
            r.runs, learned.runs,
            "{}: judged in the other world",
            r.bits
        );
    }
    assert_eq!(
        t.transferred_successes,
        t.results.iter().filter(|r| r.success).count()
    );
    let teacher_there = sweep::demonstrate(&other, Style::Left, Sense::Cw, &config).unwrap();
    assert_eq!(t.teacher_there, teacher_there.teacher_judgement);
    assert_ne!(t.teacher_there, demos[0].teacher_judgement);
}

/// Issue 15: the sweep's preconditions (dmax and the hysteresis band) are learned with (the
/// drifted corridor steps near dmax change BAC) and carried by the controller into its judged
/// runs, whose sensing horizon reaches past the band.
#[test]
fn the_sweep_s_preconditions_reach_the_learned_controllers() {
    let (world, geometry) = office();
    let scene = scene(&world, &geometry);
    let paper = SweepConfig {
        estimator: sweep::SweepEstimator::from_name("ls").unwrap(),
        ..SweepConfig::default()
    };
    let demo = sweep::demonstrate(&scene, Style::Centre, Sense::Cw, &paper).unwrap();
    let sim = Simulator::new(&geometry, RobotParams::default());
    let steps_per_bac = |config: &SweepConfig| {
        let learned =
            sweep::learn_subset(&demo, std::slice::from_ref(&demo.recorded), 255, config).unwrap();
        let carried = learned.controller.config();
        assert_eq!(
            (carried.dmax, carried.hysteresis),
            (config.dmax, config.hysteresis),
            "carried by the controller"
        );
        let range_m = experiment::judge::horizon(&sim, &carried).range_m;
        assert_eq!(range_m, config.dmax + config.hysteresis + 0.5);
        let bacs: Vec<(String, usize)> = learned
            .report
            .nodes
            .iter()
            .flat_map(|n| &n.bacs)
            .map(|b| (b.bac.clone(), b.steps))
            .collect();
        bacs
    };
    let total = |bacs: &[(String, usize)]| bacs.iter().map(|b| b.1).sum::<usize>();
    let bacs_paper = steps_per_bac(&paper);
    assert_eq!((paper.dmax, paper.hysteresis), (2.0, 0.0), "the paper's");
    // The symmetric band, a farther threshold, and the band from 2 m up to 2.5 m.
    for (dmax, hysteresis) in [(2.0, 0.25), (2.5, 0.0), (2.25, 0.25)] {
        let other = SweepConfig {
            dmax,
            hysteresis,
            ..paper.clone()
        };
        let bacs = steps_per_bac(&other);
        assert_ne!(
            bacs, bacs_paper,
            "{dmax} ± {hysteresis} moves steps between BACs"
        );
        assert_eq!(
            total(&bacs),
            total(&bacs_paper),
            "the same steps learned from"
        );
    }
}

#[test]
fn settings_that_would_pass_every_controller_are_refused() {
    let (world, geometry) = office();
    let scene = scene(&world, &geometry);
    let none = SweepConfig {
        starts: 0,
        ..SweepConfig::default()
    };
    let e = sweep::demonstrate(&scene, Style::Left, Sense::Cw, &none).unwrap_err();
    assert!(e.to_string().contains("0 starts"), "{e}");
    let short = SweepConfig {
        demo_duration_s: 20.0,
        ..SweepConfig::default()
    };
    let mut demo = sweep::demonstrate(&scene, Style::Left, Sense::Cw, &short).unwrap();
    demo.starts.clear();
    let e = sweep::evaluate(&scene, &demo, 255, &short).unwrap_err();
    assert!(e.to_string().contains("no judged starts"), "{e}");
    let e = sweep::trajectory(&scene, &demo, 255, &short, 10.0).unwrap_err();
    assert!(e.to_string().contains("no judged starts"), "{e}");
}

#[test]
fn a_demonstration_that_reads_back_short_is_refused_not_learned() {
    let whole = std::fs::read(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../trace/tests/data/corridor-zstd.mcap"
    ))
    .unwrap();
    assert!(sweep::read_back("corridor", &whole).is_ok());
    // A cut that the reader survives, saying the file ends early: refused all the same.
    let cut = (whole.len() / 2..whole.len())
        .rev()
        .find(|&n| {
            trace::read_trace(&whole[..n], &trace::ReadOptions::default())
                .is_ok_and(|t| t.truncated && !t.steps.is_empty())
        })
        .expect("some cut reads back as an interrupted recording");
    let e = sweep::read_back("corridor", &whole[..cut]).unwrap_err();
    assert!(
        e.to_string()
            .contains("the corridor demonstration read back with a problem: it ends early"),
        "{e}"
    );
}

/// The full experiment's settings on a slice (one demonstration, eight subsets): every
/// verdict follows the documented rules at 2-minute runs (20 m of progress, a junction), and
/// the full set learns left-follow clockwise, as in the paper.
#[test]
fn the_full_settings_on_a_slice_judge_by_the_documented_rules() {
    let (world, geometry) = office();
    let scene = scene(&world, &geometry);
    let config = SweepConfig::default();
    assert_eq!(config.run_duration_s, 120.0);
    let demo = sweep::demonstrate(&scene, Style::Left, Sense::Cw, &config).unwrap();
    let subsets = [
        0b0000_0001,
        0b0000_0100,
        0b0000_1100,
        0b0001_0100,
        0b0010_1100,
        0b1111_0000,
        0b0111_1111,
        255,
    ];
    for bits in subsets {
        let r = sweep::evaluate(&scene, &demo, bits, &config).unwrap();
        assert_eq!(r.success, r.successes >= 4, "{r:?}");
        for run in &r.runs {
            assert_eq!(run.success, run.reasons.is_empty(), "{run:?}");
            if run.stopped_early {
                continue;
            }
            let has = |reason: &str| run.reasons.iter().any(|x| x == reason);
            assert_eq!(has("little_progress"), run.progress_m < 20.0, "{run:?}");
            assert_eq!(has("no_junction"), run.junctions_correct == 0, "{run:?}");
        }
        if bits == 255 {
            assert!(r.success, "the full set fails: {r:?}");
        }
    }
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

/// Teaching by correction (issue 21): the teacher's takeovers are recorded and marked, a
/// corrected controller fits the teacher better where it erred, corrections do not undo what
/// the demonstration taught, and nothing depends on the thread count.
mod teaching {
    use super::*;
    use experiment::sweep::{Job, RecordedDemo};
    use experiment::teach::{self, TeachConfig};

    /// The quick experiment's judged runs: a minute each.
    fn quick() -> SweepConfig {
        SweepConfig {
            run_duration_s: 60.0,
            ..SweepConfig::default()
        }
    }

    const ALL_TYPES: u8 = 255;

    fn controller(demo: &RecordedDemo, bits: u8, config: &SweepConfig) -> behaviors::Controller {
        sweep::learn_controller(demo, bits, config).unwrap().0
    }

    /// Median heading error (degrees) of `controller` on the steps the teacher drove in
    /// `traces`: how far it would have steered from the teacher there.
    fn error_on_takeovers(
        controller: &behaviors::Controller,
        traces: &[trace::Demonstration],
        bits: u8,
        config: &SweepConfig,
    ) -> f64 {
        let data = sweep::learn_config(bits, config).data;
        let pooled = learn::pool(traces, &data).unwrap();
        let node = &controller.nodes()[0];
        let errors: Vec<f64> = pooled.segments[0]
            .bacs
            .iter()
            .flat_map(|b| {
                let used = node.resolve(b.bac).of_active(b.bac);
                b.samples
                    .iter()
                    .map(move |s| learn::heading_error_deg(&used, s))
                    .collect::<Vec<_>>()
            })
            .collect();
        assert!(errors.len() > 50, "only {} steps taken over", errors.len());
        learn::quantile(&errors, 0.5)
    }

    #[test]
    fn takeovers_are_marked_in_the_correction_traces_and_only_they_are_learned_from() {
        let (world, geometry) = office();
        let scene = scene(&world, &geometry);
        let config = quick();
        let demo = sweep::demonstrate(&scene, Style::Centre, Sense::Cw, &config).unwrap();
        let weak = controller(&demo, ALL_TYPES, &config);
        let teach_config = TeachConfig::default();
        let correction = teach::correct(&scene, &demo, &weak, &config, &teach_config, 1).unwrap();
        assert!(correction.takeovers > 0, "the teacher never took over");
        // Regression: 0.1 s steps summed past the budget once gave 60.1 s of a 60 s budget.
        assert!(
            correction.takeover_s <= teach_config.budget_s + 1e-9,
            "{}",
            correction.takeover_s
        );
        assert_eq!(correction.traces.len(), correction.files.len());
        let mut takeovers = 0;
        for file in &correction.files {
            let read = trace::read_trace(file, &trace::ReadOptions::default()).unwrap();
            let marks: Vec<bool> = read
                .events
                .iter()
                .filter_map(|e| {
                    let v: serde_json::Value = serde_json::from_str(&e.json).unwrap();
                    v.get("takeover").and_then(|t| t.as_bool())
                })
                .collect();
            // On, off, on, off, … (a trace may end while the teacher drives).
            assert!(!marks.is_empty());
            assert!(
                marks.iter().enumerate().all(|(i, &on)| on == (i % 2 == 0)),
                "{marks:?}"
            );
            takeovers += marks.iter().filter(|&&on| on).count();
        }
        assert_eq!(takeovers, correction.takeovers);
        let data = sweep::learn_config(ALL_TYPES, &config).data;
        let pooled = learn::pool(&correction.traces, &data).unwrap();
        let taken: usize = pooled.traces.iter().map(|t| t.steps + t.idle).sum();
        let lead_in: usize = pooled.traces.iter().map(|t| t.lead_in).sum();
        assert!(lead_in > 0, "each takeover has a lead-in");
        // What is learned from is what the teacher drove: its seconds, to a step per takeover
        // (the hand-back step is recorded with the learner's command).
        let driven = (correction.takeover_s / 0.1).round() as usize;
        assert!(
            taken.abs_diff(driven) <= correction.takeovers,
            "{taken} steps learned from, {driven} driven by the teacher"
        );
    }

    #[test]
    fn a_corrected_controller_steers_closer_to_the_teacher_where_it_erred() {
        let (world, geometry) = office();
        let scene = scene(&world, &geometry);
        let config = quick();
        let demo = sweep::demonstrate(&scene, Style::Centre, Sense::Cw, &config).unwrap();
        let teach_config = TeachConfig::default();
        let before = controller(&demo, ALL_TYPES, &config);
        // Corrections to learn from (round 1's starts), and others held out (round 9's).
        let taught = teach::correct(&scene, &demo, &before, &config, &teach_config, 1).unwrap();
        let held_out = teach::correct(&scene, &demo, &before, &config, &teach_config, 9).unwrap();
        let mut traces = vec![demo.recorded.clone()];
        traces.extend(taught.traces);
        let after = sweep::learn_subset(&demo, &traces, ALL_TYPES, &config)
            .unwrap()
            .controller;
        let was = error_on_takeovers(&before, &held_out.traces, ALL_TYPES, &config);
        let is = error_on_takeovers(&after, &held_out.traces, ALL_TYPES, &config);
        eprintln!("held-out takeover steps: median heading error {was:.1}° before, {is:.1}° after");
        assert!(is < was, "{is:.1}° after correction, {was:.1}° before");
    }

    /// ROF alone is one primitive, whose weight changes nothing (SPEC §3): every round's
    /// candidate drives exactly as the first, so on the same starts it costs the teacher the
    /// same seconds. (Each round once drove from starts of its own, and a candidate could be
    /// kept on start luck.)
    #[test]
    fn every_round_s_candidate_is_measured_on_the_same_starts() {
        let (world, geometry) = office();
        let scene = scene(&world, &geometry);
        let config = quick();
        let demo = sweep::demonstrate(&scene, Style::Left, Sense::Cw, &config).unwrap();
        let teach_config = TeachConfig {
            rounds: 2,
            // Room for every run: a capped pass could not tell starts apart.
            budget_s: 600.0,
            ..TeachConfig::default()
        };
        const ROF: u8 = 0b0000_0001;
        let taught = teach::teach(&scene, &demo, ROF, &config, &teach_config, |_| {}).unwrap();
        let seconds: Vec<f64> = taught.rounds.iter().map(|r| r.takeover_s).collect();
        assert!(seconds[0] > 0.0, "the teacher never took over: {seconds:?}");
        assert!(seconds[0] < teach_config.budget_s, "{seconds:?}");
        assert!(seconds.iter().all(|&s| s == seconds[0]), "{seconds:?}");
    }

    /// On a fixed slice (the full set and four four-type subsets of the paper's reference),
    /// two rounds keep every success of round 0. Not a claim over all subsets: in the full
    /// run two rounds undo some successes (docs/teach.md). The slice must hold two round-0
    /// successes, or the test shows nothing.
    #[test]
    fn on_a_fixed_slice_two_rounds_of_corrections_keep_every_round_zero_success() {
        let (world, geometry) = office();
        let scene = scene(&world, &geometry);
        let config = quick();
        let demo = sweep::demonstrate(&scene, Style::Left, Sense::Cw, &config).unwrap();
        // A fixed slice: the full set and four-type subsets of the paper's reference.
        let slice = [
            ALL_TYPES,
            0b0000_1111,
            0b0011_1100,
            0b1111_0000,
            0b0101_0101,
        ];
        let mut succeeded = 0;
        for bits in slice {
            let taught = teach::teach(
                &scene,
                &demo,
                bits,
                &config,
                &TeachConfig::default(),
                |_| {},
            )
            .unwrap();
            let success: Vec<bool> = taught.rounds.iter().map(|r| r.result.success).collect();
            eprintln!("{}: {success:?}", sweep::subset_name(bits));
            if success[0] {
                succeeded += 1;
                assert!(
                    success.iter().all(|&s| s),
                    "{}: {success:?}",
                    sweep::subset_name(bits)
                );
            }
        }
        assert!(
            succeeded >= 2,
            "only {succeeded} of the slice succeed at round 0"
        );
    }

    #[test]
    fn teaching_gives_the_same_rounds_on_any_thread_count() {
        let (world, geometry) = office();
        let scene = scene(&world, &geometry);
        let config = quick();
        let demo = sweep::demonstrate(&scene, Style::Centre, Sense::Ccw, &config).unwrap();
        let demos = [demo];
        let jobs: Vec<Job> = [ALL_TYPES, 0b0011_0101, 0b0000_0111]
            .iter()
            .map(|&bits| Job { demo: 0, bits })
            .collect();
        let teach_config = TeachConfig {
            rounds: 1,
            ..TeachConfig::default()
        };
        let on = |threads| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let rounds = pool
                .install(|| {
                    teach::teach_jobs(&scene, &demos, &jobs, &config, &teach_config, None, || {})
                })
                .unwrap();
            serde_json::to_string(&rounds).unwrap()
        };
        assert_eq!(on(1), on(2));
    }

    #[test]
    fn taught_controllers_judged_again_in_their_own_world_transfer_wherever_they_succeed() {
        let (world, geometry) = office();
        let scene = scene(&world, &geometry);
        let config = quick();
        let demo = sweep::demonstrate(&scene, Style::Centre, Sense::Cw, &config).unwrap();
        let carried = [experiment::verdict::carried_to(&demo, &scene, &config).unwrap()];
        let demos = [demo];
        let jobs = [Job {
            demo: 0,
            bits: ALL_TYPES,
        }];
        let to = teach::TransferTo {
            scene: &scene,
            demos: &carried,
        };
        let rounds = teach::teach_jobs(
            &scene,
            &demos,
            &jobs,
            &config,
            &TeachConfig::default(),
            Some(to),
            || {},
        )
        .unwrap();
        assert!(
            rounds[0].iter().any(|r| r.result.success),
            "nothing succeeded to carry"
        );
        for r in &rounds[0] {
            let expected = r.result.success.then_some(true);
            assert_eq!(r.transferred, expected, "round {}", r.round);
        }
    }

    #[test]
    fn a_budget_that_is_no_time_is_refused() {
        let (world, geometry) = office();
        let scene = scene(&world, &geometry);
        let config = quick();
        let demo = sweep::demonstrate(&scene, Style::Left, Sense::Cw, &config).unwrap();
        for budget_s in [0.0, -1.0, f64::NAN] {
            let bad = TeachConfig {
                budget_s,
                ..TeachConfig::default()
            };
            let err = teach::teach(&scene, &demo, ALL_TYPES, &config, &bad, |_| {})
                .unwrap_err()
                .to_string();
            assert!(err.contains("takeover budget"), "{err}");
        }
    }
}
