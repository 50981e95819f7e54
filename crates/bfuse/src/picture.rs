//! Writing pictures: the output file's extension picks SVG or PNG.

use anyhow::{Result, bail};
use std::path::Path;

/// Pixels per map cell in PNG output: maps at 5 cm or finer are drawn one pixel per cell.
fn pixels_per_cell(resolution: f64) -> usize {
    (resolution / 0.05).round().clamp(1.0, 4.0) as usize
}

/// Renders `pic` into `path` as .svg or .png.
pub fn write(pic: &draw::Picture, path: &Path) -> Result<()> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    let bytes = match ext.as_deref() {
        Some("svg") => pic.to_svg().into_bytes(),
        Some("png") => pic.to_png(pixels_per_cell(pic.resolution())),
        _ => bail!("{}: output must end in .svg or .png", path.display()),
    };
    crate::worlds::write_file(path, &bytes)
}
