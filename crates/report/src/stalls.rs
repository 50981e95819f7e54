//! Why runs stalled (issue 15): every stalled run at its first refused move, as the sweep
//! kept it; a table per demonstration and `stalls.csv` with every case.

use crate::Report;
use crate::blocks::{Block, table};
use crate::words::share;
use experiment::stalls::{StallCase, StallClass};
use experiment::summary::counted;
use experiment::sweep::{self, Swept};
use std::fmt::Write;

/// The stall classification (issue 15): every stalled run at its first refused move (kept
/// by the sweep); a table per demonstration and `stalls.csv` with every case.
pub(crate) fn section(report: &mut Report, swept: &Swept) {
    let cases: Vec<&StallCase> = swept
        .results
        .iter()
        .flat_map(|r| r.runs.iter().filter_map(|run| run.stall.as_ref()))
        .collect();
    let mut csv = String::from(
        "demo,types,run,time_s,x,y,theta_deg,bac,bac_steps,fallback_from,fallback_distance,mean_weighted,heading_deg,zero_fused,obstacle_deg,obstacle_m,v,omega_deg_s,class\n",
    );
    for c in &cases {
        let _ = writeln!(
            csv,
            "{},\"{}\",{},{:.1},{:.2},{:.2},{:.1},{},{},{},{},{},{:.1},{},{:.1},{:.2},{:.3},{:.1},{}",
            c.demo,
            sweep::subset_name(c.bits),
            c.run,
            c.time_s,
            c.pose.x,
            c.pose.y,
            c.pose.theta.to_degrees(),
            c.bac,
            c.bac_steps.map_or(String::new(), |s| s.to_string()),
            c.fallback_from.as_deref().unwrap_or(""),
            c.fallback_distance.map_or(String::new(), |s| s.to_string()),
            c.mean_weighted.join("+"),
            c.heading_deg,
            c.zero_fused,
            c.obstacle_deg,
            c.obstacle_m,
            c.v,
            c.omega_deg_s,
            c.class.name().replace(' ', "_"),
        );
    }
    report.file("stalls.csv", csv);
    let mut b = vec![Block::Heading("Why runs stalled".into())];
    b.push(Block::Para(format!(
        "Every stalled run ({} of them) at its first refused move, where the judged run stopped. At that step: was the BAC in force learned for itself, or did it fall back to a neighbour (SPEC §4; primitives the neighbour lacks take their mean weight, §10)? Where did the fused heading point against the nearest reading (laser or rear sonar), and what was the command? **Into the obstacle**: forward with the heading within 90° of the nearest reading; **turning on the spot**: v = 0, the turn swept a corner of the body into the wall; **grazing**: forward, heading away, the body clipped. Every case is in `stalls.csv`.",
        cases.len()
    )));
    let rows = swept
        .demos
        .iter()
        .filter_map(|d| {
            let of: Vec<&StallCase> = cases.iter().copied().filter(|c| c.demo == d.name).collect();
            if of.is_empty() {
                return None;
            }
            let n = of.len();
            let count = |f: &dyn Fn(&StallCase) -> bool| of.iter().filter(|c| f(c)).count();
            let class = |k: StallClass| count(&|c: &StallCase| c.class == k);
            let mut near: Vec<f64> = of.iter().map(|c| c.obstacle_m).collect();
            near.sort_by(f64::total_cmp);
            let top = |items: Vec<String>| {
                counted(items.into_iter())
                    .into_iter()
                    .take(2)
                    .map(|(k, c)| format!("{k} ({c})"))
                    .collect::<Vec<_>>()
                    .join("; ")
            };
            Some(vec![
                d.name.clone(),
                n.to_string(),
                share(count(&|c: &StallCase| c.fell_back()), n),
                share(count(&|c: &StallCase| !c.mean_weighted.is_empty()), n),
                format!(
                    "{} / {} / {}",
                    class(StallClass::IntoObstacle),
                    class(StallClass::TurningOnTheSpot),
                    class(StallClass::Grazing)
                ),
                format!("{:.2}", near[n / 2]),
                top(of.iter().map(|c| c.bac.clone()).collect()),
                top(of.iter().filter_map(|c| c.fallback_from.clone()).collect()),
            ])
        })
        .collect();
    b.push(table(
        &[
            "demonstration",
            "stalled runs",
            "on a neighbour's weights",
            "with mean-weighted primitives",
            "into / turning / grazing",
            "median nearest reading, m",
            "commonest BACs",
            "commonest neighbours",
        ],
        rows,
    ));
    report.extend(b);
}
