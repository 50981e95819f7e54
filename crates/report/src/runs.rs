//! A simulated run in words, drawn and tabled (`bfuse sim`, `bfuse run`, `bfuse primitives`):
//! its figures, its trajectory with the last laser scan and the robot where it ended, the
//! primitives at one pose in words and their headings drawn, and its poses as CSV.

use crate::words::count;
use behaviors::{Outputs, PrimitiveSet};
use draw::{Colour, Picture, Shape};
use experiment::RunMetrics;
use robot::Pose;
use sim::{Readings, RobotState, Simulator};
use std::fmt::Write;
use teacher::perturb::Shown;
use world::Circuit;

/// A run with no steps: nothing to draw.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("nothing to draw: the run has no steps")]
pub struct NoSteps;

/// A run over `map`: the trajectory of `states` (a dot at the start), the last laser scan
/// (`last`, sensed by `sim`) and the robot where it ended.
pub fn picture<'m>(
    map: &'m world::OccupancyMap,
    title: String,
    sim: &Simulator,
    states: &[RobotState],
    last: &Readings,
) -> Result<Picture<'m>, NoSteps> {
    let (Some(first), Some(end)) = (states.first(), states.last()) else {
        return Err(NoSteps);
    };
    let mut pic = Picture::new(map);
    pic.title = title;
    pic.rays(
        end.pose.transform(sim.params().laser.offset),
        &laser_angles(sim, &end.pose),
        &last.laser,
    )
    .path(
        states.iter().map(|s| [s.pose.x, s.pose.y]).collect(),
        Colour::RED,
        0.08,
    )
    .push(Shape::Circle {
        centre: [first.pose.x, first.pose.y],
        radius: 0.25,
        colour: Colour::RED,
        filled: true,
    })
    .robot(&end.pose, &sim.params().body)
    .legend(Colour::RED, "trajectory (dot: start)")
    .legend(Colour::LASER, "final laser scan")
    .legend(Colour::ROBOT, "robot at the end");
    Ok(pic)
}

/// The robot at `pose` over `map` with its laser scan (`readings`, sensed by `sim`) and the
/// headings of the active primitives (`arrows`, robot frame) as 1.5 m arrows.
pub fn primitives_picture<'m>(
    map: &'m world::OccupancyMap,
    title: String,
    sim: &Simulator,
    pose: &Pose,
    readings: &Readings,
    arrows: &[[f64; 2]],
) -> Picture<'m> {
    let mut pic = Picture::new(map);
    pic.title = title;
    pic.rays(
        pose.transform(sim.params().laser.offset),
        &laser_angles(sim, pose),
        &readings.laser,
    );
    for v in arrows {
        let tip = pose.transform([1.5 * v[0], 1.5 * v[1]]);
        pic.path(vec![[pose.x, pose.y], tip], Colour::RED, 0.06);
    }
    pic.robot(pose, &sim.params().body)
        .legend(Colour::RED, "active primitives' headings (1.5 m arrows)")
        .legend(Colour::LASER, "laser scan");
    pic
}

/// A demonstration recorded, in a line: `name`, its `recorded` steps, distance and time along
/// `route` (and the laps that makes), stalls and wall means, and the `file` it went to.
pub fn demonstration_line(
    name: &str,
    recorded: u64,
    m: &RunMetrics,
    route: &Circuit,
    file: &str,
) -> String {
    format!(
        "{name}: {}, {:.1} m in {:.0} s along {} ({:.2} laps), {}, MLW {:.2} m, MRW {:.2} m → {file}",
        count(recorded, "step"),
        m.distance_m,
        m.duration_s,
        route.name,
        m.distance_m / route.length(),
        count(m.stalls, "stall"),
        m.mlw_m,
        m.mrw_m,
    )
}

/// The perturbations a demonstration of `recorded` steps showed (`--recoveries`), in a line.
pub fn recoveries_line(shown: &Shown, recorded: u64) -> String {
    format!(
        "  recoveries shown: {}, {} perturbed ({:.1}%, left out of learning), each followed by the teacher's recovery",
        count(shown.episodes, "perturbation"),
        count(shown.steps, "step"),
        100.0 * shown.steps as f64 / recorded.max(1) as f64
    )
}

/// A run's figures in a line: distance and time from `start`, stalls and refused moves, the
/// wall means and the share of steps on a neighbouring BAC's weights.
pub fn metrics_line(start: &Pose, m: &RunMetrics) -> String {
    format!(
        "{:.1} m in {:.1} s from ({:.2}, {:.2}, {:.1}°): {}, {} (refused moves), MLW {:.2} m, MRW {:.2} m, fallback {:.1}% of steps",
        m.distance_m,
        m.duration_s,
        start.x,
        start.y,
        start.theta.to_degrees(),
        count(m.stalls, "stall"),
        count(m.collisions, "collision"),
        m.mlw_m,
        m.mrw_m,
        100.0 * m.fallback_share
    )
}

/// The primitives of `types` at `pose` (`outputs`, with `dmax`): a header, then a line each,
/// active with its heading (degrees, robot frame: 0 ahead, + left), inactive or unavailable;
/// then the BAC they make.
pub fn primitives(pose: &Pose, dmax: f64, outputs: &Outputs, types: PrimitiveSet) -> String {
    let mut s = format!(
        "at ({:.2}, {:.2}, {:.1}°), dmax {dmax} m — headings in degrees, robot frame (0 = ahead, + = left)\n",
        pose.x,
        pose.y,
        pose.theta.to_degrees(),
    );
    for out in outputs.iter().filter(|o| types.contains(o.primitive)) {
        let state = if !out.available {
            "unavailable".to_string()
        } else if out.active {
            // Adding 0 turns a −0° into 0°.
            format!(
                "active   {:+7.1}",
                out.vector[1].atan2(out.vector[0]).to_degrees() + 0.0
            )
        } else {
            "inactive".to_string()
        };
        let _ = writeln!(s, "  {:<7} {state}", out.primitive.name());
    }
    let bac = outputs.bac(types);
    let _ = writeln!(s, "BAC {bac} (table index {})", bac.index(types));
    s
}

/// The laser's beam angles in the map's frame, for the robot at `pose`.
fn laser_angles(sim: &Simulator, pose: &Pose) -> Vec<f64> {
    sim.laser_angles().iter().map(|a| a + pose.theta).collect()
}

/// `states` as `bfuse sim --poses` writes them: a header, then a line per state (time,
/// pose with the heading in degrees, command, whether the move was refused).
pub fn poses_csv(states: &[RobotState]) -> String {
    let mut csv = String::from("t,x,y,theta_deg,v,omega,stalled\n");
    for s in states {
        let _ = writeln!(
            csv,
            "{:.1},{:.4},{:.4},{:.3},{:.4},{:.4},{}",
            s.time,
            s.pose.x,
            s.pose.y,
            s.pose.theta.to_degrees(),
            s.command.v,
            s.command.omega,
            u8::from(s.stalled)
        );
    }
    csv
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_run_with_no_steps_is_not_drawn() {
        let world = world::World::builtin("office").unwrap();
        let geometry = world::Geometry::new(&world.map, true);
        let sim = Simulator::new(&geometry, sim::RobotParams::default());
        let last = Readings::default();
        let drawn = picture(&world.map, String::new(), &sim, &[], &last);
        assert_eq!(drawn.err(), Some(NoSteps));
    }

    #[test]
    fn with_nothing_sensed_every_primitive_is_inactive_and_the_bac_empty() {
        let types = PrimitiveSet::parse_types("ROF,AO").unwrap();
        let pose = Pose::new(1.0, 2.0, 0.0);
        let text = primitives(&pose, 2.0, &Outputs::default(), types);
        let lines: Vec<&str> = text.lines().collect();
        let listed = lines.len() - 1;
        assert!(
            lines[0].starts_with("at (1.00, 2.00, 0.0°), dmax 2 m — "),
            "{text}"
        );
        assert!(listed >= 3, "{text}");
        assert!(
            lines[1..listed].iter().all(|l| l.ends_with(" inactive")),
            "{text}"
        );
        assert!(lines[listed].starts_with("BAC "), "{text}");
    }

    #[test]
    fn a_demonstration_s_perturbations_are_a_share_of_its_steps() {
        let shown = Shown {
            episodes: 2,
            steps: 30,
        };
        let line = recoveries_line(&shown, 600);
        assert!(
            line.starts_with("  recoveries shown: 2 perturbations, 30 steps perturbed (5.0%,"),
            "{line}"
        );
        assert!(recoveries_line(&Shown::default(), 0).contains("(0.0%"));
    }

    #[test]
    fn poses_are_tabled_a_line_each_after_the_header() {
        let mut stalled = RobotState::at(Pose::new(1.0, 2.0, std::f64::consts::FRAC_PI_2));
        stalled.stalled = true;
        let csv = poses_csv(&[RobotState::at(Pose::new(0.0, 0.0, 0.0)), stalled]);
        assert_eq!(
            csv,
            "t,x,y,theta_deg,v,omega,stalled\n\
             0.0,0.0000,0.0000,0.000,0.0000,0.0000,0\n\
             0.0,1.0000,2.0000,90.000,0.0000,0.0000,1\n"
        );
    }
}
