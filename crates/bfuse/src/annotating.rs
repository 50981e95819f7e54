//! `bfuse world annotate`: a map's annotations derived from its free space.

use crate::cli::AnnotateArgs;
use anyhow::{Context, Result};
use experiment::sweep::{DEMONSTRATIONS, demo_name};
use std::path::{Path, PathBuf};
use world::annotations::JunctionKind;
use world::{AnnotateOptions, Annotations};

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
    let r = &annotated.report;
    crate::files::write_file(&output, a.to_json().as_bytes())?;
    let count = |k| a.junctions.iter().filter(|j| j.kind == k).count();
    println!(
        "{}: {:.0} m² where the robot fits, corridors {:.2} m wide (median), {:.0} m of corridor loops",
        args.map,
        r.building_m2,
        2.0 * r.corridor_half_width_m,
        r.skeleton_m
    );
    println!(
        "  {} junctions ({} T, {} Y, {} X), {} open areas, {} circuits ({} tours), {} named starts",
        a.junctions.len(),
        count(JunctionKind::T),
        count(JunctionKind::Y),
        count(JunctionKind::X),
        a.open_areas.len(),
        a.circuits.len(),
        a.circuits.iter().filter(|c| c.tour).count(),
        a.starts.len()
    );
    if r.regions_left_out > 0 {
        println!(
            "  left out: {} other region(s) where the robot fits ({:.0} m²: the outside, or rooms it cannot reach)",
            r.regions_left_out, r.left_out_m2
        );
    }
    if r.small_blocks_filled > 0 {
        println!(
            "  {} obstacle(s) under {} m² not taken as blocks to go round",
            r.small_blocks_filled, args.min_block
        );
    }
    for w in &r.warnings {
        eprintln!("warning: {}: {w}", args.map);
    }
    for line in routes(a) {
        println!("  {line}");
    }
    for line in &route_set.refused {
        println!("  refused {line}");
    }
    println!(
        "  the routes cover {:.0}% of the building's corridors at least {} m wide (the middle of its passages)",
        100.0 * route_set.coverage,
        world::annotate::PASSAGE_MIN_M
    );
    println!("wrote {}", output.display());
    Ok(())
}

/// For each of the six demonstrations, its route's length, or why it has none.
pub fn routes(a: &Annotations) -> Vec<String> {
    DEMONSTRATIONS
        .iter()
        .map(|&(style, sense)| {
            let name = demo_name(style, sense);
            match teacher::route(a, style, sense) {
                Ok(c) => format!("{name:<11} route {} ({:.0} m)", c.name, c.length()),
                Err(e) if a.circuits.is_empty() => {
                    format!("{name:<11} no route: {e}; the map has no corridor loop")
                }
                Err(e) => format!("{name:<11} no route: {e}"),
            }
        })
        .collect()
}
