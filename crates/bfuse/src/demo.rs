//! `bfuse demo`: the scripted teacher drives a demonstration and records it.

use crate::bounds::check_duration;
use crate::cli::DemoArgs;
use crate::recording::TraceFile;
use crate::scene::LoadedWorld;
use anyhow::{Context, Result, bail};
use sim::{RobotParams, Simulator};
use std::path::{Path, PathBuf};
use teacher::{Imperfections, Style, Teacher, TeacherConfig};
use world::Sense;

pub fn demo(args: &DemoArgs) -> Result<()> {
    check_duration(args.duration)?;
    let imperfections = imperfections(args)?;
    let scene = LoadedWorld::load(&args.world)?;
    let jobs: Vec<(Style, Sense, PathBuf)> = if args.all {
        crate::files::create_folder(&args.output)?;
        // The experiment's six, each recorded as the sweep records it (one seed for all),
        // so DIR/left-cw.mcap is the demonstration `bfuse reproduce --seed` learns from.
        experiment::sweep::DEMONSTRATIONS
            .iter()
            .map(|&(style, sense)| {
                let name = format!("{}.mcap", experiment::sweep::demo_name(style, sense));
                (style, sense, args.output.join(name))
            })
            .collect()
    } else {
        let style: Style = args.style.parse().context("--style")?;
        let sense: Sense = args.direction.parse().context("--direction")?;
        jobs_for_one(&args.output)?;
        vec![(style, sense, args.output.clone())]
    };
    for (style, sense, path) in &jobs {
        one(&scene, *style, *sense, imperfections, args, args.seed, path)?;
    }
    Ok(())
}

fn jobs_for_one(output: &Path) -> Result<()> {
    if output.is_dir() {
        bail!(
            "-o {}: is a folder; give a file name (e.g. left-cw.mcap), or use --all to write the six demonstrations into it",
            output.display()
        );
    }
    Ok(())
}

fn imperfections(args: &DemoArgs) -> Result<Imperfections> {
    if args.perfect {
        return Ok(Imperfections::none());
    }
    if !(0.0..=1.0).contains(&args.inconsistency) {
        bail!(
            "--inconsistency: must be between 0 and 1, got {}",
            args.inconsistency
        );
    }
    Ok(Imperfections {
        inconsistency: args.inconsistency,
        ..Imperfections::default()
    })
}

fn one(
    scene: &LoadedWorld,
    style: Style,
    sense: Sense,
    imperfections: Imperfections,
    args: &DemoArgs,
    seed: u64,
    path: &Path,
) -> Result<()> {
    let Some(annotations) = scene.world.annotations.as_ref() else {
        bail!(
            "--world {}: the scripted teacher needs the world's annotations (circuits); this map has none (derive them: bfuse world annotate {})",
            args.world.world,
            args.world.world
        );
    };
    let params = RobotParams::default();
    let config = TeacherConfig::new(style, sense, imperfections, &params);
    let (mut rng, teacher_rng) = experiment::sweep::demonstration_streams(seed);
    let recoveries = crate::bounds::recoveries(args.recoveries)?;
    let mut teacher = Teacher::new(&scene.geometry, annotations, &config, teacher_rng)
        .with_context(|| format!("--world {}", args.world.world))?
        .with_recoveries(recoveries, experiment::sweep::recovery_stream(seed));
    let mut sim = Simulator::new(&scene.geometry, params.clone());
    let route = teacher.circuit().clone();
    let mut judge = experiment::Judge::for_simulator(
        experiment::Task {
            style,
            rule: style.turn_rule(sense),
            route: &route,
        },
        annotations,
        &sim,
    );
    let start = match &args.start {
        Some(text) => scene.start(&sim, text, &mut rng)?,
        None => teacher.start_pose(),
    };
    let mut file = TraceFile::create(path, &params, &scene.world.map, start)?;
    let steps = (args.duration / params.dt).round() as usize;
    let bar = console::Bar::new(steps as u64, &format!("{style}-{sense}"));
    let episode = experiment::run_episode(
        &mut sim,
        &mut teacher,
        start,
        args.duration,
        Some(annotations),
        &mut rng,
        |step| {
            bar.tick(step.after.steps);
            judge.observe(step);
            file.record(step)
        },
    )?;
    bar.finish();
    let recorded = file.finish()?;
    let (name, file) = (format!("{style} {sense}"), path.display().to_string());
    let (m, circuit) = (&episode.metrics, teacher.circuit());
    println!(
        "{}",
        report::runs::demonstration_line(&name, recorded, m, circuit, &file)
    );
    if recoveries.per_min > 0.0 {
        let shown = teacher.perturbations_shown();
        println!("{}", report::runs::recoveries_line(&shown, recorded));
    }
    // The teacher is a stand-in for a person; where the judge cannot see its style, the
    // controllers learned from it are judged against a style it did not show.
    let judgement = judge.finish(args.duration);
    if !judgement.success() {
        let reasons: Vec<String> = judgement.failures.iter().map(ToString::to_string).collect();
        eprintln!(
            "warning: the judge does not pass this demonstration as {style} {sense} on {}: {}",
            route.name,
            reasons.join("; ")
        );
    }
    Ok(())
}
