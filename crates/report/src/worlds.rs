//! A world in words and drawn (`bfuse world list`, `world annotate`, `world show`): what a
//! built-in world is, what annotating a map found, and the six demonstrations' routes in it,
//! a line each or drawn over the map.

use crate::words::count;
use draw::{Colour, Picture};
use experiment::sweep::{DEMONSTRATIONS, demo_name};
use std::fmt::Write;
use world::annotate::Annotated;
use world::annotations::JunctionKind;
use world::{Annotations, World};

/// A built-in world's line in `bfuse world list`: its corridors (the office's), size, cells,
/// annotations and purpose, after its name and a tab.
pub fn listed(name: &str, w: &World) -> String {
    let a = w.annotations.as_ref();
    format!(
        "{name}\t{}{:.1} × {:.1} m at {} cm cells, {}, {}, {}: {}",
        w.office_dimensions().map_or(String::new(), |d| format!(
            "{} m corridors, ",
            d.corridor_width
        )),
        w.map.width as f64 * w.map.meta.resolution,
        w.map.height as f64 * w.map.meta.resolution,
        w.map.meta.resolution * 100.0,
        count(a.map_or(0, |a| a.junctions.len()), "junction"),
        count(a.map_or(0, |a| a.starts.len()), "named start"),
        count(a.map_or(0, |a| a.circuits.len()), "circuit"),
        world::purpose(name).unwrap_or_default(),
    )
}

/// What annotating the map named `map` found, a line each: the building, its junctions and
/// circuits, and what was left out (`min_block_m2`: the smallest block gone round).
pub fn annotated(map: &str, annotated: &Annotated, min_block_m2: f64) -> String {
    let (a, r) = (&annotated.annotations, &annotated.report);
    let mut s = String::new();
    let kind = |k| a.junctions.iter().filter(|j| j.kind == k).count();
    let _ = writeln!(
        s,
        "{map}: {:.0} m² where the robot fits, corridors {:.2} m wide (median), {:.0} m of corridor loops",
        r.building_m2,
        2.0 * r.corridor_half_width_m,
        r.skeleton_m
    );
    let _ = writeln!(
        s,
        "  {} junctions ({} T, {} Y, {} X), {} open areas, {} circuits ({} tours), {} named starts",
        a.junctions.len(),
        kind(JunctionKind::T),
        kind(JunctionKind::Y),
        kind(JunctionKind::X),
        a.open_areas.len(),
        a.circuits.len(),
        a.circuits.iter().filter(|c| c.tour).count(),
        a.starts.len()
    );
    if r.regions_left_out > 0 {
        let _ = writeln!(
            s,
            "  left out: {} other region(s) where the robot fits ({:.0} m²: the outside, or rooms it cannot reach)",
            r.regions_left_out, r.left_out_m2
        );
    }
    if r.small_blocks_filled > 0 {
        let _ = writeln!(
            s,
            "  {} obstacle(s) under {min_block_m2} m² not taken as blocks to go round",
            r.small_blocks_filled
        );
    }
    s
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

/// The routes of a map annotated: each demonstration's (or why it has none), the corridor
/// graph's circuits `refused` and the share of the corridors the routes cover (`coverage`,
/// `experiment::routes::RouteSet`'s); a line each.
pub fn routes_found(a: &Annotations, refused: &[String], coverage: f64) -> String {
    let mut s = String::new();
    for line in routes(a) {
        let _ = writeln!(s, "  {line}");
    }
    for line in refused {
        let _ = writeln!(s, "  refused {line}");
    }
    let _ = writeln!(
        s,
        "  the routes cover {:.0}% of the building's corridors at least {} m wide (the middle of its passages)",
        100.0 * coverage,
        world::annotate::PASSAGE_MIN_M
    );
    s
}

/// Colours of the six demonstrations' routes, in their order.
const ROUTE_COLOURS: [Colour; 6] = [
    Colour(31, 119, 180),
    Colour(174, 199, 232),
    Colour(214, 39, 40),
    Colour(255, 152, 150),
    Colour(44, 160, 44),
    Colour(152, 223, 138),
];

/// On a map whose routes followers traced, each demonstration's route, and in the legend
/// why a style has none; nothing on a map whose circuits are the corridor graph's alone.
pub fn draw_routes(pic: &mut Picture, a: &Annotations) {
    if a.circuits.iter().all(|c| c.traced_by.is_none()) {
        return;
    }
    for (&(style, sense), colour) in DEMONSTRATIONS.iter().zip(ROUTE_COLOURS) {
        let name = demo_name(style, sense);
        match teacher::route(a, style, sense) {
            Ok(c) => {
                let kind = if c.open { "open route" } else { "loop" };
                pic.route(
                    c,
                    colour,
                    format!("{name}: {kind} {} ({:.0} m)", c.name, c.length()),
                );
            }
            Err(_) => {
                let why = format!("{name}: no route (its follower drove no {sense} way here)");
                pic.legend(Colour(160, 160, 160), why);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_office_has_a_route_for_every_demonstration_and_says_its_size() {
        let office = World::builtin("office").unwrap();
        let a = office.annotations.as_ref().unwrap();
        let lines = routes(a);
        assert_eq!(lines.len(), 6);
        assert!(lines.iter().all(|l| l.contains(" route ")), "{lines:?}");
        assert!(lines[0].starts_with("left-cw "), "{lines:?}");
        let line = listed("office", &office);
        assert!(line.starts_with("office\t"), "{line}");
        assert!(
            line.contains(" cm cells, ") && line.contains("circuit"),
            "{line}"
        );
    }

    #[test]
    fn a_map_without_circuits_says_why_each_demonstration_has_no_route() {
        let mut a = World::builtin("office").unwrap().annotations.unwrap();
        a.circuits.clear();
        for line in routes(&a) {
            assert!(line.ends_with("; the map has no corridor loop"), "{line}");
        }
    }
}
