//! One browser tab's robot: its simulator, who drives, its recording, its learned controller.
//!
//! A session is stepped by its connection's loop ([`Session::tick`], one 0.1 s step at
//! 10 Hz, the simulator's `dt`) and told what the page wants ([`Session::handle`]). Each
//! session records into files of its own name (`demo-<session>-<n>.mcap`), so several tabs
//! never mix their recordings; a session dropped mid-recording (the tab closed) finishes the
//! file, so it is closed and readable.
//!
//! While the learned controller drives, the person corrects it: any input (a key, the stick)
//! takes over, [`HAND_BACK_S`] without input hands back. Each run with takeovers is recorded
//! as a correction trace (`correction-<session>-<n>.mcap`): every takeover with
//! [`LEAD_IN_S`] of the controller's driving before it, marked by takeover events (`"by":
//! "person"`). "Learn again" learns from the demonstration learned last plus every
//! correction since, and the new controller drives on.

use crate::protocol::{ClientMessage, FusionView, PrimitiveName, PrimitiveView, ServerMessage};
use behaviors::{
    Bac, BehaviorNetwork, Controller, Evaluator, Primitive, PrimitiveConfig, PrimitiveSet,
    WeightsFrom,
};
use experiment::teach::{LEAD_IN_S, PersonCorrector, PersonPilot};
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use robot::{Command, HeadingMap, Percept, Pose};
use sim::{Decision, Pilot, Readings, RobotParams, RobotState, Simulator};
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use trace::takeover::{HAND_BACK_S, LeadIn, OwnedStep, Takeover, takeover_switch};
use trace::{Compression, Recorder, StepRecord, TraceHeader};
use world::{Geometry, OccupancyMap};

/// Laser beams sent to the page: every this many.
const RAY_STRIDE: usize = 4;

/// A world the server offers.
#[derive(Debug)]
pub struct World {
    /// Its name (`office`, or a map file's stem).
    pub name: String,
    /// The map.
    pub map: OccupancyMap,
    /// Its geometry.
    pub geometry: Geometry,
    /// Where sessions start in it.
    pub start: Pose,
    /// The map alone as a PNG, one pixel per cell, for the page to draw at its true scale.
    pub picture: Vec<u8>,
}

impl World {
    /// A world to offer: its map and geometry, a start (its first named start, else a random
    /// free pose drawn with seed 1) and its map image.
    pub fn new(world: world::World, geometry: Geometry) -> Result<World, sim::StartError> {
        let sim = Simulator::new(&geometry, RobotParams::default());
        let start = match world.annotations.as_ref().and_then(|a| a.starts.first()) {
            Some(named) => sim::Start::Named(named.name.clone()),
            None => sim::Start::Random(None),
        };
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
        let start = sim::resolve_start(
            &start,
            &geometry,
            world.annotations.as_ref(),
            |p| sim.collides(p),
            &mut rng,
        )?;
        let picture = draw::Picture::new(&world.map).map_png();
        Ok(World {
            name: world.name,
            map: world.map,
            geometry,
            start,
            picture,
        })
    }
}

/// Who drives.
enum Driver {
    /// The person at the page: axes → command.
    Person,
    /// The learned controller.
    Controller(Box<experiment::NetworkPilot>),
}

/// The person's axes as a pilot: the turn axis is a heading (± 90°) through the robot's
/// heading map, so a demonstration reads back as the heading the person meant; the forward
/// axis scales the speed.
struct Axes {
    forward: f64,
    turn: f64,
    heading_map: HeadingMap,
}

impl Pilot for Axes {
    fn decide(&mut self, _: &Percept, _: &RobotState) -> Decision {
        let command = self
            .heading_map
            .command(self.turn * std::f64::consts::FRAC_PI_2);
        Decision {
            command: Command {
                v: command.v * self.forward,
                omega: command.omega,
            },
            ..Decision::default()
        }
    }
}

impl PersonPilot for Axes {
    fn input(&self) -> bool {
        self.forward != 0.0 || self.turn != 0.0
    }
}

/// A recording being written.
struct Recording {
    recorder: Recorder<BufWriter<File>>,
    file: String,
}

impl Recording {
    /// Creates `dir/file` and writes a trace header for a run from `start`.
    fn create(
        dir: &Path,
        file: String,
        params: &RobotParams,
        map: &OccupancyMap,
        start: Pose,
    ) -> Result<Recording, String> {
        let path = dir.join(&file);
        // The folder is made by the first recording, not by starting the server.
        std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        let out = File::create(&path).map_err(|e| format!("{}: {e}", path.display()))?;
        let header = TraceHeader::simulated(params, Some(map), start, Compression::Zstd);
        let recorder = Recorder::new(BufWriter::new(out), &header)
            .map_err(|e| format!("{}: {e}", path.display()))?;
        Ok(Recording { recorder, file })
    }

    /// Writes the summary and closes the file: its name, or why it failed.
    fn finish(self) -> Result<String, String> {
        let file = self.file;
        self.recorder
            .finish()
            .map_err(|e| e.to_string())
            .and_then(|out| out.into_inner().map_err(|e| e.error().to_string()))
            .map(|_| file.clone())
            .map_err(|e| format!("{file}: {e}"))
    }
}

/// The person's corrections of the learned controller: the trace of this run's takeovers
/// (opened at the first), the lead-in kept for the next one, and the files recorded since a
/// demonstration was last learned from.
struct Corrections {
    lead_in: LeadIn,
    /// The correction trace of this run, once someone took over.
    current: Option<Recording>,
    /// Whether the steps now are a takeover's (recorded) or not (kept as lead-in).
    recording: bool,
    made: usize,
    since_learned: Vec<String>,
}

impl Corrections {
    /// Takes a step of the controller's run: kept as lead-in, or recorded while taken over
    /// (from the lead-in before the takeover to the hand-back step, whose event ends it).
    fn observe(
        &mut self,
        step: &StepRecord,
        dir: &Path,
        id: u64,
        params: &RobotParams,
        map: &OccupancyMap,
    ) -> Result<(), String> {
        let switch = |on| step.events.iter().any(|e| takeover_switch(e) == Some(on));
        if !self.recording && switch(true) {
            let lead_in: Vec<OwnedStep> = self.lead_in.take().collect();
            if self.current.is_none() {
                let start = lead_in.first().map_or(step.pose, |s| s.record().pose);
                let file = format!("correction-{id}-{}.mcap", self.made + 1);
                self.current = Some(Recording::create(dir, file, params, map, start)?);
                self.made += 1;
            }
            let recording = self.current.as_mut().expect("opened above");
            for s in &lead_in {
                recording
                    .recorder
                    .record(&s.record())
                    .map_err(|e| e.to_string())?;
            }
            self.recording = true;
        }
        match (&mut self.current, self.recording) {
            (Some(recording), true) => {
                recording.recorder.record(step).map_err(|e| e.to_string())?;
                self.recording = !switch(false);
            }
            _ => self.lead_in.push(step),
        }
        Ok(())
    }

    /// Ends this run's correction trace, if any: kept for learning again, or why it failed.
    fn finish(&mut self) -> Result<(), String> {
        self.lead_in.clear();
        self.recording = false;
        match self.current.take() {
            Some(recording) => {
                self.since_learned.push(recording.finish()?);
                Ok(())
            }
            None => Ok(()),
        }
    }

    /// Steps in the correction trace being written.
    fn steps(&self) -> Option<u64> {
        self.current.as_ref().map(|r| r.recorder.steps())
    }
}

/// What the controller was last learned with: the demonstration, the types and estimator.
#[derive(Debug, Clone)]
struct Lesson {
    file: String,
    types: String,
    estimator: String,
}

/// One tab's robot.
pub struct Session<'w> {
    worlds: &'w [World],
    world: usize,
    dir: PathBuf,
    id: u64,
    params: RobotParams,
    sim: Simulator<'w>,
    state: RobotState,
    readings: Readings,
    rng: Xoshiro256PlusPlus,
    evaluator: Evaluator,
    axes: Axes,
    driver: Driver,
    recording: Option<Recording>,
    recordings_made: usize,
    learned: Option<Controller>,
    lesson: Option<Lesson>,
    takeover: Takeover,
    corrections: Corrections,
}

fn problem(message: impl Into<String>) -> ServerMessage {
    ServerMessage::Error {
        message: message.into(),
    }
}

/// The replies to an action: its message if it has one, or the problem.
fn replies(outcome: Result<Option<ServerMessage>, String>) -> Vec<ServerMessage> {
    match outcome {
        Ok(message) => message.into_iter().collect(),
        Err(e) => vec![problem(e)],
    }
}

impl<'w> Session<'w> {
    /// A session in `worlds[0]`, recording into `dir`, numbered `id` (unique per server).
    pub fn new(worlds: &'w [World], dir: &Path, id: u64) -> Session<'w> {
        let params = RobotParams::default();
        let heading_map = HeadingMap::for_limits(&params.limits);
        let world = &worlds[0];
        Session {
            worlds,
            world: 0,
            dir: dir.to_path_buf(),
            id,
            sim: Simulator::new(&world.geometry, params.clone()),
            state: RobotState::at(world.start),
            readings: Readings::default(),
            rng: Xoshiro256PlusPlus::seed_from_u64(id),
            evaluator: Evaluator::new(PrimitiveConfig::default()),
            axes: Axes {
                forward: 0.0,
                turn: 0.0,
                heading_map,
            },
            driver: Driver::Person,
            recording: None,
            recordings_made: 0,
            learned: None,
            lesson: None,
            takeover: Takeover::new("person", HAND_BACK_S),
            corrections: Corrections {
                lead_in: LeadIn::new(LEAD_IN_S, params.dt),
                current: None,
                recording: false,
                made: 0,
                since_learned: Vec::new(),
            },
            params,
        }
    }

    /// What the page needs on connecting or after switching worlds.
    pub fn hello(&self) -> ServerMessage {
        let w = &self.worlds[self.world];
        let meta = &w.map.meta;
        ServerMessage::Hello {
            worlds: self.worlds.iter().map(|w| w.name.clone()).collect(),
            world: w.name.clone(),
            map_url: format!("/map/{}.png", self.world),
            size: [
                w.map.width as f64 * meta.resolution,
                w.map.height as f64 * meta.resolution,
            ],
            origin: meta.origin,
            resolution: meta.resolution,
            primitives: Primitive::ALL
                .iter()
                .map(|&p| PrimitiveName {
                    name: p.name(),
                    description: describe(p),
                })
                .collect(),
        }
    }

    /// This session's number.
    pub fn id(&self) -> u64 {
        self.id
    }

    /// The file being recorded into, if a recording runs.
    pub fn recording_file(&self) -> Option<&str> {
        self.recording.as_ref().map(|r| r.file.as_str())
    }

    /// The recordings in the folder, as a message for the page.
    pub fn recordings(&self) -> ServerMessage {
        ServerMessage::Recordings {
            files: self.recording_files(),
        }
    }

    /// The recordings in the folder, by name.
    fn recording_files(&self) -> Vec<String> {
        let mut files: Vec<String> = std::fs::read_dir(&self.dir)
            .into_iter()
            .flatten()
            .flatten()
            .filter_map(|e| e.file_name().into_string().ok())
            .filter(|n| n.ends_with(".mcap"))
            .collect();
        files.sort();
        files
    }

    /// Acts on a message from the page; returns the replies.
    pub fn handle(&mut self, message: ClientMessage) -> Vec<ServerMessage> {
        match message {
            ClientMessage::Drive { forward, turn } => {
                self.axes.forward = forward;
                self.axes.turn = turn;
                Vec::new()
            }
            ClientMessage::Record { on: true } if self.recording.is_some() => {
                vec![problem("already recording")]
            }
            ClientMessage::Record { on: true } => match self.start_recording() {
                Ok(()) => Vec::new(),
                Err(e) => vec![problem(e)],
            },
            ClientMessage::Record { on: false } => match self.finish_recording() {
                Some(Err(e)) => vec![problem(e)],
                _ => vec![self.recordings()],
            },
            ClientMessage::Learn {
                file,
                types,
                estimator,
            } => {
                let lesson = Lesson {
                    file,
                    types,
                    estimator,
                };
                replies(self.learn_lesson(lesson))
            }
            ClientMessage::LearnAgain {} => replies(self.learn_again()),
            ClientMessage::Run {} => match &self.learned {
                Some(c) => {
                    let finished = self.corrections.finish();
                    self.driver = Driver::Controller(Box::new(self.pilot(c.clone())));
                    // The person's last axes do not take over the new run.
                    self.axes.forward = 0.0;
                    self.axes.turn = 0.0;
                    self.reset();
                    replies(finished.map(|()| None))
                }
                None => vec![problem("nothing learned yet: record, then learn")],
            },
            ClientMessage::Stop {} => {
                self.driver = Driver::Person;
                let finished = self.corrections.finish();
                replies(finished.map(|()| None))
            }
            ClientMessage::World { name } => {
                match self.worlds.iter().position(|w| w.name == name) {
                    Some(i) => {
                        // A recording belongs to one world: finish it first.
                        let finished = self.finish_recording();
                        let corrected = self.corrections.finish();
                        self.world = i;
                        self.sim = Simulator::new(&self.worlds[i].geometry, self.params.clone());
                        self.driver = Driver::Person;
                        self.reset();
                        let mut replies = vec![self.hello()];
                        if let Some(Err(e)) = finished {
                            replies.push(problem(e));
                        }
                        if let Err(e) = corrected {
                            replies.push(problem(e));
                        }
                        replies
                    }
                    None => vec![problem(format!("world: no world named {name:?}"))],
                }
            }
            ClientMessage::Reset {} => {
                self.reset();
                Vec::new()
            }
        }
    }

    /// `controller` as the pilot it drives with.
    fn pilot(&self, controller: Controller) -> experiment::NetworkPilot {
        experiment::NetworkPilot {
            network: BehaviorNetwork::new(controller),
            heading_map: self.axes.heading_map,
        }
    }

    fn reset(&mut self) {
        self.state = RobotState::at(self.worlds[self.world].start);
        self.evaluator.reset();
        self.takeover.reset();
        if let Driver::Controller(pilot) = &mut self.driver {
            pilot.network.reset();
        }
    }

    fn start_recording(&mut self) -> Result<(), String> {
        let file = format!("demo-{}-{}.mcap", self.id, self.recordings_made + 1);
        let map = &self.worlds[self.world].map;
        let recording = Recording::create(&self.dir, file, &self.params, map, self.state.pose)?;
        self.recordings_made += 1;
        self.recording = Some(recording);
        Ok(())
    }

    /// Closes the recording, if one runs: the file's name, or why it failed.
    fn finish_recording(&mut self) -> Option<Result<String, String>> {
        Some(self.recording.take()?.finish())
    }

    /// Learns from a demonstration the page names; corrections of earlier controllers no
    /// longer count.
    fn learn_lesson(&mut self, lesson: Lesson) -> Result<Option<ServerMessage>, String> {
        // Only a listed recording: a name, never a path.
        if !self.recording_files().contains(&lesson.file) {
            return Err(format!("learn: no recording named {:?}", lesson.file));
        }
        let stem = lesson.file.trim_end_matches(".mcap");
        let controller = format!("{stem}-learned.json");
        let reply = self.learn(&lesson, std::slice::from_ref(&lesson.file), controller)?;
        self.corrections.finish()?;
        self.corrections.since_learned.clear();
        self.lesson = Some(lesson);
        Ok(Some(reply))
    }

    /// Learns again from the last demonstration and every correction since; the new
    /// controller drives on if the controller is driving.
    fn learn_again(&mut self) -> Result<Option<ServerMessage>, String> {
        let lesson = self
            .lesson
            .clone()
            .ok_or("learn again: nothing learned yet: record, then learn")?;
        self.corrections.finish()?;
        let corrections = &self.corrections.since_learned;
        if corrections.is_empty() {
            return Err(
                "learn again: no corrections yet: run the learned controller and take over where it errs"
                    .to_string(),
            );
        }
        let files: Vec<String> = std::iter::once(lesson.file.clone())
            .chain(corrections.iter().cloned())
            .collect();
        let stem = lesson.file.trim_end_matches(".mcap");
        let controller = format!("{stem}-corrected-{}.json", corrections.len());
        let reply = self.learn(&lesson, &files, controller)?;
        if let (Driver::Controller(pilot), Some(c)) = (&mut self.driver, &self.learned) {
            pilot.network = BehaviorNetwork::new(c.clone());
            self.takeover.reset();
        }
        Ok(Some(reply))
    }

    /// Learns from `files` (the demonstration first) as `lesson` says, writes the controller
    /// as `controller` and makes it the one to run.
    fn learn(
        &mut self,
        lesson: &Lesson,
        files: &[String],
        controller: String,
    ) -> Result<ServerMessage, String> {
        let (types, estimator) = (lesson.types.as_str(), lesson.estimator.as_str());
        let primitives = if types.trim().is_empty() {
            PrimitiveSet::ALL
        } else {
            PrimitiveSet::parse_types(types).map_err(|e| format!("types: {e}"))?
        };
        let estimator: Box<dyn learn::Estimator> = match estimator {
            "pf" => Box::new(learn::ParticleFilter::default()),
            "ls" => Box::new(learn::LeastSquares::default()),
            "nm" => Box::new(learn::NelderMead::default()),
            other => return Err(format!("estimator: expected pf, ls or nm, got {other:?}")),
        };
        let traces = files
            .iter()
            .map(|file| {
                let bytes =
                    std::fs::read(self.dir.join(file)).map_err(|e| format!("{file}: {e}"))?;
                let trace = trace::read_trace(&bytes, &trace::ReadOptions::default())
                    .map_err(|e| format!("{file}: {e}"))?;
                Ok(trace.demonstration())
            })
            .collect::<Result<Vec<_>, String>>()?;
        let config = learn::LearnConfig {
            data: learn::DataConfig {
                primitives,
                primitive_config: PrimitiveConfig::default(),
                heading_map: self.axes.heading_map,
                sensed_goals: false,
            },
            min_steps: 10,
            threads: 1,
        };
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
        let file = &files[0];
        let learned = learn::learn(&traces, &config, &*estimator, &mut rng)
            .map_err(|e| format!("{file}: {e}"))?;
        let out = self.dir.join(&controller);
        std::fs::write(&out, learned.controller.to_json())
            .map_err(|e| format!("{}: {e}", out.display()))?;
        let summary = learned
            .report
            .nodes
            .iter()
            .flat_map(|n| &n.bacs)
            .map(|b| {
                format!(
                    "{} steps, median error {:.1}°: {}",
                    b.steps, b.heading_error_median_deg, b.bac
                )
            })
            .collect();
        let traces = files
            .iter()
            .zip(&learned.report.traces)
            .map(|(file, t)| match t.lead_in_steps {
                0 => format!("{file}: {} steps learned from", t.steps),
                lead_in => format!(
                    "{file}: {} steps taken over learned from, {lead_in} steps of the controller's left out",
                    t.steps
                ),
            })
            .collect();
        self.learned = Some(learned.controller);
        Ok(ServerMessage::Learned {
            file: file.to_string(),
            controller,
            summary,
            traces,
        })
    }

    /// One simulated step; the state to show (and a problem, if a recording failed).
    pub fn tick(&mut self) -> Vec<ServerMessage> {
        let recording = &mut self.recording;
        let heading_map = self.axes.heading_map;
        let (written, corrected, fused, outputs) = match &mut self.driver {
            Driver::Person => {
                let evaluator = &mut self.evaluator;
                sim::step_pilot(
                    &mut self.sim,
                    &mut self.axes,
                    &mut self.state,
                    &mut self.readings,
                    &mut self.rng,
                    |step| {
                        let (written, fused) = observe(recording, heading_map, step);
                        (written, Ok(()), fused, *evaluator.evaluate(step.percept))
                    },
                )
            }
            Driver::Controller(pilot) => {
                let mut corrected = PersonCorrector {
                    learner: pilot.as_mut(),
                    person: &mut self.axes,
                    takeover: &mut self.takeover,
                };
                let corrections = &mut self.corrections;
                let (dir, id, params) = (&self.dir, self.id, &self.params);
                let map = &self.worlds[self.world].map;
                let (written, corrected, fused) = sim::step_pilot(
                    &mut self.sim,
                    &mut corrected,
                    &mut self.state,
                    &mut self.readings,
                    &mut self.rng,
                    |step| {
                        let corrected =
                            corrections.observe(&StepRecord::from(step), dir, id, params, map);
                        let (written, fused) = observe(recording, heading_map, step);
                        (written, corrected, fused)
                    },
                );
                (written, corrected, fused, *pilot.network.outputs())
            }
        };
        let mut replies = vec![self.state_view(&outputs, fused)];
        if let Err(e) = written {
            let file = self.recording.take().map(|r| r.file).unwrap_or_default();
            replies.push(problem(format!("{file}: recording stopped: {e}")));
        }
        if let Err(e) = corrected {
            // A correction that cannot be written is dropped; the next takeover starts anew.
            let file = self.corrections.current.take().map(|r| r.file);
            self.corrections.recording = false;
            replies.push(problem(format!(
                "{}: recording stopped: {e}",
                file.unwrap_or_default()
            )));
        }
        replies
    }

    fn state_view(&self, outputs: &behaviors::Outputs, fused: [f64; 2]) -> ServerMessage {
        let pose = self.state.pose;
        let angles = self.sim.laser_angles();
        let origin = pose.transform(self.params.laser.offset);
        let rays = self
            .readings
            .laser
            .iter()
            .zip(angles)
            .step_by(RAY_STRIDE)
            .map(|(r, a)| {
                let (s, c) = (pose.theta + a).sin_cos();
                [origin[0] + r * c, origin[1] + r * s]
            })
            .collect();
        let fused_with = match &self.driver {
            Driver::Controller(pilot) => pilot.network.last_weights(),
            Driver::Person => None,
        };
        let primitives = Primitive::ALL
            .iter()
            .map(|&p| PrimitiveView {
                name: p.name(),
                active: outputs.is_active(p),
                vector: outputs.vector(p),
                weight: fused_with
                    .filter(|(bac, _)| bac.active().contains(p))
                    .map(|(_, resolved)| resolved.weights[p.index()]),
            })
            .collect();
        let bac = Primitive::ALL
            .iter()
            .map(|&p| if outputs.is_active(p) { '1' } else { '0' })
            .collect();
        ServerMessage::State {
            time: self.state.time,
            pose: [pose.x, pose.y, pose.theta],
            rays,
            primitives,
            fused,
            bac,
            fusion: fused_with.map(|(bac, resolved)| fusion_view(bac, resolved.from)),
            mode: match self.driver {
                Driver::Person => "teleop",
                Driver::Controller(_) => "controller",
            },
            driving: match self.driver {
                Driver::Controller(_) if !self.takeover.taken_over() => "controller",
                _ => "person",
            },
            axes: [self.axes.forward, self.axes.turn],
            recording: self.recording.as_ref().map(|r| r.recorder.steps()),
            correction: self.corrections.steps(),
            stalled: self.state.stalled,
        }
    }
}

/// What the page calls a primitive: `attract open space, left`.
fn describe(p: Primitive) -> String {
    let side = match p.side() {
        Some(behaviors::Side::Left) => ", left",
        Some(behaviors::Side::Right) => ", right",
        None => "",
    };
    format!("{}{side}", p.kind().description())
}

/// The primitives of a BAC joined by `+`, or `none`.
fn bac_names(bac: Bac) -> String {
    let names: Vec<&str> = bac.active().iter().map(Primitive::name).collect();
    if names.is_empty() {
        "none".to_string()
    } else {
        names.join("+")
    }
}

/// How a step was fused, for the page.
fn fusion_view(bac: Bac, from: WeightsFrom) -> FusionView {
    let (weights_from, fallback_bac) = match from {
        WeightsFrom::Own => ("own", None),
        WeightsFrom::Neighbour(neighbour) => ("fallback", Some(bac_names(neighbour))),
        WeightsFrom::Untrained => ("untrained", None),
    };
    FusionView {
        bac: bac_names(bac),
        weights_from,
        fallback_bac,
    }
}

/// A step, seen by the session: recorded if a recording runs, and the heading the page shows —
/// the command turned back into the heading it stands for, for the person and the
/// controller alike.
fn observe(
    recording: &mut Option<Recording>,
    heading_map: HeadingMap,
    step: &sim::StepView,
) -> (Result<(), String>, [f64; 2]) {
    let heading = heading_map.heading_from_omega(step.decision.command.omega);
    (record(recording, step), [heading.cos(), heading.sin()])
}

/// Writes a step into the recording, if one runs.
fn record(recording: &mut Option<Recording>, step: &sim::StepView) -> Result<(), String> {
    match recording {
        Some(r) => r
            .recorder
            .record(&StepRecord::from(step))
            .map_err(|e| e.to_string()),
        None => Ok(()),
    }
}

impl Drop for Session<'_> {
    /// A tab closed mid-recording leaves a closed, readable file.
    fn drop(&mut self) {
        let _ = self.finish_recording();
        let _ = self.corrections.finish();
    }
}
