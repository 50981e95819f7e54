//! Teaching by correction (issue 21): the teacher's takeovers are recorded and marked, a
//! corrected controller fits the teacher better where it erred, corrections do not undo what
//! the demonstration taught, and nothing depends on the thread count.

use experiment::sweep::{self, Demonstration, Job, Scene, SweepConfig};
use experiment::teach::{self, TeachConfig};
use teacher::Style;
use world::{Geometry, Sense, World};

fn office() -> (World, Geometry) {
    let world = World::builtin("office").unwrap();
    let geometry = Geometry::new(&world.map, true);
    (world, geometry)
}

fn scene<'a>(world: &'a World, geometry: &'a Geometry) -> Scene<'a> {
    Scene {
        geometry,
        map: &world.map,
        annotations: world.annotations.as_ref().unwrap(),
    }
}

/// The quick experiment's judged runs: a minute each.
fn quick() -> SweepConfig {
    SweepConfig {
        run_duration_s: 60.0,
        ..SweepConfig::default()
    }
}

const ALL_TYPES: u8 = 255;

fn controller(demo: &Demonstration, bits: u8, config: &SweepConfig) -> behaviors::Controller {
    sweep::learn_controller(demo, bits, config).unwrap().0
}

/// Median heading error (degrees) of `controller` on the steps the teacher drove in
/// `traces`: how far it would have steered from the teacher there.
fn error_on_takeovers(
    controller: &behaviors::Controller,
    traces: &[trace::Demonstration],
    bits: u8,
    config: &SweepConfig,
) -> f64 {
    let data = sweep::learn_config(bits, config).data;
    let pooled = learn::pool(traces, &data).unwrap();
    let node = &controller.nodes()[0];
    let errors: Vec<f64> = pooled.segments[0]
        .bacs
        .iter()
        .flat_map(|b| {
            let resolved = node.resolve(b.bac);
            let used: Vec<f64> = b
                .bac
                .active()
                .iter()
                .map(|p| resolved.weights[p.index()])
                .collect();
            b.samples
                .iter()
                .map(move |s| learn::heading_error_deg(&used, s))
                .collect::<Vec<_>>()
        })
        .collect();
    assert!(errors.len() > 50, "only {} steps taken over", errors.len());
    learn::quantile(&errors, 0.5)
}

#[test]
fn takeovers_are_marked_in_the_correction_traces_and_only_they_are_learned_from() {
    let (world, geometry) = office();
    let scene = scene(&world, &geometry);
    let config = quick();
    let demo = sweep::demonstrate(&scene, Style::Centre, Sense::Cw, &config).unwrap();
    let weak = controller(&demo, ALL_TYPES, &config);
    let teach_config = TeachConfig::default();
    let correction = teach::correct(&scene, &demo, &weak, &config, &teach_config, 1).unwrap();
    assert!(correction.takeovers > 0, "the teacher never took over");
    assert!(correction.takeover_s <= teach_config.budget_s + 0.1 + 1e-9);
    assert_eq!(correction.traces.len(), correction.files.len());
    let mut takeovers = 0;
    for file in &correction.files {
        let read = trace::read_trace(file, &trace::ReadOptions::default()).unwrap();
        let marks: Vec<bool> = read
            .events
            .iter()
            .filter_map(|e| {
                let v: serde_json::Value = serde_json::from_str(&e.json).unwrap();
                v.get("takeover").and_then(|t| t.as_bool())
            })
            .collect();
        // On, off, on, off, … (a trace may end while the teacher drives).
        assert!(!marks.is_empty());
        assert!(
            marks.iter().enumerate().all(|(i, &on)| on == (i % 2 == 0)),
            "{marks:?}"
        );
        takeovers += marks.iter().filter(|&&on| on).count();
    }
    assert_eq!(takeovers, correction.takeovers);
    let data = sweep::learn_config(ALL_TYPES, &config).data;
    let pooled = learn::pool(&correction.traces, &data).unwrap();
    let taken: usize = pooled.traces.iter().map(|t| t.steps + t.idle).sum();
    let lead_in: usize = pooled.traces.iter().map(|t| t.lead_in).sum();
    assert!(lead_in > 0, "each takeover has a lead-in");
    // What is learned from is what the teacher drove: its seconds, to a step per takeover
    // (the hand-back step is recorded with the learner's command).
    let driven = (correction.takeover_s / 0.1).round() as usize;
    assert!(
        taken.abs_diff(driven) <= correction.takeovers,
        "{taken} steps learned from, {driven} driven by the teacher"
    );
}

#[test]
fn a_corrected_controller_steers_closer_to_the_teacher_where_it_erred() {
    let (world, geometry) = office();
    let scene = scene(&world, &geometry);
    let config = quick();
    let demo = sweep::demonstrate(&scene, Style::Centre, Sense::Cw, &config).unwrap();
    let teach_config = TeachConfig::default();
    let before = controller(&demo, ALL_TYPES, &config);
    // Corrections to learn from (round 1's starts), and others held out (round 9's).
    let taught = teach::correct(&scene, &demo, &before, &config, &teach_config, 1).unwrap();
    let held_out = teach::correct(&scene, &demo, &before, &config, &teach_config, 9).unwrap();
    let mut traces = vec![demo.recorded.clone()];
    traces.extend(taught.traces);
    let after = sweep::learn_subset(&demo.name, &traces, ALL_TYPES, &config)
        .unwrap()
        .controller;
    let was = error_on_takeovers(&before, &held_out.traces, ALL_TYPES, &config);
    let is = error_on_takeovers(&after, &held_out.traces, ALL_TYPES, &config);
    eprintln!("held-out takeover steps: median heading error {was:.1}° before, {is:.1}° after");
    assert!(is < was, "{is:.1}° after correction, {was:.1}° before");
}

#[test]
fn corrections_never_undo_a_success_on_the_demonstration_s_route() {
    let (world, geometry) = office();
    let scene = scene(&world, &geometry);
    let config = quick();
    let demo = sweep::demonstrate(&scene, Style::Left, Sense::Cw, &config).unwrap();
    // A fixed slice: the full set and four-type subsets of the paper's reference.
    let slice = [
        ALL_TYPES,
        0b0000_1111,
        0b0011_1100,
        0b1111_0000,
        0b0101_0101,
    ];
    let mut succeeded = 0;
    for bits in slice {
        let taught = teach::teach(
            &scene,
            &demo,
            bits,
            &config,
            &TeachConfig::default(),
            |_| {},
        )
        .unwrap();
        let success: Vec<bool> = taught.rounds.iter().map(|r| r.result.success).collect();
        eprintln!("{}: {success:?}", sweep::subset_name(bits));
        if success[0] {
            succeeded += 1;
            assert!(
                success.iter().all(|&s| s),
                "{}: {success:?}",
                sweep::subset_name(bits)
            );
        }
    }
    assert!(
        succeeded >= 2,
        "only {succeeded} of the slice succeed at round 0"
    );
}

#[test]
fn teaching_gives_the_same_rounds_on_any_thread_count() {
    let (world, geometry) = office();
    let scene = scene(&world, &geometry);
    let config = quick();
    let demo = sweep::demonstrate(&scene, Style::Centre, Sense::Ccw, &config).unwrap();
    let demos = [demo];
    let jobs: Vec<Job> = [ALL_TYPES, 0b0011_0101, 0b0000_0111]
        .iter()
        .map(|&bits| Job { demo: 0, bits })
        .collect();
    let teach_config = TeachConfig {
        rounds: 1,
        ..TeachConfig::default()
    };
    let on = |threads| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let rounds = pool
            .install(|| teach::teach_jobs(&scene, &demos, &jobs, &config, &teach_config, || {}))
            .unwrap();
        serde_json::to_string(&rounds).unwrap()
    };
    assert_eq!(on(1), on(2));
}

#[test]
fn a_budget_that_is_no_time_is_refused() {
    let (world, geometry) = office();
    let scene = scene(&world, &geometry);
    let config = quick();
    let demo = sweep::demonstrate(&scene, Style::Left, Sense::Cw, &config).unwrap();
    for budget_s in [0.0, -1.0, f64::NAN] {
        let bad = TeachConfig {
            budget_s,
            ..TeachConfig::default()
        };
        let err = teach::teach(&scene, &demo, ALL_TYPES, &config, &bad, |_| {})
            .unwrap_err()
            .to_string();
        assert!(err.contains("takeover budget"), "{err}");
    }
}
