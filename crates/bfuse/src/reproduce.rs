//! `bfuse reproduce`: the paper's experiment rerun, and its report.

use crate::cli::ReproduceArgs;
use anyhow::Result;

pub fn reproduce(args: &ReproduceArgs) -> Result<()> {
    let dir = args.output.join("results");
    let (_plan, _swept) = crate::sweeping::sweep_into(&args.experiment, &dir, None)?;
    Ok(())
}
