//! The WebSocket messages, both ways, as JSON objects tagged by `type`.
//!
//! From the page: `drive` (analog axes; while the learned controller drives, any input takes
//! over), `record` (start / stop), `learn`, `learn_again` (the last demonstration plus its
//! corrections), `run`, `stop`, `world`, `reset`. To the page: `hello` (the worlds, the map
//! image with its exact world transform, the primitives' names), `state` (10 Hz: the robot,
//! every primitive's proposal, the weights in force and who drives), `recordings`,
//! `learned`, `error`. Every incoming message is checked before it is used:
//! at most [`MAX_MESSAGE_BYTES`], a known `type`, no unknown fields, numbers in range, names
//! from the lists the server sent; a bad one is answered with an `error` and ignored.

use serde::{Deserialize, Serialize};

/// The largest message the page may send, bytes.
pub const MAX_MESSAGE_BYTES: usize = 4096;

/// A message from the page.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum ClientMessage {
    /// The driver's axes: `forward` in [0, 1] (share of full speed), `turn` in [−1, 1]
    /// (share of the full turn rate, left positive).
    Drive {
        /// Forward axis.
        forward: f64,
        /// Turn axis.
        turn: f64,
    },
    /// Start (`on`) or stop recording a demonstration.
    Record {
        /// Whether to record.
        on: bool,
    },
    /// Learn a controller from one of this server's recordings.
    Learn {
        /// The recording's file name, as listed in `recordings`.
        file: String,
        /// Behavior types, e.g. `ROF,AOS,AO` (empty: all 8).
        types: String,
        /// `pf`, `ls` or `nm`.
        estimator: String,
    },
    /// Learn again from the demonstration learned last and every correction recorded since;
    /// the new controller drives on.
    LearnAgain {},
    /// Let the learned controller drive (the person takes over by driving).
    Run {},
    /// Stop the controller; the keyboard drives again.
    Stop {},
    /// Switch to another world (by its name in `hello`), back at its start.
    World {
        /// The world's name.
        name: String,
    },
    /// Back to the start pose of this world.
    Reset {},
}

/// Why a message from the page was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MessageError {
    /// Longer than [`MAX_MESSAGE_BYTES`].
    #[error("message of {0} bytes; at most {MAX_MESSAGE_BYTES}")]
    TooLong(usize),
    /// Not one of the messages, or a field missing, unknown or of the wrong type.
    #[error("bad message: {0}")]
    Malformed(String),
    /// A number out of its range.
    #[error("{field}: {value} is outside {range}")]
    OutOfRange {
        /// The field.
        field: &'static str,
        /// Its value.
        value: f64,
        /// The range allowed.
        range: &'static str,
    },
}

impl ClientMessage {
    /// Parses and checks one message.
    pub fn parse(text: &str) -> Result<ClientMessage, MessageError> {
        if text.len() > MAX_MESSAGE_BYTES {
            return Err(MessageError::TooLong(text.len()));
        }
        let message: ClientMessage =
            serde_json::from_str(text).map_err(|e| MessageError::Malformed(e.to_string()))?;
        if let ClientMessage::Drive { forward, turn } = message {
            if !(0.0..=1.0).contains(&forward) {
                return Err(MessageError::OutOfRange {
                    field: "forward",
                    value: forward,
                    range: "[0, 1]",
                });
            }
            if !(-1.0..=1.0).contains(&turn) {
                return Err(MessageError::OutOfRange {
                    field: "turn",
                    value: turn,
                    range: "[-1, 1]",
                });
            }
        }
        Ok(message)
    }
}

/// One primitive's proposal at this step.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PrimitiveView {
    /// Its name, e.g. `AOS_L`.
    pub name: &'static str,
    /// Whether its precondition holds.
    pub active: bool,
    /// Its unit vector, robot frame (x ahead, y left).
    pub vector: [f64; 2],
    /// The weight the learned controller gives it at this step; `None` while no controller
    /// runs, or when it is inactive or not among the controller's primitives.
    pub weight: Option<f64>,
}

/// A primitive as the page names it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PrimitiveName {
    /// Its name, e.g. `AOS_L`.
    pub name: &'static str,
    /// What it does: `attract open space, left`.
    pub description: String,
}

/// How the learned controller fused this step.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FusionView {
    /// The step's BAC over the controller's primitives: the active ones joined by `+`
    /// (`none` when none is active).
    pub bac: String,
    /// Where its weights came from: `own` (this BAC was learned), `fallback` (the nearest
    /// learned BAC's) or `untrained` (every weight 1).
    pub weights_from: &'static str,
    /// The learned BAC whose weights stand in, on a fallback.
    pub fallback_bac: Option<String>,
}

/// A message to the page.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum ServerMessage {
    /// Sent on connecting and on switching worlds.
    Hello {
        /// The worlds to choose from.
        worlds: Vec<String>,
        /// The current one.
        world: String,
        /// Its map image, a URL on this server: the map alone, one pixel per cell, top row
        /// (north) first, without axes or legend, so the page draws it at its true scale.
        map_url: String,
        /// The map's width and height, metres.
        size: [f64; 2],
        /// The lower-left corner of the map's lower-left cell, metres, and the map's yaw,
        /// radians (map_server's `origin`): image pixel (u, v) covers the cell whose corner
        /// is origin + R(yaw)·(u·resolution, size[1] − (v + 1)·resolution).
        origin: [f64; 3],
        /// Metres per cell (per image pixel).
        resolution: f64,
        /// The 14 primitives, in the order of every state's `primitives`.
        primitives: Vec<PrimitiveName>,
    },
    /// The robot and what its behaviors see, ten times a second.
    State {
        /// Simulated time, seconds.
        time: f64,
        /// Pose: x, y (metres), heading (radians).
        pose: [f64; 3],
        /// Laser hit points (every few beams), world metres.
        rays: Vec<[f64; 2]>,
        /// Every primitive's proposal.
        primitives: Vec<PrimitiveView>,
        /// The fused heading's unit vector, robot frame: the demonstrated one while a person
        /// drives (the command turned back into a heading), the controller's while it drives.
        fused: [f64; 2],
        /// The BAC over all 14 primitives, one character per primitive ('1' = active).
        bac: String,
        /// How the learned controller fused this step; `None` while a person drives alone.
        fusion: Option<FusionView>,
        /// `teleop` or `controller`: what the session runs.
        mode: &'static str,
        /// Who drives now: `person` or `controller` (in `controller` mode the person drives
        /// while taking over).
        driving: &'static str,
        /// The driver's axes in force (forward, turn), as last received.
        axes: [f64; 2],
        /// Whether a recording is running, and its steps so far.
        recording: Option<u64>,
        /// Whether a correction trace is being recorded, and its steps so far.
        correction: Option<u64>,
        /// Whether the last move was refused.
        stalled: bool,
    },
    /// The recordings this server holds, newest last.
    Recordings {
        /// File names.
        files: Vec<String>,
    },
    /// A controller was learned.
    Learned {
        /// From which recording.
        file: String,
        /// The controller's file name.
        controller: String,
        /// A line per BAC: steps, median heading error.
        summary: Vec<String>,
        /// A line per trace learned from (the demonstration, then each correction): the
        /// steps it gave.
        traces: Vec<String>,
    },
    /// Something the page asked for could not be done (or the message was bad).
    Error {
        /// One line saying what and why.
        message: String,
    },
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// The fuzz target's property in the normal run: any text is refused or accepted in
        /// range, never a panic.
        #[test]
        fn any_text_is_refused_or_accepted_in_range(text in any::<String>(), forward in -2.0..2.0f64, turn in -2.0..2.0f64) {
            let _ = ClientMessage::parse(&text);
            let drive = format!(r#"{{"type":"drive","forward":{forward},"turn":{turn}}}"#);
            match ClientMessage::parse(&drive) {
                Ok(ClientMessage::Drive { forward: f, turn: t }) => {
                    prop_assert!((0.0..=1.0).contains(&f) && (-1.0..=1.0).contains(&t));
                }
                Ok(other) => prop_assert!(false, "{other:?}"),
                Err(_) => prop_assert!(!(0.0..=1.0).contains(&forward) || !(-1.0..=1.0).contains(&turn)),
            }
        }

        /// Every message without fields parses to itself, and to nothing with a field added.
        #[test]
        fn messages_without_fields_parse_only_bare(
            kind in prop::sample::select(vec!["run", "stop", "reset", "learn_again"]),
            field in prop::option::of("[a-z]{1,8}"),
        ) {
            let text = match &field {
                None => format!(r#"{{"type":"{kind}"}}"#),
                Some(f) => format!(r#"{{"type":"{kind}","{f}":1}}"#),
            };
            let parsed = ClientMessage::parse(&text);
            match field {
                Some(_) => prop_assert!(parsed.is_err(), "{text}: {parsed:?}"),
                None => {
                    let expected = match kind {
                        "run" => ClientMessage::Run {},
                        "stop" => ClientMessage::Stop {},
                        "reset" => ClientMessage::Reset {},
                        _ => ClientMessage::LearnAgain {},
                    };
                    prop_assert_eq!(parsed, Ok(expected));
                }
            }
        }
    }

    #[test]
    fn good_messages_parse() {
        assert_eq!(
            ClientMessage::parse(r#"{"type":"drive","forward":0.5,"turn":-0.25}"#),
            Ok(ClientMessage::Drive {
                forward: 0.5,
                turn: -0.25
            })
        );
        assert_eq!(
            ClientMessage::parse(r#"{"type":"run"}"#),
            Ok(ClientMessage::Run {})
        );
        assert_eq!(
            ClientMessage::parse(r#"{"type":"learn_again"}"#),
            Ok(ClientMessage::LearnAgain {})
        );
    }

    #[test]
    fn bad_messages_are_refused_with_a_reason() {
        let long = format!(r#"{{"type":"world","name":"{}"}}"#, "x".repeat(5000));
        for (text, expect) in [
            ("not json", "bad message"),
            (r#"{"type":"fly"}"#, "bad message"),
            (r#"{"type":"drive","forward":0.5}"#, "bad message"),
            (r#"{"type":"run","extra":1}"#, "bad message"),
            (r#"{"type":"learn_again","file":"x"}"#, "bad message"),
            (r#"{"type":"drive","forward":2,"turn":0}"#, "forward"),
            (r#"{"type":"drive","forward":0.1,"turn":-7}"#, "turn"),
            (long.as_str(), "at most 4096"),
        ] {
            let err = ClientMessage::parse(text).unwrap_err().to_string();
            assert!(err.contains(expect), "{text}: {err}");
        }
    }
}
