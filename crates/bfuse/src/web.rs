//! `bfuse serve`: loads the worlds, binds the address, and hands both to the web app.

use crate::cli::{ServeArgs, WorldArgs};
use anyhow::{Context, Result, bail};

/// A world as the web app needs it: its geometry, a start and its map image.
fn load(name: &str, unknown: &crate::cli::UnknownArgs) -> Result<serve::World> {
    let scene = crate::scene::LoadedWorld::load(&WorldArgs {
        world: name.to_string(),
        unknown: unknown.clone(),
    })?;
    Ok(serve::World::new(scene.world, scene.geometry)?)
}

/// More sessions than this is a typing slip: each holds a socket and a simulator.
const MAX_SESSIONS: usize = 10_000;

pub fn serve(args: &ServeArgs) -> Result<()> {
    let address: std::net::SocketAddr = args.bind.parse().with_context(|| {
        format!(
            "--bind: expected ADDR:PORT (e.g. 127.0.0.1:8080), got {:?}",
            args.bind
        )
    })?;
    let mut worlds = Vec::new();
    for name in &args.world {
        let world = load(name, &args.unknown).with_context(|| format!("--world {name}"))?;
        if worlds.iter().any(|w: &serve::World| w.name == world.name) {
            bail!(
                "--world {name}: a world named {:?} is given twice",
                world.name
            );
        }
        worlds.push(world);
    }
    // The folder itself is made by the first recording; a file in its way is refused now.
    if let Some(file) = args.dir.ancestors().find(|a| a.is_file()) {
        bail!(
            "--dir {}: {} is a file, not a folder",
            args.dir.display(),
            file.display()
        );
    }
    crate::bounds::count(
        "max-sessions",
        args.max_sessions,
        MAX_SESSIONS,
        "a descriptor and a simulator each; the machine runs out long before",
    )?;
    let listener =
        std::net::TcpListener::bind(address).with_context(|| format!("--bind {address}"))?;
    listener
        .set_nonblocking(true)
        .context("the listening socket")?;
    let bound = listener.local_addr().context("the listening socket")?;
    if !bound.ip().is_loopback() {
        eprintln!(
            "warning: listening on {bound}, not a loopback address: anyone who can reach this machine can drive the robot and write into {}",
            args.dir.display()
        );
    }
    println!(
        "bfuse serve: open http://{bound}/ — recordings and learned controllers in {} (Ctrl-C stops)",
        args.dir.display()
    );
    // The worlds live as long as the server: every session borrows them.
    let worlds: &'static [serve::World] = Box::leak(worlds.into_boxed_slice());
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .context("starting the server's threads")?;
    runtime.block_on(async {
        let listener =
            tokio::net::TcpListener::from_std(listener).context("the listening socket")?;
        let options = serve::Options {
            dir: args.dir.clone(),
            tick: std::time::Duration::from_millis(100),
            log: true,
            max_sessions: args.max_sessions,
            patience: std::time::Duration::from_secs(5),
        };
        serve::serve(listener, worlds, options)
            .await
            .context("serving")
    })
}
