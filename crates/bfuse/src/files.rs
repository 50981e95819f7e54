//! The files every command shares: outputs checked before any work, files written whole,
//! folders made, and the controller and trace files read.

use crate::cli::{MountingArgs, TraceReadArgs};
use anyhow::{Context, Result, bail};
use behaviors::Controller;
use std::path::Path;
use trace::{Mounting, ReadOptions, Trace};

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

/// Writes a file whole, naming it in any error. The bytes go into a hidden file beside it
/// first, renamed over it once all are written: a kill or a full disk never leaves part of a
/// file under its name (an older file of that name stays as it was).
pub fn write_file(path: &Path, bytes: &[u8]) -> Result<()> {
    let Some(name) = path.file_name() else {
        return std::fs::write(path, bytes).with_context(|| format!("{}", path.display()));
    };
    let partial = path.with_file_name(format!(
        ".{}.{}.partial",
        name.to_string_lossy(),
        std::process::id()
    ));
    let written = std::fs::write(&partial, bytes).and_then(|()| std::fs::rename(&partial, path));
    if written.is_err() {
        let _ = std::fs::remove_file(&partial);
    }
    written.with_context(|| format!("{}", path.display()))
}

/// Creates the folder `dir` (and its parents) unless it exists; a file in the way is named.
pub fn create_folder(dir: &Path) -> Result<()> {
    if let Some(file) = dir.ancestors().find(|a| a.is_file()) {
        bail!("{}: is a file, not a folder", file.display());
    }
    std::fs::create_dir_all(dir).with_context(|| format!("{}", dir.display()))
}

/// Reads and validates a controller file.
pub fn read_controller(path: &Path) -> Result<Controller> {
    let bytes = std::fs::read(path).with_context(|| format!("{}", path.display()))?;
    behaviors::parse_controller(&bytes).with_context(|| format!("{}", path.display()))
}

/// Reads a trace file with the user's topic and mounting choices; warnings go to stderr.
pub fn read_trace(path: &Path, args: &TraceReadArgs) -> Result<Trace> {
    let options = read_options(args)?;
    let bytes = std::fs::read(path).with_context(|| format!("{}", path.display()))?;
    let trace =
        trace::read_trace(&bytes, &options).with_context(|| format!("{}", path.display()))?;
    for w in &trace.warnings {
        eprintln!("warning: {}: {w}", path.display());
    }
    Ok(trace)
}

fn read_options(args: &TraceReadArgs) -> Result<ReadOptions> {
    if !(args.max_command_age.is_finite() && args.max_command_age > 0.0) {
        bail!(
            "--max-command-age: must be a positive number of seconds, got {}",
            args.max_command_age
        );
    }
    let mounting = args.mounting.mounting()?;
    Ok(ReadOptions {
        scan_topic: args.scan_topic.clone(),
        cmd_topic: args.cmd_topic.clone(),
        mounting,
        max_command_age: args.max_command_age,
    })
}

impl MountingArgs {
    /// The laser's mounting the flags give, or `None` when none is given (then
    /// `/tf_static` says).
    pub fn mounting(&self) -> Result<Option<Mounting>> {
        let MountingArgs {
            laser_offset,
            laser_yaw,
            laser_upside_down,
        } = self;
        if laser_offset.is_none() && laser_yaw.is_none() && !laser_upside_down {
            return Ok(None);
        }
        let offset = match laser_offset {
            Some(text) => crate::bounds::numbers::<2>("laser-offset", text)?,
            None => [0.0, 0.0],
        };
        let yaw = laser_yaw.unwrap_or(0.0);
        if !yaw.is_finite() {
            bail!("--laser-yaw: must be a finite number of degrees, got {yaw}");
        }
        Ok(Some(Mounting {
            offset,
            yaw: yaw.to_radians(),
            upside_down: *laser_upside_down,
        }))
    }
}
