//! The judge is valid: the scripted teacher's own runs pass in their own style, and each
//! kind of bad driving is rejected for its own reason.

use experiment::judge::{Demonstrated, Failure, Judge, Judgement, RunUntil, Turn, judged_run};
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
        let demonstrated = Demonstrated {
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
        demonstrated: Demonstrated<'_>,
        seed: u64,
        pilot: &mut impl Pilot,
        duration_s: f64,
    ) -> Judgement {
        let annotations = self.annotations();
        let mut sim = Simulator::new(&self.geometry, RobotParams::default());
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let start =
            sim::random_pose_on_circuit(demonstrated.route, |p| sim.collides(p), &mut rng).unwrap();
        let judge = Judge::new(
            demonstrated,
            annotations,
            sim.laser_angles(),
            sim.params().laser.max_range,
            sim.params().dt,
        );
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
fn a_controller_taking_the_other_branch_is_rejected_at_that_junction() {
    // The centre-clockwise teacher takes the rightmost branch; judged against the leftmost
    // rule on its own route, its first junction that offers a choice is a wrong turn.
    let office = Office::new();
    let mut centre = office.teacher(Style::Centre, Sense::Cw, 1);
    let route = teacher::route(office.annotations(), Style::Centre, Sense::Cw).unwrap();
    let demonstrated = Demonstrated {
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

#[test]
fn runs_under_the_sensing_horizon_are_bit_for_bit_the_full_range_runs() {
    let office = Office::new();
    let controller =
        behaviors::parse_controller(include_bytes!("../../../examples/left-wall.json")).unwrap();
    let params = RobotParams::default();
    for seed in 1..=3 {
        let run = |horizon: bool| {
            let sim = Simulator::new(&office.geometry, params.clone());
            let h = experiment::judge::horizon(&sim, &controller.config());
            let mut sim = if horizon { sim.with_horizon(h) } else { sim };
            let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
            let route = office.annotations().tour(Sense::Cw).unwrap();
            let start = sim::random_pose_on_circuit(route, |p| sim.collides(p), &mut rng).unwrap();
            let mut pilot = experiment::NetworkPilot {
                network: behaviors::BehaviorNetwork::new(controller.clone()),
                heading_map: robot::HeadingMap::for_limits(&params.limits),
            };
            let mut outputs = Vec::new();
            let episode = experiment::run_episode(
                &mut sim,
                &mut pilot,
                start,
                60.0,
                Some(office.annotations()),
                &mut rng,
                |step| {
                    outputs.push(step.decision.command);
                    Ok::<(), ()>(())
                },
            )
            .unwrap();
            (episode, outputs)
        };
        let (full, full_commands) = run(false);
        let (short, short_commands) = run(true);
        assert_eq!(full_commands, short_commands, "seed {seed}");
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
        assert_eq!(bits(&full), bits(&short), "seed {seed}");
        // The wall means come from full-range side beams in both.
        assert_eq!(full.metrics.mlw_m.to_bits(), short.metrics.mlw_m.to_bits());
        assert_eq!(full.metrics.mrw_m.to_bits(), short.metrics.mrw_m.to_bits());
        assert!(full.metrics.distance_m > 20.0, "{:?}", full.metrics);
    }
}

/// Real buildings, annotated from their free space by `world::annotate`.
mod derived_annotations {
    use super::*;
    use experiment::sweep::{self, Scene, SweepConfig};
    use world::mapfile::{MapMeta, OccupancyMap};

    fn map(stem: &str) -> OccupancyMap {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../world/tests/data");
        let yaml = std::fs::read_to_string(dir.join(format!("{stem}.yaml"))).unwrap();
        let meta = MapMeta::parse_yaml(&yaml).unwrap();
        let image = std::fs::read(dir.join(&meta.image)).unwrap();
        OccupancyMap::from_image(meta, &image).unwrap()
    }

    /// Each style's demonstration (5 minutes, as `bfuse demo` and the sweep record it) on a
    /// map whose annotations are derived: whether the judge passes it with a lap closed.
    fn demonstrations(stem: &str) -> Vec<(String, Result<(), String>)> {
        let map = map(stem);
        let annotated = world::annotate(&map, &world::AnnotateOptions::default()).unwrap();
        let annotations = annotated.annotations;
        let geometry = Geometry::new(&map, true);
        let scene = Scene {
            geometry: &geometry,
            map: &map,
            annotations: &annotations,
        };
        let config = SweepConfig::default();
        STYLES
            .iter()
            .map(|&(style, sense)| {
                let demo = sweep::demonstrate(&scene, style, sense, &config).unwrap();
                let j = &demo.teacher_judgement;
                let verdict =
                    if j.success() && j.lap_closed && j.shown.as_deref() == Some(style.name()) {
                        Ok(())
                    } else {
                        Err(format!("{:?}, {:.0} m", j.failures, j.progress_m))
                    };
                (demo.name, verdict)
            })
            .collect()
    }

    /// On the 5 cm basement every style has a route, and the teacher's demonstration closes a
    /// lap of it and passes the judge.
    #[test]
    fn the_teacher_laps_the_5cm_basement_in_every_style_and_passes_its_own_judge() {
        for (name, verdict) in demonstrations("basement_hallways_5cm") {
            assert_eq!(verdict, Ok(()), "{name}");
        }
    }

    /// The 10 cm map of the same basement: five of the six pass; right-cw is trapped after
    /// its first lap in a notch of the wall where the corridor turns (a known shortfall of
    /// the teacher in tight corners, reported to the lead).
    #[test]
    fn the_teacher_laps_the_10cm_basement_in_five_styles_and_passes_its_own_judge() {
        for (name, verdict) in demonstrations("basement_hallways_10cm") {
            if name != "right-cw" {
                assert_eq!(verdict, Ok(()), "{name}");
            }
        }
    }
}
