//! `bfuse learn`: a demonstration trace in, a controller file and a learning report out.

use crate::cli::LearnArgs;
use anyhow::{Context, Result, bail};
use behaviors::{PrimitiveConfig, PrimitiveSet};
use learn::{
    DataConfig, Estimator, LearnConfig, LeastSquares, Likelihood, NelderMead, ParticleFilter,
    Report, Resampling,
};
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use robot::{DriveLimits, HeadingMap};

/// The estimator the flags describe.
fn estimator(args: &LearnArgs) -> Result<Box<dyn Estimator>> {
    let positive = |name: &str, v: f64| {
        if v.is_finite() && v > 0.0 {
            Ok(v)
        } else {
            bail!("{name}: must be a positive number, got {v}")
        }
    };
    Ok(match args.estimator.as_str() {
        "pf" => {
            if args.particles == 0 {
                bail!("--particles: must be at least 1");
            }
            let resampling = match args.resampling.as_str() {
                "systematic" => Resampling::Systematic,
                "stratified" => Resampling::Stratified,
                "multinomial" => Resampling::Multinomial,
                "residual" => Resampling::Residual,
                other => bail!(
                    "--resampling: expected systematic, stratified, multinomial or residual, got {other:?}"
                ),
            };
            let likelihood = match args.likelihood.as_str() {
                "paper" => Likelihood::Paper,
                "gaussian" => Likelihood::Gaussian {
                    sigma: positive("--likelihood-sigma", args.likelihood_sigma)?,
                },
                other => bail!("--likelihood: expected paper or gaussian, got {other:?}"),
            };
            if !(args.ess_threshold.is_finite() && args.ess_threshold >= 0.0) {
                bail!(
                    "--ess-threshold: must be a share ≥ 0 (1 = resample every step), got {}",
                    args.ess_threshold
                );
            }
            if !(0.0..1.0).contains(&args.burn_in) {
                bail!("--burn-in: must be a share in [0, 1), got {}", args.burn_in);
            }
            let defaults = ParticleFilter::default();
            Box::new(ParticleFilter {
                particles: args.particles,
                resampling,
                ess_threshold: args.ess_threshold,
                likelihood,
                sigma: positive("--sigma", args.sigma)?,
                sigma_min: defaults.sigma_min.min(args.sigma),
                plain: args.plain,
                burn_in: args.burn_in,
                min_updates: args.min_updates.max(1),
                ..defaults
            })
        }
        "ls" => Box::new(LeastSquares {
            non_negative: !args.unconstrained,
        }),
        "nm" => Box::new(NelderMead::default()),
        other => bail!("--estimator: expected pf, ls or nm, got {other:?}"),
    })
}

pub fn learn(args: &LearnArgs) -> Result<()> {
    let primitives = PrimitiveSet::parse_types(&args.types).context("--types")?;
    let estimator = estimator(args)?;
    if !(args.dmax.is_finite() && args.dmax > 0.0) {
        bail!(
            "--dmax: must be a positive number of metres, got {}",
            args.dmax
        );
    }
    crate::worlds::check_parent(&args.output)?;
    if let Some(path) = &args.report {
        crate::worlds::check_parent(path)?;
    }
    let trace = crate::traces::load(&args.trace, &args.read)?;
    let config = LearnConfig {
        data: DataConfig {
            primitives,
            primitive_config: PrimitiveConfig {
                dmax: args.dmax,
                ..PrimitiveConfig::default()
            },
            heading_map: HeadingMap::for_limits(&DriveLimits::default()),
        },
        min_steps: args.min_steps,
        threads: args
            .threads
            .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get())),
    };
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(args.seed);
    let learned = learn::learn(&trace.demonstration(), &config, &*estimator, &mut rng)
        .with_context(|| format!("{}", args.trace.display()))?;
    print_report(&learned.report);
    crate::worlds::write_file(&args.output, learned.controller.to_json().as_bytes())?;
    println!("wrote {}", args.output.display());
    if let Some(path) = &args.report {
        let json = serde_json::to_string_pretty(&learned.report).context("report")?;
        crate::worlds::write_file(path, json.as_bytes())?;
        println!("wrote {}", path.display());
    }
    Ok(())
}

fn print_report(report: &Report) {
    println!("estimator: {}", report.estimator);
    println!(
        "primitives: {}; {} steps learned from ({} idle steps left out)",
        report.primitives.join(", "),
        report.steps,
        report.idle_steps
    );
    if report.invalid_readings + report.no_return_readings > 0 {
        println!(
            "laser readings: {} with no return (taken as the maximum range), {} invalid (NaN or below range_min, left out)",
            report.no_return_readings, report.invalid_readings
        );
    }
    for node in &report.nodes {
        let goal = node
            .goal
            .as_ref()
            .map_or("none (last node)".to_string(), |g| g.to_string());
        println!(
            "node {}: {} steps in {} sub-segments, {} BACs; goal {goal}",
            node.node,
            node.steps,
            node.subsegments,
            node.bacs.len()
        );
        println!(
            "  {:>6} {:>6}  {:>7} {:>7}  BAC: weights (± spread)",
            "steps", "visits", "med °", "p90 °"
        );
        for b in &node.bacs {
            let weights: Vec<String> = b
                .weights
                .iter()
                .map(|w| match w.spread {
                    Some(s) => format!("{} {:.3} ±{:.3}", w.primitive, w.weight, s),
                    None => format!("{} {:.3}", w.primitive, w.weight),
                })
                .collect();
            let mut line = format!(
                "  {:>6} {:>6}  {:>7.2} {:>7.2}  {}: {}",
                b.steps,
                b.visits,
                b.heading_error_median_deg,
                b.heading_error_p90_deg,
                b.bac,
                weights.join(", ")
            );
            if let Some(n) = &b.falls_back_to {
                line.push_str(&format!("  [too few steps: runs on {n}]"));
            }
            if let Some(note) = &b.note {
                line.push_str(&format!("  ({note})"));
            }
            println!("{line}");
        }
    }
}
