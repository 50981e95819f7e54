//! What the report's plots show beside the verdicts: how well a learned controller predicts
//! headings it did not learn from, and how the filter's estimate settles as it sees more of a
//! BAC's steps.
//!
//! Both use the learner's own pieces (`learn::segments`, `learn::heading_error_deg`, the
//! sweep's estimator), so they measure what `bfuse learn` does, on the sweep's data.

use crate::sweep::{RecordedDemo, SweepConfig, SweepError, learn_config, learn_subset};
use learn::BacData;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

/// Heading errors, degrees, of the subset `bits` learned from the first `share` of `demo`'s
/// steps and run on the rest: one per held-out step whose BAC has two or more active
/// primitives (with fewer, the weights do not change the heading).
pub fn held_out_errors(
    demo: &RecordedDemo,
    bits: u8,
    config: &SweepConfig,
    share: f64,
) -> Result<Vec<f64>, SweepError> {
    let mut learning = demo.recorded.clone();
    let cut = (learning.steps.len() as f64 * share.clamp(0.0, 1.0)) as usize;
    let held_out_steps = learning.steps.split_off(cut);
    learning
        .events
        .retain(|e| e.time <= learning.steps.last().map_or(0.0, |s| s.time));
    let learned = learn_subset(demo, std::slice::from_ref(&learning), bits, config)?;
    let mut held_out = demo.recorded.clone();
    held_out.steps = held_out_steps;
    held_out.events.clear();
    let data = learn_config(bits, &config.for_demo(demo)).data;
    let Ok((segments, _)) = learn::segments(&held_out, &data) else {
        return Ok(Vec::new());
    };
    let Some(fusion) = learned.controller.nodes().first() else {
        return Ok(Vec::new());
    };
    let mut errors = Vec::new();
    for bac in segments.iter().flat_map(|s| &s.bacs) {
        if bac.bac.active().len() < 2 {
            continue;
        }
        let weights = fusion.resolve(bac.bac).of_active(bac.bac);
        errors.extend(
            bac.samples
                .iter()
                .map(|s| learn::heading_error_deg(&weights, s)),
        );
    }
    Ok(errors)
}

/// The filter's estimate of one BAC as it is given more of its steps: for each count in
/// `counts` (capped at the steps there are), the weights learned from that many first steps,
/// by the sweep's estimator and seed.
pub struct Convergence {
    /// The BAC.
    pub bac: String,
    /// Its active primitives, in weight order.
    pub primitives: Vec<String>,
    /// (steps given, weights) per count.
    pub estimates: Vec<(usize, Vec<f64>)>,
}

/// [`Convergence`] of the BAC with the most steps (two or more active primitives) when the
/// subset `bits` is learned from `demo`; `None` if there is none.
pub fn convergence(
    demo: &RecordedDemo,
    bits: u8,
    config: &SweepConfig,
    counts: &[usize],
) -> Result<Option<Convergence>, SweepError> {
    let data = learn_config(bits, &config.for_demo(demo)).data;
    let (segments, _) = learn::segments(&demo.recorded, &data).map_err(|e| SweepError::Learn {
        demo: demo.name.clone(),
        types: crate::sweep::subset_name(bits),
        source: learn::LearnError::Data(e),
    })?;
    let Some(busiest) = segments
        .iter()
        .flat_map(|s| &s.bacs)
        .filter(|b| b.bac.active().len() >= 2)
        .max_by_key(|b| b.samples.len())
    else {
        return Ok(None);
    };
    let estimates = counts
        .iter()
        .map(|&n| n.clamp(1, busiest.samples.len()))
        .map(|n| {
            let part = BacData {
                samples: busiest.samples[..n].to_vec(),
                sources: vec![n],
                ..busiest.clone()
            };
            let mut rng = Xoshiro256PlusPlus::seed_from_u64(config.learn_seed);
            (
                n,
                config
                    .estimator
                    .as_estimator()
                    .estimate(&part, &mut rng)
                    .weights,
            )
        })
        .collect();
    Ok(Some(Convergence {
        bac: busiest.bac.to_string(),
        primitives: busiest
            .bac
            .active()
            .iter()
            .map(|p| p.name().to_string())
            .collect(),
        estimates,
    }))
}
