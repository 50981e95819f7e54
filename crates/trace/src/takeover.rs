//! Corrections: a person (or the scripted teacher) takes over from a learned controller and
//! hands back, and a trace marks it (`docs/trace-format.md`, `/bfuse/events`).
//!
//! [`takeover_on`] and [`takeover_off`] write the two events, [`takeover_switch`] reads one
//! back. [`Takeover`] is the rule a person's input follows, with time passed in: any input
//! takes over at once, and [`HAND_BACK_S`] without input hands back, so letting go of a key
//! for a moment does not. [`LeadIn`] keeps the last steps before a takeover, for a correction
//! trace that records only the takeovers and the controller's driving just before each (the
//! primitives' hysteresis needs it; the learner leaves it out).

use crate::StepRecord;
use robot::{Command, Pose};
use std::collections::VecDeque;

/// Seconds without input after which a person hands back to the controller.
pub const HAND_BACK_S: f64 = 1.0;

/// The event of `by` taking over at `time`, as JSON.
pub fn takeover_on(time: f64, by: &str) -> String {
    let by = serde_json::Value::from(by);
    format!("{{\"time\": {time}, \"takeover\": true, \"by\": {by}}}")
}

/// The event of handing back to the controller at `time`, as JSON.
pub fn takeover_off(time: f64) -> String {
    format!("{{\"time\": {time}, \"takeover\": false}}")
}

/// What an event says of takeovers: `Some(true)` taken over, `Some(false)` handed back,
/// `None` for any other event (or one that is not JSON).
pub fn takeover_switch(event: &str) -> Option<bool> {
    let value: serde_json::Value = serde_json::from_str(event).ok()?;
    value.get("takeover")?.as_bool()
}

/// Who drives while a person may take over from a controller: the person from the first
/// moment of input, the controller again once there has been none for the hand-back time.
#[derive(Debug, Clone)]
pub struct Takeover {
    by: String,
    hand_back_s: f64,
    /// While taken over: since when there has been no input, if so.
    taken: Option<Option<f64>>,
}

impl Takeover {
    /// The controller drives; `by` (e.g. `person`) takes over, and hands back after
    /// `hand_back_s` seconds without input.
    pub fn new(by: &str, hand_back_s: f64) -> Takeover {
        Takeover {
            by: by.to_string(),
            hand_back_s,
            taken: None,
        }
    }

    /// Whether the person drives.
    pub fn taken_over(&self) -> bool {
        self.taken.is_some()
    }

    /// The person's input at `time` (seconds): whether there is any. The event to record
    /// when who drives changes now.
    pub fn update(&mut self, time: f64, input: bool) -> Option<String> {
        match &mut self.taken {
            None if input => {
                self.taken = Some(None);
                Some(takeover_on(time, &self.by))
            }
            None => None,
            Some(idle) if input => {
                *idle = None;
                None
            }
            Some(idle) => {
                let since = *idle.get_or_insert(time);
                if time - since >= self.hand_back_s - 1e-9 {
                    self.taken = None;
                    Some(takeover_off(time))
                } else {
                    None
                }
            }
        }
    }

    /// Back to the controller without an event (a new run begins).
    pub fn reset(&mut self) {
        self.taken = None;
    }
}

/// A step kept: a [`StepRecord`] that owns its readings.
#[derive(Debug, Clone, PartialEq)]
pub struct OwnedStep {
    time: f64,
    laser: Vec<f64>,
    sonar: Vec<f64>,
    command: Command,
    pose: Pose,
    events: Vec<String>,
}

impl OwnedStep {
    /// A copy of `step`.
    pub fn of(step: &StepRecord) -> OwnedStep {
        OwnedStep {
            time: step.time,
            laser: step.laser.to_vec(),
            sonar: step.sonar.to_vec(),
            command: step.command,
            pose: step.pose,
            events: step.events.to_vec(),
        }
    }

    /// The step, to record.
    pub fn record(&self) -> StepRecord<'_> {
        StepRecord {
            time: self.time,
            laser: &self.laser,
            sonar: &self.sonar,
            command: self.command,
            pose: self.pose,
            events: &self.events,
        }
    }
}

/// The last steps before a takeover, at most a lead-in's worth.
#[derive(Debug, Clone)]
pub struct LeadIn {
    steps: VecDeque<OwnedStep>,
    capacity: usize,
}

impl LeadIn {
    /// Keeps the last `seconds` of steps of `dt` seconds each.
    pub fn new(seconds: f64, dt: f64) -> LeadIn {
        let capacity = (seconds / dt).round() as usize;
        LeadIn {
            steps: VecDeque::with_capacity(capacity + 1),
            capacity,
        }
    }

    /// Keeps `step`, forgetting the oldest beyond the lead-in.
    pub fn push(&mut self, step: &StepRecord) {
        if self.capacity == 0 {
            return;
        }
        if self.steps.len() == self.capacity {
            self.steps.pop_front();
        }
        self.steps.push_back(OwnedStep::of(step));
    }

    /// The steps kept, oldest first, forgetting them.
    pub fn take(&mut self) -> impl Iterator<Item = OwnedStep> + '_ {
        self.steps.drain(..)
    }

    /// Forgets every step (the run they led in to ended).
    pub fn clear(&mut self) {
        self.steps.clear();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn input_takes_over_at_once_and_a_second_without_it_hands_back() {
        let mut takeover = Takeover::new("person", HAND_BACK_S);
        assert_eq!(takeover.update(0.0, false), None);
        let on = takeover.update(0.1, true).expect("taken over");
        assert_eq!(takeover_switch(&on), Some(true));
        assert!(on.contains("\"by\": \"person\""), "{on}");
        // A short let-go does not hand back: input again restarts the wait.
        for k in 2..=8 {
            assert_eq!(takeover.update(k as f64 * 0.1, false), None);
        }
        assert_eq!(takeover.update(0.9, true), None);
        let mut handed_back = None;
        for k in 10..=30 {
            let t = k as f64 * 0.1;
            if let Some(off) = takeover.update(t, false) {
                handed_back = Some((t, off));
                break;
            }
            assert!(takeover.taken_over());
        }
        let (t, off) = handed_back.expect("handed back");
        assert!((t - 2.0).abs() < 1e-9, "handed back at {t}");
        assert_eq!(takeover_switch(&off), Some(false));
        assert!(!takeover.taken_over());
    }

    #[test]
    fn only_takeover_events_switch() {
        assert_eq!(takeover_switch(&takeover_on(1.5, "teacher")), Some(true));
        assert_eq!(takeover_switch(&takeover_off(2.5)), Some(false));
        assert_eq!(
            takeover_switch(r#"{"time": 20, "goal_met": true, "node": 0}"#),
            None
        );
        assert_eq!(takeover_switch("not json"), None);
    }

    #[test]
    fn the_lead_in_keeps_the_last_second() {
        let mut lead_in = LeadIn::new(1.0, 0.1);
        for k in 0..25 {
            let step = StepRecord {
                time: k as f64 * 0.1,
                laser: &[1.0],
                sonar: &[],
                command: Command::default(),
                pose: Pose::default(),
                events: &[],
            };
            lead_in.push(&step);
        }
        let times: Vec<f64> = lead_in.take().map(|s| s.record().time).collect();
        assert_eq!(times.len(), 10);
        assert!((times[0] - 1.5).abs() < 1e-9, "{times:?}");
        assert_eq!(lead_in.take().count(), 0);
    }
}
