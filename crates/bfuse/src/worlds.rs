//! `bfuse world list`, `show` and `export`: the built-in worlds, a world drawn with its
//! annotations, and a world written as ROS map_server files.

use crate::cli::{ExportArgs, ShowArgs};
use crate::files::write_file;
use crate::scene::{annotations_path, load_world};
use anyhow::{Context, Result, bail};
use std::path::Path;
use world::{Annotations, World};

pub fn list() -> Result<()> {
    for name in world::BUILTIN {
        let w = World::builtin(name).expect("listed built-in worlds exist");
        println!("{}", report::worlds::listed(name, &w));
    }
    println!(
        "office:corridor=W\tthe office with corridors W m wide ({}…{} m), annotations derived for it",
        world::CORRIDOR_WIDTHS.start(),
        world::CORRIDOR_WIDTHS.end()
    );
    Ok(())
}

pub fn show(args: &ShowArgs) -> Result<()> {
    crate::picture::check_output(&args.output)?;
    refuse_the_map_s_own_image(&args.world, &args.output)?;
    let mut world = load_world(&args.world)?;
    // The map as it is read: unknown cells read as free are drawn free; those read as
    // obstacles stay grey.
    let reading = world::read_cells(&world.map, args.unknown.cells());
    reading.mark_free(&mut world.map);
    println!(
        "{}: {}",
        args.world,
        reading.describe(world.map.meta.resolution)
    );
    if let Some(path) = &args.annotations {
        let bytes = std::fs::read(path).with_context(|| format!("{}", path.display()))?;
        world.annotations =
            Some(Annotations::parse(&bytes).with_context(|| format!("{}", path.display()))?);
    }
    let mut pic = draw::Picture::new(&world.map);
    pic.title = format!("world {}", world.name);
    if let Some(a) = &world.annotations {
        pic.annotate(a);
        report::worlds::draw_routes(&mut pic, a);
    }
    crate::picture::write(&pic, &args.output)?;
    println!("wrote {}", args.output.display());
    Ok(())
}

/// `world show MAP.yaml -o MAP.png` would draw over the map's own image (a user's only copy,
/// perhaps): refused, naming both.
fn refuse_the_map_s_own_image(map: &str, output: &Path) -> Result<()> {
    if !map.ends_with(".yaml") || !output.exists() {
        return Ok(());
    }
    let yaml = Path::new(map);
    let text = std::fs::read_to_string(yaml).with_context(|| map.to_string())?;
    let Ok(meta) = world::mapfile::MapMeta::parse_yaml(&text) else {
        return Ok(()); // loading the world names the error
    };
    let image = yaml.parent().unwrap_or(Path::new("")).join(&meta.image);
    let same = |a: &Path, b: &Path| match (std::fs::canonicalize(a), std::fs::canonicalize(b)) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    };
    if same(&image, output) {
        bail!(
            "-o {}: is the image of {map}; drawing there would overwrite the map (give another file name)",
            output.display()
        );
    }
    Ok(())
}

pub fn export(args: &ExportArgs) -> Result<()> {
    let mut world = load_world(&args.world)?;
    if args.output.exists() && !args.output.is_dir() {
        bail!("{}: exists and is not a folder", args.output.display());
    }
    std::fs::create_dir_all(&args.output).with_context(|| format!("{}", args.output.display()))?;
    let stem = world.name.clone();
    world.map.meta.image = format!("{stem}.pgm");
    let yaml = args.output.join(format!("{stem}.yaml"));
    let pgm = args.output.join(&world.map.meta.image);
    write_file(&pgm, &world.map.to_pgm())?;
    write_file(&yaml, world.map.to_yaml().as_bytes())?;
    println!("wrote {} and {}", yaml.display(), pgm.display());
    if let Some(a) = &world.annotations {
        let path = annotations_path(&yaml);
        write_file(&path, a.to_json().as_bytes())?;
        println!("wrote {}", path.display());
    }
    Ok(())
}
