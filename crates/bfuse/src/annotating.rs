//! `bfuse world annotate`: a map's annotations derived from its free space.

use crate::cli::AnnotateArgs;
use anyhow::{Context, Result};
use std::path::{Path, PathBuf};
use world::AnnotateOptions;

pub fn annotate(args: &AnnotateArgs) -> Result<()> {
    let output = match &args.output {
        Some(path) => path.clone(),
        None if world::World::builtin(&args.map).is_some() => {
            PathBuf::from(format!("{}.annotations.json", args.map))
        }
        None => crate::scene::annotations_path(Path::new(&args.map)),
    };
    crate::files::check_parent(&output)?;
    let world = crate::scene::load_world(&args.map)?;
    let options = AnnotateOptions {
        clearance_m: args.clearance,
        min_block_m2: args.min_block,
        open_factor: args.open_factor,
        fit_length_m: args.fit_length,
        unknown: args.unknown.cells(),
    };
    let mut annotated = world::annotate(&world.map, &options)
        .with_context(|| format!("{}: cannot annotate", args.map))?;
    // The routes are what the styles' followers drive there, not the corridor graph's.
    let reading = world::read_cells(&world.map, options.unknown);
    let geometry = world::Geometry::read(&world.map, &reading);
    let route_set = experiment::routes::route_set(&geometry, &annotated);
    annotated.annotations.circuits = route_set.circuits;
    let a = &annotated.annotations;
    crate::files::write_file(&output, a.to_json().as_bytes())?;
    print!(
        "{}",
        report::worlds::annotated(&args.map, &annotated, args.min_block)
    );
    for w in &annotated.report.warnings {
        eprintln!("warning: {}: {w}", args.map);
    }
    print!(
        "{}",
        report::worlds::routes_found(a, &route_set.refused, route_set.coverage)
    );
    println!("wrote {}", output.display());
    Ok(())
}
