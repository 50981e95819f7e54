//! The behavior network: fusion-primitive nodes linked in order (SPEC §7, paper §III).
//!
//! A network runs a [`Controller`]. It starts at node 0. Each step it evaluates the
//! primitives, then checks the active node's goal; when the goal is met it moves on to the
//! next node (at most one node per step) and stays in the last node for good, or, in a
//! controller whose nodes cycle, moves back to the first. The step is fused by the node
//! active after that check. A node without a goal never hands over.

use crate::bac::Bac;
use crate::controller::Controller;
use crate::evaluator::{Evaluator, Outputs};
use crate::fusion::{Fused, ResolvedWeights};
use robot::{Percept, Pose};

/// What the caller knows besides the percept (in simulation: time and ground truth).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StepContext {
    /// Time of the step, seconds (any origin; only differences matter).
    pub time: f64,
    /// The robot's pose, if known; region goals are never met without it.
    pub pose: Option<Pose>,
}

/// The result of one network step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NetworkStep {
    /// The heading to drive, a unit vector in the robot frame: the fused vector, or straight
    /// ahead (1, 0) when fusion gave zero.
    pub heading: [f64; 2],
    /// The fusion result (its vector may be zero), the BAC and where the weights came from.
    pub fused: Fused,
    /// The node that fused this step.
    pub node: usize,
    /// Whether the goal of the node active before this step was met at this step.
    pub goal_met: bool,
}

impl NetworkStep {
    /// Whether the step ran on weights other than its own BAC's.
    pub fn used_fallback(&self) -> bool {
        self.fused.weights_from.is_fallback()
    }

    /// Whether fusion gave zero and the heading defaulted to straight ahead.
    pub fn went_straight_on_zero(&self) -> bool {
        self.fused.vector == [0.0, 0.0]
    }
}

/// A running behavior network.
#[derive(Debug, Clone)]
pub struct BehaviorNetwork {
    controller: Controller,
    evaluator: Evaluator,
    node: usize,
    /// When the active node became active; `None` before the first step.
    entered_at: Option<f64>,
    /// The last weights resolved, with their node and BAC: consecutive steps mostly share
    /// their BAC, and resolving it (table look-up, fallback) costs more than fusing.
    resolved: Option<(usize, Bac, ResolvedWeights)>,
}

impl BehaviorNetwork {
    /// A network at its first node.
    pub fn new(controller: Controller) -> BehaviorNetwork {
        BehaviorNetwork {
            evaluator: Evaluator::new(controller.config()),
            controller,
            node: 0,
            entered_at: None,
            resolved: None,
        }
    }

    /// The controller it runs.
    pub fn controller(&self) -> &Controller {
        &self.controller
    }

    /// The active node.
    pub fn node(&self) -> usize {
        self.node
    }

    /// Every primitive's result at the last step.
    pub fn outputs(&self) -> &Outputs {
        self.evaluator.outputs()
    }

    /// The weights the last step fused with: its BAC over the node's primitives and the
    /// weights resolved for it, with where they came from; `None` before the first step.
    pub fn last_weights(&self) -> Option<(Bac, &ResolvedWeights)> {
        self.resolved
            .as_ref()
            .map(|(_, bac, weights)| (*bac, weights))
    }

    /// Back to the first node, hysteresis state forgotten.
    pub fn reset(&mut self) {
        self.node = 0;
        self.entered_at = None;
        self.evaluator.reset();
    }

    /// One control step.
    pub fn step(&mut self, percept: &Percept, context: &StepContext) -> NetworkStep {
        let outputs = self.evaluator.evaluate(percept);
        let entered_at = *self.entered_at.get_or_insert(context.time);
        let nodes = self.controller.nodes();
        let goal_met = nodes[self.node]
            .goal()
            .is_some_and(|goal| goal.is_met(percept, context.pose, context.time - entered_at));
        let next = match self.node + 1 {
            next if next < nodes.len() => Some(next),
            _ if self.controller.cycle() => Some(0),
            _ => None,
        };
        if let (true, Some(next)) = (goal_met, next) {
            self.node = next;
            self.entered_at = Some(context.time);
        }
        let node = &nodes[self.node];
        let bac = outputs.bac(node.primitives());
        let (_, _, resolved) = match &mut self.resolved {
            Some(last) if last.0 == self.node && last.1 == bac => last,
            slot => slot.insert((self.node, bac, node.resolve(bac))),
        };
        let fused = node.fuse_with(outputs, bac, resolved);
        let heading = if fused.vector == [0.0, 0.0] {
            [1.0, 0.0]
        } else {
            fused.vector
        };
        NetworkStep {
            heading,
            fused,
            node: self.node,
            goal_met,
        }
    }
}
