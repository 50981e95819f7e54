//! The controller: primitives in use, their parameters and the network's nodes, and its
//! JSON file `bfuse-controller/1` (documented in `docs/controller-format.md`).
//!
//! File keys and defaults: `format` (required, `"bfuse-controller/1"`), `description`
//! (optional), `primitives` (required, non-empty), `dmax_m` (2.0), `hysteresis_m` (0.0),
//! `min_steps` (10), `nodes` (required, non-empty), `cycle` (false: the last node's goal,
//! when met, hands back to the first; written only when true); per node `goal` (null/absent =
//! none) and
//! `bacs` (required, may be empty); per BAC `weights` (required) and `steps` (absent =
//! hand-set, always trusted).
//!
//! [`parse_controller`] never panics, whatever the bytes; each refusal is a
//! [`ControllerError`] whose message starts with the place in the file, e.g.
//! `nodes[0].bacs["ROF+AO_L"].weights[1]: negative weight -0.2`. This module reads and
//! writes bytes only; the caller decides where they come from and go.

mod read;
mod write;

pub use read::{parse_controller, parse_goal};

use crate::bac::BacKeyError;
use crate::evaluator::{PreconditionError, PrimitiveConfig};
use crate::fusion::{FusionPrimitive, WeightsError};
use crate::goal::InvalidGoal;
use crate::primitive::{Primitive, PrimitiveSet, UnknownPrimitiveError};

/// The format tag this crate reads and writes.
pub const CONTROLLER_FORMAT: &str = "bfuse-controller/1";

/// A complete controller: what a behavior network runs.
#[derive(Debug, Clone, PartialEq)]
pub struct Controller {
    description: Option<String>,
    config: PrimitiveConfig,
    nodes: Vec<FusionPrimitive>,
    cycle: bool,
}

impl Controller {
    /// A controller from its nodes (in network order), which must all use the same primitives
    /// and `min_steps`. Checks the parameters: `dmax` positive and finite, `hysteresis` in
    /// [0, `dmax`), goals' parameters in range, at least one node and one primitive.
    pub fn new(
        config: PrimitiveConfig,
        nodes: Vec<FusionPrimitive>,
    ) -> Result<Controller, ControllerError> {
        let Some(first) = nodes.first() else {
            return Err(ControllerError::new("nodes", ControllerErrorKind::NoNodes));
        };
        if first.primitives().is_empty() {
            return Err(ControllerError::new(
                "primitives",
                ControllerErrorKind::NoPrimitives,
            ));
        }
        if let Err(e) = config.check() {
            let (place, value, requirement) = match e {
                PreconditionError::Dmax(value) => ("dmax_m", value, "a positive number of metres"),
                PreconditionError::Hysteresis { hysteresis, .. } => (
                    "hysteresis_m",
                    hysteresis,
                    "metres, at least 0 and below dmax_m",
                ),
            };
            let kind = ControllerErrorKind::OutOfRange { value, requirement };
            return Err(ControllerError::new(place, kind));
        }
        for (i, node) in nodes.iter().enumerate() {
            if node.primitives() != first.primitives() || node.min_steps() != first.min_steps() {
                return Err(ControllerError::new(
                    format!("nodes[{i}]"),
                    ControllerErrorKind::NodeMismatch {
                        primitives: node.primitives(),
                        min_steps: node.min_steps(),
                        expected_primitives: first.primitives(),
                        expected_min_steps: first.min_steps(),
                    },
                ));
            }
            if let Some(Err(invalid)) = node.goal().map(|g| g.check()) {
                return Err(ControllerError::new(
                    format!("nodes[{i}].goal.{}", invalid.field),
                    ControllerErrorKind::Goal(invalid),
                ));
            }
        }
        Ok(Controller {
            description: None,
            config,
            nodes,
            cycle: false,
        })
    }

    /// This controller with its nodes taken in a cycle (`cycle`): the last node's goal, when
    /// met, hands back to the first, as a sensed network's corridor and junction nodes do.
    pub fn with_cycle(mut self, cycle: bool) -> Controller {
        self.cycle = cycle;
        self
    }

    /// Whether the last node's goal hands back to the first.
    pub fn cycle(&self) -> bool {
        self.cycle
    }

    /// This controller with a free-text description (written to the file).
    pub fn with_description(mut self, description: impl Into<String>) -> Controller {
        self.description = Some(description.into());
        self
    }

    /// The mirror image of this controller (left ↔ right primitives, BACs, weights and
    /// goals' sides): in a mirrored world it drives the mirrored trajectory.
    pub fn mirrored(&self) -> Controller {
        Controller {
            description: self.description.clone(),
            config: self.config,
            nodes: self.nodes.iter().map(FusionPrimitive::mirrored).collect(),
            cycle: self.cycle,
        }
    }

    /// The free-text description, if any.
    pub fn description(&self) -> Option<&str> {
        self.description.as_deref()
    }

    /// The primitives' parameters.
    pub fn config(&self) -> PrimitiveConfig {
        self.config
    }

    /// The primitives in use (shared by all nodes).
    pub fn primitives(&self) -> PrimitiveSet {
        self.nodes[0].primitives()
    }

    /// Fewest training steps for a BAC to be trusted on its own (shared by all nodes).
    pub fn min_steps(&self) -> u64 {
        self.nodes[0].min_steps()
    }

    /// The nodes, in network order (never empty).
    pub fn nodes(&self) -> &[FusionPrimitive] {
        &self.nodes
    }

    /// The controller as a `bfuse-controller/1` file (pretty JSON, BACs in table-index
    /// order); [`parse_controller`] reads it back to an equal controller.
    pub fn to_json(&self) -> String {
        write::controller_json(self)
    }
}

/// A controller refused, and where in the file (or in the construction) the problem is.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{place}: {kind}")]
#[non_exhaustive]
pub struct ControllerError {
    place: String,
    kind: ControllerErrorKind,
}

impl ControllerError {
    fn new(place: impl Into<String>, kind: ControllerErrorKind) -> ControllerError {
        ControllerError {
            place: place.into(),
            kind,
        }
    }

    /// The place: a path such as `nodes[0].bacs["ROF+AO_L"].weights[1]`, `line 3, column 7`
    /// for malformed JSON, or `top level`.
    pub fn place(&self) -> &str {
        &self.place
    }

    /// What is wrong there.
    pub fn kind(&self) -> &ControllerErrorKind {
        &self.kind
    }
}

/// What is wrong at the place of a [`ControllerError`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ControllerErrorKind {
    /// Not JSON (or not UTF-8).
    #[error("malformed JSON: {0}")]
    Syntax(String),
    /// A value of the wrong JSON type.
    #[error("expected {expected}, found {found}")]
    WrongType {
        /// What the format wants.
        expected: &'static str,
        /// What the file has.
        found: &'static str,
    },
    /// A required key is absent.
    #[error("missing")]
    Missing,
    /// A key the format does not define.
    #[error("unknown key (valid here: {valid})")]
    UnknownKey {
        /// The keys valid at this place.
        valid: String,
    },
    /// The same key twice in one object.
    #[error("key given twice")]
    DuplicateKey,
    /// Another format or version.
    #[error("unsupported format {found:?} (this program reads {CONTROLLER_FORMAT:?})")]
    UnsupportedFormat {
        /// The `format` value found.
        found: String,
    },
    /// A name that is not a primitive.
    #[error(transparent)]
    UnknownPrimitive(UnknownPrimitiveError),
    /// A primitive listed twice in `primitives`.
    #[error("{0} is listed twice")]
    RepeatedPrimitive(Primitive),
    /// The `primitives` list is empty.
    #[error("no primitive in use")]
    NoPrimitives,
    /// A BAC key that cannot be read.
    #[error(transparent)]
    BacKey(BacKeyError),
    /// Weights refused for a BAC (primitive not in use, count, value, duplicate).
    #[error(transparent)]
    Weights(WeightsError),
    /// A weight that is not a number (`null`, which is how JSON writers spell NaN).
    #[error("weight is not a number (null)")]
    NotANumber,
    /// A number outside its allowed range.
    #[error("{value} is out of range ({requirement})")]
    OutOfRange {
        /// The value found.
        value: f64,
        /// What it must satisfy.
        requirement: &'static str,
    },
    /// An unknown goal kind.
    #[error("unknown goal kind {found:?} (valid: {})", read::GOAL_KINDS)]
    UnknownGoal {
        /// The kind found.
        found: String,
    },
    /// A goal parameter out of range.
    #[error(transparent)]
    Goal(InvalidGoal),
    /// The `nodes` list is empty.
    #[error("a controller needs at least one node")]
    NoNodes,
    /// Nodes that disagree on the primitives in use or `min_steps`.
    #[error(
        "node uses primitives [{primitives}] with min_steps {min_steps}, but the first node uses [{expected_primitives}] with min_steps {expected_min_steps}"
    )]
    NodeMismatch {
        /// This node's primitives.
        primitives: PrimitiveSet,
        /// This node's `min_steps`.
        min_steps: u64,
        /// The first node's primitives.
        expected_primitives: PrimitiveSet,
        /// The first node's `min_steps`.
        expected_min_steps: u64,
    },
}
