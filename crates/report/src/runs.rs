//! A simulated run drawn and tabled (`bfuse sim`, `bfuse run`, `bfuse primitives`): its
//! trajectory with the last laser scan and the robot where it ended, the active primitives'
//! headings at one pose, and its poses as CSV.

use draw::{Colour, Picture, Shape};
use robot::Pose;
use sim::{Readings, RobotState, Simulator};
use std::fmt::Write;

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
