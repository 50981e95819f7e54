//! `bfuse trace info` and `bfuse trace render`: what a trace holds, and its path coloured by
//! the situation (BAC) the robot was in.

use crate::cli::{TraceInfoArgs, TraceRenderArgs};
use crate::files::read_trace;
use anyhow::{Result, bail};
use behaviors::{Bac, Evaluator, Primitive, PrimitiveConfig, PrimitiveSet};
use report::words::count;
use std::collections::BTreeMap;
use trace::Trace;

/// The BAC over all 14 primitives at every step, recomputed from the scans.
pub fn bacs(trace: &Trace) -> Vec<Bac> {
    let all = PrimitiveSet::from_iter(Primitive::ALL);
    let mut evaluator = Evaluator::new(PrimitiveConfig::default());
    trace
        .steps
        .iter()
        .map(|s| evaluator.evaluate(&s.percept).bac(all))
        .collect()
}

/// BACs by how many steps they cover, most first.
fn histogram(bacs: &[Bac]) -> Vec<(Bac, usize)> {
    let mut counts: BTreeMap<String, (Bac, usize)> = BTreeMap::new();
    for b in bacs {
        counts.entry(b.to_string()).or_insert((*b, 0)).1 += 1;
    }
    let mut v: Vec<(Bac, usize)> = counts.into_values().collect();
    v.sort_by(|a, b| {
        b.1.cmp(&a.1)
            .then_with(|| a.0.to_string().cmp(&b.0.to_string()))
    });
    v
}

pub fn info(args: &TraceInfoArgs) -> Result<()> {
    let trace = read_trace(&args.trace, &args.read)?;
    let n = trace.steps.len();
    println!("{}", args.trace.display());
    println!("  container: {}", trace.container);
    println!(
        "  duration: {:.1} s, {} ({:.1} Hz){}",
        trace.duration(),
        count(n, "step"),
        if trace.duration() > 0.0 {
            (n - 1) as f64 / trace.duration()
        } else {
            0.0
        },
        if trace.truncated {
            ", file cut short"
        } else {
            ""
        }
    );
    let m = trace.mounting;
    println!(
        "  laser: {} readings per scan in front; mounted at ({:.3}, {:.3}) m, yaw {:.1}°{}",
        trace.steps[0].percept.front.readings.len(),
        m.offset[0],
        m.offset[1],
        m.yaw.to_degrees(),
        if m.upside_down { ", upside down" } else { "" }
    );
    println!("  rear: {}", trace.rear);
    let poses = if trace.steps.iter().any(|s| s.ground_truth.is_some()) {
        "ground truth (simulated)"
    } else if trace.steps.iter().any(|s| s.odom.is_some()) {
        "odometry"
    } else {
        "none"
    };
    println!("  poses: {poses}; goal events: {}", trace.events.len());
    println!("  topics:");
    for t in &trace.topics {
        println!(
            "    {:<20} {:<38} {:>7}",
            t.name, t.message_type, t.messages
        );
    }
    let bacs = bacs(&trace);
    let hist = histogram(&bacs);
    println!(
        "  BACs over all 14 primitives ({} distinct), by steps:",
        hist.len()
    );
    for (bac, count) in hist.iter().take(args.top) {
        println!(
            "    {count:>6} {:>5.1}%  {bac}",
            100.0 * *count as f64 / n as f64
        );
    }
    if hist.len() > args.top {
        let rest: usize = hist[args.top..].iter().map(|(_, c)| c).sum();
        println!(
            "    {rest:>6} {:>5.1}%  ({})",
            100.0 * rest as f64 / n as f64,
            count(hist.len() - args.top, "other")
        );
    }
    if trace.warnings.is_empty() {
        println!("  warnings: none");
    } else {
        println!("  warnings:");
        for w in &trace.warnings {
            println!("    {w}");
        }
    }
    Ok(())
}

/// Distinct colours for the most frequent BACs; the rest are grey.
const PALETTE: [draw::Colour; 10] = [
    draw::Colour(31, 119, 180),
    draw::Colour(255, 127, 14),
    draw::Colour(44, 160, 44),
    draw::Colour(214, 39, 40),
    draw::Colour(148, 103, 189),
    draw::Colour(140, 86, 75),
    draw::Colour(227, 119, 194),
    draw::Colour(188, 189, 34),
    draw::Colour(23, 190, 207),
    draw::Colour(255, 187, 120),
];

pub fn render(args: &TraceRenderArgs) -> Result<()> {
    crate::picture::check_output(&args.output)?;
    let trace = read_trace(&args.trace, &args.read)?;
    let poses: Vec<robot::Pose> = trace
        .steps
        .iter()
        .filter_map(|s| s.ground_truth.or(s.odom))
        .collect();
    if poses.len() != trace.steps.len() {
        bail!(
            "{}: not every step has a pose (neither /ground_truth nor /odom at its time); nothing to draw the path with",
            args.trace.display()
        );
    }
    let map = match &trace.map {
        Some(m) => m.clone(),
        None => blank_map_around(&poses),
    };
    let bacs = bacs(&trace);
    let hist = histogram(&bacs);
    let colour_of: BTreeMap<String, draw::Colour> = hist
        .iter()
        .take(PALETTE.len())
        .zip(PALETTE)
        .map(|((b, _), c)| (b.to_string(), c))
        .collect();
    let grey = draw::Colour(150, 150, 150);
    let mut pic = draw::Picture::new(&map);
    pic.title = format!("{} — path coloured by BAC", args.trace.display());
    // One polyline per run of steps with the same BAC, overlapping by one point.
    let mut start = 0;
    for i in 1..=poses.len() {
        if i == poses.len() || bacs[i] != bacs[start] {
            let points = poses[start..(i + 1).min(poses.len())]
                .iter()
                .map(|p| [p.x, p.y])
                .collect();
            let colour = *colour_of.get(&bacs[start].to_string()).unwrap_or(&grey);
            pic.path(points, colour, 0.12);
            start = i;
        }
    }
    let n = bacs.len() as f64;
    for (bac, count) in hist.iter().take(PALETTE.len()) {
        let c = colour_of[&bac.to_string()];
        pic.legend(c, format!("{bac} ({:.0}%)", 100.0 * *count as f64 / n));
    }
    if hist.len() > PALETTE.len() {
        pic.legend(grey, count(hist.len() - PALETTE.len(), "other BAC"));
    }
    crate::picture::write(&pic, &args.output)?;
    println!("wrote {}", args.output.display());
    Ok(())
}

/// A free map covering the poses with a 3 m margin, for traces without `/map`.
fn blank_map_around(poses: &[robot::Pose]) -> world::OccupancyMap {
    const RESOLUTION: f64 = 0.05;
    const MARGIN: f64 = 3.0;
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in poses {
        lo = [lo[0].min(p.x), lo[1].min(p.y)];
        hi = [hi[0].max(p.x), hi[1].max(p.y)];
    }
    let side = |i: usize| {
        (((hi[i] - lo[i]) + 2.0 * MARGIN) / RESOLUTION)
            .ceil()
            .min(20_000.0) as usize
    };
    let (w, h) = (side(0).max(1), side(1).max(1));
    world::OccupancyMap::from_occupancy(
        w,
        h,
        RESOLUTION,
        [lo[0] - MARGIN, lo[1] - MARGIN, 0.0],
        &vec![false; w * h],
    )
}
