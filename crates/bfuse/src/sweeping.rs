//! `bfuse sweep` and `bfuse merge`: the experiment into a results folder, one shard of it
//! or all, and shards' folders combined into one.

use crate::cli::{ExperimentArgs, MergeArgs, SweepArgs};
use crate::results::{append_to, plan, prepare, read_meta, read_results, sweep_into};
use crate::scene::LoadedWorld;
use anyhow::{Context, Result, bail};
use experiment::store::{self, META_FILE, Merged, RESULTS_FILE, SweepMeta};
use std::io::Write;
use std::path::PathBuf;

/// `K/N` with 1 ≤ K ≤ N.
fn parse_shard(text: &str) -> Result<(usize, usize)> {
    let parsed = text
        .split_once('/')
        .and_then(|(k, n)| Some((k.trim().parse().ok()?, n.trim().parse().ok()?)));
    match parsed {
        Some((k, n)) if (1..=n).contains(&k) => Ok((k, n)),
        _ => bail!("--shard: expected K/N with 1 ≤ K ≤ N (e.g. 2/4), got {text:?}"),
    }
}

pub fn sweep(args: &SweepArgs) -> Result<()> {
    if args.experiment.estimator.len() > 1 {
        bail!("--estimator: sweep takes one estimator (reproduce sets several side by side)");
    }
    let shard = args.shard.as_deref().map(parse_shard).transpose()?;
    let world = LoadedWorld::load(&args.experiment.world)?;
    sweep_into(&args.experiment, &args.output, shard, &world)?;
    println!("results in {}", args.output.join(RESULTS_FILE).display());
    Ok(())
}

pub fn merge(args: &MergeArgs) -> Result<()> {
    let mut meta: Option<(SweepMeta, PathBuf)> = None;
    let mut merged = Merged::default();
    for dir in &args.shards {
        if !dir.is_dir() {
            bail!("{}: no such folder", dir.display());
        }
        let Some(found) = read_meta(dir)? else {
            bail!("{}: not a results folder (no {META_FILE})", dir.display());
        };
        match &meta {
            Some((first, from)) => {
                if let Some(why) = found.mismatch(first) {
                    bail!("{}: {why}, unlike {}", dir.display(), from.display());
                }
            }
            None => {
                if let Some(why) = found.mismatch(&found.as_swept_here()) {
                    bail!("{}: {why}", dir.display());
                }
                meta = Some((found, dir.clone()));
            }
        }
        merged.add(read_results(dir)?);
    }
    let Some((meta, _)) = meta else {
        bail!("no results folders given");
    };
    prepare(&args.output, &meta)?;
    let already = store::controllers(&read_results(&args.output)?);
    let path = args.output.join(RESULTS_FILE);
    let mut file = append_to(&args.output)?;
    let mut added = 0;
    for r in merged.missing_from(&already) {
        file.write_all(store::result_line(r).as_bytes())
            .with_context(|| format!("{}", path.display()))?;
        added += 1;
    }
    let expected = {
        let quick = ExperimentArgs {
            seed: meta.seed,
            quick: meta.quick,
            threads: None,
            world: crate::cli::WorldArgs {
                world: meta.world.clone(),
                unknown: crate::cli::UnknownArgs::default(),
            },
            estimator: vec![meta.estimator.clone()],
            // Only the number of controllers is read, which the remedies do not change.
            remedies: crate::cli::RemedyArgs::default(),
        };
        let plan = plan(&quick)?.plan;
        plan.demos.len() * plan.subsets.len()
    };
    let total = already.len() + added;
    println!(
        "{} controllers from {} folder{} ({added} new) → {}: {}",
        merged.results().len(),
        args.shards.len(),
        if args.shards.len() == 1 { "" } else { "s" },
        path.display(),
        if total >= expected {
            format!("complete ({total} of {expected})")
        } else {
            format!(
                "{total} of {expected}: {} still to sweep (any missing shard; `bfuse sweep` on this folder runs them)",
                expected - total
            )
        }
    );
    Ok(())
}
