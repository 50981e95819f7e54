//! Reading a `bfuse-controller/1` file, with errors that name their place.
//!
//! The bytes are first read into a small JSON tree that keeps every key of an object in
//! file order (serde_json's own map would silently keep only the last of repeated keys),
//! then walked with a path at hand. serde_json limits nesting depth, so no input can exhaust
//! the stack.

use super::{CONTROLLER_FORMAT, Controller, ControllerError, ControllerErrorKind};
use crate::bac::Bac;
use crate::evaluator::PrimitiveConfig;
use crate::fusion::{DEFAULT_MIN_STEPS, FusionPrimitive, WeightsError};
use crate::goal::{
    FRONT_BLOCKED_DISTANCE, FRONT_HALF_WIDTH_DEG, Goal, OPENING_HALF_WIDTH_DEG, OPENING_RANGE,
};
use crate::primitive::{Primitive, PrimitiveSet, Side};
use serde::de::{Deserialize, Deserializer, MapAccess, SeqAccess, Visitor};
use std::collections::HashSet;
use std::fmt;

/// The goal kinds a file may name.
pub(super) const GOAL_KINDS: &str = "opening_left, opening_right, front_blocked, corridor_end, junction_in_sight, junction_out_of_sight, region, time";

const TOP_KEYS: &[&str] = &[
    "format",
    "description",
    "primitives",
    "dmax_m",
    "hysteresis_m",
    "min_steps",
    "nodes",
    "cycle",
];
const NODE_KEYS: &[&str] = &["goal", "bacs"];
const BAC_KEYS: &[&str] = &["weights", "steps"];
const OPENING_KEYS: &[&str] = &["kind", "range_m", "half_width_deg"];
const FRONT_BLOCKED_KEYS: &[&str] = &["kind", "distance_m", "half_width_deg"];
const JUNCTION_KEYS: &[&str] = &["kind", "range_m", "half_width_deg", "distance_m"];
const REGION_KEYS: &[&str] = &["kind", "x_m", "y_m", "radius_m"];
const TIME_KEYS: &[&str] = &["kind", "seconds"];

/// A JSON syntax error, placed by line and column.
fn syntax(e: serde_json::Error) -> ControllerError {
    let message = e.to_string();
    let suffix = format!(" at line {} column {}", e.line(), e.column());
    let message = message
        .strip_suffix(&suffix)
        .unwrap_or(&message)
        .to_string();
    // serde_json counts columns from 1 but says 0 for an error right after a newline (at
    // the end of the input): that is the first column of the line.
    ControllerError::new(
        format!("line {}, column {}", e.line(), e.column().max(1)),
        ControllerErrorKind::Syntax(message),
    )
}

/// Reads one goal object as a node's `goal` is written (goal events in traces carry one).
pub fn parse_goal(bytes: &[u8]) -> Result<Goal, ControllerError> {
    let root: Json = serde_json::from_slice(bytes).map_err(syntax)?;
    let goal = goal(&root, &Place::root().field("goal"))?;
    goal.check().map_err(|invalid| {
        ControllerError::new(
            format!("goal.{}", invalid.field),
            ControllerErrorKind::Goal(invalid),
        )
    })?;
    Ok(goal)
}

/// Reads a controller file (see `docs/controller-format.md`).
pub fn parse_controller(bytes: &[u8]) -> Result<Controller, ControllerError> {
    let root: Json = serde_json::from_slice(bytes).map_err(syntax)?;
    // The format first: a file of another version (maybe with other keys) should say so
    // before anything else.
    if let Json::Object(entries) = &root
        && let Some((_, format)) = entries.iter().find(|(key, _)| key == "format")
    {
        let place = Place::root().field("format");
        let format = string(format, &place)?;
        if format != CONTROLLER_FORMAT {
            return Err(place.error(ControllerErrorKind::UnsupportedFormat {
                found: format.to_string(),
            }));
        }
    }
    let root_place = Place::root();
    let top = Fields::new(&root, &root_place, TOP_KEYS)?;
    top.required("format")?;
    let description = match top.get("description") {
        Some((value, place)) => Some(string(value, &place)?.to_string()),
        None => None,
    };
    let (list, place) = top.required("primitives")?;
    let primitives = primitive_list(list, &place)?;
    let defaults = PrimitiveConfig::default();
    let config = PrimitiveConfig {
        dmax: optional_number(&top, "dmax_m", defaults.dmax)?,
        hysteresis: optional_number(&top, "hysteresis_m", defaults.hysteresis)?,
    };
    let min_steps = match top.get("min_steps") {
        Some((value, place)) => count(value, &place)?,
        None => DEFAULT_MIN_STEPS,
    };
    let (list, place) = top.required("nodes")?;
    let nodes = array(list, &place)?
        .iter()
        .enumerate()
        .map(|(i, node)| fusion_primitive(node, &place.item(i), primitives, min_steps))
        .collect::<Result<Vec<_>, _>>()?;

    let cycle = match top.get("cycle") {
        Some((Json::Bool(cycle), _)) => *cycle,
        Some((value, place)) => return Err(place.wrong_type("true or false", value)),
        None => false,
    };
    let controller = Controller::new(config, nodes)?.with_cycle(cycle);
    Ok(match description {
        Some(text) => controller.with_description(text),
        None => controller,
    })
}

fn primitive_list(value: &Json, place: &Place) -> Result<PrimitiveSet, ControllerError> {
    let mut set = PrimitiveSet::EMPTY;
    for (i, item) in array(value, place)?.iter().enumerate() {
        let place = place.item(i);
        let primitive: Primitive = string(item, &place)?
            .parse()
            .map_err(|e| place.error(ControllerErrorKind::UnknownPrimitive(e)))?;
        if set.contains(primitive) {
            return Err(place.error(ControllerErrorKind::RepeatedPrimitive(primitive)));
        }
        set.insert(primitive);
    }
    if set.is_empty() {
        return Err(place.error(ControllerErrorKind::NoPrimitives));
    }
    Ok(set)
}

fn fusion_primitive(
    value: &Json,
    place: &Place,
    primitives: PrimitiveSet,
    min_steps: u64,
) -> Result<FusionPrimitive, ControllerError> {
    let node = Fields::new(value, place, NODE_KEYS)?;
    let goal = match node.get("goal") {
        Some((Json::Null, _)) | None => None,
        Some((value, place)) => Some(goal(value, &place)?),
    };
    let mut fp = FusionPrimitive::new(primitives, min_steps).with_goal(goal);
    let (bacs, bacs_place) = node.required("bacs")?;
    let Json::Object(entries) = bacs else {
        return Err(bacs_place.wrong_type("an object", bacs));
    };
    let mut seen = HashSet::new();
    for (key, entry) in entries {
        let place = bacs_place.key(key);
        if !seen.insert(key.as_str()) {
            return Err(place.error(ControllerErrorKind::DuplicateKey));
        }
        let bac = Bac::parse_key(key).map_err(|e| place.error(ControllerErrorKind::BacKey(e)))?;
        let fields = Fields::new(entry, &place, BAC_KEYS)?;
        let (list, weights_place) = fields.required("weights")?;
        let weights = array(list, &weights_place)?
            .iter()
            .enumerate()
            .map(|(i, w)| match w {
                Json::Number { value, .. } => Ok(*value),
                Json::Null => Err(weights_place.item(i).error(ControllerErrorKind::NotANumber)),
                other => Err(weights_place.item(i).wrong_type("a number", other)),
            })
            .collect::<Result<Vec<_>, _>>()?;
        let steps = match fields.get("steps") {
            Some((value, place)) => Some(count(value, &place)?),
            None => None,
        };
        fp.insert(bac, weights, steps).map_err(|e| {
            let at = match &e {
                WeightsError::WrongCount { .. } => weights_place.clone(),
                e => match e.weight_index() {
                    Some(i) => weights_place.item(i),
                    None => place.clone(),
                },
            };
            at.error(ControllerErrorKind::Weights(e))
        })?;
    }
    Ok(fp)
}

fn goal(value: &Json, place: &Place) -> Result<Goal, ControllerError> {
    let Json::Object(entries) = value else {
        return Err(place.wrong_type("an object or null", value));
    };
    let kind = match entries.iter().find(|(k, _)| k == "kind") {
        Some((_, kind)) => string(kind, &place.field("kind"))?,
        None => return Err(place.field("kind").error(ControllerErrorKind::Missing)),
    };
    let keys = match kind {
        "opening_left" | "opening_right" | "corridor_end" => OPENING_KEYS,
        "front_blocked" => FRONT_BLOCKED_KEYS,
        "junction_in_sight" | "junction_out_of_sight" => JUNCTION_KEYS,
        "region" => REGION_KEYS,
        "time" => TIME_KEYS,
        other => {
            return Err(place.field("kind").error(ControllerErrorKind::UnknownGoal {
                found: other.to_string(),
            }));
        }
    };
    let fields = Fields::new(value, place, keys)?;
    let number = |key, default| optional_number(&fields, key, default);
    let required = |key| {
        let (value, place) = fields.required(key)?;
        number_value(value, &place)
    };
    Ok(match kind {
        "opening_left" | "opening_right" => Goal::Opening {
            side: if kind == "opening_left" {
                Side::Left
            } else {
                Side::Right
            },
            range: number("range_m", OPENING_RANGE)?,
            half_width_deg: number("half_width_deg", OPENING_HALF_WIDTH_DEG)?,
        },
        "corridor_end" => Goal::CorridorEnd {
            range: number("range_m", OPENING_RANGE)?,
            half_width_deg: number("half_width_deg", OPENING_HALF_WIDTH_DEG)?,
        },
        "front_blocked" => Goal::FrontBlocked {
            distance: number("distance_m", FRONT_BLOCKED_DISTANCE)?,
            half_width_deg: number("half_width_deg", FRONT_HALF_WIDTH_DEG)?,
        },
        "junction_in_sight" | "junction_out_of_sight" => Goal::Junction {
            in_sight: kind == "junction_in_sight",
            range: number("range_m", OPENING_RANGE)?,
            half_width_deg: number("half_width_deg", OPENING_HALF_WIDTH_DEG)?,
            distance: number("distance_m", FRONT_BLOCKED_DISTANCE)?,
        },
        "region" => Goal::RegionReached {
            x: required("x_m")?,
            y: required("y_m")?,
            radius: required("radius_m")?,
        },
        _ => Goal::TimeElapsed {
            seconds: required("seconds")?,
        },
    })
}

fn optional_number(fields: &Fields<'_>, key: &str, default: f64) -> Result<f64, ControllerError> {
    match fields.get(key) {
        Some((value, place)) => number_value(value, &place),
        None => Ok(default),
    }
}

fn number_value(value: &Json, place: &Place) -> Result<f64, ControllerError> {
    match value {
        Json::Number { value, .. } => Ok(*value),
        other => Err(place.wrong_type("a number", other)),
    }
}

/// Every integer up to this is exact as an `f64` (2^53).
const EXACT_INTEGERS: f64 = 9_007_199_254_740_992.0;

/// A non-negative integer (an integral number such as `10.0` is accepted too).
fn count(value: &Json, place: &Place) -> Result<u64, ControllerError> {
    const REQUIREMENT: &str = "a non-negative integer";
    match *value {
        Json::Number {
            unsigned: Some(n), ..
        } => Ok(n),
        Json::Number { value, .. }
            if value >= 0.0 && value.fract() == 0.0 && value <= EXACT_INTEGERS =>
        {
            Ok(value as u64)
        }
        Json::Number { value, .. } => Err(place.error(ControllerErrorKind::OutOfRange {
            value,
            requirement: REQUIREMENT,
        })),
        ref other => Err(place.wrong_type(REQUIREMENT, other)),
    }
}

fn string<'a>(value: &'a Json, place: &Place) -> Result<&'a str, ControllerError> {
    match value {
        Json::String(s) => Ok(s),
        other => Err(place.wrong_type("a string", other)),
    }
}

fn array<'a>(value: &'a Json, place: &Place) -> Result<&'a [Json], ControllerError> {
    match value {
        Json::Array(items) => Ok(items),
        other => Err(place.wrong_type("an array", other)),
    }
}

/// A path into the file, printed like `nodes[0].bacs["ROF+AO_L"].weights[1]`.
#[derive(Debug, Clone)]
struct Place(String);

impl Place {
    fn root() -> Place {
        Place(String::new())
    }

    fn field(&self, key: &str) -> Place {
        if self.0.is_empty() {
            Place(key.to_string())
        } else {
            Place(format!("{}.{key}", self.0))
        }
    }

    fn item(&self, index: usize) -> Place {
        Place(format!("{}[{index}]", self.0))
    }

    fn key(&self, key: &str) -> Place {
        // JSON-quoted, so odd keys (quotes, control characters) print unambiguously.
        let quoted = serde_json::to_string(key).unwrap_or_else(|_| format!("{key:?}"));
        Place(format!("{}[{quoted}]", self.0))
    }

    fn error(&self, kind: ControllerErrorKind) -> ControllerError {
        let place = if self.0.is_empty() {
            "top level"
        } else {
            &self.0
        };
        ControllerError::new(place, kind)
    }

    fn wrong_type(&self, expected: &'static str, found: &Json) -> ControllerError {
        self.error(ControllerErrorKind::WrongType {
            expected,
            found: found.type_name(),
        })
    }
}

/// The keys of a JSON object that must hold only `valid` keys, each at most once.
struct Fields<'a> {
    place: &'a Place,
    entries: &'a [(String, Json)],
}

impl<'a> Fields<'a> {
    fn new(
        value: &'a Json,
        place: &'a Place,
        valid: &[&str],
    ) -> Result<Fields<'a>, ControllerError> {
        let Json::Object(entries) = value else {
            return Err(place.wrong_type("an object", value));
        };
        let mut seen = HashSet::new();
        for (key, _) in entries {
            if !valid.contains(&key.as_str()) {
                return Err(place.field(key).error(ControllerErrorKind::UnknownKey {
                    valid: valid.join(", "),
                }));
            }
            if !seen.insert(key.as_str()) {
                return Err(place.field(key).error(ControllerErrorKind::DuplicateKey));
            }
        }
        Ok(Fields { place, entries })
    }

    fn get(&self, key: &str) -> Option<(&'a Json, Place)> {
        self.entries
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, value)| (value, self.place.field(key)))
    }

    fn required(&self, key: &str) -> Result<(&'a Json, Place), ControllerError> {
        self.get(key)
            .ok_or_else(|| self.place.field(key).error(ControllerErrorKind::Missing))
    }
}

/// A JSON value that keeps repeated keys and their order.
#[derive(Debug)]
enum Json {
    Null,
    Bool(bool),
    Number {
        value: f64,
        /// The value when the file wrote a non-negative integer.
        unsigned: Option<u64>,
    },
    String(String),
    Array(Vec<Json>),
    Object(Vec<(String, Json)>),
}

impl Json {
    fn type_name(&self) -> &'static str {
        match self {
            Json::Null => "null",
            Json::Bool(_) => "a boolean",
            Json::Number { .. } => "a number",
            Json::String(_) => "a string",
            Json::Array(_) => "an array",
            Json::Object(_) => "an object",
        }
    }
}

impl<'de> Deserialize<'de> for Json {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Json, D::Error> {
        deserializer.deserialize_any(JsonVisitor)
    }
}

struct JsonVisitor;

impl<'de> Visitor<'de> for JsonVisitor {
    type Value = Json;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("a JSON value")
    }

    fn visit_unit<E>(self) -> Result<Json, E> {
        Ok(Json::Null)
    }

    fn visit_bool<E>(self, value: bool) -> Result<Json, E> {
        Ok(Json::Bool(value))
    }

    fn visit_u64<E>(self, n: u64) -> Result<Json, E> {
        Ok(Json::Number {
            value: n as f64,
            unsigned: Some(n),
        })
    }

    fn visit_i64<E>(self, n: i64) -> Result<Json, E> {
        Ok(Json::Number {
            value: n as f64,
            unsigned: u64::try_from(n).ok(),
        })
    }

    fn visit_f64<E>(self, value: f64) -> Result<Json, E> {
        Ok(Json::Number {
            value,
            unsigned: None,
        })
    }

    fn visit_str<E>(self, s: &str) -> Result<Json, E> {
        Ok(Json::String(s.to_string()))
    }

    fn visit_string<E>(self, s: String) -> Result<Json, E> {
        Ok(Json::String(s))
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Json, A::Error> {
        let mut items = Vec::new();
        while let Some(item) = seq.next_element()? {
            items.push(item);
        }
        Ok(Json::Array(items))
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Json, A::Error> {
        let mut entries = Vec::new();
        while let Some(entry) = map.next_entry::<String, Json>()? {
            entries.push(entry);
        }
        Ok(Json::Object(entries))
    }
}
