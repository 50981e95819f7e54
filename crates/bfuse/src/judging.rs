//! `bfuse judge`: one controller or one recorded run, judged in any annotated world. Its
//! exit code is the verdict: 0 when what it judges succeeds by the sweep's rule (four runs
//! of five, in proportion for other counts; a recording's one run), 1 when it fails.

use crate::bounds::check_duration;
use crate::cli::JudgeArgs;
use crate::scene::LoadedWorld;
use anyhow::{Context, Result, anyhow, bail};
use experiment::sweep::SweepConfig;
use experiment::verdict::{self, JudgedRun, PoseSource, RecordedPose};
use report::judging::{Ceiling, Report, successes};
use std::path::Path;
use std::process::ExitCode;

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
    let needed = SweepConfig {
        starts: runs.len(),
        ..SweepConfig::default()
    }
    .needed();
    print!("{}", report::judging::runs_text(&runs, needed));
    let successes = successes(&runs);
    let succeeds = successes >= needed;
    let ceiling = ceiling.map(|runs| {
        let ceiling = Ceiling::of(runs);
        println!("{}", report::judging::ceiling_line(&ceiling));
        ceiling
    });
    if let Some(path) = &args.report {
        let report = Report {
            format: Report::FORMAT,
            world: &world.world.name,
            style: style.name(),
            direction: sense.name(),
            judged,
            route: &route.name,
            successes,
            runs,
            teacher_from_the_same_starts: ceiling,
        };
        crate::files::write_file(path, report.to_json().as_bytes())?;
        println!("wrote {}", path.display());
    }
    Ok(if succeeds {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

/// A recorded run's poses, from the source --poses names.
fn recorded_poses(path: &Path, args: &JudgeArgs) -> Result<Vec<RecordedPose>> {
    let trace = crate::files::read_trace(path, &args.read)?;
    let source = match args.poses.as_str() {
        "auto" => PoseSource::best_in(&trace.steps).ok_or_else(|| {
            anyhow!(
                "{}: no poses: neither /ground_truth, nor /tf linking map to base_link, nor /odom was recorded",
                path.display()
            )
        })?,
        wanted => {
            let source = PoseSource::from_name(wanted).ok_or_else(|| {
                anyhow!("--poses: expected auto, ground-truth, tf or odom, got {wanted:?}")
            })?;
            if !source.recorded_in(&trace.steps) {
                bail!("{}: no {} recorded (--poses)", path.display(), source.recorded_as());
            }
            source
        }
    };
    if source == PoseSource::Odom {
        eprintln!(
            "warning: {}: judging odometry poses: they must be in the map's frame (odometry drifts)",
            path.display()
        );
    }
    Ok(source.poses(&trace.steps))
}
