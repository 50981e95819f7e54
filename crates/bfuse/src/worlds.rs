//! Loading worlds from the built-in set or from ROS map files, and the `world` commands.

use crate::cli::{ExportArgs, ShowArgs};
use anyhow::{Context, Result, bail};
use std::path::{Path, PathBuf};
use world::mapfile::MapMeta;
use world::{Annotations, OccupancyMap, World};

/// A built-in world by name, or a map YAML file (with annotations beside it, if any).
pub fn load(spec: &str) -> Result<World> {
    match World::from_spec(spec) {
        Some(Ok(world)) => return Ok(world),
        Some(Err(e)) => bail!("world: {e}"),
        None => {}
    }
    let path = Path::new(spec);
    let is_file_like = path.extension().is_some_and(|e| e == "yaml" || e == "yml");
    if !is_file_like {
        bail!(
            "world: no built-in world \"{spec}\" (built-in: {}, or office:corridor=W); give a map_server YAML file to load a map",
            world::BUILTIN.join(", ")
        );
    }
    let text = std::fs::read_to_string(path).with_context(|| format!("{}", path.display()))?;
    let meta = MapMeta::parse_yaml(&text).with_context(|| format!("{}", path.display()))?;
    let image_path = path.parent().unwrap_or(Path::new("")).join(&meta.image);
    let image = std::fs::read(&image_path)
        .with_context(|| format!("{}: image \"{}\"", path.display(), meta.image))?;
    let map = OccupancyMap::from_image(meta, &image)
        .with_context(|| format!("{}", image_path.display()))?;
    let annotations_path = annotations_path(path);
    let annotations = match std::fs::read(&annotations_path) {
        Ok(bytes) => Some(
            Annotations::parse(&bytes)
                .with_context(|| format!("{}", annotations_path.display()))?,
        ),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => None,
        Err(e) => return Err(e).with_context(|| format!("{}", annotations_path.display())),
    };
    let name = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    Ok(World {
        name,
        map,
        annotations,
    })
}

/// `map.yaml` → `map.annotations.json`.
pub fn annotations_path(yaml: &Path) -> PathBuf {
    let stem = yaml
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    yaml.with_file_name(format!("{stem}.annotations.json"))
}

pub fn list() -> Result<()> {
    for name in world::BUILTIN {
        let w = World::builtin(name).expect("listed built-in worlds exist");
        let a = w.annotations.as_ref();
        println!(
            "{name}\t{}{:.1} × {:.1} m at {} cm cells, {}, {}, {}",
            w.office_dimensions().map_or(String::new(), |d| format!(
                "{} m corridors, ",
                d.corridor_width
            )),
            w.map.width as f64 * w.map.meta.resolution,
            w.map.height as f64 * w.map.meta.resolution,
            w.map.meta.resolution * 100.0,
            crate::words::count(a.map_or(0, |a| a.junctions.len()), "junction"),
            crate::words::count(a.map_or(0, |a| a.starts.len()), "named start"),
            crate::words::count(a.map_or(0, |a| a.circuits.len()), "circuit"),
        );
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
    let mut world = load(&args.world)?;
    if args.unknown_free {
        world
            .map
            .data
            .iter_mut()
            .filter(|v| **v < 0)
            .for_each(|v| *v = 0);
    }
    if let Some(path) = &args.annotations {
        let bytes = std::fs::read(path).with_context(|| format!("{}", path.display()))?;
        world.annotations =
            Some(Annotations::parse(&bytes).with_context(|| format!("{}", path.display()))?);
    }
    let mut pic = draw::Picture::new(&world.map);
    pic.title = format!("world {}", world.name);
    if let Some(a) = &world.annotations {
        pic.annotate(a);
    }
    crate::picture::write(&pic, &args.output)?;
    println!("wrote {}", args.output.display());
    Ok(())
}

pub fn export(args: &ExportArgs) -> Result<()> {
    let mut world = load(&args.world)?;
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

/// Refuses, before any work is done, a file path that is a folder or whose folder does not
/// exist.
pub fn check_parent(path: &Path) -> Result<()> {
    if path.is_dir() {
        bail!("{}: is a folder; give a file name", path.display());
    }
    match path.parent() {
        Some(dir) if !dir.as_os_str().is_empty() && !dir.is_dir() => {
            bail!(
                "{}: folder {} does not exist",
                path.display(),
                dir.display()
            )
        }
        _ => Ok(()),
    }
}

/// Writes a file whole, naming it in any error.
pub fn write_file(path: &Path, bytes: &[u8]) -> Result<()> {
    std::fs::write(path, bytes).with_context(|| format!("{}", path.display()))
}
