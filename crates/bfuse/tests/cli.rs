//! End-to-end tests of the `bfuse` binary, grouped by what they prove.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::atomic::{AtomicUsize, Ordering};

/// Runs `bfuse` with `args`.
fn bfuse(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_bfuse"))
        .args(args)
        .output()
        .expect("bfuse runs")
}

/// Runs `bfuse` and insists on success, returning stdout.
fn ok(args: &[&str]) -> String {
    let out = bfuse(args);
    assert!(
        out.status.success(),
        "bfuse {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// Runs `bfuse`, insists on exit code 2 with one error line and no panic, returns it.
fn fails(args: &[&str]) -> String {
    let out = bfuse(args);
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(2), "bfuse {args:?}: {err}");
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(
        err.trim_end().lines().count(),
        1,
        "one line expected: {err}"
    );
    err
}

/// A fresh scratch folder for one test.
fn scratch(name: &str) -> PathBuf {
    static NEXT: AtomicUsize = AtomicUsize::new(0);
    let dir = std::env::temp_dir().join(format!(
        "bfuse-cli-{}-{}-{name}",
        std::process::id(),
        NEXT.fetch_add(1, Ordering::Relaxed)
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn vendored(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../world/tests/data")
        .join(name)
        .to_string_lossy()
        .into_owned()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

mod worlds {
    use super::*;

    #[test]
    fn list_names_the_office() {
        let out = ok(&["world", "list"]);
        assert!(out.starts_with("office\t"), "{out}");
        assert!(out.contains("14 junctions"), "{out}");
    }

    #[test]
    fn show_draws_png_and_svg() {
        let dir = scratch("show");
        let png = dir.join("office.png");
        let svg = dir.join("office.svg");
        ok(&["world", "show", "office", "-o", s(&png)]);
        ok(&["world", "show", "office", "-o", s(&svg)]);
        let bytes = std::fs::read(&png).unwrap();
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
        let text = std::fs::read_to_string(&svg).unwrap();
        assert!(
            text.starts_with("<svg") && text.contains("Y junction"),
            "{}",
            &text[..200]
        );
    }

    #[test]
    fn export_loads_back_with_annotations() {
        let dir = scratch("export");
        ok(&["world", "export", "office", "-o", s(&dir)]);
        let yaml = dir.join("office.yaml");
        for f in ["office.yaml", "office.pgm", "office.annotations.json"] {
            assert!(dir.join(f).exists(), "{f} missing");
        }
        // The named start only exists if the annotations came back with the map.
        let out = ok(&[
            "sim",
            "--world",
            s(&yaml),
            "--start",
            "south",
            "--duration",
            "5",
        ]);
        assert!(out.contains("start (14.00, 0.00, 180.0°)"), "{out}");
        let text = std::fs::read_to_string(&yaml).unwrap();
        let meta = world::mapfile::MapMeta::parse_yaml(&text).unwrap();
        let back =
            world::OccupancyMap::from_image(meta, &std::fs::read(dir.join("office.pgm")).unwrap())
                .unwrap();
        let builtin = world::World::builtin("office").unwrap().map;
        assert_eq!(back, builtin);
    }
}

mod simulation {
    use super::*;

    #[test]
    fn same_seed_gives_the_same_poses_file() {
        let dir = scratch("seed");
        let (a, b, c) = (dir.join("a.csv"), dir.join("b.csv"), dir.join("c.csv"));
        for (p, seed) in [(&a, "7"), (&b, "7"), (&c, "8")] {
            ok(&[
                "sim",
                "--start",
                "random",
                "--cmd",
                "0.3,0.2",
                "--duration",
                "20",
                "--seed",
                seed,
                "--poses",
                s(p),
                "--noise",
                "0.01,0.01,0.5",
            ]);
        }
        let (a, b, c) = (
            std::fs::read(a).unwrap(),
            std::fs::read(b).unwrap(),
            std::fs::read(c).unwrap(),
        );
        assert_eq!(a, b);
        assert_ne!(a, c);
        let rows = String::from_utf8(a).unwrap().lines().count();
        assert_eq!(rows, 1 + 201, "header + start + 200 steps");
    }

    #[test]
    fn a_wall_stops_the_robot_and_the_run_says_so() {
        let out = ok(&[
            "sim",
            "--start",
            "south",
            "--cmd",
            "0.5,0",
            "--duration",
            "40",
        ]);
        // From (14, 0) heading west, the corridor turns at x = 0 and its end wall is at −2 m.
        assert!(
            out.contains("refused moves") && !out.contains(" 0 refused"),
            "{out}"
        );
    }

    #[test]
    fn draws_runs_in_every_vendored_map() {
        let dir = scratch("maps");
        let maps = [
            "basement_hallways_5cm.yaml",
            "basement_hallways_10cm.yaml",
            "hospital_section.yaml",
        ];
        for map in maps {
            for ext in ["svg", "png"] {
                let picture = dir.join(format!("{map}.{ext}"));
                let world = vendored(map);
                let args = [
                    "sim",
                    "--world",
                    &world,
                    "--cmd",
                    "0.4,0.05",
                    "--duration",
                    "30",
                    "-o",
                    s(&picture),
                ];
                let out = ok(&args);
                // The robot drove a while before any wall stopped it.
                let field = |before: &str| -> f64 {
                    let rest = &out[out.find(before).unwrap() + before.len()..];
                    rest.split(' ').next().unwrap().parse().unwrap()
                };
                assert!(field(": ") > 0.5 && field("s, ") < 300.0, "{map}: {out}");
                let bytes = std::fs::read(&picture).unwrap();
                match ext {
                    "svg" => assert!(String::from_utf8(bytes).unwrap().contains("<polyline")),
                    _ => assert_eq!(&bytes[..4], b"\x89PNG"),
                }
            }
        }
    }
}

mod controllers {
    use super::*;

    fn example(name: &str) -> String {
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../examples")
            .join(name)
            .to_string_lossy()
            .into_owned()
    }

    #[test]
    fn run_writes_the_drawing_and_the_metrics() {
        let dir = scratch("run");
        let (svg, json) = (dir.join("run.svg"), dir.join("m.json"));
        let args = [
            "run",
            "--controller",
            &example("left-wall.json"),
            "--world",
            "office",
            "--start",
            "random",
            "--seed",
            "3",
            "--duration",
            "120",
            "-o",
            s(&svg),
            "--metrics",
            s(&json),
        ];
        ok(&args);
        let m: serde_json::Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
        for key in [
            "distance_m",
            "stalls",
            "collisions",
            "mlw_m",
            "mrw_m",
            "duration_s",
            "fallback_share",
            "mlw_filtered_m",
            "mrw_filtered_m",
        ] {
            assert!(
                m.get(key).is_some_and(|v| v.is_number()),
                "{key} missing in {m}"
            );
        }
        assert_eq!(
            m["duration_s"].as_f64(),
            Some(120.0),
            "time is steps × dt, exactly"
        );
        assert_eq!(m["steps"].as_u64(), Some(1200));
        assert!(m["distance_m"].as_f64().unwrap() > 30.0, "{m}");
        assert!(std::fs::read_to_string(&svg).unwrap().contains("<polyline"));
    }

    /// The hand-written example proves the primitives can express left-wall following.
    #[test]
    fn left_wall_example_follows_the_left_wall_from_random_starts() {
        let dir = scratch("left");
        let mut good = 0;
        for seed in 1..=10 {
            let json = dir.join(format!("{seed}.json"));
            let seed = seed.to_string();
            ok(&[
                "run",
                "--controller",
                &example("left-wall.json"),
                "--start",
                "random",
                "--seed",
                &seed,
                "--duration",
                "300",
                "--metrics",
                s(&json),
            ]);
            let m: serde_json::Value =
                serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
            let far = m["distance_m"].as_f64().unwrap() >= 100.0;
            let no_stall = m["stalls"].as_u64() == Some(0);
            let left =
                m["mlw_filtered_m"].as_f64().unwrap() < m["mrw_filtered_m"].as_f64().unwrap();
            good += usize::from(far && no_stall && left);
        }
        assert!(
            good >= 9,
            "only {good} of 10 runs followed the left wall for 100 m"
        );
    }

    /// The SPEC §3 worked example in the office: a wall 1 m to the right (the mirror image).
    #[test]
    fn primitives_shows_the_worked_example_at_a_wall() {
        let out = ok(&["primitives", "--start", "14,1,180"]);
        let heading = |name: &str| -> f64 {
            let line = out
                .lines()
                .find(|l| l.trim_start().starts_with(&format!("{name} ")))
                .unwrap();
            line.split_whitespace().last().unwrap().parse().unwrap()
        };
        for (name, expected) in [
            ("AO_R", -60.0),
            ("RONT_R", 30.0),
            ("ROT_R", 0.0),
            ("RON_R", 90.0),
            ("AON_R", -90.0),
        ] {
            assert!((heading(name) - expected).abs() < 3.0, "{name}: {out}");
        }
        assert!(out.contains("AO_L    inactive"), "{out}");
        let only = ok(&["primitives", "--start", "14,1,180", "--types", "ROF,AOS,AO"]);
        assert!(
            only.contains("BAC ROF+AOS_L+AOS_R+AO_R") && !only.contains("ROT_R"),
            "{only}"
        );
        let err = fails(&["primitives", "--types", "ROF,FOO"]);
        assert!(
            err.contains("--types") && err.contains("FOO") && err.contains("AON"),
            "{err}"
        );
    }

    #[test]
    fn bad_controller_files_name_the_place() {
        let dir = scratch("badctl");
        let path = dir.join("c.json");
        let text = std::fs::read_to_string(example("left-wall.json"))
            .unwrap()
            .replace("0.3,", "-0.3,");
        std::fs::write(&path, text).unwrap();
        let err = fails(&["run", "--controller", s(&path)]);
        assert!(
            err.contains("c.json") && err.contains("weights[1]") && err.contains("-0.3"),
            "{err}"
        );
        let err = fails(&["run", "--controller", "/nonexistent/c.json"]);
        assert!(err.contains("/nonexistent/c.json"), "{err}");
    }
}

mod bad_input {
    use super::*;

    fn map_dir(yaml: &str, image: &[u8]) -> (PathBuf, String) {
        let dir = scratch("bad");
        std::fs::write(dir.join("m.yaml"), yaml).unwrap();
        std::fs::write(dir.join("m.pgm"), image).unwrap();
        let y = s(&dir.join("m.yaml")).to_string();
        (dir, y)
    }

    const GOOD_YAML: &str = "image: m.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n";

    fn good_pgm() -> Vec<u8> {
        let mut v = b"P5\n4 3\n255\n".to_vec();
        v.extend([255u8; 12]);
        v
    }

    #[test]
    fn missing_file_names_the_file() {
        let err = fails(&["sim", "--world", "/nonexistent/m.yaml"]);
        assert!(err.contains("/nonexistent/m.yaml"), "{err}");
    }

    #[test]
    fn unknown_world_lists_the_builtin_ones() {
        let err = fails(&["sim", "--world", "offcie"]);
        assert!(err.contains("office"), "{err}");
    }

    #[test]
    fn wrong_magic_truncated_and_short_images_are_refused() {
        for (image, needle) in [
            (b"GIF89a....".to_vec(), "m.pgm"),
            (b"P5\n4 3\n255\n\xff\xff".to_vec(), "m.pgm"),
            (b"P2\n4 3\n255\n1 2 3\n".to_vec(), "m.pgm"),
        ] {
            let (_d, y) = map_dir(GOOD_YAML, &image);
            let err = fails(&["world", "show", &y, "-o", "/tmp/never.png"]);
            assert!(err.contains(needle), "{err}");
        }
    }

    #[test]
    fn bad_yaml_values_name_the_field_and_value() {
        for (yaml, field, value) in [
            (GOOD_YAML.replace("0.05", "-0.05"), "resolution", "-0.05"),
            (GOOD_YAML.replace("0.65", "1.5"), "occupied_thresh", "1.5"),
            (GOOD_YAML.replace("0.196", "-0.1"), "free_thresh", "-0.1"),
        ] {
            let (_d, y) = map_dir(&yaml, &good_pgm());
            let err = fails(&["world", "show", &y, "-o", "/tmp/never.png"]);
            assert!(
                err.contains("m.yaml") && err.contains(field) && err.contains(value),
                "{err}"
            );
        }
    }

    #[test]
    fn oversized_map_is_refused_before_allocating() {
        let (_d, y) = map_dir(GOOD_YAML, b"P5\n30000 30000\n255\n");
        let err = fails(&["world", "show", &y, "-o", "/tmp/never.png"]);
        assert!(err.contains("20000"), "{err}");
    }

    #[test]
    fn start_inside_a_wall_is_refused() {
        let err = fails(&["sim", "--start", "3.5,3.5,0"]);
        assert!(
            err.contains("world office") && err.contains("inside a wall"),
            "{err}"
        );
        let err = fails(&["sim", "--start", "nowhere"]);
        assert!(err.contains("south"), "{err}");
        let err = fails(&["sim", "--cmd", "fast"]);
        assert!(err.contains("--cmd"), "{err}");
    }

    #[test]
    fn durations_outside_one_step_to_a_day_are_refused() {
        for d in ["-5", "0.04", "1e8", "nan"] {
            let err = fails(&["sim", "--duration", d]);
            assert!(err.contains("--duration") && err.contains("86400"), "{err}");
        }
    }

    #[test]
    fn negative_numbers_are_values_not_flags() {
        let out = ok(&["sim", "--start", "-1,0,0", "--duration", "1"]);
        assert!(out.contains("start (-1.00, 0.00, 0.0°)"), "{out}");
        let err = fails(&["sim", "--noise", "-0.1,0,0"]);
        assert!(err.contains("--noise"), "{err}");
    }

    /// Regression: a run used to go all the way before its output path was refused.
    #[test]
    fn unwritable_outputs_are_refused_before_the_run() {
        let err = fails(&["sim", "--duration", "86400", "-o", "/nonexistent/x.svg"]);
        assert!(
            err.contains("/nonexistent") && err.contains("does not exist"),
            "{err}"
        );
        let err = fails(&["sim", "--poses", "/nonexistent/p.csv"]);
        assert!(err.contains("/nonexistent"), "{err}");
        let dir = scratch("file");
        let file = dir.join("f");
        std::fs::write(&file, "x").unwrap();
        let err = fails(&["world", "export", "office", "-o", s(&file)]);
        assert!(err.contains("not a folder"), "{err}");
    }

    #[test]
    fn output_extension_must_be_known() {
        let err = fails(&["world", "show", "office", "-o", "/tmp/x.gif"]);
        assert!(err.contains(".svg or .png"), "{err}");
    }
}

/// Checks on the code itself.
mod tidy {
    use std::path::{Path, PathBuf};

    fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
        for entry in std::fs::read_dir(dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                rust_files(&path, out);
            } else if path.extension().is_some_and(|e| e == "rs") {
                out.push(path);
            }
        }
    }

    /// Every source file opens with a `//!` overview of what it is for.
    #[test]
    fn every_module_opens_with_an_overview() {
        let crates = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
        let mut files = Vec::new();
        for krate in std::fs::read_dir(&crates).unwrap() {
            let src = krate.unwrap().path().join("src");
            if src.is_dir() {
                rust_files(&src, &mut files);
            }
        }
        assert!(files.len() > 20, "found only {} files", files.len());
        let missing: Vec<_> = files
            .iter()
            .filter(|f| {
                !std::fs::read_to_string(f)
                    .unwrap()
                    .trim_start()
                    .starts_with("//!")
            })
            .collect();
        assert!(missing.is_empty(), "no //! overview: {missing:?}");
    }
}
