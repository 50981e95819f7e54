//! The live loops on a link within this process: a simulated robot publishes what a real one
//! would, and `drive`, `Recording` and `serve_sim` run exactly as they do on a robot.

use link::{Link, MemoryLink, Qos};
use live::types::{BOOL, LASER_SCAN, TWIST};
use live::{
    DriveSetup, DriveTopics, Driver, Ending, Limits, Notice, RecordSetup, Recording, SimSetup,
};
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use robot::{Command, Pose};
use sim::{RobotParams, Simulator};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::Receiver;
use std::time::{Duration, Instant};
use trace::{Compression, StepEncoder, StepRecord, Topic, TraceHeader};
use world::Geometry;

fn controller() -> behaviors::Controller {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/left-wall.json");
    behaviors::parse_controller(&std::fs::read(path).unwrap()).unwrap()
}

/// A robot a person corrects, on a memory link: its commands heard, its scans and the
/// person's teleop node to publish.
struct Corrected {
    link: MemoryLink,
    heard: Receiver<link::Delivery>,
    scan_out: Box<dyn link::Outlet>,
    teleop_out: Box<dyn link::Outlet>,
}

fn corrected_robot() -> Corrected {
    let link = MemoryLink::new();
    let heard = link
        .subscribe("/cmd_vel", Some(TWIST), Qos::Reliable)
        .unwrap();
    let scan_out = link.advertise("/scan", LASER_SCAN, Qos::Sensor).unwrap();
    let teleop_out = link
        .advertise("/teleop/cmd_vel", TWIST, Qos::Reliable)
        .unwrap();
    Corrected {
        link,
        heard,
        scan_out,
        teleop_out,
    }
}

/// The office's geometry and the pose of its `south` start.
fn office() -> (world::OccupancyMap, Geometry, Pose) {
    let office = world::World::builtin("office").unwrap();
    let (map, annotations) = (office.map, office.annotations.unwrap());
    let geometry = Geometry::new(&map, true);
    let sim = Simulator::new(&geometry, RobotParams::default());
    let start = sim::resolve_start(
        &"south".parse().unwrap(),
        &geometry,
        Some(&annotations),
        |p| sim.collides(p),
        &mut Xoshiro256PlusPlus::seed_from_u64(1),
    )
    .unwrap();
    (map, geometry, start)
}

/// A robot that stands still.
struct Still;

impl sim::Pilot for Still {
    fn decide(&mut self, _: &robot::Percept, _: &sim::RobotState) -> sim::Decision {
        sim::Decision::default()
    }
}

/// `n` scans of a robot standing at the office's south start, as CDR, 0.1 s apart.
fn scans(n: usize) -> Vec<Vec<u8>> {
    let (map, geometry, start) = office();
    let params = RobotParams::default();
    let mut sim = Simulator::new(&geometry, params.clone());
    let header = TraceHeader::simulated(&params, Some(&map), start, Compression::None);
    let mut encoder = StepEncoder::new(&header);
    let mut pilot = Still;
    let mut state = sim::RobotState::at(start);
    let mut readings = sim::Readings::default();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(2);
    let mut out = Vec::new();
    while out.len() < n {
        let messages = sim::step_pilot(
            &mut sim,
            &mut pilot,
            &mut state,
            &mut readings,
            &mut rng,
            |s| encoder.step(&StepRecord::from(s)),
        );
        out.extend(
            messages
                .into_iter()
                .filter(|(t, _)| *t == Topic::Scan)
                .map(|(_, cdr)| cdr),
        );
    }
    out
}

fn setup(watchdog_ms: u64) -> DriveSetup {
    DriveSetup {
        controller: controller(),
        limits: Limits::new(0.5, 90.0, 0.3, 100.0).unwrap(),
        watchdog: Duration::from_millis(watchdog_ms),
        mounting: Some(trace::Mounting::default()),
        topics: DriveTopics {
            scan: "/scan".into(),
            sonar: None,
            estop: "/e_stop".into(),
            command: "/cmd_vel".into(),
            teleop: None,
        },
        duration: None,
        expect_listener: true,
    }
}

fn commands(rx: &Receiver<link::Delivery>) -> Vec<Command> {
    rx.try_iter()
        .map(|d| trace::live::read_twist(&d.unwrap().cdr, false).unwrap())
        .collect()
}

/// Waits until `cond` holds, up to 10 s (a failing test ends; a passing one does not wait).
fn eventually(mut cond: impl FnMut() -> bool) -> bool {
    let until = Instant::now() + Duration::from_secs(10);
    while Instant::now() < until {
        if cond() {
            return true;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    false
}

/// Whether two commands agree to rounding (the governor's steps add and subtract).
fn near(a: Command, b: Command) -> bool {
    (a.v - b.v).abs() < 1e-9 && (a.omega - b.omega).abs() < 1e-9
}

/// A drive with a person's teleop topic, accelerating fast enough that each command is
/// the one wanted.
fn corrected_setup() -> DriveSetup {
    let mut setup = setup(500);
    setup.limits = Limits::new(0.5, 90.0, 100.0, 10_000.0).unwrap();
    setup.topics.teleop = Some("/teleop/cmd_vel".into());
    setup
}

mod driving {
    use super::*;

    #[test]
    fn scans_drive_the_robot_and_every_way_out_ends_at_zero() {
        let link = MemoryLink::new();
        let heard = link
            .subscribe("/cmd_vel", Some(TWIST), Qos::Reliable)
            .unwrap();
        let scan_out = link.advertise("/scan", LASER_SCAN, Qos::Sensor).unwrap();
        let estop_out = link.advertise("/e_stop", BOOL, Qos::Reliable).unwrap();
        let stop = Arc::new(AtomicBool::new(false));
        let notices = Arc::new(std::sync::Mutex::new(Vec::<Notice>::new()));
        let driving = {
            let (link, stop, notices) = (link.clone(), Arc::clone(&stop), Arc::clone(&notices));
            std::thread::spawn(move || {
                live::drive(&link, &setup(300), None, &stop, &mut |n| {
                    notices.lock().unwrap().push(n)
                })
            })
        };
        let mut received = Vec::new();
        assert!(
            eventually(|| scan_out.subscribers() == 1),
            "drive subscribes"
        );
        for cdr in scans(20) {
            scan_out.publish(&cdr).unwrap();
            std::thread::sleep(Duration::from_millis(10));
        }
        assert!(
            eventually(|| {
                received.extend(commands(&heard));
                received.iter().filter(|c| c.v > 0.0).count() >= 10
            }),
            "the controller drives forward: {received:?}"
        );
        // The scans stop: zero, and a warning, once the watchdog has passed.
        assert!(eventually(|| {
            received.extend(commands(&heard));
            received.last() == Some(&Command::default())
        }));
        assert!(
            notices
                .lock()
                .unwrap()
                .iter()
                .any(|n| matches!(n, Notice::Stale { never: false, .. })),
            "{:?}",
            notices.lock().unwrap()
        );
        // The e-stop holds zero while scans come.
        estop_out.publish(&[0, 1, 0, 0, 1]).unwrap();
        assert!(eventually(|| notices
            .lock()
            .unwrap()
            .contains(&Notice::EStop { on: true })));
        received.clear();
        for cdr in scans(5) {
            scan_out.publish(&cdr).unwrap();
        }
        std::thread::sleep(Duration::from_millis(50));
        received.extend(commands(&heard));
        assert!(
            !received.is_empty() && received.iter().all(|c| *c == Command::default()),
            "{received:?}"
        );
        // A stop: the loop ends with a final zero.
        stop.store(true, Ordering::SeqCst);
        let summary = driving.join().unwrap().unwrap();
        assert_eq!(summary.ending, Ending::Stopped);
        assert!(summary.scans_driven >= 20, "{summary:?}");
        assert_eq!(commands(&heard).last(), Some(&Command::default()));
    }

    #[test]
    fn a_stale_scan_neither_commands_nor_renews_the_watchdog_but_a_restarted_clock_drives() {
        let setup = corrected_setup();
        let t0 = Instant::now();
        let ms = |m: u64| t0 + Duration::from_millis(m);
        let mut driver = Driver::new(&setup, t0, "ros2 topic list");
        let scans = scans(30);
        let mut quiet = |_| {};
        for (k, scan) in scans.iter().enumerate().take(15).skip(10) {
            assert!(driver.scan(scan, ms(100 * k as u64), &mut quiet).is_some());
        }
        // 14 again (duplicated), then 12 (overtaken on the link): not driven.
        assert!(driver.scan(&scans[14], ms(1450), &mut quiet).is_none());
        assert!(driver.scan(&scans[12], ms(1800), &mut quiet).is_none());
        assert_eq!((driver.scans_driven(), driver.stale_scans()), (5, 2));
        // The watchdog counts from scan 14 (1.4 s), not from the stale ones.
        assert_eq!(driver.watch(ms(1850), &mut quiet), None);
        assert_eq!(driver.watch(ms(1900), &mut quiet), Some(Command::default()));
        // A driver restarted on simulated time: its clock went back 1.3 s, so a new stream.
        assert!(driver.scan(&scans[1], ms(2000), &mut quiet).is_some());
        assert!(driver.scan(&scans[2], ms(2100), &mut quiet).is_some());
        assert_eq!(driver.watch(ms(2150), &mut quiet), None);
    }

    #[test]
    fn a_fresh_teleop_command_takes_over_and_a_second_without_one_hands_back() {
        let setup = corrected_setup();
        let t0 = Instant::now();
        let at = |k: u64| t0 + Duration::from_millis(100 * k);
        let mut driver = Driver::new(&setup, t0, "ros2 topic list");
        let mut notices = Vec::new();
        let scans = scans(30);
        let person = Command {
            v: 0.2,
            omega: -0.3,
        };
        let scan = |driver: &mut Driver, k: u64, notices: &mut Vec<Notice>| {
            driver
                .scan(&scans[k as usize], at(k), &mut |n| notices.push(n))
                .unwrap()
                .command
        };
        // The governor's first command is zero (no time to accelerate in yet).
        scan(&mut driver, 1, &mut notices);
        let controller = scan(&mut driver, 2, &mut notices);
        assert!(controller.v > 0.0 && controller != person, "{controller:?}");
        // The person commands: the robot gets it, from the first scan on.
        for k in 3..=6 {
            driver.teleop(&trace::live::twist(person), at(k)).unwrap();
            let command = scan(&mut driver, k, &mut notices);
            assert!(near(command, person), "scan {k}: {command:?}");
        }
        let takeovers = |notices: &[Notice]| -> Vec<Notice> {
            let takeover = |n: &&Notice| matches!(n, Notice::Takeover { .. });
            notices.iter().filter(takeover).cloned().collect()
        };
        assert_eq!(takeovers(&notices), [Notice::Takeover { on: true }]);
        // The teleop node falls silent: its last command holds while fresh (the watchdog,
        // 0.5 s), then zero, and a second later the controller drives again.
        let mut after: Vec<Command> = (7..=20)
            .map(|k| scan(&mut driver, k, &mut notices))
            .collect();
        assert!(after[..4].iter().all(|c| near(*c, person)), "{after:?}");
        assert!(
            after[4..].iter().all(|c| *c == Command::default()),
            "{after:?}"
        );
        assert!(driver.taken_over());
        after.push(scan(&mut driver, 21, &mut notices));
        assert!(!driver.taken_over(), "{after:?}");
        assert_eq!(
            takeovers(&notices),
            [
                Notice::Takeover { on: true },
                Notice::Takeover { on: false }
            ]
        );
        assert!(after[14].v > 0.0, "the controller drives: {after:?}");
        // A teleop node that publishes zero when let go does not take over.
        driver
            .teleop(&trace::live::twist(Command::default()), at(22))
            .unwrap();
        let next = scan(&mut driver, 22, &mut notices);
        assert!(next.v > 0.0 && !driver.taken_over(), "{next:?}");
        assert_eq!(driver.takeovers(), 1);
    }

    #[test]
    fn drive_commands_the_persons_twist_while_it_is_fresh() {
        let Corrected {
            link,
            heard,
            scan_out,
            teleop_out,
        } = corrected_robot();
        let stop = Arc::new(AtomicBool::new(false));
        let driving = {
            let (link, stop) = (link.clone(), Arc::clone(&stop));
            std::thread::spawn(move || {
                live::drive(&link, &corrected_setup(), None, &stop, &mut |_| {})
            })
        };
        assert!(
            eventually(|| scan_out.subscribers() == 1 && teleop_out.subscribers() == 1),
            "drive subscribes"
        );
        let person = Command { v: 0.1, omega: 0.4 };
        let mut received = Vec::new();
        for cdr in scans(20) {
            teleop_out.publish(&trace::live::twist(person)).unwrap();
            scan_out.publish(&cdr).unwrap();
            std::thread::sleep(Duration::from_millis(10));
        }
        assert!(
            eventually(|| {
                received.extend(commands(&heard));
                received.iter().filter(|c| near(**c, person)).count() >= 10
            }),
            "the robot gets the person's command: {received:?}"
        );
        stop.store(true, Ordering::SeqCst);
        let summary = driving.join().unwrap().unwrap();
        assert_eq!(summary.takeovers, 1, "{summary:?}");
        assert_eq!(commands(&heard).last(), Some(&Command::default()));
    }

    #[test]
    fn a_shutdown_from_the_robots_side_ends_the_drive_at_zero() {
        let link = MemoryLink::new();
        let heard = link
            .subscribe("/cmd_vel", Some(TWIST), Qos::Reliable)
            .unwrap();
        let stop = AtomicBool::new(false);
        link.request_stop();
        let mut notices = Vec::new();
        let summary =
            live::drive(&link, &setup(300), None, &stop, &mut |n| notices.push(n)).unwrap();
        assert_eq!(summary.ending, Ending::Shutdown);
        assert_eq!(commands(&heard), [Command::default()]);
    }
}

mod recorded_drive {
    use super::*;
    use behaviors::{PrimitiveConfig, PrimitiveSet};
    use learn::{DataConfig, LearnConfig, LeastSquares};
    use live::DriveRecording;
    use robot::HeadingMap;
    use trace::takeover::takeover_switch;

    /// Publishes `scan` and waits for the one command that answers it.
    fn drive_one(
        scan_out: &dyn link::Outlet,
        heard: &Receiver<link::Delivery>,
        scan: &[u8],
        sent: &mut Vec<Command>,
    ) {
        let before = sent.len();
        scan_out.publish(scan).unwrap();
        assert!(
            eventually(|| {
                sent.extend(commands(heard));
                sent.len() > before
            }),
            "a command answers scan {before}"
        );
        assert_eq!(sent.len(), before + 1, "one command per scan");
    }

    /// A drive recorded scan by scan: the controller drives 10 scans, the person the next
    /// 10 and lets go (its teleop node sends zero), the person's zero holds until the
    /// hand-back, and the controller drives 10 more.
    #[test]
    fn a_recorded_drive_marks_the_takeover_and_teaches_only_where_the_person_drove() {
        let Corrected {
            link,
            heard,
            scan_out,
            teleop_out,
        } = corrected_robot();
        let mut setup = corrected_setup();
        // The let-go zero stays fresh through the hand-back second.
        setup.watchdog = Duration::from_secs(5);
        // The first scan is stamped 0, which a trace reads as its arrival: left out.
        let scans = &scans(601)[1..];
        let person = Command {
            v: 0.2,
            omega: -0.3,
        };
        let stop = AtomicBool::new(false);
        let notices = std::sync::Mutex::new(Vec::new());
        let mut bytes = Vec::new();
        let mut sent = Vec::new();
        let (summary, taken_at, handed_back_at, driven) = std::thread::scope(|scope| {
            let driving = scope.spawn(|| {
                let recording = DriveRecording {
                    out: &mut bytes,
                    odom: None,
                    sim_time: false,
                };
                live::drive(&link, &setup, Some(recording), &stop, &mut |n| {
                    notices.lock().unwrap().push(n)
                })
            });
            assert!(
                eventually(|| scan_out.subscribers() == 1 && teleop_out.subscribers() == 1),
                "drive subscribes"
            );
            let mut k = 0;
            let drive = |k: &mut usize, sent: &mut Vec<Command>| {
                drive_one(&*scan_out, &heard, &scans[*k], sent);
                *k += 1;
            };
            while k < 10 {
                drive(&mut k, &mut sent);
            }
            let taken_at = k;
            while k < 20 {
                teleop_out.publish(&trace::live::twist(person)).unwrap();
                drive(&mut k, &mut sent);
            }
            teleop_out
                .publish(&trace::live::twist(Command::default()))
                .unwrap();
            let handed_back =
                |notices: &[Notice]| notices.contains(&Notice::Takeover { on: false });
            while !handed_back(&notices.lock().unwrap()) {
                assert!(k < scans.len() - 10, "no hand-back in {k} scans");
                drive(&mut k, &mut sent);
            }
            let handed_back_at = k - 1;
            for _ in 0..10 {
                drive(&mut k, &mut sent);
            }
            stop.store(true, Ordering::SeqCst);
            let summary = driving.join().unwrap().unwrap();
            (summary, taken_at, handed_back_at, k)
        });
        sent.extend(commands(&heard));
        assert_eq!(summary.takeovers, 1, "{summary:?}");
        assert_eq!(sent.len(), driven + 1, "the final zero");
        let trace = trace::read_trace(&bytes, &trace::ReadOptions::default()).unwrap();
        assert!(!trace.truncated);
        // Every scan is a step, carrying the command sent in answer to it.
        let recorded: Vec<Command> = trace.steps.iter().map(|s| s.command).collect();
        assert_eq!(recorded, sent[..driven]);
        assert!(recorded[taken_at..20].iter().all(|c| near(*c, person)));
        assert!(
            recorded[20..handed_back_at]
                .iter()
                .all(|c| *c == Command::default())
        );
        let messages = |topic: &str| {
            trace
                .topics
                .iter()
                .find(|t| t.name == topic)
                .map_or(0, |t| t.messages)
        };
        assert_eq!(messages("/cmd_vel"), sent.len(), "the final zero too");
        assert_eq!(messages("/scan"), driven);
        let written = summary.recorded.expect("recorded");
        assert_eq!(
            written.messages as usize,
            trace.topics.iter().map(|t| t.messages).sum::<usize>()
        );
        // The takeover at the first scan the person drove, the hand-back where it came.
        let switches: Vec<(f64, bool)> = trace
            .events
            .iter()
            .filter_map(|e| Some((e.time, takeover_switch(&e.json)?)))
            .collect();
        assert_eq!(
            switches,
            [
                (trace.steps[taken_at].time, true),
                (trace.steps[handed_back_at].time, false)
            ]
        );
        // Learned beside the same steps as a demonstration (no takeovers: every moving step
        // counts), the drive teaches only the person's 10 steps; the zero held after letting
        // go is idle, and the controller's steps are lead-in.
        let correction = trace.demonstration();
        let demonstration = trace::Demonstration {
            events: Vec::new(),
            ..correction.clone()
        };
        let moving = recorded
            .iter()
            .filter(|c| **c != Command::default())
            .count();
        let config = LearnConfig {
            data: DataConfig {
                primitives: PrimitiveSet::parse_types("AOS,AO,ROT").unwrap(),
                primitive_config: PrimitiveConfig::default(),
                heading_map: HeadingMap::for_limits(&setup.limits.speed),
                sensed_goals: false,
            },
            min_steps: 1,
            threads: 1,
        };
        let learned = learn::learn(
            &[demonstration, correction],
            &config,
            &LeastSquares::default(),
            &mut Xoshiro256PlusPlus::seed_from_u64(4),
        )
        .unwrap();
        let shares: Vec<(usize, usize, usize)> = learned
            .report
            .traces
            .iter()
            .map(|t| (t.steps, t.idle_steps, t.lead_in_steps))
            .collect();
        let idle = handed_back_at - 20;
        assert_eq!(
            shares,
            [(moving, driven - moving, 0), (10, idle, driven - 10 - idle)]
        );
    }
}

mod recording {
    use super::*;

    /// A recording of `/scan` and `/cmd_vel` alone, on wall-clock time, for `duration`.
    fn scan_and_command(duration: Option<Duration>) -> RecordSetup {
        RecordSetup {
            scan: "/scan".into(),
            command: "/cmd_vel".into(),
            sonar: None,
            odom: None,
            sim_time: false,
            duration,
        }
    }
    #[test]
    fn a_live_demonstration_reads_back_as_a_trace() {
        let link = MemoryLink::new();
        let setup = RecordSetup {
            scan: "/base_scan".into(),
            command: "/teleop/cmd_vel".into(),
            sonar: None,
            odom: None,
            sim_time: false,
            duration: None,
        };
        let stop = Arc::new(AtomicBool::new(false));
        let scan_out = link
            .advertise("/base_scan", LASER_SCAN, Qos::Sensor)
            .unwrap();
        let cmd_out = link
            .advertise("/teleop/cmd_vel", TWIST, Qos::Reliable)
            .unwrap();
        let recording = Recording::start(&link, &setup).unwrap();
        let robot = {
            let stop = Arc::clone(&stop);
            std::thread::spawn(move || {
                let forward = trace::live::twist(Command { v: 0.3, omega: 0.1 });
                for cdr in scans(30) {
                    cmd_out.publish(&forward).unwrap();
                    scan_out.publish(&cdr).unwrap();
                    std::thread::sleep(Duration::from_millis(2));
                }
                std::thread::sleep(Duration::from_millis(100));
                stop.store(true, Ordering::SeqCst);
            })
        };
        let mut notices = Vec::new();
        let (summary, bytes) = recording
            .run(Vec::new(), &stop, &mut |n| notices.push(n))
            .unwrap();
        robot.join().unwrap();
        assert_eq!(
            summary.written.counts.get("/scan"),
            Some(&30),
            "{summary:?}"
        );
        assert_eq!(
            summary.written.counts.get("/cmd_vel"),
            Some(&30),
            "{summary:?}"
        );
        assert!(notices.is_empty(), "{notices:?}");
        let trace = trace::read_trace(&bytes, &trace::ReadOptions::default()).unwrap();
        // The scans go out 2 ms apart but are stamped 0.1 s apart, so which of them find a
        // command in force at their stamp depends on the threads' timing (28 of 30 in a CI
        // run, 29 or 30 elsewhere): most do, and every one of them carries the person's.
        assert!(trace.steps.len() >= 20, "{}", trace.steps.len());
        assert!(
            trace.steps.iter().skip(1).all(|s| s.command.v == 0.3),
            "the person's commands are in force"
        );
    }

    #[test]
    fn a_lossy_link_leaves_gaps_counted_and_no_step_twice_or_out_of_order() {
        let link = MemoryLink::new();
        let setup = scan_and_command(None);
        let stop = Arc::new(AtomicBool::new(false));
        let scan_out = link.advertise("/scan", LASER_SCAN, Qos::Sensor).unwrap();
        let cmd_out = link.advertise("/cmd_vel", TWIST, Qos::Reliable).unwrap();
        let recording = Recording::start(&link, &setup).unwrap();
        let all = scans(40);
        // What a faulty link delivers of 40 scans: 10, 20 and 21 lost; 5 and 30 twice (30
        // again after 31); 16 overtaken by 17.
        let mut order: Vec<usize> = (0..40).filter(|k| ![10, 20, 21].contains(k)).collect();
        order.insert(order.iter().position(|&k| k == 5).unwrap() + 1, 5);
        order.insert(order.iter().position(|&k| k == 31).unwrap() + 1, 30);
        let at16 = order.iter().position(|&k| k == 16).unwrap();
        order.swap(at16, at16 + 1);
        let robot = {
            let stop = Arc::clone(&stop);
            std::thread::spawn(move || {
                let forward = trace::live::twist(Command { v: 0.3, omega: 0.1 });
                for k in order {
                    cmd_out.publish(&forward).unwrap();
                    scan_out.publish(&all[k]).unwrap();
                    std::thread::sleep(Duration::from_millis(2));
                }
                std::thread::sleep(Duration::from_millis(100));
                stop.store(true, Ordering::SeqCst);
            })
        };
        let (summary, bytes) = recording.run(Vec::new(), &stop, &mut |_| {}).unwrap();
        robot.join().unwrap();
        let r = summary.written.scans;
        // Kept: 40 less the 3 lost and 16, which came after 17.
        assert_eq!(summary.written.counts.get("/scan"), Some(&36), "{r}");
        assert_eq!((r.kept, r.duplicates, r.late), (36, 2, 1), "{r}");
        // Gaps: 9 → 11, 15 → 17 (16 came late), 19 → 22.
        assert_eq!((r.gaps, r.missing), (3, 4), "{r}");
        assert_eq!(r.longest, 300_000_000, "{r}");
        let trace = trace::read_trace(&bytes, &trace::ReadOptions::default()).unwrap();
        assert!(trace.steps.len() <= 36, "{}", trace.steps.len());
        assert!(
            trace.steps.windows(2).all(|w| w[0].time < w[1].time),
            "steps run forward in time, none twice"
        );
    }

    #[test]
    fn a_command_topic_of_another_type_is_refused() {
        let link = MemoryLink::new();
        let setup = scan_and_command(Some(Duration::from_secs(5)));
        let out = link.advertise("/cmd_vel", BOOL, Qos::Reliable).unwrap();
        let recording = Recording::start(&link, &setup).unwrap();
        out.publish(&[0, 1, 0, 0, 1]).unwrap();
        let e = recording
            .run(Vec::new(), &AtomicBool::new(false), &mut |_| {})
            .unwrap_err();
        assert_eq!(
            e.to_string(),
            "/cmd_vel: carries std_msgs/msg/Bool, not geometry_msgs/Twist or TwistStamped (set --cmd-topic)"
        );
    }
}

mod simulated_robot {
    use super::*;

    #[test]
    fn the_simulator_follows_commands_and_latches_its_map() {
        let (map, geometry, start) = office();
        let params = RobotParams::default();
        let mut sim = Simulator::new(&geometry, params.clone());
        let header = TraceHeader::simulated(&params, Some(&map), start, Compression::None);
        let link = MemoryLink::new();
        let scans = link
            .subscribe("/scan", Some(LASER_SCAN), Qos::Sensor)
            .unwrap();
        let commands = link.advertise("/cmd_vel", TWIST, Qos::Reliable).unwrap();
        let stop = Arc::new(AtomicBool::new(false));
        let person = {
            let (link, stop) = (link.clone(), Arc::clone(&stop));
            std::thread::spawn(move || {
                // Joins late: the latched topics are handed over all the same.
                assert!(eventually(|| commands.subscribers() == 1));
                let map = link.subscribe("/map", None, Qos::Latched).unwrap();
                let tf_static = link.subscribe("/tf_static", None, Qos::Latched).unwrap();
                let forward = trace::live::twist(Command { v: 0.4, omega: 0.0 });
                for _ in 0..100 {
                    commands.publish(&forward).unwrap();
                    std::thread::sleep(Duration::from_millis(2));
                }
                stop.store(true, Ordering::SeqCst);
                (map.try_iter().count(), tf_static.try_iter().count())
            })
        };
        let setup = SimSetup {
            rate: 20.0,
            duration: None,
        };
        let summary = live::serve_sim(
            &link,
            &mut sim,
            &header,
            setup,
            &mut Xoshiro256PlusPlus::seed_from_u64(3),
            &stop,
            &mut |n| panic!("{n}"),
        )
        .unwrap();
        let (maps, statics) = person.join().unwrap();
        assert_eq!((maps, statics), (1, 1));
        assert_eq!(summary.ending, Ending::Stopped);
        assert!(summary.distance > 0.1 && summary.stalls == 0, "{summary:?}");
        let stamps: Vec<u64> = scans
            .try_iter()
            .map(|d| trace::live::read_stamp(&d.unwrap().cdr).unwrap())
            .collect();
        assert!(stamps.len() > 5);
        assert!(
            stamps.windows(2).all(|w| w[1] - w[0] == 100_000_000),
            "10 Hz of simulated time"
        );
    }
}
