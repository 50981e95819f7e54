//! `bfuse trace info` and `bfuse trace render`: what a trace holds, and its path coloured by
//! the situation (BAC) the robot was in (crate `report` words and draws them).

use crate::cli::{TraceInfoArgs, TraceRenderArgs};
use crate::files::read_trace;
use anyhow::{Context, Result};

pub fn info(args: &TraceInfoArgs) -> Result<()> {
    let trace = read_trace(&args.trace, &args.read)?;
    let name = args.trace.display().to_string();
    print!("{}", report::traces::info(&trace, &name, args.top));
    Ok(())
}

pub fn render(args: &TraceRenderArgs) -> Result<()> {
    crate::picture::check_output(&args.output)?;
    let trace = read_trace(&args.trace, &args.read)?;
    let title = format!("{} — path coloured by BAC", args.trace.display());
    let name = || args.trace.display().to_string();
    let map = report::traces::path_map(&trace).with_context(name)?;
    let pic = report::traces::path_picture(&trace, &map, title).with_context(name)?;
    crate::picture::write(&pic, &args.output)?;
    println!("wrote {}", args.output.display());
    Ok(())
}
