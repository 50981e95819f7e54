//! Writing pictures and charts: the output file's extension picks SVG or PNG.

use anyhow::{Result, bail};
use std::path::Path;

/// Pixels per map cell in PNG output: maps at 5 cm or finer are drawn one pixel per cell.
pub fn pixels_per_cell(resolution: f64) -> usize {
    (resolution / 0.05).round().clamp(1.0, 4.0) as usize
}

/// The picture formats, told by the output file's extension.
enum Format {
    Svg,
    Png,
}

fn format_of(path: &Path) -> Result<Format> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("svg") => Ok(Format::Svg),
        Some("png") => Ok(Format::Png),
        _ => bail!("{}: output must end in .svg or .png", path.display()),
    }
}

/// Refuses, before any work is done, an output path whose extension is not .svg or .png or
/// whose folder does not exist.
pub fn check_output(path: &Path) -> Result<()> {
    format_of(path)?;
    crate::files::check_parent(path)
}

/// Refuses, before any work is done, output paths that could not be written: a picture's
/// and other files'.
pub fn check_outputs(picture: Option<&Path>, files: &[Option<&Path>]) -> Result<()> {
    if let Some(p) = picture {
        check_output(p)?;
    }
    files
        .iter()
        .flatten()
        .try_for_each(|p| crate::files::check_parent(p))
}

/// The command line that reproduces this run, for picture titles.
pub fn command_line() -> String {
    let args: Vec<String> = std::env::args().skip(1).collect();
    format!("bfuse {}", args.join(" "))
}

/// Writes `chart` to `path`, as .svg or .png by its extension.
pub fn write_chart(chart: &draw::chart::Chart, path: &Path) -> Result<()> {
    let bytes = match format_of(path)? {
        Format::Svg => chart.to_svg().into_bytes(),
        Format::Png => chart.to_png(),
    };
    crate::files::write_file(path, &bytes)
}

/// Renders `pic` into `path` as .svg or .png.
pub fn write(pic: &draw::Picture, path: &Path) -> Result<()> {
    let bytes = match format_of(path)? {
        Format::Svg => pic.to_svg().into_bytes(),
        Format::Png => pic.to_png(pixels_per_cell(pic.resolution())),
    };
    crate::files::write_file(path, &bytes)
}

/// Draws a run (`report::runs::picture`) and writes it to `path`.
pub fn write_run(
    path: &Path,
    map: &world::OccupancyMap,
    title: String,
    sim: &sim::Simulator,
    states: &[sim::RobotState],
    last: &sim::Readings,
) -> Result<()> {
    write(&report::runs::picture(map, title, sim, states, last)?, path)
}
