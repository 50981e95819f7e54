//! The paper's experiment (SPEC §9): six demonstrations, and for each the 255 subsets of the
//! eight behavior types, each learned and judged from the same random starts on the
//! demonstrated route.
//!
//! A demonstration is recorded into an in-memory trace file and read back, so the learner
//! sees the very bytes `bfuse demo` would write, and `bfuse learn` on such a file with the
//! sweep's seed gives the sweep's controller. Every controller is one job: learn (one thread)
//! → five judged runs → a full lap for the successful ones. Jobs run in parallel on rayon's
//! pool; each draws its randomness from seeds fixed before any job runs, so results do not
//! depend on the thread count or on which jobs ran before (shards, resumed sweeps).

use crate::judge::{Failure, Judge, Judgement, RunUntil, Task, judged_run};
use crate::{NetworkPilot, RunMetrics};
use behaviors::{BehaviorNetwork, PrimitiveConfig, PrimitiveSet, PrimitiveType};
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use rayon::prelude::*;
use robot::{HeadingMap, Pose};
use serde::{Deserialize, Serialize};
use sim::{RobotParams, Simulator};
use std::collections::HashSet;
use teacher::{Imperfections, Style, Teacher, TeacherConfig};
use trace::{Compression, Recorder, StepRecord, Trace, TraceHeader};
use world::{Annotations, Circuit, Geometry, OccupancyMap, Sense};

/// The six demonstrations, in the report's order.
pub const DEMONSTRATIONS: [(Style, Sense); 6] = [
    (Style::Left, Sense::Cw),
    (Style::Left, Sense::Ccw),
    (Style::Right, Sense::Cw),
    (Style::Right, Sense::Ccw),
    (Style::Centre, Sense::Cw),
    (Style::Centre, Sense::Ccw),
];

/// Every subset of the eight types, as bit masks over [`PrimitiveType::ALL`] (bit i = type i).
pub const SUBSETS: std::ops::RangeInclusive<u8> = 1..=255;

/// A demonstration's short name, e.g. `left-cw`.
pub fn demo_name(style: Style, sense: Sense) -> String {
    format!("{}-{sense}", style.name())
}

/// The types of a subset mask.
pub fn subset_types(bits: u8) -> impl Iterator<Item = PrimitiveType> {
    PrimitiveType::ALL
        .into_iter()
        .enumerate()
        .filter(move |(i, _)| bits >> i & 1 == 1)
        .map(|(_, t)| t)
}

/// The mask of the subset `set` (the inverse of [`subset_types`]): bit i for each of
/// [`PrimitiveType::ALL`] in it.
pub fn subset_bits(set: PrimitiveSet) -> u8 {
    PrimitiveType::ALL
        .iter()
        .enumerate()
        .filter(|(_, t)| PrimitiveSet::from_types([**t]).is_subset(set))
        .fold(0u8, |bits, (i, _)| bits | 1 << i)
}

/// A subset mask's types as the command line writes them, e.g. `ROF,AOS,AO`.
pub fn subset_name(bits: u8) -> String {
    subset_types(bits)
        .map(|t| t.name())
        .collect::<Vec<_>>()
        .join(",")
}

/// Why the experiment could not go on.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SweepError {
    /// The teacher cannot drive this world.
    #[error(transparent)]
    Teacher(#[from] teacher::TeacherError),
    /// Recording the demonstration failed.
    #[error("recording the demonstration: {0}")]
    Record(#[from] trace::RecordError),
    /// Reading the demonstration back failed.
    #[error("reading the demonstration back: {0}")]
    Read(#[from] trace::TraceError),
    /// Learning failed.
    #[error("learning {types} from {demo}: {source}")]
    Learn {
        /// The demonstration.
        demo: String,
        /// The subset.
        types: String,
        /// Why.
        source: learn::LearnError,
    },
    /// No random start on the route is free.
    #[error(transparent)]
    Start(#[from] sim::StartError),
    /// The demonstration read back is not what was recorded: the learner would see less.
    #[error("the {demo} demonstration read back with a problem: {problem}")]
    ReadBack {
        /// The demonstration.
        demo: String,
        /// What the reader said.
        problem: String,
    },
    /// The settings cannot give a verdict.
    #[error("{0}")]
    Config(String),
}

/// The world an experiment runs in.
#[derive(Debug, Clone, Copy)]
pub struct Scene<'a> {
    /// The map's geometry.
    pub geometry: &'a Geometry,
    /// The map itself (written into demonstrations).
    pub map: &'a OccupancyMap,
    /// Junctions and circuits.
    pub annotations: &'a Annotations,
}

/// The experiment's settings.
#[derive(Debug, Clone)]
pub struct SweepConfig {
    /// Seed of the teacher's imperfections (as `bfuse demo --seed`).
    pub demo_seed: u64,
    /// Length of each demonstration, simulated seconds.
    pub demo_duration_s: f64,
    /// Seed of the estimator (as `bfuse learn --seed`).
    pub learn_seed: u64,
    /// Seed of the random starts.
    pub eval_seed: u64,
    /// Judged runs per controller.
    pub starts: usize,
    /// Length of each judged run, simulated seconds.
    pub run_duration_s: f64,
    /// Longest full lap for the paper's wall means, simulated seconds.
    pub lap_limit_s: f64,
    /// The estimator.
    pub estimator: SweepEstimator,
    /// BACs seen for fewer steps fall back to a neighbour (as `bfuse learn --min-steps`).
    pub min_steps: u64,
    /// Near/far threshold of the preconditions, metres (as `bfuse learn --dmax`): learned
    /// with, carried by the controllers and so used in every judged run; 2, the paper's.
    pub dmax: f64,
    /// Half-width of the preconditions' hysteresis band around `dmax`, metres (as `bfuse
    /// learn --hysteresis`): learned with, carried by the controllers and so used in every
    /// judged run; 0 = off, the paper's setting.
    pub hysteresis: f64,
    /// Whether dmax is `dmax` or chosen for each demonstration (one choice for all its
    /// subsets; `dmax` is then unused). Fixed, the paper's protocol, by default.
    pub dmax_rule: DmaxRule,
    /// How often the teacher's drive is perturbed so that each demonstration shows it
    /// recovering (`--recoveries`, DART: [`teacher::perturb`]); none, the paper's protocol, by
    /// default.
    pub recoveries: teacher::Recoveries,
    /// Whether segments are cut by goals the laser sees, a corridor node and a junction node
    /// taken in turn (`--sensed-goals`, [`learn::DataConfig::sensed_goals`]); off, the
    /// paper's protocol, by default.
    pub sensed_goals: bool,
}

/// How a sweep's dmax is set (`--dmax M|auto|steady`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DmaxRule {
    /// [`SweepConfig::dmax`], for every demonstration: the paper's protocol.
    Fixed,
    /// Fitted to each demonstration by cross-validation of its held-out heading error
    /// ([`learn::choose_dmax`], `--dmax auto`).
    CrossValidated,
    /// Where each demonstration's BAC changes least ([`learn::choose_steady_dmax`], `--dmax
    /// steady`).
    Steadiest,
}

impl From<learn::DmaxSetting> for DmaxRule {
    fn from(setting: learn::DmaxSetting) -> DmaxRule {
        match setting {
            learn::DmaxSetting::Fixed(_) => DmaxRule::Fixed,
            learn::DmaxSetting::CrossValidated => DmaxRule::CrossValidated,
            learn::DmaxSetting::Steadiest => DmaxRule::Steadiest,
        }
    }
}

impl SweepConfig {
    /// The flags that set this sweep apart from the paper's protocol (`--dmax steady`,
    /// `--recoveries 4`, …), none for it: what a summary names so that its figures are not
    /// taken for the paper protocol's.
    pub fn departures(&self) -> Vec<String> {
        let paper = SweepConfig::default();
        let mut flags = Vec::new();
        match self.dmax_rule {
            DmaxRule::Fixed if self.dmax != paper.dmax => {
                flags.push(format!("--dmax {}", self.dmax))
            }
            DmaxRule::Fixed => {}
            DmaxRule::CrossValidated => flags.push("--dmax auto".to_string()),
            DmaxRule::Steadiest => flags.push("--dmax steady".to_string()),
        }
        if self.hysteresis != paper.hysteresis {
            flags.push(format!("--hysteresis {}", self.hysteresis));
        }
        if self.recoveries != paper.recoveries {
            flags.push(format!("--recoveries {}", self.recoveries.per_min));
        }
        if self.sensed_goals {
            flags.push("--sensed-goals".to_string());
        }
        flags
    }
}

impl Default for SweepConfig {
    fn default() -> Self {
        SweepConfig {
            demo_seed: 1,
            demo_duration_s: 300.0,
            learn_seed: 1,
            eval_seed: 1,
            starts: 5,
            run_duration_s: 120.0,
            lap_limit_s: 600.0,
            estimator: SweepEstimator::Filter(learn::ParticleFilter::default()),
            min_steps: 10,
            dmax: PrimitiveConfig::default().dmax,
            hysteresis: PrimitiveConfig::default().hysteresis,
            dmax_rule: DmaxRule::Fixed,
            recoveries: teacher::Recoveries::none(),
            sensed_goals: false,
        }
    }
}

/// The estimators the experiment can learn with (SPEC §8): the paper's particle filter (with
/// its likelihood or a Gaussian one), least squares, Nelder–Mead.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SweepEstimator {
    /// The particle filter.
    Filter(learn::ParticleFilter),
    /// Linear least squares.
    LeastSquares(learn::LeastSquares),
    /// Nelder–Mead on the paper's likelihood.
    NelderMead(learn::NelderMead),
}

/// σ of the filter's Gaussian likelihood in `--estimator pf-gauss`, in units of D (the
/// distance between unit vectors): 0.1 is a heading error of about 6°, the spread of a
/// careful person's steering; α = (2 − D)/2 instead barely tells 6° from 60°.
pub const GAUSSIAN_SIGMA: f64 = 0.1;

impl SweepEstimator {
    /// The short names `--estimator` takes, the paper's filter first.
    pub const NAMES: [&'static str; 4] = ["pf", "pf-gauss", "ls", "nm"];

    /// The estimator of a short name (see [`SweepEstimator::NAMES`]), with defaults.
    pub fn from_name(name: &str) -> Option<SweepEstimator> {
        let filter = learn::ParticleFilter::default();
        Some(match name {
            "pf" => SweepEstimator::Filter(filter),
            "pf-gauss" => SweepEstimator::Filter(learn::ParticleFilter {
                likelihood: learn::Likelihood::Gaussian {
                    sigma: GAUSSIAN_SIGMA,
                },
                ..filter
            }),
            "ls" => SweepEstimator::LeastSquares(learn::LeastSquares::default()),
            "nm" => SweepEstimator::NelderMead(learn::NelderMead::default()),
            _ => return None,
        })
    }

    /// As an estimator.
    pub fn as_estimator(&self) -> &dyn learn::Estimator {
        match self {
            SweepEstimator::Filter(e) => e,
            SweepEstimator::LeastSquares(e) => e,
            SweepEstimator::NelderMead(e) => e,
        }
    }
}

/// An estimator name that is none of [`SweepEstimator::NAMES`].
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("expected {names}, got {0:?}", names = SweepEstimator::NAMES.join(", "))]
pub struct UnknownEstimator(pub String);

impl std::str::FromStr for SweepEstimator {
    type Err = UnknownEstimator;
    /// One of [`SweepEstimator::NAMES`], in any case.
    fn from_str(name: &str) -> Result<SweepEstimator, UnknownEstimator> {
        SweepEstimator::from_name(&name.to_ascii_lowercase())
            .ok_or_else(|| UnknownEstimator(name.to_string()))
    }
}

impl SweepConfig {
    /// These settings with the quick subset's judged runs, one simulated minute each.
    pub fn quick(self) -> SweepConfig {
        SweepConfig {
            run_duration_s: 60.0,
            ..self
        }
    }

    /// Refuses settings under which every controller would trivially pass or fail: no
    /// judged runs, or runs or demonstrations of no length.
    pub fn check(&self) -> Result<(), SweepError> {
        if self.starts == 0 {
            return Err(SweepError::Config(
                "at least one judged run per controller is needed (0 starts would pass every controller)".into(),
            ));
        }
        for (name, seconds) in [
            ("judged run", self.run_duration_s),
            ("demonstration", self.demo_duration_s),
            ("lap limit", self.lap_limit_s),
        ] {
            if !(seconds.is_finite() && seconds > 0.0) {
                return Err(SweepError::Config(format!(
                    "the {name} must last a positive time, not {seconds} s"
                )));
            }
        }
        Ok(())
    }

    /// These settings for learning from `demo`: with a [`DmaxRule`] that chooses, its own
    /// dmax; otherwise unchanged (a caller's dmax is never overridden).
    pub fn for_demo(&self, demo: &RecordedDemo) -> SweepConfig {
        SweepConfig {
            dmax: match self.dmax_rule {
                DmaxRule::Fixed => self.dmax,
                DmaxRule::CrossValidated | DmaxRule::Steadiest => demo.dmax,
            },
            ..self.clone()
        }
    }

    /// Successful runs a controller needs: four of five, in proportion for other counts.
    pub fn needed(&self) -> usize {
        (self.starts * 4).div_ceil(5)
    }
}

/// What a sweep covers: its settings, its demonstrations and its type subsets.
#[derive(Debug, Clone)]
pub struct Plan {
    /// The settings.
    pub config: SweepConfig,
    /// The demonstrations, in the report's order.
    pub demos: Vec<(Style, Sense)>,
    /// The type subsets learned from each.
    pub subsets: Vec<u8>,
}

impl Plan {
    /// The paper's whole experiment under `config`: the six demonstrations, all 255 subsets.
    pub fn full(config: SweepConfig) -> Plan {
        Plan {
            config,
            demos: DEMONSTRATIONS.to_vec(),
            subsets: SUBSETS.collect(),
        }
    }

    /// The quick subset (`--quick`) under `config`: left-follow clockwise (the reference)
    /// and centre clockwise, every subset of up to three types and the full set, judged
    /// runs of a minute ([`SweepConfig::quick`]).
    pub fn quick(config: SweepConfig) -> Plan {
        Plan {
            config: config.quick(),
            demos: vec![DEMONSTRATIONS[0], DEMONSTRATIONS[4]],
            subsets: SUBSETS
                .filter(|b| b.count_ones() <= 3 || *b == 255)
                .collect(),
        }
    }

    /// The fingerprint of the settings, demonstrations and subsets: what decides a verdict
    /// besides the code and the world.
    pub fn fingerprint(&self) -> String {
        let Plan {
            config,
            demos,
            subsets,
        } = self;
        crate::fingerprint::hex(format!("{config:?} {demos:?} {subsets:?}").as_bytes())
    }

    /// Every controller of the plan for `demos` demonstrations: each with each subset.
    pub fn jobs(&self, demos: usize) -> Vec<Job> {
        (0..demos)
            .flat_map(|demo| self.subsets.iter().map(move |&bits| Job { demo, bits }))
            .collect()
    }
}

/// One recorded demonstration, with the starts its controllers are judged from.
#[derive(Debug, Clone)]
pub struct RecordedDemo {
    /// Its style.
    pub style: Style,
    /// Its sense.
    pub sense: Sense,
    /// E.g. `left-cw`.
    pub name: String,
    /// The route the teacher drove.
    pub route: Circuit,
    /// What the learner reads: the trace as a real robot would have recorded it, no poses.
    pub recorded: trace::Demonstration,
    /// The trace file it was read from (MCAP, uncompressed), as recorded.
    pub trace_file: Vec<u8>,
    /// What the teacher's own run measured.
    pub metrics: RunMetrics,
    /// The teacher's own run, judged like a controller's.
    pub teacher_judgement: Judgement,
    /// The random starts of the judged runs.
    pub starts: Vec<Pose>,
    /// The dmax its controllers are learned with, metres: the sweep's, or the one fitted to
    /// it ([`SweepConfig::dmax_rule`]).
    pub dmax: f64,
}

/// The random streams of a demonstration with `seed`: the simulator's (start, noise) and the
/// teacher's (its imperfections), separate so that changing one does not shift the other.
/// `bfuse demo --seed` and the sweep use the same, so they record the same demonstration.
pub fn demonstration_streams(seed: u64) -> (Xoshiro256PlusPlus, Xoshiro256PlusPlus) {
    let simulator = Xoshiro256PlusPlus::seed_from_u64(seed);
    let mut teacher = simulator.clone();
    teacher.jump();
    (simulator, teacher)
}

/// The random stream of a demonstration's perturbations (`--recoveries`), apart from the two
/// of [`demonstration_streams`], so that perturbing changes no draw of the person's.
pub fn recovery_stream(seed: u64) -> Xoshiro256PlusPlus {
    let (_, mut stream) = demonstration_streams(seed);
    stream.jump();
    stream
}

/// Records the demonstration of (`style`, `sense`) as `bfuse demo` does and reads it back.
pub fn demonstrate(
    scene: &Scene,
    style: Style,
    sense: Sense,
    config: &SweepConfig,
) -> Result<RecordedDemo, SweepError> {
    config.check()?;
    let params = RobotParams::default();
    let teacher_config = TeacherConfig::new(style, sense, Imperfections::default(), &params);
    let (mut rng, teacher_rng) = demonstration_streams(config.demo_seed);
    let mut teacher = Teacher::new(
        scene.geometry,
        scene.annotations,
        &teacher_config,
        teacher_rng,
    )?
    .with_recoveries(config.recoveries, recovery_stream(config.demo_seed));
    let route = teacher.circuit().clone();
    let start = teacher.start_pose();
    let mut sim = Simulator::new(scene.geometry, params.clone());
    let mut recorder = recorder_from(scene, &params, start)?;
    let demonstrated = Task {
        style,
        rule: style.turn_rule(sense),
        route: &route,
    };
    let mut judge = Judge::for_simulator(demonstrated, scene.annotations, &sim);
    let episode = crate::run_episode(
        &mut sim,
        &mut teacher,
        start,
        config.demo_duration_s,
        Some(scene.annotations),
        &mut rng,
        |step| {
            judge.observe(step);
            recorder.record(&StepRecord::from(step))
        },
    )?;
    let trace_file = recorder.finish()?;
    let recorded = read_back(&demo_name(style, sense), &trace_file)?.demonstration();
    let starts = random_starts(&route, config, &sim)?;
    let dmax = dmax_for(&demo_name(style, sense), &recorded, config)?;
    Ok(RecordedDemo {
        dmax,
        style,
        sense,
        name: demo_name(style, sense),
        recorded,
        trace_file,
        metrics: episode.metrics,
        teacher_judgement: judge.finish(config.demo_duration_s),
        route,
        starts,
    })
}

/// The dmax a demonstration's controllers are learned with: `config`'s, or the one its
/// [`DmaxRule`] chooses on `recorded` (all eight types, the learning seed).
pub fn dmax_for(
    demo: &str,
    recorded: &trace::Demonstration,
    config: &SweepConfig,
) -> Result<f64, SweepError> {
    let all = learn_config(255, config);
    let traces = std::slice::from_ref(recorded);
    let failed = |source| SweepError::Learn {
        demo: demo.to_string(),
        types: subset_name(255),
        source,
    };
    match config.dmax_rule {
        DmaxRule::Fixed => Ok(config.dmax),
        DmaxRule::CrossValidated => learn::choose_dmax(
            traces,
            &all,
            config.estimator.as_estimator(),
            config.learn_seed,
        )
        .map(|choice| choice.chosen)
        .map_err(failed),
        DmaxRule::Steadiest => learn::choose_steady_dmax(traces, &all)
            .map(|choice| choice.chosen)
            .map_err(|e| failed(e.into())),
    }
}

/// An in-memory recorder of a run in `scene` from `start`, as `bfuse demo` records one
/// (the map in the trace, uncompressed).
pub(crate) fn recorder_from(
    scene: &Scene,
    params: &RobotParams,
    start: Pose,
) -> Result<Recorder<Vec<u8>>, SweepError> {
    let header = TraceHeader::simulated(params, Some(scene.map), start, Compression::None);
    Ok(Recorder::new(Vec::new(), &header)?)
}

/// Reads a demonstration the sweep recorded. It must read back whole and without a warning;
/// anything else means the learner would learn from something other than the demonstration,
/// so it is refused rather than learned from.
pub fn read_back(demo: &str, bytes: &[u8]) -> Result<Trace, SweepError> {
    let trace = trace::read_trace(bytes, &trace::ReadOptions::default())?;
    let problem = if trace.truncated {
        Some("it ends early".to_string())
    } else {
        (!trace.warnings.is_empty()).then(|| trace.warnings.join("; "))
    };
    match problem {
        Some(problem) => Err(SweepError::ReadBack {
            demo: demo.to_string(),
            problem,
        }),
        None => Ok(trace),
    }
}

/// The judged runs' starts: random poses on the route heading along it (SPEC §10), drawn
/// from the evaluation seed and the route alone, so every subset meets the same starts.
pub fn random_starts(
    route: &Circuit,
    config: &SweepConfig,
    sim: &Simulator,
) -> Result<Vec<Pose>, SweepError> {
    starts_on(route, config.eval_seed, config.starts, sim)
}

/// `count` random poses on `route` heading along it, drawn from `seed` and the route's name.
pub(crate) fn starts_on(
    route: &Circuit,
    seed: u64,
    count: usize,
    sim: &Simulator,
) -> Result<Vec<Pose>, SweepError> {
    let name_hash = crate::fingerprint::fold(crate::fingerprint::EMPTY, route.name.as_bytes());
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed ^ name_hash);
    (0..count)
        .map(|_| {
            Ok(sim::random_pose_on_circuit(
                route,
                |p| sim.collides(p),
                &mut rng,
            )?)
        })
        .collect()
}

/// One judged run, as the results keep it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunResult {
    /// Whether it succeeded.
    pub success: bool,
    /// Why it failed (the judge's reasons, e.g. `stall`, `wrong_turn`).
    pub reasons: Vec<String>,
    /// Signed progress along the route, metres.
    pub progress_m: f64,
    /// Path length, metres.
    pub distance_m: f64,
    /// Simulated seconds run.
    pub seconds: f64,
    /// Simulated steps.
    pub steps: u64,
    /// Whether it stopped before its time (its verdict could no longer change).
    pub stopped_early: bool,
    /// Junctions passed, and how many of them the demonstrated way.
    pub junctions: usize,
    /// Junctions passed the demonstrated way.
    pub junctions_correct: usize,
    /// The style shown, if any.
    pub shown: Option<String>,
    /// Share of steps run on a neighbouring BAC's weights.
    pub fallback_share: f64,
    /// What the controller did at the refused move, for a run that stalled (absent in
    /// results written before it was kept).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stall: Option<crate::stalls::StallCase>,
}

impl From<&Judgement> for RunResult {
    fn from(j: &Judgement) -> RunResult {
        RunResult {
            success: j.success(),
            reasons: j.failures.iter().map(|f| f.reason().to_string()).collect(),
            progress_m: j.progress_m,
            distance_m: j.metrics.distance_m,
            seconds: j.metrics.duration_s,
            steps: j.metrics.steps as u64,
            stopped_early: j.stopped_early,
            junctions: j.passes.len(),
            junctions_correct: j.passes.iter().filter(|p| p.correct()).count(),
            shown: j.shown.clone(),
            fallback_share: j.metrics.fallback_share,
            stall: None,
        }
    }
}

/// A full lap's wall means (the paper's MLW / MRW), metres; `None` where never measured.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LapResult {
    /// Whether the lap closed within the limit.
    pub closed: bool,
    /// Why a lap that did not close ended (the judge's reasons; none: the time limit).
    /// Absent in results written before it existed.
    #[serde(default)]
    pub reasons: Vec<String>,
    /// Simulated seconds.
    pub seconds: f64,
    /// Mean left wall distance, every reading kept.
    pub mlw_m: Option<f64>,
    /// Mean right wall distance, every reading kept.
    pub mrw_m: Option<f64>,
    /// Mean left wall distance without openings.
    pub mlw_filtered_m: Option<f64>,
    /// Mean right wall distance without openings.
    pub mrw_filtered_m: Option<f64>,
}

fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

impl From<&Judgement> for LapResult {
    fn from(j: &Judgement) -> LapResult {
        let m = &j.metrics;
        LapResult {
            closed: j.lap_closed,
            reasons: j.failures.iter().map(|f| f.reason().to_string()).collect(),
            seconds: m.duration_s,
            mlw_m: finite(m.mlw_m),
            mrw_m: finite(m.mrw_m),
            mlw_filtered_m: finite(m.mlw_filtered_m),
            mrw_filtered_m: finite(m.mrw_filtered_m),
        }
    }
}

/// What one controller (a demonstration and a type subset) did.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ControllerResult {
    /// The demonstration, e.g. `left-cw`.
    pub demo: String,
    /// The subset's mask over the eight types (bit i = `PrimitiveType::ALL[i]`).
    pub bits: u8,
    /// The subset's types, e.g. `ROF,AOS,AO`.
    pub types: String,
    /// Whether enough of its runs succeeded.
    pub success: bool,
    /// How many did.
    pub successes: usize,
    /// Each judged run.
    pub runs: Vec<RunResult>,
    /// The full lap of a successful controller.
    pub lap: Option<LapResult>,
    /// BACs learned.
    pub bacs: usize,
}

/// A sweep's outcome: its demonstrations and its controllers' results, in the report's
/// order (by demonstration, then subset).
#[derive(Debug, Clone)]
pub struct Swept {
    /// The demonstrations, as recorded.
    pub demos: Vec<RecordedDemo>,
    /// Every controller's result.
    pub results: Vec<ControllerResult>,
}

/// The results of the demonstration named `demo` among `results`.
pub fn results_of<'a>(
    results: &'a [ControllerResult],
    demo: &'a str,
) -> impl Iterator<Item = &'a ControllerResult> {
    results.iter().filter(move |r| r.demo == demo)
}

impl ControllerResult {
    /// Simulated steps of its judged runs and lap.
    pub fn steps(&self) -> u64 {
        self.runs.iter().map(|r| r.steps).sum()
    }
}

/// One controller to learn and judge.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Job {
    /// Index into the demonstrations.
    pub demo: usize,
    /// The subset mask.
    pub bits: u8,
}

/// How the sweep learns the subset `bits` (as `bfuse learn --types … --dmax … --hysteresis …`
/// with its other defaults); for a demonstration's own dmax, pass
/// [`SweepConfig::for_demo`].
pub fn learn_config(bits: u8, config: &SweepConfig) -> learn::LearnConfig {
    learn::LearnConfig {
        data: learn::DataConfig {
            primitives: PrimitiveSet::from_types(subset_types(bits)),
            primitive_config: PrimitiveConfig {
                dmax: config.dmax,
                hysteresis: config.hysteresis,
            },
            heading_map: HeadingMap::for_limits(&RobotParams::default().limits),
            sensed_goals: config.sensed_goals,
        },
        min_steps: config.min_steps,
        threads: 1,
    }
}

/// Learns the subset `bits` from `traces` (the demonstration `demo`'s, a part of it, or it
/// and its corrections) as `bfuse learn --types … --seed` does: the controller and the
/// learning report.
pub fn learn_subset(
    demo: &RecordedDemo,
    traces: &[trace::Demonstration],
    bits: u8,
    config: &SweepConfig,
) -> Result<learn::Learned, SweepError> {
    let config = &config.for_demo(demo);
    let demo = &demo.name;
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(config.learn_seed);
    learn::learn(
        traces,
        &learn_config(bits, config),
        config.estimator.as_estimator(),
        &mut rng,
    )
    .map_err(|source| SweepError::Learn {
        demo: demo.to_string(),
        types: subset_name(bits),
        source,
    })
}

/// Learns the controller of `bits` from `demo` as `bfuse learn --types … --seed` does; with
/// the number of BACs learned.
pub fn learn_controller(
    demo: &RecordedDemo,
    bits: u8,
    config: &SweepConfig,
) -> Result<(behaviors::Controller, usize), SweepError> {
    let learned = learn_subset(demo, std::slice::from_ref(&demo.recorded), bits, config)?;
    let bacs = learned.report.nodes.iter().map(|n| n.bacs.len()).sum();
    Ok((learned.controller, bacs))
}

/// The poses of the controller of `bits` driving from the demonstration's first start for
/// `duration_s` (the report's trajectory figure).
pub fn trajectory(
    scene: &Scene,
    demo: &RecordedDemo,
    bits: u8,
    config: &SweepConfig,
    duration_s: f64,
) -> Result<Vec<Pose>, SweepError> {
    let (controller, _) = learn_controller(demo, bits, config)?;
    let params = RobotParams::default();
    let mut pilot = NetworkPilot {
        network: BehaviorNetwork::new(controller),
        heading_map: HeadingMap::for_limits(&params.limits),
    };
    let mut sim = Simulator::new(scene.geometry, params);
    let Some(&start) = demo.starts.first() else {
        return Err(SweepError::Config(format!(
            "the {} demonstration has no judged starts to draw from",
            demo.name
        )));
    };
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(config.eval_seed);
    let episode = crate::run_episode(
        &mut sim,
        &mut pilot,
        start,
        duration_s,
        Some(scene.annotations),
        &mut rng,
        |_| Ok::<(), std::convert::Infallible>(()),
    )
    .unwrap_or_else(|never| match never {});
    Ok(episode.states.iter().map(|s| s.pose).collect())
}

/// Judged runs of one controller on one task, as the sweep and `bfuse judge` run them: in
/// the scene with the short sensing horizon that leaves every primitive unchanged, run `i`
/// on its own random stream of the seed. Sensor noise is off; the stream is still per run
/// so that turning it on stays independent of the order of runs.
pub(crate) struct Examiner<'a> {
    scene: Scene<'a>,
    task: Task<'a>,
    controller: &'a behaviors::Controller,
    seed: u64,
    sim: Simulator<'a>,
}

impl<'a> Examiner<'a> {
    /// Runs of `controller` on `task` in `scene`, their streams drawn from `seed`.
    pub(crate) fn new(
        scene: Scene<'a>,
        task: Task<'a>,
        controller: &'a behaviors::Controller,
        seed: u64,
    ) -> Examiner<'a> {
        let sim = Simulator::new(scene.geometry, RobotParams::default());
        let horizon = crate::judge::horizon(&sim, &controller.config());
        Examiner {
            scene,
            task,
            controller,
            seed,
            sim: sim.with_horizon(horizon),
        }
    }

    /// Judged run `run` (0-based; a sweep's lap is run `starts`) from `start`, at most
    /// `duration_s` long and stopping as `until` says; with the pilot that watched it.
    pub(crate) fn run(
        &mut self,
        start: Pose,
        run: usize,
        duration_s: f64,
        until: RunUntil,
    ) -> (Judgement, crate::stalls::Watched) {
        let mut pilot = crate::stalls::Watched::new(NetworkPilot {
            network: BehaviorNetwork::new(self.controller.clone()),
            heading_map: HeadingMap::for_limits(&self.sim.params().limits),
        });
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(self.seed.wrapping_add(run as u64));
        let judge = Judge::for_simulator(self.task, self.scene.annotations, &self.sim);
        let judgement = judged_run(
            &mut self.sim,
            &mut pilot,
            start,
            duration_s,
            judge,
            until,
            &mut rng,
        );
        (judgement, pilot)
    }
}

/// Learns the controller of `bits` from `demo` and judges it.
pub fn evaluate(
    scene: &Scene,
    demo: &RecordedDemo,
    bits: u8,
    config: &SweepConfig,
) -> Result<ControllerResult, SweepError> {
    let (controller, bacs) = learn_controller(demo, bits, config)?;
    judge_subset(scene, demo, &controller, bacs, bits, config)
}

/// Judges `controller` (of the subset `bits`, with `bacs` BACs learned) from `demo`'s
/// starts, and a successful one over a full lap: the subset's result.
pub fn judge_subset(
    scene: &Scene,
    demo: &RecordedDemo,
    controller: &behaviors::Controller,
    bacs: usize,
    bits: u8,
    config: &SweepConfig,
) -> Result<ControllerResult, SweepError> {
    if demo.starts.is_empty() {
        return Err(SweepError::Config(format!(
            "the {} demonstration has no judged starts: every controller would pass",
            demo.name
        )));
    }
    let task = Task {
        style: demo.style,
        rule: demo.style.turn_rule(demo.sense),
        route: &demo.route,
    };
    let mut examiner = Examiner::new(*scene, task, controller, config.eval_seed);
    let runs: Vec<RunResult> = demo
        .starts
        .iter()
        .enumerate()
        .map(|(i, &start)| {
            let (judgement, pilot) =
                examiner.run(start, i, config.run_duration_s, RunUntil::Decided);
            // A stall decides the verdict (it is then the first failure), so the run
            // stopped at the refused move.
            let stalled = matches!(judgement.failures.first(), Some(Failure::Stall { .. }));
            RunResult {
                stall: stalled
                    .then(|| pilot.stall_case(&demo.name, bits, i))
                    .flatten(),
                ..RunResult::from(&judgement)
            }
        })
        .collect();
    let successes = runs.iter().filter(|r| r.success).count();
    let success = successes >= config.needed();
    let lap = match demo.starts.first() {
        Some(&start) if success => {
            let lap_run = demo.starts.len();
            let (judgement, _) =
                examiner.run(start, lap_run, config.lap_limit_s, RunUntil::LapClosed);
            Some(LapResult::from(&judgement))
        }
        _ => None,
    };
    Ok(ControllerResult {
        demo: demo.name.clone(),
        bits,
        types: subset_name(bits),
        success,
        successes,
        runs,
        lap,
        bacs,
    })
}

/// Learns and judges every job in parallel, handing each result to `done` as it finishes
/// (in no particular order). Stops at the first error, or when `done` returns an error.
pub fn run_jobs<E: Send>(
    scene: &Scene,
    demos: &[RecordedDemo],
    jobs: &[Job],
    config: &SweepConfig,
    done: impl Fn(ControllerResult) -> Result<(), E> + Sync,
) -> Result<(), JobError<E>> {
    jobs.par_iter().try_for_each(|job| {
        let result =
            evaluate(scene, &demos[job.demo], job.bits, config).map_err(JobError::Sweep)?;
        done(result).map_err(JobError::Done)
    })
}

/// Why [`run_jobs`] stopped.
#[derive(Debug)]
pub enum JobError<E> {
    /// A job failed.
    Sweep(SweepError),
    /// The consumer of results failed.
    Done(E),
}

/// The jobs of shard `k` of `n` (1-based, SPEC §10): every n-th job of the full list.
pub fn shard(jobs: &[Job], k: usize, n: usize) -> Vec<Job> {
    jobs.iter()
        .enumerate()
        .filter(|(i, _)| n > 0 && i % n == k.wrapping_sub(1))
        .map(|(_, &j)| j)
        .collect()
}

/// The jobs of `plan` (of shard `k` of `n`, if given) whose controllers are not among
/// `done`: what a resumed sweep still has to run, in job order.
pub fn missing_jobs(
    plan: &Plan,
    demos: &[RecordedDemo],
    done: &[ControllerResult],
    shard: Option<(usize, usize)>,
) -> Vec<Job> {
    let done: HashSet<(&str, u8)> = done.iter().map(|r| (r.demo.as_str(), r.bits)).collect();
    let all = plan.jobs(demos.len());
    let mine = match shard {
        Some((k, n)) => self::shard(&all, k, n),
        None => all,
    };
    mine.into_iter()
        .filter(|j| !done.contains(&(demos[j.demo].name.as_str(), j.bits)))
        .collect()
}

/// Puts `results` in the report's order: by demonstration, as `demos` has them, then by
/// subset.
pub fn in_report_order(demos: &[RecordedDemo], results: &mut [ControllerResult]) {
    let order = |name: &str| {
        demos
            .iter()
            .position(|d| d.name == name)
            .unwrap_or(usize::MAX)
    };
    results.sort_by_key(|r| (order(&r.demo), r.bits));
}

/// What some controllers' judged runs took: their simulated steps, how many runs, and how
/// many of them stopped early (the verdict decided).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Effort {
    /// Simulated steps.
    pub steps: u64,
    /// Judged runs.
    pub runs: usize,
    /// Runs that stopped before their time.
    pub stopped_early: usize,
}

impl Effort {
    /// The effort of `results`' judged runs.
    pub fn of(results: &[ControllerResult]) -> Effort {
        let runs = results.iter().flat_map(|r| &r.runs);
        Effort {
            steps: results.iter().map(ControllerResult::steps).sum(),
            runs: runs.clone().count(),
            stopped_early: runs.filter(|r| r.stopped_early).count(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn departures_name_every_setting_apart_from_the_paper_s_and_none_for_it() {
        assert!(SweepConfig::default().departures().is_empty());
        let remedied = SweepConfig {
            dmax_rule: DmaxRule::Steadiest,
            hysteresis: 0.25,
            recoveries: teacher::Recoveries::per_minute(4.0).unwrap(),
            sensed_goals: true,
            ..SweepConfig::default()
        };
        assert_eq!(
            remedied.departures(),
            [
                "--dmax steady",
                "--hysteresis 0.25",
                "--recoveries 4",
                "--sensed-goals"
            ]
        );
        let wider = SweepConfig {
            dmax: 2.5,
            ..SweepConfig::default()
        };
        assert_eq!(wider.departures(), ["--dmax 2.5"]);
    }

    #[test]
    fn a_subset_s_mask_is_the_one_its_types_came_from() {
        for bits in SUBSETS {
            let set = PrimitiveSet::from_types(subset_types(bits));
            assert_eq!(subset_bits(set), bits);
        }
    }
}
