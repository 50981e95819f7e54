//! Preconditions where the demonstration's BAC holds (`--dmax steady`): dmax chosen from a
//! grid so that the active set changes least often along the demonstration.
//!
//! A precondition reads a wall as near or far by comparing its distance with dmax. Where a
//! style keeps its walls at about dmax (a centre follower in the 4 m office has both walls at
//! 2 m, the paper's dmax), the wall's every wobble flips the precondition, the BAC flickers,
//! and one BAC holds a drifted corridor step beside a junction step (issue 29: the centre
//! styles' 122 BAC runs in 300 s at 2 m against 20–60 for the wall followers, seed 1). A
//! threshold away from where the walls are read splits them again. The criterion is the
//! number of BAC runs (sub-segments) over the demonstration, counted with all the primitives
//! learned with: what a user has, never the judge, never ground truth.
//!
//! The grid is [`STEADY_GRID`], the paper's 2 m and up: lowering dmax reads a wall follower's
//! own wall (kept at 1.3–1.5 m) as far, and cross-validation's choices below 2 m lost nearly
//! every subset (docs/experiment.md, *dmax fitted to each demonstration*). The paper's 2 m
//! stays unless another value cuts the runs by at least [`STEADY_MIN_CUT`]: a change of the
//! paper's setting must earn its keep, and a few runs more or less are the demonstration's
//! noise (seeds 1–3 of the 4 m office's wall followers vary by 10–30% between neighbouring
//! grid values). Of those that do, the one with the fewest runs is chosen.

use crate::choice::{SteadyChoice, SteadyScore};
use crate::data::{DataError, pool};
use crate::learn::LearnConfig;
use behaviors::PrimitiveConfig;
use trace::Demonstration;

/// The dmax values tried, metres: the paper's 2 m up to 3 m in quarter metres.
pub const STEADY_GRID: [f64; 5] = [2.0, 2.25, 2.5, 2.75, 3.0];
/// Another dmax than the paper's is chosen only when it cuts the BAC runs by this share.
pub const STEADY_MIN_CUT: f64 = 0.25;
/// The paper's dmax, kept unless another earns its keep.
const PAPER_DMAX: f64 = 2.0;

/// Chooses dmax for learning from `traces` as the module docs say; `config`'s primitives and
/// hysteresis are kept (grid values it does not fit below are skipped).
pub fn choose_steady_dmax(
    traces: &[Demonstration],
    config: &LearnConfig,
) -> Result<SteadyChoice, DataError> {
    let hysteresis = config.data.primitive_config.hysteresis;
    let mut counts = Vec::new();
    for dmax in STEADY_GRID {
        let Ok(preconditions) = PrimitiveConfig::new(dmax, hysteresis) else {
            continue;
        };
        let mut data = config.data;
        data.primitive_config = preconditions;
        let pooled = pool(traces, &data)?;
        let bac_runs = pooled.segments.iter().map(|s| s.subsegments).sum();
        counts.push(SteadyScore { dmax, bac_runs });
    }
    Ok(SteadyChoice {
        chosen: steadiest(&counts),
        counts,
    })
}

/// The choice the module docs describe, from the counts.
fn steadiest(counts: &[SteadyScore]) -> f64 {
    let Some(paper) = counts.iter().find(|s| s.dmax == PAPER_DMAX) else {
        return counts.first().map_or(PAPER_DMAX, |s| s.dmax);
    };
    let needed = (1.0 - STEADY_MIN_CUT) * paper.bac_runs as f64;
    counts
        .iter()
        .filter(|s| (s.bac_runs as f64) <= needed)
        .min_by_key(|s| s.bac_runs)
        .map_or(PAPER_DMAX, |s| s.dmax)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn counts(runs: [usize; 5]) -> Vec<SteadyScore> {
        STEADY_GRID
            .iter()
            .zip(runs)
            .map(|(&dmax, bac_runs)| SteadyScore { dmax, bac_runs })
            .collect()
    }

    #[test]
    fn the_paper_s_dmax_stays_unless_another_cuts_the_runs_by_a_quarter() {
        // The 4 m office, seed 1: left-cw, then centre-cw (2026-12-22).
        assert_eq!(steadiest(&counts([26, 20, 30, 38, 43])), 2.0);
        assert_eq!(steadiest(&counts([122, 99, 74, 68, 72])), 2.75);
        // Exactly a quarter fewer is enough; the fewest wins, the first of a tie.
        assert_eq!(steadiest(&counts([100, 75, 90, 75, 80])), 2.25);
        assert_eq!(steadiest(&counts([100, 76, 90, 80, 80])), 2.0);
    }
}
