//! Where a run starts: a named start region, an explicit pose, or a random corridor pose.
//!
//! Text form (`--start`): `NAME` (a start region of the world's annotations), `x,y,deg`
//! (metres, metres, degrees), `random`, `random-cw` or `random-ccw`. A random start lies on
//! one of the world's circuits (a random point, heading along it ± 30°, SPEC §10) when the
//! world has annotations — with `-cw` / `-ccw` only the circuits going round in that sense,
//! the demonstrated direction of a style — else on a random cell at least 0.6 m from any
//! obstacle with a random heading (`random` only: a sense without its circuits is refused). Every start is checked against the map: a pose inside a wall is refused.

use rand::{Rng, RngExt};
use robot::Pose;
use std::str::FromStr;
use world::annotations::Circuit;
use world::{Annotations, Geometry, Sense};

/// Largest deviation of a random start's heading from the circuit's direction, radians.
const HEADING_SPREAD: f64 = 30.0 * std::f64::consts::PI / 180.0;
/// Clearance of a random start without annotations, metres.
const RANDOM_CLEARANCE: f64 = 0.6;
/// Attempts at drawing a collision-free random pose before giving up.
const ATTEMPTS: usize = 1000;

/// A start as the user gave it.
#[derive(Debug, Clone, PartialEq)]
pub enum Start {
    /// A start region by name.
    Named(String),
    /// An explicit pose.
    Pose(Pose),
    /// A random corridor pose, on any circuit or on those of one sense.
    Random(Option<Sense>),
}

/// Why a start could not be used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum StartError {
    /// `x,y,deg` with a part that is not a finite number.
    #[error("start: expected NAME, x,y,deg, random, random-cw or random-ccw, got \"{0}\"")]
    Syntax(String),
    /// No start region of that name.
    #[error("start: no start region \"{name}\" in this world (known: {known})")]
    Unknown {
        /// The name given.
        name: String,
        /// The names the world has.
        known: String,
    },
    /// The pose overlaps an obstacle.
    #[error("start: pose ({x:.2} m, {y:.2} m, {deg:.1}°) is inside a wall or off the map")]
    InWall {
        /// x, metres.
        x: f64,
        /// y, metres.
        y: f64,
        /// Heading, degrees.
        deg: f64,
    },
    /// No free pose was found.
    #[error("start: found no free random pose in this world")]
    NoFreePose,
    /// `random-cw` / `random-ccw` in a world with no circuit going round in that sense.
    #[error(
        "start: random-{sense} needs a circuit going round {sense} in the world's annotations, and this world has none (use random)"
    )]
    NoCircuit {
        /// `cw` or `ccw`.
        sense: &'static str,
    },
}

impl FromStr for Start {
    type Err = StartError;

    fn from_str(s: &str) -> Result<Start, StartError> {
        let s = s.trim();
        match s {
            "random" => return Ok(Start::Random(None)),
            "random-cw" => return Ok(Start::Random(Some(Sense::Cw))),
            "random-ccw" => return Ok(Start::Random(Some(Sense::Ccw))),
            _ => {}
        }
        if s.contains(',') {
            let parts: Vec<f64> = s
                .split(',')
                .map(|p| p.trim().parse::<f64>())
                .collect::<Result<_, _>>()
                .map_err(|_| StartError::Syntax(s.to_string()))?;
            return match parts[..] {
                [x, y, deg] if parts.iter().all(|v| v.is_finite()) => {
                    Ok(Start::Pose(Pose::new(x, y, deg.to_radians())))
                }
                _ => Err(StartError::Syntax(s.to_string())),
            };
        }
        if s.is_empty() {
            return Err(StartError::Syntax(s.to_string()));
        }
        Ok(Start::Named(s.to_string()))
    }
}

/// Turns a start into a collision-free pose for a robot whose footprint is tested by
/// `collides`.
pub fn resolve_start(
    start: &Start,
    geometry: &Geometry,
    annotations: Option<&Annotations>,
    collides: impl Fn(&Pose) -> bool,
    rng: &mut impl Rng,
) -> Result<Pose, StartError> {
    let checked = |pose: Pose| {
        if collides(&pose) {
            Err(StartError::InWall {
                x: pose.x,
                y: pose.y,
                deg: pose.theta.to_degrees(),
            })
        } else {
            Ok(pose)
        }
    };
    match start {
        Start::Pose(p) => checked(*p),
        Start::Named(name) => {
            let regions = annotations.map(|a| a.starts.as_slice()).unwrap_or_default();
            let region = regions.iter().find(|r| &r.name == name).ok_or_else(|| {
                let known: Vec<&str> = regions.iter().map(|r| r.name.as_str()).collect();
                StartError::Unknown {
                    name: name.clone(),
                    known: if known.is_empty() {
                        "none".into()
                    } else {
                        known.join(", ")
                    },
                }
            })?;
            checked(Pose::new(
                region.centre[0],
                region.centre[1],
                region.heading_deg.to_radians(),
            ))
        }
        Start::Random(sense) => {
            let circuits: Vec<&Circuit> = annotations
                .map(|a| {
                    a.circuits
                        .iter()
                        .filter(|c| sense.is_none_or(|s| c.sense == s))
                        .collect()
                })
                .unwrap_or_default();
            if !circuits.is_empty() {
                let c = circuits[rng.random_range(0..circuits.len())];
                return random_pose_on_circuit(c, collides, rng);
            }
            if let Some(sense) = sense {
                // A sense means "along a circuit": dropping it silently would start anywhere.
                return Err(StartError::NoCircuit {
                    sense: sense.name(),
                });
            }
            let cells = geometry.cells_with_clearance(RANDOM_CLEARANCE);
            if cells.is_empty() {
                return Err(StartError::NoFreePose);
            }
            for _ in 0..ATTEMPTS {
                let (x, y) = cells[rng.random_range(0..cells.len())];
                let p = geometry.cell_centre(x, y);
                let theta = rng.random_range(-std::f64::consts::PI..std::f64::consts::PI);
                let pose = Pose::new(p[0], p[1], theta);
                if !collides(&pose) {
                    return Ok(pose);
                }
            }
            Err(StartError::NoFreePose)
        }
    }
}

/// A random collision-free pose on `circuit`, heading along it ± 30°.
pub fn random_pose_on_circuit(
    circuit: &Circuit,
    collides: impl Fn(&Pose) -> bool,
    rng: &mut impl Rng,
) -> Result<Pose, StartError> {
    // On an open route, starts leave at least half of it ahead, for the run to be judged on.
    let length = if circuit.open {
        circuit.length() / 2.0
    } else {
        circuit.length()
    };
    for _ in 0..ATTEMPTS {
        let (p, heading) = circuit.point_at(rng.random_range(0.0..length));
        let theta = heading + rng.random_range(-HEADING_SPREAD..HEADING_SPREAD);
        let pose = Pose::new(p[0], p[1], theta);
        if !collides(&pose) {
            return Ok(pose);
        }
    }
    Err(StartError::NoFreePose)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_the_three_forms() {
        assert_eq!("random".parse::<Start>(), Ok(Start::Random(None)));
        assert_eq!(
            "random-ccw".parse::<Start>(),
            Ok(Start::Random(Some(Sense::Ccw)))
        );
        assert_eq!("south".parse::<Start>(), Ok(Start::Named("south".into())));
        match "1.5, -2, 90".parse::<Start>() {
            Ok(Start::Pose(p)) => {
                assert_eq!((p.x, p.y), (1.5, -2.0));
                assert!((p.theta - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
            }
            other => panic!("{other:?}"),
        }
        assert!(matches!("1,2".parse::<Start>(), Err(StartError::Syntax(_))));
        assert!(matches!(
            "1,x,3".parse::<Start>(),
            Err(StartError::Syntax(_))
        ));
        assert!(matches!(
            "1,2,inf".parse::<Start>(),
            Err(StartError::Syntax(_))
        ));
    }
}
