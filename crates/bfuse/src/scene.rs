//! The world and the robot a command runs with, as the flags ask: a built-in world or ROS
//! map files (with annotations beside them, if any) loaded with its geometry, the start pose,
//! and the robot's sensor noise.

use crate::cli::{StartArgs, WorldArgs};
use anyhow::{Context, Result, bail};
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use robot::Pose;
use sim::{Noise, RobotParams, Simulator, Start};
use std::path::{Path, PathBuf};
use world::mapfile::MapMeta;
use world::{Annotations, Geometry, OccupancyMap, World};

/// A world loaded with its geometry, as the flags ask.
pub struct LoadedWorld {
    pub world: World,
    pub geometry: Geometry,
}

impl LoadedWorld {
    pub fn load(args: &WorldArgs) -> Result<LoadedWorld> {
        let world = load_world(&args.world)?;
        let reading = world::read_cells(&world.map, args.unknown.cells());
        let geometry = Geometry::read(&world.map, &reading);
        Ok(LoadedWorld { world, geometry })
    }

    /// The start pose the user asked for, checked against the map, and the generator of
    /// the run's random choices after drawing it.
    pub fn place(&self, sim: &Simulator, args: &StartArgs) -> Result<(Pose, Xoshiro256PlusPlus)> {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(args.seed);
        let start = self.start(sim, &args.pose, &mut rng)?;
        Ok((start, rng))
    }

    /// The start pose `text` names, checked against the map.
    pub fn start(&self, sim: &Simulator, text: &str, rng: &mut Xoshiro256PlusPlus) -> Result<Pose> {
        let start: Start = text.parse()?;
        sim::resolve_start(
            &start,
            &self.geometry,
            self.world.annotations.as_ref(),
            |p| sim.collides(p),
            rng,
        )
        .with_context(|| format!("world {}", self.world.name))
    }

    /// The world as the experiment runs in it, which needs its annotations.
    pub fn experiment_scene(&self) -> Result<experiment::sweep::Scene<'_>> {
        let Some(annotations) = self.world.annotations.as_ref() else {
            bail!("the experiment needs a world with annotations (junctions and circuits)");
        };
        Ok(experiment::sweep::Scene {
            geometry: &self.geometry,
            map: &self.world.map,
            annotations,
        })
    }
}

/// A built-in world by name, or a map YAML file (with annotations beside it, if any).
pub fn load_world(spec: &str) -> Result<World> {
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

/// The robot `--noise` asks for: the Pioneer, with Stage-style sensor noise if given.
pub fn robot_params(noise: Option<&str>) -> Result<RobotParams> {
    let mut params = RobotParams::default();
    if let Some(n) = noise {
        let [c, p, deg] = crate::bounds::numbers::<3>("noise", n)?;
        if c < 0.0 || p < 0.0 || deg < 0.0 {
            bail!("--noise: standard deviations must not be negative, got \"{n}\"");
        }
        params.noise = Noise {
            range_const: c,
            range_prop: p,
            angular: deg.to_radians(),
        };
    }
    Ok(params)
}
