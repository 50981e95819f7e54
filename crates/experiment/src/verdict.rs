//! Judging one controller, or one recorded run, in any annotated world; and judging a
//! sweep's controllers in another world than they were learned in (transfer).
//!
//! A controller is judged as the sweep judges it: from random starts on the route of the
//! demonstrated style and sense (heading along it ± 30°), drawn from the seed and the route
//! as the sweep draws them, for a fixed time, stopping once the verdict is decided. A
//! recorded run is replayed pose by pose under the same [`Judge`]: its side beams are cast
//! from the map at each recorded pose (the judge reads the world, as it does for a simulated
//! run), and a pose whose footprint overlaps an obstacle, or a commanded move that left the
//! pose exactly where it was, counts as a stall.

use crate::judge::{Judge, Judgement, RunUntil, Task, judged_run};
use crate::sweep::{
    self, ControllerResult, Examiner, Job, JobError, RecordedDemo, Scene, SweepConfig, SweepError,
};
use behaviors::Controller;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use robot::{Command, Pose};
use sim::{Decision, Readings, RobotParams, RobotState, Simulator, StepView};
use teacher::{Imperfections, Style, Teacher, TeacherConfig};
use world::Sense;

/// Commanded speeds below this are standing still, m/s.
const STILL_SPEED: f64 = 0.01;

/// One judged run of a controller: where it started and its verdict.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct JudgedRun {
    /// The start pose: x, y (metres), heading (degrees).
    pub start: [f64; 3],
    /// The verdict.
    pub judgement: Judgement,
}

/// The route and rule of (`style`, `sense`) in a scene, as a judge wants them.
pub fn task<'a>(
    scene: &Scene<'a>,
    style: Style,
    sense: Sense,
) -> Result<Task<'a>, teacher::TeacherError> {
    Ok(Task {
        style,
        rule: style.turn_rule(sense),
        route: teacher::route(scene.annotations, style, sense)?,
    })
}

/// What to judge on a route: whose, how many runs from which seed, how long each.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RouteRuns {
    /// The demonstrated style.
    pub style: Style,
    /// The sense it goes round in.
    pub sense: Sense,
    /// Runs, each from its own random start.
    pub runs: usize,
    /// The seed of the starts and of each run's streams (as the sweep's evaluation seed).
    pub seed: u64,
    /// Each run's length, simulated seconds.
    pub duration_s: f64,
}

impl RouteRuns {
    /// The task in `scene` and the starts on its route, drawn as the sweep draws them.
    fn task_and_starts<'a>(
        &self,
        scene: &Scene<'a>,
        sim: &Simulator,
    ) -> Result<(Task<'a>, Vec<Pose>), SweepError> {
        let task = task(scene, self.style, self.sense)?;
        let starts = sweep::starts_on(task.route, self.seed, self.runs, sim)?;
        Ok((task, starts))
    }
}

/// Judges `controller` as a demonstration of the style and sense of `on` from its random
/// starts on that route. Starts and runs follow the seed as the sweep's follow its
/// evaluation seed, so a sweep's controller judged with its seed, runs and run length gets
/// the sweep's verdicts.
pub fn judge_on_route(
    scene: &Scene,
    controller: &Controller,
    on: &RouteRuns,
) -> Result<Vec<JudgedRun>, SweepError> {
    let sim = Simulator::new(scene.geometry, RobotParams::default());
    let (task, starts) = on.task_and_starts(scene, &sim)?;
    let mut examiner = Examiner::new(*scene, task, controller, on.seed);
    Ok(starts
        .into_iter()
        .enumerate()
        .map(|(run, start)| JudgedRun {
            start: [start.x, start.y, start.theta.to_degrees()],
            judgement: examiner.run(start, run, on.duration_s, RunUntil::Decided).0,
        })
        .collect())
}

/// The scripted teacher of the style and sense of `on`, with a person's imperfections,
/// judged from the starts [`judge_on_route`] gives a controller: the ceiling there, since a
/// controller learned from the teacher can at best drive as it does. Run `i` draws the
/// simulator's noise and the teacher's as a demonstration recorded with seed `seed + i`.
pub fn judge_teacher_on_route(scene: &Scene, on: &RouteRuns) -> Result<Vec<JudgedRun>, SweepError> {
    let params = RobotParams::default();
    let mut sim = Simulator::new(scene.geometry, params.clone());
    let (task, starts) = on.task_and_starts(scene, &sim)?;
    let (style, sense, seed, duration_s) = (on.style, on.sense, on.seed, on.duration_s);
    let config = TeacherConfig::new(style, sense, Imperfections::default(), &params);
    let mut judged = Vec::with_capacity(on.runs);
    for (run, start) in starts.into_iter().enumerate() {
        let (mut rng, teacher_rng) = sweep::demonstration_streams(seed.wrapping_add(run as u64));
        let mut pilot = Teacher::new(scene.geometry, scene.annotations, &config, teacher_rng)?;
        let judge = Judge::for_simulator(task, scene.annotations, &sim);
        let judgement = judged_run(
            &mut sim,
            &mut pilot,
            start,
            duration_s,
            judge,
            RunUntil::Decided,
            &mut rng,
        );
        judged.push(JudgedRun {
            start: [start.x, start.y, start.theta.to_degrees()],
            judgement,
        });
    }
    Ok(judged)
}

/// One recorded step: when, where the robot was, what it was commanded.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RecordedPose {
    /// Seconds since the start.
    pub time: f64,
    /// The pose in the map's frame.
    pub pose: Pose,
    /// The command in force.
    pub command: Command,
}

/// Where a recorded run's poses come from: one of a trace's pose topics.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PoseSource {
    /// `/ground_truth`: a simulated run's exact poses.
    GroundTruth,
    /// `/tf` linking `map` to `base_link`: a localiser's poses.
    Tf,
    /// `/odom`: odometry, which must be in the map's frame (it drifts).
    Odom,
}

impl PoseSource {
    /// Every source, best first.
    pub const ALL: [PoseSource; 3] = [PoseSource::GroundTruth, PoseSource::Tf, PoseSource::Odom];

    /// The source named `name` (`ground-truth`, `tf` or `odom`).
    pub fn from_name(name: &str) -> Option<PoseSource> {
        PoseSource::ALL.into_iter().find(|s| s.name() == name)
    }

    /// Its name: `ground-truth`, `tf` or `odom`.
    pub fn name(self) -> &'static str {
        match self {
            PoseSource::GroundTruth => "ground-truth",
            PoseSource::Tf => "tf",
            PoseSource::Odom => "odom",
        }
    }

    /// What a recording holds for it.
    pub fn recorded_as(self) -> &'static str {
        match self {
            PoseSource::GroundTruth => "/ground_truth",
            PoseSource::Tf => "/tf linking map to base_link",
            PoseSource::Odom => "/odom",
        }
    }

    /// The pose it gives at `step`, if recorded there.
    fn pose(self, step: &trace::TraceStep) -> Option<Pose> {
        match self {
            PoseSource::GroundTruth => step.ground_truth,
            PoseSource::Tf => step.map_pose,
            PoseSource::Odom => step.odom,
        }
    }

    /// Whether any of `steps` holds its pose.
    pub fn recorded_in(self, steps: &[trace::TraceStep]) -> bool {
        steps.iter().any(|s| self.pose(s).is_some())
    }

    /// The best source recorded in `steps`, if any.
    pub fn best_in(steps: &[trace::TraceStep]) -> Option<PoseSource> {
        PoseSource::ALL.into_iter().find(|s| s.recorded_in(steps))
    }

    /// Its poses in `steps`, where recorded, with their times and commands.
    pub fn poses(self, steps: &[trace::TraceStep]) -> Vec<RecordedPose> {
        steps
            .iter()
            .filter_map(|s| {
                Some(RecordedPose {
                    time: s.time,
                    pose: self.pose(s)?,
                    command: s.command,
                })
            })
            .collect()
    }
}

/// Why a recorded run cannot be judged.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum RecordingError {
    /// The world has no route for the style.
    #[error(transparent)]
    Route(#[from] teacher::TeacherError),
    /// Fewer than two poses.
    #[error("the run has {0} pose(s): at least two are needed")]
    TooShort(usize),
    /// Time does not increase.
    #[error("pose {index}: time {time} s does not follow {previous} s")]
    Time {
        /// Which pose.
        index: usize,
        /// Its time.
        time: f64,
        /// The time before it.
        previous: f64,
    },
}

/// Judges a recorded run of (`style`, `sense`) from its poses (see the module docs).
pub fn judge_recording(
    scene: &Scene,
    style: Style,
    sense: Sense,
    poses: &[RecordedPose],
) -> Result<Judgement, RecordingError> {
    if poses.len() < 2 {
        return Err(RecordingError::TooShort(poses.len()));
    }
    for (i, w) in poses.windows(2).enumerate() {
        if w[1].time.partial_cmp(&w[0].time) != Some(std::cmp::Ordering::Greater) {
            return Err(RecordingError::Time {
                index: i + 1,
                time: w[1].time,
                previous: w[0].time,
            });
        }
    }
    let demonstrated = task(scene, style, sense)?;
    let mut sim = Simulator::new(scene.geometry, RobotParams::default());
    // The judge's windows count steps: the recording's typical step.
    let mut steps: Vec<f64> = poses.windows(2).map(|w| w[1].time - w[0].time).collect();
    steps.sort_by(f64::total_cmp);
    let dt = steps[steps.len() / 2];
    let mut judge = Judge::new(
        demonstrated,
        scene.annotations,
        sim.laser_angles(),
        sim.params().laser.max_range,
        dt,
    );
    // No sensor noise: the stream is never drawn from.
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(0);
    let mut readings = Readings::default();
    let t0 = poses[0].time;
    let state = |k: usize, p: &RecordedPose, stalled: bool| RobotState {
        pose: p.pose,
        command: p.command,
        time: p.time - t0,
        steps: k as u64,
        stalled,
    };
    for (k, w) in poses.windows(2).enumerate() {
        // A stall: the pose overlaps a wall, or a commanded move left it exactly where it
        // was (the simulator refuses a move into a wall and records the pose unchanged).
        let refused = w[0].command.v.abs() > STILL_SPEED && w[1].pose == w[0].pose;
        let before = state(k, &w[0], false);
        let after = state(k + 1, &w[1], refused || sim.collides(&w[1].pose));
        sim.sense(&w[0].pose, &mut rng, &mut readings);
        let percept = sim.percept(&readings);
        let decision = Decision {
            command: w[0].command,
            ..Decision::default()
        };
        judge.observe(&StepView {
            before: &before,
            readings: &readings,
            percept: &percept,
            decision: &decision,
            after: &after,
        });
    }
    let duration = poses[poses.len() - 1].time - t0;
    Ok(judge.finish(duration))
}

/// A sweep's demonstration carried to another world: the same trace to learn from, the route
/// of its style and sense there, and starts on that route drawn as the sweep draws them.
pub fn carried_to(
    demo: &RecordedDemo,
    scene: &Scene,
    config: &SweepConfig,
) -> Result<RecordedDemo, SweepError> {
    let route = teacher::route(scene.annotations, demo.style, demo.sense)?.clone();
    let sim = Simulator::new(scene.geometry, RobotParams::default());
    let starts = sweep::random_starts(&route, config, &sim)?;
    Ok(RecordedDemo {
        route,
        starts,
        ..demo.clone()
    })
}

/// How the controllers that succeeded in their learning world fare in another.
#[derive(Debug, Clone, PartialEq)]
pub struct Transfer {
    /// The demonstration.
    pub demo: String,
    /// Subsets that succeeded where they were learned.
    pub learned_successes: usize,
    /// Of those, how many succeed in the other world.
    pub transferred_successes: usize,
    /// Each of them judged in the other world.
    pub results: Vec<ControllerResult>,
    /// The scripted teacher's own run of the demonstration's style and sense in the other
    /// world, recorded and judged as the sweep does it where it learns. Where it is not a
    /// success, the judge does not see that style on that route as the teacher drives it, and
    /// the count says more about the map than about the controllers.
    pub teacher_there: Judgement,
}

/// Judges, in `other`, every controller of `results` that succeeded where it was learned
/// (learned again from its demonstration with the sweep's seed: the same controller).
/// `done` is told of each as it finishes (a progress bar).
pub fn transfer(
    other: &Scene,
    demos: &[RecordedDemo],
    results: &[ControllerResult],
    config: &SweepConfig,
    done: impl Fn() + Sync,
) -> Result<Vec<Transfer>, SweepError> {
    let carried: Vec<RecordedDemo> = demos
        .iter()
        .map(|d| carried_to(d, other, config))
        .collect::<Result<_, _>>()?;
    let teacher_there: Vec<Judgement> = demos
        .iter()
        .map(|d| Ok(sweep::demonstrate(other, d.style, d.sense, config)?.teacher_judgement))
        .collect::<Result<_, SweepError>>()?;
    let jobs: Vec<Job> = results
        .iter()
        .filter(|r| r.success)
        .filter_map(|r| {
            let demo = demos.iter().position(|d| d.name == r.demo)?;
            Some(Job { demo, bits: r.bits })
        })
        .collect();
    let found = std::sync::Mutex::new(Vec::new());
    sweep::run_jobs(other, &carried, &jobs, config, |result| {
        found.lock().unwrap_or_else(|e| e.into_inner()).push(result);
        done();
        Ok::<(), std::convert::Infallible>(())
    })
    .map_err(|e| match e {
        JobError::Sweep(e) => e,
        JobError::Done(never) => match never {},
    })?;
    let mut found = found.into_inner().unwrap_or_else(|e| e.into_inner());
    found.sort_by_key(|r| r.bits);
    Ok(demos
        .iter()
        .zip(teacher_there)
        .map(|(d, teacher_there)| {
            let of_demo: Vec<ControllerResult> =
                found.iter().filter(|r| r.demo == d.name).cloned().collect();
            Transfer {
                demo: d.name.clone(),
                learned_successes: results
                    .iter()
                    .filter(|r| r.demo == d.name && r.success)
                    .count(),
                transferred_successes: of_demo.iter().filter(|r| r.success).count(),
                results: of_demo,
                teacher_there,
            }
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::judge::Failure;

    fn step(time: f64, odom: Option<Pose>, map_pose: Option<Pose>) -> trace::TraceStep {
        trace::TraceStep {
            time,
            percept: robot::Percept {
                front: robot::Scan::from_parts(&[0.0], &[1.0], 8.0),
                rear: None,
            },
            command: Command { v: 0.2, omega: 0.0 },
            odom,
            ground_truth: None,
            map_pose,
        }
    }

    #[test]
    fn the_best_pose_source_recorded_is_taken_and_its_poses_only_where_recorded() {
        let p = Pose::new(1.0, 2.0, 0.5);
        let steps = [
            step(0.0, Some(p), None),
            step(0.1, Some(p), Some(p)),
            step(0.2, None, None),
        ];
        assert_eq!(PoseSource::best_in(&steps), Some(PoseSource::Tf));
        assert!(!PoseSource::GroundTruth.recorded_in(&steps));
        let poses = PoseSource::Odom.poses(&steps);
        assert_eq!(poses.iter().map(|r| r.time).collect::<Vec<_>>(), [0.0, 0.1]);
        assert_eq!(PoseSource::best_in(&steps[2..]), None);
        for source in PoseSource::ALL {
            assert_eq!(PoseSource::from_name(source.name()), Some(source));
        }
        assert_eq!(PoseSource::from_name("auto"), None);
    }

    /// A recording that runs into the wall south of the office's south corridor: its pose
    /// stops while the command still drives, which is a stall.
    #[test]
    fn a_recorded_run_stuck_at_a_wall_is_judged_a_stall() {
        let world = world::World::builtin("office").unwrap();
        let geometry = world::Geometry::new(&world.map, true);
        let annotations = world.annotations.clone().unwrap();
        let scene = Scene {
            geometry: &geometry,
            map: &world.map,
            annotations: &annotations,
        };
        let command = Command { v: 0.5, omega: 0.0 };
        let poses: Vec<RecordedPose> = (0..100)
            .map(|k| RecordedPose {
                time: k as f64 * 0.1,
                pose: Pose::new(
                    14.0,
                    -(k.min(30) as f64) * 0.05,
                    -std::f64::consts::FRAC_PI_2,
                ),
                command,
            })
            .collect();
        let j = judge_recording(&scene, Style::Left, Sense::Cw, &poses).unwrap();
        assert!(
            matches!(j.failures.first(), Some(Failure::Stall { time }) if (*time - 3.1).abs() < 1e-9),
            "{:?}",
            j.failures
        );
        assert_eq!(
            judge_recording(&scene, Style::Left, Sense::Cw, &poses[..1]),
            Err(RecordingError::TooShort(1))
        );
    }
}
