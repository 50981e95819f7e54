//! `bfuse bench serve`: how many sessions `bfuse serve` holds, a fresh server for each level
//! (the measurement is `serve::load`'s); this checks the flags and prints the table.

use crate::cli::ServeBenchArgs;
use anyhow::{Context, Result, anyhow, bail};
use serve::load::{LoadConfig, Server};

/// More sessions than this at one level is a typing slip: the server's own limit is 10,000.
const MAX_LEVEL: usize = 10_000;
/// A level runs at most a day.
const MAX_SECONDS: u64 = 86_400;

pub fn serve(args: &ServeBenchArgs) -> Result<()> {
    let levels = levels(&args.sessions)?;
    crate::bounds::count(
        "seconds",
        args.seconds as usize,
        MAX_SECONDS as usize,
        "a day",
    )?;
    crate::bounds::count(
        "sample",
        args.sample as usize,
        MAX_SECONDS as usize,
        "a day",
    )?;
    if let Some(limit) = args.rss_growth_limit
        && !(limit.is_finite() && limit >= 0.0)
    {
        bail!("--rss-growth-limit {limit}: expected a number of MB, 0 or more");
    }
    let max_sessions = args
        .max_sessions
        .unwrap_or_else(|| levels.iter().copied().max().unwrap_or(1));
    if let Some(&over) = levels.iter().find(|&&n| n > max_sessions) {
        bail!("--sessions: {over} is more than --max-sessions {max_sessions}");
    }
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .context("starting the clients' thread")?;
    println!(
        "bfuse bench serve: world {}, {} s a level, a fresh `bfuse serve --max-sessions {max_sessions}` for each, every session teleoperated at 10 Hz{}",
        args.world,
        args.seconds,
        if args.churn {
            ", sessions coming and going (each held 1-10 s)"
        } else {
            ""
        }
    );
    println!("{}", serve::load::Level::header(args.churn));
    let exe = std::env::current_exe().context("finding the bfuse binary")?;
    for &sessions in &levels {
        let server = Server::start(&exe, &args.world, max_sessions)?;
        let config = LoadConfig {
            sessions,
            seconds: args.seconds,
            sample: args.sample,
            churn: args.churn,
            seed: args.seed,
        };
        let level = runtime.block_on(serve::load::measure(&server, &config));
        drop(server);
        let level = level?;
        print!("{}", level.rows(&config));
        if args.churn {
            check_growth(args, &level.rss_samples_kb)?;
        }
    }
    Ok(())
}

/// `--sessions 1,10,50`: each level at least 1 session.
fn levels(text: &str) -> Result<Vec<usize>> {
    text.split(',')
        .map(|part| {
            let n: usize = part.trim().parse().map_err(|_| {
                anyhow!("--sessions: expected comma-separated counts (e.g. 1,10,50), got {text:?}")
            })?;
            crate::bounds::count("sessions", n, MAX_LEVEL, "the server's own limit")
        })
        .collect()
}

/// The soak's check: memory after the first sample grows by at most `--rss-growth-limit` MB.
fn check_growth(args: &ServeBenchArgs, rss: &[u64]) -> Result<()> {
    let (Some(limit), Some(&first), Some(&most)) =
        (args.rss_growth_limit, rss.first(), rss.iter().max())
    else {
        return Ok(());
    };
    let grown = most.saturating_sub(first) as f64 / 1024.0;
    if grown > limit {
        bail!(
            "--rss-growth-limit {limit}: the server's memory grew by {grown:.1} MB over the soak (samples above)"
        );
    }
    Ok(())
}
