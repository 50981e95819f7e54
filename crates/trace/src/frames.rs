//! The robot's pose in the map from a bag's transforms: the chain `map → … → base_link` (or
//! `base_footprint`) composed from `/tf` (a localiser's map → odom, odometry's odom →
//! base_link) and `/tf_static`, at each scan's stamp.
//!
//! Each transform in force is the latest at or before the stamp; a `/tf` transform older than
//! [`MAX_TF_AGE_S`] no longer counts, so a localiser that stopped gives no pose rather than
//! a stale one. ROS 1 frame names (`/map`) read as ROS 2 ones (`map`). A child frame keeps
//! the parent it first came with, as tf allows one parent per frame.

use crate::msgs::{self, Nanos, Pose2, TransformIn};
use robot::Pose;
use std::collections::BTreeMap;

/// The oldest `/tf` transform, seconds, still in force at a scan: several periods of a
/// localiser or odometry publishing at 5–50 Hz.
pub const MAX_TF_AGE_S: f64 = 1.0;

/// The frame a pose is wanted in.
const MAP: &str = "map";

/// The robot's frames, the first found in the tree counting.
const BASES: [&str; 2] = ["base_link", "base_footprint"];

/// One child frame's transform from its parent over time.
struct Edge {
    parent: String,
    /// Stamps and transforms, sorted by stamp; a static one sits at stamp 0.
    series: Vec<(Nanos, Pose2)>,
    is_static: bool,
}

/// The transforms of a bag, to look the robot up in the map.
pub(crate) struct FrameTree {
    edges: BTreeMap<String, Edge>,
}

fn frame_name(name: &str) -> &str {
    name.strip_prefix('/').unwrap_or(name)
}

impl FrameTree {
    /// The tree of `statics` (from `/tf_static`) and `dynamics` (from `/tf`, with the stamps
    /// to use: the header's, or the log time where it was left at zero).
    pub(crate) fn new(statics: &[TransformIn], dynamics: &[(Nanos, TransformIn)]) -> FrameTree {
        let mut edges: BTreeMap<String, Edge> = BTreeMap::new();
        let fixed = statics.iter().map(|t| (0, t, true));
        let moving = dynamics.iter().map(|(stamp, t)| (*stamp, t, false));
        for (stamp, t, is_static) in fixed.chain(moving) {
            let edge = edges
                .entry(frame_name(&t.child).to_string())
                .or_insert_with(|| Edge {
                    parent: frame_name(&t.parent).to_string(),
                    series: Vec::new(),
                    is_static,
                });
            if edge.parent == frame_name(&t.parent) && edge.is_static == is_static {
                edge.series.push((stamp, t.pose));
            }
        }
        for edge in edges.values_mut() {
            edge.series.sort_by_key(|(t, _)| *t);
        }
        FrameTree { edges }
    }

    /// The robot's pose in the map at `stamp`, if a chain of transforms in force links them.
    pub(crate) fn robot_in_map(&self, stamp: Nanos) -> Option<Pose> {
        BASES.iter().find_map(|base| self.in_map(base, stamp))
    }

    fn in_map(&self, frame: &str, stamp: Nanos) -> Option<Pose> {
        let max_age = msgs::nanos(MAX_TF_AGE_S);
        let mut pose = Pose2 {
            x: 0.0,
            y: 0.0,
            yaw: 0.0,
        };
        let mut frame = frame;
        // At most one step per edge: a cycle in a corrupt bag ends here, not in a loop.
        for _ in 0..=self.edges.len() {
            if frame == MAP {
                return Some(Pose::new(pose.x, pose.y, robot::wrap_angle(pose.yaw)));
            }
            let edge = self.edges.get(frame)?;
            let i = edge.series.partition_point(|&(s, _)| s <= stamp);
            let (at, transform) = *edge.series.get(i.checked_sub(1)?)?;
            if !edge.is_static && stamp - at > max_age {
                return None;
            }
            pose = compose(transform, pose);
            frame = &edge.parent;
        }
        None
    }
}

/// `child`, given in a frame whose pose in its parent is `t`, expressed in the parent.
fn compose(t: Pose2, child: Pose2) -> Pose2 {
    let (s, c) = t.yaw.sin_cos();
    Pose2 {
        x: t.x + c * child.x - s * child.y,
        y: t.y + s * child.x + c * child.y,
        yaw: t.yaw + child.yaw,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    fn transform(stamp: Nanos, parent: &str, child: &str, x: f64, y: f64, yaw: f64) -> TransformIn {
        TransformIn {
            stamp,
            parent: parent.to_string(),
            child: child.to_string(),
            pose: Pose2 { x, y, yaw },
            flipped: false,
        }
    }

    const SECOND: Nanos = 1_000_000_000;

    fn close(a: Pose, b: Pose) -> bool {
        (a.x - b.x).abs() < 1e-9
            && (a.y - b.y).abs() < 1e-9
            && robot::wrap_angle(a.theta - b.theta).abs() < 1e-9
    }

    #[test]
    fn a_localiser_s_map_to_odom_and_odometry_compose_into_the_map_pose() {
        // AMCL-like: the odom frame sits at (10, 5) turned 90° in the map; the robot is 1 m
        // ahead along odom's x, turned 90° more.
        let dynamics = [
            (
                SECOND,
                transform(SECOND, "/map", "/odom", 10.0, 5.0, FRAC_PI_2),
            ),
            (
                SECOND,
                transform(SECOND, "odom", "base_footprint", 1.0, 0.0, FRAC_PI_2),
            ),
        ];
        let tree = FrameTree::new(&[], &dynamics);
        let pose = tree.robot_in_map(SECOND + SECOND / 2).unwrap();
        assert!(
            close(pose, Pose::new(10.0, 6.0, std::f64::consts::PI)),
            "{pose:?}"
        );
    }

    #[test]
    fn static_links_count_at_every_stamp_and_the_latest_transform_rules() {
        let statics = [transform(0, "map", "odom", 2.0, 0.0, 0.0)];
        let dynamics = [
            (
                SECOND,
                transform(SECOND, "odom", "base_link", 1.0, 0.0, 0.0),
            ),
            (
                2 * SECOND,
                transform(2 * SECOND, "odom", "base_link", 3.0, 0.0, 0.0),
            ),
        ];
        let tree = FrameTree::new(&statics, &dynamics);
        assert!(
            tree.robot_in_map(SECOND / 2).is_none(),
            "before any odometry"
        );
        assert!(close(
            tree.robot_in_map(SECOND).unwrap(),
            Pose::new(3.0, 0.0, 0.0)
        ));
        assert!(close(
            tree.robot_in_map(2 * SECOND).unwrap(),
            Pose::new(5.0, 0.0, 0.0)
        ));
    }

    #[test]
    fn a_stale_transform_or_a_broken_chain_gives_no_pose() {
        let dynamics = [
            (SECOND, transform(SECOND, "map", "odom", 0.0, 0.0, 0.0)),
            (
                SECOND,
                transform(SECOND, "odom", "base_link", 0.0, 0.0, 0.0),
            ),
            (
                5 * SECOND,
                transform(5 * SECOND, "odom", "base_link", 1.0, 0.0, 0.0),
            ),
        ];
        let tree = FrameTree::new(&[], &dynamics);
        assert!(
            tree.robot_in_map(5 * SECOND).is_none(),
            "map → odom is 4 s old"
        );
        let odometry_only = FrameTree::new(&[], &dynamics[1..]);
        assert!(odometry_only.robot_in_map(SECOND).is_none());
    }

    #[test]
    fn a_cycle_of_frames_ends() {
        let dynamics = [
            (
                SECOND,
                transform(SECOND, "odom", "base_link", 0.0, 0.0, 0.0),
            ),
            (
                SECOND,
                transform(SECOND, "base_link", "odom", 0.0, 0.0, 0.0),
            ),
        ];
        let tree = FrameTree::new(&[], &dynamics);
        assert!(tree.robot_in_map(SECOND).is_none());
    }
}
