//! Learning, judged on what is identifiable (SPEC §8): the heading a learned controller
//! predicts on held-out steps, weight vectors only where the primitives are independent.

use behaviors::{
    Bac, BehaviorNetwork, Controller, Evaluator, FusionPrimitive, Primitive, PrimitiveConfig,
    PrimitiveSet,
};
use learn::{
    BacData, DataConfig, Estimator, LearnConfig, LeastSquares, NelderMead, ParticleFilter, Sample,
};
use proptest::prelude::*;
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};
use rand_xoshiro::Xoshiro256PlusPlus;
use robot::HeadingMap;
use sim::{RobotParams, Simulator};
use std::f64::consts::FRAC_PI_2;
use trace::{Compression, Demonstration, ReadOptions, Recorder, StepRecord, TraceHeader};
use world::{Geometry, World};

/// A controller whose every BAC over `types` has its own known weights.
fn known_controller(types: &str, weight: impl Fn(Bac, Primitive) -> f64) -> Controller {
    let in_use = PrimitiveSet::parse_types(types).unwrap();
    let mut fp = FusionPrimitive::new(in_use, 10);
    for index in 1..(1usize << in_use.len()) {
        let bac = Bac::from_index(in_use, index).unwrap();
        let weights = bac.active().iter().map(|p| weight(bac, p)).collect();
        fp.insert(bac, weights, None).unwrap();
    }
    Controller::new(PrimitiveConfig::default(), vec![fp]).unwrap()
}

/// Runs `controller` from several random office starts and reads the recording back.
fn recorded_run(controller: &Controller, starts: u64, seconds: f64) -> Demonstration {
    let world = World::builtin("office").unwrap();
    let geometry = Geometry::new(&world.map, true);
    let params = RobotParams::default();
    let mut traces = Vec::new();
    for seed in 0..starts {
        let mut sim = Simulator::new(&geometry, params.clone());
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let start = sim::resolve_start(
            &sim::Start::Random(None),
            &geometry,
            world.annotations.as_ref(),
            |p| sim.collides(p),
            &mut rng,
        )
        .unwrap();
        let header = TraceHeader::simulated(&params, None, start, Compression::None);
        let mut recorder = Recorder::new(Vec::new(), &header).unwrap();
        let mut pilot = experiment::NetworkPilot {
            network: BehaviorNetwork::new(controller.clone()),
            heading_map: HeadingMap::for_limits(&params.limits),
        };
        experiment::run_episode(
            &mut sim,
            &mut pilot,
            start,
            seconds,
            None,
            &mut rng,
            |step| recorder.record(&StepRecord::from(step)),
        )
        .unwrap();
        let bytes = recorder.finish().unwrap();
        traces.push(trace::read_trace(&bytes, &ReadOptions::default()).unwrap());
    }
    // One trace of all runs, times continued.
    let mut all = traces[0].clone();
    for t in &traces[1..] {
        let offset = all.steps.last().unwrap().time + 0.1;
        all.steps.extend(t.steps.iter().cloned().map(|mut s| {
            s.time += offset;
            s
        }));
    }
    all.demonstration()
}

fn config(types: &str) -> LearnConfig {
    LearnConfig {
        data: DataConfig {
            primitives: PrimitiveSet::parse_types(types).unwrap(),
            primitive_config: PrimitiveConfig::default(),
            heading_map: HeadingMap::for_limits(&robot::DriveLimits::default()),
            sensed_goals: false,
        },
        min_steps: 10,
        threads: 2,
    }
}

/// The commanded heading of a fused vector: the angle, saturated where ω saturates.
fn commanded(vector: Option<[f64; 2]>) -> f64 {
    let v = vector.unwrap_or([1.0, 0.0]);
    v[1].atan2(v[0]).clamp(-FRAC_PI_2, FRAC_PI_2)
}

/// [`held_out_errors`] of the BACs with at least 50 held-out steps, of which there must be two
/// or more for the comparison to say anything.
fn well_held_out(
    controller: &Controller,
    held_out: &[trace::DemonstrationStep],
) -> Vec<(Bac, usize, f64, f64)> {
    let judged: Vec<_> = held_out_errors(controller, held_out, TYPES)
        .into_iter()
        .filter(|(_, n, _, _)| *n >= 50)
        .collect();
    assert!(
        judged.len() >= 2,
        "only {} BACs with 50 held-out steps",
        judged.len()
    );
    judged
}

/// Per BAC of the held-out steps: (steps, median error of `controller`, median error of
/// equal weights), degrees, against the heading demonstrated in `truth`.
fn held_out_errors(
    controller: &Controller,
    held_out: &[trace::DemonstrationStep],
    types: &str,
) -> Vec<(Bac, usize, f64, f64)> {
    let in_use = PrimitiveSet::parse_types(types).unwrap();
    let map = HeadingMap::for_limits(&robot::DriveLimits::default());
    let mut evaluator = Evaluator::new(PrimitiveConfig::default());
    let mut by_bac: std::collections::BTreeMap<usize, (Bac, Vec<f64>, Vec<f64>)> =
        Default::default();
    for step in held_out {
        let outputs = *evaluator.evaluate(&step.percept);
        let bac = outputs.bac(in_use);
        if bac.active().len() < 2 {
            continue;
        }
        let truth = map.heading_from_omega(step.command.omega);
        let resolved = controller.nodes()[0].resolve(bac);
        let active: Vec<[f64; 2]> = bac.active().iter().map(|p| outputs.vector(p)).collect();
        let learned: Vec<f64> = bac
            .active()
            .iter()
            .map(|p| resolved.weights[p.index()])
            .collect();
        let equal = vec![1.0; active.len()];
        let err = |w: &[f64]| {
            (commanded(learn::fused(w, &active)) - truth)
                .abs()
                .to_degrees()
        };
        let e = by_bac
            .entry(bac.index(in_use))
            .or_insert((bac, vec![], vec![]));
        e.1.push(err(&learned));
        e.2.push(err(&equal));
    }
    by_bac
        .into_values()
        .map(|(bac, l, e)| {
            (
                bac,
                l.len(),
                learn::quantile(&l, 0.5),
                learn::quantile(&e, 0.5),
            )
        })
        .collect()
}

const TYPES: &str = "AOS,AO,ROT";

/// Distinct weights per BAC: each primitive's base weight, varied by the BAC.
fn true_weight(bac: Bac, p: Primitive) -> f64 {
    // High contrast, so that equal weights are a real baseline to beat.
    let base = [
        0.2, 0.2, 1.0, 0.1, 0.15, 0.9, 0.8, 0.05, 0.2, 0.2, 0.2, 0.2, 0.2, 0.2,
    ][p.index()];
    let in_use = PrimitiveSet::parse_types(TYPES).unwrap();
    base * (1.0 + ((bac.index(in_use) + p.index()) % 3) as f64)
}

fn split(trace: &Demonstration, share: f64) -> (Demonstration, Vec<trace::DemonstrationStep>) {
    let cut = (trace.steps.len() as f64 * share) as usize;
    let mut learning = trace.clone();
    let held_out = learning.steps.split_off(cut);
    (learning, held_out)
}

mod known_controller {
    use super::*;

    #[test]
    fn every_estimator_predicts_held_out_headings_within_3_degrees_and_beats_equal_weights() {
        let truth = known_controller(TYPES, true_weight);
        let trace = recorded_run(&truth, 6, 150.0);
        let (learning, held_out) = split(&trace, 0.7);
        let estimators: [(&str, Box<dyn Estimator>); 3] = [
            ("pf", Box::new(ParticleFilter::default())),
            ("ls", Box::new(LeastSquares::default())),
            ("nm", Box::new(NelderMead::default())),
        ];
        for (name, estimator) in estimators {
            let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
            let learned = learn::learn(
                std::slice::from_ref(&learning),
                &config(TYPES),
                &*estimator,
                &mut rng,
            )
            .unwrap();
            for (bac, n, learned_err, equal_err) in well_held_out(&learned.controller, &held_out) {
                eprintln!(
                    "{name} {bac}: {n} held-out steps, learned {learned_err:.2}°, equal weights {equal_err:.2}°"
                );
                assert!(
                    learned_err <= 3.0,
                    "{name} {bac} ({n} steps): {learned_err:.2}°"
                );
                assert!(
                    learned_err < equal_err,
                    "{name} {bac}: learned {learned_err:.2}° vs equal {equal_err:.2}°"
                );
            }
        }
    }

    #[test]
    fn with_10_degrees_of_heading_noise_the_particle_filter_stays_within_6_degrees() {
        let truth = known_controller(TYPES, true_weight);
        let trace = recorded_run(&truth, 6, 150.0);
        let (mut learning, held_out) = split(&trace, 0.7);
        let map = HeadingMap::for_limits(&robot::DriveLimits::default());
        let noise = Normal::new(0.0, 10f64.to_radians()).unwrap();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(9);
        for s in &mut learning.steps {
            let phi = map.heading_from_omega(s.command.omega) + noise.sample(&mut rng);
            s.command = map.command(phi);
        }
        let learned = learn::learn(
            std::slice::from_ref(&learning),
            &config(TYPES),
            &ParticleFilter::default(),
            &mut rng,
        )
        .unwrap();
        for (bac, n, err, _) in well_held_out(&learned.controller, &held_out) {
            assert!(err <= 6.0, "{bac} ({n} steps): {err:.2}°");
        }
    }

    #[test]
    fn the_same_seed_gives_the_same_controller_on_any_thread_count() {
        let truth = known_controller(TYPES, true_weight);
        let trace = recorded_run(&truth, 2, 60.0);
        let run = |threads| {
            let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
            let config = LearnConfig {
                threads,
                ..config(TYPES)
            };
            learn::learn(
                std::slice::from_ref(&trace),
                &config,
                &ParticleFilter::default(),
                &mut rng,
            )
            .unwrap()
            .controller
            .to_json()
        };
        let one = run(1);
        assert_eq!(one, run(2));
        assert_eq!(one, run(5));
    }
}

mod identifiable {
    use super::*;

    /// Hadamard ratio det(G) / Π Gᵢᵢ of the Gram matrix of the BAC's vectors: near 0 when
    /// some primitive is a combination of others in the data.
    fn independence(data: &BacData) -> f64 {
        let k = data.bac.active().len();
        let dot = |a: [f64; 2], b: [f64; 2]| a[0] * b[0] + a[1] * b[1];
        let mut g: Vec<Vec<f64>> = (0..k)
            .map(|i| {
                (0..k)
                    .map(|j| {
                        data.samples
                            .iter()
                            .map(|s| dot(s.vectors[i], s.vectors[j]))
                            .sum()
                    })
                    .collect()
            })
            .collect();
        let diag: f64 = (0..k).map(|i| g[i][i]).product();
        // Determinant by elimination (k ≤ 4 here).
        let mut det = 1.0;
        for c in 0..k {
            let p = (c..k)
                .max_by(|&a, &b| g[a][c].abs().total_cmp(&g[b][c].abs()))
                .unwrap();
            g.swap(c, p);
            if p != c {
                det = -det;
            }
            let pivot = g[c].clone();
            if pivot[c].abs() < 1e-300 {
                return 0.0;
            }
            det *= pivot[c];
            for row in g.iter_mut().skip(c + 1) {
                let f = row[c] / pivot[c];
                row.iter_mut()
                    .zip(&pivot)
                    .skip(c)
                    .for_each(|(x, p)| *x -= f * p);
            }
        }
        det / diag
    }

    #[test]
    fn high_contrast_weights_of_independent_primitives_are_recovered_with_cosine_098() {
        // Along straight corridors most primitives keep their directions, so in most BACs
        // some are combinations of others and their weights trade freely (the test checks
        // the rank). Where only open space is sensed, AOS_L and AOS_R point apart: their
        // ratio is identifiable, and a high-contrast ratio must come back.
        const SUBSET: &str = "AOS,ROT";
        let contrast = |_: Bac, p: Primitive| match p {
            Primitive::AosL => 1.0,
            Primitive::AosR => 0.2,
            Primitive::RotL => 0.6,
            Primitive::RotR => 0.3,
            _ => 0.5,
        };
        let truth = known_controller(SUBSET, contrast);
        let trace = recorded_run(&truth, 6, 150.0);
        let (segments, _) = learn::segments(&trace, &config(SUBSET).data).unwrap();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(2);
        let learned = learn::learn(
            std::slice::from_ref(&trace),
            &config(SUBSET),
            &ParticleFilter::default(),
            &mut rng,
        )
        .unwrap();
        let mut checked = Vec::new();
        for data in &segments[0].bacs {
            if data.bac.active().len() < 2 || data.samples.len() < 100 || independence(data) < 0.05
            {
                continue;
            }
            let got = learned.controller.nodes()[0]
                .get(data.bac)
                .unwrap()
                .weights
                .clone();
            let want: Vec<f64> = data
                .bac
                .active()
                .iter()
                .map(|p| contrast(data.bac, p))
                .collect();
            let dot: f64 = got.iter().zip(&want).map(|(a, b)| a * b).sum();
            let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
            let cosine = dot / (norm(&got) * norm(&want));
            assert!(
                cosine >= 0.98,
                "{}: learned {got:?} true {want:?} cosine {cosine:.3}",
                data.bac
            );
            checked.push(data.bac.to_string());
        }
        // The situation the comment above names must be among those checked (it once passed
        // on any single BAC that qualified), and one where a wall is in view too.
        assert!(
            checked.iter().any(|b| b == "AOS_L+AOS_R"),
            "open space alone not checked: {checked:?}"
        );
        assert!(
            checked.len() >= 2,
            "only {checked:?} identifiable with 100 steps"
        );
    }
}

mod recurring {
    use super::*;

    /// A BAC of three primitives visited three times, each time in a different geometry.
    pub(super) fn three_visits(truth: &[f64]) -> BacData {
        let in_use = PrimitiveSet::parse_types("AOS,AO").unwrap();
        let bac = Bac::from_index(in_use, 0b1110).unwrap();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(4);
        let jitter = Normal::new(0.0, 0.05).unwrap();
        let mut samples = Vec::new();
        for (visit, base) in [[0.3, 1.2, 2.2], [-0.4, 0.9, 2.6], [0.8, 1.5, -1.0]]
            .iter()
            .enumerate()
        {
            for i in 0..40 {
                let vectors: Vec<[f64; 2]> = base
                    .iter()
                    .map(|a: &f64| {
                        let a = a + jitter.sample(&mut rng);
                        [a.cos(), a.sin()]
                    })
                    .collect();
                let target = learn::fused(truth, &vectors).unwrap();
                samples.push(Sample {
                    time: visit as f64 * 100.0 + i as f64 * 0.1,
                    vectors,
                    target,
                });
            }
        }
        BacData {
            bac,
            sources: vec![samples.len()],
            samples,
            visits: 3,
        }
    }

    #[test]
    fn a_bac_met_in_three_sub_segments_gets_one_estimate_that_fits_all_three() {
        let truth = [0.9, 0.2, 0.5];
        let data = three_visits(&truth);
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
        let estimate = ParticleFilter::default().estimate(&data, &mut rng);
        for visit in data.samples.chunks(40) {
            let errors: Vec<f64> = visit
                .iter()
                .map(|s| learn::heading_error_deg(&estimate.weights, s))
                .collect();
            let median = learn::quantile(&errors, 0.5);
            assert!(
                median <= 3.0,
                "visit at {:.0} s: {median:.2}° with {:?}",
                visit[0].time,
                estimate.weights
            );
        }
    }
}

mod pooling {
    use super::*;
    use trace::TraceEvent;

    fn event(time: f64, json: &str) -> TraceEvent {
        TraceEvent {
            time,
            json: json.to_string(),
        }
    }

    #[test]
    fn two_traces_pool_every_step_and_the_report_says_which_trace_gave_how_many() {
        let truth = known_controller(TYPES, true_weight);
        let trace = recorded_run(&truth, 2, 40.0);
        let (first, rest) = split(&trace, 0.6);
        let second = Demonstration {
            steps: rest,
            ..trace.clone()
        };
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
        let pooled = learn::learn(
            &[first.clone(), second.clone()],
            &config(TYPES),
            &LeastSquares::default(),
            &mut rng,
        )
        .unwrap();
        let report = &pooled.report;
        assert_eq!(report.traces.len(), 2);
        assert_eq!(report.traces[0].steps, first.steps.len());
        assert_eq!(report.traces[1].steps, second.steps.len());
        assert_eq!(report.steps, trace.steps.len());
        for bac in report.nodes.iter().flat_map(|n| &n.bacs) {
            assert_eq!(bac.steps_per_trace.len(), 2);
            assert_eq!(
                bac.steps_per_trace.iter().sum::<usize>(),
                bac.steps,
                "{}",
                bac.bac
            );
        }
        // A BAC the second trace alone shows is learned only because it was pooled.
        let (alone, _) = learn::segments(&first, &config(TYPES).data).unwrap();
        let pooled_bacs: usize = report.nodes.iter().map(|n| n.bacs.len()).sum();
        assert!(pooled_bacs >= alone[0].bacs.len());
    }

    /// Issue 29's sensed goals: corridor and junction steps fall into two nodes taken in
    /// turn, split as the learned network itself splits them when it replays the trace.
    #[test]
    fn sensed_goals_split_the_steps_as_the_learned_network_takes_its_nodes() {
        let truth = known_controller(TYPES, true_weight);
        let trace = recorded_run(&truth, 2, 60.0);
        let mut sensed = config(TYPES);
        sensed.data.sensed_goals = true;
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
        let learned = learn::learn(
            std::slice::from_ref(&trace),
            &sensed,
            &LeastSquares::default(),
            &mut rng,
        )
        .unwrap();
        let controller = &learned.controller;
        assert!(controller.cycle());
        let goals: Vec<_> = controller.nodes().iter().map(|n| n.goal()).collect();
        assert_eq!(
            goals,
            [
                Some(&behaviors::Goal::junction(true)),
                Some(&behaviors::Goal::junction(false))
            ]
        );
        let mut network = BehaviorNetwork::new(controller.clone());
        let mut per_node = [0usize; 2];
        for step in &trace.steps {
            let context = behaviors::StepContext {
                time: step.time,
                pose: None,
            };
            per_node[network.step(&step.percept, &context).node] += 1;
        }
        let reported: Vec<usize> = learned.report.nodes.iter().map(|n| n.steps).collect();
        assert_eq!(
            reported, per_node,
            "idle steps: {}",
            learned.report.idle_steps
        );
        assert!(per_node.iter().all(|&n| n > 0), "{per_node:?}");
        // Without sensed goals the same trace is one node.
        let plain = learn::pool(std::slice::from_ref(&trace), &config(TYPES).data).unwrap();
        assert_eq!(plain.segments.len(), 1);
    }

    #[test]
    fn traces_that_meet_other_goals_are_refused_with_both_goal_lists() {
        let truth = known_controller(TYPES, true_weight);
        let plain = recorded_run(&truth, 1, 10.0);
        let mut with_goal = plain.clone();
        with_goal.events.push(event(
            5.0,
            r#"{"goal_met": true, "node": 0, "goal": {"kind": "time", "seconds": 5}}"#,
        ));
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
        let err = learn::learn(
            &[plain, with_goal],
            &config(TYPES),
            &LeastSquares::default(),
            &mut rng,
        )
        .unwrap_err()
        .to_string();
        assert!(err.contains("trace 2 meets the goals"), "{err}");
        assert!(err.contains("the first trace meets []"), "{err}");
    }

    #[test]
    fn a_correction_teaches_only_while_taken_over_its_lead_in_is_left_out() {
        let truth = known_controller(TYPES, true_weight);
        let mut correction = recorded_run(&truth, 1, 20.0);
        let t0 = correction.steps[0].time;
        correction.events = vec![
            event(t0 + 5.0, r#"{"takeover": true}"#),
            event(t0 + 9.0, r#"{"takeover": false}"#),
            event(t0 + 15.0, r#"{"takeover": true}"#),
        ];
        let taken = |t: f64| {
            let t = t - t0;
            (5.0 - 1e-9..9.0 - 1e-9).contains(&t) || t >= 15.0 - 1e-9
        };
        let expected = correction.steps.iter().filter(|s| taken(s.time)).count();
        let pooled = learn::pool(std::slice::from_ref(&correction), &config(TYPES).data).unwrap();
        assert_eq!(pooled.segments.len(), 1, "a takeover is no goal");
        let share = pooled.traces[0];
        assert_eq!(share.steps + share.idle, expected);
        assert_eq!(share.lead_in, correction.steps.len() - expected);
        let learned_times: Vec<f64> = pooled.segments[0]
            .bacs
            .iter()
            .flat_map(|b| b.samples.iter().map(|s| s.time))
            .collect();
        assert!(learned_times.iter().all(|&t| taken(t)));
    }

    #[test]
    fn a_perturbation_s_steps_are_left_out_and_the_recovery_after_it_is_learned() {
        let truth = known_controller(TYPES, true_weight);
        let mut demo = recorded_run(&truth, 1, 20.0);
        let t0 = demo.steps[0].time;
        demo.events = vec![
            event(t0 + 4.0, r#"{"perturbation": true, "kind": "straight-on"}"#),
            event(t0 + 5.5, r#"{"perturbation": false}"#),
            event(
                t0 + 12.0,
                r#"{"perturbation": true, "kind": "toward-wall"}"#,
            ),
            event(t0 + 13.0, r#"{"perturbation": false}"#),
        ];
        let perturbed = |t: f64| {
            let t = t - t0;
            (4.0 - 1e-9..5.5 - 1e-9).contains(&t) || (12.0 - 1e-9..13.0 - 1e-9).contains(&t)
        };
        let expected = demo.steps.iter().filter(|s| perturbed(s.time)).count();
        let pooled = learn::pool(std::slice::from_ref(&demo), &config(TYPES).data).unwrap();
        assert_eq!(pooled.segments.len(), 1, "a perturbation is no goal");
        let share = pooled.traces[0];
        assert_eq!(share.perturbed, expected);
        assert_eq!(
            share.lead_in, 0,
            "a demonstration with perturbations is no correction"
        );
        assert_eq!(share.steps + share.idle, demo.steps.len() - expected);
        let learned: Vec<f64> = pooled.segments[0]
            .bacs
            .iter()
            .flat_map(|b| b.samples.iter().map(|s| s.time))
            .collect();
        assert!(learned.iter().all(|&t| !perturbed(t)));
        assert!(
            learned.iter().any(|&t| (t - t0 - 5.5).abs() < 0.05),
            "the recovery"
        );
    }

    #[test]
    fn a_perturbation_event_that_is_not_true_or_false_is_a_clear_error() {
        let truth = known_controller(TYPES, true_weight);
        let mut trace = recorded_run(&truth, 1, 5.0);
        trace.events = vec![event(1.0, r#"{"perturbation": 1}"#)];
        let err = learn::pool(std::slice::from_ref(&trace), &config(TYPES).data)
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("\"perturbation\" is 1, not true or false"),
            "{err}"
        );
    }

    #[test]
    fn a_takeover_event_that_is_not_true_or_false_is_a_clear_error() {
        let truth = known_controller(TYPES, true_weight);
        let mut trace = recorded_run(&truth, 1, 5.0);
        trace.events = vec![event(1.0, r#"{"takeover": "yes"}"#)];
        let err = learn::pool(std::slice::from_ref(&trace), &config(TYPES).data)
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("\"takeover\" is \"yes\", not true or false"),
            "{err}"
        );
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    #[test]
    fn particles_stay_in_bounds_and_their_weights_sum_to_one(
        seed in any::<u64>(),
        truth in proptest::collection::vec(0.05..1.0f64, 3),
        ess in 0.2..1.2f64,
    ) {
        let data = recurring::three_visits(&truth);
        let pf = ParticleFilter { particles: 64, min_updates: 100, ess_threshold: ess, ..ParticleFilter::default() };
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let (estimate, particles, weights) = pf.run(&data, &mut rng);
        let total: f64 = weights.iter().sum();
        prop_assert!((total - 1.0).abs() < 1e-9);
        prop_assert!(particles.iter().flatten().all(|x| (0.0..=1.0).contains(x)));
        prop_assert!(estimate.weights.iter().all(|w| (0.0..=1.0).contains(w)));
    }
}
