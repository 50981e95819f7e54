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

/// A controller of the repository's `examples/`.
fn example(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples")
        .join(name)
}

fn vendored(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../world/tests/data")
        .join(name)
        .to_string_lossy()
        .into_owned()
}

/// A vendored map (`name`.yaml and its picture) copied into `dir`: the path of its YAML.
fn vendored_copy(dir: &Path, name: &str) -> PathBuf {
    for ext in ["yaml", "png"] {
        let file = format!("{name}.{ext}");
        std::fs::copy(vendored(&file), dir.join(&file)).unwrap();
    }
    dir.join(format!("{name}.yaml"))
}

/// A small recorded trace committed with the trace crate's tests.
fn bag() -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../trace/tests/data/corridor-zstd.mcap")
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
        assert!(out.contains("\noffice-4m\t4 m corridors"), "{out}");
        assert!(out.contains("office:corridor=W"), "{out}");
        // Regression: office and office-4m had the same description.
        let described: Vec<&str> = out
            .lines()
            .filter(|l| l.starts_with("office\t") || l.starts_with("office-4m\t"))
            .map(|l| l.split_once('\t').unwrap().1)
            .collect();
        assert_eq!(described.len(), 2, "{out}");
        assert_ne!(described[0], described[1], "{out}");
        assert!(described[1].contains("the first office"), "{out}");
    }

    /// Issue 15: the office's corridor width is a parameter; bad values are one-line errors.
    #[test]
    fn the_office_is_generated_for_a_corridor_width() {
        let dir = scratch("office-width");
        ok(&["world", "export", "office:corridor=3.2", "-o", s(&dir)]);
        let yaml = dir.join("office-3.2m.yaml");
        assert!(dir.join("office-3.2m.annotations.json").exists());
        // The exported files load back as a map with its annotations.
        ok(&["world", "show", s(&yaml), "-o", s(&dir.join("o.png"))]);
        assert!(dir.join("o.png").exists());
        // Regression: drawing onto the map's own image overwrote the map.
        let drawn = vendored_copy(&dir, "autolab");
        let image = dir.join("autolab.png");
        let before = std::fs::read(&image).unwrap();
        let err = fails(&["world", "show", s(&drawn), "-o", s(&image)]);
        assert!(err.contains("would overwrite the map"), "{err}");
        assert_eq!(std::fs::read(&image).unwrap(), before, "the map is kept");
        for bad in [
            "office:corridor=9",
            "office:corridor=wide",
            "office:width=3",
        ] {
            let err = fails(&["world", "show", bad, "-o", s(&dir.join("x.png"))]);
            assert!(err.contains(bad), "{err}");
        }
        let err = fails(&[
            "sweep",
            "--quick",
            "--world",
            "office:corridor=0.5",
            "-o",
            s(&dir.join("r")),
        ]);
        assert!(err.contains("corridor width"), "{err}");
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

    #[test]
    fn run_writes_the_drawing_and_the_metrics() {
        let dir = scratch("run");
        let (svg, json) = (dir.join("run.svg"), dir.join("m.json"));
        let controller = example("left-wall.json");
        let args = [
            "run",
            "--controller",
            s(&controller),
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

    /// The wall each shipped example follows (over most of a run: left-then-right follows the
    /// left wall for its first 20 s only). Every file in `examples/` must be listed here.
    const EXAMPLES: [(&str, &str); 2] = [
        ("left-wall.json", "left"),
        ("left-then-right.json", "right"),
    ];

    /// Each shipped example passes its own check from 20 seeded random starts, five simulated
    /// minutes each: no stall, the wall it follows closer than the other, and at least 80% of
    /// the distance at top speed (0.5 m/s × 300 s = 150 m): a follower slows only where it
    /// turns (v falls with cos φ), while one that stops or dithers falls far short. (Measured
    /// 147.4–149.0 m; left-then-right once stalled on 7 of these 20 starts, the far wall's
    /// primitives taking weight 1 in the BACs it did not list.)
    #[test]
    fn every_example_follows_its_wall_from_twenty_random_starts() {
        let mut shipped: Vec<String> = std::fs::read_dir(example(""))
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|name| name.ends_with(".json"))
            .collect();
        shipped.sort();
        let mut listed: Vec<String> = EXAMPLES.iter().map(|(n, _)| n.to_string()).collect();
        listed.sort();
        assert_eq!(shipped, listed, "every example needs its check");
        let dir = scratch("examples");
        for (name, wall) in EXAMPLES {
            let mut failed = Vec::new();
            for seed in 1..=20 {
                let json = dir.join(format!("{name}-{seed}.json"));
                let seed_text = seed.to_string();
                ok(&[
                    "run",
                    "--controller",
                    s(&example(name)),
                    "--start",
                    "random",
                    "--seed",
                    &seed_text,
                    "--duration",
                    "300",
                    "--metrics",
                    s(&json),
                ]);
                let m: serde_json::Value =
                    serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
                let far = m["distance_m"].as_f64().unwrap() >= 0.8 * 0.5 * 300.0;
                let no_stall = m["stalls"].as_u64() == Some(0);
                let (left, right) = (
                    m["mlw_filtered_m"].as_f64().unwrap(),
                    m["mrw_filtered_m"].as_f64().unwrap(),
                );
                let its_wall = if wall == "left" {
                    left < right
                } else {
                    right < left
                };
                if !(far && no_stall && its_wall) {
                    failed.push((seed, m));
                }
            }
            assert!(failed.is_empty(), "{name}: {failed:?}");
        }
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

mod live_robots {
    //! `drive`, `record` and `sim --ros1` without a ROS master: bad switches and a missing
    //! master are one-line errors (tools/ros/run.sh runs them against the real ROS 1).
    use super::*;

    /// A master URI where nothing listens.
    fn no_master() -> String {
        let port = std::net::TcpListener::bind("127.0.0.1:0")
            .unwrap()
            .local_addr()
            .unwrap()
            .port();
        format!("http://127.0.0.1:{port}/")
    }

    fn fails_without_master(args: &[&str]) -> String {
        let out = Command::new(env!("CARGO_BIN_EXE_bfuse"))
            .args(args)
            .env("ROS_MASTER_URI", no_master())
            .env("ROS_IP", "127.0.0.1")
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr).into_owned();
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{err}");
        err
    }

    #[test]
    fn a_missing_master_is_named_with_the_fix() {
        let controller = example("left-wall.json");
        let dir = scratch("no-master");
        let mcap = dir.join("demo.mcap");
        let drive_mcap = dir.join("drive.mcap");
        for args in [
            vec!["drive", "--controller", s(&controller)],
            vec![
                "drive",
                "--controller",
                s(&controller),
                "--record",
                s(&drive_mcap),
            ],
            vec!["record", "-o", s(&mcap)],
            vec!["sim", "--ros1", "--start", "south"],
        ] {
            let err = fails_without_master(&args);
            assert!(
                err.contains("cannot reach the ROS master at http://127.0.0.1:"),
                "{err}"
            );
            assert!(err.contains("is roscore running"), "{err}");
        }
        assert!(
            !mcap.exists() && !drive_mcap.exists(),
            "no empty recording is left behind"
        );
    }

    #[test]
    fn bad_switches_are_refused_before_connecting() {
        let controller = example("left-wall.json");
        let c = s(&controller);
        let cases: [(&[&str], &str); 10] = [
            (
                &["drive", "--controller", c, "--limits", "0.5,90,0.3"],
                "--limits: expected 4",
            ),
            (
                &["drive", "--controller", c, "--teleop-topic", "/cmd_vel"],
                "--teleop-topic /cmd_vel: drive publishes its commands there",
            ),
            (
                &["drive", "--controller", c, "--limits", "0.5,90,0,100"],
                "must be positive",
            ),
            (
                &["drive", "--controller", c, "--watchdog", "0"],
                "--watchdog: must be a positive",
            ),
            (&["drive", "--controller", "missing.json"], "missing.json"),
            (
                &[
                    "drive",
                    "--controller",
                    c,
                    "--record",
                    "/nonexistent-dir/x.mcap",
                ],
                "--record: /nonexistent-dir/x.mcap: folder /nonexistent-dir does not exist",
            ),
            (
                &["record", "-o", "/nonexistent-dir/x.mcap"],
                "/nonexistent-dir",
            ),
            (&["sim", "--ros1", "--rate", "-1"], "--rate: must be 0"),
            (
                &["sim", "--ros1", "--cmd", "0.4,0"],
                "--cmd does not apply with --ros1",
            ),
            (
                &["sim", "--ros1", "-o", "x.png"],
                "-o/--output does not apply with --ros1",
            ),
        ];
        for (args, expected) in cases {
            let err = fails_without_master(args);
            assert!(err.contains(expected), "{args:?}: {err}");
        }
        // --rate only means something for the ROS node.
        let out = bfuse(&["sim", "--rate", "2"]);
        assert_eq!(out.status.code(), Some(2));
        assert!(String::from_utf8_lossy(&out.stderr).contains("--ros1"));
    }

    /// ROS 2's settings are checked before any DDS participant exists (this test never
    /// creates one: DDS multicasts, and tests run outside a loopback-only namespace).
    #[test]
    fn bad_ros2_settings_are_refused_before_joining_a_domain() {
        let controller = example("left-wall.json");
        let c = s(&controller);
        let cases: [(&[&str], (&str, &str), &str); 4] = [
            (
                &["drive", "--ros2", "--controller", c],
                ("ROS_DOMAIN_ID", "300"),
                "ROS_DOMAIN_ID: must be a whole number from 0 to 232, got \"300\"",
            ),
            (
                &["record", "--ros2", "-o", "x.mcap"],
                ("ROS_AUTOMATIC_DISCOVERY_RANGE", "OFF"),
                "ROS_AUTOMATIC_DISCOVERY_RANGE=OFF: bfuse would find no robot",
            ),
            (
                &["sim", "--ros2", "--start", "south"],
                ("ROS_AUTOMATIC_DISCOVERY_RANGE", "lan"),
                "expected SUBNET, LOCALHOST, OFF or SYSTEM_DEFAULT",
            ),
            (
                &["sim", "--ros2", "--cmd", "0.4,0"],
                ("ROS_DOMAIN_ID", "1"),
                "--cmd does not apply with --ros2",
            ),
        ];
        for (args, (key, value), expected) in cases {
            let out = Command::new(env!("CARGO_BIN_EXE_bfuse"))
                .args(args)
                .env_remove("ROS_MASTER_URI")
                .env(key, value)
                .output()
                .unwrap();
            let err = String::from_utf8_lossy(&out.stderr).into_owned();
            assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
            assert_eq!(err.trim_end().lines().count(), 1, "{err}");
            assert!(err.contains(expected), "{args:?}: {err}");
        }
        assert!(!Path::new("x.mcap").exists());
        // --ros1 and --ros2 exclude each other.
        let out = bfuse(&["sim", "--ros1", "--ros2"]);
        assert_eq!(out.status.code(), Some(2));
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
        let err = fails(&["demo", "--recoveries", "-1", "-o", "/tmp/never.mcap"]);
        assert!(err.contains("--recoveries: must be from 0 to 30"), "{err}");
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
mod demonstrations {
    use super::*;

    fn fixture(name: &str) -> String {
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../trace/tests/data")
            .join(name)
            .to_string_lossy()
            .into_owned()
    }

    /// The number after "duration: … s, " in `trace info`'s output.
    fn steps_in(info: &str) -> usize {
        let line = info.lines().find(|l| l.contains("duration:")).unwrap();
        let after = line.split(", ").nth(1).unwrap();
        after.split(' ').next().unwrap().parse().unwrap()
    }

    #[test]
    fn demo_all_writes_the_six_demonstrations_of_the_paper() {
        let dir = scratch("demo-all");
        let out = ok(&["demo", "--all", "--duration", "20", "-o", s(&dir)]);
        for style in ["left", "right", "centre"] {
            for sense in ["cw", "ccw"] {
                let file = dir.join(format!("{style}-{sense}.mcap"));
                let info = ok(&["trace", "info", s(&file)]);
                assert_eq!(steps_in(&info), 200, "{info}");
                assert!(info.contains("warnings: none"), "{info}");
            }
        }
        assert_eq!(out.matches(", 0 stalls").count(), 6, "{out}");
    }

    #[test]
    fn the_same_seed_gives_the_same_demonstration() {
        let dir = scratch("demo-seed");
        let (a, b, c) = (dir.join("a.mcap"), dir.join("b.mcap"), dir.join("c.mcap"));
        for (file, seed) in [(&a, "7"), (&b, "7"), (&c, "8")] {
            ok(&[
                "demo",
                "--style",
                "right",
                "--direction",
                "ccw",
                "--duration",
                "30",
                "--seed",
                seed,
                "-o",
                s(file),
            ]);
        }
        let read = |p: &Path| std::fs::read(p).unwrap();
        assert_eq!(read(&a), read(&b));
        assert_ne!(read(&a), read(&c));
    }

    #[test]
    fn a_demonstration_of_recoveries_marks_its_perturbations_and_learn_leaves_them_out() {
        let dir = scratch("demo-recoveries");
        let (plain, shown) = (dir.join("plain.mcap"), dir.join("shown.mcap"));
        let demo = |rate: &str, file: &Path| {
            ok(&[
                "demo",
                "--duration",
                "120",
                "--recoveries",
                rate,
                "-o",
                s(file),
            ])
        };
        let without = demo("0", &plain);
        assert!(!without.contains("recoveries shown"), "{without}");
        let with = demo("8", &shown);
        assert!(with.contains(", 0 stalls"), "{with}");
        let line = with
            .lines()
            .find(|l| l.contains("recoveries shown"))
            .unwrap();
        let episodes: usize = line.split_whitespace().nth(2).unwrap().parse().unwrap();
        assert!((4..=20).contains(&episodes), "{line}");
        let info = ok(&["trace", "info", s(&shown)]);
        assert!(info.contains("warnings: none"), "{info}");
        let learned = ok(&["learn", s(&shown), "-o", s(&dir.join("c.json"))]);
        assert!(
            learned.contains("driven by the teacher's perturbations"),
            "{learned}"
        );
        let plain_learned = ok(&["learn", s(&plain), "-o", s(&dir.join("p.json"))]);
        assert!(!plain_learned.contains("perturbations"), "{plain_learned}");
    }

    #[test]
    fn a_recorded_run_reads_back_and_renders() {
        let dir = scratch("record");
        let (trace, svg) = (dir.join("run.mcap"), dir.join("run.svg"));
        let controller = example("left-wall.json");
        let out = ok(&[
            "run",
            "--controller",
            s(&controller),
            "--duration",
            "30",
            "--record",
            s(&trace),
        ]);
        assert!(out.contains("recorded 300 steps"), "{out}");
        let info = ok(&["trace", "info", s(&trace)]);
        assert_eq!(steps_in(&info), 300, "{info}");
        assert!(
            info.contains("ground truth (simulated)") && info.contains("rear sonar ring"),
            "{info}"
        );
        ok(&["trace", "render", s(&trace), "-o", s(&svg)]);
        let text = std::fs::read_to_string(&svg).unwrap();
        assert!(
            text.contains("<svg") && text.contains("ROF"),
            "legend names the BACs"
        );
        // Regression (issue 35): a path showed neither its direction nor its end.
        assert!(
            text.contains("start (ring) and end (the robot, heading)"),
            "the way it went is marked"
        );
    }

    #[test]
    fn a_network_hand_over_is_recorded_as_a_goal_event() {
        let dir = scratch("goal-event");
        let trace = dir.join("lr.mcap");
        let controller = example("left-then-right.json");
        ok(&[
            "run",
            "--controller",
            s(&controller),
            "--start",
            "south",
            "--duration",
            "30",
            "--record",
            s(&trace),
        ]);
        let info = ok(&["trace", "info", s(&trace)]);
        assert!(info.contains("goal events: 1"), "{info}");
    }

    #[test]
    fn a_ros2_bag_from_a_real_robot_goes_in_with_its_topics() {
        let info = ok(&[
            "trace",
            "info",
            &fixture("corridor.db3"),
            "--scan-topic",
            "/base_scan",
            "--cmd-topic",
            "/teleop/cmd_vel",
        ]);
        assert_eq!(steps_in(&info), 60, "{info}");
        assert!(
            info.contains("sqlite3") && info.contains("laser beams beyond"),
            "{info}"
        );
        assert!(info.contains("mounted at (0.200, 0.000)"), "{info}");
        // Drawn without a map: a blank canvas around the odometry-free path is refused.
        let dir = scratch("bag-render");
        let e = fails(&[
            "trace",
            "render",
            &fixture("corridor-zstd.mcap"),
            "-o",
            s(&dir.join("x.svg")),
        ]);
        assert!(e.contains("pose"), "{e}");
    }

    /// The chunk records of an MCAP file's bytes, counted by walking its records (opcode,
    /// length, content) independently of any MCAP reader; a record cut short ends the walk.
    fn mcap_chunks(bytes: &[u8]) -> usize {
        const CHUNK: u8 = 0x06;
        let mut at = 8; // the magic
        let mut chunks = 0;
        while at + 9 <= bytes.len() {
            let length = u64::from_le_bytes(bytes[at + 1..at + 9].try_into().unwrap()) as usize;
            let Some(end) = (at + 9).checked_add(length).filter(|&e| e <= bytes.len()) else {
                break;
            };
            chunks += usize::from(bytes[at] == CHUNK);
            at = end;
        }
        chunks
    }

    #[test]
    fn a_killed_recording_loses_at_most_its_last_second() {
        use std::process::Stdio;
        let dir = scratch("kill");
        let file = dir.join("killed.mcap");
        let mut child = Command::new(env!("CARGO_BIN_EXE_bfuse"))
            .args(["demo", "--duration", "3000", "-o", s(&file)])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        // Wait (generously) until several seconds of trace are on disk; then freeze the
        // recorder, so that what is on disk is exactly what it had written, and kill it.
        let deadline = std::time::Instant::now() + std::time::Duration::from_secs(60);
        while std::time::Instant::now() < deadline
            && std::fs::metadata(&file).map_or(0, |m| m.len()) < 400_000
        {
            std::thread::yield_now();
        }
        let stopped = Command::new("kill")
            .args(["-STOP", &child.id().to_string()])
            .status()
            .unwrap();
        assert!(stopped.success());
        let on_disk = std::fs::read(&file).unwrap();
        child.kill().unwrap();
        let status = child.wait().unwrap();
        assert!(
            !status.success(),
            "the recording was still running when killed"
        );
        assert!(
            on_disk.len() >= 400_000,
            "the recording never reached 400 kB"
        );
        assert_eq!(
            std::fs::read(&file).unwrap(),
            on_disk,
            "a frozen recorder wrote on"
        );
        let out = bfuse(&["trace", "info", s(&file)]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(
            stderr.contains("warning") && stderr.contains("ends early"),
            "{stderr}"
        );
        // Every chunk on disk is read back, and a chunk holds one second (10 steps): what a
        // kill loses is the open chunk, at most the last second.
        let chunks = mcap_chunks(&on_disk);
        let steps = steps_in(&String::from_utf8_lossy(&out.stdout));
        assert!(chunks >= 5, "{chunks} chunks");
        assert_eq!(
            steps,
            10 * chunks,
            "{steps} steps read from {chunks} chunks"
        );
        // The recorder closes a chunk every second of trace time, so a finished recording
        // has one chunk a second too (its last one may be shorter).
        let whole = dir.join("whole.mcap");
        ok(&["demo", "--duration", "7", "-o", s(&whole)]);
        assert_eq!(mcap_chunks(&std::fs::read(&whole).unwrap()), 7);
    }

    #[test]
    fn a_person_driven_demonstration_is_a_good_trace_with_analog_commands() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/person-left-cw.mcap");
        let info = ok(&["trace", "info", s(&path)]);
        assert!(
            steps_in(&info) > 500 && info.contains("warnings: none"),
            "{info}"
        );
        let bytes = std::fs::read(&path).unwrap();
        let trace = trace::read_trace(&bytes, &trace::ReadOptions::default()).unwrap();
        // Keys were ramped into headings: many distinct turn rates, and headings between
        // the three a bang-bang keyboard would give (0°, ±90°).
        let heading_map = robot::HeadingMap::for_limits(&robot::DriveLimits::default());
        let headings: Vec<f64> = trace
            .steps
            .iter()
            .map(|s| {
                heading_map
                    .heading_from_omega(s.command.omega)
                    .to_degrees()
                    .abs()
            })
            .collect();
        let between = headings.iter().filter(|h| **h > 5.0 && **h < 85.0).count();
        let mut distinct: Vec<u64> = trace
            .steps
            .iter()
            .map(|s| s.command.omega.to_bits())
            .collect();
        distinct.sort_unstable();
        distinct.dedup();
        assert!(
            between >= 30 && distinct.len() >= 30,
            "{between} in between, {} distinct",
            distinct.len()
        );
        // The person kept the left wall nearer than the right one.
        let first = trace.steps.first().unwrap().ground_truth.unwrap();
        let last = trace.steps.last().unwrap().ground_truth.unwrap();
        assert!(
            first.x > 10.0 && last.y > 5.0,
            "drove west, then north: {first:?} → {last:?}"
        );
    }

    #[test]
    fn teleop_needs_a_terminal_and_says_so() {
        let dir = scratch("teleop");
        let e = fails(&["teleop", "-o", s(&dir.join("t.mcap"))]);
        assert!(e.contains("terminal"), "{e}");
        assert!(
            !dir.join("t.mcap").exists(),
            "a refused start leaves no file"
        );
    }

    /// The whole correction session as a person has it: in a terminal (a pseudo-terminal
    /// from util-linux's `script`), the controller drives, an arrow key takes over, q saves;
    /// the trace marks the takeover and learning pools it with a demonstration.
    #[test]
    fn a_person_takes_over_a_controller_in_the_terminal_and_the_correction_is_learned() {
        use std::io::{BufRead, BufReader, Write};
        use std::process::Stdio;
        use std::sync::mpsc;
        use std::time::Duration;
        let dir = scratch("teleop-correct");
        let trace = dir.join("t.mcap");
        let controller = example("left-wall.json");
        let quote = |p: &Path| format!("'{}'", s(p).replace('\'', r"'\''"));
        let session = format!(
            "{} teleop --controller {} --no-view --max-duration 60 -o {}",
            quote(Path::new(env!("CARGO_BIN_EXE_bfuse"))),
            quote(&controller),
            quote(&trace)
        );
        let mut child = Command::new("script")
            .args([
                "--quiet",
                "--flush",
                "--return",
                "--command",
                &session,
                "/dev/null",
            ])
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("util-linux's script runs (it gives teleop a terminal)");
        // The status lines arrive once a second; the test acts on them, never on a timer.
        let (lines, seen) = mpsc::channel();
        let stdout = child.stdout.take().unwrap();
        std::thread::spawn(move || {
            for line in BufReader::new(stdout).split(b'\n').map_while(Result::ok) {
                if lines
                    .send(String::from_utf8_lossy(&line).into_owned())
                    .is_err()
                {
                    break;
                }
            }
        });
        let mut keys = child.stdin.take().unwrap();
        let wait_for = |what: &str| {
            loop {
                let line = seen
                    .recv_timeout(Duration::from_secs(30))
                    .unwrap_or_else(|e| panic!("no status line saying {what:?}: {e}"));
                if line.contains(what) {
                    return line;
                }
            }
        };
        wait_for("driving: learned controller");
        keys.write_all(b"\x1b[D").unwrap(); // ←: steer left, which takes over
        keys.flush().unwrap();
        let line = wait_for("driving: you");
        assert!(line.contains("φ +"), "steering left: {line}");
        keys.write_all(b"q").unwrap();
        keys.flush().unwrap();
        let rest: Vec<String> = seen.iter().collect();
        let status = child.wait().unwrap();
        assert!(status.success(), "{rest:?}");
        assert!(
            rest.iter().any(|l| l.contains("1 takeover recorded")),
            "{rest:?}"
        );
        let demo = dir.join("demo.mcap");
        ok(&[
            "demo",
            "--style",
            "left",
            "--direction",
            "cw",
            "--duration",
            "30",
            "-o",
            s(&demo),
        ]);
        let out = ok(&[
            "learn",
            s(&demo),
            s(&trace),
            "--types",
            "AOS,AO",
            "-o",
            s(&dir.join("c.json")),
        ]);
        // Only the steps the person drove (about a second, until q) are learned from the
        // correction; the controller's steps before them are its lead-in.
        let learned = out
            .lines()
            .find_map(|l| l.trim_start().strip_prefix(&format!("{}: ", s(&trace))))
            .and_then(|l| l.split(' ').next()?.parse::<usize>().ok())
            .unwrap_or_else(|| panic!("{out}"));
        let recorded = ok(&["trace", "info", s(&trace)]);
        assert!(recorded.contains("/bfuse/events"), "{recorded}");
        assert!(
            (1..=40).contains(&learned),
            "{learned} steps learned from the correction: {out}"
        );
    }

    #[test]
    fn a_reader_that_stops_early_is_not_a_crash() {
        use std::process::Stdio;
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/person-left-cw.mcap");
        let mut child = Command::new(env!("CARGO_BIN_EXE_bfuse"))
            .args(["trace", "info", s(&path)])
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        // Close the pipe before bfuse has read the trace, as `| head -c 0` would.
        drop(child.stdout.take());
        let out = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!err.contains("panicked"), "{err}");
    }

    #[test]
    fn bad_traces_and_choices_are_one_line_errors() {
        let dir = scratch("bad-trace");
        let text = dir.join("notes.mcap");
        std::fs::write(&text, "hello").unwrap();
        let e = fails(&["trace", "info", s(&text)]);
        assert!(e.contains("notes.mcap") && e.contains("not a trace"), "{e}");
        // Regression: the bytes were printed as `[68, 65, …]`, hex without a marker.
        assert!(
            e.contains("starts with the bytes 0x68 0x65 0x6c 0x6c 0x6f, \"hello\" as text"),
            "{e}"
        );
        let e = fails(&["demo", "--all", "-o", s(&text)]);
        // Regression: "File exists (os error 17)", where other commands name the file.
        assert!(e.contains("notes.mcap: is a file, not a folder"), "{e}");
        let e = fails(&["trace", "info", &fixture("corridor.db3")]);
        assert!(e.contains("/scan") && e.contains("--scan-topic"), "{e}");
        let e = fails(&["demo", "--style", "diagonal", "-o", s(&dir.join("x.mcap"))]);
        assert!(e.contains("--style") && e.contains("diagonal"), "{e}");
        let e = fails(&["demo", "--direction", "up", "-o", s(&dir.join("x.mcap"))]);
        assert!(e.contains("--direction"), "{e}");
        let e = fails(&["demo", "-o", s(&dir)]);
        assert!(e.contains("--all"), "{e}");
        let e = fails(&[
            "trace",
            "info",
            &fixture("corridor-zstd.mcap"),
            "--laser-offset",
            "1",
        ]);
        assert!(e.contains("--laser-offset"), "{e}");
    }
}

mod learning {
    use super::*;

    /// `learn --estimator` takes the sweep's names, in any case: pf-gauss is the filter
    /// with the Gaussian likelihood, byte for byte.
    #[test]
    fn learn_takes_the_sweep_s_estimator_names() {
        let dir = scratch("learn-names");
        let bag = bag();
        let learned = |name: &str, more: &[&str]| {
            let out = dir.join(format!("{name}-{}.json", more.len()));
            let mut args = vec!["learn", &bag, "--types", "AOS,ROT", "--seed", "1"];
            args.extend_from_slice(&["--estimator", name, "-o", s(&out)]);
            args.extend_from_slice(more);
            ok(&args);
            std::fs::read(out).unwrap()
        };
        let gauss = learned("PF-Gauss", &[]);
        assert_eq!(gauss, learned("pf", &["--likelihood", "gaussian"]));
        assert_ne!(
            gauss,
            learned("pf", &[]),
            "the paper's likelihood learns otherwise"
        );
        let e = fails(&["learn", &bag, "--estimator", "kalman", "-o", "x.json"]);
        assert!(e.contains("expected pf, pf-gauss, ls or nm"), "{e}");
    }

    #[test]
    fn a_demonstration_learns_into_a_controller_that_runs() {
        let dir = scratch("learn");
        let (demo, controller, report) = (
            dir.join("left.mcap"),
            dir.join("left.json"),
            dir.join("report.json"),
        );
        ok(&[
            "demo",
            "--style",
            "left",
            "--direction",
            "cw",
            "--duration",
            "120",
            "-o",
            s(&demo),
        ]);
        let out = ok(&[
            "learn",
            s(&demo),
            "--types",
            "ROF,AOS,AO",
            "--estimator",
            "pf",
            "--seed",
            "1",
            "-o",
            s(&controller),
            "--report",
            s(&report),
        ]);
        assert!(
            out.contains("particle filter") && out.contains("ROF+AOS_L+AOS_R+AO_L"),
            "{out}"
        );
        let json: serde_json::Value =
            serde_json::from_slice(&std::fs::read(&report).unwrap()).unwrap();
        let bac = &json["nodes"][0]["bacs"][0];
        assert!(bac["steps"].as_u64().unwrap() > 100, "{json}");
        assert!(
            bac["heading_error_median_deg"].as_f64().unwrap() < 10.0,
            "{json}"
        );
        assert!(
            bac["weights"][0]["spread"].as_f64().is_some(),
            "the filter reports its spread"
        );
        let run = ok(&[
            "run",
            "--controller",
            s(&controller),
            "--duration",
            "60",
            "--start",
            "south",
        ]);
        // The file is a controller `run` drives (how well learning pays off is the learn
        // crate's to prove).
        assert!(run.contains("m in 60.0 s"), "{run}");
        for estimator in ["ls", "nm"] {
            let out = ok(&[
                "learn",
                s(&demo),
                "--types",
                "AOS,AO",
                "--estimator",
                estimator,
                "-o",
                s(&controller),
            ]);
            assert!(out.contains("wrote"), "{out}");
        }
    }

    #[test]
    fn real_robot_bags_ros2_and_ros1_learn_with_their_topics() {
        let dir = scratch("learn-bag");
        for file in ["corridor.db3", "corridor-bz2.bag"] {
            let bag = Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("../trace/tests/data")
                .join(file);
            let out = ok(&[
                "learn",
                s(&bag),
                "--scan-topic",
                "/base_scan",
                "--cmd-topic",
                "/teleop/cmd_vel",
                "--types",
                "AOS,ROT",
                "-o",
                s(&dir.join("c.json")),
            ]);
            assert!(out.contains("60 steps learned from"), "{file}: {out}");
        }
    }

    /// Issue 15: `--hysteresis` reaches the controller file and the BACs learned from.
    #[test]
    fn learn_hysteresis_is_written_into_the_controller_and_moves_steps_between_bacs() {
        let dir = scratch("learn-hysteresis");
        let demo = dir.join("centre.mcap");
        ok(&[
            "demo",
            "--style",
            "centre",
            "--direction",
            "cw",
            "--duration",
            "120",
            "-o",
            s(&demo),
        ]);
        let learned = |hysteresis: &str| {
            let (controller, report) = (
                dir.join(format!("c-{hysteresis}.json")),
                dir.join(format!("r-{hysteresis}.json")),
            );
            ok(&[
                "learn",
                s(&demo),
                "--estimator",
                "ls",
                "--hysteresis",
                hysteresis,
                "-o",
                s(&controller),
                "--report",
                s(&report),
            ]);
            let read = |path: &Path| -> serde_json::Value {
                serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap()
            };
            let steps: Vec<(String, u64)> = read(&report)["nodes"]
                .as_array()
                .unwrap()
                .iter()
                .flat_map(|n| n["bacs"].as_array().unwrap())
                .map(|b| (b["bac"].to_string(), b["steps"].as_u64().unwrap()))
                .collect();
            (read(&controller)["hysteresis_m"].as_f64(), steps)
        };
        let (off, steps_off) = learned("0");
        let (on, steps_on) = learned("0.3");
        assert_eq!(off, Some(0.0));
        assert_eq!(on, Some(0.3));
        assert_ne!(steps_off, steps_on, "the band moves steps between BACs");
        let out = dir.join("bad.json");
        for (hysteresis, dmax) in [("-0.1", "2"), ("2", "2"), ("2.5", "2"), ("NaN", "2")] {
            let flag = format!("--hysteresis={hysteresis}");
            let e = fails(&["learn", s(&demo), "--dmax", dmax, &flag, "-o", s(&out)]);
            assert!(
                e.contains("--hysteresis") && e.contains(hysteresis),
                "{hysteresis}: {e}"
            );
        }
        assert!(!out.exists());
        // The band is held below the experiment's own dmax, not the paper's.
        for command in ["sweep", "reproduce"] {
            let folder = dir.join(command);
            for (flags, named) in [
                (["--dmax", "2", "--hysteresis", "2"], "--hysteresis"),
                (["--dmax", "1.5", "--hysteresis", "1.5"], "--hysteresis"),
                (["--dmax", "0", "--hysteresis", "0"], "--dmax"),
                (["--dmax", "inf", "--hysteresis", "0"], "--dmax"),
            ] {
                let mut line = vec![command, "--quick", "-o", s(&folder)];
                line.extend(flags);
                let e = fails(&line);
                assert!(e.contains(named), "{line:?}: {e}");
            }
        }
    }

    /// Issue 28/29: `--dmax auto` fits dmax by blocked cross-validation on the demonstration,
    /// prints the curve with its choice, and writes the choice into the controller and the
    /// report; the same seed gives the same choice.
    #[test]
    fn learn_dmax_auto_prints_the_cross_validation_curve_and_writes_its_choice() {
        let dir = scratch("learn-dmax-auto");
        let demo = dir.join("left.mcap");
        ok(&["demo", "--duration", "300", "-o", s(&demo)]);
        let (controller, report) = (dir.join("c.json"), dir.join("r.json"));
        let args = [
            "learn",
            s(&demo),
            "--types",
            "ROF,AOS,AO",
            "--dmax",
            "auto",
            "-o",
            s(&controller),
            "--report",
            s(&report),
        ];
        let out = ok(&args);
        let curve: Vec<&str> = out.lines().filter(|l| l.starts_with("  dmax ")).collect();
        assert_eq!(curve.len(), 9, "{out}");
        let chosen: Vec<&&str> = curve.iter().filter(|l| l.ends_with("← chosen")).collect();
        assert_eq!(chosen.len(), 1, "{out}");
        let field = |line: &str, n: usize| -> f64 {
            let word = line.split_whitespace().nth(n).unwrap();
            word.trim_end_matches(['°', ':']).parse().unwrap()
        };
        let metres = field(chosen[0], 1);
        // The paper's 2 m, unless the chosen one gains more than a standard error on it; and
        // then no other gains more.
        let (gain, se) = (field(chosen[0], 9), field(chosen[0], 11));
        assert!(metres == 2.0 || gain > se, "{out}");
        assert!(
            curve
                .iter()
                .filter(|l| field(l, 9) > field(l, 11))
                .all(|l| field(l, 9) <= gain),
            "{out}"
        );
        let read = |path: &Path| -> serde_json::Value {
            serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap()
        };
        assert_eq!(read(&controller)["dmax_m"].as_f64(), Some(metres));
        let fit = &read(&report)["dmax_fit"];
        assert_eq!(fit["chosen"].as_f64(), Some(metres), "{fit}");
        assert_eq!(fit["curve"].as_array().unwrap().len(), 9);
        assert_eq!(ok(&args), out, "same seed, same choice");
        // Without it the report has no fit, and a bad value is a one-line error.
        let plain = ok(&[
            "learn",
            s(&demo),
            "--types",
            "ROF,AOS,AO",
            "-o",
            s(&controller),
        ]);
        assert!(!plain.contains("cross-validation"), "{plain}");
        let e = fails(&["learn", s(&demo), "--dmax", "fast", "-o", s(&controller)]);
        assert!(
            e.contains("--dmax") && e.contains("expected metres, auto or steady"),
            "{e}"
        );
    }

    /// Issue 29: `--dmax steady` counts the demonstration's BAC runs at each dmax from 2 to
    /// 3 m and keeps the paper's 2 m unless another has a quarter fewer; a centre follower
    /// in the 4 m office, whose walls are at 2 m, gets another.
    #[test]
    fn learn_dmax_steady_prints_the_bac_runs_and_moves_a_centre_follower_off_its_walls() {
        let dir = scratch("learn-dmax-steady");
        let (demo, controller, report) =
            (dir.join("c.mcap"), dir.join("c.json"), dir.join("r.json"));
        ok(&[
            "demo",
            "--style",
            "centre",
            "--duration",
            "120",
            "-o",
            s(&demo),
        ]);
        let out = ok(&[
            "learn",
            s(&demo),
            "--dmax",
            "steady",
            "-o",
            s(&controller),
            "--report",
            s(&report),
        ]);
        let counts: Vec<(f64, usize)> = out
            .lines()
            .filter(|l| l.starts_with("  dmax "))
            .map(|l| {
                let words: Vec<&str> = l.split_whitespace().collect();
                (words[1].parse().unwrap(), words[3].parse().unwrap())
            })
            .collect();
        assert_eq!(counts.len(), 5, "{out}");
        let chosen = out.lines().find(|l| l.ends_with("← chosen")).unwrap();
        let metres: f64 = chosen.split_whitespace().nth(1).unwrap().parse().unwrap();
        assert_ne!(metres, 2.0, "{out}");
        let fewest = counts.iter().map(|c| c.1).min().unwrap();
        assert!(counts.contains(&(metres, fewest)), "{out}");
        assert!(4 * fewest <= 3 * counts[0].1, "{out}");
        let read = |path: &Path| -> serde_json::Value {
            serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap()
        };
        assert_eq!(read(&controller)["dmax_m"].as_f64(), Some(metres));
        assert_eq!(
            read(&report)["dmax_steady"]["chosen"].as_f64(),
            Some(metres)
        );
    }

    #[test]
    fn bad_learning_choices_are_one_line_errors() {
        let dir = scratch("learn-bad");
        let bag =
            Path::new(env!("CARGO_MANIFEST_DIR")).join("../trace/tests/data/corridor-zstd.mcap");
        let out = dir.join("c.json");
        for (flag, value, needle) in [
            ("--types", "ROF,XYZ", "XYZ"),
            ("--estimator", "magic", "--estimator"),
            ("--particles", "0", "--particles"),
            ("--sigma", "-1", "--sigma"),
            ("--resampling", "lottery", "--resampling"),
        ] {
            let e = fails(&["learn", s(&bag), flag, value, "-o", s(&out)]);
            assert!(e.contains(needle), "{flag} {value}: {e}");
        }
        // Regression (issue 35): a million particles were taken without a word.
        let slow = bfuse(&["learn", s(&bag), "--particles", "3000", "-o", s(&out)]);
        let err = String::from_utf8_lossy(&slow.stderr);
        assert!(slow.status.success(), "{err}");
        assert!(
            err.contains("warning: --particles 3000 is 10 times the default 300"),
            "{err}"
        );
    }
}

mod teaching {
    use super::*;

    #[test]
    fn teach_writes_its_traces_and_learn_on_them_gives_the_same_controller() {
        let dir = scratch("teach");
        let out = ok(&[
            "teach",
            "--style",
            "centre",
            "--direction",
            "cw",
            "--rounds",
            "1",
            "--seed",
            "1",
            "-o",
            s(&dir),
        ]);
        assert!(out.contains("round 0: the teacher took over "), "{out}");
        assert!(out.contains("round 1: the teacher took over "), "{out}");
        let mut traces: Vec<PathBuf> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.to_string_lossy().contains("correction-r1-"))
            .collect();
        traces.sort();
        assert!(!traces.is_empty(), "{out}");
        let again = dir.join("again.json");
        let report = dir.join("again-report.json");
        let mut args = vec![
            "learn".to_string(),
            s(&dir.join("demonstration.mcap")).to_string(),
        ];
        args.extend(traces.iter().map(|p| s(p).to_string()));
        args.extend(["--seed", "1", "-o", s(&again), "--report", s(&report)].map(String::from));
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let learned = ok(&args);
        assert!(
            learned.contains("lead-in before takeovers left out"),
            "{learned}"
        );
        assert_eq!(
            std::fs::read_to_string(&again).unwrap(),
            std::fs::read_to_string(dir.join("controller.json")).unwrap()
        );
        let report: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
        assert_eq!(report["traces"].as_array().unwrap().len(), 1 + traces.len());
        let rounds: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("rounds.json")).unwrap())
                .unwrap();
        assert_eq!(rounds.as_array().unwrap().len(), 2);
    }

    #[test]
    fn bad_teaching_settings_get_one_line_each() {
        let dir = scratch("teach-bad");
        let base = [
            "teach",
            "--style",
            "left",
            "--direction",
            "cw",
            "-o",
            s(&dir),
        ];
        let with = |extra: &[&str]| {
            let mut a = base.to_vec();
            a.extend_from_slice(extra);
            fails(&a)
        };
        assert!(with(&["--budget", "0"]).contains("--budget"));
        assert!(with(&["--budget", "nan"]).contains("--budget"));
        assert!(with(&["--rounds", "99"]).contains("--rounds: at most 20"));
        assert!(with(&["--types", "ROF,XYZ"]).contains("--types"));
        assert!(with(&["--estimator", "magic"]).contains("--estimator"));
        assert!(with(&["--dmax", "0"]).contains("--dmax"));
        assert!(with(&["--recoveries", "99"]).contains("--recoveries"));
    }

    /// Issue 29: `teach` takes the remedies `reproduce` takes.
    #[test]
    fn teach_fits_dmax_and_shows_recoveries_when_asked() {
        let dir = scratch("teach-remedies");
        let out = ok(&[
            "teach",
            "--style",
            "left",
            "--direction",
            "cw",
            "--rounds",
            "0",
            "--dmax",
            "auto",
            "--recoveries",
            "8",
            "-o",
            s(&dir),
        ]);
        assert!(
            out.contains("dmax chosen on the demonstration (--dmax auto): "),
            "{out}"
        );
        let learned = ok(&[
            "learn",
            s(&dir.join("demonstration.mcap")),
            "-o",
            s(&dir.join("again.json")),
        ]);
        assert!(
            learned.contains("driven by the teacher's perturbations"),
            "{learned}"
        );
    }

    #[test]
    fn learning_from_several_traces_says_how_many_steps_each_gave() {
        let dir = scratch("pool");
        let (a, b) = (dir.join("a.mcap"), dir.join("b.mcap"));
        for (path, seed) in [(&a, "1"), (&b, "2")] {
            ok(&[
                "demo",
                "--style",
                "left",
                "--direction",
                "cw",
                "--duration",
                "40",
                "--seed",
                seed,
                "-o",
                s(path),
            ]);
        }
        let out = ok(&[
            "learn",
            s(&a),
            s(&b),
            "--types",
            "AOS,AO",
            "-o",
            s(&dir.join("c.json")),
        ]);
        assert!(
            out.contains(&format!("{}: 400 steps learned from", s(&a))),
            "{out}"
        );
        assert!(
            out.contains(&format!("{}: 400 steps learned from", s(&b))),
            "{out}"
        );
        assert!(out.contains("steps per trace: "), "{out}");
    }
}

mod experiment {
    use super::*;

    fn lines(path: &Path) -> Vec<String> {
        std::fs::read_to_string(path)
            .unwrap()
            .lines()
            .map(str::to_string)
            .collect()
    }

    /// The text of the report's section `## {heading}`, up to the next.
    fn section(report: &str, heading: &str) -> String {
        let start = report
            .find(&format!("## {heading}\n"))
            .unwrap_or_else(|| panic!("no section {heading:?}"));
        let rest = &report[start + 3..];
        rest[..rest.find("\n## ").unwrap_or(rest.len())].to_string()
    }

    #[test]
    fn reproduce_quick_writes_the_report_with_the_paper_s_figures_beside_ours() {
        let dir = scratch("reproduce");
        let out = ok(&["reproduce", "--quick", "-o", s(&dir)]);
        assert!(out.contains("186 controllers run now"), "{out}");
        for f in [
            "report.md",
            "index.html",
            "results.csv",
            "results.json",
            "trajectories.svg",
            "trajectories.png",
        ] {
            assert!(dir.join(f).exists(), "{f} missing");
        }
        let report = std::fs::read_to_string(dir.join("report.md")).unwrap();
        for needle in [
            "Table I",
            "Cohen's kappa",
            "the paper's",
            "1.41 / 3.13",
            "quick subset",
            "cargo run --release -p bfuse -- reproduce -o",
        ] {
            assert!(report.contains(needle), "{needle} missing from the report");
        }
        // Issue 28: every demonstration's route and the teacher's ceiling from the judge's
        // starts, beside the controllers' counts (the office's teacher passes every
        // wall-following run from the quick starts).
        let routes = report
            .split("## Routes and the teacher's ceiling")
            .nth(1)
            .expect("the routes section");
        for row in [
            "| left-cw | loop tour-cw (112 m) | 5 of 5 | ",
            "| right-ccw | loop tour-ccw (112 m) | 5 of 5 | not swept |",
        ] {
            assert!(routes.contains(row), "{row} missing: {routes}");
        }
        let html = std::fs::read_to_string(dir.join("index.html")).unwrap();
        assert!(html.starts_with("<!doctype html>") && html.contains("<table>"));
        assert!(
            std::fs::read_to_string(dir.join("trajectories.svg"))
                .unwrap()
                .starts_with("<svg")
        );
        assert_eq!(
            &std::fs::read(dir.join("trajectories.png")).unwrap()[..4],
            b"\x89PNG"
        );
        let csv = lines(&dir.join("results.csv"));
        assert_eq!(csv.len(), 1 + 186);
        let json: serde_json::Value =
            serde_json::from_slice(&std::fs::read(dir.join("results.json")).unwrap()).unwrap();
        assert_eq!(json.as_array().unwrap().len(), 186);
        recount::report_matches_its_results(&report, &json);
        // Issue 15: the report names its world and classifies every stalled run.
        assert!(report.contains("World: `office`, the built-in office with **4 m corridors**"));
        assert!(
            !report.contains("Precondition hysteresis"),
            "off by default"
        );
        assert!(report.contains("## Why runs stalled"), "{report}");
        let stalls = lines(&dir.join("stalls.csv"));
        assert!(stalls[0].starts_with("demo,types,run,"));
        let stalled_runs = json
            .as_array()
            .unwrap()
            .iter()
            .flat_map(|c| c["runs"].as_array().unwrap())
            .filter(|r| {
                r["reasons"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .any(|x| x == "stall")
            })
            .count();
        assert_eq!(stalls.len(), 1 + stalled_runs, "one case per stalled run");
        // Issue 35: the bottom line opens with a verdict per claim of the paper, and the
        // terminal output ends with the same sentences.
        let bottom = section(&report, "The bottom line").replace("**", "");
        let claims: Vec<&str> = out
            .split("the paper's claims, as this run finds them:\n")
            .nth(1)
            .expect("reproduce ends with the paper's claims")
            .lines()
            .collect();
        assert_eq!(claims.len(), 5, "{out}");
        for claim in &claims {
            assert!(
                claim.contains("reproduced — ") || claim.contains("not tested — "),
                "{claim}"
            );
            assert!(
                bottom.contains(claim),
                "{claim} not in the bottom line:\n{bottom}"
            );
        }
        assert!(!bottom.contains("teaching"), "{bottom}");
        // Regression: the teacher was said to agree with the paper "by construction" beside
        // its own figures that do not.
        let walls = section(&report, "Wall distances (MLW / MRW)");
        assert!(!walls.contains("by construction"), "{walls}");
        assert!(walls.contains("only part of it is calibrated"), "{walls}");
        assert!(
            walls.contains("differ from the paper's by more than 0.3 m: left-cw MRW"),
            "{walls}"
        );
        // A rerun finds everything cached and reports the same results.
        let again = ok(&["reproduce", "--quick", "-o", s(&dir)]);
        assert!(again.contains("0 controllers run now"), "{again}");
        assert_eq!(lines(&dir.join("results.csv")), csv);
        // Regression: with --rounds the opening did not mention the teaching.
        ok(&[
            "reproduce",
            "--quick",
            "--rounds",
            "1",
            "--budget",
            "1",
            "-o",
            s(&dir),
        ]);
        let taught = std::fs::read_to_string(dir.join("report.md")).unwrap();
        let bottom = section(&taught, "The bottom line");
        assert!(
            bottom.contains("taught by correction for 1 round (`--rounds 1`): its successful subsets went left-cw from"),
            "{bottom}"
        );
        assert!(taught.contains("| 0 rounds: the paper's protocol | after 1 round |"));
        // Regression: taught on top of `--method bfuse`, the untaught column was called the
        // paper's protocol.
        let bfuse = scratch("reproduce-bfuse-rounds");
        let flags = ["--method", "bfuse", "--rounds", "1", "--budget", "1"];
        quick_report_says(
            &bfuse,
            &flags,
            &["| 0 rounds: learned with --dmax steady | after 1 round |"],
        );
        // The report holds the demonstrations it learned from, and `demo --all` with the
        // same seed records the same: both learn into the same controller.
        let demos = scratch("demos-of-reproduce");
        ok(&["demo", "--all", "-o", s(&demos)]);
        let learned = |trace: PathBuf| {
            let out = trace.with_extension("json");
            ok(&["learn", s(&trace), "--types", "ROF,AOS,AO", "-o", s(&out)]);
            std::fs::read_to_string(out).unwrap()
        };
        // The plots, linked from report.md, inline in index.html, with a PNG beside each.
        for plot in [
            "success-by-size",
            "type-effect",
            "weights",
            "convergence",
            "held-out",
        ] {
            assert!(
                report.contains(&format!("({plot}.svg)")),
                "{plot} not linked"
            );
            let png = std::fs::read(dir.join(format!("{plot}.png"))).unwrap();
            assert_eq!(&png[..4], b"\x89PNG", "{plot}");
        }
        assert!(
            html.matches("<figure><svg").count() == 6 && !html.contains("<img"),
            "every figure inline"
        );
        for name in ["left-cw", "centre-cw"] {
            let file = format!("{name}.mcap");
            assert_eq!(
                learned(dir.join("demos").join(&file)),
                learned(demos.join(&file)),
                "{name}"
            );
        }
    }

    /// Runs `reproduce --quick` with `flags` into `dir`, and checks that its report.md
    /// holds every one of `lines`.
    fn quick_report_says(dir: &Path, flags: &[&str], lines: &[&str]) {
        ok(&[&["reproduce", "--quick"], flags, &["-o", s(dir)]].concat());
        let report = std::fs::read_to_string(dir.join("report.md")).unwrap();
        for needle in lines {
            assert!(report.contains(needle), "{needle} missing: {report}");
        }
    }

    /// A refused flag costs nothing: `reproduce` checks them all, and loads the transfer world,
    /// before it makes its folder or runs anything.
    #[test]
    fn reproduce_checks_every_flag_before_it_makes_its_folder() {
        let dir = scratch("reproduce-refused");
        let unannotated = vendored_copy(&dir, "hospital_section");
        let missing = dir.join("missing.yaml");
        let out = dir.join("never");
        let cases: [(&[&str], &str); 11] = [
            (&["--method", "best"], "--method: expected paper or bfuse"),
            (&["--remedies", "--recoveries", "2"], "--remedies"),
            (&["--method", "bfuse", "--dmax", "2.5"], "--method"),
            (&["--dmax", "0"], "--dmax"),
            (&["--hysteresis", "5"], "--hysteresis"),
            (&["--recoveries", "31"], "--recoveries"),
            (&["--estimator", "nope"], "nope"),
            (&["--threads", "0"], "--threads"),
            (&["--transfer-world", s(&missing)], "--transfer-world"),
            (&["--transfer-world", s(&unannotated)], "annotate"),
            (&["--world", s(&unannotated)], "--world"),
        ];
        for (flags, named) in cases {
            let err = fails(&[&["reproduce", "--quick"], flags, &["-o", s(&out)]].concat());
            assert!(err.contains(named), "{flags:?}: {err}");
            assert!(!out.exists(), "{flags:?} left a folder");
        }
    }

    /// Issue 16, item 5: the transfer section judges the teacher's own run in the other world
    /// too, and says for which demonstrations the judge does not pass it there (in
    /// `hospital_section` with seed 7, centre-cw, whose teacher's run is shown as right),
    /// beside how their controllers failed.
    #[test]
    fn transfer_says_where_the_judge_does_not_pass_the_teacher_s_own_run() {
        let dir = scratch("reproduce-transfer");
        let yaml = vendored_copy(&dir, "hospital_section");
        ok(&["world", "annotate", s(&yaml)]);
        let report_dir = dir.join("report");
        quick_report_says(
            &report_dir,
            &["--transfer-world", s(&yaml), "--seed", "7"],
            &[
                "## Transfer: learned in office, judged in hospital_section",
                "| failed runs there, by first reason | the teacher's own run there judged a success |",
            ],
        );
        let report = std::fs::read_to_string(report_dir.join("report.md")).unwrap();
        let section = report.split("## Transfer").nth(1).unwrap();
        let named = "In hospital_section the judge does not pass the scripted teacher's own run of";
        let row = |demo: &str| -> Vec<String> {
            let line = section
                .lines()
                .find(|l| l.starts_with(&format!("| {demo} |")))
                .unwrap_or_else(|| panic!("no {demo} row: {section}"));
            line.trim_matches('|')
                .split('|')
                .map(|c| c.trim().to_string())
                .collect()
        };
        // Where the teacher's own run there fails, the section names the demonstration.
        let failing: Vec<&str> = ["left-cw", "centre-cw"]
            .into_iter()
            .filter(|demo| row(demo)[5].starts_with("no: "))
            .collect();
        for demo in ["left-cw", "centre-cw"] {
            let verdict = &row(demo)[5];
            assert!(verdict == "yes" || verdict.starts_with("no: "), "{verdict}");
        }
        match section.lines().find(|l| l.starts_with(named)) {
            Some(line) => assert!(
                !failing.is_empty() && failing.iter().all(|d| line.contains(d)),
                "{line} / {failing:?}"
            ),
            None => assert!(failing.is_empty(), "{failing:?} not named: {section}"),
        }
        let left = row("left-cw");
        // The first reasons count every failed run of the controllers judged there.
        let learned: usize = left[1].parse().unwrap();
        let transferred: usize = left[2].parse().unwrap();
        let failed: usize = left[4]
            .split(", ")
            .map(|c| c.rsplit(' ').next().unwrap().parse::<usize>().unwrap())
            .sum();
        assert!(learned > 0, "{left:?}");
        assert!(failed <= 5 * learned, "5 runs each: {left:?}");
        assert!(failed >= learned - transferred, "{left:?}");
    }

    /// Issue 15: an experiment run with other preconditions (dmax, hysteresis) says so and
    /// reruns with them; its results are not taken for another setting.
    #[test]
    fn reproduce_with_other_preconditions_names_them_and_keeps_their_results_apart() {
        let dir = scratch("reproduce-preconditions");
        quick_report_says(
            &dir,
            &["--dmax", "2.25", "--hysteresis", "0.25"],
            &[
                "**Preconditions: dmax = 2.25 m, hysteresis ±0.25 m**",
                "--seed 1 --quick --dmax 2.25 --hysteresis 0.25",
            ],
        );
        // Its results folder is taken neither for the paper's setting nor for the same band
        // around the paper's dmax.
        let results = dir.join("results");
        for hysteresis in ["0", "0.25"] {
            let e = fails(&[
                "sweep",
                "--quick",
                "--hysteresis",
                hysteresis,
                "-o",
                s(&results),
            ]);
            assert!(e.contains("other settings"), "{hysteresis}: {e}");
        }
        // Issue 29: dmax fitted to each demonstration, named with each one's choice, and a
        // folder of its own.
        let fitted = scratch("reproduce-dmax-auto");
        quick_report_says(
            &fitted,
            &["--dmax", "auto"],
            &[
                "**Preconditions fitted to each demonstration** (`--dmax auto`",
                "--seed 1 --quick --dmax auto",
            ],
        );
        let report = std::fs::read_to_string(fitted.join("report.md")).unwrap();
        let named = report.split("into their judged runs: ").nth(1).unwrap();
        assert!(
            named.starts_with("left-cw ") && named.contains(", centre-cw "),
            "{named}"
        );
        let e = fails(&["sweep", "--quick", "-o", s(&fitted.join("results"))]);
        assert!(e.contains("other settings"), "{e}");
    }

    /// Issue 15: estimators and demonstration seeds side by side, each in its own folder.
    #[test]
    fn reproduce_sets_estimators_and_seeds_side_by_side() {
        let dir = scratch("side-by-side");
        let err = fails(&[
            "reproduce",
            "--quick",
            "--estimator",
            "pf,kalman",
            "-o",
            s(&dir),
        ]);
        assert!(
            err.contains("kalman") && err.contains("pf, pf-gauss, ls, nm"),
            "{err}"
        );
        let err = fails(&["sweep", "--quick", "--estimator", "pf,ls", "-o", s(&dir)]);
        assert!(err.contains("one estimator"), "{err}");
        quick_report_says(
            &dir,
            &["--estimator", "pf,ls", "--seeds", "2,1"],
            &[
                "## Estimators side by side",
                "| demonstration | estimator pf | estimator ls |",
                "## Demonstration seeds side by side",
                "| demonstration | seed 2 | seed 1 |",
                "--estimator pf,ls --seeds 2,1",
                "teacher, seed 2",
            ],
        );
        assert!(dir.join("results-seed2-ls").join("results.jsonl").exists());
        assert!(dir.join("results-seed1-pf").join("results.jsonl").exists());
    }

    /// Issue 29, item 5: each remedy swept beside the paper's protocol, the recommended one
    /// marked, with the time each took; `--dmax steady` learns the centre style by more
    /// subsets than the paper's 2 m (quick subset, seed 1: 19 against 3 of 93).
    #[test]
    fn reproduce_sets_the_remedies_beside_the_paper_s_protocol() {
        let dir = scratch("remedies");
        quick_report_says(
            &dir,
            &["--remedies"],
            &[
                "## Remedies side by side",
                "| demonstration | the paper's protocol | --recoveries 4 | --dmax auto | --dmax steady (= --method bfuse) | --dmax steady --recoveries 4 | --sensed-goals | --dmax steady --sensed-goals |",
                "| time | ",
                " s (1.0×) |",
                "--seed 1 --quick --remedies",
            ],
        );
        let report = std::fs::read_to_string(dir.join("report.md")).unwrap();
        let (_, remedies) = report.split_once("## Remedies side by side").unwrap();
        let row = remedies
            .lines()
            .find(|l| l.starts_with("| centre-cw |"))
            .unwrap();
        let successes: Vec<u32> = row
            .split('|')
            .skip(2)
            .filter_map(|cell| cell.trim().split('/').next()?.parse().ok())
            .collect();
        assert_eq!(successes.len(), 7, "{row}");
        assert!(successes[3] > successes[0] + 5, "{row}");
        for suffix in [
            "recoveries4",
            "dmax-auto",
            "dmax-steady",
            "dmax-steady-recoveries4",
            "sensed-goals",
            "dmax-steady-sensed-goals",
        ] {
            let folder = dir.join(format!("results-seed1-pf-{suffix}"));
            assert!(folder.join("results.jsonl").exists(), "{suffix}");
        }
    }

    #[test]
    fn shards_resume_after_a_kill_and_merge_into_the_whole_sweep() {
        let dir = scratch("shards");
        let (a, b, merged) = (dir.join("a"), dir.join("b"), dir.join("all"));
        ok(&["sweep", "--quick", "--shard", "1/2", "-o", s(&a)]);
        ok(&["sweep", "--quick", "--shard", "2/2", "-o", s(&b)]);
        let first = lines(&a.join("results.jsonl"));
        assert_eq!(first.len(), 93);
        // A kill: ten whole lines lost and the next one cut in half.
        let mut kept: String = first[..80].iter().map(|l| format!("{l}\n")).collect();
        kept.push_str(&first[80][..first[80].len() / 2]);
        std::fs::write(a.join("results.jsonl"), kept).unwrap();
        let out = ok(&[
            "sweep",
            "--quick",
            "--shard",
            "1/2",
            "-o",
            s(&a),
            "--threads",
            "1",
        ]);
        assert!(out.contains("13 controllers run now"), "{out}");
        let mut resumed = lines(&a.join("results.jsonl"));
        let mut expected = first.clone();
        resumed.sort();
        expected.sort();
        assert_eq!(
            resumed, expected,
            "the same results, whatever the order and thread count"
        );
        ok(&["merge", s(&a), s(&b), "-o", s(&merged)]);
        let all = lines(&merged.join("results.jsonl"));
        assert_eq!(all.len(), 186);
        let keys: std::collections::HashSet<(String, u64)> = all
            .iter()
            .map(|l| {
                let v: serde_json::Value = serde_json::from_str(l).unwrap();
                (
                    v["demo"].as_str().unwrap().to_string(),
                    v["bits"].as_u64().unwrap(),
                )
            })
            .collect();
        assert_eq!(keys.len(), 186);
    }

    /// One start stream serves the sweep and `bfuse judge`: a sweep's controller, learned
    /// again from its demonstration with the sweep's seed, gets the sweep's verdict run by run.
    #[test]
    fn bfuse_judge_gives_a_sweep_s_controller_the_sweep_s_verdict() {
        let dir = scratch("judge-as-swept");
        let results = dir.join("results");
        ok(&["sweep", "--quick", "--shard", "1/62", "-o", s(&results)]);
        let swept = lines(&results.join("results.jsonl"));
        assert_eq!(swept.len(), 3, "jobs 1, 63 and 125 of the quick sweep");
        for line in swept {
            let result: serde_json::Value = serde_json::from_str(&line).unwrap();
            let demo = result["demo"].as_str().unwrap();
            let (style, direction) = demo.split_once('-').unwrap();
            let types = result["types"].as_str().unwrap();
            let trace = dir.join(format!("{demo}.mcap"));
            let controller = dir.join(format!("{demo}-{types}.json"));
            let report = dir.join(format!("{demo}-{types}-judged.json"));
            let route = ["--style", style, "--direction", direction, "--seed", "1"];
            ok(&[&["demo", "-o", s(&trace)][..], &route].concat());
            ok(&[
                "learn",
                s(&trace),
                "--types",
                types,
                "--seed",
                "1",
                "-o",
                s(&controller),
            ]);
            let judge = ["judge", "--controller", s(&controller), "--runs", "5"];
            let judged = [
                &judge[..],
                &route,
                &["--duration", "60", "--report", s(&report)],
            ];
            // The exit code is the sweep's verdict: 0 for a success, 1 for a failure.
            let out = bfuse(&judged.concat());
            let wanted = if result["success"] == true { 0 } else { 1 };
            assert_eq!(out.status.code(), Some(wanted), "{demo} {types}: {out:?}");
            let judged: serde_json::Value =
                serde_json::from_slice(&std::fs::read(&report).unwrap()).unwrap();
            assert_eq!(judged["successes"], result["successes"], "{demo} {types}");
            let runs = judged["runs"].as_array().unwrap();
            let swept_runs = result["runs"].as_array().unwrap();
            assert_eq!(runs.len(), swept_runs.len());
            for (run, swept) in runs.iter().zip(swept_runs) {
                let j = &run["judgement"];
                let reasons: Vec<&serde_json::Value> = j["failures"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|f| &f["reason"])
                    .collect();
                let swept_reasons: Vec<&serde_json::Value> =
                    swept["reasons"].as_array().unwrap().iter().collect();
                assert_eq!(reasons, swept_reasons, "{demo} {types}");
                assert_eq!(j["progress_m"], swept["progress_m"], "{demo} {types}");
                assert_eq!(j["metrics"]["steps"], swept["steps"], "{demo} {types}");
            }
        }
    }

    #[test]
    fn bad_experiment_input_is_one_line_naming_it() {
        let dir = scratch("bad-sweep");
        assert!(fails(&["sweep", "--quick", "--shard", "3/2", "-o", s(&dir)]).contains("--shard"));
        assert!(fails(&["sweep", "--quick", "--shard", "x", "-o", s(&dir)]).contains("--shard"));
        assert!(
            fails(&["merge", s(&dir), "-o", s(&dir.join("m"))]).contains("not a results folder")
        );
        std::fs::write(
            dir.join("sweep.json"),
            r#"{"format":"bfuse-sweep/1","version":"0.1.0","seed":7,"quick":true}"#,
        )
        .unwrap();
        assert!(fails(&["sweep", "--quick", "-o", s(&dir)]).contains("older bfuse"));
    }

    #[test]
    fn a_results_folder_swept_by_other_code_or_settings_is_refused_not_reused() {
        let dir = scratch("stale");
        ok(&["sweep", "--quick", "--shard", "1/40", "-o", s(&dir)]);
        let meta_path = dir.join("sweep.json");
        let meta: serde_json::Value =
            serde_json::from_slice(&std::fs::read(&meta_path).unwrap()).unwrap();
        for field in ["code", "settings", "map"] {
            assert_eq!(meta[field].as_str().unwrap().len(), 16, "{meta}");
        }
        assert_eq!(meta["world"], "office");
        let again = ok(&["sweep", "--quick", "--shard", "1/40", "-o", s(&dir)]);
        assert!(again.contains("0 controllers run now"), "{again}");
        for (field, why) in [
            ("code", "verdicts are stale"),
            ("settings", "other settings"),
            ("map", "another world"),
            ("world", "another world"),
        ] {
            let mut changed = meta.clone();
            changed[field] = serde_json::Value::from("0123456789abcdef");
            std::fs::write(&meta_path, changed.to_string()).unwrap();
            let e = fails(&["sweep", "--quick", "--shard", "1/40", "-o", s(&dir)]);
            assert!(e.contains(why), "{field}: {e}");
            if field == "code" {
                let e = fails(&["merge", s(&dir), "-o", s(&dir.join("merged"))]);
                assert!(e.contains(why), "merge: {e}");
            }
        }
        // Results whose description is gone cannot be checked, so they are not reused.
        std::fs::remove_file(&meta_path).unwrap();
        let e = fails(&["sweep", "--quick", "--shard", "1/40", "-o", s(&dir)]);
        assert!(e.contains("no sweep.json"), "{e}");
    }

    /// A rerun leaves nothing of an earlier one that it does not make again: no teaching
    /// rounds without --rounds, no side-by-side folder of a seed it was not asked for.
    #[test]
    fn a_rerun_of_reproduce_removes_what_it_no_longer_makes() {
        let dir = scratch("stale-outputs");
        ok(&[
            "sweep",
            "--quick",
            "--seed",
            "2",
            "--shard",
            "1/40",
            "-o",
            s(&dir.join("results-seed2-pf")),
        ]);
        std::fs::write(dir.join("rounds.csv"), "demo,types,round\n").unwrap();
        let out = ok(&["reproduce", "--quick", "-o", s(&dir)]);
        assert!(out.contains("removed"), "{out}");
        assert!(!dir.join("rounds.csv").exists());
        assert!(!dir.join("results-seed2-pf").exists());
        assert!(dir.join("results").join("sweep.json").is_file());
    }
}

/// The report's figures recounted from `results.json` by code of the test's own, and the
/// verdicts checked against the judge's documented rules: a report that miscounts, or a
/// judge whose thresholds drift from their documentation, fails here.
mod recount {
    use serde_json::Value;

    /// The quick subset's judged runs: one minute.
    const QUICK_RUN_S: f64 = 60.0;
    /// docs/experiment.md: at least 1/6 m/s along the route (10 m in the quick minute).
    const PACE_M_PER_S: f64 = 1.0 / 6.0;
    /// Successful runs a controller needs out of 5.
    const NEEDED: u64 = 4;

    /// The rows of the first table after the heading `## {heading}`.
    fn table(report: &str, heading: &str) -> Vec<Vec<String>> {
        let start = report
            .find(&format!("## {heading}\n"))
            .unwrap_or_else(|| panic!("no section {heading:?}"));
        report[start..]
            .lines()
            .skip_while(|l| !l.starts_with('|'))
            .take_while(|l| l.starts_with('|'))
            .skip(2)
            .map(|l| {
                l.trim_matches('|')
                    .split(" | ")
                    .map(|c| c.trim().to_string())
                    .collect()
            })
            .collect()
    }

    fn share(a: usize, n: usize) -> String {
        format!("{a}/{n} ({:.0}%)", 100.0 * a as f64 / n as f64)
    }

    pub fn report_matches_its_results(report: &str, results: &Value) {
        let results = results.as_array().unwrap();
        let of =
            |demo: &str| -> Vec<&Value> { results.iter().filter(|r| r["demo"] == demo).collect() };
        let ok = |r: &&&Value| r["success"].as_bool().unwrap();
        // Every verdict follows the documented rules.
        for r in results {
            let runs = r["runs"].as_array().unwrap();
            assert_eq!(runs.len(), 5);
            let passed = runs.iter().filter(|x| x["success"] == true).count() as u64;
            assert_eq!(r["successes"].as_u64().unwrap(), passed, "{r}");
            assert_eq!(ok(&&r), passed >= NEEDED, "{r}");
            for run in runs {
                let reasons: Vec<&str> = run["reasons"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|x| x.as_str().unwrap())
                    .collect();
                assert_eq!(run["success"] == true, reasons.is_empty(), "{run}");
                if run["stopped_early"] == true {
                    continue;
                }
                let progress = run["progress_m"].as_f64().unwrap();
                assert_eq!(
                    reasons.contains(&"little_progress"),
                    progress < PACE_M_PER_S * QUICK_RUN_S,
                    "{run}"
                );
                assert_eq!(
                    reasons.contains(&"no_junction"),
                    run["junctions_correct"] == 0,
                    "{run}"
                );
            }
        }
        // Success per demonstration.
        let rows = table(report, "Success per demonstration");
        assert_eq!(rows.len(), 2, "{rows:?}");
        for row in &rows {
            let mine = of(&row[0]);
            let successes = mine.iter().filter(ok).count();
            assert_eq!(row[1], share(successes, mine.len()), "{row:?}");
        }
        // Table I of left-follow clockwise.
        let left = of("left-cw");
        let won: Vec<(u64, String)> = left
            .iter()
            .filter(ok)
            .map(|r| {
                (
                    r["bits"].as_u64().unwrap(),
                    r["types"].as_str().unwrap().to_string(),
                )
            })
            .collect();
        let named = |size: u64| -> Vec<String> {
            won.iter()
                .filter(|(b, _)| b.count_ones() as u64 == size)
                .map(|(_, n)| n.clone())
                .collect()
        };
        let small: Vec<u64> = won
            .iter()
            .map(|(b, _)| *b)
            .filter(|b| (2..=3).contains(&b.count_ones()))
            .collect();
        let big: Vec<u64> = won
            .iter()
            .map(|(b, _)| *b)
            .filter(|b| b.count_ones() >= 4)
            .collect();
        let minimal = big
            .iter()
            .filter(|&&b| small.iter().all(|&t| b & t != t))
            .count();
        let rows = table(report, "Table I: left-follow clockwise");
        let cell = |label: &str| -> String {
            rows.iter()
                .find(|r| r[0].starts_with(label))
                .unwrap_or_else(|| panic!("no row {label:?} in {rows:?}"))[1]
                .clone()
        };
        for (label, size) in [("two-type", 2), ("three-type", 3)] {
            let names = named(size);
            let listed = match names.len() {
                0 => "0".to_string(),
                n => format!("{n}: {}", names.join("; ")),
            };
            assert_eq!(cell(label), listed);
        }
        assert_eq!(cell("four or more types, leaving out"), minimal.to_string());
        assert_eq!(cell("four or more types, all"), big.len().to_string());
        let full = left.iter().any(|r| r["bits"] == 255 && ok(&r));
        assert_eq!(cell("the full set"), if full { "yes" } else { "no" });
        // Agreement with left-follow clockwise over all subsets, and Cohen's kappa.
        let rows = table(report, "Agreement with left-follow clockwise");
        assert_eq!(rows.len(), 1, "{rows:?}");
        for row in &rows {
            let pairs: Vec<(bool, bool)> = left
                .iter()
                .filter_map(|l| {
                    let other = of(&row[0]).into_iter().find(|o| o["bits"] == l["bits"])?;
                    Some((ok(&l), ok(&&other)))
                })
                .collect();
            let n = pairs.len() as f64;
            let agree = pairs.iter().filter(|(a, b)| a == b).count();
            assert_eq!(row[2], share(agree, pairs.len()), "{row:?}");
            let pa = pairs.iter().filter(|p| p.0).count() as f64 / n;
            let pb = pairs.iter().filter(|p| p.1).count() as f64 / n;
            let chance = pa * pb + (1.0 - pa) * (1.0 - pb);
            let kappa = (agree as f64 / n - chance) / (1.0 - chance);
            assert_eq!(row[3], format!("{kappa:.2}"), "{row:?}");
        }
        // The steps and runs the report counts.
        let runs: Vec<&Value> = results
            .iter()
            .flat_map(|r| r["runs"].as_array().unwrap())
            .collect();
        let steps: u64 = runs.iter().map(|r| r["steps"].as_u64().unwrap()).sum();
        let counted = format!(
            "{} controllers: {steps} simulated steps in {} judged runs",
            results.len(),
            runs.len()
        );
        assert!(report.contains(&counted), "{counted:?} not in the report");
        // And the report names the run's own settings, not the full experiment's.
        assert!(report.contains("judged runs of 60 s instead of the full experiment's 120 s"));
        assert!(report.contains("its judged runs were 60 s from 5 starts"));
    }
}

/// What the README claims is what a committed run found.
mod claims {
    use super::*;

    /// The README's findings paragraph generated from `docs/results/{file}`, checked against
    /// the summary there; returns the summary.
    fn findings_match(file: &str) -> ::experiment::summary::Summary {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        let path = root.join("docs/results").join(file);
        let summary: ::experiment::summary::Summary =
            serde_json::from_slice(&std::fs::read(&path).unwrap()).unwrap();
        assert!(!summary.quick, "the README quotes the full experiment");
        assert_eq!(summary.demos.len(), 6);
        let readme = std::fs::read_to_string(root.join("README.md")).unwrap();
        let begin = format!("<!-- findings: generated from docs/results/{file} -->");
        let end = "<!-- /findings -->";
        let start = readme.find(&begin).expect("README: no findings marker") + begin.len();
        let stop = start
            + readme[start..]
                .find(end)
                .expect("README: no end of findings");
        let expected = ::experiment::summary::wrapped(&summary.findings(), 95);
        assert_eq!(
            readme[start..stop].trim(),
            expected,
            "README's findings differ from {}; they should read:\n{expected}",
            path.display()
        );
        summary
    }

    #[test]
    fn the_readme_s_findings_are_the_committed_full_run_s() {
        let paper = findings_match("summary.json");
        assert!(paper.departures.is_empty(), "the paper's protocol first");
    }

    #[test]
    fn the_readme_s_recommended_setting_is_the_committed_method_bfuse_run_s() {
        let bfuse = findings_match("summary-bfuse.json");
        assert_eq!(bfuse.departures, ["--dmax steady"]);
    }
}

mod benchmarks {
    use super::*;

    /// Every figure is a spread over passes; `--processes` re-runs the benchmark in fresh
    /// processes and summarises their medians.
    #[test]
    fn a_benchmark_reports_its_spread_over_passes_and_processes() {
        let one = ok(&[
            "bench", "raycast", "--map", "office", "--rays", "2000", "--repeat", "3",
        ]);
        assert!(
            one.lines().any(
                |l| l.starts_with("ray casting: min ") && l.ends_with("M rays/s over 3 passes")
            ),
            "{one}"
        );
        assert!(one.contains("on-CPU share: min "), "{one}");
        let args = ["bench", "raycast", "--map", "office", "--rays", "2000"];
        let many = ok(&[&args[..], &["--repeat", "2", "--processes", "3"]].concat());
        assert_eq!(many.matches("map: office").count(), 1, "{many}");
        for i in 1..=3 {
            assert!(
                many.contains(&format!("process {i}/3: ray casting ")),
                "{many}"
            );
        }
        assert!(
            many.contains("ray casting across 3 processes: min ")
                && many.contains("slowest/fastest"),
            "{many}"
        );
        let err = fails(&[&args[..], &["--processes", "0"]].concat());
        assert!(err.contains("--processes"), "{err}");
    }

    /// Issue 34: `bench serve` starts its own server and reports each level; a session the
    /// server refuses or drops under its limit fails it.
    #[test]
    fn bench_serve_measures_each_level_of_sessions_and_a_soak() {
        let out = ok(&["bench", "serve", "--sessions", "1,3", "--seconds", "2"]);
        let rows: Vec<&str> = out
            .lines()
            .filter(|l| l.trim_start().starts_with(|c: char| c.is_ascii_digit()))
            .collect();
        assert_eq!(rows.len(), 2, "{out}");
        for (row, sessions) in rows.iter().zip([1, 3]) {
            let cells: Vec<f64> = row.split_whitespace().map(|c| c.parse().unwrap()).collect();
            assert_eq!(cells[0], f64::from(sessions), "{row}");
            // States came (about 20 a session in 2 s), each answering a drive within 1 s.
            assert!(cells[1] >= f64::from(sessions * 10), "{row}");
            assert!(cells[3] > 0.0 && cells[4] < 1000.0, "{row}");
        }
        let soak = ok(&[
            "bench",
            "serve",
            "--sessions",
            "3",
            "--seconds",
            "3",
            "--churn",
            "--sample",
            "1",
        ]);
        assert!(soak.contains("RSS MB every 1 s: "), "{soak}");
        let e = fails(&["bench", "serve", "--sessions", "5", "--max-sessions", "2"]);
        assert!(e.contains("--max-sessions 2"), "{e}");
        let e = fails(&["bench", "serve", "--sessions", "1,x"]);
        assert!(e.contains("--sessions"), "{e}");
        let e = fails(&[
            "bench",
            "serve",
            "--sessions",
            "2",
            "--churn",
            "--seconds",
            "3",
            "--sample",
            "1",
            "--rss-growth-limit=-1",
        ]);
        assert!(e.contains("--rss-growth-limit -1"), "{e}");
        let e = fails(&["serve", "--max-sessions", "0"]);
        assert!(e.contains("--max-sessions"), "{e}");
    }
}

/// What a newcomer's first hour met (issue 17): each is refused in one line, before any
/// work starts, or said right.
mod first_hour {
    use super::*;

    #[test]
    fn size_flags_are_bounded_before_any_work() {
        let dir = scratch("bounds");
        let out = dir.join("c.json");
        for (args, needle) in [
            (
                vec!["learn", &bag(), "--particles", "100000000"],
                "--particles",
            ),
            (vec!["learn", &bag(), "--min-updates", "0"], "--min-updates"),
            (vec!["learn", &bag(), "--threads", "0"], "--threads"),
            (vec!["learn", &bag(), "--threads", "100000"], "--threads"),
            (
                vec![
                    "bench",
                    "raycast",
                    "--map",
                    "office",
                    "--rays",
                    "1000000000",
                ],
                "--rays",
            ),
            (vec!["bench", "step", "--steps", "1000000000"], "--steps"),
            // Regression: no pass to take a median of once panicked.
            (vec!["bench", "step", "--repeat", "0"], "--repeat"),
            (
                vec!["bench", "behaviors", "--scans", "100000000"],
                "--scans",
            ),
            (vec!["bench", "learn", "--threads", "0"], "--threads"),
            (
                vec!["sweep", "--quick", "--threads", "0", "-o", s(&dir)],
                "--threads",
            ),
        ] {
            let mut args = args;
            if args[0] == "learn" {
                args.extend(["-o", s(&out)]);
            }
            let e = fails(&args);
            assert!(e.contains(needle), "{args:?}: {e}");
        }
        // Within the count's bound, but not within this machine's memory.
        let e = fails(&[
            "learn",
            &bag(),
            "--particles",
            "1000000",
            "--threads",
            "1024",
            "-o",
            s(&out),
        ]);
        assert!(e.contains("GiB") && e.contains("--particles"), "{e}");
    }

    #[test]
    fn learn_plots_the_weights_as_svg_or_png() {
        let dir = scratch("learn-plot");
        let controller = dir.join("c.json");
        for file in ["w.svg", "w.png"] {
            let plot = dir.join(file);
            let out = ok(&[
                "learn",
                &bag(),
                "--types",
                "AOS,ROT",
                "-o",
                s(&controller),
                "--plot",
                s(&plot),
            ]);
            assert!(out.contains(&format!("wrote {}", s(&plot))), "{out}");
        }
        let svg = std::fs::read_to_string(dir.join("w.svg")).unwrap();
        assert!(
            svg.contains("Learned weights") && svg.contains("AOS_"),
            "{svg}"
        );
        assert_eq!(&std::fs::read(dir.join("w.png")).unwrap()[..4], b"\x89PNG");
        let e = fails(&[
            "learn",
            &bag(),
            "-o",
            s(&controller),
            "--plot",
            s(&dir.join("w.gif")),
        ]);
        assert!(e.contains(".svg or .png"), "{e}");
    }

    #[test]
    fn a_folder_as_the_output_is_refused_before_learning() {
        let dir = scratch("learn-into-dir");
        let out = bfuse(&["learn", &bag(), "--types", "AOS,ROT", "-o", s(&dir)]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{err}");
        assert!(err.contains("is a folder"), "{err}");
        assert!(out.stdout.is_empty(), "it learned first: {:?}", out.stdout);
    }

    #[test]
    fn a_sense_without_circuits_is_an_error_not_dropped() {
        let map = vendored("hospital_section.yaml");
        let e = fails(&[
            "sim",
            "--world",
            &map,
            "--start",
            "random-cw",
            "--duration",
            "1",
        ]);
        assert!(e.contains("random-cw") && e.contains("circuit"), "{e}");
        ok(&[
            "sim",
            "--world",
            &map,
            "--start",
            "random",
            "--duration",
            "1",
        ]);
    }

    #[test]
    fn negative_and_huge_numbers_are_values_with_a_reason() {
        let e = fails(&["bench", "raycast", "--map", "office", "--max-range", "-1"]);
        assert!(e.contains("--max-range") && e.contains("positive"), "{e}");
        let e = fails(&["trace", "info", &bag(), "--max-command-age", "-1"]);
        assert!(e.contains("--max-command-age"), "{e}");
        let e = fails(&["trace", "info", &bag(), "--laser-offset", "1e309,0"]);
        assert!(e.contains("1e309 is out of range"), "{e}");
        let e = fails(&["trace", "info", &bag(), "--laser-offset", "x,0"]);
        assert!(e.contains("\"x\" is not a finite number"), "{e}");
        let e = fails(&["trace", "info", &bag(), "--laser-offset", "1"]);
        assert!(e.contains("expected 2 comma-separated numbers"), "{e}");
    }

    #[test]
    fn json_errors_count_columns_from_one() {
        let dir = scratch("json-column");
        let file = dir.join("c.json");
        // The file ends right after a newline: serde_json places that at column 0.
        std::fs::write(&file, "{\"format\": \"bfuse-controller/1\",\n").unwrap();
        let e = fails(&["run", "--controller", s(&file), "--duration", "1"]);
        assert!(e.contains("line 2, column 1"), "{e}");
    }

    #[test]
    fn one_is_singular() {
        let dir = scratch("plural");
        let trace = dir.join("one.mcap");
        let controller = example("left-wall.json");
        let out = ok(&[
            "run",
            "--controller",
            s(&controller),
            "--start",
            "south",
            "--duration",
            "0.1",
            "--record",
            s(&trace),
        ]);
        assert!(out.contains("recorded 1 step in"), "{out}");
        assert!(out.contains("0 stalls, 0 collisions"), "{out}");
        let info = ok(&["trace", "info", s(&trace)]);
        assert!(info.contains(", 1 step ("), "{info}");
        let list = ok(&["world", "list"]);
        assert!(list.contains("14 junctions"), "{list}");
    }

    /// `bfuse serve` says what it serves, and makes its folder only to record into it.
    #[test]
    fn serve_logs_requests_and_makes_no_folder_until_it_records() {
        use std::io::{BufRead, Read, Write};
        let dir = scratch("serve");
        let recordings = dir.join("recordings");
        let mut child = Command::new(env!("CARGO_BIN_EXE_bfuse"))
            .args(["serve", "--bind", "127.0.0.1:0", "--dir", s(&recordings)])
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        let mut first = String::new();
        std::io::BufReader::new(child.stdout.take().unwrap())
            .read_line(&mut first)
            .unwrap();
        let address = first
            .split("http://")
            .nth(1)
            .and_then(|rest| rest.split('/').next())
            .unwrap_or_else(|| panic!("no address in {first:?}"))
            .to_string();
        for path in ["/", "/nowhere"] {
            let mut stream = std::net::TcpStream::connect(&address).unwrap();
            write!(
                stream,
                "GET {path} HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n"
            )
            .unwrap();
            let mut response = Vec::new();
            stream.read_to_end(&mut response).unwrap();
        }
        let started = std::time::Instant::now();
        let mut log = String::new();
        let mut stderr = std::io::BufReader::new(child.stderr.take().unwrap());
        while !log.contains("GET /nowhere 404") && started.elapsed().as_secs() < 60 {
            if stderr.read_line(&mut log).unwrap() == 0 {
                break;
            }
        }
        child.kill().unwrap();
        child.wait().unwrap();
        assert!(
            log.contains("GET / 200") && log.contains("GET /nowhere 404"),
            "{log}"
        );
        assert!(
            !recordings.exists(),
            "the folder was made before anything was recorded"
        );
    }
}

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

mod annotating {
    use super::*;

    /// A map folder holding `m.yaml` and the PGM of `cells` (rows from the top, `#`
    /// occupied, `.` free) at `resolution`.
    fn pgm_map(cells: &[String], resolution: f64) -> (PathBuf, String) {
        let dir = scratch("ann");
        let (w, h) = (cells[0].len(), cells.len());
        let mut pgm = format!("P5\n{w} {h}\n255\n").into_bytes();
        for row in cells {
            pgm.extend(row.bytes().map(|c| if c == b'#' { 0u8 } else { 254 }));
        }
        std::fs::write(dir.join("m.pgm"), pgm).unwrap();
        std::fs::write(
            dir.join("m.yaml"),
            format!("image: m.pgm\nresolution: {resolution}\norigin: [0, 0, 0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n"),
        )
        .unwrap();
        let y = s(&dir.join("m.yaml")).to_string();
        (dir, y)
    }

    #[test]
    fn a_vendored_map_is_annotated_beside_its_yaml_drawn_and_driven_by_the_teacher() {
        let dir = scratch("annotate");
        let yaml = vendored_copy(&dir, "basement_hallways_10cm");
        let out = ok(&["world", "annotate", s(&yaml)]);
        // The routes are the loops its followers drive (issue 28), and they cover the ring.
        assert!(out.contains("left-cw     route left-follow-cw-"), "{out}");
        assert!(out.contains("the routes cover 99%"), "{out}");
        let written = dir.join("basement_hallways_10cm.annotations.json");
        let first = std::fs::read(&written).unwrap();
        assert!(String::from_utf8_lossy(&first).contains("bfuse-annotations/1"));
        ok(&[
            "world",
            "annotate",
            s(&yaml),
            "-o",
            s(&dir.join("again.json")),
        ]);
        assert_eq!(
            std::fs::read(dir.join("again.json")).unwrap(),
            first,
            "deterministic"
        );
        ok(&["world", "show", s(&yaml), "-o", s(&dir.join("b.svg"))]);
        let svg = std::fs::read_to_string(dir.join("b.svg")).unwrap();
        assert!(
            svg.contains("left-cw: loop left-follow-cw-"),
            "the routes are drawn"
        );
        assert!(
            svg.contains("right-cw: no route"),
            "and where a style has none"
        );
        let demo = dir.join("left-cw.mcap");
        let out = bfuse(&[
            "demo",
            "--world",
            s(&yaml),
            "--style",
            "left",
            "--direction",
            "cw",
            "--duration",
            "120",
            "-o",
            s(&demo),
        ]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(out.status.success() && !err.contains("warning"), "{err}");
        // The demonstration judged as `style`, clockwise, with `more` flags.
        let judge = |style: &str, more: &[&str]| {
            let mut args = vec![
                "judge",
                s(&demo),
                "--style",
                style,
                "--direction",
                "cw",
                "--world",
                s(&yaml),
            ];
            args.extend_from_slice(more);
            bfuse(&args)
        };
        let stdout = |out: &Output| String::from_utf8_lossy(&out.stdout).into_owned();
        let report = dir.join("judge.json");
        let out = judge("left", &["--report", s(&report)]);
        assert!(
            out.status.success() && stdout(&out).contains("run 1: success"),
            "{out:?}"
        );
        let json = std::fs::read_to_string(&report).unwrap();
        assert!(json.contains("\"successes\": 1"), "{json}");
        // The same run judged from its transforms, as a real robot's bag would be: map → odom
        // (static here) composed with odometry's odom → base_link.
        let out = judge("left", &["--poses", "tf"]);
        assert!(
            out.status.success() && stdout(&out).contains("run 1: success"),
            "{out:?}"
        );
        let out = judge("left", &["--poses", "gps"]);
        assert!(!out.status.success());
        assert!(
            String::from_utf8_lossy(&out.stderr)
                .contains("--poses: expected auto, ground-truth, tf or odom, got \"gps\""),
            "{out:?}"
        );
        // A style without a route there cannot be judged: bad input, exit code 2.
        let out = judge("right", &[]);
        assert_eq!(out.status.code(), Some(2), "{out:?}");
        assert!(
            String::from_utf8_lossy(&out.stderr).contains("the right style has no route here"),
            "{out:?}"
        );
    }

    /// On `hospital_section` the judge sees the centre-cw teacher of seed 7 as right (seeds
    /// 1–3 pass): `demo` says the judge cannot see its style, and records it all the same.
    /// Both left-follow demonstrations there, the tour's among them, show their style.
    #[test]
    fn a_demonstration_whose_style_the_judge_cannot_see_is_recorded_with_a_warning() {
        let dir = scratch("hospital-demo");
        let yaml = vendored_copy(&dir, "hospital_section");
        ok(&["world", "annotate", s(&yaml)]);
        let demo = |style: &str, direction: &str, seed: &str| {
            bfuse(&[
                "demo",
                "--world",
                s(&yaml),
                "--style",
                style,
                "--direction",
                direction,
                "--seed",
                seed,
                "-o",
                s(&dir.join(format!("{style}-{direction}.mcap"))),
            ])
        };
        let out = demo("centre", "cw", "7");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(out.status.success(), "{err}");
        assert!(
            err.contains("warning: the judge does not pass this demonstration as centre cw on centre-follow-cw-1: wrong style (shown: right)"),
            "{err}"
        );
        assert!(dir.join("centre-cw.mcap").exists(), "recorded all the same");
        // Where the teacher passes its own judge, nothing is said (in hospital_section its
        // left-cw run is trapped at a door: issue 28's ceiling, not a warning to test here).
        for (style, direction) in [("left", "ccw"), ("right", "cw")] {
            let out = demo(style, direction, "1");
            let err = String::from_utf8_lossy(&out.stderr);
            assert!(out.status.success() && !err.contains("warning"), "{err}");
        }
    }

    #[test]
    fn a_controller_is_judged_from_random_starts_with_each_verdict_and_a_report() {
        let dir = scratch("judge");
        let example = example("left-wall.json");
        let report = dir.join("r.json");
        let args = [
            "judge",
            "--controller",
            s(&example),
            "--style",
            "left",
            "--direction",
            "cw",
            "--world",
            "office",
            "--runs",
            "3",
            "--seed",
            "1",
            "--duration",
            "60",
            "--report",
            s(&report),
        ];
        let judged = bfuse(&args);
        let out = String::from_utf8_lossy(&judged.stdout).into_owned();
        assert_eq!(out.matches("  run ").count(), 3, "{out}");
        assert!(out.contains("of 3 run(s) succeed, 3 needed: "), "{out}");
        let json = std::fs::read_to_string(&report).unwrap();
        assert!(json.contains("\"format\": \"bfuse-judge/1\"") && json.contains("\"failures\""));
        let report_json: serde_json::Value = serde_json::from_str(&json).unwrap();
        let wanted = if report_json["successes"] == 3 { 0 } else { 1 };
        assert_eq!(judged.status.code(), Some(wanted), "{out}");
        // Issue 28: the scripted teacher from the same starts is the ceiling; in the office
        // it passes every run.
        assert!(
            out.contains(
                "the scripted teacher from the same starts (the ceiling here): 3 of 3 succeed\n"
            ),
            "{out}"
        );
        let ceiling = &report_json["teacher_from_the_same_starts"];
        assert_eq!(ceiling["successes"], 3, "{json}");
        let starts = |runs: &serde_json::Value| -> Vec<serde_json::Value> {
            runs.as_array()
                .unwrap()
                .iter()
                .map(|r| r["start"].clone())
                .collect()
        };
        assert_eq!(starts(&ceiling["runs"]), starts(&report_json["runs"]));
        bfuse(&args);
        assert_eq!(
            std::fs::read_to_string(&report).unwrap(),
            json,
            "same seed, same verdicts"
        );
    }

    #[test]
    fn maps_without_a_corridor_get_one_line_naming_the_map_and_what_is_missing() {
        let row = |c: char, w: usize| std::iter::repeat_n(c, w).collect::<String>();
        let all_obstacle = vec![row('#', 40); 40];
        let all_free = vec![row('.', 40); 40];
        let one_cell = vec![".".to_string()];
        // Free cells one apart: nowhere wide enough for the robot.
        let specks: Vec<String> = (0..40)
            .map(|y| {
                (0..40)
                    .map(|x| if x % 3 == 0 && y % 3 == 0 { '.' } else { '#' })
                    .collect()
            })
            .collect();
        for (cells, needle) in [
            (all_obstacle, "no free cell"),
            (all_free, "every cell is free"),
            (one_cell, "smaller than a corridor"),
            (specks, "no corridor"),
        ] {
            let (_d, y) = pgm_map(&cells, 0.1);
            let err = fails(&["world", "annotate", &y]);
            assert!(err.contains("m.yaml") && err.contains(needle), "{err}");
        }
        let (_d, y) = pgm_map(&[".".to_string()], 0.1);
        std::fs::write(Path::new(&y).with_file_name("m.pgm"), b"P5\n20001 1\n255\n").unwrap();
        let err = fails(&["world", "annotate", &y]);
        assert!(err.contains("m.pgm") && err.contains("20000"), "{err}");
        // A room with no loop: annotated, with a warning that names the map and the lack.
        let mut room = vec![row('#', 60)];
        room.extend((0..30).map(|_| format!("#{}#", row('.', 58))));
        room.push(row('#', 60));
        let (_d, y) = pgm_map(&room, 0.1);
        let out = bfuse(&["world", "annotate", &y]);
        assert!(out.status.success());
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains("m.yaml") && err.contains("no corridor loop"),
            "{err}"
        );
        // Yet the room has routes: its followers drive round its walls.
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(
            stdout.contains("left-cw     route left-follow-cw-"),
            "{stdout}"
        );
    }

    #[test]
    fn the_experiment_refuses_a_map_without_annotations_and_says_how_to_get_them() {
        let dir = scratch("noann");
        let yaml = vendored_copy(&dir, "hospital_section");
        let err = fails(&[
            "sweep",
            "--quick",
            "--world",
            s(&yaml),
            "-o",
            s(&dir.join("r")),
        ]);
        assert!(err.contains("annotations"), "{err}");
        let err = fails(&[
            "judge",
            "--controller",
            "x.json",
            "--style",
            "left",
            "--direction",
            "cw",
            "--world",
            s(&yaml),
        ]);
        assert!(err.contains("bfuse world annotate"), "{err}");
    }
}

/// Issue 34: a command SIGKILLed at seeded random moments, then run again, ends with the
/// bytes of a run never killed; what a kill leaves is never taken for a whole result.
mod kill_anywhere {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use std::process::Stdio;
    use std::time::{Duration, Instant};

    /// Kill points a command is given.
    const KILLS: usize = 10;

    /// Runs bfuse with `args`, SIGKILLed once `after` has passed; whether it was killed
    /// (false: it had finished by itself, successfully).
    fn killed_after(args: &[&str], after: Duration) -> bool {
        let mut child = Command::new(env!("CARGO_BIN_EXE_bfuse"))
            .args(args)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        let deadline = Instant::now() + after;
        loop {
            if let Some(status) = child.try_wait().unwrap() {
                assert!(status.success(), "bfuse {args:?} failed before its kill");
                return false;
            }
            if Instant::now() >= deadline {
                // Child::kill is SIGKILL.
                child.kill().unwrap();
                child.wait().unwrap();
                return true;
            }
            std::thread::sleep(Duration::from_millis(1));
        }
    }

    /// What a run again after a kill must share with the unkilled run.
    #[derive(Clone, Copy)]
    enum Same<'a> {
        /// These files, byte for byte.
        Files(&'a [&'a str]),
        /// Every file the unkilled run left in its folder and below (hidden ones aside: a
        /// file being written whole, that a kill can leave beside), and no other: byte for
        /// byte, but `lines` (appended by many threads as they finish) as sorted lines, and
        /// `words` (that name the folder or the time taken) only there.
        Folder {
            lines: &'a [&'a str],
            words: &'a [&'a str],
        },
    }

    /// The files under `dir`, as paths relative to it, hidden ones left out.
    fn visible_files(dir: &Path) -> Vec<String> {
        let mut files = Vec::new();
        let mut folders = vec![dir.to_path_buf()];
        while let Some(folder) = folders.pop() {
            for entry in std::fs::read_dir(&folder).unwrap() {
                let path = entry.unwrap().path();
                if path.file_name().unwrap().to_string_lossy().starts_with('.') {
                    continue;
                }
                if path.is_dir() {
                    folders.push(path);
                } else {
                    let relative = path.strip_prefix(dir).unwrap();
                    files.push(relative.to_string_lossy().into_owned());
                }
            }
        }
        files.sort();
        files
    }

    /// A file's lines, sorted.
    fn sorted_lines(path: &Path) -> Vec<String> {
        let mut lines: Vec<String> = std::fs::read_to_string(path)
            .unwrap()
            .lines()
            .map(String::from)
            .collect();
        lines.sort();
        lines
    }

    /// Runs `whole(out)` unkilled twice, timing the faster (a first run on a fresh machine
    /// also loads the binary from disk, and CI saw only 2 of 10 moments drawn across such a
    /// time fall inside a merge of under 50 ms); then, for each of [`KILLS`] moments drawn (seed 34) across
    /// that time, into a fresh folder: killed there, `check`ed, run again, and compared
    /// with the unkilled run as `same` says. Moments are drawn on, up to `4 * KILLS`, until
    /// 3 fell inside a run. Returns how many did (printed, with `--nocapture`, for
    /// docs/reliability.md).
    fn kill_and_resume(
        name: &str,
        whole: impl Fn(&Path) -> Vec<String>,
        same: Same,
        check: impl Fn(&Path, &Path),
    ) -> usize {
        let dir = scratch(name);
        let reference = dir.join("whole");
        let timed = |out: &Path| {
            let started = Instant::now();
            ok(&whole(out).iter().map(String::as_str).collect::<Vec<_>>());
            started.elapsed()
        };
        let took = timed(&dir.join("warm-up")).min(timed(&reference));
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(34);
        let mut killed = 0;
        let mut compared = 0;
        let mut drawn = 0;
        while (drawn < KILLS || killed < 3) && drawn < 4 * KILLS {
            let i = drawn;
            drawn += 1;
            let out = dir.join(format!("killed-{i}"));
            let args = whole(&out);
            let args: Vec<&str> = args.iter().map(String::as_str).collect();
            let moment = took.mul_f64(rng.random_range(0.0..1.0));
            if killed_after(&args, moment) {
                killed += 1;
                check(&reference, &out);
            }
            ok(&args);
            let after = format!("after a kill at {moment:?} of {took:?}");
            match same {
                Same::Files(files) => {
                    for file in files {
                        let (want, got) = (reference.join(file), out.join(file));
                        assert!(
                            std::fs::read(&want).unwrap() == std::fs::read(&got).unwrap(),
                            "{name}: {file} differs {after}"
                        );
                    }
                    compared = files.len();
                }
                Same::Folder { lines, words } => {
                    let files = visible_files(&reference);
                    assert_eq!(files, visible_files(&out), "{name}: other files {after}");
                    for file in &files {
                        let (want, got) = (reference.join(file), out.join(file));
                        if lines.contains(&file.as_str()) {
                            assert!(
                                sorted_lines(&want) == sorted_lines(&got),
                                "{name}: {file}'s lines differ {after}"
                            );
                        } else if !words.contains(&file.as_str()) {
                            assert!(
                                std::fs::read(&want).unwrap() == std::fs::read(&got).unwrap(),
                                "{name}: {file} differs {after}"
                            );
                        }
                    }
                    compared = files.len() - words.len();
                }
            }
        }
        assert!(
            killed >= 3,
            "{name}: only {killed} of {drawn} kills fell inside a run"
        );
        eprintln!(
            "{name}: {killed} of {drawn} kills fell inside a {} ms run; after each, run again: {compared} files the same as the unkilled run's",
            took.as_millis()
        );
        killed
    }

    /// A file a kill left: empty, absent, or a byte prefix of the whole run's.
    fn is_prefix(whole: &Path, killed: &Path) -> bool {
        let whole = std::fs::read(whole).unwrap();
        std::fs::read(killed).map_or(true, |k| whole.starts_with(&k))
    }

    /// Whether `killed` is absent, empty or the whole of `whole`: a file written whole.
    fn whole_or_absent(whole: &Path, killed: &Path) -> bool {
        let killed = std::fs::read(killed).unwrap_or_default();
        killed.is_empty() || killed == std::fs::read(whole).unwrap()
    }

    #[test]
    fn a_sweep_killed_anywhere_resumes_to_the_same_bytes() {
        let sweep = |out: &Path| {
            [
                "sweep",
                "--quick",
                "--shard",
                "1/31",
                "--threads",
                "1",
                "-o",
                s(out),
            ]
            .map(String::from)
            .to_vec()
        };
        kill_and_resume("kill-sweep", sweep, RESULTS_FOLDER, a_killed_results_folder);
    }

    /// What a sweep or a merge writes: its results and its description.
    const RESULTS_FOLDER: Same = Same::Files(&["results.jsonl", "sweep.json"]);

    /// What a kill left of a results folder `out`, against the unkilled run's `whole`: one
    /// thread appends in the plan's order, so its results are the start of the whole; the
    /// description is written whole or not at all.
    fn a_killed_results_folder(whole: &Path, out: &Path) {
        let file = |name: &str| (whole.join(name), out.join(name));
        let (want, got) = file("results.jsonl");
        assert!(is_prefix(&want, &got));
        let (want, got) = file("sweep.json");
        assert!(whole_or_absent(&want, &got));
    }

    #[test]
    fn a_merge_killed_anywhere_resumes_to_the_same_bytes() {
        let dir = scratch("kill-merge-shards");
        let (a, b) = (dir.join("a"), dir.join("b"));
        ok(&["sweep", "--quick", "--shard", "1/31", "-o", s(&a)]);
        ok(&["sweep", "--quick", "--shard", "2/31", "-o", s(&b)]);
        let merge = |out: &Path| {
            ["merge", s(&a), s(&b), "-o", s(out)]
                .map(String::from)
                .to_vec()
        };
        kill_and_resume("kill-merge", merge, RESULTS_FOLDER, a_killed_results_folder);
    }

    #[test]
    fn a_recording_killed_anywhere_is_the_start_of_the_whole_and_says_so() {
        let demo = |out: &Path| {
            std::fs::create_dir_all(out).unwrap();
            ["demo", "--duration", "300", "-o", s(&out.join("demo.mcap"))]
                .map(String::from)
                .to_vec()
        };
        kill_and_resume(
            "kill-record",
            demo,
            Same::Files(&["demo.mcap"]),
            |whole, out| {
                let (whole, killed) = (whole.join("demo.mcap"), out.join("demo.mcap"));
                // Written in place, front to back: what a kill leaves is the start of the file.
                assert!(is_prefix(&whole, &killed));
                if !killed.exists()
                    || std::fs::read(&killed).unwrap() == std::fs::read(&whole).unwrap()
                {
                    return;
                }
                // Read back, it is either refused in one line or read with a warning that it
                // ends early: never taken for a whole recording.
                let out = bfuse(&["trace", "info", s(&killed)]);
                let stderr = String::from_utf8_lossy(&out.stderr);
                if out.status.success() {
                    assert!(stderr.contains("ends early"), "{stderr}");
                } else {
                    assert_eq!(out.status.code(), Some(2), "{stderr}");
                    assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
                }
            },
        );
    }

    /// Every file a kill left under `out` is byte-identical to the unkilled run's of that
    /// name (written whole, or not at all), `but` aside.
    fn only_whole_files(whole: &Path, out: &Path, but: &[&str]) {
        if !out.exists() {
            return;
        }
        for file in visible_files(out) {
            if but.contains(&file.as_str()) {
                continue;
            }
            let want = std::fs::read(whole.join(&file));
            assert!(
                want.is_ok_and(|w| w == std::fs::read(out.join(&file)).unwrap()),
                "{file}: a kill left part of it, or a file the unkilled run did not write"
            );
        }
    }

    #[test]
    fn teach_killed_anywhere_leaves_only_whole_files_and_runs_again_to_the_same_bytes() {
        let teach = |out: &Path| {
            [
                "teach",
                "--style",
                "left",
                "--direction",
                "cw",
                "--rounds",
                "1",
                "-o",
                s(out),
            ]
            .map(String::from)
            .to_vec()
        };
        let same = Same::Folder {
            lines: &[],
            words: &[],
        };
        kill_and_resume("kill-teach", teach, same, |whole, out| {
            only_whole_files(whole, out, &[]);
        });
    }

    #[test]
    fn reproduce_killed_anywhere_resumes_to_the_same_bytes() {
        let reproduce = |out: &Path| {
            ["reproduce", "--quick", "-o", s(out)]
                .map(String::from)
                .to_vec()
        };
        // The sweep's threads append its lines as they finish; the report's words name
        // its folder and the time it took.
        let lines = &["results/results.jsonl"];
        let words = &["report.md", "index.html"];
        kill_and_resume(
            "kill-reproduce",
            reproduce,
            Same::Folder { lines, words },
            |whole, out| {
                // What a kill left of the results: whole lines of the unkilled run's (the
                // last may be cut short: a resume drops it), in any order.
                let results = out.join("results/results.jsonl");
                if let Ok(text) = std::fs::read_to_string(&results) {
                    let all = sorted_lines(&whole.join("results/results.jsonl"));
                    let complete = text.rsplit_once('\n').map_or("", |(done, _)| done);
                    for line in complete.lines() {
                        assert!(all.binary_search(&line.to_string()).is_ok(), "{line}");
                    }
                }
                let mut but = vec!["results/results.jsonl"];
                but.extend(words);
                only_whole_files(whole, out, &but);
            },
        );
    }
}
