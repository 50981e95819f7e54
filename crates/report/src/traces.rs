//! A trace in words and in a picture (`bfuse trace info` and `bfuse trace render`): what it
//! holds, with the histogram of the situations (BACs) the robot was in, recomputed from the
//! scans; and its path coloured by BAC.

use crate::words::count;
use behaviors::{Bac, Evaluator, Primitive, PrimitiveConfig, PrimitiveSet};
use std::collections::BTreeMap;
use std::fmt::Write;
use trace::Trace;

/// A trace without a pose at every step: no path to draw.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error(
    "not every step has a pose (neither /ground_truth nor /odom at its time); nothing to draw the path with"
)]
pub struct NoPoses;

/// What the trace named `name` holds: its container, duration, laser, rear, poses, topics,
/// its `top` commonest BACs and its warnings, a line each.
pub fn info(trace: &Trace, name: &str, top: usize) -> String {
    let mut s = String::new();
    let n = trace.steps.len();
    let _ = writeln!(s, "{name}");
    let _ = writeln!(s, "  container: {}", trace.container);
    let _ = writeln!(
        s,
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
    let _ = writeln!(
        s,
        "  laser: {} readings per scan in front; mounted at ({:.3}, {:.3}) m, yaw {:.1}°{}",
        trace.steps[0].percept.front.readings.len(),
        m.offset[0],
        m.offset[1],
        m.yaw.to_degrees(),
        if m.upside_down { ", upside down" } else { "" }
    );
    let _ = writeln!(s, "  rear: {}", trace.rear);
    let poses = if trace.steps.iter().any(|s| s.ground_truth.is_some()) {
        "ground truth (simulated)"
    } else if trace.steps.iter().any(|s| s.odom.is_some()) {
        "odometry"
    } else {
        "none"
    };
    let _ = writeln!(s, "  poses: {poses}; goal events: {}", trace.events.len());
    let _ = writeln!(s, "  topics:");
    for t in &trace.topics {
        let _ = writeln!(
            s,
            "    {:<20} {:<38} {:>7}",
            t.name, t.message_type, t.messages
        );
    }
    let bacs = bacs(trace);
    let hist = histogram(&bacs);
    let _ = writeln!(
        s,
        "  BACs over all 14 primitives ({} distinct), by steps:",
        hist.len()
    );
    for (bac, count) in hist.iter().take(top) {
        let _ = writeln!(
            s,
            "    {count:>6} {:>5.1}%  {bac}",
            100.0 * *count as f64 / n as f64
        );
    }
    if hist.len() > top {
        let rest: usize = hist[top..].iter().map(|(_, c)| c).sum();
        let _ = writeln!(
            s,
            "    {rest:>6} {:>5.1}%  ({})",
            100.0 * rest as f64 / n as f64,
            count(hist.len() - top, "other")
        );
    }
    if trace.warnings.is_empty() {
        let _ = writeln!(s, "  warnings: none");
    } else {
        let _ = writeln!(s, "  warnings:");
        for w in &trace.warnings {
            let _ = writeln!(s, "    {w}");
        }
    }
    s
}

/// The BAC over all 14 primitives at every step, recomputed from the scans.
fn bacs(trace: &Trace) -> Vec<Bac> {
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

/// Every step's pose: ground truth, else odometry.
fn poses(trace: &Trace) -> Result<Vec<robot::Pose>, NoPoses> {
    let poses: Vec<robot::Pose> = trace
        .steps
        .iter()
        .filter_map(|s| s.ground_truth.or(s.odom))
        .collect();
    if poses.len() != trace.steps.len() {
        return Err(NoPoses);
    }
    Ok(poses)
}

/// The map a trace's path is drawn on: its `/map` if it has one, else a blank map round the
/// path.
pub fn path_map(trace: &Trace) -> Result<world::OccupancyMap, NoPoses> {
    Ok(match &trace.map {
        Some(m) => m.clone(),
        None => blank_map_around(&poses(trace)?),
    })
}

/// The trace's path on `map` (its [`path_map`]), coloured by BAC: its ten commonest, the
/// rest grey.
pub fn path_picture<'m>(
    trace: &Trace,
    map: &'m world::OccupancyMap,
    title: String,
) -> Result<draw::Picture<'m>, NoPoses> {
    let poses = poses(trace)?;
    let bacs = bacs(trace);
    let hist = histogram(&bacs);
    let colour_of: BTreeMap<String, draw::Colour> = hist
        .iter()
        .take(PALETTE.len())
        .zip(PALETTE)
        .map(|((b, _), c)| (b.to_string(), c))
        .collect();
    let grey = draw::Colour(150, 150, 150);
    let mut pic = draw::Picture::new(map);
    pic.title = title;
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
    // Where it began and where it ended, heading shown, so the way it went reads at a glance.
    let (first, last) = (poses[0], poses[poses.len() - 1]);
    pic.push(draw::Shape::Circle {
        centre: [first.x, first.y],
        radius: 0.35,
        colour: draw::Colour(0, 0, 0),
        filled: false,
    });
    pic.robot(&last, &robot::Body::default());
    pic.legend(
        draw::Colour(0, 0, 0),
        "start (ring) and end (the robot, heading)",
    );
    let n = bacs.len() as f64;
    for (bac, count) in hist.iter().take(PALETTE.len()) {
        let c = colour_of[&bac.to_string()];
        pic.legend(c, format!("{bac} ({:.0}%)", 100.0 * *count as f64 / n));
    }
    if hist.len() > PALETTE.len() {
        pic.legend(grey, count(hist.len() - PALETTE.len(), "other BAC"));
    }
    Ok(pic)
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
