//! Recording a simulated run into a trace file as it happens.
//!
//! The file is written in place (not renamed at the end), one chunk per second of trace
//! time, so a recording that is killed keeps everything up to its last second.

use anyhow::{Context, Result};
use sim::{RobotParams, StepView};
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use trace::{Compression, Recorder, StepRecord, TraceHeader};

/// A trace file being written.
pub struct TraceFile {
    recorder: Recorder<BufWriter<File>>,
    path: PathBuf,
}

impl TraceFile {
    /// Creates `path` and writes the trace's header (schemas, transforms, the map).
    pub fn create(
        path: &Path,
        params: &RobotParams,
        map: &world::OccupancyMap,
        start: robot::Pose,
    ) -> Result<TraceFile> {
        crate::files::check_parent(path)?;
        let file = File::create(path).with_context(|| format!("{}", path.display()))?;
        let header = TraceHeader::simulated(params, Some(map), start, Compression::Zstd);
        let recorder = Recorder::new(BufWriter::new(file), &header)
            .with_context(|| format!("{}", path.display()))?;
        Ok(TraceFile {
            recorder,
            path: path.to_path_buf(),
        })
    }

    /// The recorder, for a loop that records its steps itself.
    pub fn recorder(&mut self) -> &mut Recorder<BufWriter<File>> {
        &mut self.recorder
    }

    /// Records one simulated step.
    pub fn record(&mut self, step: &StepView) -> Result<()> {
        self.recorder
            .record(&StepRecord::from(step))
            .with_context(|| format!("{}", self.path.display()))
    }

    /// Writes the summary and closes the file; returns the steps recorded.
    pub fn finish(self) -> Result<u64> {
        let steps = self.recorder.steps();
        let out = self
            .recorder
            .finish()
            .with_context(|| format!("{}", self.path.display()))?;
        out.into_inner()
            .map_err(|e| e.into_error())
            .with_context(|| format!("{}", self.path.display()))?;
        Ok(steps)
    }
}
