//! From a trace to what the estimators see (SPEC §5, §7): per step the active primitives'
//! vectors and the demonstrated heading; steps grouped by segment (goal events) and, within
//! a segment, by BAC, with the sub-segments (runs of one BAC) counted.

use behaviors::{Bac, Evaluator, Goal, PrimitiveConfig, PrimitiveSet, PrimitiveType};
use robot::HeadingMap;
use std::collections::BTreeMap;
use trace::{Demonstration, DemonstrationStep};

/// A step's data: what each active primitive proposed and what the demonstrator did.
#[derive(Debug, Clone, PartialEq)]
pub struct Sample {
    /// Seconds since the trace's start.
    pub time: f64,
    /// Unit vectors of the BAC's active primitives, in canonical order.
    pub vectors: Vec<[f64; 2]>,
    /// The demonstrated heading as a unit vector, robot frame (V_r of the paper).
    pub target: [f64; 2],
}

/// All the steps of one BAC within one segment.
#[derive(Debug, Clone, PartialEq)]
pub struct BacData {
    /// The BAC.
    pub bac: Bac,
    /// Its steps, in time order, across all its sub-segments.
    pub samples: Vec<Sample>,
    /// How many separate runs (sub-segments) of this BAC the steps come from.
    pub visits: usize,
}

/// One segment: the steps between two goal events, and the goal that ended it.
#[derive(Debug, Clone, PartialEq)]
pub struct Segment {
    /// The goal met at the segment's end (`None` for the last segment).
    pub goal: Option<Goal>,
    /// Its BACs, in table order.
    pub bacs: Vec<BacData>,
    /// Its sub-segments: runs of steps with one BAC.
    pub subsegments: usize,
}

/// Why a trace could not be turned into learning data.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum DataError {
    /// A goal event's JSON could not be read.
    #[error("goal event at {time:.1} s: {reason}")]
    BadEvent {
        /// Its time.
        time: f64,
        /// What is wrong.
        reason: String,
    },
    /// The primitives used need a sensor the trace lacks (ROR without rear readings).
    #[error("{primitives} cannot be evaluated on this trace: {reason}")]
    Unavailable {
        /// The primitives.
        primitives: String,
        /// Why.
        reason: String,
    },
}

/// How the trace is read into samples.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DataConfig {
    /// The primitives in use.
    pub primitives: PrimitiveSet,
    /// The primitives' parameters.
    pub primitive_config: PrimitiveConfig,
    /// Command → heading (the inverse of the controller's map).
    pub heading_map: HeadingMap,
}

/// A goal event of the trace, read.
fn goal_events(trace: &Demonstration) -> Result<Vec<(f64, Option<Goal>)>, DataError> {
    trace
        .events
        .iter()
        .map(|e| {
            let bad = |reason: String| DataError::BadEvent {
                time: e.time,
                reason,
            };
            let value: serde_json::Value =
                serde_json::from_str(&e.json).map_err(|err| bad(err.to_string()))?;
            let goal = match value.get("goal") {
                Some(g) if !g.is_null() => Some(
                    behaviors::parse_goal(g.to_string().as_bytes())
                        .map_err(|err| bad(err.to_string()))?,
                ),
                _ => None,
            };
            Ok((e.time, goal))
        })
        .collect()
}

/// Whether a step shows the demonstrator driving (not standing idle).
fn is_driving(step: &DemonstrationStep) -> bool {
    step.command.v.abs() > 1e-3 || step.command.omega.abs() > 1e-3
}

/// The trace's steps as segments of BAC data, and how many idle steps were left out.
pub fn segments(
    trace: &Demonstration,
    config: &DataConfig,
) -> Result<(Vec<Segment>, usize), DataError> {
    let ror = config
        .primitives
        .intersection(PrimitiveSet::from_types([PrimitiveType::Ror]));
    if !ror.is_empty() && trace.rear == trace::RearSource::Unavailable {
        return Err(DataError::Unavailable {
            primitives: "ROR".to_string(),
            reason: "the trace has no rear sonar and no laser beams beyond ±90°; leave ROR out of --types".to_string(),
        });
    }
    let events = goal_events(trace)?;
    let mut evaluator = Evaluator::new(config.primitive_config);
    let mut segments = Vec::new();
    let mut current: BTreeMap<usize, BacData> = BTreeMap::new();
    let mut subsegments = 0;
    let mut last_bac: Option<Bac> = None;
    let mut next_event = 0;
    let mut idle = 0;
    let finish = |bacs: BTreeMap<usize, BacData>, goal, subsegments| Segment {
        goal,
        bacs: bacs.into_values().collect(),
        subsegments,
    };
    for step in &trace.steps {
        // A goal met at or before this step ends the segment.
        while next_event < events.len() && events[next_event].0 <= step.time + 1e-9 {
            let goal = events[next_event].1;
            segments.push(finish(std::mem::take(&mut current), goal, subsegments));
            subsegments = 0;
            last_bac = None;
            next_event += 1;
        }
        let outputs = evaluator.evaluate(&step.percept);
        if !is_driving(step) {
            idle += 1;
            continue;
        }
        let bac = outputs.bac(config.primitives);
        let new_run = last_bac != Some(bac);
        subsegments += usize::from(new_run);
        let phi = config.heading_map.heading_from_omega(step.command.omega);
        let sample = Sample {
            time: step.time,
            vectors: bac.active().iter().map(|p| outputs.vector(p)).collect(),
            target: [phi.cos(), phi.sin()],
        };
        let entry = current
            .entry(bac.index(config.primitives))
            .or_insert_with(|| BacData {
                bac,
                samples: Vec::new(),
                visits: 0,
            });
        entry.visits += usize::from(new_run);
        entry.samples.push(sample);
        last_bac = Some(bac);
    }
    segments.push(finish(current, None, subsegments));
    Ok((segments, idle))
}
