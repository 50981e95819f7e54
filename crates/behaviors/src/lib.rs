//! Behavior primitives, fusion primitives and the behavior network of bfuse (SPEC §3–4, §7).
//!
//! **This crate knows nothing of the simulator or of maps.** Its input is a
//! [`robot::Percept`]: range readings by angle from the front scanner and, optionally, from
//! the rear. Readings are taken by angular sector, never by index, so a 270° or 360° scanner
//! works unchanged. It reads and writes no files: controllers are parsed from and written to
//! bytes. The heading ⇄ command map is [`robot::HeadingMap`].
//!
//! The parts, in the order a step uses them:
//! - [`Primitive`], [`PrimitiveType`], [`PrimitiveSet`]: the 14 primitives under their paper
//!   names, their 8 types, and subsets selected by type (`PrimitiveSet::parse_types("ROF,AOS,AO")`).
//! - [`Evaluator`]: all 14 primitives on one percept, without allocating ([`Outputs`]).
//! - [`Bac`]: which primitives in use are active, as a table index and a readable key.
//! - [`FusionPrimitive`]: BAC → weights, the Hamming-nearest fallback, the fused heading.
//! - [`Goal`], [`BehaviorNetwork`]: nodes linked in order, each ending at its goal.
//! - [`Controller`], [`parse_controller`]: the whole controller and its JSON file.
//!
//! Invariants: **every primitive output and every fused vector is unit length or zero**;
//! **mirroring a scan left ↔ right swaps the L and R primitives and mirrors their vectors
//! bit for bit**; **no input bytes make [`parse_controller`] panic**.

mod bac;
mod controller;
mod evaluator;
mod fusion;
mod goal;
mod json;
mod network;
mod primitive;
mod vector;

pub use bac::{Bac, BacKeyError, EMPTY_BAC_KEY};
pub use controller::{
    CONTROLLER_FORMAT, Controller, ControllerError, ControllerErrorKind, parse_controller,
    parse_goal,
};
pub use evaluator::{Evaluator, Outputs, PreconditionError, PrimitiveConfig, PrimitiveOutput};
pub use fusion::{
    BacWeights, DEFAULT_MIN_STEPS, Fused, FusionPrimitive, ResolvedWeights, WeightsError,
    WeightsFrom,
};
pub use goal::{
    FRONT_BLOCKED_DISTANCE, FRONT_HALF_WIDTH_DEG, Goal, InvalidGoal, OPENING_HALF_WIDTH_DEG,
    OPENING_RANGE,
};
pub use network::{BehaviorNetwork, NetworkStep, StepContext};
pub use primitive::{
    Primitive, PrimitiveSet, PrimitiveType, SelectionError, Side, UnknownPrimitiveError,
    UnknownTypeError,
};
