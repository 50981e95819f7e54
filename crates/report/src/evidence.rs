//! The report's plots: success by subset size, each type's effect, the learned weights of
//! one controller with their spread, the estimator's convergence on its busiest BAC, and
//! held-out heading errors per demonstration.

use crate::Report;
use crate::charts;
use experiment::evidence::{self, Convergence};
use experiment::sweep::{self, SweepConfig, SweepError, Swept};

/// Steps of the busiest BAC the convergence plot learns from, in turn.
const CONVERGENCE_STEPS: [usize; 9] = [10, 20, 50, 100, 200, 500, 1000, 2000, 5000];
/// Share of a demonstration's steps learned from before the held-out ones.
const HELD_OUT_SPLIT: f64 = 0.7;

/// The subset whose weights, convergence and held-out errors the report plots: the full set
/// for every demonstration, a rule that ignores the judge, so that the evidence is not shown
/// only where the verdict was good.
pub const EVIDENCE_SUBSET: u8 = 255;

/// The reference demonstration's controller of [`EVIDENCE_SUBSET`], learned again.
pub struct Learned {
    /// The demonstration (left-follow clockwise, else the first).
    pub demo: String,
    /// Its subset.
    pub bits: u8,
    /// What learning it reported.
    pub report: learn::Report,
    /// The estimator's weights on its busiest BAC against the steps given, if it has one.
    pub convergence: Option<Convergence>,
}

/// What the plots show beyond the results.
pub struct Evidence {
    /// The weights and convergence plots' controller, if any demonstration was swept.
    pub learned: Option<Learned>,
    /// Per demonstration (named with its subset): heading errors on held-out steps.
    pub held_out: Vec<(String, Vec<f64>)>,
}

impl Evidence {
    /// Learns again what the plots show: the reference's [`EVIDENCE_SUBSET`] controller, its
    /// convergence, and every demonstration's from the first 70% of its steps.
    pub fn of(swept: &Swept, config: &SweepConfig) -> Result<Evidence, SweepError> {
        let reference = swept
            .demos
            .iter()
            .find(|d| d.name == "left-cw")
            .or(swept.demos.first());
        let learned = match reference {
            Some(demo) => {
                let bits = EVIDENCE_SUBSET;
                let traces = std::slice::from_ref(&demo.recorded);
                Some(Learned {
                    demo: demo.name.clone(),
                    bits,
                    report: sweep::learn_subset(demo, traces, bits, config)?.report,
                    convergence: evidence::convergence(demo, bits, config, &CONVERGENCE_STEPS)?,
                })
            }
            None => None,
        };
        let mut held_out = Vec::new();
        for demo in &swept.demos {
            let bits = EVIDENCE_SUBSET;
            held_out.push((
                format!("{} ({})", demo.name, sweep::subset_name(bits)),
                evidence::held_out_errors(demo, bits, config, HELD_OUT_SPLIT)?,
            ));
        }
        Ok(Evidence { learned, held_out })
    }

    /// The plots section.
    pub(crate) fn plots(&self, report: &mut Report, swept: &Swept, c: &SweepConfig) {
        let names: Vec<String> = swept.demos.iter().map(|d| d.name.clone()).collect();
        report.push(crate::Block::Heading("Plots".into()));
        report.chart(
            "success-by-size",
            &charts::success_by_size(&swept.results, &names),
            format!(
                "Share of each demonstration's type subsets that learn a successful controller, by how many of the 8 types a subset holds ({} subsets in all).",
                swept.results.len()
            ),
        );
        report.chart(
            "type-effect",
            &charts::type_effect(&swept.results),
            "For each behavior type, the share of successful controllers among the subsets that hold it and among those that do not, over every demonstration swept.".into(),
        );
        if let Some(learned) = &self.learned {
            learned.plots(report, c);
        }
        report.chart(
            "held-out",
            &charts::held_out(
                &self.held_out,
                "Heading errors on held-out steps (learned from the first 70%, run on the last 30%)",
            ),
            "Per demonstration, the full set (whatever the judge found of it) learned again from the first 70% of the demonstration's steps; the histogram of the angle between its fused heading and the demonstrated one on the remaining 30%, steps whose BAC has two or more active primitives.".into(),
        );
    }
}

impl Learned {
    /// The weights plot and, if there is a busiest BAC, the convergence plot.
    fn plots(&self, report: &mut Report, c: &SweepConfig) {
        let demo = &self.demo;
        let types = sweep::subset_name(self.bits);
        report.chart(
            "weights",
            &charts::weights(
                &self.report,
                &format!("Learned weights, {demo} with {types}"),
            ),
            format!(
                "The weights learned from {demo} with {types} (the full set, whatever the judge found of it) for its BACs with the most steps, each with the particle filter's posterior spread. Weights are known up to scale: the largest of a BAC is 1."
            ),
        );
        if let Some(conv) = &self.convergence {
            let most = conv.estimates.last().map_or(0, |e| e.0);
            report.chart(
                "convergence",
                &charts::convergence(
                    conv,
                    &format!("Convergence on {} ({demo}, {types})", conv.bac),
                ),
                format!(
                    "The estimator's weights for {}, the BAC of {demo} with the most steps ({most}), learned from its first 10, 20, 50, … steps with the sweep's settings ({}, seed {}).",
                    conv.bac,
                    c.estimator.as_estimator().name(),
                    c.learn_seed
                ),
            );
        }
    }
}
