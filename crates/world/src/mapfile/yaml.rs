//! The map YAML: parsing with field-named errors, and writing.

use std::fmt;

use serde::Deserialize;
use serde::de::{self, IgnoredAny, MapAccess, SeqAccess, Visitor};

use super::{MapError, MapMeta, Mode};

/// The keys, each taken as whatever YAML holds so that a wrong type is reported by name.
#[derive(Deserialize)]
struct Keys {
    image: Option<Value>,
    resolution: Option<Value>,
    origin: Option<Value>,
    negate: Option<Value>,
    occupied_thresh: Option<Value>,
    free_thresh: Option<Value>,
    mode: Option<Value>,
}

/// A YAML value, as far as the map keys need one.
#[derive(Debug)]
enum Value {
    Bool(bool),
    Int(i128),
    Float(f64),
    Str(String),
    Seq(Vec<Value>),
    /// Null or a mapping: never valid here.
    Other(&'static str),
}

impl fmt::Display for Value {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Value::Bool(b) => write!(f, "{b}"),
            Value::Int(i) => write!(f, "{i}"),
            Value::Float(x) => write!(f, "{x:?}"),
            Value::Str(s) => write!(f, "{s:?}"),
            Value::Seq(items) => write!(f, "a sequence of {}", items.len()),
            Value::Other(what) => f.write_str(what),
        }
    }
}

impl<'de> Deserialize<'de> for Value {
    fn deserialize<D: de::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(ValueVisitor)
    }
}

struct ValueVisitor;

impl<'de> Visitor<'de> for ValueVisitor {
    type Value = Value;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("a YAML value")
    }
    fn visit_bool<E>(self, v: bool) -> Result<Value, E> {
        Ok(Value::Bool(v))
    }
    fn visit_i64<E>(self, v: i64) -> Result<Value, E> {
        Ok(Value::Int(v.into()))
    }
    fn visit_u64<E>(self, v: u64) -> Result<Value, E> {
        Ok(Value::Int(v.into()))
    }
    fn visit_i128<E>(self, v: i128) -> Result<Value, E> {
        Ok(Value::Int(v))
    }
    fn visit_u128<E>(self, v: u128) -> Result<Value, E> {
        Ok(i128::try_from(v).map_or(Value::Float(v as f64), Value::Int))
    }
    fn visit_f64<E>(self, v: f64) -> Result<Value, E> {
        Ok(Value::Float(v))
    }
    fn visit_str<E>(self, v: &str) -> Result<Value, E> {
        Ok(Value::Str(v.to_owned()))
    }
    fn visit_string<E>(self, v: String) -> Result<Value, E> {
        Ok(Value::Str(v))
    }
    fn visit_unit<E>(self) -> Result<Value, E> {
        Ok(Value::Other("null"))
    }
    fn visit_none<E>(self) -> Result<Value, E> {
        Ok(Value::Other("null"))
    }
    fn visit_some<D: de::Deserializer<'de>>(self, d: D) -> Result<Value, D::Error> {
        d.deserialize_any(self)
    }
    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Value, A::Error> {
        let mut items = Vec::new();
        while let Some(item) = seq.next_element()? {
            items.push(item);
        }
        Ok(Value::Seq(items))
    }
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Value, A::Error> {
        while map.next_entry::<IgnoredAny, IgnoredAny>()?.is_some() {}
        Ok(Value::Other("a mapping"))
    }
}

fn invalid(field: &'static str, reason: String) -> MapError {
    MapError::InvalidField { field, reason }
}

fn number(field: &'static str, v: &Value) -> Result<f64, MapError> {
    match v {
        Value::Int(i) => Ok(*i as f64),
        Value::Float(x) => Ok(*x),
        // yaml-cpp, which map_server uses, converts quoted numbers too.
        Value::Str(s) => s
            .trim()
            .parse()
            .map_err(|_| invalid(field, format!("expected a number, got {v}"))),
        _ => Err(invalid(field, format!("expected a number, got {v}"))),
    }
}

fn finite(field: &'static str, x: f64, what: &str) -> Result<f64, MapError> {
    if x.is_finite() {
        Ok(x)
    } else {
        Err(invalid(field, format!("{what}must be finite, got {x:?}")))
    }
}

fn probability(field: &'static str, v: &Value) -> Result<f64, MapError> {
    let x = number(field, v)?;
    if (0.0..=1.0).contains(&x) {
        Ok(x)
    } else {
        Err(invalid(
            field,
            format!("must be between 0 and 1, got {x:?}"),
        ))
    }
}

pub(super) fn parse(text: &str) -> Result<MapMeta, MapError> {
    let mut options = serde_saphyr::Options::default();
    options.with_snippet = false;
    // Non-finite numbers reach the checks below, which name the key.
    options.non_finite_float_policy = serde_saphyr::NonFiniteFloatPolicy::PassThrough;
    let keys: Keys =
        serde_saphyr::from_str_with_options(text, options).map_err(|e| MapError::Yaml {
            // The parser's advice is for programmers using it, not for someone editing a map.
            reason: e
                .to_string()
                .replace(", set DuplicateKeyPolicy in Options if acceptable", ""),
        })?;
    let required =
        |field: &'static str, v: Option<Value>| v.ok_or(MapError::MissingField { field });

    let image = match required("image", keys.image)? {
        Value::Str(s) if s.is_empty() => return Err(invalid("image", "must not be empty".into())),
        Value::Str(s) => s,
        v => return Err(invalid("image", format!("expected a file name, got {v}"))),
    };

    let resolution = number("resolution", &required("resolution", keys.resolution)?)?;
    let resolution = finite("resolution", resolution, "")?;
    if resolution <= 0.0 {
        return Err(invalid(
            "resolution",
            format!("must be positive, got {resolution:?}"),
        ));
    }

    let origin = match required("origin", keys.origin)? {
        Value::Seq(items) if items.len() == 3 => {
            let mut origin = [0.0; 3];
            for (i, (o, item)) in origin.iter_mut().zip(&items).enumerate() {
                let x = number("origin", item).map_err(|_| {
                    invalid(
                        "origin",
                        format!("element {i}: expected a number, got {item}"),
                    )
                })?;
                *o = finite("origin", x, &format!("element {i} "))?;
            }
            origin
        }
        v => return Err(invalid("origin", format!("expected [x, y, yaw], got {v}"))),
    };

    let negate = match required("negate", keys.negate)? {
        Value::Bool(b) => b,
        Value::Int(0) => false,
        Value::Int(1) => true,
        Value::Str(s) if matches!(s.trim(), "0" | "false") => false,
        Value::Str(s) if matches!(s.trim(), "1" | "true") => true,
        v => {
            return Err(invalid(
                "negate",
                format!("expected 0, 1, true or false, got {v}"),
            ));
        }
    };

    let occupied_thresh = probability(
        "occupied_thresh",
        &required("occupied_thresh", keys.occupied_thresh)?,
    )?;
    let free_thresh = probability("free_thresh", &required("free_thresh", keys.free_thresh)?)?;
    if free_thresh > occupied_thresh {
        return Err(invalid(
            "free_thresh",
            format!("must not exceed occupied_thresh ({occupied_thresh:?}), got {free_thresh:?}"),
        ));
    }

    // nav2 lower-cases the mode name before comparing.
    let mode = match keys.mode {
        None => Mode::Trinary,
        Some(Value::Str(s)) if s.eq_ignore_ascii_case("trinary") => Mode::Trinary,
        Some(Value::Str(s)) if s.eq_ignore_ascii_case("scale") => Mode::Scale,
        Some(Value::Str(s)) if s.eq_ignore_ascii_case("raw") => Mode::Raw,
        Some(v) => {
            return Err(invalid(
                "mode",
                format!("expected trinary, scale or raw, got {v}"),
            ));
        }
    };

    Ok(MapMeta {
        image,
        resolution,
        origin,
        negate,
        occupied_thresh,
        free_thresh,
        mode,
    })
}

/// The YAML for `meta`, in map_saver's key order. Numbers use Rust's shortest form that
/// parses back to the same `f64`; the image name is double-quoted so that any name
/// survives.
pub(super) fn write(meta: &MapMeta) -> String {
    let [x, y, yaw] = meta.origin;
    format!(
        "image: {}\nmode: {}\nresolution: {:?}\norigin: [{x:?}, {y:?}, {yaw:?}]\nnegate: {}\n\
         occupied_thresh: {:?}\nfree_thresh: {:?}\n",
        quote(&meta.image),
        meta.mode.as_str(),
        meta.resolution,
        u8::from(meta.negate),
        meta.occupied_thresh,
        meta.free_thresh,
    )
}

/// A YAML double-quoted scalar.
fn quote(s: &str) -> String {
    let mut out = String::with_capacity(s.len() + 2);
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            // Control characters, YAML's extra line breaks and the BOM would not survive
            // as themselves.
            c if c.is_control() || matches!(c, '\u{2028}' | '\u{2029}' | '\u{feff}') => {
                out.push_str(&format!("\\u{:04x}", u32::from(c)));
            }
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = "image: m.pgm\nresolution: 0.05\norigin: [1, -2.5, 0.0]\nnegate: 0\n\
                        occupied_thresh: 0.65\nfree_thresh: 0.196\n";

    #[test]
    fn parses_ints_as_floats_and_defaults_mode() {
        let m = parse(GOOD).unwrap();
        assert_eq!(m.origin, [1.0, -2.5, 0.0]);
        assert_eq!(m.mode, Mode::Trinary);
        assert!(!m.negate);
    }

    #[test]
    fn quoting_survives_odd_names() {
        for name in [
            "a \"b\" \\ c.pgm",
            "yes",
            "123",
            "~",
            "tab\there",
            "\u{2028}x\u{85}",
            "é.png",
        ] {
            let mut m = parse(GOOD).unwrap();
            m.image = name.into();
            assert_eq!(parse(&write(&m)).unwrap(), m, "{name:?}");
        }
    }

    #[test]
    fn null_is_absent() {
        assert_eq!(
            parse(&format!("{GOOD}mode: ~\n")).unwrap().mode,
            Mode::Trinary
        );
        let e = parse(&GOOD.replace("image: m.pgm", "image:")).unwrap_err();
        assert_eq!(e, MapError::MissingField { field: "image" });
    }

    #[test]
    fn non_finite_is_named() {
        let e = parse(&GOOD.replace("0.05", ".inf")).unwrap_err();
        assert_eq!(e.to_string(), "resolution: must be finite, got inf");
        let e = parse(&GOOD.replace("-2.5", ".nan")).unwrap_err();
        assert_eq!(e.to_string(), "origin: element 1 must be finite, got NaN");
    }
}
