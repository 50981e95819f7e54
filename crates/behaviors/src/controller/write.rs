//! Writing a `bfuse-controller/1` file.
//!
//! Written by hand rather than through serde_json's pretty printer, so that each BAC (its
//! weights and step count) stays on one line and a file reads like a table. Strings and
//! numbers still go through serde_json, so escaping is right and every `f64` is written in
//! the shortest form that reads back to the same bits.

use super::{CONTROLLER_FORMAT, Controller};
use crate::fusion::FusionPrimitive;
use crate::goal::goal_json;
use crate::json::{number, text};
use std::fmt::Write;

pub(super) fn controller_json(controller: &Controller) -> String {
    let config = controller.config();
    let mut out = String::from("{\n");
    let mut field = |key: &str, value: String| {
        // Writing into a String cannot fail.
        let _ = writeln!(out, "  {}: {value},", text(key));
    };
    field("format", text(CONTROLLER_FORMAT));
    if let Some(description) = controller.description() {
        field("description", text(description));
    }
    let names: Vec<String> = controller
        .primitives()
        .iter()
        .map(|p| text(p.name()))
        .collect();
    field("primitives", format!("[{}]", names.join(", ")));
    field("dmax_m", number(config.dmax));
    field("hysteresis_m", number(config.hysteresis));
    field("min_steps", controller.min_steps().to_string());
    if controller.cycle() {
        field("cycle", "true".to_string());
    }
    out.push_str("  \"nodes\": [\n");
    let nodes: Vec<String> = controller.nodes().iter().map(node_json).collect();
    out.push_str(&nodes.join(",\n"));
    out.push_str("\n  ]\n}\n");
    out
}

fn node_json(node: &FusionPrimitive) -> String {
    let goal = node.goal().map_or_else(|| "null".to_string(), goal_json);
    let bacs: Vec<String> = node
        .entries()
        .map(|(bac, entry)| {
            let weights: Vec<String> = entry.weights.iter().map(|&w| number(w)).collect();
            let steps = entry
                .steps
                .map_or_else(String::new, |n| format!(", \"steps\": {n}"));
            format!(
                "        {}: {{\"weights\": [{}]{steps}}}",
                text(&bac.to_string()),
                weights.join(", ")
            )
        })
        .collect();
    let bacs = if bacs.is_empty() {
        "{}".to_string()
    } else {
        format!("{{\n{}\n      }}", bacs.join(",\n"))
    };
    format!("    {{\n      \"goal\": {goal},\n      \"bacs\": {bacs}\n    }}")
}
