//! The controller file: round trips, and every refusal names its place.

use behaviors::{
    Bac, BacKeyError, Controller, ControllerErrorKind, FusionPrimitive, Goal, Primitive,
    PrimitiveConfig, PrimitiveSet, Side, WeightsError, parse_controller,
};
use proptest::prelude::*;

/// A valid file with the given replacement applied (`from` must occur in it).
fn edited(from: &str, to: &str) -> String {
    let base = base_file();
    assert!(base.contains(from), "{from:?} not in the base file");
    base.replacen(from, to, 1)
}

fn base_file() -> String {
    r#"{
  "format": "bfuse-controller/1",
  "description": "two nodes",
  "primitives": ["ROF", "AOS_L", "AOS_R", "AO_L", "AO_R"],
  "dmax_m": 2.0,
  "min_steps": 10,
  "nodes": [
    {
      "goal": {"kind": "opening_left"},
      "bacs": {
        "ROF+AO_L": {"weights": [0.5, 1.0], "steps": 40},
        "AOS_L+AOS_R": {"weights": [1.0, 1.0]}
      }
    },
    {
      "goal": null,
      "bacs": {}
    }
  ]
}"#
    .to_string()
}

/// The error's full message for a file.
fn refusal(text: &str) -> String {
    match parse_controller(text.as_bytes()) {
        Ok(_) => panic!("accepted:\n{text}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn the_base_file_reads_as_written() {
    let c = parse_controller(base_file().as_bytes()).unwrap();
    assert_eq!(c.description(), Some("two nodes"));
    assert_eq!(
        c.primitives(),
        PrimitiveSet::parse_types("ROF,AOS,AO").unwrap()
    );
    assert_eq!(c.min_steps(), 10);
    assert_eq!(c.config(), PrimitiveConfig::default());
    assert_eq!(c.nodes().len(), 2);
    assert_eq!(c.nodes()[0].goal(), Some(&Goal::opening(Side::Left)));
    let entry = c.nodes()[0]
        .get(Bac::parse_key("ROF+AO_L").unwrap())
        .unwrap();
    assert_eq!(entry.weights, [0.5, 1.0]);
    assert_eq!(entry.steps, Some(40));
    let hand_set = c.nodes()[0]
        .get(Bac::parse_key("AOS_L+AOS_R").unwrap())
        .unwrap();
    assert_eq!(hand_set.steps, None);
    // And back: the written file reads to the same controller.
    assert_eq!(parse_controller(c.to_json().as_bytes()).unwrap(), c);
}

#[test]
fn the_written_file_keeps_each_bac_on_one_line() {
    let c = parse_controller(base_file().as_bytes()).unwrap();
    let json = c.to_json();
    assert!(
        json.starts_with("{\n  \"format\": \"bfuse-controller/1\",\n"),
        "{json}"
    );
    assert!(
        json.contains("\"ROF+AO_L\": {\"weights\": [0.5, 1.0], \"steps\": 40}"),
        "{json}"
    );
    assert!(
        json.contains("\"goal\": {\"kind\": \"opening_left\", \"range_m\": 4.0"),
        "{json}"
    );
}

#[test]
fn every_refusal_names_its_place() {
    let cases: &[(&str, &str, &str)] = &[
        // Wrong format version.
        (
            "bfuse-controller/1\"",
            "bfuse-controller/2\"",
            "format: unsupported format \"bfuse-controller/2\"",
        ),
        // Unknown primitive in the list, and in a BAC key.
        (
            "\"AO_R\"]",
            "\"AO_X\"]",
            "primitives[4]: unknown primitive \"AO_X\" (valid: ROF, ROR, AOS_L",
        ),
        (
            "\"ROF+AO_L\"",
            "\"ROF+FOO\"",
            "nodes[0].bacs[\"ROF+FOO\"]: unknown primitive \"FOO\"",
        ),
        // A BAC naming a primitive not in use.
        (
            "\"ROF+AO_L\"",
            "\"ROF+ROT_L\"",
            "nodes[0].bacs[\"ROF+ROT_L\"]: primitive ROT_L is not in use (in use: ROF, AOS_L, AOS_R, AO_L, AO_R)",
        ),
        // Wrong number of weights.
        (
            "[0.5, 1.0]",
            "[0.5, 1.0, 2.0]",
            "nodes[0].bacs[\"ROF+AO_L\"].weights: expected 2 (one per active primitive), got 3",
        ),
        // Negative weight: the example of the brief, to the character.
        (
            "[0.5, 1.0]",
            "[0.5, -0.2]",
            "nodes[0].bacs[\"ROF+AO_L\"].weights[1]: negative weight -0.2",
        ),
        // NaN as JSON writers spell it.
        (
            "[0.5, 1.0]",
            "[null, 1.0]",
            "nodes[0].bacs[\"ROF+AO_L\"].weights[0]: weight is not a number (null)",
        ),
        (
            "[0.5, 1.0]",
            "[\"0.5\", 1.0]",
            "nodes[0].bacs[\"ROF+AO_L\"].weights[0]: expected a number, found a string",
        ),
        // Keys out of canonical order, repeated primitives, repeated BACs and keys.
        (
            "\"ROF+AO_L\"",
            "\"AO_L+ROF\"",
            "nodes[0].bacs[\"AO_L+ROF\"]: ROF must come before AO_L",
        ),
        (
            "\"AOS_L+AOS_R\"",
            "\"rof+ao_l\"",
            "nodes[0].bacs[\"rof+ao_l\"]: BAC ROF+AO_L already has weights",
        ),
        (
            "\"AOS_L+AOS_R\"",
            "\"ROF+AO_L\"",
            "nodes[0].bacs[\"ROF+AO_L\"]: key given twice",
        ),
        (
            "\"AO_R\"]",
            "\"AO_R\", \"ROF\"]",
            "primitives[5]: ROF is listed twice",
        ),
        // Missing and unknown keys, wrong types.
        (
            "\"nodes\": [",
            "\"nodez\": [",
            "nodez: unknown key (valid here: format, description, primitives",
        ),
        (
            "\"steps\": 40",
            "\"stepz\": 40",
            "nodes[0].bacs[\"ROF+AO_L\"].stepz: unknown key (valid here: weights, steps)",
        ),
        (
            "\"steps\": 40",
            "\"steps\": -3",
            "nodes[0].bacs[\"ROF+AO_L\"].steps: -3 is out of range (a non-negative integer)",
        ),
        (
            "\"goal\": null,\n      \"bacs\": {}",
            "\"goal\": null",
            "nodes[1].bacs: missing",
        ),
        (
            "\"min_steps\": 10",
            "\"min_steps\": \"ten\"",
            "min_steps: expected a non-negative integer, found a string",
        ),
        // Parameters out of range.
        (
            "\"dmax_m\": 2.0",
            "\"dmax_m\": 0",
            "dmax_m: 0 is out of range (a positive number of metres)",
        ),
        (
            "\"dmax_m\": 2.0",
            "\"dmax_m\": 2.0, \"hysteresis_m\": 3",
            "hysteresis_m: 3 is out of range",
        ),
        (
            "{\"kind\": \"opening_left\"}",
            "{\"kind\": \"opening_left\", \"range_m\": -1}",
            "nodes[0].goal.range_m: -1 is out of range (a positive number of metres)",
        ),
        (
            "{\"kind\": \"opening_left\"}",
            "{\"kind\": \"teleport\"}",
            "nodes[0].goal.kind: unknown goal kind \"teleport\"",
        ),
        (
            "{\"kind\": \"opening_left\"}",
            "{\"kind\": \"region\", \"x_m\": 1}",
            "nodes[0].goal.y_m: missing",
        ),
        // Empty lists.
        (
            "[\"ROF\", \"AOS_L\", \"AOS_R\", \"AO_L\", \"AO_R\"]",
            "[]",
            "primitives: no primitive in use",
        ),
    ];
    for &(from, to, expected) in cases {
        let message = refusal(&edited(from, to));
        assert!(
            message.starts_with(expected),
            "replacing {from:?} by {to:?}:\n  got      {message}\n  expected {expected}…"
        );
    }
    assert!(
        refusal(r#"{"format": "bfuse-controller/2", "layers": []}"#)
            .starts_with("format: unsupported format \"bfuse-controller/2\"")
    );
    assert_eq!(
        refusal(r#"{"primitives": ["ROF"], "nodes": [{"bacs": {}}]}"#),
        "format: missing"
    );
    assert_eq!(
        refusal(r#"{"format": "bfuse-controller/1", "primitives": ["ROF"], "nodes": []}"#),
        "nodes: a controller needs at least one node"
    );
    assert_eq!(
        refusal("[1, 2]"),
        "top level: expected an object, found an array"
    );
    assert!(refusal("{\"format\": ").starts_with("line 1, column 11: malformed JSON"));
    // Columns count from 1, also where serde_json says 0 (nothing read on the line yet).
    assert!(refusal("").starts_with("line 1, column 1: malformed JSON"));
    assert!(refusal("{\n").starts_with("line 2, column 1: malformed JSON"));
}

#[test]
fn errors_are_typed() {
    let err = parse_controller(edited("[0.5, 1.0]", "[0.5, -0.2]").as_bytes()).unwrap_err();
    assert_eq!(err.place(), "nodes[0].bacs[\"ROF+AO_L\"].weights[1]");
    assert_eq!(
        err.kind(),
        &ControllerErrorKind::Weights(WeightsError::Negative {
            index: 1,
            value: -0.2
        })
    );
    let err = parse_controller(edited("\"ROF+AO_L\"", "\"AO_L+ROF\"").as_bytes()).unwrap_err();
    assert!(matches!(
        err.kind(),
        ControllerErrorKind::BacKey(BacKeyError::OutOfOrder { .. })
    ));
}

#[test]
fn odd_keys_are_quoted_in_places() {
    let message = refusal(&edited("\"ROF+AO_L\"", "\"ROF+\\\"x\\n\""));
    assert!(
        message.starts_with("nodes[0].bacs[\"ROF+\\\"x\\n\"]: unknown primitive"),
        "{message}"
    );
}

#[test]
fn construction_checks_that_nodes_agree() {
    let a = FusionPrimitive::new(PrimitiveSet::parse_types("AO").unwrap(), 10);
    let b = FusionPrimitive::new(PrimitiveSet::parse_types("AOS").unwrap(), 10);
    let err = Controller::new(PrimitiveConfig::default(), vec![a.clone(), b]).unwrap_err();
    assert_eq!(err.place(), "nodes[1]");
    let c = FusionPrimitive::new(PrimitiveSet::parse_types("AO").unwrap(), 3);
    assert!(Controller::new(PrimitiveConfig::default(), vec![a, c]).is_err());
}

fn any_goal() -> impl Strategy<Value = Option<Goal>> {
    let positive = 0.01..100.0f64;
    let width = 0.5..180.0f64;
    prop_oneof![
        Just(None),
        (any::<bool>(), positive.clone(), width, positive.clone()).prop_map(
            |(in_sight, range, half_width_deg, distance)| Some(Goal::Junction {
                in_sight,
                range,
                half_width_deg,
                distance,
            })
        ),
        (-50.0..50.0f64, -50.0..50.0f64, positive)
            .prop_map(|(x, y, radius)| Some(Goal::RegionReached { x, y, radius })),
        (0.0..1000.0f64).prop_map(|seconds| Some(Goal::TimeElapsed { seconds })),
    ]
}

fn any_controller() -> impl Strategy<Value = Controller> {
    let primitives = (1u16..(1 << 14)).prop_map(|bits| {
        Primitive::ALL
            .into_iter()
            .filter(|p| bits >> p.index() & 1 == 1)
            .collect::<PrimitiveSet>()
    });
    let node = (
        any_goal(),
        prop::collection::vec(
            (
                0usize..(1 << 14),
                prop::collection::vec(0.0..1e3f64, 14),
                prop::option::of(0u64..1_000_000),
            ),
            0..12,
        ),
    );
    (
        primitives,
        prop::collection::vec(node, 1..4),
        0u64..50,
        0.5..5.0f64,
        prop::option::of("[ -~\\n\"é]{0,20}"),
        any::<bool>(),
    )
        .prop_map(|(set, nodes, min_steps, dmax, description, cycle)| {
            let nodes = nodes
                .into_iter()
                .map(|(goal, bacs)| {
                    let mut fp = FusionPrimitive::new(set, min_steps).with_goal(goal);
                    for (index, weights, steps) in bacs {
                        let bac = Bac::from_index(set, index % (1 << set.len())).unwrap();
                        let weights = weights[..bac.active().len()].to_vec();
                        // Repeated BACs are refused; the first one stays.
                        let _ = fp.insert(bac, weights, steps);
                    }
                    fp
                })
                .collect();
            let config = PrimitiveConfig {
                dmax,
                hysteresis: dmax / 10.0,
            };
            let controller = Controller::new(config, nodes).unwrap().with_cycle(cycle);
            match description {
                Some(text) => controller.with_description(text),
                None => controller,
            }
        })
}

proptest! {
    #[test]
    fn a_goal_reads_back_from_its_json(goal in any_goal()) {
        if let Some(goal) = goal {
            prop_assert_eq!(behaviors::parse_goal(goal.to_json().as_bytes()).unwrap(), goal);
        }
    }
}

#[test]
fn a_bad_goal_names_its_field() {
    let e = behaviors::parse_goal(br#"{"kind": "time", "seconds": -1}"#).unwrap_err();
    assert!(e.place().starts_with("goal"), "{e}");
    assert!(behaviors::parse_goal(b"{").is_err());
}

proptest! {
    #[test]
    fn json_round_trips(controller in any_controller()) {
        let json = controller.to_json();
        let back = parse_controller(json.as_bytes());
        prop_assert_eq!(back.as_ref(), Ok(&controller), "{}", json);
        // Writing again gives the same bytes.
        prop_assert_eq!(back.unwrap().to_json(), json);
    }

    #[test]
    fn arbitrary_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..400)) {
        let _ = parse_controller(&bytes);
    }

    #[test]
    fn mangled_valid_files_never_panic(cut in 0usize..600, insert in "[\\[\\]{}\",:0-9a-zA-Z_+.-]{0,6}") {
        let text = base_file();
        let cut = cut.min(text.len());
        let cut = (0..=cut).rev().find(|&i| text.is_char_boundary(i)).unwrap_or(0);
        let mangled = format!("{}{}{}", &text[..cut], insert, &text[cut..]);
        let _ = parse_controller(mangled.as_bytes());
    }
}

#[test]
fn deep_nesting_is_refused_not_overflowed() {
    let deep = format!("{}{}", "[".repeat(100_000), "]".repeat(100_000));
    assert!(refusal(&deep).contains("malformed JSON"));
}

#[test]
fn the_documented_example_is_valid() {
    let doc = include_str!("../../../../docs/controller-format.md");
    let example = doc
        .split("```json\n")
        .nth(1)
        .and_then(|rest| rest.split("```").next())
        .expect("the format document has a JSON example");
    let c = parse_controller(example.as_bytes()).unwrap();
    assert_eq!(c.nodes().len(), 2);
    assert_eq!(
        Bac::parse_key("ROF+AO_R").unwrap().index(c.primitives()),
        0b10001,
        "the index example of the document"
    );
    let err = refusal("{\n  \"format\": \"bfuse-controller/1\",\n  \"primitives\" [");
    assert_eq!(err, "line 3, column 16: malformed JSON: expected `:`");
}
