//! The trace format: what is recorded reads back, a cut-off file keeps what it flushed,
//! and no bytes make the reader panic.

use proptest::prelude::*;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use robot::{Command, Pose};
use sim::{Readings, RobotParams, RobotState, Simulator};
use trace::{
    Compression, ReadOptions, RearSource, Recorder, StepRecord, TraceError, TraceHeader, read_trace,
};
use world::{Geometry, World};

/// A recorded 20-second run in the office (a gentle left curve), and its true commands and
/// poses.
fn recording(compression: Compression, seconds: f64) -> (Vec<u8>, Vec<Command>, Vec<Pose>) {
    let world = World::builtin("office").unwrap();
    let geometry = Geometry::new(&world.map, true);
    let params = RobotParams::default();
    let mut sim = Simulator::new(&geometry, params.clone());
    let start = Pose::new(14.0, 0.0, std::f64::consts::PI);
    let header = TraceHeader::simulated(&params, Some(&world.map), start, compression);
    let mut recorder = Recorder::new(Vec::new(), &header).unwrap();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
    let mut state = RobotState::at(start);
    let mut readings = Readings::default();
    let (mut commands, mut poses) = (Vec::new(), Vec::new());
    let steps = (seconds / params.dt).round() as usize;
    for i in 0..steps {
        sim.sense(&state.pose, &mut rng, &mut readings);
        let command = Command {
            v: 0.3,
            omega: 0.05 * (i as f64 * 0.1).sin(),
        };
        let events = if i == 50 {
            vec![r#"{"goal":"test"}"#.to_string()]
        } else {
            vec![]
        };
        recorder
            .record(&StepRecord {
                time: state.time,
                laser: &readings.laser,
                sonar: &readings.sonar,
                command,
                pose: state.pose,
                events: &events,
            })
            .unwrap();
        commands.push(command);
        poses.push(state.pose);
        sim.step(&mut state, command);
    }
    (recorder.finish().unwrap(), commands, poses)
}

mod round_trip {
    use super::*;

    #[test]
    fn every_step_reads_back_with_its_command_pose_and_sensors() {
        for compression in [Compression::None, Compression::Zstd, Compression::Lz4] {
            let (bytes, commands, poses) = recording(compression, 20.0);
            let trace = read_trace(&bytes, &ReadOptions::default()).unwrap();
            assert_eq!(trace.steps.len(), 200, "{compression:?}");
            assert!(!trace.truncated);
            assert_eq!(trace.rear, RearSource::Sonar);
            assert!(trace.warnings.is_empty(), "{:?}", trace.warnings);
            for (i, step) in trace.steps.iter().enumerate() {
                assert!((step.time - i as f64 * 0.1).abs() < 1e-6);
                assert_eq!(step.command, commands[i]);
                let gt = step.ground_truth.unwrap();
                assert!((gt.x - poses[i].x).abs() < 1e-12 && (gt.y - poses[i].y).abs() < 1e-12);
                assert!((gt.theta - poses[i].theta).abs() < 1e-9);
                // map → odom (the start, static) composed with odom → base_link on /tf.
                let mapped = step
                    .map_pose
                    .expect("a pose in the map from the transforms");
                assert!((mapped.x - gt.x).abs() < 1e-9 && (mapped.y - gt.y).abs() < 1e-9);
                assert!(robot::wrap_angle(mapped.theta - gt.theta).abs() < 1e-9);
                assert_eq!(step.percept.front.readings.len(), 181);
                assert_eq!(step.percept.rear.as_ref().unwrap().readings.len(), 8);
                assert!(step.odom.is_some());
            }
            assert_eq!(trace.events.len(), 1);
            assert!((trace.events[0].time - 5.0).abs() < 1e-6);
        }
    }

    #[test]
    fn scans_read_back_within_float_precision_and_by_angle() {
        let world = World::builtin("office").unwrap();
        let geometry = Geometry::new(&world.map, true);
        let params = RobotParams::default();
        let mut sim = Simulator::new(&geometry, params.clone());
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
        let mut readings = Readings::default();
        sim.sense(
            &Pose::new(14.0, 0.0, std::f64::consts::PI),
            &mut rng,
            &mut readings,
        );
        let expected = sim.percept(&readings);
        let (bytes, _, _) = recording(Compression::Zstd, 1.0);
        let got = &read_trace(&bytes, &ReadOptions::default()).unwrap().steps[0].percept;
        for (a, b) in got.front.readings.iter().zip(&expected.front.readings) {
            assert!((a.angle - b.angle).abs() < 1e-6, "{a:?} {b:?}");
            assert!((a.range - b.range).abs() < 1e-5, "{a:?} {b:?}");
        }
        let (ra, rb) = (got.rear.as_ref().unwrap(), expected.rear.as_ref().unwrap());
        let mut ra = ra.readings.clone();
        let mut rb = rb.readings.clone();
        ra.sort_by(|a, b| a.angle.total_cmp(&b.angle));
        rb.sort_by(|a, b| a.angle.total_cmp(&b.angle));
        for (a, b) in ra.iter().zip(&rb) {
            assert!((a.angle - b.angle).abs() < 1e-9 && (a.range - b.range).abs() < 1e-5);
        }
    }

    #[test]
    fn every_channel_of_the_format_is_present() {
        let (bytes, _, _) = recording(Compression::Zstd, 2.0);
        let trace = read_trace(&bytes, &ReadOptions::default()).unwrap();
        let topic = |name: &str| trace.topics.iter().find(|t| t.name == name).unwrap();
        let mut names: Vec<&str> = trace.topics.iter().map(|t| t.name.as_str()).collect();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), trace.topics.len(), "each topic listed once");
        assert_eq!(topic("/scan").messages, 20);
        assert_eq!(topic("/sonar").messages, 20 * 16);
        assert_eq!(topic("/cmd_vel").message_type, "geometry_msgs/msg/Twist");
        assert_eq!(topic("/map").messages, 1);
        assert_eq!(topic("/tf_static").messages, 1);
        for name in [
            "/odom",
            "/tf",
            "/clock",
            "/ground_truth",
            "/bfuse/behaviors",
            "/bfuse/markers",
        ] {
            assert_eq!(topic(name).messages, 20, "{name}");
        }
        assert!(trace.container.contains("zstd"), "{}", trace.container);
    }
}

mod interrupted {
    use super::*;

    #[test]
    fn a_file_cut_anywhere_keeps_every_flushed_second() {
        let (bytes, _, _) = recording(Compression::Zstd, 10.0);
        // Cut at many points: the reader keeps all but at most the last second (10 steps)
        // before the cut's trace time, and says the file ended early.
        let full = read_trace(&bytes, &ReadOptions::default()).unwrap();
        for cut in (bytes.len() / 10..bytes.len() - 1).step_by(bytes.len() / 37) {
            match read_trace(&bytes[..cut], &ReadOptions::default()) {
                Ok(t) if t.truncated => {
                    assert!(!t.warnings.is_empty());
                    assert_eq!(t.steps[..], full.steps[..t.steps.len()]);
                }
                // Cut inside the summary, after the last message: nothing is missing.
                Ok(t) => assert_eq!(t.steps, full.steps),
                Err(TraceError::NoSteps(_)) | Err(TraceError::MissingTopic { .. }) => {
                    assert!(cut < bytes.len() / 3, "cut at {cut} lost everything");
                }
                Err(e) => panic!("cut at {cut}: {e}"),
            }
        }
    }
}

mod bad_input {
    use super::*;

    #[test]
    fn a_missing_topic_is_named_with_the_flag_that_fixes_it() {
        let (bytes, _, _) = recording(Compression::None, 1.0);
        let options = ReadOptions {
            scan_topic: "/base_scan".to_string(),
            ..ReadOptions::default()
        };
        let e = read_trace(&bytes, &options).unwrap_err().to_string();
        assert!(
            e.contains("/base_scan") && e.contains("--scan-topic") && e.contains("/scan"),
            "{e}"
        );
    }

    #[test]
    fn nan_readings_are_left_out_counted_and_warned_about() {
        let params = RobotParams::default();
        let header = TraceHeader {
            laser: &params.laser,
            sonar: None,
            map: None,
            simulated_start: None,
            dt: params.dt,
            compression: Compression::None,
        };
        let mut recorder = Recorder::new(Vec::new(), &header).unwrap();
        let mut laser = vec![3.0; 181];
        laser[10] = f64::NAN;
        laser[20] = f64::NAN;
        for i in 0..5 {
            recorder
                .record(&StepRecord {
                    time: i as f64 * 0.1,
                    laser: &laser,
                    sonar: &[],
                    command: Command { v: 0.2, omega: 0.0 },
                    pose: Pose::default(),
                    events: &[],
                })
                .unwrap();
        }
        let trace = read_trace(&recorder.finish().unwrap(), &ReadOptions::default()).unwrap();
        assert_eq!(trace.invalid_readings, 10);
        assert!(
            trace
                .warnings
                .iter()
                .any(|w| w.contains("10 laser readings")),
            "{:?}",
            trace.warnings
        );
        assert_eq!(trace.steps[0].percept.front.readings.len(), 179);
        assert_eq!(
            trace.rear,
            RearSource::Unavailable,
            "no sonar, no rear beams"
        );
    }

    #[test]
    fn a_topic_of_the_wrong_type_is_refused() {
        let (bytes, _, _) = recording(Compression::None, 1.0);
        let options = ReadOptions {
            cmd_topic: "/odom".to_string(),
            ..ReadOptions::default()
        };
        let e = read_trace(&bytes, &options).unwrap_err().to_string();
        assert!(
            e.contains("/odom") && e.contains("nav_msgs/msg/Odometry"),
            "{e}"
        );
    }

    #[test]
    fn a_corrupt_record_length_is_an_error_not_a_huge_allocation() {
        // Found by the fuzzer: a chunk whose inner record claims ~100 TB aborted the
        // process in the mcap crate's reader before lengths were bounded.
        let path = format!(
            "{}/tests/data/fuzz-huge-record.mcap",
            env!("CARGO_MANIFEST_DIR")
        );
        let bytes = std::fs::read(path).unwrap();
        assert!(read_trace(&bytes, &ReadOptions::default()).is_err());
    }

    #[test]
    fn a_string_longer_than_its_record_is_an_error_not_a_huge_allocation() {
        // Found by the fuzzer (issue 34's campaign, 2026-12-22): a 23-byte Header record
        // declaring a 2.7 GB string made the mcap crate's parser reserve 2.7 GB. The read
        // runs in this test binary again, under a 1 GB address-space limit, where asking for
        // 2.7 GB aborts the process.
        const CHILD: &str = "BFUSE_TRACE_READ_UNDER_LIMIT";
        let path = format!(
            "{}/tests/data/fuzz-huge-string.mcap",
            env!("CARGO_MANIFEST_DIR")
        );
        if std::env::var_os(CHILD).is_some() {
            let bytes = std::fs::read(path).unwrap();
            assert!(read_trace(&bytes, &ReadOptions::default()).is_err());
            return;
        }
        let me = std::env::current_exe().unwrap();
        let out = std::process::Command::new("sh")
            .arg("-c")
            .arg(r#"ulimit -v 1048576 && exec "$0" --exact "$1" --test-threads 1"#)
            .arg(me)
            .arg("bad_input::a_string_longer_than_its_record_is_an_error_not_a_huge_allocation")
            .env(CHILD, "1")
            .output()
            .unwrap();
        let said = String::from_utf8_lossy(&out.stdout);
        assert!(
            out.status.success(),
            "{said}{}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(said.contains("1 passed"), "the read did not run: {said}");
    }

    #[test]
    fn text_is_not_a_trace() {
        let e = read_trace(b"hello", &ReadOptions::default()).unwrap_err();
        assert!(matches!(e, TraceError::UnknownFormat(_)), "{e}");
    }

    #[test]
    fn bytes_flipped_all_over_an_uncompressed_trace_never_panic() {
        // Found by the property test below: a flipped record length inside an uncompressed
        // chunk made the mcap crate's reader underflow a counter.
        let (bytes, _, _) = recording(Compression::None, 0.5);
        // Every 97th byte: all record kinds are hit, and the test stays a few seconds long.
        for i in (0..bytes.len()).step_by(97) {
            let mut bad = bytes.clone();
            bad[i] ^= 176;
            let _ = read_trace(&bad, &ReadOptions::default());
        }
    }

    proptest! {
        #[test]
        fn arbitrary_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..2000)) {
            let _ = read_trace(&bytes, &ReadOptions::default());
        }

        #[test]
        fn arbitrary_bytes_after_the_magic_never_panic(
            tail in proptest::collection::vec(any::<u8>(), 0..2000),
            container in 0..3u8,
        ) {
            let magic: &[u8] = match container {
                0 => b"SQLite format 3\0",
                1 => b"\x89MCAP0\r\n",
                _ => b"#ROSBAG V2.0\n",
            };
            let mut bytes = magic.to_vec();
            bytes.extend(tail);
            let _ = read_trace(&bytes, &ReadOptions::default());
        }

    }

    proptest! {
        // A fixed seed: the same 256 corruptions in every run, so CI does not depend on luck
        // (random exploration is the fuzz target's job).
        #![proptest_config(ProptestConfig {
            rng_seed: proptest::test_runner::RngSeed::Fixed(20261214),
            ..ProptestConfig::default()
        })]

        #[test]
        fn corrupting_a_real_trace_never_panics(
            flips in proptest::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 1..8),
        ) {
            let (mut bytes, _, _) = recording(Compression::None, 0.5);
            for (i, b) in flips {
                let i = i.index(bytes.len());
                bytes[i] ^= b;
            }
            let _ = read_trace(&bytes, &ReadOptions::default());
        }
    }
}

mod foreign_bags {
    //! Bags written by rosbags and mcap-ros2-support (see tests/data/README.md).
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    const V: f64 = 0.3;
    const W: f64 = 0.05;

    /// The robot's exact pose `t` seconds after the start.
    fn pose_at(t: f64) -> (f64, f64, f64) {
        let th = W * t;
        (V / W * th.sin(), V / W * (1.0 - th.cos()), th)
    }

    /// Range from the robot's centre along robot-frame `angle` to the corridor's walls.
    fn wall_range(t: f64, angle: f64) -> f64 {
        let (_, y, th) = pose_at(t);
        let dy = (th + angle).sin();
        [2.5, -1.5]
            .iter()
            .map(|w| (w - y) / dy)
            .filter(|d| *d > 0.0)
            .fold(f64::INFINITY, f64::min)
    }

    fn check(file: &str, options: &ReadOptions, upside_down: bool) {
        let path = format!("{}/tests/data/{file}", env!("CARGO_MANIFEST_DIR"));
        let bytes = std::fs::read(&path).unwrap();
        let trace = read_trace(&bytes, options).unwrap();
        assert_eq!(trace.steps.len(), 60, "{file}");
        assert!(trace.warnings.is_empty(), "{file}: {:?}", trace.warnings);
        assert_eq!(trace.rear, RearSource::RearBeams, "{file}");
        assert!((trace.mounting.offset[0] - 0.2).abs() < 1e-9, "{file}");
        assert_eq!(trace.mounting.upside_down, upside_down, "{file}");
        for (i, step) in trace.steps.iter().enumerate() {
            assert_eq!(step.command, Command { v: V, omega: W }, "{file}");
            // Scans are taken 0.02 s after the start and every 0.1 s.
            let t = 0.02 + i as f64 * 0.1;
            assert!((step.time - i as f64 * 0.1).abs() < 1e-6);
            for target in [FRAC_PI_2, -FRAC_PI_2, 0.5] {
                let r = step
                    .percept
                    .front
                    .readings
                    .iter()
                    .min_by(|a, b| {
                        (a.angle - target)
                            .abs()
                            .total_cmp(&(b.angle - target).abs())
                    })
                    .unwrap();
                let expected = wall_range(t, r.angle);
                assert!(
                    (r.range - expected).abs() < 2e-3,
                    "{file} step {i} at {:.1}°: read {} expected {expected}",
                    r.angle.to_degrees(),
                    r.range
                );
            }
            let rear = step.percept.rear.as_ref().unwrap();
            assert!(rear.readings.iter().all(|r| r.angle.abs() > FRAC_PI_2));
        }
    }

    #[test]
    fn an_mcap_bag_with_zstd_chunks_reads_with_its_mounting_from_tf_static() {
        check("corridor-zstd.mcap", &ReadOptions::default(), false);
    }

    #[test]
    fn an_mcap_bag_written_by_rosbags_reads_the_same() {
        check("rosbags.mcap", &ReadOptions::default(), false);
    }

    #[test]
    fn an_upside_down_scanner_in_an_lz4_bag_is_mirrored_back() {
        check("upside-down-lz4.mcap", &ReadOptions::default(), true);
    }

    #[test]
    fn a_humble_db3_bag_with_twist_stamped_on_other_topics_reads() {
        let options = ReadOptions {
            scan_topic: "/base_scan".to_string(),
            cmd_topic: "/teleop/cmd_vel".to_string(),
            ..ReadOptions::default()
        };
        check("corridor.db3", &options, false);
    }

    #[test]
    fn ros1_bags_read_the_same_uncompressed_and_with_lz4_chunks() {
        check("corridor.bag", &ReadOptions::default(), false);
        check("corridor-lz4.bag", &ReadOptions::default(), false);
    }

    #[test]
    fn a_ros1_bag_with_bz2_chunks_and_twist_stamped_on_other_topics_reads() {
        let options = ReadOptions {
            scan_topic: "/base_scan".to_string(),
            cmd_topic: "/teleop/cmd_vel".to_string(),
            ..ReadOptions::default()
        };
        check("corridor-bz2.bag", &options, false);
    }

    #[test]
    fn a_ros1_bag_cut_short_keeps_its_whole_chunks() {
        let path = format!("{}/tests/data/corridor-lz4.bag", env!("CARGO_MANIFEST_DIR"));
        let bytes = std::fs::read(path).unwrap();
        let whole = read_trace(&bytes, &ReadOptions::default()).unwrap();
        let cut = read_trace(&bytes[..bytes.len() * 2 / 3], &ReadOptions::default()).unwrap();
        assert!(cut.truncated && !whole.truncated);
        assert!(!cut.steps.is_empty() && cut.steps.len() < whole.steps.len());
        assert_eq!(cut.steps[..], whole.steps[..cut.steps.len()]);
    }

    #[test]
    fn readings_without_a_return_are_counted_and_read_as_the_maximum() {
        let path = format!(
            "{}/tests/data/corridor-zstd.mcap",
            env!("CARGO_MANIFEST_DIR")
        );
        let trace = read_trace(&std::fs::read(path).unwrap(), &ReadOptions::default()).unwrap();
        // Along the corridor, beams near 0° and ±180° see no wall within 10 m.
        assert!(trace.no_return_readings > 0 && trace.invalid_readings == 0);
        let max = trace.steps[0].percept.front.max_range;
        // Moved from the laser (0.2 m ahead) to the centre, a no-return beam reads about max.
        assert!(
            trace.steps[0]
                .percept
                .front
                .readings
                .iter()
                .any(|r| (r.range - max).abs() < 0.21)
        );
    }

    #[test]
    fn mounting_flags_override_tf_static() {
        let path = format!(
            "{}/tests/data/corridor-zstd.mcap",
            env!("CARGO_MANIFEST_DIR")
        );
        let bytes = std::fs::read(path).unwrap();
        let options = ReadOptions {
            mounting: Some(trace::Mounting {
                offset: [0.0, 0.0],
                yaw: 0.0,
                upside_down: true,
            }),
            ..ReadOptions::default()
        };
        let trace = read_trace(&bytes, &options).unwrap();
        assert!(trace.mounting.upside_down && trace.mounting.offset == [0.0, 0.0]);
    }

    #[test]
    fn commands_older_than_the_limit_leave_their_scans_out_with_a_warning() {
        let path = format!(
            "{}/tests/data/corridor-zstd.mcap",
            env!("CARGO_MANIFEST_DIR")
        );
        let bytes = std::fs::read(path).unwrap();
        // Commands come every 50 ms and scans 20 ms after one: with a 10 ms limit none count.
        let options = ReadOptions {
            max_command_age: 0.01,
            ..ReadOptions::default()
        };
        let e = read_trace(&bytes, &options).unwrap_err().to_string();
        assert!(e.contains("0.01 s"), "{e}");
    }
}
