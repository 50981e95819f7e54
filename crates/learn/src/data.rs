//! From traces to what the estimators see (SPEC §5, §7): per step the active primitives'
//! vectors and the demonstrated heading; steps grouped by segment (goal events) and, within
//! a segment, by BAC, with the sub-segments (runs of one BAC) counted.
//!
//! Several traces pool: segments are matched by goal order (the traces must meet the same
//! goals), and each (segment, BAC) gets the steps of every trace. A trace with takeover events
//! (`{"takeover": true}` … `{"takeover": false}`, a correction) teaches only while the
//! corrector drove: the steps before and between takeovers are its lead-in, evaluated (the
//! primitives' hysteresis needs them) but not learned from, since the learned controller drove
//! them. A demonstration that shows recoveries (`bfuse demo --recoveries`) marks its
//! perturbations (`{"perturbation": true}` … `{"perturbation": false}`): the steps between
//! are evaluated but not learned from, since the perturbation drove them, not the teacher; the
//! recovery after each is learned.
//!
//! With [`DataConfig::sensed_goals`], segments are cut where the laser sees a junction come
//! into sight and go out of it ([`Goal::junction`]), as a sensed network's two nodes take
//! turns at run time, and not by the trace's goal events: every corridor stretch pools into
//! the first segment, every junction stretch into the second. The step that meets a goal
//! belongs to the next segment, as the network fuses it with the next node.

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
    /// How many of its steps each trace gave, in the order the traces were given.
    pub sources: Vec<usize>,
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
    /// A trace of several meets other goals than the first: its segments match none.
    #[error(
        "trace {trace} meets the goals {found} but the first trace meets {expected}: traces are pooled segment by segment, in goal order, so they must meet the same goals"
    )]
    GoalsDiffer {
        /// Its position among the traces, from 1.
        trace: usize,
        /// The first trace's goals, as JSON.
        expected: String,
        /// This one's.
        found: String,
    },
    /// Something wrong in one trace of several.
    #[error("trace {trace}: {source}")]
    InTrace {
        /// Its position among the traces, from 1.
        trace: usize,
        /// What is wrong.
        source: Box<DataError>,
    },
}

/// What one trace gave to the pool.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct TraceShare {
    /// Steps learned from.
    pub steps: usize,
    /// Steps left out because the demonstrator stood still.
    pub idle: usize,
    /// Steps left out because no one took over (a correction's lead-in).
    pub lead_in: usize,
    /// Steps left out because a perturbation drove them (a demonstration of recoveries).
    pub perturbed: usize,
}

/// Several traces read into one set of segments.
#[derive(Debug, Clone, PartialEq)]
pub struct Pooled {
    /// The segments, each with the steps of every trace.
    pub segments: Vec<Segment>,
    /// What each trace gave, in order.
    pub traces: Vec<TraceShare>,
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
    /// Whether segments are cut by goals the laser sees (corridor and junction, in turn)
    /// rather than by the trace's goal events (issue 29's sensed goals; off, the paper's).
    pub sensed_goals: bool,
}

/// An event of a trace, read: a goal met (a segment ends), a takeover or a perturbation
/// starting or ending.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Event {
    Goal(Option<Goal>),
    Takeover(bool),
    Perturbation(bool),
}

/// The trace's events that matter to learning, read; others are skipped.
fn events(trace: &Demonstration) -> Result<Vec<(f64, Event)>, DataError> {
    let mut out = Vec::new();
    for e in &trace.events {
        let bad = |reason: String| DataError::BadEvent {
            time: e.time,
            reason,
        };
        let value: serde_json::Value =
            serde_json::from_str(&e.json).map_err(|err| bad(err.to_string()))?;
        let switch = |key: &str| {
            value.get(key).map(|v| {
                v.as_bool()
                    .ok_or_else(|| bad(format!("\"{key}\" is {v}, not true or false")))
            })
        };
        if let Some(on) = switch("takeover") {
            out.push((e.time, Event::Takeover(on?)));
        } else if let Some(on) = switch("perturbation") {
            out.push((e.time, Event::Perturbation(on?)));
        } else if value.get("goal").is_some() || value.get("goal_met").is_some() {
            let goal = match value.get("goal") {
                Some(g) if !g.is_null() => Some(
                    behaviors::parse_goal(g.to_string().as_bytes())
                        .map_err(|err| bad(err.to_string()))?,
                ),
                _ => None,
            };
            out.push((e.time, Event::Goal(goal)));
        }
    }
    Ok(out)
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
    let pooled = pool(std::slice::from_ref(trace), config)?;
    Ok((pooled.segments, pooled.traces[0].idle))
}

/// The steps of several traces pooled by (segment, BAC); segments are matched by goal order.
pub fn pool(traces: &[Demonstration], config: &DataConfig) -> Result<Pooled, DataError> {
    let in_trace = |index: usize| {
        move |e: DataError| match traces.len() {
            1 => e,
            _ => DataError::InTrace {
                trace: index + 1,
                source: Box::new(e),
            },
        }
    };
    let mut pooled = Pooled {
        segments: Vec::new(),
        traces: Vec::with_capacity(traces.len()),
    };
    let goals_of = |segments: &[Segment]| {
        let goals: Vec<String> = segments
            .iter()
            .filter_map(|s| s.goal.map(|g| g.to_json()))
            .collect();
        format!("[{}]", goals.join(", "))
    };
    for (index, trace) in traces.iter().enumerate() {
        let (segments, share) =
            one_trace(trace, index, traces.len(), config).map_err(in_trace(index))?;
        if index == 0 {
            pooled.segments = segments;
        } else {
            let same = segments.len() == pooled.segments.len()
                && segments
                    .iter()
                    .zip(&pooled.segments)
                    .all(|(a, b)| a.goal == b.goal);
            if !same {
                return Err(DataError::GoalsDiffer {
                    trace: index + 1,
                    expected: goals_of(&pooled.segments),
                    found: goals_of(&segments),
                });
            }
            for (into, from) in pooled.segments.iter_mut().zip(segments) {
                merge(into, from, config);
            }
        }
        pooled.traces.push(share);
    }
    Ok(pooled)
}

/// Adds `from`'s steps to `into`, a segment with the same goal.
fn merge(into: &mut Segment, from: Segment, config: &DataConfig) {
    let mut bacs: BTreeMap<usize, BacData> = std::mem::take(&mut into.bacs)
        .into_iter()
        .map(|b| (b.bac.index(config.primitives), b))
        .collect();
    for data in from.bacs {
        match bacs.entry(data.bac.index(config.primitives)) {
            std::collections::btree_map::Entry::Vacant(v) => {
                v.insert(data);
            }
            std::collections::btree_map::Entry::Occupied(mut o) => {
                let have = o.get_mut();
                have.samples.extend(data.samples);
                have.visits += data.visits;
                for (a, b) in have.sources.iter_mut().zip(data.sources) {
                    *a += b;
                }
            }
        }
    }
    into.bacs = bacs.into_values().collect();
    into.subsegments += from.subsegments;
}

/// One trace's segments; `index` of `count` traces (for the steps' sources).
fn one_trace(
    trace: &Demonstration,
    index: usize,
    count: usize,
    config: &DataConfig,
) -> Result<(Vec<Segment>, TraceShare), DataError> {
    let ror = config
        .primitives
        .intersection(PrimitiveSet::from_types([PrimitiveType::Ror]));
    if !ror.is_empty() && trace.rear == trace::RearSource::Unavailable {
        return Err(DataError::Unavailable {
            primitives: "ROR".to_string(),
            reason: "the trace has no rear sonar and no laser beams beyond ±90°; leave ROR out of --types".to_string(),
        });
    }
    let events = events(trace)?;
    // A correction teaches only while someone took over; a plain demonstration throughout.
    let mut taken_over = !events.iter().any(|(_, e)| matches!(e, Event::Takeover(_)));
    let mut perturbed = false;
    let mut evaluator = Evaluator::new(config.primitive_config);
    let mut segments = Vec::new();
    let mut current: BTreeMap<usize, BacData> = BTreeMap::new();
    let mut subsegments = 0;
    let mut last_bac: Option<Bac> = None;
    let mut next_event = 0;
    let mut in_junction = false;
    let mut share = TraceShare::default();
    let finish = |bacs: BTreeMap<usize, BacData>, goal, subsegments| Segment {
        goal,
        bacs: bacs.into_values().collect(),
        subsegments,
    };
    for step in &trace.steps {
        // An event at or before this step: a goal met ends the segment.
        while next_event < events.len() && events[next_event].0 <= step.time + 1e-9 {
            match events[next_event].1 {
                Event::Goal(_) if config.sensed_goals => {}
                Event::Goal(goal) => {
                    segments.push(finish(std::mem::take(&mut current), goal, subsegments));
                    subsegments = 0;
                    last_bac = None;
                }
                Event::Takeover(on) => {
                    taken_over = on;
                    last_bac = None;
                }
                Event::Perturbation(on) => {
                    perturbed = on;
                    last_bac = None;
                }
            }
            next_event += 1;
        }
        let sensed = Goal::junction(!in_junction);
        if config.sensed_goals && sensed.is_met(&step.percept, None, 0.0) {
            segments.push(finish(
                std::mem::take(&mut current),
                Some(sensed),
                subsegments,
            ));
            subsegments = 0;
            last_bac = None;
            in_junction = !in_junction;
        }
        let outputs = evaluator.evaluate(&step.percept);
        if !taken_over {
            share.lead_in += 1;
            continue;
        }
        if perturbed {
            share.perturbed += 1;
            continue;
        }
        if !is_driving(step) {
            share.idle += 1;
            continue;
        }
        share.steps += 1;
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
                sources: vec![0; count],
            });
        entry.visits += usize::from(new_run);
        entry.sources[index] += 1;
        entry.samples.push(sample);
        last_bac = Some(bac);
    }
    segments.push(finish(current, None, subsegments));
    if config.sensed_goals {
        segments = corridor_and_junction(segments, config);
    }
    Ok((segments, share))
}

/// Sensed segments, alternately corridor and junction, pooled into one of each (or the
/// corridor alone if no junction came into sight), each with the goal that ends it.
fn corridor_and_junction(segments: Vec<Segment>, config: &DataConfig) -> Vec<Segment> {
    let mut pooled: Vec<Segment> = Vec::with_capacity(2);
    for (i, segment) in segments.into_iter().enumerate() {
        if i < 2 {
            pooled.push(segment);
        } else {
            merge(&mut pooled[i % 2], segment, config);
        }
    }
    if pooled.len() == 2 {
        pooled[0].goal = Some(Goal::junction(true));
        pooled[1].goal = Some(Goal::junction(false));
    }
    pooled
}
