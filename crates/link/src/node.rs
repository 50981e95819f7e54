//! A ROS node of either kind, chosen and configured from the ROS environment (a lookup the
//! caller passes: this crate reads no environment), so bad settings fail before it connects.

use crate::{EnvironmentError, Link, LinkError, Ros1Node, Ros1Options, Ros2Node, Ros2Options};

/// A ROS node's settings, checked, not yet connected.
#[derive(Debug, Clone)]
pub enum RosTarget {
    /// A ROS 1 node.
    Ros1(Ros1Options),
    /// A ROS 2 node.
    Ros2(Ros2Options),
}

/// A connected node of either kind; ROS 1's also answers parameters.
pub enum RosNode {
    /// A ROS 1 node.
    Ros1(Ros1Node),
    /// A ROS 2 node.
    Ros2(Box<Ros2Node>),
}

/// The ROS a flag asks for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RosVersion {
    /// ROS 1.
    Ros1,
    /// ROS 2.
    Ros2,
}

impl RosTarget {
    /// The node `name`: on the ROS `asked` for, else ROS 1 where a master is named
    /// (`ROS_MASTER_URI`), else ROS 2; its settings from `var`.
    pub fn choose(
        asked: Option<RosVersion>,
        name: &str,
        var: impl Fn(&str) -> Option<String>,
    ) -> Result<RosTarget, EnvironmentError> {
        let version = asked.unwrap_or(if var("ROS_MASTER_URI").is_some() {
            RosVersion::Ros1
        } else {
            RosVersion::Ros2
        });
        Ok(match version {
            RosVersion::Ros1 => RosTarget::Ros1(Ros1Options::from_environment(name, var)),
            RosVersion::Ros2 => RosTarget::Ros2(Ros2Options::from_environment(name, var)?),
        })
    }

    /// Joins the robot's network.
    pub fn connect(self) -> Result<RosNode, LinkError> {
        Ok(match self {
            RosTarget::Ros1(o) => RosNode::Ros1(Ros1Node::new(o)?),
            RosTarget::Ros2(o) => RosNode::Ros2(Box::new(Ros2Node::new(o)?)),
        })
    }
}

impl RosNode {
    /// The node as a [`Link`].
    pub fn link(&self) -> &dyn Link {
        match self {
            RosNode::Ros1(n) => n,
            RosNode::Ros2(n) => &**n,
        }
    }

    /// Whether the robot runs on simulated time: ROS 1's `/use_sim_time` parameter; ROS 2
    /// has no parameter server to ask, so the caller's `ros2_flag` says.
    pub fn uses_sim_time(&self, ros2_flag: bool) -> Result<bool, LinkError> {
        Ok(match self {
            RosNode::Ros1(n) => n.get_param("/use_sim_time")?.unwrap_or(false),
            RosNode::Ros2(_) => ros2_flag,
        })
    }

    /// Tells the robot's other nodes to run on simulated time (ROS 1's `/use_sim_time`;
    /// ROS 2's nodes are told by their own parameter).
    pub fn announce_sim_time(&self) -> Result<(), LinkError> {
        match self {
            RosNode::Ros1(n) => n.set_param("/use_sim_time", true),
            RosNode::Ros2(_) => Ok(()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_named_master_means_ros1_unless_a_flag_says_otherwise() {
        let master = |k: &str| (k == "ROS_MASTER_URI").then(|| "http://m:11311".to_string());
        let none = |_: &str| None;
        let ros1 = |t: RosTarget| matches!(t, RosTarget::Ros1(_));
        assert!(ros1(RosTarget::choose(None, "n", master).unwrap()));
        assert!(!ros1(RosTarget::choose(None, "n", none).unwrap()));
        let asked = Some(RosVersion::Ros2);
        assert!(!ros1(RosTarget::choose(asked, "n", master).unwrap()));
        assert!(ros1(
            RosTarget::choose(Some(RosVersion::Ros1), "n", none).unwrap()
        ));
    }
}
