//! `bfuse teach`: teaching by correction. The scripted teacher demonstrates, a controller is
//! learned, and then, round by round, the controller drives while the teacher takes over
//! where it errs; every correction is recorded and the controller learned again.

use crate::cli::TeachArgs;
use anyhow::{Context, Result, bail};
use behaviors::PrimitiveSet;
use experiment::sweep::{self, SweepConfig};
use experiment::teach::{TeachConfig, correction_file, is_correction_file};
use report::words::count;

/// Most rounds one call runs (each learns again from every correction before it).
const MAX_ROUNDS: usize = 20;
/// Most takeover seconds per round: an hour of a person's driving.
const MAX_BUDGET_S: f64 = 3600.0;

/// Removes the correction traces an earlier `teach` left in `dir`: a rerun that records
/// fewer would leave them beside its own, and `bfuse learn … correction-*.mcap` would learn
/// from them too.
fn remove_earlier_corrections(dir: &std::path::Path) -> Result<()> {
    let entries = std::fs::read_dir(dir).with_context(|| format!("{}", dir.display()))?;
    let mut removed = 0;
    for entry in entries {
        let entry = entry.with_context(|| format!("{}", dir.display()))?;
        if entry.file_name().to_str().is_some_and(is_correction_file) {
            std::fs::remove_file(entry.path())
                .with_context(|| format!("{}", entry.path().display()))?;
            removed += 1;
        }
    }
    if removed > 0 {
        println!(
            "removed {} an earlier run left in {}",
            count(removed, "correction trace"),
            dir.display()
        );
    }
    Ok(())
}

pub fn teach(args: &TeachArgs) -> Result<()> {
    let (style, sense) = args.route.parse()?;
    let types = PrimitiveSet::parse_types(&args.selection.types).context("--types")?;
    let bits = sweep::subset_bits(types);
    if args.rounds > MAX_ROUNDS {
        bail!(
            "--rounds: at most {MAX_ROUNDS} (each round learns again from every correction), got {}",
            args.rounds
        );
    }
    if !(args.budget.is_finite() && args.budget > 0.0 && args.budget <= MAX_BUDGET_S) {
        bail!(
            "--budget: must be a number of seconds in (0, {MAX_BUDGET_S}], got {}",
            args.budget
        );
    }
    let teach = TeachConfig {
        rounds: args.rounds,
        budget_s: args.budget,
        ..TeachConfig::default()
    };
    let config = crate::results::with_remedies(
        SweepConfig {
            demo_seed: args.seed,
            learn_seed: args.seed,
            eval_seed: args.seed,
            estimator: crate::results::estimator(&args.estimator)?,
            ..SweepConfig::default()
        },
        &args.remedies,
    )?;
    crate::files::create_folder(&args.output)?;
    let world = crate::scene::LoadedWorld::load(&args.world)?;
    let scene = world.experiment_scene().with_context(|| {
        format!(
            "--world {} (annotate it: bfuse world annotate)",
            args.world.world
        )
    })?;
    let demo = sweep::demonstrate(&scene, style, sense, &config)
        .with_context(|| format!("--world {}", args.world.world))?;
    let demo_path = args.output.join("demonstration.mcap");
    crate::files::write_file(&demo_path, &demo.trace_file)?;
    println!(
        "{}: the teacher demonstrated {style} {sense} on {} for {:.0} s; wrote {}",
        sweep::subset_name(bits),
        demo.route.name,
        config.demo_duration_s,
        demo_path.display()
    );
    if config.dmax_rule != sweep::DmaxRule::Fixed {
        println!(
            "dmax chosen on the demonstration (--dmax {}): {} m, for every round",
            args.remedies.dmax, demo.dmax
        );
    }
    let needed = config.needed();
    let taught = experiment::teach::teach(&scene, &demo, bits, &config, &teach, |round| {
        println!("{}", report::rounds::round_line(round, needed));
    })?;
    remove_earlier_corrections(&args.output)?;
    let mut corrections = Vec::new();
    for (i, (round, file)) in taught.corrections.iter().enumerate() {
        let path = args.output.join(correction_file(*round, i + 1));
        crate::files::write_file(&path, file)?;
        corrections.push(path);
    }
    let controller = args.output.join("controller.json");
    let last = taught
        .controllers
        .last()
        .expect("teaching learns at least the zero-round controller");
    crate::files::write_file(&controller, last.to_json().as_bytes())?;
    let rounds = args.output.join("rounds.json");
    let json = serde_json::to_string_pretty(&taught.rounds).context("rounds.json")?;
    crate::files::write_file(&rounds, json.as_bytes())?;
    println!(
        "wrote {}, {} and {} in {}",
        controller.display(),
        rounds.display(),
        count(corrections.len(), "correction trace"),
        args.output.display()
    );
    println!(
        "the same controller again: bfuse learn {} {} --types {} --seed {} -o again.json",
        demo_path.display(),
        args.output.join("correction-*.mcap").display(),
        sweep::subset_name(bits),
        args.seed
    );
    Ok(())
}
