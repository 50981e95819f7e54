//! The scripted teacher drives its style's circuit: every style and sense closes its lap
//! without touching a wall, on its side, and its turn rule alone picks the route.

use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use sim::{RobotParams, Simulator};
use teacher::{Imperfections, Style, Teacher, TeacherConfig};
use world::{Geometry, Sense, TurnRule, World};

/// What one lap looked like.
#[derive(Debug)]
struct Lap {
    closed: bool,
    seconds: f64,
    collisions: usize,
    max_off_centre_m: f64,
    /// Mean distance to the wall on the left / right (±90° beams, openings left out).
    left_m: f64,
    right_m: f64,
    /// The same with every reading kept (the paper's MLW / MRW).
    mlw_m: f64,
    mrw_m: f64,
}

fn lap(style: Style, sense: Sense, imperfections: Imperfections, seed: u64) -> Lap {
    let world = World::builtin("office").unwrap();
    let annotations = world.annotations.as_ref().unwrap();
    let geometry = Geometry::new(&world.map, true);
    let params = RobotParams::default();
    let config = TeacherConfig::new(style, sense, imperfections, &params);
    // The teacher's imperfections and the sensors draw from separate streams.
    let teacher_rng = Xoshiro256PlusPlus::seed_from_u64(seed ^ 0x7eac_4e12);
    let mut teacher = Teacher::new(&geometry, annotations, &config, teacher_rng).unwrap();
    let circuit = teacher.circuit().clone();
    let start = teacher.start_pose();
    let mut sim = Simulator::new(&geometry, params);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let length = circuit.length();
    let (mut progress, mut last_s) = (0.0, circuit.project([start.x, start.y]).0);
    let mut lap = Lap {
        closed: false,
        seconds: 0.0,
        collisions: 0,
        max_off_centre_m: 0.0,
        left_m: 0.0,
        right_m: 0.0,
        mlw_m: 0.0,
        mrw_m: 0.0,
    };
    let (mut all_left, mut all_right) = (Vec::new(), Vec::new());
    let (mut left, mut right) = (Vec::new(), Vec::new());
    let max_steps = 6000;
    let _ = sim::drive(&mut sim, &mut teacher, start, max_steps, &mut rng, |step| {
        let p = step.after.pose;
        let (s, off) = circuit.project([p.x, p.y]);
        let mut ds = s - last_s;
        if ds > length / 2.0 {
            ds -= length;
        } else if ds < -length / 2.0 {
            ds += length;
        }
        progress += ds;
        last_s = s;
        lap.max_off_centre_m = lap.max_off_centre_m.max(off);
        lap.collisions += usize::from(step.after.stalled);
        let laser = &step.readings.laser;
        let in_junction = annotations
            .junctions
            .iter()
            .any(|j| (p.x - j.centre[0]).hypot(p.y - j.centre[1]) < j.radius);
        all_left.push(laser[180]);
        all_right.push(laser[0]);
        if !in_junction {
            if laser[180] < 8.0 {
                left.push(laser[180]);
            }
            if laser[0] < 8.0 {
                right.push(laser[0]);
            }
        }
        if progress >= length {
            lap.closed = true;
            lap.seconds = step.after.time;
            return Err(());
        }
        Ok(())
    });
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    lap.left_m = mean(&left);
    lap.right_m = mean(&right);
    lap.mlw_m = mean(&all_left);
    lap.mrw_m = mean(&all_right);
    lap
}

const ALL: [(Style, Sense); 6] = [
    (Style::Left, Sense::Cw),
    (Style::Left, Sense::Ccw),
    (Style::Right, Sense::Cw),
    (Style::Right, Sense::Ccw),
    (Style::Centre, Sense::Cw),
    (Style::Centre, Sense::Ccw),
];

#[test]
fn each_style_closes_its_lap_on_its_side_without_touching_a_wall() {
    for (style, sense) in ALL {
        let lap = lap(style, sense, Imperfections::none(), 1);
        eprintln!("{style} {sense:?}: {lap:?}");
        assert!(lap.closed, "{style} {sense:?}: {lap:?}");
        assert_eq!(lap.collisions, 0, "{style} {sense:?}: {lap:?}");
        assert!(lap.max_off_centre_m < 1.9, "{style} {sense:?}: {lap:?}");
        match style {
            Style::Left => assert!(lap.left_m < lap.right_m - 1.0, "{lap:?}"),
            Style::Right => assert!(lap.right_m < lap.left_m - 1.0, "{lap:?}"),
            // Door recesses on one side and the diagonal's wide ends skew the means a little.
            Style::Centre => assert!((lap.left_m - lap.right_m).abs() < 0.75, "{lap:?}"),
        }
    }
}

#[test]
fn a_human_teacher_still_closes_its_lap_on_several_seeds() {
    for (style, sense) in ALL {
        for seed in 1..=3 {
            let lap = lap(style, sense, Imperfections::default(), seed);
            assert!(
                lap.closed && lap.collisions == 0,
                "{style} {sense:?} seed {seed}: {lap:?}"
            );
        }
    }
}

#[test]
fn each_style_s_turn_rule_alone_picks_its_route() {
    // The route is the circuit the rule traces: at every junction it passes, the branch it
    // leaves by is the leftmost (or rightmost) of the junction's annotated branches, seen from
    // the branch it came in by.
    let world = World::builtin("office").unwrap();
    let annotations = world.annotations.as_ref().unwrap();
    for (style, sense) in ALL {
        let rule = style.turn_rule(sense);
        let circuit = teacher::route(annotations, style, sense).unwrap();
        let n = circuit.waypoints.len();
        let mut junctions_met = 0;
        for i in 0..n {
            let (prev, here, next) = (
                circuit.waypoints[(i + n - 1) % n],
                circuit.waypoints[i],
                circuit.waypoints[(i + 1) % n],
            );
            let Some(j) = annotations
                .junctions
                .iter()
                .find(|j| (j.centre[0] - here[0]).hypot(j.centre[1] - here[1]) < 1e-6)
            else {
                continue;
            };
            junctions_met += 1;
            let back = (prev[1] - here[1]).atan2(prev[0] - here[0]).to_degrees();
            let out = (next[1] - here[1]).atan2(next[0] - here[0]).to_degrees();
            // Turning from the way back: the leftmost branch is the first met turning
            // clockwise from "back", the rightmost the first counter-clockwise.
            let turn_from_back = |b: f64| (back - b).rem_euclid(360.0);
            let others = j.branches_deg.iter().filter(|&&b| turn_from_back(b) > 1e-6);
            let chosen = match rule {
                TurnRule::Leftmost => others
                    .clone()
                    .min_by(|a, b| turn_from_back(**a).total_cmp(&turn_from_back(**b))),
                TurnRule::Rightmost => others
                    .clone()
                    .max_by(|a, b| turn_from_back(**a).total_cmp(&turn_from_back(**b))),
            };
            let chosen = *chosen.unwrap();
            assert!(
                ((chosen - out + 540.0).rem_euclid(360.0) - 180.0).abs() < 1e-6,
                "{style} {sense:?} at {}: rule takes {chosen}°, route goes {out}°",
                j.name
            );
        }
        assert!(
            junctions_met >= 3,
            "{style} {sense:?} meets {junctions_met} junctions"
        );
    }
}

mod watching {
    use super::*;
    use robot::Pose;
    use teacher::TakeoverRule;

    fn office_teacher<'g>(
        geometry: &'g Geometry,
        world: &World,
        style: Style,
    ) -> Teacher<'g, Xoshiro256PlusPlus> {
        let config = TeacherConfig::new(
            style,
            Sense::Cw,
            Imperfections::default(),
            &RobotParams::default(),
        );
        let rng = Xoshiro256PlusPlus::seed_from_u64(3);
        Teacher::new(geometry, world.annotations.as_ref().unwrap(), &config, rng).unwrap()
    }

    #[test]
    fn watching_changes_nothing_the_teacher_does() {
        let world = World::builtin("office").unwrap();
        let geometry = Geometry::new(&world.map, true);
        let mut plain = office_teacher(&geometry, &world, Style::Left);
        let mut watching = office_teacher(&geometry, &world, Style::Left);
        let mut pose = plain.start_pose();
        for _ in 0..300 {
            let _ = watching.watch(&Pose::new(pose.x + 0.3, pose.y - 0.2, pose.theta + 0.5));
            let a = plain.command(&pose);
            let b = watching.command(&pose);
            assert_eq!(a, b);
            pose = pose.advance(a, 0.1);
        }
    }

    #[test]
    fn the_teacher_takes_over_off_its_line_facing_a_wall_or_the_wrong_way_and_not_on_it() {
        let world = World::builtin("office").unwrap();
        let geometry = Geometry::new(&world.map, true);
        let teacher = office_teacher(&geometry, &world, Style::Centre);
        let rule = TakeoverRule::default();
        let on_line = teacher.start_pose();
        let watch = teacher.watch(&on_line);
        assert!(!rule.takes_over(&watch, false), "{watch:?}");
        assert!(rule.back_on_line(&watch), "{watch:?}");
        assert!(
            rule.takes_over(&watch, true),
            "a stalled robot is taken over"
        );
        let (sin, cos) = on_line.theta.sin_cos();
        let aside = Pose::new(on_line.x - 1.5 * sin, on_line.y + 1.5 * cos, on_line.theta);
        assert!(teacher.watch(&aside).off_line_m > 1.4);
        assert!(rule.takes_over(&teacher.watch(&aside), false));
        let turned = Pose::new(on_line.x, on_line.y, on_line.theta + 1.3);
        assert!(rule.takes_over(&teacher.watch(&turned), false));
        let back = Pose::new(on_line.x, on_line.y, on_line.theta + std::f64::consts::PI);
        assert!(teacher.watch(&back).wrong_way);
        // Facing the corridor's side wall, 2 m away on the centre line of a 4 m corridor:
        // closer than 0.6 m only after driving at it.
        let wall = Pose::new(
            on_line.x + 1.6 * -sin,
            on_line.y + 1.6 * cos,
            on_line.theta + std::f64::consts::FRAC_PI_2,
        );
        let w = teacher.watch(&wall);
        assert!(w.wall_ahead_m < 0.6, "{w:?}");
        assert!(rule.takes_over(&w, false));
    }
}
