//! A results folder's contents, as values and bytes.
//!
//! A results folder holds [`META_FILE`] (what was swept: a [`SweepMeta`]) and
//! [`RESULTS_FILE`], one [`ControllerResult`] a line, appended as each finishes. This module
//! says what the files hold and whether a folder may take a sweep's results; the binary
//! reads and writes them.

use crate::sweep::{ControllerResult, Plan};
use serde::{Deserialize, Serialize};
use std::collections::HashSet;

/// The file that says what a results folder was swept with.
pub const META_FILE: &str = "sweep.json";
/// The file of a results folder that holds one controller's result a line.
pub const RESULTS_FILE: &str = "results.jsonl";
/// A results folder's format; `bfuse-sweep/1` folders were keyed on the seed alone.
pub const FORMAT: &str = "bfuse-sweep/2";

/// What a results folder was swept with: everything that decides a verdict. A rerun, a
/// resume or a merge must match it, or its results would be stale.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepMeta {
    /// Always [`FORMAT`].
    pub format: String,
    /// bfuse's version.
    pub version: String,
    /// The fingerprint of the code that decides verdicts ([`crate::verdict_code`]).
    #[serde(default)]
    pub code: String,
    /// The fingerprint of the settings: the sweep's configuration (teacher, learner, judge,
    /// runs), its demonstrations and subsets.
    #[serde(default)]
    pub settings: String,
    /// The world swept in, by name.
    #[serde(default)]
    pub world: String,
    /// The fingerprint of the world's map: its cells and its annotations.
    #[serde(default)]
    pub map: String,
    /// The seed.
    pub seed: u64,
    /// Whether it is the quick subset.
    pub quick: bool,
    /// The estimator's short name.
    #[serde(default)]
    pub estimator: String,
}

/// Why a folder cannot take a sweep's results.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum Mismatch {
    /// An older format.
    #[error(
        "was swept by an older bfuse (format {found:?}, not {wanted:?}), whose results are not keyed on the code and settings that decide them"
    )]
    Format {
        /// The folder's format.
        found: String,
        /// This bfuse's.
        wanted: String,
    },
    /// Other code decided its verdicts.
    #[error(
        "was swept by other code (verdict code {found}, this bfuse {wanted}): the simulator, behaviors, learner, teacher or judge changed since, so its verdicts are stale"
    )]
    Code {
        /// The folder's verdict code.
        found: String,
        /// This bfuse's.
        wanted: String,
    },
    /// Another seed, or the quick subset against the full experiment.
    #[error("holds the results of another sweep (seed {seed}, {subset})")]
    Sweep {
        /// The folder's seed.
        seed: u64,
        /// `quick` or `full`.
        subset: &'static str,
    },
    /// Another estimator.
    #[error("was swept with another estimator ({0})")]
    Estimator(String),
    /// Another world, or another map under the same name.
    #[error("was swept in another world ({world}, map {map})")]
    World {
        /// The folder's world.
        world: String,
        /// Its map's fingerprint.
        map: String,
    },
    /// Other settings.
    #[error(
        "was swept with other settings (estimator, dmax, hysteresis, judged runs, demonstrations or subsets)"
    )]
    Settings,
}

impl SweepMeta {
    /// The description of a sweep of `plan` by this code, with `seed` and the estimator named
    /// `estimator`, in the world named `world` whose map has the fingerprint `map`.
    pub fn of(plan: &Plan, seed: u64, quick: bool, estimator: &str, world: &str) -> SweepMeta {
        SweepMeta {
            format: FORMAT.to_string(),
            version: env!("CARGO_PKG_VERSION").to_string(),
            code: crate::verdict_code().to_string(),
            settings: plan.fingerprint(),
            world: world.to_string(),
            map: String::new(),
            seed,
            quick,
            estimator: estimator.to_string(),
        }
    }

    /// Why a folder swept as `self` cannot take the results of `wanted`; `None` if it can.
    pub fn mismatch(&self, wanted: &SweepMeta) -> Option<Mismatch> {
        if self.format != wanted.format {
            return Some(Mismatch::Format {
                found: self.format.clone(),
                wanted: wanted.format.clone(),
            });
        }
        if self.code != wanted.code {
            return Some(Mismatch::Code {
                found: self.code.clone(),
                wanted: wanted.code.clone(),
            });
        }
        if self.seed != wanted.seed || self.quick != wanted.quick {
            let subset = if self.quick { "quick" } else { "full" };
            return Some(Mismatch::Sweep {
                seed: self.seed,
                subset,
            });
        }
        if self.estimator != wanted.estimator {
            return Some(Mismatch::Estimator(self.estimator.clone()));
        }
        if self.world != wanted.world || self.map != wanted.map {
            return Some(Mismatch::World {
                world: self.world.clone(),
                map: self.map.clone(),
            });
        }
        (self.settings != wanted.settings).then_some(Mismatch::Settings)
    }

    /// This description as this bfuse would write it: its format and verdict code in place of
    /// the folder's, the rest as it is (so [`SweepMeta::mismatch`] says whether this code may
    /// take the folder's results).
    pub fn as_swept_here(&self) -> SweepMeta {
        SweepMeta {
            format: FORMAT.to_string(),
            code: crate::verdict_code().to_string(),
            ..self.clone()
        }
    }

    /// This description as a results folder keeps it.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("a sweep description is plain data")
    }

    /// The description in `bytes`, as [`SweepMeta::to_json`] writes it.
    pub fn parse(bytes: &[u8]) -> Result<SweepMeta, serde_json::Error> {
        serde_json::from_slice(bytes)
    }
}

/// The fingerprint of a world: its cells as the simulator reads them (`geometry`: so
/// `--unknown-free` and any other reading of the map's unknown cells make another world),
/// and its annotations.
pub fn world_fingerprint(world: &world::World, geometry: &world::Geometry) -> String {
    let map = &world.map;
    let cells: Vec<u8> = geometry
        .obstacle_cells()
        .into_iter()
        .map(u8::from)
        .collect();
    let described = format!(
        "{}x{} {:?} {:?}",
        map.width, map.height, map.meta, world.annotations
    );
    let hash = crate::fingerprint::fold(crate::fingerprint::EMPTY, &cells);
    format!(
        "{:016x}",
        crate::fingerprint::fold(hash, described.as_bytes())
    )
}

/// Results folders' results combined (`bfuse merge`): each controller's once, from the
/// first folder that holds it.
#[derive(Debug, Default)]
pub struct Merged {
    results: Vec<ControllerResult>,
    seen: HashSet<(String, u8)>,
}

impl Merged {
    /// Adds a folder's `results`, leaving out controllers already added.
    pub fn add(&mut self, results: Vec<ControllerResult>) {
        for r in results {
            if self.seen.insert((r.demo.clone(), r.bits)) {
                self.results.push(r);
            }
        }
    }

    /// Every controller's result, in the order added.
    pub fn results(&self) -> &[ControllerResult] {
        &self.results
    }

    /// The results of controllers not among `already` (a folder merged into before:
    /// [`controllers`]).
    pub fn missing_from<'a>(
        &'a self,
        already: &'a HashSet<(String, u8)>,
    ) -> impl Iterator<Item = &'a ControllerResult> {
        self.results
            .iter()
            .filter(|r| !already.contains(&(r.demo.clone(), r.bits)))
    }
}

/// The controllers `results` hold, each once: its demonstration and subset.
pub fn controllers(results: &[ControllerResult]) -> HashSet<(String, u8)> {
    results.iter().map(|r| (r.demo.clone(), r.bits)).collect()
}

/// A line of [`RESULTS_FILE`] that does not hold a result.
#[derive(Debug, thiserror::Error)]
#[error("line {line}")]
pub struct BadLine {
    /// The line's number, from 1.
    pub line: usize,
    /// Why it is not a result.
    #[source]
    pub source: serde_json::Error,
}

/// The results of a [`RESULTS_FILE`]'s whole lines, and the length in bytes of those lines.
/// A last line without its newline was cut short (a killed sweep): it is left out, and the
/// caller cuts the file to the length given, so appending goes on cleanly.
pub fn parse_results(text: &str) -> Result<(Vec<ControllerResult>, usize), BadLine> {
    let mut results = Vec::new();
    let mut whole = 0;
    for (i, line) in text.split_inclusive('\n').enumerate() {
        if !line.ends_with('\n') {
            break;
        }
        let result = serde_json::from_str(line).map_err(|source| BadLine {
            line: i + 1,
            source,
        })?;
        results.push(result);
        whole += line.len();
    }
    Ok((results, whole))
}

/// `result` as a line of [`RESULTS_FILE`], its newline included: written in one piece, so
/// a kill leaves whole lines and at most one cut short.
pub fn result_line(result: &ControllerResult) -> String {
    let mut line = serde_json::to_string(result).expect("a result is plain data");
    line.push('\n');
    line
}

#[cfg(test)]
mod tests {
    use super::*;

    fn result(demo: &str, bits: u8, bacs: usize) -> ControllerResult {
        ControllerResult {
            demo: demo.to_string(),
            bits,
            types: String::new(),
            success: false,
            successes: 0,
            runs: Vec::new(),
            lap: None,
            bacs,
        }
    }

    #[test]
    fn merged_folders_keep_each_controller_once_from_the_first_that_holds_it() {
        let mut merged = Merged::default();
        merged.add(vec![result("left-cw", 1, 10), result("left-cw", 2, 10)]);
        merged.add(vec![result("left-cw", 2, 20), result("centre-cw", 2, 20)]);
        let kept: Vec<(&str, u8, usize)> = merged
            .results()
            .iter()
            .map(|r| (r.demo.as_str(), r.bits, r.bacs))
            .collect();
        assert_eq!(
            kept,
            [("left-cw", 1, 10), ("left-cw", 2, 10), ("centre-cw", 2, 20)]
        );
        let already = controllers(&[result("left-cw", 2, 30), result("left-cw", 2, 40)]);
        assert_eq!(already.len(), 1);
        let new: Vec<u8> = merged.missing_from(&already).map(|r| r.bits).collect();
        assert_eq!(new, [1, 2]);
    }

    #[test]
    fn a_folder_described_as_swept_here_differs_from_its_own_description_only_in_the_code() {
        let old = SweepMeta {
            format: "bfuse-sweep/1".to_string(),
            version: "0.0.1".to_string(),
            code: "old".to_string(),
            settings: "s".to_string(),
            world: "office".to_string(),
            map: "m".to_string(),
            seed: 3,
            quick: true,
            estimator: "pf".to_string(),
        };
        let here = old.as_swept_here();
        assert_eq!(here.format, FORMAT);
        assert_eq!(here.code, crate::verdict_code());
        assert!(matches!(old.mismatch(&here), Some(Mismatch::Format { .. })));
        let current = SweepMeta {
            format: FORMAT.to_string(),
            ..old
        };
        assert!(matches!(
            current.mismatch(&current.as_swept_here()),
            Some(Mismatch::Code { .. })
        ));
    }
}
