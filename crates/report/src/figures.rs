//! The trajectory figure (the paper's Fig. 4): centre clockwise, centre counter-clockwise,
//! right and left, each with its showcase controller's path over one judged run.

use crate::{Block, Report};
use experiment::sweep::{self, ControllerResult, Scene, SweepConfig, SweepError, Swept};

/// The demonstrations of the figure's panels, in the paper's order.
const PANELS: [&str; 4] = ["centre-cw", "centre-ccw", "right-cw", "left-cw"];

/// The successful controller a figure shows: the full set if it succeeded, else the one with
/// the most successful runs, then the most types.
pub(crate) fn showcase(results: &[ControllerResult], demo: &str) -> Option<u8> {
    sweep::results_of(results, demo)
        .filter(|r| r.success)
        .max_by_key(|r| (r.bits == 255, r.successes, r.bits.count_ones(), r.bits))
        .map(|r| r.bits)
}

/// One panel: a demonstration and, if one of its controllers succeeded, the showcase
/// controller's subset and path.
pub struct Panel {
    /// The demonstration.
    pub demo: String,
    /// The subset shown and its path, metres.
    pub shown: Option<(u8, Vec<[f64; 2]>)>,
}

/// The figure's panels, and the length of the run they show.
pub struct Trajectories {
    /// The panels, of the demonstrations swept.
    pub panels: Vec<Panel>,
    /// Simulated seconds of each path.
    pub run_duration_s: f64,
}

/// Drives each panel's showcase controller from its demonstration's first start for one
/// judged run's length.
pub fn trajectories(
    scene: &Scene,
    swept: &Swept,
    config: &SweepConfig,
) -> Result<Trajectories, SweepError> {
    let mut panels = Vec::new();
    for name in PANELS {
        let Some(demo) = swept.demos.iter().find(|d| d.name == name) else {
            continue;
        };
        let shown = match showcase(&swept.results, name) {
            Some(bits) => {
                let poses = sweep::trajectory(scene, demo, bits, config, config.run_duration_s)?;
                Some((bits, poses.iter().map(|p| [p.x, p.y]).collect()))
            }
            None => None,
        };
        panels.push(Panel {
            demo: name.to_string(),
            shown,
        });
    }
    Ok(Trajectories {
        panels,
        run_duration_s: config.run_duration_s,
    })
}

impl Trajectories {
    /// The figure on `map`, its SVG and PNG added to `report`; none without panels.
    pub(crate) fn figure(&self, map: &world::OccupancyMap, report: &mut Report) -> Option<Block> {
        if self.panels.is_empty() {
            return None;
        }
        let mut pictures = Vec::new();
        let mut shown = Vec::new();
        for Panel {
            demo: name,
            shown: path,
        } in &self.panels
        {
            let mut picture = draw::Picture::new(map);
            match path {
                Some((bits, path)) => {
                    if let Some(&start) = path.first() {
                        picture.push(draw::Shape::Circle {
                            centre: start,
                            radius: 0.5,
                            colour: draw::Colour::RED,
                            filled: true,
                        });
                    }
                    picture.path(path.clone(), draw::Colour::RED, 0.12);
                    picture.title = format!("{name}: {}", sweep::subset_name(*bits));
                    shown.push(format!("{name} learned with {}", sweep::subset_name(*bits)));
                }
                None => {
                    picture.title = format!("{name}: no successful controller");
                    shown.push(format!("{name}: no successful controller to show"));
                }
            }
            pictures.push(picture);
        }
        let svg = draw::panels_svg(&pictures, 2);
        report.file("trajectories.svg", svg.clone());
        report.file("trajectories.png", draw::panels_png(&pictures, 2, 2));
        Some(Block::Figure {
            inline: svg,
            svg: "trajectories.svg".into(),
            png: "trajectories.png".into(),
            caption: format!(
                "Trajectories of learned controllers over one judged run ({:.0} simulated seconds) from a random start (red disc) on each demonstration's route, as the paper's Fig. 4 (panels left to right, top to bottom): {}. Each panel's controller was picked by the judge's verdict, as the paper's figure shows successful ones: the full set if it succeeded, else the one with the most successful runs.",
                self.run_duration_s,
                shown.join("; ")
            ),
        })
    }
}
