//! From traces to a controller: segment (pooling several traces by goal order), estimate
//! every (segment, BAC), assemble the network, and report what was learned, from which trace,
//! and how well it fits.

use crate::data::{self, BacData, DataConfig, DataError, Segment};
use crate::estimator::{Estimate, Estimator};
use crate::score;
use behaviors::{Controller, ControllerError, FusionPrimitive, Primitive, WeightsFrom};
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::Serialize;
use trace::Demonstration;

/// How to learn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LearnConfig {
    /// Which primitives, their parameters, and the heading map.
    pub data: DataConfig,
    /// BACs seen for fewer steps fall back to a neighbour at run time (SPEC §4).
    pub min_steps: u64,
    /// Threads for estimating BACs in parallel; the result does not depend on it.
    pub threads: usize,
}

/// Why learning failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum LearnError {
    /// The trace could not be read into learning data.
    #[error(transparent)]
    Data(#[from] DataError),
    /// No step had the robot moving.
    #[error("the trace has no step where the demonstrator drove (steps: {0}, every one idle)")]
    NothingToLearn(usize),
    /// The learned weights did not make a valid controller (a bug, reported plainly).
    #[error("assembling the controller: {0}")]
    Controller(#[from] ControllerError),
}

/// One primitive's learned weight.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct WeightReport {
    /// The primitive.
    pub primitive: String,
    /// Its weight (the largest of the BAC is 1).
    pub weight: f64,
    /// Its uncertainty on the same scale (null when the estimator has none).
    pub spread: Option<f64>,
}

/// What was learned for one BAC of one node.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BacReport {
    /// The BAC's key, e.g. `ROF+AOS_L+AO_L`.
    pub bac: String,
    /// Training steps in this BAC.
    pub steps: usize,
    /// How many of them each trace gave, in the order the traces were given.
    pub steps_per_trace: Vec<usize>,
    /// Separate runs (sub-segments) they came from.
    pub visits: usize,
    /// The weights (empty when no primitive is active).
    pub weights: Vec<WeightReport>,
    /// Median heading error between demonstrated and fused heading, degrees, on these steps
    /// with the weights the controller will use.
    pub heading_error_median_deg: f64,
    /// Its 90th percentile, degrees.
    pub heading_error_p90_deg: f64,
    /// The BAC whose weights are used instead, when this one has too few steps.
    pub falls_back_to: Option<String>,
    /// Anything else to know.
    pub note: Option<String>,
}

/// One node (segment) of the learned network.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NodeReport {
    /// Its index in the network.
    pub node: usize,
    /// The goal that ends it, as JSON (null: the last node).
    pub goal: Option<serde_json::Value>,
    /// Sub-segments (runs of one BAC) in the segment.
    pub subsegments: usize,
    /// Steps in the segment.
    pub steps: usize,
    /// Its BACs, most steps first.
    pub bacs: Vec<BacReport>,
}

/// The learning report.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Report {
    /// The estimator and its settings.
    pub estimator: String,
    /// The primitives in use.
    pub primitives: Vec<String>,
    /// Steps used.
    pub steps: usize,
    /// Steps left out because the demonstrator stood still.
    pub idle_steps: usize,
    /// Steps left out because a perturbation drove them (a demonstration of recoveries).
    pub perturbed_steps: usize,
    /// What each trace gave, in the order given (one entry for a single demonstration).
    pub traces: Vec<TraceReport>,
    /// Laser readings left out of the trace (NaN, below the scanner's minimum range).
    pub invalid_readings: usize,
    /// Laser readings with no return (infinite), taken as the maximum range.
    pub no_return_readings: usize,
    /// The nodes, in network order.
    pub nodes: Vec<NodeReport>,
    /// How dmax was fitted to the demonstration (`--dmax auto`), if it was.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub dmax_fit: Option<crate::choice::DmaxChoice>,
    /// How dmax was chosen where the BAC holds (`--dmax steady`), if it was.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub dmax_steady: Option<crate::choice::SteadyChoice>,
}

/// What one trace gave to learning.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TraceReport {
    /// Its length, seconds.
    pub duration_s: f64,
    /// Steps learned from.
    pub steps: usize,
    /// Steps left out because the demonstrator stood still.
    pub idle_steps: usize,
    /// Steps left out because no one had taken over (a correction's lead-in).
    pub lead_in_steps: usize,
    /// Steps left out because a perturbation drove them (a demonstration of recoveries).
    pub perturbed_steps: usize,
}

/// A learned controller and its report.
#[derive(Debug, Clone)]
pub struct Learned {
    /// The controller (format of the behaviors crate).
    pub controller: Controller,
    /// What was learned and how well it fits.
    pub report: Report,
}

/// One job: a BAC of a node with at least two active primitives.
struct Job<'a> {
    data: &'a BacData,
    seed: u64,
}

/// Runs the estimator on every job, on up to `threads` threads, in a result order (and
/// with random streams) independent of the thread count.
fn estimate_all(
    jobs: &[Job],
    estimator: &dyn Estimator,
    threads: usize,
    progress: &Progress<'_>,
) -> Vec<Estimate> {
    let total: u64 = jobs.iter().map(|j| j.data.samples.len() as u64).sum();
    let done = std::sync::atomic::AtomicU64::new(0);
    let run = |job: &Job| {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(job.seed);
        let estimate = estimator.estimate(job.data, &mut rng);
        let samples = job.data.samples.len() as u64;
        progress(
            done.fetch_add(samples, std::sync::atomic::Ordering::Relaxed) + samples,
            total,
        );
        estimate
    };
    let threads = threads.clamp(1, jobs.len().max(1));
    if threads == 1 {
        return jobs.iter().map(run).collect();
    }
    let chunk = jobs.len().div_ceil(threads);
    std::thread::scope(|scope| {
        let handles: Vec<_> = jobs
            .chunks(chunk)
            .map(|part| scope.spawn(move || part.iter().map(run).collect::<Vec<_>>()))
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().expect("an estimator thread panicked"))
            .collect()
    })
}

/// Told, from any thread, how far learning is: (steps of the BACs estimated so far, steps
/// of all BACs to estimate).
pub type Progress<'a> = dyn Fn(u64, u64) + Sync + 'a;

/// Learns a controller from `traces` (a demonstration, and any corrections of it) with
/// `estimator`, drawing randomness from `rng`.
pub fn learn(
    traces: &[Demonstration],
    config: &LearnConfig,
    estimator: &dyn Estimator,
    rng: &mut impl Rng,
) -> Result<Learned, LearnError> {
    learn_with_progress(traces, config, estimator, rng, &|_, _| {})
}

/// [`learn`], telling `progress` as each BAC's estimate is done (the result is the same).
pub fn learn_with_progress(
    traces: &[Demonstration],
    config: &LearnConfig,
    estimator: &dyn Estimator,
    rng: &mut impl Rng,
    progress: &Progress<'_>,
) -> Result<Learned, LearnError> {
    let data::Pooled {
        segments,
        traces: shares,
    } = data::pool(traces, &config.data)?;
    let idle = shares.iter().map(|s| s.idle).sum();
    let steps: usize = segments
        .iter()
        .flat_map(|s| &s.bacs)
        .map(|b| b.samples.len())
        .sum();
    if steps == 0 {
        return Err(LearnError::NothingToLearn(idle));
    }
    // One seed per job, drawn in a fixed order before any thread starts.
    let jobs: Vec<Job> = segments
        .iter()
        .flat_map(|s| &s.bacs)
        .filter(|data| data.bac.active().len() >= 2)
        .map(|data| Job {
            data,
            seed: rng.next_u64(),
        })
        .collect();
    let mut estimates = estimate_all(&jobs, estimator, config.threads, progress).into_iter();

    let mut nodes = Vec::with_capacity(segments.len());
    let mut reports = Vec::with_capacity(segments.len());
    for (index, segment) in segments.iter().enumerate() {
        let mut fp =
            FusionPrimitive::new(config.data.primitives, config.min_steps).with_goal(segment.goal);
        let mut notes = Vec::new();
        for data in &segment.bacs {
            let k = data.bac.active().len();
            let estimate = match k {
                0 => None,
                1 => Some(Estimate {
                    weights: vec![1.0],
                    spread: vec![f64::NAN],
                    note: Some(
                        "one active primitive: its weight cannot change the heading".to_string(),
                    ),
                }),
                // Jobs were made in this same order, one per BAC of two or more primitives.
                _ => estimates.next(),
            };
            if let Some(e) = &estimate {
                fp.insert(data.bac, e.weights.clone(), Some(data.samples.len() as u64))
                    .expect("estimates are finite, non-negative and one per active primitive");
            }
            notes.push(estimate);
        }
        reports.push(node_report(index, segment, &fp, &notes));
        nodes.push(fp);
    }
    let seconds: f64 = traces.iter().map(Demonstration::duration).sum();
    let from = match traces.len() {
        1 => format!("a demonstration of {seconds:.0} s"),
        n => format!("{n} traces of {seconds:.0} s in all"),
    };
    let cycle = config.data.sensed_goals && nodes.len() == 2;
    let controller = Controller::new(config.data.primitive_config, nodes)?
        .with_cycle(cycle)
        .with_description(format!(
            "Learned by bfuse from {from} ({steps} steps), {}.",
            estimator.name()
        ));
    Ok(Learned {
        controller,
        report: Report {
            estimator: estimator.name(),
            primitives: config
                .data
                .primitives
                .iter()
                .map(|p| p.name().to_string())
                .collect(),
            steps,
            idle_steps: idle,
            perturbed_steps: shares.iter().map(|s| s.perturbed).sum(),
            traces: traces
                .iter()
                .zip(&shares)
                .map(|(t, s)| TraceReport {
                    duration_s: t.duration(),
                    steps: s.steps,
                    idle_steps: s.idle,
                    lead_in_steps: s.lead_in,
                    perturbed_steps: s.perturbed,
                })
                .collect(),
            invalid_readings: traces.iter().map(|t| t.invalid_readings).sum(),
            no_return_readings: traces.iter().map(|t| t.no_return_readings).sum(),
            nodes: reports,
            dmax_fit: None,
            dmax_steady: None,
        },
    })
}

/// The report of one node, judged with the weights the controller will actually use.
fn node_report(
    index: usize,
    segment: &Segment,
    fp: &FusionPrimitive,
    estimates: &[Option<Estimate>],
) -> NodeReport {
    let mut bacs: Vec<BacReport> = segment
        .bacs
        .iter()
        .zip(estimates)
        .map(|(data, estimate)| {
            let resolved = fp.resolve(data.bac);
            let used = resolved.of_active(data.bac);
            let errors: Vec<f64> = data
                .samples
                .iter()
                .map(|s| score::heading_error_deg(&used, s))
                .collect();
            let weights = match estimate {
                Some(e) => data
                    .bac
                    .active()
                    .iter()
                    .zip(e.weights.iter().zip(&e.spread))
                    .map(|(p, (w, s))| weight_report(p, *w, *s))
                    .collect(),
                None => Vec::new(),
            };
            BacReport {
                bac: data.bac.to_string(),
                steps: data.samples.len(),
                steps_per_trace: data.sources.clone(),
                visits: data.visits,
                weights,
                heading_error_median_deg: score::quantile(&errors, 0.5),
                heading_error_p90_deg: score::quantile(&errors, 0.9),
                falls_back_to: match resolved.from {
                    WeightsFrom::Neighbour(b) => Some(b.to_string()),
                    _ => None,
                },
                note: match (data.bac.active().len(), estimate) {
                    (0, _) => Some("no active primitive: the robot goes straight on".to_string()),
                    (_, Some(e)) => e.note.clone(),
                    _ => None,
                },
            }
        })
        .collect();
    bacs.sort_by(|a, b| b.steps.cmp(&a.steps).then_with(|| a.bac.cmp(&b.bac)));
    NodeReport {
        node: index,
        goal: segment
            .goal
            .map(|g| serde_json::from_str(&g.to_json()).expect("a goal writes valid JSON")),
        subsegments: segment.subsegments,
        steps: segment.bacs.iter().map(|b| b.samples.len()).sum(),
        bacs,
    }
}

fn weight_report(p: Primitive, weight: f64, spread: f64) -> WeightReport {
    WeightReport {
        primitive: p.name().to_string(),
        weight,
        spread: spread.is_finite().then_some(spread),
    }
}
