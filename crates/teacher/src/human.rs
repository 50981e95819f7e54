//! A person's imperfections at the joystick, as the scripted teacher draws them
//! ([`crate::Imperfections`]): a reaction lag, smooth heading noise, over-corrections, a slow
//! drift off the line, and a wall distance re-drawn on every stretch between junctions. Both
//! of the teacher's laws ([`crate::pursuit`] and [`crate::sight`]) drive through one.
//!
//! Every draw comes from the caller's generator, in a fixed order each step ([`Human::update`],
//! then the law's own draws, then [`Human::act`]), so a seed gives the same person.

use crate::perturb::Perturber;
use crate::{Imperfections, TeacherConfig};
use rand::{Rng, RngExt};
use rand_distr::{Distribution, StandardNormal};
use robot::Pose;
use std::collections::VecDeque;
use world::Annotations;

/// The state of a person's imperfections.
#[derive(Debug, Clone)]
pub(crate) struct Human<R> {
    imperfections: Imperfections,
    dt: f64,
    rng: R,
    /// Headings decided but not yet acted on (the reaction lag).
    pending: VecDeque<f64>,
    /// The smooth heading noise, radians.
    noise: f64,
    /// The drift off the line, metres.
    drift: f64,
    /// Seconds of over-correction left.
    overcorrecting: f64,
    /// The wall distance bias of this stretch, metres.
    bias: f64,
    /// Whether the robot was inside a junction region at the last step.
    in_junction: bool,
    junctions: Vec<([f64; 2], f64)>,
    /// The demonstration's perturbations, if it shows recoveries ([`crate::perturb`]).
    perturber: Option<Perturber<R>>,
}

impl<R: Rng> Human<R> {
    /// The person `config` describes, in a world with `annotations`' junctions, drawing from
    /// `rng`.
    pub(crate) fn new(config: &TeacherConfig, annotations: &Annotations, rng: R) -> Human<R> {
        let imperfections = config.imperfections;
        let lag = (imperfections.lag_s / config.dt).round().max(0.0) as usize;
        Human {
            imperfections,
            dt: config.dt,
            rng,
            pending: VecDeque::from(vec![0.0; lag]),
            noise: 0.0,
            drift: 0.0,
            overcorrecting: 0.0,
            bias: 0.0,
            in_junction: false,
            junctions: annotations
                .junctions
                .iter()
                .map(|j| (j.centre, j.radius))
                .collect(),
            perturber: None,
        }
    }

    /// Perturbs the heading acted on as `perturber` says, from now on.
    pub(crate) fn perturbed_by(&mut self, perturber: Perturber<R>) {
        self.perturber = Some(perturber);
    }

    /// What the perturbations have come to (nothing, without any).
    pub(crate) fn perturbations_shown(&self) -> crate::perturb::Shown {
        self.perturber
            .as_ref()
            .map_or(crate::perturb::Shown::default(), Perturber::shown)
    }

    /// The perturbations, if any.
    pub(crate) fn perturber(&mut self) -> Option<&mut Perturber<R>> {
        self.perturber.as_mut()
    }

    /// The drift off the line now, metres.
    pub(crate) fn drift(&self) -> f64 {
        self.drift
    }

    /// The wall distance bias of this stretch, metres.
    pub(crate) fn bias(&self) -> f64 {
        self.bias
    }

    /// The share of corners (or walls ahead) noticed late.
    pub(crate) fn late_corners(&self) -> f64 {
        self.imperfections.late_corners
    }

    /// Whether something of probability `p` happens now (a corner noticed late).
    pub(crate) fn chance(&mut self, p: f64) -> bool {
        self.rng.random::<f64>() < p
    }

    fn gaussian(&mut self) -> f64 {
        StandardNormal.sample(&mut self.rng)
    }

    /// Advances the imperfections by one step, the robot at `pose`.
    pub(crate) fn update(&mut self, pose: &Pose) {
        let imp = self.imperfections;
        let dt = self.dt;
        let scale = 1.0 + 0.5 * imp.inconsistency;
        // Heading noise: AR(1) with a 0.5 s correlation time.
        let a = (-dt / 0.5f64).exp();
        let sigma = imp.noise_deg.to_radians() * scale;
        self.noise = a * self.noise + sigma * (1.0 - a * a).sqrt() * self.gaussian();
        // Drift: Ornstein–Uhlenbeck with an 8 s correlation time.
        let b = (-dt / 8.0f64).exp();
        self.drift = b * self.drift + imp.drift_m * (1.0 - b * b).sqrt() * self.gaussian();
        // Over-correction episodes.
        self.overcorrecting = (self.overcorrecting - dt).max(0.0);
        if self.overcorrecting == 0.0 && self.chance(imp.overcorrections_per_min * dt / 60.0) {
            self.overcorrecting = 1.0;
        }
        // Inconsistency: a new wall distance on leaving each junction.
        let inside = self
            .junctions
            .iter()
            .any(|(c, r)| (pose.x - c[0]).hypot(pose.y - c[1]) < *r);
        if self.in_junction && !inside {
            self.bias = 0.3 * imp.inconsistency * self.gaussian();
        }
        self.in_junction = inside;
    }

    /// The heading acted on now, for the `heading` (robot frame, radians) the law wants: an
    /// over-correction exaggerates it, the noise is added, and the lag delays it; a
    /// perturbation under way replaces what comes out (it is not the person's, so it is not
    /// lagged).
    pub(crate) fn act(&mut self, mut heading: f64) -> f64 {
        if self.overcorrecting > 0.0 {
            heading *= self.imperfections.overcorrection_gain;
        }
        heading += self.noise;
        self.pending.push_back(heading);
        let acted = self.pending.pop_front().unwrap_or(heading);
        self.perturber.as_ref().map_or(acted, |p| p.apply(acted))
    }
}
