//! `bfuse learn`: demonstration traces in (one, or a demonstration and its corrections), a
//! controller file and a learning report out.

use crate::cli::LearnArgs;
use anyhow::{Context, Result, anyhow, bail};
use behaviors::PrimitiveSet;
use learn::DmaxSetting;
use learn::{
    DataConfig, Estimator, LearnConfig, LeastSquares, Likelihood, NelderMead, ParticleFilter,
    Resampling,
};
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use robot::{DriveLimits, HeadingMap};

/// More particles than this is a slip: 3,000 times the default, and a filter's estimate
/// stops improving long before (`bfuse bench learn`: 500 particles take 26 ms per filter, so
/// this many take minutes per BAC).
const MAX_PARTICLES: usize = 1_000_000;
/// More updates than this is a slip: 1,600 times the default of 600.
const MAX_UPDATES: usize = 1_000_000;

/// The estimator the flags describe.
fn estimator(args: &LearnArgs) -> Result<Box<dyn Estimator>> {
    let positive = |name: &str, v: f64| {
        if v.is_finite() && v > 0.0 {
            Ok(v)
        } else {
            bail!("{name}: must be a positive number, got {v}")
        }
    };
    let name = args.estimator.to_ascii_lowercase();
    Ok(match name.as_str() {
        "pf" | "pf-gauss" => {
            crate::bounds::count(
                "particles",
                args.particles,
                MAX_PARTICLES,
                "3,000 times the default; the estimate stops improving long before",
            )?;
            crate::bounds::count(
                "min-updates",
                args.min_updates,
                MAX_UPDATES,
                "1,600 times the default",
            )?;
            let resampling = Resampling::from_name(&args.resampling).ok_or_else(|| {
                anyhow!(
                    "--resampling: expected systematic, stratified, multinomial or residual, got {:?}",
                    args.resampling
                )
            })?;
            // pf-gauss is the sweep's name for the filter with the Gaussian likelihood.
            let likelihood = match args.likelihood.as_str() {
                _ if name == "pf-gauss" => Likelihood::Gaussian {
                    sigma: positive("--likelihood-sigma", args.likelihood_sigma)?,
                },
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
                min_updates: args.min_updates,
                ..defaults
            })
        }
        "ls" => Box::new(LeastSquares {
            non_negative: !args.unconstrained,
        }),
        "nm" => Box::new(NelderMead::default()),
        _ => bail!(
            "--estimator: expected pf, pf-gauss, ls or nm, got {:?}",
            args.estimator
        ),
    })
}

pub fn learn(args: &LearnArgs) -> Result<()> {
    let primitives = PrimitiveSet::parse_types(&args.selection.types).context("--types")?;
    let estimator = estimator(args)?;
    let dmax = crate::bounds::dmax(&args.dmax)?;
    let preconditions = crate::bounds::preconditions(dmax.metres(), args.hysteresis)?;
    crate::files::check_parent(&args.output)?;
    if let Some(path) = &args.report {
        crate::files::check_parent(path)?;
    }
    if let Some(path) = &args.plot {
        crate::picture::check_output(path)?;
    }
    let threads = crate::bounds::threads(args.threads)?;
    if args.estimator == "pf" {
        // Each thread runs one filter at a time.
        let bytes = ParticleFilter::PARTICLE_BYTES * args.particles as u64 * threads as u64;
        crate::bounds::check_memory(
            &format!("--particles {} on {threads} threads", args.particles),
            bytes,
        )?;
    }
    let traces = args
        .traces
        .iter()
        .map(|path| Ok(crate::files::read_trace(path, &args.read)?.demonstration()))
        .collect::<Result<Vec<_>>>()?;
    warn_of_many_particles(args);
    let mut config = LearnConfig {
        data: DataConfig {
            primitives,
            primitive_config: preconditions,
            heading_map: HeadingMap::for_limits(&DriveLimits::default()),
            sensed_goals: args.sensed_goals,
        },
        min_steps: args.min_steps,
        threads,
    };
    let (fit, steady) = match dmax {
        DmaxSetting::Fixed(_) => (None, None),
        DmaxSetting::CrossValidated => (
            Some(fit_dmax(&traces, &mut config, &*estimator, args)?),
            None,
        ),
        DmaxSetting::Steadiest => (None, Some(steady_dmax(&traces, &mut config, args)?)),
    };
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(args.seed);
    let bar = console::Bar::new(0, "learning");
    let learned =
        learn::learn_with_progress(&traces, &config, &*estimator, &mut rng, &|done, total| {
            bar.tick_of(done, total)
        })
        .with_context(|| names(&args.traces))?;
    bar.finish();
    let mut learned = learned;
    learned.report.dmax_fit = fit;
    learned.report.dmax_steady = steady;
    let traces: Vec<String> = args
        .traces
        .iter()
        .map(|p| p.display().to_string())
        .collect();
    print!("{}", report::learning::text(&learned.report, &traces));
    crate::files::write_file(&args.output, learned.controller.to_json().as_bytes())?;
    println!("wrote {}", args.output.display());
    if let Some(path) = &args.report {
        let json = serde_json::to_string_pretty(&learned.report).context("report")?;
        crate::files::write_file(path, json.as_bytes())?;
        println!("wrote {}", path.display());
    }
    if let Some(path) = &args.plot {
        let title = format!(
            "Learned weights, {}: {}",
            names(&args.traces),
            learned.report.estimator
        );
        crate::picture::write_chart(&report::charts::weights(&learned.report, &title), path)?;
        println!("wrote {}", path.display());
    }
    Ok(())
}

/// Accepted, but a slip costs an afternoon: said once every flag has passed its checks, before
/// learning starts (an error alone stays one line).
fn warn_of_many_particles(args: &LearnArgs) {
    let default = ParticleFilter::default().particles;
    if args.estimator.starts_with("pf") && args.particles >= 10 * default {
        eprintln!(
            "warning: --particles {} is {} times the default {default}: learning takes about that many times as long (`bfuse bench learn` times one filter), and the estimate stops improving long before",
            args.particles,
            args.particles / default,
        );
    }
}

/// `--dmax auto`: the cross-validation curve printed, the chosen dmax set in `config`.
fn fit_dmax(
    traces: &[trace::Demonstration],
    config: &mut LearnConfig,
    estimator: &dyn Estimator,
    args: &LearnArgs,
) -> Result<learn::DmaxChoice> {
    let bar = console::Bar::new(0, "fitting dmax");
    let choice = learn::choose_dmax(traces, config, estimator, args.seed)
        .with_context(|| names(&args.traces))?;
    bar.finish();
    print!("{}", report::learning::dmax_fit(&choice));
    config.data.primitive_config = crate::bounds::preconditions(choice.chosen, args.hysteresis)?;
    Ok(choice)
}

/// `--dmax steady`: the dmax where the traces' BAC changes least, printed with each count,
/// set into `config`.
fn steady_dmax(
    traces: &[trace::Demonstration],
    config: &mut LearnConfig,
    args: &LearnArgs,
) -> Result<learn::SteadyChoice> {
    let choice = learn::choose_steady_dmax(traces, config).with_context(|| names(&args.traces))?;
    print!("{}", report::learning::dmax_steady(&choice));
    config.data.primitive_config = crate::bounds::preconditions(choice.chosen, args.hysteresis)?;
    Ok(choice)
}

/// The traces' file names, for messages: `a.mcap`, or `a.mcap + b.mcap`.
fn names(paths: &[std::path::PathBuf]) -> String {
    let names: Vec<String> = paths.iter().map(|p| p.display().to_string()).collect();
    names.join(" + ")
}
