//! The behavior network: nodes in order, goals, fallback reporting.

use crate::support::*;
use behaviors::{BehaviorNetwork, StepContext, WeightsFrom, parse_controller};
use robot::Pose;

/// A corridor 1.2 m from the left wall, and the same place with the left wall open.
fn corridor() -> robot::Percept {
    laser_percept(&[side_wall(1.2), side_wall(-2.8)])
}

fn left_opening() -> robot::Percept {
    let mut p = corridor();
    for r in &mut p.front.readings {
        if r.angle > 70f64.to_radians() {
            r.range = MAX_RANGE;
        }
    }
    p
}

fn network(nodes: &str) -> BehaviorNetwork {
    let text = format!(
        r#"{{"format": "bfuse-controller/1", "primitives": ["AOS_L", "AOS_R", "AO_L", "AO_R"],
            "nodes": {nodes}}}"#
    );
    BehaviorNetwork::new(parse_controller(text.as_bytes()).unwrap())
}

fn at(time: f64) -> StepContext {
    StepContext { time, pose: None }
}

#[test]
fn moves_on_when_the_goal_is_met_and_stays_in_the_last_node() {
    let mut net = network(
        r#"[{"goal": {"kind": "opening_left"}, "bacs": {"AOS_L+AOS_R+AO_L": {"weights": [1, 1, 1]}}},
            {"goal": {"kind": "front_blocked"}, "bacs": {"AOS_L+AOS_R+AO_L": {"weights": [0, 1, 0]}}}]"#,
    );
    let first = net.step(&corridor(), &at(0.0));
    assert_eq!((first.node, first.goal_met), (0, false));
    assert_eq!(net.step(&corridor(), &at(0.1)).node, 0);
    let switch = net.step(&left_opening(), &at(0.2));
    assert!(switch.goal_met);
    assert_eq!(
        switch.node, 1,
        "the step that meets the goal is fused by the next node"
    );
    // Node 1 weighs only AOS_R: the heading points right.
    assert!(switch.heading[1] < 0.0, "{:?}", switch.heading);
    // The last node's goal is met (a wall ahead) but there is nowhere to go.
    let blocked = laser_percept(&[front_wall(0.6)]);
    let last = net.step(&blocked, &at(0.3));
    assert!(last.goal_met);
    assert_eq!(last.node, 1);
    assert_eq!(net.node(), 1);
    net.reset();
    assert_eq!(net.node(), 0);
}

#[test]
fn a_cycle_hands_the_last_node_back_to_the_first() {
    let text = r#"{"format": "bfuse-controller/1", "primitives": ["AOS_L", "AOS_R", "AO_L", "AO_R"],
        "cycle": true,
        "nodes": [{"goal": {"kind": "junction_in_sight"}, "bacs": {}},
                  {"goal": {"kind": "junction_out_of_sight"}, "bacs": {}}]}"#;
    let controller = parse_controller(text.as_bytes()).unwrap();
    assert!(controller.cycle());
    assert_eq!(
        parse_controller(controller.to_json().as_bytes()).unwrap(),
        controller
    );
    let mut net = BehaviorNetwork::new(controller);
    let nodes: Vec<usize> = [
        corridor(),
        left_opening(),
        left_opening(),
        corridor(),
        left_opening(),
    ]
    .iter()
    .enumerate()
    .map(|(i, percept)| net.step(percept, &at(0.1 * i as f64)).node)
    .collect();
    // Corridor, then the junction node while the opening is in sight, then back.
    assert_eq!(nodes, [0, 1, 1, 0, 1]);
}

#[test]
fn time_goals_count_from_entering_the_node() {
    let mut net = network(
        r#"[{"goal": {"kind": "time", "seconds": 1.0}, "bacs": {}},
            {"goal": {"kind": "time", "seconds": 1.0}, "bacs": {}},
            {"bacs": {}}]"#,
    );
    let nodes: Vec<usize> = (0..35)
        .map(|i| net.step(&corridor(), &at(10.0 + 0.1 * f64::from(i))).node)
        .collect();
    // Node 0 from t = 10.0 until 11.0, node 1 from 11.0 until 12.0, then node 2.
    assert_eq!(nodes[9], 0);
    assert_eq!(nodes[10], 1);
    assert_eq!(nodes[19], 1);
    assert_eq!(nodes[20], 2);
    assert_eq!(nodes[34], 2);
}

#[test]
fn region_goals_need_a_pose() {
    let mut net = network(
        r#"[{"goal": {"kind": "region", "x_m": 5, "y_m": 0, "radius_m": 1}, "bacs": {}},
            {"bacs": {}}]"#,
    );
    assert_eq!(net.step(&corridor(), &at(0.0)).node, 0);
    let far = StepContext {
        time: 0.1,
        pose: Some(Pose::new(0.0, 0.0, 0.0)),
    };
    assert_eq!(net.step(&corridor(), &far).node, 0);
    let near = StepContext {
        time: 0.2,
        pose: Some(Pose::new(4.5, 0.5, 0.0)),
    };
    assert_eq!(net.step(&corridor(), &near).node, 1);
}

#[test]
fn steps_report_fallbacks_and_zero_fusion() {
    let mut net =
        network(r#"[{"bacs": {"AOS_L+AOS_R+AO_L": {"weights": [1, 1, 1], "steps": 50}}}]"#);
    let own = net.step(&corridor(), &at(0.0));
    assert_eq!(own.fused.bac.to_string(), "AOS_L+AOS_R+AO_L");
    assert!(!own.used_fallback());
    // A wall on both sides makes AO_R active too: an unseen BAC, one flip away.
    let narrow = laser_percept(&[side_wall(1.2), side_wall(-1.2)]);
    let step = net.step(&narrow, &at(0.1));
    assert!(step.used_fallback());
    assert_eq!(
        step.fused.weights_from,
        WeightsFrom::Neighbour(behaviors::Bac::parse_key("AOS_L+AOS_R+AO_L").unwrap())
    );
    // All weights zero: nothing to steer by, so straight on — and said so.
    let mut idle = network(r#"[{"bacs": {"AOS_L+AOS_R+AO_L": {"weights": [0, 0, 0]}}}]"#);
    let step = idle.step(&corridor(), &at(0.0));
    assert!(step.went_straight_on_zero());
    assert_eq!(step.heading, [1.0, 0.0]);
    // The step's outputs are all there for a trace.
    assert_eq!(idle.outputs().iter().count(), 14);
}
