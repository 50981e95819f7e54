//! The judge is valid: the scripted teacher's own runs pass in their own style, and each
//! kind of bad driving is rejected for its own reason.

use experiment::judge::{Failure, Judge, Judgement, RunUntil, Task, Turn, judged_run};
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use robot::{Command, Percept};
use sim::{Decision, Pilot, RobotParams, RobotState, Simulator};
use teacher::{Imperfections, Style, Teacher, TeacherConfig};
use world::{Geometry, Sense, TurnRule, World};

use experiment::sweep::DEMONSTRATIONS as STYLES;

struct Office {
    world: World,
    geometry: Geometry,
}

impl Office {
    fn new() -> Office {
        let world = World::builtin("office").unwrap();
        let geometry = Geometry::new(&world.map, true);
        Office { world, geometry }
    }

    /// Judges `pilot` from a random start on the route of (`style`, `sense`), against that
    /// demonstration.
    fn judge(
        &self,
        style: Style,
        sense: Sense,
        seed: u64,
        pilot: &mut impl Pilot,
        duration_s: f64,
    ) -> Judgement {
        let route = teacher::route(self.annotations(), style, sense).unwrap();
        let demonstrated = Task {
            style,
            rule: style.turn_rule(sense),
            route,
        };
        self.judge_against(demonstrated, seed, pilot, duration_s)
    }

    fn annotations(&self) -> &world::Annotations {
        self.world.annotations.as_ref().unwrap()
    }

    /// Judges `pilot` from a random start on the demonstrated route.
    fn judge_against(
        &self,
        demonstrated: Task<'_>,
        seed: u64,
        pilot: &mut impl Pilot,
        duration_s: f64,
    ) -> Judgement {
        let annotations = self.annotations();
        let mut sim = Simulator::new(&self.geometry, RobotParams::default());
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let start =
            sim::random_pose_on_circuit(demonstrated.route, |p| sim.collides(p), &mut rng).unwrap();
        let judge = Judge::for_simulator(demonstrated, annotations, &sim);
        judged_run(
            &mut sim,
            pilot,
            start,
            duration_s,
            judge,
            RunUntil::Decided,
            &mut rng,
        )
    }

    fn teacher(&self, style: Style, sense: Sense, seed: u64) -> Teacher<'_, Xoshiro256PlusPlus> {
        let config = TeacherConfig::new(
            style,
            sense,
            Imperfections::default(),
            &RobotParams::default(),
        );
        Teacher::new(
            &self.geometry,
            self.world.annotations.as_ref().unwrap(),
            &config,
            Xoshiro256PlusPlus::seed_from_u64(seed ^ 0x5eed),
        )
        .unwrap()
    }
}

#[test]
fn the_teacher_s_own_runs_pass_in_their_own_style() {
    let office = Office::new();
    for (style, sense) in STYLES {
        for seed in 1..=20 {
            let mut teacher = office.teacher(style, sense, seed);
            let j = office.judge(style, sense, seed, &mut teacher, 120.0);
            assert!(j.success(), "{style} {sense:?} seed {seed}: {j:?}");
            assert_eq!(j.shown.as_deref(), Some(style.name()));
            assert!(j.passes.iter().all(|p| p.correct()) && !j.passes.is_empty());
            // docs/experiment.md: the human-like teacher stays below 9 sign changes a minute,
            // well under the judge's 20.
            assert!(
                j.oscillations_per_min < 9.0,
                "{style} {sense:?} seed {seed}: {j:?}"
            );
        }
    }
}

/// Always the same command.
struct Fixed(Command);

impl Pilot for Fixed {
    fn decide(&mut self, _: &Percept, _: &RobotState) -> Decision {
        Decision {
            command: self.0,
            ..Decision::default()
        }
    }
}

/// A good driver whose turn rate is pushed left and right in turn, a second each way.
struct Wobbly<P>(P);

impl<P: Pilot> Pilot for Wobbly<P> {
    fn decide(&mut self, percept: &Percept, state: &RobotState) -> Decision {
        let mut decision = self.0.decide(percept, state);
        let side = if (state.steps / 10).is_multiple_of(2) {
            1.0
        } else {
            -1.0
        };
        decision.command.omega += side * 0.8;
        decision
    }
}

/// A driver that says it ran on a neighbour's weights at every step (or at none).
struct Claiming<P>(P, bool);

impl<P: Pilot> Pilot for Claiming<P> {
    fn decide(&mut self, percept: &Percept, state: &RobotState) -> Decision {
        Decision {
            used_fallback: self.1,
            ..self.0.decide(percept, state)
        }
    }
}

/// ARCHITECTURE: the judge never sees the controller. It once counted the pilot's fallback
/// claims into its own verdict's metrics; now the runner (`judged_run`) counts them.
#[test]
fn the_judge_s_verdict_does_not_depend_on_what_the_pilot_says_of_its_weights() {
    let office = Office::new();
    let route = teacher::route(office.annotations(), Style::Left, Sense::Cw).unwrap();
    let demonstrated = Task {
        style: Style::Left,
        rule: Style::Left.turn_rule(Sense::Cw),
        route,
    };
    let judged_by_hand = |claim: bool| {
        let mut sim = Simulator::new(&office.geometry, RobotParams::default());
        let mut judge = Judge::for_simulator(demonstrated, office.annotations(), &sim);
        let mut pilot = Claiming(office.teacher(Style::Left, Sense::Cw, 2), claim);
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(2);
        let ([x, y], heading) = route.point_at(1.0);
        let start = robot::Pose::new(x, y, heading);
        let _ = sim::drive(&mut sim, &mut pilot, start, 300, &mut rng, |step| {
            judge.observe(step);
            Ok::<(), ()>(())
        });
        format!("{:?}", judge.finish(30.0))
    };
    assert_eq!(judged_by_hand(true), judged_by_hand(false));
    // The runner still reports the share, from the pilot's decisions.
    let mut claiming = Claiming(office.teacher(Style::Left, Sense::Cw, 2), true);
    let j = office.judge(Style::Left, Sense::Cw, 2, &mut claiming, 30.0);
    assert_eq!(j.metrics.fallback_share, 1.0);
}

fn reasons(j: &Judgement) -> Vec<&'static str> {
    j.failures.iter().map(Failure::reason).collect()
}

#[test]
fn a_controller_that_drives_into_a_wall_is_rejected_for_its_stall_and_stopped_there() {
    let office = Office::new();
    let mut straight = Fixed(Command { v: 0.5, omega: 0.0 });
    let j = office.judge(Style::Left, Sense::Cw, 3, &mut straight, 120.0);
    assert_eq!(reasons(&j).first(), Some(&"stall"), "{j:?}");
    assert!(j.stopped_early && j.metrics.duration_s < 60.0, "{j:?}");
}

#[test]
fn a_controller_spinning_in_place_is_rejected() {
    let office = Office::new();
    let mut spin = Fixed(Command { v: 0.0, omega: 1.0 });
    let j = office.judge(Style::Left, Sense::Cw, 1, &mut spin, 120.0);
    assert_eq!(reasons(&j).first(), Some(&"spin"), "{j:?}");
    assert!(
        j.metrics.duration_s <= 10.0,
        "stopped at the first full turn: {j:?}"
    );
}

#[test]
fn a_controller_that_stands_still_is_rejected_as_trapped() {
    let office = Office::new();
    let mut still = Fixed(Command { v: 0.0, omega: 0.0 });
    let j = office.judge(Style::Left, Sense::Cw, 1, &mut still, 120.0);
    assert_eq!(reasons(&j).first(), Some(&"trap"), "{j:?}");
}

#[test]
fn an_oscillating_controller_is_rejected_though_it_keeps_its_route() {
    let office = Office::new();
    let mut wobbly = Wobbly(office.teacher(Style::Left, Sense::Cw, 1));
    let j = office.judge(Style::Left, Sense::Cw, 1, &mut wobbly, 120.0);
    assert!(reasons(&j).contains(&"oscillation"), "{j:?}");
    assert!(j.oscillations_per_min > 40.0, "{j:?}");
}

#[test]
fn a_centre_follower_is_rejected_as_a_left_wall_follower_on_the_same_route() {
    // Centre counter-clockwise and left-follow counter-clockwise take the same turns.
    let office = Office::new();
    let mut centre = office.teacher(Style::Centre, Sense::Ccw, 1);
    let j = office.judge(Style::Left, Sense::Ccw, 1, &mut centre, 120.0);
    assert_eq!(reasons(&j), ["wrong_style"], "{j:?}");
    assert_eq!(j.shown.as_deref(), Some("centre"));
}

#[test]
fn a_run_that_meets_no_junction_is_rejected_however_well_it_drives() {
    // The teacher for 20 s from random starts: some runs reach a junction, some do not.
    let office = Office::new();
    let (mut with, mut without) = (0, 0);
    for seed in 1..=30 {
        let mut teacher = office.teacher(Style::Left, Sense::Cw, seed);
        let j = office.judge(Style::Left, Sense::Cw, seed, &mut teacher, 20.0);
        let passed = j.passes.iter().any(|p| p.correct());
        assert_eq!(
            reasons(&j).contains(&"no_junction"),
            !passed,
            "seed {seed}: {j:?}"
        );
        if passed {
            with += 1;
        } else {
            without += 1;
        }
    }
    assert!(
        with > 0 && without > 0,
        "{with} runs met a junction, {without} did not"
    );
}

#[test]
fn a_controller_taking_the_other_branch_is_rejected_at_that_junction() {
    // The centre-clockwise teacher takes the rightmost branch; judged against the leftmost
    // rule on its own route, its first junction that offers a choice is a wrong turn.
    let office = Office::new();
    let mut centre = office.teacher(Style::Centre, Sense::Cw, 1);
    let route = teacher::route(office.annotations(), Style::Centre, Sense::Cw).unwrap();
    let demonstrated = Task {
        style: Style::Centre,
        rule: TurnRule::Leftmost,
        route,
    };
    let j = office.judge_against(demonstrated, 1, &mut centre, 120.0);
    assert_eq!(reasons(&j).first(), Some(&"wrong_turn"), "{j:?}");
    let wrong = j.passes.iter().find(|p| !p.correct()).unwrap();
    assert_eq!(wrong.taken, Turn::Right, "{j:?}");
    assert!(j.stopped_early);
}

/// A controller with all 14 primitives (every type, ROR and the rear sonar included) and a
/// near/far band, so the horizon must cover `dmax` plus the hysteresis.
const EVERY_TYPE: &str = r#"{
  "format": "bfuse-controller/1",
  "primitives": ["ROF", "ROR", "AOS_L", "AOS_R", "AO_L", "AO_R", "ROT_L", "ROT_R",
                 "RONT_L", "RONT_R", "RON_L", "RON_R", "AON_L", "AON_R"],
  "hysteresis_m": 0.2,
  "nodes": [{ "goal": null, "bacs": {
    "ROF+ROR+AOS_L+AOS_R+AO_L+AO_R+ROT_L+ROT_R+RONT_L+RONT_R+RON_L+RON_R+AON_L+AON_R":
      { "weights": [0.3, 0.2, 0.5, 0.3, 0.1, 0.05, 0.4, 0.1, 0.2, 0.05, 0.1, 0.1, 0.05, 0.05] }
  } }]
}"#;

/// Every primitive's vector (as bits), whether it is active and available, and the BAC over
/// all 14: what the behaviors make of one percept.
fn behaviors_of(evaluator: &mut behaviors::Evaluator, percept: &Percept) -> Vec<u64> {
    let outputs = evaluator.evaluate(percept);
    let mut seen: Vec<u64> = outputs
        .iter()
        .flat_map(|o| {
            [
                o.vector[0].to_bits(),
                o.vector[1].to_bits(),
                u64::from(o.active) | u64::from(o.available) << 1,
            ]
        })
        .collect();
    let bac = outputs.bac(behaviors::PrimitiveSet::ALL);
    seen.push(bac.index(behaviors::PrimitiveSet::ALL) as u64);
    seen
}

#[test]
fn runs_under_the_sensing_horizon_are_bit_for_bit_the_full_range_runs() {
    let office = Office::new();
    let controllers = [
        include_str!("../../../examples/left-wall.json"),
        include_str!("../../../examples/left-then-right.json"),
        EVERY_TYPE,
    ]
    .map(|text| behaviors::parse_controller(text.as_bytes()).unwrap());
    let params = RobotParams::default();
    // Which primitives were active at some step of some run: the comparison must have met
    // each of them at work, the rear sonar's ROR included.
    let mut met = behaviors::PrimitiveSet::EMPTY;
    for (c, controller) in controllers.iter().enumerate() {
        for (seed, sense) in [(1, Sense::Cw), (2, Sense::Ccw), (3, Sense::Cw)] {
            let run = |horizon: bool| {
                let sim = Simulator::new(&office.geometry, params.clone());
                let h = experiment::judge::horizon(&sim, &controller.config());
                let mut sim = if horizon { sim.with_horizon(h) } else { sim };
                let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
                let route = office.annotations().tour(sense).unwrap();
                let start =
                    sim::random_pose_on_circuit(route, |p| sim.collides(p), &mut rng).unwrap();
                let mut pilot = experiment::NetworkPilot {
                    network: behaviors::BehaviorNetwork::new(controller.clone()),
                    heading_map: robot::HeadingMap::for_limits(&params.limits),
                };
                let mut evaluator = behaviors::Evaluator::new(controller.config());
                let mut steps = Vec::new();
                let episode = experiment::run_episode(
                    &mut sim,
                    &mut pilot,
                    start,
                    60.0,
                    Some(office.annotations()),
                    &mut rng,
                    |step| {
                        let c = step.decision.command;
                        let mut seen = behaviors_of(&mut evaluator, step.percept);
                        seen.extend([c.v.to_bits(), c.omega.to_bits()]);
                        steps.push(seen);
                        Ok::<(), ()>(())
                    },
                )
                .unwrap();
                (episode, steps)
            };
            let (full, full_steps) = run(false);
            let (short, short_steps) = run(true);
            let what = format!("controller {c}, seed {seed}");
            assert_eq!(full_steps.len(), short_steps.len(), "{what}");
            for (i, (a, b)) in full_steps.iter().zip(&short_steps).enumerate() {
                assert_eq!(a, b, "{what}: step {i}: primitives, BAC or command differ");
            }
            let bits = |e: &experiment::Episode| -> Vec<[u64; 3]> {
                e.states
                    .iter()
                    .map(|s| {
                        [
                            s.pose.x.to_bits(),
                            s.pose.y.to_bits(),
                            s.pose.theta.to_bits(),
                        ]
                    })
                    .collect()
            };
            assert_eq!(bits(&full), bits(&short), "{what}");
            // The wall means come from full-range side beams in both.
            assert_eq!(full.metrics.mlw_m.to_bits(), short.metrics.mlw_m.to_bits());
            assert_eq!(full.metrics.mrw_m.to_bits(), short.metrics.mrw_m.to_bits());
            for step in &full_steps {
                for (k, p) in behaviors::Primitive::ALL.into_iter().enumerate() {
                    if step[3 * k + 2] & 1 == 1 {
                        met = met.with(p);
                    }
                }
            }
        }
    }
    assert_eq!(
        met,
        behaviors::PrimitiveSet::ALL,
        "some primitive was never active in the runs compared"
    );
}

/// Real buildings, annotated from their free space by `world::annotate`.
mod derived_annotations {
    use super::*;
    use experiment::sweep::{self, Scene, SweepConfig};
    use world::mapfile::{MapMeta, OccupancyMap};

    /// The vendored maps (`crates/world/tests/data`).
    const MAPS: [&str; 5] = [
        "basement_hallways_5cm",
        "basement_hallways_10cm",
        "hospital_section",
        "hospital",
        "autolab",
    ];

    fn map(stem: &str) -> OccupancyMap {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../world/tests/data");
        let yaml = std::fs::read_to_string(dir.join(format!("{stem}.yaml"))).unwrap();
        let meta = MapMeta::parse_yaml(&yaml).unwrap();
        let image = std::fs::read(dir.join(&meta.image)).unwrap();
        OccupancyMap::from_image(meta, &image).unwrap()
    }

    /// Issue 28: no route or circuit of `bfuse world annotate` passes through an obstacle,
    /// on any vendored map (three SLAM-like line drawings, two SLAM maps). Every point of
    /// every segment, sampled at half a cell: a corridor-graph circuit keeps the annotator's
    /// clearance, less its simplification (2 cells, at least 0.1 m) and a cell of rounding;
    /// a follower's route keeps the robot's half-width (its footprint never touched a wall),
    /// less its 0.1 m simplification and a cell.
    #[test]
    fn every_route_and_circuit_lies_in_free_space_with_the_robot_s_clearance() {
        let options = world::AnnotateOptions::default();
        let half_width = RobotParams::default().body.width / 2.0;
        for stem in MAPS {
            let map = map(stem);
            let annotated = world::annotate(&map, &options).unwrap();
            let geometry = Geometry::read(&map, &world::read_cells(&map, options.unknown));
            let routes = experiment::routes::route_set(&geometry, &annotated);
            let cell = map.meta.resolution;
            let circuits = annotated
                .annotations
                .circuits
                .iter()
                .chain(&routes.circuits);
            let mut checked = 0;
            for circuit in circuits {
                let least = match circuit.traced_by {
                    None => options.clearance_m - (2.0 * cell).max(0.1) - cell,
                    Some(_) => half_width - 0.1 - cell,
                };
                for (a, b) in circuit.segments() {
                    let steps = (((b[0] - a[0]).hypot(b[1] - a[1])) / (cell / 2.0)).ceil() as usize;
                    for i in 0..=steps {
                        let t = i as f64 / steps.max(1) as f64;
                        let p = [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])];
                        let clearance = geometry.clearance(p);
                        assert!(
                            clearance >= least,
                            "{stem}: {} passes ({:.2}, {:.2}) {clearance:.2} m from a wall, under {least:.2} m",
                            circuit.name,
                            p[0],
                            p[1]
                        );
                        checked += 1;
                    }
                }
            }
            assert!(checked > 1000, "{stem}: {checked} points");
        }
    }

    /// Regression (issue 28): on hospital_section the left-wall route (a follower's 195 m loop,
    /// into the north corridor's dead end and out again) made the judge call the teacher
    /// trapped where it turned round the dead end: back within a metre of where it was 20 s
    /// before, though 8 m on along its route. The first of the judge's seed-1 starts is that
    /// one (14.24, 3.17, heading east).
    #[test]
    fn a_u_turn_round_a_dead_end_on_the_route_is_not_a_trap() {
        let map = map("hospital_section");
        let options = world::AnnotateOptions::default();
        let mut annotated = world::annotate(&map, &options).unwrap();
        let geometry = Geometry::read(&map, &world::read_cells(&map, options.unknown));
        annotated.annotations.circuits =
            experiment::routes::route_set(&geometry, &annotated).circuits;
        let scene = Scene {
            geometry: &geometry,
            map: &map,
            annotations: &annotated.annotations,
        };
        let on = experiment::verdict::RouteRuns {
            style: Style::Left,
            sense: Sense::Cw,
            runs: 1,
            seed: 1,
            duration_s: 120.0,
        };
        let runs = experiment::verdict::judge_teacher_on_route(&scene, &on).unwrap();
        let start = runs[0].start;
        assert!(
            (start[0] - 14.24).abs() < 0.01 && (start[1] - 3.17).abs() < 0.01,
            "{start:?}"
        );
        let j = &runs[0].judgement;
        assert!(
            j.failures.iter().all(|f| f.reason() != "trap"),
            "{:?}, {:.1} m along the route",
            j.failures,
            j.progress_m
        );
        assert!(j.progress_m > 8.0, "it went on along its route: {j:?}");
    }

    /// Each style's demonstration (5 minutes, as `bfuse demo` and the sweep record it) on a
    /// map whose annotations are derived: whether the judge passes it with a lap closed.
    /// The teacher's six demonstrations on the vendored map `stem`, recorded with each of
    /// `seeds`, and whether the judge passes each (named `style-sense seed N`).
    fn demonstrations(stem: &str, seeds: &[u64]) -> Vec<(String, Result<(), String>)> {
        let map = map(stem);
        let annotated = world::annotate(&map, &world::AnnotateOptions::default()).unwrap();
        let annotations = annotated.annotations;
        let geometry = Geometry::new(&map, true);
        let scene = Scene {
            geometry: &geometry,
            map: &map,
            annotations: &annotations,
        };
        let runs = seeds.iter().flat_map(|&seed| {
            STYLES
                .iter()
                .map(move |&(style, sense)| (seed, style, sense))
        });
        runs.map(|(seed, style, sense)| {
            let config = SweepConfig {
                demo_seed: seed,
                ..SweepConfig::default()
            };
            let demo = sweep::demonstrate(&scene, style, sense, &config).unwrap();
            let j = &demo.teacher_judgement;
            let verdict = if j.success() && j.lap_closed && j.shown.as_deref() == Some(style.name())
            {
                Ok(())
            } else {
                Err(format!("{:?}, {:.0} m", j.failures, j.progress_m))
            };
            (format!("{} seed {seed}", demo.name), verdict)
        })
        .collect()
    }

    /// On both basement maps (5 cm and 10 cm cells) every style has a route, and the
    /// teacher's demonstration closes a lap of it and passes the judge, with seeds 1–10: no
    /// teacher setting was calibrated on these maps, so every seed is held out. On the 10 cm
    /// map right-cw was once trapped where the corridor turns (29.4, 34.3): its line at the
    /// right wall's distance ran through a small box standing in the corner.
    #[test]
    fn the_teacher_laps_both_basements_in_every_style_and_passes_its_own_judge() {
        let seeds: Vec<u64> = (1..=10).collect();
        for stem in ["basement_hallways_5cm", "basement_hallways_10cm"] {
            for (name, verdict) in demonstrations(stem, &seeds) {
                assert_eq!(verdict, Ok(()), "{stem} {name}");
            }
        }
    }

    /// In `hospital_section` the four block circuits pass through doors 0.85 m wide into
    /// rooms: the teacher goes through each door's middle, closes laps and passes its own
    /// judge (it was trapped at the first door, its line drawn through the door's frame).
    /// The two tours (left-cw, right-ccw), round both blocks through passages 1.9–2.7 m wide
    /// with a door or a corner every 2–3 m, pass too: there the wall follower keeps close
    /// watch on its wall (`teacher::CLOSE_WATCH_M`), calibrated on seeds 1–3. Those seeds
    /// show only that the calibration holds; the held-out seeds 4–12 are the evidence, and
    /// there the teacher passes in 7 of 9 in three styles (docs/annotate.md): below the 4 of
    /// 5 the judge asks of a controller, which this test does not hide.
    #[test]
    fn the_teacher_laps_the_hospital_blocks_through_their_narrow_doors_and_passes_its_own_judge() {
        let calibrated = demonstrations("hospital_section", &[1, 2, 3]);
        assert_eq!(calibrated.len(), 18);
        for (name, verdict) in calibrated {
            assert_eq!(verdict, Ok(()), "calibration seed: {name}");
        }
        let held_out: Vec<u64> = (4..=12).collect();
        let verdicts = demonstrations("hospital_section", &held_out);
        for (style, sense) in STYLES {
            let name = sweep::demo_name(style, sense);
            let passed = verdicts
                .iter()
                .filter(|(n, v)| n.starts_with(&format!("{name} ")) && v.is_ok())
                .count();
            // The rate measured on 2026-12-20, when the close watch was calibrated: a teacher
            // change that loses a held-out seed fails here.
            assert!(passed >= 7, "{name}: {passed} of 9 held-out seeds pass");
        }
    }
}
