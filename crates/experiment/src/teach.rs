//! Teaching by correction: dataset aggregation (DAgger: Ross, Gordon and Bagnell, 2011) with
//! the scripted teacher as the corrector.
//!
//! A round runs the current controller from random route starts. The teacher watches every
//! step ([`teacher::Teacher::watch`]) and, whenever its [`TakeoverRule`] sees the robot off its
//! way — off its line, heading away, a wall close ahead, stalled; what a person at the
//! joystick would see, never the judge's verdict — takes over until the robot is back on its
//! line. Each takeover is recorded with [`LEAD_IN_S`] of the learned controller's driving
//! before it (the primitives' hysteresis needs it; the learner leaves it out), and marked by
//! `/bfuse/events` takeover events. The controller is then learned again from the
//! demonstration plus every correction so far. A round stops taking over once its budget of
//! takeover seconds is spent.
//!
//! A person corrects the same way ([`PersonCorrector`]): any input of theirs takes over, letting go
//! for [`trace::takeover::HAND_BACK_S`] hands back (`bfuse serve`, `bfuse teleop`).
//!
//! The correction starts come from a stream of their own, never the judge's starts, so the
//! judged runs are never corrected on; every round drives from the same correction starts,
//! so that its candidate is compared with the others on equal terms. Everything is seeded; learning uses one thread per
//! controller, so nothing depends on the thread count.

use crate::NetworkPilot;
use crate::sweep::{
    ControllerResult, Job, RecordedDemo, Scene, SweepConfig, SweepError, judge_subset,
    learn_subset, read_back, starts_on,
};
use behaviors::{BehaviorNetwork, Controller};
use rand_xoshiro::Xoshiro256PlusPlus;
use rayon::prelude::*;
use robot::{Command, HeadingMap, Percept};
use serde::Serialize;
use sim::{Decision, Pilot, RobotParams, RobotState, Simulator};
use teacher::{Imperfections, TakeoverRule, Teacher, TeacherConfig};
use trace::StepRecord;
use trace::takeover::{LeadIn, Takeover, takeover_off, takeover_on, takeover_switch};

/// Seconds of the learned controller's driving recorded before each takeover.
pub const LEAD_IN_S: f64 = 1.0;

/// How to teach.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TeachConfig {
    /// Rounds of correction.
    pub rounds: usize,
    /// Simulated seconds of takeover per round, at most.
    pub budget_s: f64,
    /// When the teacher takes over and hands back.
    pub rule: TakeoverRule,
}

impl Default for TeachConfig {
    /// Two rounds of at most a minute of takeover each.
    fn default() -> TeachConfig {
        TeachConfig {
            rounds: 2,
            budget_s: 60.0,
            rule: TakeoverRule::default(),
        }
    }
}

impl TeachConfig {
    /// Refuses a budget that is not a positive time.
    pub fn check(&self) -> Result<(), SweepError> {
        if !(self.budget_s.is_finite() && self.budget_s > 0.0) {
            return Err(SweepError::Config(format!(
                "the takeover budget must be a positive number of seconds, not {}",
                self.budget_s
            )));
        }
        Ok(())
    }
}

/// The learned controller driving, the teacher watching and taking over when its rule says.
#[derive(Debug)]
pub struct TeacherCorrector<'g> {
    learner: NetworkPilot,
    teacher: Teacher<'g, Xoshiro256PlusPlus>,
    rule: TakeoverRule,
    dt: f64,
    /// When the current takeover began, and since when the robot has been back on the line.
    takeover: Option<(f64, Option<f64>)>,
    /// Takeover seconds left.
    budget_s: f64,
    /// Takeover seconds spent, and takeovers begun.
    spent_s: f64,
    takeovers: usize,
    /// Steps the learner drove, and of those on a neighbour's weights.
    learner_steps: usize,
    fallback_steps: usize,
}

impl<'g> TeacherCorrector<'g> {
    /// `controller` watched by `teacher` under `rule`, with `budget_s` takeover seconds.
    pub fn new(
        controller: Controller,
        teacher: Teacher<'g, Xoshiro256PlusPlus>,
        rule: TakeoverRule,
        params: &RobotParams,
        budget_s: f64,
    ) -> TeacherCorrector<'g> {
        TeacherCorrector {
            learner: NetworkPilot {
                network: BehaviorNetwork::new(controller),
                heading_map: HeadingMap::for_limits(&params.limits),
            },
            teacher,
            rule,
            dt: params.dt,
            takeover: None,
            budget_s,
            spent_s: 0.0,
            takeovers: 0,
            learner_steps: 0,
            fallback_steps: 0,
        }
    }

    /// Whether the teacher drives now.
    pub fn taking_over(&self) -> bool {
        self.takeover.is_some()
    }
}

impl TeacherCorrector<'_> {
    /// Whether a whole step of takeover is left: the budget counts down in `dt` steps, and
    /// their float sum can stop a hair above zero (60 s once gave 601 steps of 0.1 s).
    fn can_spend(&self) -> bool {
        self.budget_s >= self.dt - 1e-9
    }
}

impl Pilot for TeacherCorrector<'_> {
    fn decide(&mut self, percept: &Percept, state: &RobotState) -> Decision {
        // Both decide every step, so that each keeps its own state (the network's node and
        // hysteresis, the teacher's lag and line) whoever drives.
        let learner = self.learner.decide(percept, state);
        let teacher: Command = self.teacher.command(&state.pose);
        let watch = self.teacher.watch(&state.pose);
        let t = state.time;
        let mut events = learner.events;
        match &mut self.takeover {
            None => {
                if self.can_spend() && self.rule.takes_over(&watch, state.stalled) {
                    self.takeover = Some((t, None));
                    self.takeovers += 1;
                    events.push(takeover_on(t, "teacher"));
                }
            }
            Some((since, settled)) => {
                *settled = if self.rule.back_on_line(&watch) {
                    settled.or(Some(t))
                } else {
                    None
                };
                let settle = self.rule.settle_s - 1e-9;
                let handed_back = settled.is_some_and(|s| t - s >= settle) && t - *since >= settle;
                if handed_back || !self.can_spend() {
                    self.takeover = None;
                    events.push(takeover_off(t));
                }
            }
        }
        if self.takeover.is_some() {
            self.budget_s -= self.dt;
            self.spent_s += self.dt;
            Decision {
                command: teacher,
                used_fallback: false,
                events,
            }
        } else {
            self.learner_steps += 1;
            self.fallback_steps += usize::from(learner.used_fallback);
            Decision {
                command: learner.command,
                used_fallback: learner.used_fallback,
                events,
            }
        }
    }
}

/// A person's pilot: what they command, and whether they give any input now (a key held, a
/// stick moved).
pub trait PersonPilot: Pilot {
    /// Whether the person gives input now (asked after they decided the step).
    fn input(&self) -> bool;
}

/// The learned controller driving and a person taking over by their input under `takeover`.
/// Both decide every step, so that each keeps its state (the network's node and hysteresis,
/// the person's ramps) whoever drives; the takeover events come with the step that switches.
pub struct PersonCorrector<'a, P> {
    /// The learned controller.
    pub learner: &'a mut NetworkPilot,
    /// The person.
    pub person: &'a mut P,
    /// Who drives.
    pub takeover: &'a mut Takeover,
}

impl<P: PersonPilot> Pilot for PersonCorrector<'_, P> {
    fn decide(&mut self, percept: &Percept, state: &RobotState) -> Decision {
        let person = self.person.decide(percept, state);
        let learner = self.learner.decide(percept, state);
        let mut events = learner.events;
        events.extend(self.takeover.update(state.time, self.person.input()));
        if self.takeover.taken_over() {
            Decision {
                command: person.command,
                used_fallback: false,
                events,
            }
        } else {
            Decision { events, ..learner }
        }
    }
}

/// One round's corrections.
#[derive(Debug, Clone)]
pub struct Correction {
    /// A correction trace per run with a takeover: what the learner reads.
    pub traces: Vec<trace::Demonstration>,
    /// The same as trace files (MCAP, uncompressed), as recorded.
    pub files: Vec<Vec<u8>>,
    /// Simulated seconds the teacher drove.
    pub takeover_s: f64,
    /// Takeovers begun.
    pub takeovers: usize,
    /// Share of the learner's steps on a neighbouring BAC's weights.
    pub fallback_share: f64,
}

/// The seed of correction start set `set`: a stream of its own (not the judge's).
fn correction_seed(config: &SweepConfig, set: usize) -> u64 {
    const CORRECTION_STREAM: u64 = 0xC022_EC71_0000_0000;
    config.eval_seed ^ CORRECTION_STREAM ^ (set as u64 + 1)
}

/// The correction start set that [`teach`] drives every round's candidate from: one set
/// for all rounds, so that candidates are compared on the same starts, not on start luck.
pub const TEACHING_STARTS: usize = 1;

/// Runs `controller` from `config.starts` random route starts of `demo`'s route (start set
/// `set`: the same set gives the same starts), the teacher taking over under `teach.rule`
/// until `teach.budget_s` is spent; records the takeovers.
pub fn correct(
    scene: &Scene,
    demo: &RecordedDemo,
    controller: &Controller,
    config: &SweepConfig,
    teach: &TeachConfig,
    set: usize,
) -> Result<Correction, SweepError> {
    teach.check()?;
    let params = RobotParams::default();
    let teacher_config =
        TeacherConfig::new(demo.style, demo.sense, Imperfections::default(), &params);
    let mut sim = Simulator::new(scene.geometry, params.clone());
    let seed = correction_seed(config, set);
    let starts = starts_on(&demo.route, seed, config.starts, &sim)?;
    let mut correction = Correction {
        traces: Vec::new(),
        files: Vec::new(),
        takeover_s: 0.0,
        takeovers: 0,
        fallback_share: 0.0,
    };
    let (mut learner_steps, mut fallback_steps) = (0, 0);
    for (run, &start) in starts.iter().enumerate() {
        let budget = teach.budget_s - correction.takeover_s;
        if budget <= 0.0 {
            break;
        }
        let stream = seed.wrapping_add(run as u64);
        let (mut rng, teacher_rng) = crate::sweep::demonstration_streams(stream);
        let teacher = Teacher::new(
            scene.geometry,
            scene.annotations,
            &teacher_config,
            teacher_rng,
        )?;
        let mut corrector =
            TeacherCorrector::new(controller.clone(), teacher, teach.rule, &params, budget);
        let mut recorder = crate::sweep::recorder_from(scene, &params, start)?;
        let mut lead_in = LeadIn::new(LEAD_IN_S, params.dt);
        let mut recording = false;
        let mut recorded = 0;
        crate::run_episode(
            &mut sim,
            &mut corrector,
            start,
            config.run_duration_s,
            Some(scene.annotations),
            &mut rng,
            |step| -> Result<(), trace::RecordError> {
                let events = &step.decision.events;
                let switch = |on| events.iter().any(|e| takeover_switch(e) == Some(on));
                if !recording && switch(true) {
                    recording = true;
                    for s in lead_in.take() {
                        recorder.record(&s.record())?;
                        recorded += 1;
                    }
                }
                if recording {
                    // The hand-back step too: its event ends the takeover in the trace.
                    recorder.record(&StepRecord::from(step))?;
                    recorded += 1;
                    recording = !switch(false);
                } else {
                    lead_in.push(&StepRecord::from(step));
                }
                Ok(())
            },
        )?;
        correction.takeover_s += corrector.spent_s;
        correction.takeovers += corrector.takeovers;
        learner_steps += corrector.learner_steps;
        fallback_steps += corrector.fallback_steps;
        if recorded > 0 {
            let file = recorder.finish()?;
            let name = format!("{} correction", demo.name);
            correction
                .traces
                .push(read_back(&name, &file)?.demonstration());
            correction.files.push(file);
        }
    }
    correction.fallback_share = if learner_steps == 0 {
        0.0
    } else {
        fallback_steps as f64 / learner_steps as f64
    };
    Ok(correction)
}

/// The controller kept after a number of rounds, judged, and what the round's candidate
/// cost the teacher.
#[derive(Debug, Clone, Serialize)]
pub struct Round {
    /// Rounds of correction behind it (0: learned from the demonstration alone).
    pub round: usize,
    /// The round whose candidate is kept: the one the teacher took over least from so far.
    pub kept: usize,
    /// The kept controller's judged result.
    pub result: ControllerResult,
    /// Seconds the teacher drove when this round's candidate drove (its correction pass).
    pub takeover_s: f64,
    /// Takeovers in that pass.
    pub takeovers: usize,
    /// Share of the steps the candidate drove in that pass on a neighbour's weights.
    pub correction_fallback_share: f64,
    /// Whether the kept controller also succeeds in the transfer world, when it succeeded
    /// here and one was given ([`teach_jobs`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub transferred: Option<bool>,
}

impl Round {
    /// Judged runs that stalled (a stall is then their first failure).
    pub fn stalls(&self) -> usize {
        self.result
            .runs
            .iter()
            .filter(|r| r.reasons.first().is_some_and(|f| f == "stall"))
            .count()
    }
}

/// What teaching made: the judged controller of every round, the controller kept, and the
/// correction trace files it was learned from, in the order recorded.
#[derive(Debug, Clone)]
pub struct Taught {
    /// Round 0 (the demonstration alone), 1, … `rounds`.
    pub rounds: Vec<Round>,
    /// The controller kept after every round, in the same order.
    pub controllers: Vec<Controller>,
    /// The correction trace files the last kept controller was learned from, with the round
    /// that recorded each (from 1).
    pub corrections: Vec<(usize, Vec<u8>)>,
}

/// Learns the subset `bits` from `demo`; then, `teach.rounds` times, corrects the current
/// candidate and learns a new one from the demonstration and every correction so far.
///
/// Each candidate is measured by its own correction pass (the teacher's takeover seconds,
/// never the judge's verdict), every pass from the same starts ([`TEACHING_STARTS`], never
/// the judge's), and the one the teacher took over least from is kept: DAgger returns the
/// best of its policies, since aggregated corrections can make a small subset worse where
/// its weights cannot take the teacher's way. A tie keeps the newer: it learned from more
/// corrections, and when the budget caps two passes their seconds cannot tell them apart.
/// The last candidate gets a pass of its own to be measured. Every round's kept controller
/// is judged and told to `on_round`.
pub fn teach(
    scene: &Scene,
    demo: &RecordedDemo,
    bits: u8,
    config: &SweepConfig,
    teach: &TeachConfig,
    mut on_round: impl FnMut(&Round),
) -> Result<Taught, SweepError> {
    teach.check()?;
    let mut traces = vec![demo.recorded.clone()];
    let mut files = Vec::new();
    let mut rounds: Vec<Round> = Vec::with_capacity(teach.rounds + 1);
    let mut controllers = Vec::with_capacity(teach.rounds + 1);
    // The kept candidate: its round, controller, takeover seconds and files learned from.
    let mut kept: Option<(usize, Controller, f64, usize)> = None;
    for round in 0..=teach.rounds {
        let learned = learn_subset(demo, &traces, bits, config)?;
        let bacs: usize = learned.report.nodes.iter().map(|n| n.bacs.len()).sum();
        let correction = correct(
            scene,
            demo,
            &learned.controller,
            config,
            teach,
            TEACHING_STARTS,
        )?;
        let better = kept
            .as_ref()
            .is_none_or(|(_, _, cost, _)| correction.takeover_s <= *cost);
        let result = if better {
            kept = Some((
                round,
                learned.controller.clone(),
                correction.takeover_s,
                files.len(),
            ));
            judge_subset(scene, demo, &learned.controller, bacs, bits, config)?
        } else {
            rounds[rounds.len() - 1].result.clone()
        };
        let (kept_round, controller, _, _) = kept.as_ref().expect("set in the first round");
        let judged = Round {
            round,
            kept: *kept_round,
            result,
            takeover_s: correction.takeover_s,
            takeovers: correction.takeovers,
            correction_fallback_share: correction.fallback_share,
            transferred: None,
        };
        on_round(&judged);
        rounds.push(judged);
        controllers.push(controller.clone());
        if round < teach.rounds {
            traces.extend(correction.traces);
            files.extend(correction.files.into_iter().map(|f| (round + 1, f)));
        }
    }
    let learned_from = kept.map_or(0, |(_, _, _, n)| n);
    files.truncate(learned_from);
    Ok(Taught {
        rounds,
        controllers,
        corrections: files,
    })
}

/// Another world to judge taught controllers in: its scene and the demonstrations carried
/// there ([`crate::verdict::carried_to`], in the order of the teaching world's).
#[derive(Debug, Clone, Copy)]
pub struct TransferTo<'a> {
    /// The other world.
    pub scene: &'a Scene<'a>,
    /// The demonstrations with their routes and starts there.
    pub demos: &'a [RecordedDemo],
}

/// Teaches every job in parallel on rayon's pool (each from seeds of its own, so nothing
/// depends on the thread count), calling `tick` as each finishes; the rounds in job order.
/// With `transfer`, every round's controller that succeeded is judged there too.
pub fn teach_jobs(
    scene: &Scene,
    demos: &[RecordedDemo],
    jobs: &[Job],
    config: &SweepConfig,
    teach_config: &TeachConfig,
    transfer: Option<TransferTo>,
    tick: impl Fn() + Sync,
) -> Result<Vec<Vec<Round>>, SweepError> {
    jobs.par_iter()
        .map(|job| {
            let taught = teach(
                scene,
                &demos[job.demo],
                job.bits,
                config,
                teach_config,
                |_| {},
            )?;
            let mut rounds = taught.rounds;
            if let Some(to) = transfer {
                for (round, controller) in rounds.iter_mut().zip(&taught.controllers) {
                    if round.result.success {
                        let there = judge_subset(
                            to.scene,
                            &to.demos[job.demo],
                            controller,
                            round.result.bacs,
                            job.bits,
                            config,
                        )?;
                        round.transferred = Some(there.success);
                    }
                }
            }
            tick();
            Ok(rounds)
        })
        .collect()
}

/// Of the failed judged runs in `results`, the share whose first failure is a stall (NaN
/// when none failed).
pub fn stall_share<'a>(results: impl IntoIterator<Item = &'a ControllerResult>) -> f64 {
    let (mut failed, mut stalled) = (0usize, 0usize);
    for run in results.into_iter().flat_map(|r| &r.runs) {
        if let Some(first) = run.reasons.first() {
            failed += 1;
            stalled += usize::from(first == "stall");
        }
    }
    if failed == 0 {
        f64::NAN
    } else {
        stalled as f64 / failed as f64
    }
}

/// The file name of a teaching's `index`-th correction trace (from 1), recorded in round
/// `round`: `correction-r1-01.mcap`.
pub fn correction_file(round: usize, index: usize) -> String {
    format!("correction-r{round}-{index:02}.mcap")
}

/// Whether `name` is a correction trace's file name as [`correction_file`] makes them.
pub fn is_correction_file(name: &str) -> bool {
    name.strip_prefix("correction-r")
        .and_then(|rest| rest.strip_suffix(".mcap"))
        .and_then(|rest| rest.split_once('-'))
        .is_some_and(|(round, index)| {
            [round, index]
                .iter()
                .all(|n| !n.is_empty() && n.bytes().all(|b| b.is_ascii_digit()))
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_the_correction_file_names_teaching_makes_are_taken_for_its_traces() {
        assert_eq!(correction_file(1, 1), "correction-r1-01.mcap");
        for name in [correction_file(1, 1), correction_file(12, 103)] {
            assert!(is_correction_file(&name), "{name}");
        }
        for name in [
            "correction-r1-01.mcap.bak",
            "correction-rx-01.mcap",
            "correction-r1.mcap",
            "my-correction-r1-01.mcap",
            "correction-r-01.mcap",
            "demonstration.mcap",
        ] {
            assert!(!is_correction_file(name), "{name}");
        }
    }
}
