//! The simulator: one robot, its laser and sonar, in a world, stepped at a fixed `dt`.
//!
//! [`Simulator::step`] moves the robot for one control period (`dt` = [`robot::DT`] =
//! 0.1 s by default) and [`Simulator::sense`] reads its sensors; both ask the world's one
//! [`Geometry`], so the laser and the collision test see the same cells. A move that would
//! overlap an obstacle is refused and reported as a stall (Stage's rule).
//!
//! Parameters and defaults ([`RobotParams`]): the Pioneer 3DX body 0.511 × 0.40 m, |v| ≤
//! 0.5 m/s, |ω| ≤ 90°/s; SICK laser 181 beams over ±90°, 8 m; 16 sonars, 5 m, 15° cone
//! sampled on its axis (Stage's `samples 1`; more rays per cone on request); noise off. Randomness (noise, random starts) comes only from the RNG the
//! caller passes in, so a seed fixes a run bit for bit.

mod drive;
mod noise;
mod start;

pub use drive::{Decision, Pilot, StepView, drive, step_pilot};

pub use noise::Noise;
pub use start::{Start, StartError, random_pose_on_circuit, resolve_start};

use rand::Rng;
use robot::{Body, Command, DriveLimits, LaserConfig, Percept, Pose, Scan, SonarConfig};
use world::Geometry;

/// Everything that describes the simulated robot.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotParams {
    /// Footprint.
    pub body: Body,
    /// Velocity bounds.
    pub limits: DriveLimits,
    /// The laser.
    pub laser: LaserConfig,
    /// The sonar ring, if the robot has one.
    pub sonar: Option<SonarConfig>,
    /// Sensor noise (off by default).
    pub noise: Noise,
    /// Control period, seconds.
    pub dt: f64,
}

impl Default for RobotParams {
    fn default() -> Self {
        RobotParams {
            body: Body::default(),
            limits: DriveLimits::default(),
            laser: LaserConfig::default(),
            sonar: Some(SonarConfig::default()),
            noise: Noise::default(),
            dt: robot::DT,
        }
    }
}

/// The robot's state between steps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobotState {
    /// Ground-truth pose.
    pub pose: Pose,
    /// The command in force after the last step (clamped to the limits).
    pub command: Command,
    /// Simulated time, seconds (`steps` × `dt`, so it does not drift).
    pub time: f64,
    /// Steps taken.
    pub steps: u64,
    /// Whether the last move was refused.
    pub stalled: bool,
}

impl RobotState {
    /// A robot standing still at `pose` at time 0.
    pub fn at(pose: Pose) -> Self {
        RobotState {
            pose,
            command: Command::default(),
            time: 0.0,
            steps: 0,
            stalled: false,
        }
    }
}

/// Sensor readings of one step, in the sensors' own beam order.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Readings {
    /// Laser ranges, metres, one per beam (right to left).
    pub laser: Vec<f64>,
    /// Sonar ranges, metres, one per transducer.
    pub sonar: Vec<f64>,
}

/// A robot in a world, ready to step.
#[derive(Debug, Clone)]
pub struct Simulator<'w> {
    geometry: &'w Geometry,
    params: RobotParams,
    laser_angles: Vec<f64>,
    laser_dirs: Vec<[f64; 2]>,
    /// Per transducer: the directions of its cone rays, robot frame.
    sonar_dirs: Vec<Vec<[f64; 2]>>,
    /// Jittered beam directions, reused between steps.
    jittered: Vec<[f64; 2]>,
    /// Ranges of one sonar cone's rays, reused between transducers.
    cone: Vec<f64>,
    /// How far rays are cast, when not to the sensors' full range.
    horizon: Option<Horizon>,
}

/// Casting rays only as far as the behaviors look, for speed ([`Simulator::with_horizon`]).
///
/// Rays are cast to `range_m`; a reading beyond it comes out as the sensor's maximum range
/// (no return). The behavior primitives compute exactly the same outputs as long as
/// `range_m` exceeds their `dmax` plus hysteresis: they only tell near from far and use the
/// hit points of near beams (SPEC §3). The laser beams in `full_range_beams` are cast in
/// full (e.g. the ±90° beams of the wall means), and the sonar transducers that the behaviors
/// do not read (all but the rear ring) are not cast at all: they read their maximum. Used
/// only while sensor noise is off (noise can carry a far reading below `dmax`).
#[derive(Debug, Clone, PartialEq)]
pub struct Horizon {
    /// How far rays are cast, metres.
    pub range_m: f64,
    /// Indices of laser beams cast to the laser's full range.
    pub full_range_beams: Vec<usize>,
}

/// Readings that reached `cast` (no return within it) become `max_range`.
fn beyond_horizon(readings: &mut [f64], cast: f64, max_range: f64) {
    for r in readings {
        if *r >= cast {
            *r = max_range;
        }
    }
}

/// Casts a sensor's beams from one point, jittering their directions when noise asks.
struct Fan<'g> {
    geometry: &'g Geometry,
    noise: Noise,
    heading: f64,
}

impl Fan<'_> {
    fn cast(
        &self,
        origin: [f64; 2],
        dirs: &[[f64; 2]],
        max_range: f64,
        jittered: &mut Vec<[f64; 2]>,
        rng: &mut impl Rng,
        out: &mut [f64],
    ) {
        let dirs = if self.noise.angular > 0.0 {
            self.noise.jitter(rng, dirs, jittered);
            jittered.as_slice()
        } else {
            dirs
        };
        self.geometry
            .cast_fan(origin, self.heading, dirs, max_range, out);
    }
}

impl<'w> Simulator<'w> {
    /// A simulator of `params` in `geometry`.
    pub fn new(geometry: &'w Geometry, params: RobotParams) -> Self {
        let laser_angles = params.laser.angles();
        let laser_dirs = laser_angles.iter().map(|a| [a.cos(), a.sin()]).collect();
        let sonar_dirs = params
            .sonar
            .as_ref()
            .map(|s| {
                s.transducers
                    .iter()
                    .map(|t| {
                        let n = s.cone_rays.max(1);
                        (0..n)
                            .map(|k| {
                                let off = if n == 1 {
                                    0.0
                                } else {
                                    -0.5 * s.cone + s.cone * k as f64 / (n - 1) as f64
                                };
                                let a = t.yaw + off;
                                [a.cos(), a.sin()]
                            })
                            .collect()
                    })
                    .collect()
            })
            .unwrap_or_default();
        Simulator {
            geometry,
            params,
            laser_angles,
            laser_dirs,
            sonar_dirs,
            jittered: Vec::new(),
            cone: Vec::new(),
            horizon: None,
        }
    }

    /// The same simulator casting rays only to `horizon` (see [`Horizon`]).
    pub fn with_horizon(mut self, horizon: Horizon) -> Self {
        self.horizon = Some(horizon);
        self
    }

    /// The robot's parameters.
    pub fn params(&self) -> &RobotParams {
        &self.params
    }

    /// The world's geometry.
    pub fn geometry(&self) -> &'w Geometry {
        self.geometry
    }

    /// Laser beam angles, robot frame, radians.
    pub fn laser_angles(&self) -> &[f64] {
        &self.laser_angles
    }

    /// Whether the robot's footprint at `pose` overlaps an obstacle.
    pub fn collides(&self, pose: &Pose) -> bool {
        let b = &self.params.body;
        self.geometry
            .footprint_hits(pose.x, pose.y, pose.theta, b.length, b.width)
    }

    /// Drives `command` (clamped to the limits) for one `dt`. A move into an obstacle is
    /// refused: the pose stays, `stalled` is set and `false` is returned.
    pub fn step(&self, state: &mut RobotState, command: Command) -> bool {
        let command = self.params.limits.clamp(command);
        let next = state.pose.advance(command, self.params.dt);
        let moved = !self.collides(&next);
        if moved {
            state.pose = next;
        }
        state.command = command;
        state.stalled = !moved;
        state.steps += 1;
        state.time = state.steps as f64 * self.params.dt;
        moved
    }

    /// Reads laser and sonar at the robot's pose into `out` (buffers are reused).
    pub fn sense(&mut self, pose: &Pose, rng: &mut impl Rng, out: &mut Readings) {
        let noise = self.params.noise;
        let horizon = self.horizon.as_ref().filter(|_| noise == Noise::default());
        let reach = |max_range: f64| horizon.map_or(max_range, |h| h.range_m.min(max_range));
        let laser = &self.params.laser;
        out.laser.resize(self.laser_dirs.len(), 0.0);
        let fan = Fan {
            geometry: self.geometry,
            noise,
            heading: pose.theta,
        };
        let origin = pose.transform(laser.offset);
        let cast = reach(laser.max_range);
        fan.cast(
            origin,
            &self.laser_dirs,
            cast,
            &mut self.jittered,
            rng,
            &mut out.laser,
        );
        if let Some(h) = horizon {
            beyond_horizon(&mut out.laser, cast, laser.max_range);
            let beams = out.laser.len();
            for &i in h.full_range_beams.iter().filter(|&&i| i < beams) {
                // One beam through the same fan arithmetic: bit for bit the full cast's.
                fan.cast(
                    origin,
                    &self.laser_dirs[i..=i],
                    laser.max_range,
                    &mut self.jittered,
                    rng,
                    &mut out.laser[i..=i],
                );
            }
        }
        noise.perturb_ranges(rng, &mut out.laser, laser.max_range);

        out.sonar.clear();
        if let Some(sonar) = &self.params.sonar {
            // One rotation for all transducers: their origins in the world frame.
            let (sin, cos) = pose.theta.sin_cos();
            let cast = reach(sonar.max_range);
            for (i, (t, dirs)) in sonar.transducers.iter().zip(&self.sonar_dirs).enumerate() {
                if horizon.is_some() && !sonar.rear.contains(&i) {
                    out.sonar.push(sonar.max_range);
                    continue;
                }
                let [ox, oy] = t.offset;
                let origin = [pose.x + cos * ox - sin * oy, pose.y + sin * ox + cos * oy];
                self.cone.resize(dirs.len(), 0.0);
                fan.cast(origin, dirs, cast, &mut self.jittered, rng, &mut self.cone);
                let nearest = self.cone.iter().cloned().fold(sonar.max_range, f64::min);
                out.sonar.push(if nearest >= cast {
                    sonar.max_range
                } else {
                    nearest
                });
            }
            noise.perturb_ranges(rng, &mut out.sonar, sonar.max_range);
        }
    }

    /// What the behaviors see: the laser as the front scan and the rear sonar ring.
    pub fn percept(&self, readings: &Readings) -> Percept {
        let front = Scan::from_parts(
            &self.laser_angles,
            &readings.laser,
            self.params.laser.max_range,
        );
        let rear = self.params.sonar.as_ref().map(|s| {
            let angles: Vec<f64> = s.rear.iter().map(|&i| s.transducers[i].yaw).collect();
            let ranges: Vec<f64> = s.rear.iter().map(|&i| readings.sonar[i]).collect();
            Scan::from_parts(&angles, &ranges, s.max_range)
        });
        Percept { front, rear }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_xoshiro::Xoshiro256PlusPlus;

    /// A 10 m × 6 m room at 5 cm cells.
    fn room() -> Geometry {
        let (w, h) = (200, 120);
        let cells: Vec<bool> = (0..w * h)
            .map(|i| {
                let (x, y) = (i % w, i / w);
                x == 0 || y == 0 || x == w - 1 || y == h - 1
            })
            .collect();
        Geometry::from_cells(w, h, &cells, 0.05, [0.0, 0.0, 0.0])
    }

    /// Regression for the many-ray case: cones of more than 16 rays were cut to their first 16.
    #[test]
    fn a_sampled_cone_reads_its_nearest_ray() {
        let g = room();
        for rays in [5, 41] {
            let mut params = RobotParams::default();
            params.sonar.as_mut().unwrap().cone_rays = rays;
            let mut sim = Simulator::new(&g, params);
            let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
            let mut r = Readings::default();
            sim.sense(&Pose::new(5.0, 3.0, 0.0), &mut rng, &mut r);
            // The cone's edge at −170° − 7.5° is nearly square to the back wall.
            let edge = (5.0 - 0.255 - 0.05) / 2.5f64.to_radians().cos();
            assert!(
                (r.sonar[11] - edge).abs() < 1e-6,
                "{rays} rays: {}",
                r.sonar[11]
            );
        }
    }

    #[test]
    fn driving_into_a_wall_stalls_and_leaves_the_pose() {
        let g = room();
        let sim = Simulator::new(&g, RobotParams::default());
        let mut s = RobotState::at(Pose::new(5.0, 3.0, 0.0));
        let mut steps = 0;
        while sim.step(&mut s, Command { v: 0.5, omega: 0.0 }) {
            steps += 1;
            assert!(steps < 200, "never stalled");
        }
        assert!(s.stalled);
        // The front edge (0.2555 m ahead) stops within one step (5 cm) of the wall at 9.95 m.
        let gap = 9.95 - (s.pose.x + 0.2555);
        assert!((0.0..=0.05).contains(&gap), "gap {gap}");
        let before = s.pose;
        assert!(!sim.step(&mut s, Command { v: 0.5, omega: 0.0 }));
        assert_eq!(before, s.pose);
    }

    #[test]
    fn laser_reads_the_walls_it_faces() {
        let g = room();
        let mut sim = Simulator::new(&g, RobotParams::default());
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
        let mut r = Readings::default();
        sim.sense(&Pose::new(5.0, 3.0, 0.0), &mut rng, &mut r);
        assert_eq!(r.laser.len(), 181);
        assert!((r.laser[90] - 4.95).abs() < 1e-9, "ahead {}", r.laser[90]);
        assert!((r.laser[180] - 2.95).abs() < 1e-9, "left {}", r.laser[180]);
        assert!((r.laser[0] - 2.95).abs() < 1e-9, "right {}", r.laser[0]);
        assert_eq!(r.sonar.len(), 16);
        // The sonar at −170° sits at (−0.255, −0.027): its axis meets the back wall
        // (x = 0.05) after (5 − 0.255 − 0.05) / cos 10° = 4.767 m.
        let axis = (5.0 - 0.255 - 0.05) / 10f64.to_radians().cos();
        assert!((r.sonar[11] - axis).abs() < 1e-6, "{}", r.sonar[11]);
        let p = sim.percept(&r);
        assert_eq!(p.front.readings.len(), 181);
        assert_eq!(p.rear.as_ref().map(|s| s.readings.len()), Some(8));
    }
}
