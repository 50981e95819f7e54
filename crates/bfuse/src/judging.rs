//! `bfuse judge`: one controller or one recorded run, judged in any annotated world. Its
//! exit code is the verdict: 0 when what it judges succeeds by the sweep's rule (four runs
//! of five, in proportion for other counts; a recording's one run), 1 when it fails.

use crate::bounds::check_duration;
use crate::cli::JudgeArgs;
use crate::scene::LoadedWorld;
use anyhow::{Context, Result, anyhow, bail};
use experiment::Judgement;
use experiment::sweep::SweepConfig;
use experiment::verdict::{self, JudgedRun, RecordedPose};
use serde::Serialize;
use std::path::Path;
use std::process::ExitCode;

/// The `--report` file.
#[derive(Serialize)]
struct Report<'a> {
    format: &'static str,
    world: &'a str,
    style: &'a str,
    direction: &'a str,
    /// The controller or the trace judged.
    judged: String,
    route: &'a str,
    successes: usize,
    runs: Vec<JudgedRun>,
    /// The scripted teacher judged from the same starts (a controller's judging only).
    #[serde(skip_serializing_if = "Option::is_none")]
    teacher_from_the_same_starts: Option<Ceiling>,
}

/// The teacher's runs from a controller's starts: the most a controller learned from it
/// can be expected to reach there.
#[derive(Serialize)]
struct Ceiling {
    successes: usize,
    runs: Vec<JudgedRun>,
}

/// Most runs one call judges (a typing error beyond).
const MAX_RUNS: usize = 10_000;

pub fn judge(args: &JudgeArgs) -> Result<ExitCode> {
    let (style, sense) = args.route.parse()?;
    if let Some(report) = &args.report {
        crate::files::check_parent(report)?;
    }
    let world = LoadedWorld::load(&args.world)?;
    let scene = world.experiment_scene().with_context(|| {
        format!(
            "--world {} (annotate it: bfuse world annotate)",
            args.world.world
        )
    })?;
    let route = verdict::task(&scene, style, sense)
        .with_context(|| format!("--world {}", args.world.world))?
        .route;
    let (judged, runs, ceiling) = match (&args.trace, &args.controller) {
        (Some(trace), _) => {
            let poses = recorded_poses(trace, args)?;
            let judgement = verdict::judge_recording(&scene, style, sense, &poses)
                .with_context(|| format!("{}", trace.display()))?;
            let p = poses[0].pose;
            let run = JudgedRun {
                start: [p.x, p.y, p.theta.to_degrees()],
                judgement,
            };
            (trace.display().to_string(), vec![run], None)
        }
        (None, Some(path)) => {
            check_duration(args.duration)?;
            if !(1..=MAX_RUNS).contains(&args.runs) {
                bail!(
                    "--runs: must be between 1 and {MAX_RUNS}, got {}",
                    args.runs
                );
            }
            let controller = crate::files::read_controller(path)?;
            let on = verdict::RouteRuns {
                style,
                sense,
                runs: args.runs,
                seed: args.seed,
                duration_s: args.duration,
            };
            let world = || format!("--world {}", args.world.world);
            let runs = verdict::judge_on_route(&scene, &controller, &on).with_context(world)?;
            let teacher = verdict::judge_teacher_on_route(&scene, &on).with_context(world)?;
            (path.display().to_string(), runs, Some(teacher))
        }
        (None, None) => bail!("give a TRACE to judge or --controller FILE.json"),
    };
    println!(
        "{judged} as {style} {sense} on {} of {} ({:.0} m):",
        route.name,
        world.world.name,
        route.length()
    );
    for (i, run) in runs.iter().enumerate() {
        println!("  run {}: {}", i + 1, describe(run));
    }
    let successes = runs.iter().filter(|r| r.judgement.success()).count();
    let needed = SweepConfig {
        starts: runs.len(),
        ..SweepConfig::default()
    }
    .needed();
    let succeeds = successes >= needed;
    println!(
        "{successes} of {} run(s) succeed, {needed} needed: {}",
        runs.len(),
        if succeeds {
            "success"
        } else {
            "failure (exit code 1)"
        }
    );
    let ceiling = ceiling.map(|runs| {
        let successes = runs.iter().filter(|r| r.judgement.success()).count();
        println!(
            "the scripted teacher from the same starts (the ceiling here): {successes} of {} succeed{}",
            runs.len(),
            first_reasons(&runs)
        );
        Ceiling { successes, runs }
    });
    if let Some(path) = &args.report {
        let report = Report {
            format: "bfuse-judge/1",
            world: &world.world.name,
            style: style.name(),
            direction: sense.name(),
            judged,
            route: &route.name,
            successes,
            runs,
            teacher_from_the_same_starts: ceiling,
        };
        let json = serde_json::to_string_pretty(&report).context("the report")?;
        crate::files::write_file(path, json.as_bytes())?;
        println!("wrote {}", path.display());
    }
    Ok(if succeeds {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

/// The failed runs counted by their first reason (`; failed first: trapped 3, stall 1`),
/// empty when none failed.
fn first_reasons(runs: &[JudgedRun]) -> String {
    let mut counts: Vec<(String, usize)> = Vec::new();
    for j in runs.iter().map(|r| &r.judgement).filter(|j| !j.success()) {
        let reason = j
            .failures
            .first()
            .map_or("none", |f| f.reason())
            .to_string();
        match counts.iter_mut().find(|(r, _)| *r == reason) {
            Some((_, n)) => *n += 1,
            None => counts.push((reason, 1)),
        }
    }
    if counts.is_empty() {
        return String::new();
    }
    let listed: Vec<String> = counts.iter().map(|(r, n)| format!("{r} {n}")).collect();
    format!("; failed first: {}", listed.join(", "))
}

/// One run's verdict in a line.
fn describe(run: &JudgedRun) -> String {
    let j: &Judgement = &run.judgement;
    let correct = j.passes.iter().filter(|p| p.correct()).count();
    let facts = format!(
        "from ({:.2}, {:.2}, {:.0}°), {:.1} m along the route in {:.0} s, {} junction(s) passed ({correct} the demonstrated way), style shown {}",
        run.start[0],
        run.start[1],
        run.start[2],
        j.progress_m,
        j.metrics.duration_s,
        j.passes.len(),
        j.shown.as_deref().unwrap_or("none"),
    );
    if j.success() {
        format!(
            "success{} — {facts}",
            if j.lap_closed { ", lap closed" } else { "" }
        )
    } else {
        let reasons: Vec<String> = j.failures.iter().map(ToString::to_string).collect();
        format!("failed: {} — {facts}", reasons.join("; "))
    }
}

/// Where a recorded run's poses can come from.
#[derive(Clone, Copy)]
struct PoseSource {
    /// Its name for --poses.
    name: &'static str,
    /// What the recording holds for it.
    recorded_as: &'static str,
    pose: fn(&trace::TraceStep) -> Option<robot::Pose>,
}

/// The sources, best first: `--poses auto` takes the first one recorded.
const POSE_SOURCES: [PoseSource; 3] = [
    PoseSource {
        name: "ground-truth",
        recorded_as: "/ground_truth",
        pose: |s| s.ground_truth,
    },
    PoseSource {
        name: "tf",
        recorded_as: "/tf linking map to base_link",
        pose: |s| s.map_pose,
    },
    PoseSource {
        name: "odom",
        recorded_as: "/odom",
        pose: |s| s.odom,
    },
];

/// A recorded run's poses, from the source --poses names.
fn recorded_poses(path: &Path, args: &JudgeArgs) -> Result<Vec<RecordedPose>> {
    let trace = crate::files::read_trace(path, &args.read)?;
    let recorded = |source: &PoseSource| trace.steps.iter().any(|s| (source.pose)(s).is_some());
    let source = match args.poses.as_str() {
        "auto" => *POSE_SOURCES
            .iter()
            .find(|source| recorded(source))
            .ok_or_else(|| {
                anyhow!(
                    "{}: no poses: neither /ground_truth, nor /tf linking map to base_link, nor /odom was recorded",
                    path.display()
                )
            })?,
        wanted => {
            let source = POSE_SOURCES
                .iter()
                .find(|source| source.name == wanted)
                .ok_or_else(|| {
                    anyhow!("--poses: expected auto, ground-truth, tf or odom, got {wanted:?}")
                })?;
            if !recorded(source) {
                bail!("{}: no {} recorded (--poses)", path.display(), source.recorded_as);
            }
            *source
        }
    };
    if source.name == "odom" {
        eprintln!(
            "warning: {}: judging odometry poses: they must be in the map's frame (odometry drifts)",
            path.display()
        );
    }
    Ok(trace
        .steps
        .iter()
        .filter_map(|s| {
            Some(RecordedPose {
                time: s.time,
                pose: (source.pose)(s)?,
                command: s.command,
            })
        })
        .collect())
}
