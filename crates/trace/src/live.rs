//! A live robot's messages, read as a trace read from a file would read them: its scans as
//! percepts (the same mounting, the same rear ring), and the commands and switches a
//! controller exchanges with it. Messages are CDR, whatever link carried them.

use crate::cdr::{CdrError, CdrReader};
use crate::msgs::{self, Nanos, TransformIn};
use crate::read::{
    Mounting, ReadingCounts, mounting_from_tf, rear_transducer_yaw, sonar_number, to_robot_frame,
};
use robot::{Command, Percept, Reading, Scan};
use std::collections::BTreeMap;

/// Where the laser's mounting came from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum MountingSource {
    /// The user's flags.
    Given,
    /// `/tf_static`: the chain from the scan's frame up to the robot's base.
    Tf,
    /// Neither: the laser taken at the robot's centre, facing forward.
    Assumed,
}

/// Turns a live robot's scans (and sonar) into percepts, one per scan.
#[derive(Debug, Clone)]
pub struct LivePercepts {
    /// The mounting the user gave; `None` reads it from `/tf_static`, as a trace's reader does.
    given: Option<Mounting>,
    statics: Vec<TransformIn>,
    used: Option<(Mounting, MountingSource)>,
    max_age: Nanos,
    /// The latest reading of each rear transducer: (yaw, stamp, range).
    rear_sonar: BTreeMap<usize, (f64, Nanos, f64)>,
    sonar_max: f64,
}

impl LivePercepts {
    /// Percepts from a laser mounted as `given`, or as `/tf_static` says when `None` (see
    /// [`LivePercepts::transforms`]); sonar readings older than `max_age` seconds at a
    /// scan's stamp are left out.
    pub fn new(given: Option<Mounting>, max_age: f64) -> LivePercepts {
        LivePercepts {
            given,
            statics: Vec::new(),
            used: None,
            max_age: msgs::nanos(max_age),
            rear_sonar: BTreeMap::new(),
            sonar_max: 5.0,
        }
    }

    /// Takes a tf2_msgs/TFMessage from `/tf_static` (a later transform of a frame replaces
    /// an earlier one).
    pub fn transforms(&mut self, cdr: &[u8]) -> Result<(), CdrError> {
        for t in msgs::decode_tf(cdr)? {
            self.statics.retain(|s| s.child != t.child);
            self.statics.push(t);
        }
        Ok(())
    }

    /// The mounting the last scan was read with, and where it came from.
    pub fn mounting(&self) -> Option<(Mounting, MountingSource)> {
        self.used
    }

    /// Takes a sensor_msgs/Range from the sonar ring (frame `sonar_N`, the Pioneer layout);
    /// readings of transducers that do not face the rear are ignored.
    pub fn sonar(&mut self, cdr: &[u8]) -> Result<(), CdrError> {
        let r = msgs::decode_range(cdr)?;
        if let Some(n) = sonar_number(&r.header.frame)
            && let Some(yaw) = rear_transducer_yaw(n, &[])
        {
            self.sonar_max = r.max_range;
            self.rear_sonar.insert(n, (yaw, r.header.stamp, r.range));
        }
        Ok(())
    }

    /// The stamp (nanoseconds) and percept of a sensor_msgs/LaserScan: the front from the
    /// laser, the rear from the fresh rear sonar readings, else from the laser's beams
    /// behind, else none.
    pub fn scan(&mut self, cdr: &[u8]) -> Result<(Nanos, Percept), CdrError> {
        let scan = msgs::decode_laser_scan(cdr)?;
        let used = match self.given {
            Some(m) => (m, MountingSource::Given),
            None => match mounting_from_tf(&self.statics, &scan.header.frame) {
                Some(m) => (m, MountingSource::Tf),
                None => (Mounting::default(), MountingSource::Assumed),
            },
        };
        self.used = Some(used);
        let (front, rear_beams) = to_robot_frame(&scan, &used.0, &mut ReadingCounts::default());
        let stamp = scan.header.stamp;
        let readings: Vec<Reading> = self
            .rear_sonar
            .values()
            .filter(|(_, at, _)| stamp.abs_diff(*at) <= self.max_age)
            .map(|&(angle, _, range)| Reading { angle, range })
            .collect();
        let rear = if readings.is_empty() {
            rear_beams
        } else {
            Some(Scan {
                readings,
                max_range: self.sonar_max,
            })
        };
        Ok((stamp, Percept { front, rear }))
    }
}

/// A geometry_msgs/Twist commanding forward speed `v` (m/s) and turn rate `omega` (rad/s).
pub fn twist(command: Command) -> Vec<u8> {
    msgs::encode_twist(command.v, command.omega)
}

/// A std_msgs/String holding `text` (an event on `/bfuse/events`).
pub fn string(text: &str) -> Vec<u8> {
    msgs::encode_string(text)
}

/// The command of a geometry_msgs/Twist, or of a TwistStamped when `stamped`.
pub fn read_twist(cdr: &[u8], stamped: bool) -> Result<Command, CdrError> {
    let (_, v, omega) = msgs::decode_twist(cdr, stamped)?;
    Ok(Command { v, omega })
}

/// The value of a std_msgs/Bool.
pub fn read_bool(cdr: &[u8]) -> Result<bool, CdrError> {
    Ok(CdrReader::new(cdr)?.u8()? != 0)
}

/// The stamp, nanoseconds, of a message that starts with a std_msgs/Header (a LaserScan, a
/// Range, an Odometry…) — and the time of a rosgraph_msgs/Clock, laid out the same.
pub fn read_stamp(cdr: &[u8]) -> Result<Nanos, CdrError> {
    let mut r = CdrReader::new(cdr)?;
    let sec = u64::from(r.u32()?);
    let nsec = u64::from(r.u32()?);
    Ok(sec * 1_000_000_000 + nsec)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::msgs::LaserScanOut;

    fn scan_at(stamp: Nanos) -> Vec<u8> {
        let ranges = [1.0, 2.0, 3.0];
        msgs::encode_laser_scan(&LaserScanOut {
            stamp,
            frame: "laser",
            angle_min: -std::f64::consts::FRAC_PI_2,
            angle_increment: std::f64::consts::FRAC_PI_2,
            range_max: 8.0,
            scan_time: 0.1,
            ranges: &ranges,
        })
    }

    #[test]
    fn a_scan_becomes_its_front_and_fresh_rear_sonar_its_rear() {
        let mut live = LivePercepts::new(None, 0.5);
        let (stamp, p) = live.scan(&scan_at(1_000_000_000)).unwrap();
        assert_eq!(stamp, 1_000_000_000);
        assert_eq!(p.front.readings.len(), 3);
        assert!(p.rear.is_none(), "no sonar, no rear beams");
        // Transducer 12 of the Pioneer ring faces backwards; 3 faces forward.
        for n in [3, 12] {
            let frame = format!("sonar_{n}");
            live.sonar(&msgs::encode_range(1_000_000_000, &frame, 0.26, 5.0, 1.5))
                .unwrap();
        }
        let (_, p) = live.scan(&scan_at(1_200_000_000)).unwrap();
        let rear = p.rear.expect("the rear sonar reading is fresh");
        assert_eq!(rear.readings.len(), 1);
        assert_eq!(rear.readings[0].range, 1.5);
        let (_, p) = live.scan(&scan_at(2_000_000_000)).unwrap();
        assert!(p.rear.is_none(), "a reading 1 s old is stale");
    }

    #[test]
    fn the_mounting_comes_from_tf_static_unless_given() {
        let mut live = LivePercepts::new(None, 0.5);
        live.scan(&scan_at(1)).unwrap();
        assert_eq!(live.mounting().unwrap().1, MountingSource::Assumed);
        // The laser sits 0.2 m ahead of the base, facing backwards.
        let statics = msgs::encode_tf(
            0,
            &[msgs::TransformOut {
                parent: "base_link",
                child: "laser",
                pose: msgs::Pose2 {
                    x: 0.2,
                    y: 0.0,
                    yaw: std::f64::consts::PI,
                },
            }],
        );
        live.transforms(&statics).unwrap();
        let (_, p) = live.scan(&scan_at(2)).unwrap();
        let (m, source) = live.mounting().unwrap();
        assert_eq!(source, MountingSource::Tf);
        assert_eq!(m.offset, [0.2, 0.0]);
        // The laser's straight-ahead beam (2 m) looks behind the robot; its side beams stay
        // in front of the robot's centre, seen from 0.2 m ahead of it.
        let rear = p.rear.expect("a backward-facing laser covers the rear");
        assert_eq!(rear.readings.len(), 1);
        assert!((rear.readings[0].range - 1.8).abs() < 1e-6, "{rear:?}");
        assert_eq!(p.front.readings.len(), 2);
        let given = Mounting::default();
        let mut flags = LivePercepts::new(Some(given), 0.5);
        flags.transforms(&statics).unwrap();
        flags.scan(&scan_at(3)).unwrap();
        assert_eq!(flags.mounting(), Some((given, MountingSource::Given)));
    }

    #[test]
    fn commands_and_switches_read_back() {
        let c = Command {
            v: 0.4,
            omega: -0.2,
        };
        assert_eq!(read_twist(&twist(c), false).unwrap(), c);
        assert!(read_bool(&[0, 1, 0, 0, 1]).unwrap());
        assert!(!read_bool(&[0, 1, 0, 0, 0]).unwrap());
        assert!(read_bool(&[0, 1]).is_err());
        let clock = msgs::encode_clock(2_500_000_000);
        assert_eq!(read_stamp(&clock).unwrap(), 2_500_000_000);
        assert_eq!(read_stamp(&scan_at(1_700_000_001)).unwrap(), 1_700_000_001);
    }
}
