//! The sighted law: the teacher drives as its style's [`Follower`] does, by what it sees,
//! on a route a follower traced (a map annotated from its free space), with a person's
//! imperfections: its wall distance biased and drifting, and walls ahead noticed late.

use crate::follow::{self, Ring};
use crate::follower::Follower;
use crate::human::Human;
use crate::{MIN_KEEP_M, TeacherConfig, WALL_SEARCH_M, Watch};
use rand::Rng;
use robot::{Command, Pose, wrap_angle};
use world::{Circuit, Geometry};

/// A wall ahead noticed late is turned from when it is this close, metres: nearer than the
/// law turns from it when it is noticed in time (about 1.4 m with the office's distances).
pub const LATE_WALL_M: f64 = 1.0;
/// A wall ahead within this is noticed, in time or late, metres.
const WALL_NOTICED_M: f64 = 3.0;

/// The sighted law's state.
#[derive(Debug, Clone)]
pub(crate) struct Sight<'g> {
    geometry: &'g Geometry,
    follower: Follower<'g>,
    /// Whether a wall is ahead within [`WALL_NOTICED_M`] (its noticing decided).
    wall_ahead: bool,
    /// While a wall ahead noticed late is approached: the heading kept, world frame.
    holding: Option<f64>,
}

impl<'g> Sight<'g> {
    /// The law of `config`'s style.
    pub(crate) fn new(geometry: &'g Geometry, config: &TeacherConfig) -> Self {
        Sight {
            geometry,
            follower: Follower::new(geometry, config),
            wall_ahead: false,
            holding: None,
        }
    }

    /// The command at `pose`, `human` driving.
    pub(crate) fn command<R: Rng>(&mut self, pose: &Pose, human: &mut Human<R>) -> Command {
        human.update(pose);
        let ring = self.follower.ring(pose);
        self.follower.observe(&ring);
        let keep = (self.follower.keep(human.bias(), &ring) - human.drift()).max(MIN_KEEP_M);
        let heading = match self.held_heading(pose, &ring, human) {
            Some(kept) => wrap_angle(kept - pose.theta),
            None => self.follower.heading(pose, &ring, keep),
        };
        let acted = human.act(heading);
        self.follower.command(pose, acted)
    }

    /// A wall ahead noticed late: on coming within [`WALL_NOTICED_M`] of a wall straight
    /// ahead into which the kept boundary runs (an inside corner, [`Ring::closed_ahead`]: at
    /// a junction with a branch on the kept side, keeping straight would miss the branch),
    /// decides whether it is noticed late; while one is, the heading to keep (world frame),
    /// until the wall is [`LATE_WALL_M`] away.
    fn held_heading<R: Rng>(
        &mut self,
        pose: &Pose,
        ring: &Ring,
        human: &mut Human<R>,
    ) -> Option<f64> {
        let ahead = ring.ahead();
        let near = ahead < WALL_NOTICED_M;
        if near && !self.wall_ahead {
            let late = human.chance(human.late_corners());
            let corner = ring.closed_ahead(self.follower.side());
            self.holding = (late && corner).then_some(pose.theta);
        }
        self.wall_ahead = near;
        if ahead < LATE_WALL_M || !near {
            self.holding = None;
        }
        self.holding
    }

    /// What the teacher sees of a robot at `pose` that someone else drives (see
    /// [`crate::Teacher::watch`]), `circuit` saying which way is forward.
    pub(crate) fn watch(&self, pose: &Pose, circuit: &Circuit, bias: f64) -> Watch {
        let ring = self.follower.ring(pose);
        let keep = self.follower.keep(bias, &ring);
        let (s, _) = circuit.project([pose.x, pose.y]);
        let (_, along) = circuit.point_at(s);
        Watch {
            off_line_m: self.follower.off_line(&ring, keep),
            heading_error_rad: follow::heading(&ring, self.follower.side(), keep)
                .map_or(0.0, f64::abs),
            wrong_way: wrap_angle(along - pose.theta).abs() > std::f64::consts::FRAC_PI_2,
            wall_ahead_m: self
                .geometry
                .cast([pose.x, pose.y], pose.theta, WALL_SEARCH_M),
            clearance_m: self.geometry.clearance([pose.x, pose.y]),
        }
    }
}
