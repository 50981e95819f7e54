//! The judge: did a run drive the way the demonstration did? (SPEC §9)
//!
//! A [`Judge`] watches a run step by step and keeps, beside the [`RunMetrics`], the signed
//! progress along the demonstrated route, the turn taken at every annotated junction, the
//! turn-rate sign changes, and windows for traps and spins. [`Judge::finish`] gives the
//! [`Judgement`]: the style shown and every reason the run failed.
//!
//! Thresholds, and why:
//! - **Stall**: any refused move fails the run (the paper: no collision).
//! - **Corner trap**: the robot is less than [`TRAP_DISPLACEMENT_M`] from where it was
//!   [`TRAP_WINDOW_S`] earlier (the "no progress for 20 s"; a follower at the
//!   Pioneer's speed covers ten metres in that time), and has made less than that much
//!   progress along the route meanwhile: a route that turns round a dead end comes back
//!   within a metre of where it was while going on along its way (12 of the left-wall
//!   teacher's 20 runs on hospital_section were called trapped there, 2026-12-22).
//! - **Spin**: the heading turns through a full circle within [`SPIN_WINDOW_S`]: a follower
//!   turns 90° at a corner and at most 180° round a block end in that time.
//! - **Oscillation**: more than [`MAX_OSCILLATIONS_PER_MIN`] sign changes of the turn rate per
//!   minute, counted with a hysteresis of ±[`OSCILLATION_RATE`] so that steady driving with
//!   small noise does not count (the scripted teacher, with its human noise, stays well below).
//! - **Wrong turn**: at a junction the robot leaves by another branch than the demonstrated
//!   rule picks (the leftmost or rightmost, seen from the branch it came in by).
//! - **Too little progress**: less than [`MIN_PROGRESS_SPEED`] × duration along the route in
//!   the demonstrated sense. It is a pace, so it scales with the run's length (20 m in the
//!   full experiment's 2 minutes, 10 m in the quick subset's minute): a third of the
//!   teacher's (about 0.5 m/s along the route), so a run that meets it went round the way
//!   demonstrated rather than back and forth or round a block the other way. On an open
//!   route (one a follower drives before it settles into a loop) no more than its length is
//!   asked, and a run that reaches its end stops there: there is no more route to judge on.
//! - **No junction**: the run passed no junction the demonstrated way, on a route that has
//!   junctions. A run is judged on its turns, so one that never met a turn shows nothing of
//!   the style's rule, however far it went (in the full experiment 20 m of progress already
//!   implied a junction, as they are at most 15 m apart; a shorter run needs it said).
//! - **Wrong style**: the style shown differs from the demonstrated one. The style shown comes
//!   from the median of left − right (±90° beams) over the steps outside junctions where both
//!   walls of one corridor are in view (left + right < [`CORRIDOR_VIEW_M`]): left when the
//!   left wall is closer by more than [`STYLE_MARGIN_M`], right when the right wall is,
//!   centre otherwise; none without such steps. Wall *means* are not used for this: at every
//!   corner one beam reads across the corner, which skews the mean of a centre follower that
//!   always turns the same way by half a metre.
//!
//! Two more constants decide what counts as a pass: the robot must come within
//! [`PASS_DEPTH_M`] of a junction's centre (half a corridor), and a junction is left only
//! [`JUNCTION_HYSTERESIS_M`] outside its radius.
//!
//! Stall, trap, spin and wrong turn cannot be undone: a run stops there ([`Judge::decided`]).

use crate::episode::Tally;
use rand::Rng;
use robot::Pose;
use serde::Serialize;
use sim::{Pilot, Simulator, StepView};
use std::collections::VecDeque;
use std::f64::consts::{PI, TAU};
use teacher::Style;
use world::plane::segment_distance;
use world::{Annotations, Circuit, TurnRule};

/// A trap: displacement below this over [`TRAP_WINDOW_S`], metres.
pub const TRAP_DISPLACEMENT_M: f64 = 1.0;
/// The trap window, seconds.
pub const TRAP_WINDOW_S: f64 = 20.0;
/// A spin: a full turn within this many seconds.
pub const SPIN_WINDOW_S: f64 = 10.0;
/// Turn rate beyond which its sign counts, rad/s.
pub const OSCILLATION_RATE: f64 = 0.3;
/// Sign changes of the turn rate per minute above which a run oscillates.
pub const MAX_OSCILLATIONS_PER_MIN: f64 = 20.0;
/// Least progress along the route per second of run, m/s.
pub const MIN_PROGRESS_SPEED: f64 = 1.0 / 6.0;
/// Side readings summing to less than this see both walls of one corridor, metres.
pub const CORRIDOR_VIEW_M: f64 = 5.0;
/// How much closer one wall must be for the run to show that wall's style, metres.
pub const STYLE_MARGIN_M: f64 = 0.5;
/// A pass counts when the robot came this close to a junction's centre (half a corridor),
/// metres: a run in a neighbouring corridor that skims the region's edge did not pass it.
pub const PASS_DEPTH_M: f64 = 2.0;
/// A junction is left this far outside its radius (so a run skimming the edge is one pass).
pub const JUNCTION_HYSTERESIS_M: f64 = 0.3;
/// Progress is tracked among the route's points within this arc length of the last one,
/// metres: forty steps at the robot's top speed, so tracking never falls behind, and less
/// than the way into and out of a door recess, so a route that passes one place twice (a
/// follower's loop along both sides of a corridor) does not jump between its legs: on
/// hospital_section's 195 m left-wall loop the nearest leg made runs leap 20–80 m in a step.
pub const TRACK_WINDOW_M: f64 = 2.0;
/// Unless the route's nearest point is this much nearer than the tracked one, metres: then
/// the robot has cut a detour of the route short (a bay the route goes round), and the
/// tracked point would stay behind it. Two legs of a corridor driven both ways lie closer
/// together than this. (Tracking alone lost 4 of the left-wall teacher's 20 runs on the
/// 10 cm basement to little progress.)
pub const TRACK_JUMP_M: f64 = 1.0;

/// How the robot entered a junction.
#[derive(Debug, Clone, Copy)]
struct Entry {
    /// Where; none for a run that started inside (its way in is unknown: not judged).
    point: Option<[f64; 2]>,
    /// The closest it has come to the centre, metres.
    closest: f64,
}

/// Which way the robot left a junction, relative to the way it came in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Turn {
    /// More than 30° to the left.
    Left,
    /// More than 30° to the right.
    Right,
    /// Within 30° of straight on.
    Straight,
    /// Back by the branch it came in by.
    Back,
}

/// One pass through a junction.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct JunctionPass {
    /// The junction's name.
    pub junction: String,
    /// When the robot left it, seconds.
    pub time: f64,
    /// The turn it took.
    pub taken: Turn,
    /// The turn the demonstrated rule takes there.
    pub expected: Turn,
}

impl JunctionPass {
    /// Whether the robot took the demonstrated branch.
    pub fn correct(&self) -> bool {
        self.taken == self.expected
    }
}

/// A reason a run failed.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "reason", rename_all = "snake_case")]
pub enum Failure {
    /// A move was refused.
    Stall {
        /// When, seconds.
        time: f64,
    },
    /// No progress for [`TRAP_WINDOW_S`].
    Trap {
        /// When it was detected, seconds.
        time: f64,
    },
    /// A full turn within [`SPIN_WINDOW_S`].
    Spin {
        /// When it was detected, seconds.
        time: f64,
    },
    /// Another branch than the demonstrated rule's.
    WrongTurn {
        /// The junction.
        junction: String,
        /// When, seconds.
        time: f64,
    },
    /// Too many turn-rate sign changes.
    Oscillation {
        /// Sign changes per minute.
        per_min: f64,
    },
    /// Not far enough along the route in the demonstrated sense.
    LittleProgress {
        /// Signed progress, metres.
        progress_m: f64,
    },
    /// No junction passed the demonstrated way, on a route that has junctions.
    NoJunction,
    /// Another style than the demonstrated one.
    WrongStyle {
        /// The style the run showed, if any.
        shown: Option<String>,
    },
}

impl Failure {
    /// The reason's name, as results files write it (`stall`, `wrong_turn`, …).
    pub fn reason(&self) -> &'static str {
        match self {
            Failure::Stall { .. } => "stall",
            Failure::Trap { .. } => "trap",
            Failure::Spin { .. } => "spin",
            Failure::WrongTurn { .. } => "wrong_turn",
            Failure::Oscillation { .. } => "oscillation",
            Failure::LittleProgress { .. } => "little_progress",
            Failure::NoJunction => "no_junction",
            Failure::WrongStyle { .. } => "wrong_style",
        }
    }
}

/// The failure in words, with its time or place: `stall at 12.3 s`.
impl std::fmt::Display for Failure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Failure::Stall { time } => write!(f, "stall at {time:.1} s"),
            Failure::Trap { time } => write!(
                f,
                "trapped (no progress for {TRAP_WINDOW_S:.0} s) at {time:.1} s"
            ),
            Failure::Spin { time } => write!(f, "spin at {time:.1} s"),
            Failure::WrongTurn { junction, time } => {
                write!(f, "wrong turn at {junction} at {time:.1} s")
            }
            Failure::Oscillation { per_min } => write!(f, "oscillation ({per_min:.0} per minute)"),
            Failure::LittleProgress { progress_m } => {
                write!(f, "little progress ({progress_m:.1} m)")
            }
            Failure::NoJunction => f.write_str("no junction passed the demonstrated way"),
            Failure::WrongStyle { shown } => write!(
                f,
                "wrong style (shown: {})",
                shown.as_deref().unwrap_or("none")
            ),
        }
    }
}

/// The verdict on one run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Judgement {
    /// Distances, stalls and wall means.
    pub metrics: crate::RunMetrics,
    /// Signed progress along the route in the demonstrated sense, metres.
    pub progress_m: f64,
    /// Whether the progress reached a full lap of the route.
    pub lap_closed: bool,
    /// Every junction pass, in order.
    pub passes: Vec<JunctionPass>,
    /// Turn-rate sign changes per minute.
    pub oscillations_per_min: f64,
    /// The style shown (left / right / centre), if both walls were measured.
    pub shown: Option<String>,
    /// Every reason the run failed; empty for a success.
    pub failures: Vec<Failure>,
    /// Whether the run stopped before its time because its verdict could no longer change.
    pub stopped_early: bool,
}

impl Judgement {
    /// Whether the run succeeded.
    pub fn success(&self) -> bool {
        self.failures.is_empty()
    }
}

/// What a run is judged against: the demonstration's style, its rule and its route.
#[derive(Debug, Clone, Copy)]
pub struct Task<'a> {
    /// The style.
    pub style: Style,
    /// The turn rule at junctions.
    pub rule: TurnRule,
    /// The route, going round in the demonstrated sense.
    pub route: &'a Circuit,
}

/// Watches a run and judges it.
#[derive(Debug)]
pub struct Judge<'a> {
    demonstrated: Task<'a>,
    annotations: &'a Annotations,
    beams: crate::episode::SideBeams,
    dt: f64,
    tally: Tally,
    progress: f64,
    last_s: Option<f64>,
    /// Positions over the trap window, oldest first, with the progress at each.
    positions: VecDeque<([f64; 2], f64)>,
    /// Heading changes over the spin window, oldest first, and their sum.
    turns: VecDeque<f64>,
    turned: f64,
    last_sign: i8,
    sign_changes: usize,
    /// Per junction: how the robot entered it, while it is inside.
    inside: Vec<Option<Entry>>,
    passes: Vec<JunctionPass>,
    decisive: Option<Failure>,
    time: f64,
    /// Left − right where both walls of a corridor are in view, metres.
    side_differences: Vec<f64>,
}

impl<'a> Judge<'a> {
    /// A judge for runs of the robot whose laser has `laser_angles` (radians) and
    /// `max_range`, stepped every `dt` seconds.
    pub fn new(
        demonstrated: Task<'a>,
        annotations: &'a Annotations,
        laser_angles: &[f64],
        max_range: f64,
        dt: f64,
    ) -> Judge<'a> {
        Judge {
            demonstrated,
            annotations,
            beams: crate::episode::SideBeams::new(laser_angles, max_range),
            dt,
            tally: Tally::default(),
            progress: 0.0,
            last_s: None,
            positions: VecDeque::new(),
            turns: VecDeque::new(),
            turned: 0.0,
            last_sign: 0,
            sign_changes: 0,
            inside: vec![None; annotations.junctions.len()],
            passes: Vec::new(),
            decisive: None,
            time: 0.0,
            side_differences: Vec::new(),
        }
    }

    /// A judge for runs of `sim`'s robot: its laser, stepped every `sim`'s step.
    pub fn for_simulator(
        demonstrated: Task<'a>,
        annotations: &'a Annotations,
        sim: &Simulator,
    ) -> Judge<'a> {
        let params = sim.params();
        Judge::new(
            demonstrated,
            annotations,
            sim.laser_angles(),
            params.laser.max_range,
            params.dt,
        )
    }

    /// The failure that decided the run already, if any.
    pub fn decided(&self) -> Option<&Failure> {
        self.decisive.as_ref()
    }

    /// Signed progress along the route so far, metres.
    pub fn progress_m(&self) -> f64 {
        self.progress
    }

    /// Takes in one step.
    pub fn observe(&mut self, step: &StepView) {
        let (before, after) = (step.before.pose, step.after.pose);
        let time = step.after.time;
        self.time = time;
        let in_junction = self.junction_at([before.x, before.y], 0.0).is_some();
        let (left, right) = self
            .beams
            .tally(&mut self.tally, step.readings, in_junction);
        if !in_junction && left + right < CORRIDOR_VIEW_M {
            self.side_differences.push(left - right);
        }
        // Never `step.decision`: the judge sees the run, not the controller.
        self.tally.moved(step.before, step.after);
        if step.after.stalled {
            self.decide(Failure::Stall { time });
        }

        // Progress along the route: the change of the projection's arc length, tracked near
        // where the robot was (a route that passes one place twice must not jump legs).
        let route = self.demonstrated.route;
        let here = [after.x, after.y];
        let nearest = route.project(here);
        let (s, _) = match self.last_s {
            Some(last) => {
                let tracked = route.project_near(here, last, TRACK_WINDOW_M);
                // A leg much nearer than the tracked one is where the robot now is (it cut
                // a detour of the route short).
                if tracked.1 > nearest.1 + TRACK_JUMP_M {
                    nearest
                } else {
                    tracked
                }
            }
            None => nearest,
        };
        if let Some(last) = self.last_s {
            self.progress += route.progress(last, s);
        }
        self.last_s = Some(s);

        // Trap: the displacement over the trap window.
        let window = (TRAP_WINDOW_S / self.dt).round() as usize;
        self.positions.push_back((here, self.progress));
        if self.positions.len() > window {
            let (old, progress_then) = self.positions.pop_front().unwrap_or((here, self.progress));
            let moved = (after.x - old[0]).hypot(after.y - old[1]);
            let went_on = (self.progress - progress_then).abs();
            if moved < TRAP_DISPLACEMENT_M && went_on < TRAP_DISPLACEMENT_M {
                self.decide(Failure::Trap { time });
            }
        }

        // Spin: the net turn over the spin window.
        let turn = robot::wrap_angle(after.theta - before.theta);
        self.turns.push_back(turn);
        self.turned += turn;
        if self.turns.len() > (SPIN_WINDOW_S / self.dt).round() as usize {
            self.turned -= self.turns.pop_front().unwrap_or(0.0);
        }
        if self.turned.abs() >= TAU {
            self.decide(Failure::Spin { time });
        }

        // Oscillation: sign changes of the turn rate beyond the hysteresis.
        let rate = turn / self.dt;
        let sign = if rate > OSCILLATION_RATE {
            1
        } else if rate < -OSCILLATION_RATE {
            -1
        } else {
            0
        };
        if sign != 0 {
            self.sign_changes += usize::from(self.last_sign == -sign);
            self.last_sign = sign;
        }

        self.junction_step([after.x, after.y], time);
    }

    /// The junction whose region (grown by `margin`) holds `p`.
    fn junction_at(&self, p: [f64; 2], margin: f64) -> Option<usize> {
        self.annotations
            .junctions
            .iter()
            .position(|j| (p[0] - j.centre[0]).hypot(p[1] - j.centre[1]) < j.radius + margin)
    }

    /// Junction passes, junction by junction: regions may overlap (a Y junction beside a
    /// crossing), so each keeps its own entry.
    fn junction_step(&mut self, p: [f64; 2], time: f64) {
        let first_step = self.positions.len() == 1;
        for j in 0..self.annotations.junctions.len() {
            let junction = &self.annotations.junctions[j];
            let from_centre = (p[0] - junction.centre[0]).hypot(p[1] - junction.centre[1]);
            match &mut self.inside[j] {
                None if from_centre < junction.radius => {
                    self.inside[j] = Some(Entry {
                        point: (!first_step).then_some(p),
                        closest: from_centre,
                    });
                }
                None => {}
                Some(entry) if from_centre < junction.radius + JUNCTION_HYSTERESIS_M => {
                    entry.closest = entry.closest.min(from_centre);
                }
                Some(entry) => {
                    let entry = *entry;
                    self.inside[j] = None;
                    if let Some(point) = entry.point
                        && entry.closest < PASS_DEPTH_M
                    {
                        self.passed(j, point, p, time);
                    }
                }
            }
        }
    }

    /// The robot came into junction `j` at `entry` and left it at `exit`.
    fn passed(&mut self, j: usize, entry: [f64; 2], exit: [f64; 2], time: f64) {
        let junction = &self.annotations.junctions[j];
        let c = junction.centre;
        let branches: Vec<f64> = junction
            .branches_deg
            .iter()
            .map(|d| d.to_radians())
            .collect();
        if branches.len() < 2 {
            return;
        }
        let direction = |q: [f64; 2]| (q[1] - c[1]).atan2(q[0] - c[0]);
        let nearest = |a: f64| {
            (0..branches.len())
                .min_by(|&x, &y| {
                    robot::wrap_angle(branches[x] - a)
                        .abs()
                        .total_cmp(&robot::wrap_angle(branches[y] - a).abs())
                })
                .unwrap_or(0)
        };
        let came_in = nearest(direction(entry));
        let went_out = nearest(direction(exit));
        // Angles relative to the direction of travel into the junction, left positive.
        let travel = branches[came_in] + PI;
        let relative = |b: usize| robot::wrap_angle(branches[b] - travel);
        let others = (0..branches.len()).filter(|&b| b != came_in);
        let expected = match self.demonstrated.rule {
            TurnRule::Leftmost => others.max_by(|&x, &y| relative(x).total_cmp(&relative(y))),
            TurnRule::Rightmost => others.min_by(|&x, &y| relative(x).total_cmp(&relative(y))),
        }
        .unwrap_or(came_in);
        let classify = |b: usize| {
            if b == came_in {
                Turn::Back
            } else if relative(b) > 30f64.to_radians() {
                Turn::Left
            } else if relative(b) < -30f64.to_radians() {
                Turn::Right
            } else {
                Turn::Straight
            }
        };
        let pass = JunctionPass {
            junction: junction.name.clone(),
            time,
            taken: classify(went_out),
            expected: classify(expected),
        };
        if went_out != expected {
            self.decide(Failure::WrongTurn {
                junction: pass.junction.clone(),
                time,
            });
        }
        self.passes.push(pass);
    }

    fn decide(&mut self, failure: Failure) {
        if self.decisive.is_none() {
            self.decisive = Some(failure);
        }
    }

    /// The verdict. `full_duration_s` is the time the run was given (progress is asked for
    /// over all of it, even when the run stopped early).
    pub fn finish(mut self, full_duration_s: f64) -> Judgement {
        let metrics = self.tally.metrics(self.time);
        let stopped_early = self.time + self.dt / 2.0 < full_duration_s;
        let minutes = (self.time / 60.0).max(f64::MIN_POSITIVE);
        let oscillations_per_min = self.sign_changes as f64 / minutes;
        let shown = shown_style(&mut self.side_differences);
        // A run stopped by its decisive failure has no say on rhythm, progress or style.
        let decided = stopped_early && self.decisive.is_some();
        let mut failures: Vec<Failure> = self.decisive.into_iter().collect();
        if !decided && oscillations_per_min > MAX_OSCILLATIONS_PER_MIN {
            failures.push(Failure::Oscillation {
                per_min: oscillations_per_min,
            });
        }
        // An open route asks for no more than its length.
        let route = self.demonstrated.route;
        let required = if route.open {
            (MIN_PROGRESS_SPEED * full_duration_s).min(route.length())
        } else {
            MIN_PROGRESS_SPEED * full_duration_s
        };
        if !decided && self.progress < required {
            failures.push(Failure::LittleProgress {
                progress_m: self.progress,
            });
        }
        let turned_right = self.passes.iter().any(JunctionPass::correct);
        if !decided
            && !turned_right
            && route_meets_a_junction(self.demonstrated.route, self.annotations)
        {
            failures.push(Failure::NoJunction);
        }
        if !decided && shown != Some(self.demonstrated.style) {
            failures.push(Failure::WrongStyle {
                shown: shown.map(|s| s.name().to_string()),
            });
        }
        Judgement {
            metrics,
            progress_m: self.progress,
            lap_closed: self.progress >= self.demonstrated.route.length(),
            passes: self.passes,
            oscillations_per_min,
            shown: shown.map(|s| s.name().to_string()),
            failures,
            stopped_early,
        }
    }
}

/// Whether `route` crosses any junction region of `annotations`.
fn route_meets_a_junction(route: &Circuit, annotations: &Annotations) -> bool {
    let points = &route.waypoints;
    annotations.junctions.iter().any(|j| {
        (0..points.len()).any(|i| {
            let (a, b) = (points[i], points[(i + 1) % points.len()]);
            segment_distance(j.centre, a, b) < j.radius
        })
    })
}

/// The style that the differences left − right between the side readings show (metres,
/// taken where both walls of one corridor are in view; reordered in place).
pub fn shown_style(side_differences: &mut [f64]) -> Option<Style> {
    if side_differences.is_empty() {
        return None;
    }
    let middle = side_differences.len() / 2;
    let (_, &mut median, _) = side_differences.select_nth_unstable_by(middle, f64::total_cmp);
    Some(if median < -STYLE_MARGIN_M {
        Style::Left
    } else if median > STYLE_MARGIN_M {
        Style::Right
    } else {
        Style::Centre
    })
}

/// The sensing horizon under which judged runs of controllers with `primitive_config` come
/// out exactly as with full-range sensing (see [`sim::Horizon`]): rays cast half a metre past
/// the behaviors' near/far threshold, the ±90° beams of the wall means in full.
pub fn horizon(sim: &Simulator, primitive_config: &behaviors::PrimitiveConfig) -> sim::Horizon {
    let beams = crate::episode::SideBeams::new(sim.laser_angles(), sim.params().laser.max_range);
    sim::Horizon {
        range_m: primitive_config.dmax + primitive_config.hysteresis.abs() + 0.5,
        full_range_beams: beams.indices().to_vec(),
    }
}

/// When a judged run ends before its time.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RunUntil {
    /// As soon as the verdict can no longer change.
    Decided,
    /// As soon as the verdict can no longer change or the route's lap is closed (the paper's
    /// full-lap wall means).
    LapClosed,
}

/// Drives `pilot` from `start` for at most `duration_s` simulated seconds under `judge`,
/// stopping as `until` says, and gives the verdict.
pub fn judged_run(
    sim: &mut Simulator,
    pilot: &mut impl Pilot,
    start: Pose,
    duration_s: f64,
    mut judge: Judge<'_>,
    until: RunUntil,
    rng: &mut impl Rng,
) -> Judgement {
    /// Ends the drive loop; not an error.
    struct Stop;
    let steps = (duration_s / sim.params().dt).round().max(0.0) as usize;
    let lap = judge.demonstrated.route.length();
    let mut fallbacks = crate::episode::Fallbacks::default();
    let _ = sim::drive(sim, pilot, start, steps, rng, |step| {
        fallbacks.add(step.decision);
        judge.observe(step);
        // The end of an open route ends the run: there is no more route to judge it on.
        let open = judge.demonstrated.route.open;
        let lap_closed = (until == RunUntil::LapClosed || open) && judge.progress >= lap;
        if judge.decided().is_some() || lap_closed {
            Err(Stop)
        } else {
            Ok(())
        }
    });
    let mut judgement = judge.finish(duration_s);
    judgement.metrics.fallback_share = fallbacks.share();
    judgement
}
