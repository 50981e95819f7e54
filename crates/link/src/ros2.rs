//! A ROS 2 node on DDS: `ros2-client` gives the node its place in the ROS graph (`ros2 node
//! list` shows it), RustDDS carries the messages. Messages cross as the CDR they are on the
//! wire: a reader hands the payload on with its encapsulation header, a writer sends the
//! caller's bytes, so nothing is decoded or re-encoded on the way.
//!
//! ROS 2's conventions: topic `/scan` is DDS topic `rt/scan`, type
//! `sensor_msgs/msg/LaserScan` is DDS type `sensor_msgs::msg::dds_::LaserScan_`, and the QoS
//! of [`Qos`] are chosen to match ROS 2's defaults.

use crate::{Delivery, Link, LinkError, Middleware, Outlet, Qos, Sample};
use futures::StreamExt;
use ros2_client::dds::rustdds::{
    self, DomainParticipant, DomainParticipantBuilder, QosPolicies, QosPolicyBuilder,
    RepresentationIdentifier, TopicKind, bytes::Bytes, no_key, policy,
};
use ros2_client::{Context, MessageTypeName, Name, NodeName, NodeOptions};
use std::net::Ipv4Addr;
use std::sync::mpsc::{self, Receiver, Sender};
use std::sync::{Mutex, MutexGuard};
use std::time::{Duration, Instant};

/// How often a subscription of unknown type looks for a publisher to learn the type from.
const TYPE_POLL: Duration = Duration::from_millis(100);

/// How far discovery reaches: ROS 2's `ROS_AUTOMATIC_DISCOVERY_RANGE`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Discovery {
    /// Every machine on the subnet (ROS 2's default).
    Subnet,
    /// This machine only: DDS uses the loopback interface alone.
    Localhost,
}

/// The node's domain, discovery range and name.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Ros2Options {
    /// The DDS domain (`ROS_DOMAIN_ID`, 0 by default).
    pub domain_id: u16,
    /// How far discovery reaches.
    pub discovery: Discovery,
    /// The node's name, e.g. `bfuse_drive` (in the root namespace).
    pub name: String,
}

/// A ROS 2 setting that the environment gets wrong.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum EnvironmentError {
    /// `ROS_DOMAIN_ID` is not a domain.
    #[error("ROS_DOMAIN_ID: must be a whole number from 0 to 232, got \"{0}\"")]
    DomainId(String),
    /// `ROS_AUTOMATIC_DISCOVERY_RANGE=OFF`: no robot could be found.
    #[error(
        "ROS_AUTOMATIC_DISCOVERY_RANGE=OFF: bfuse would find no robot; use LOCALHOST (this machine) or SUBNET"
    )]
    DiscoveryOff,
    /// `ROS_AUTOMATIC_DISCOVERY_RANGE` is no range.
    #[error(
        "ROS_AUTOMATIC_DISCOVERY_RANGE: expected SUBNET, LOCALHOST, OFF or SYSTEM_DEFAULT, got \"{0}\""
    )]
    DiscoveryRange(String),
}

impl Ros2Options {
    /// The node `name` as ROS 2's environment variables place it (Jazzy's rules:
    /// `ROS_DOMAIN_ID`; `ROS_AUTOMATIC_DISCOVERY_RANGE`, else the older `ROS_LOCALHOST_ONLY`),
    /// `var` looking each variable up (none if unset or empty). The link itself reads no
    /// environment.
    pub fn from_environment(
        name: &str,
        var: impl Fn(&str) -> Option<String>,
    ) -> Result<Ros2Options, EnvironmentError> {
        let domain_id = match var("ROS_DOMAIN_ID") {
            None => 0,
            Some(text) => match text.trim().parse::<u16>() {
                Ok(id) if id <= 232 => id,
                _ => return Err(EnvironmentError::DomainId(text)),
            },
        };
        let discovery = match var("ROS_AUTOMATIC_DISCOVERY_RANGE").as_deref() {
            Some("SUBNET" | "SYSTEM_DEFAULT") => Discovery::Subnet,
            Some("LOCALHOST") => Discovery::Localhost,
            Some("OFF") => return Err(EnvironmentError::DiscoveryOff),
            Some(other) => return Err(EnvironmentError::DiscoveryRange(other.to_string())),
            None if var("ROS_LOCALHOST_ONLY").as_deref() == Some("1") => Discovery::Localhost,
            None => Discovery::Subnet,
        };
        Ok(Ros2Options {
            domain_id,
            discovery,
            name: name.to_string(),
        })
    }
}

/// A ROS 2 node in pure Rust.
pub struct Ros2Node {
    graph: Graph,
    /// Kept so the node stays in the graph for as long as this lives.
    _node: Mutex<ros2_client::dds::Node>,
    publisher: rustdds::Publisher,
    subscriber: rustdds::Subscriber,
}

fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

fn network(e: impl std::fmt::Display) -> LinkError {
    LinkError::Network(e.to_string())
}

/// The DDS topic of a ROS 2 topic: `/scan` and `scan` (a node in the root namespace) are
/// both `rt/scan`.
pub fn dds_topic_name(topic: &str) -> Result<String, LinkError> {
    let absolute = if topic.starts_with('/') {
        topic.to_string()
    } else {
        format!("/{topic}")
    };
    let name = Name::parse(&absolute)
        .map_err(|e| LinkError::Refused(format!("{topic}: not a ROS 2 topic name ({e:?})")))?;
    let node = NodeName::new("/", "bfuse").map_err(|e| LinkError::Refused(format!("{e:?}")))?;
    Ok(name.to_dds_name("rt", &node, ""))
}

/// The DDS type of a ROS 2 type: `sensor_msgs/msg/LaserScan` is
/// `sensor_msgs::msg::dds_::LaserScan_`.
pub fn dds_type_name(type_name: &str) -> Result<String, LinkError> {
    match type_name.split('/').collect::<Vec<_>>()[..] {
        [package, "msg", name] if !package.is_empty() && !name.is_empty() => {
            Ok(MessageTypeName::new(package, name).dds_msg_type())
        }
        _ => Err(LinkError::UnsupportedType(type_name.to_string())),
    }
}

/// The ROS 2 spelling of a DDS type name, if it follows ROS 2's convention.
fn ros2_type_name(dds: &str) -> Option<String> {
    let (package, rest) = dds.split_once("::msg::dds_::")?;
    let name = rest.strip_suffix('_')?;
    Some(format!("{package}/msg/{name}"))
}

/// The DDS policies for `qos`, on a writer or a reader. A sensor reader is best effort so
/// that it matches best-effort publishers too; every writer is reliable, as ROS 2's
/// publishers are by default, so that reliable and best-effort readers alike match it.
fn policies(qos: Qos, writer: bool) -> QosPolicies {
    let reliable = QosPolicyBuilder::new().reliable(rustdds::Duration::from_millis(100));
    let volatile = |b: QosPolicyBuilder, depth| {
        b.durability(policy::Durability::Volatile)
            .history(policy::History::KeepLast { depth })
    };
    match qos {
        Qos::Sensor if !writer => volatile(QosPolicyBuilder::new().best_effort(), 5).build(),
        Qos::Sensor => volatile(reliable, 5).build(),
        Qos::Reliable => volatile(reliable, 10).build(),
        Qos::Latched => reliable
            .durability(policy::Durability::TransientLocal)
            .history(policy::History::KeepLast {
                depth: if writer { 1 } else { 10 },
            })
            .build(),
    }
}

impl Ros2Node {
    /// Joins the domain and creates the node.
    pub fn new(options: Ros2Options) -> Result<Ros2Node, LinkError> {
        let mut builder = DomainParticipantBuilder::new(options.domain_id);
        if options.discovery == Discovery::Localhost {
            builder = builder.with_only_networks([Ipv4Addr::LOCALHOST]);
        }
        let participant = builder.build().map_err(|e| LinkError::Domain {
            domain_id: options.domain_id,
            reason: e.to_string(),
        })?;
        let context = Context::from_domain_participant(participant.clone()).map_err(network)?;
        let name = NodeName::new("/", &options.name)
            .map_err(|e| LinkError::Refused(format!("{}: {e:?}", options.name)))?;
        let node = context
            .new_node(
                name,
                NodeOptions::new()
                    .enable_rosout(false)
                    .start_parameter_services(false),
            )
            .map_err(|e| network(format!("{e:?}")))?;
        let default = QosPolicyBuilder::new().build();
        let publisher = participant.create_publisher(&default).map_err(network)?;
        let subscriber = participant.create_subscriber(&default).map_err(network)?;
        Ok(Ros2Node {
            graph: Graph { participant },
            _node: Mutex::new(node),
            publisher,
            subscriber,
        })
    }
}

/// Reads one topic and hands every sample on, until the receiver hangs up.
fn forward(
    reader: no_key::SimpleDataReader<Vec<u8>, RawCdr>,
    type_name: String,
    to: Sender<Delivery>,
) {
    futures::executor::block_on(async {
        let mut stream = std::pin::pin!(reader.as_async_stream());
        while let Some(taken) = stream.next().await {
            let delivery = match taken {
                Ok(change) => Ok(Sample {
                    type_name: type_name.clone(),
                    cdr: change.into_value(),
                    received: Instant::now(),
                }),
                Err(e) => Err(network(e)),
            };
            if to.send(delivery).is_err() {
                break;
            }
        }
    });
}

impl Link for Ros2Node {
    fn subscribe(
        &self,
        topic: &str,
        type_name: Option<&str>,
        qos: Qos,
    ) -> Result<Receiver<Delivery>, LinkError> {
        let dds_name = dds_topic_name(topic)?;
        let (sender, receiver) = mpsc::channel();
        let (ros2_type, dds_type) = match type_name {
            Some(t) => (t.to_string(), dds_type_name(t)?),
            None => {
                // The type comes from the first publisher discovered, whenever it appears.
                let graph = self.graph.clone();
                let subscriber = self.subscriber.clone();
                std::thread::spawn(move || {
                    graph.wait_and_forward(&subscriber, &dds_name, qos, sender)
                });
                return Ok(receiver);
            }
        };
        let reader = self
            .subscriber
            .create_simple_datareader_no_key::<Vec<u8>, RawCdr>(
                &self.graph.topic(&dds_name, &dds_type, qos)?,
                Some(policies(qos, false)),
            )
            .map_err(network)?;
        std::thread::spawn(move || forward(reader, ros2_type, sender));
        Ok(receiver)
    }

    fn advertise(
        &self,
        topic: &str,
        type_name: &str,
        qos: Qos,
    ) -> Result<Box<dyn Outlet>, LinkError> {
        let dds_name = dds_topic_name(topic)?;
        let writer = self
            .publisher
            .create_datawriter_no_key::<Vec<u8>, RawCdr>(
                &self
                    .graph
                    .topic(&dds_name, &dds_type_name(type_name)?, qos)?,
                Some(policies(qos, true)),
            )
            .map_err(network)?;
        Ok(Box::new(Ros2Outlet {
            writer: Mutex::new(writer),
            participant: self.graph.participant.clone(),
            topic: topic.to_string(),
            dds_name,
        }))
    }

    fn stop_requested(&self) -> bool {
        // ROS 2 has no master to ask a node to stop; signals do.
        false
    }

    fn middleware(&self) -> Middleware {
        Middleware::Ros2
    }
}

/// The node's participant: its topics, and what discovery has found.
#[derive(Clone)]
struct Graph {
    participant: DomainParticipant,
}

impl Graph {
    fn topic(&self, dds_name: &str, dds_type: &str, qos: Qos) -> Result<rustdds::Topic, LinkError> {
        self.participant
            .create_topic(
                dds_name.to_string(),
                dds_type.to_string(),
                &policies(qos, false),
                TopicKind::NoKey,
            )
            .map_err(network)
    }

    /// Waits until a publisher of `dds_name` is discovered, then reads the topic with its
    /// type.
    fn wait_and_forward(
        &self,
        subscriber: &rustdds::Subscriber,
        dds_name: &str,
        qos: Qos,
        sender: Sender<Delivery>,
    ) {
        let dds_type = loop {
            let found = self
                .participant
                .discovered_writers()
                .into_iter()
                .find(|w| w.publication_topic_data.topic_name == dds_name);
            if let Some(w) = found {
                break w.publication_topic_data.type_name;
            }
            std::thread::sleep(TYPE_POLL);
        };
        let Some(ros2_type) = ros2_type_name(&dds_type) else {
            let _ = sender.send(Err(LinkError::UnsupportedType(dds_type)));
            return;
        };
        let reader = self.topic(dds_name, &dds_type, qos).and_then(|topic| {
            subscriber
                .create_simple_datareader_no_key::<Vec<u8>, RawCdr>(
                    &topic,
                    Some(policies(qos, false)),
                )
                .map_err(network)
        });
        match reader {
            Ok(reader) => forward(reader, ros2_type, sender),
            Err(e) => {
                let _ = sender.send(Err(e));
            }
        }
    }
}

struct Ros2Outlet {
    writer: Mutex<no_key::DataWriter<Vec<u8>, RawCdr>>,
    participant: DomainParticipant,
    topic: String,
    dds_name: String,
}

impl Outlet for Ros2Outlet {
    fn publish(&self, cdr: &[u8]) -> Result<(), LinkError> {
        if cdr.len() < 4 {
            return Err(LinkError::Message(format!(
                "{}: {} bytes, shorter than a CDR header",
                self.topic,
                cdr.len()
            )));
        }
        lock(&self.writer)
            .write(cdr.to_vec(), None)
            .map_err(|e| network(format!("{}: {e}", self.topic)))
    }

    fn subscribers(&self) -> usize {
        self.participant
            .discovered_readers()
            .iter()
            .filter(|r| r.subscription_topic_data.topic_name() == &self.dds_name)
            .count()
    }
}

/// Messages as CDR bytes, encapsulation header included, as the rest of bfuse holds them.
struct RawCdr;

/// Why a payload was refused.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
struct RawError(String);

impl no_key::DeserializerAdapter<Vec<u8>> for RawCdr {
    type Error = RawError;
    type Decoded = Vec<u8>;

    fn supported_encodings() -> &'static [RepresentationIdentifier] {
        &[
            RepresentationIdentifier::CDR_LE,
            RepresentationIdentifier::CDR_BE,
        ]
    }

    fn transform_decoded(decoded: Vec<u8>) -> Vec<u8> {
        decoded
    }
}

impl no_key::DefaultDecoder<Vec<u8>> for RawCdr {
    type Decoder = RawDecoder;
    const DECODER: RawDecoder = RawDecoder;
}

/// Puts the encapsulation header RustDDS took off back in front of the body.
#[derive(Clone)]
struct RawDecoder;

impl<'de> no_key::Decode<'de, Vec<u8>> for RawDecoder {
    type Error = RawError;

    fn decode_bytes(
        self,
        body: &'de [u8],
        encoding: RepresentationIdentifier,
    ) -> Result<Vec<u8>, RawError> {
        Ok(with_header(encoding.to_bytes(), body))
    }
}

fn with_header(representation: [u8; 2], body: &[u8]) -> Vec<u8> {
    let mut cdr = Vec::with_capacity(body.len() + 4);
    cdr.extend_from_slice(&representation);
    cdr.extend_from_slice(&[0, 0]);
    cdr.extend_from_slice(body);
    cdr
}

impl no_key::SerializerAdapter<Vec<u8>> for RawCdr {
    type Error = RawError;

    fn output_encoding() -> RepresentationIdentifier {
        RepresentationIdentifier::CDR_LE
    }

    fn to_bytes(cdr: &Vec<u8>) -> Result<Bytes, RawError> {
        // bfuse writes little-endian CDR; the header is the writer's to send.
        match cdr.get(..2) {
            Some([0x00, 0x01]) => Ok(Bytes::copy_from_slice(&cdr[4..])),
            _ => Err(RawError("not little-endian CDR".into())),
        }
    }
}

#[cfg(test)]
mod tests {
    //! The naming and encoding rules; the DDS round trip itself runs in tools/ros2/run.sh,
    //! inside a network namespace of its own (DDS discovery multicasts).
    use super::*;
    use no_key::{Decode, SerializerAdapter};

    #[test]
    fn names_follow_ros2s_conventions() {
        assert_eq!(dds_topic_name("/scan").unwrap(), "rt/scan");
        assert_eq!(dds_topic_name("scan").unwrap(), "rt/scan");
        assert_eq!(
            dds_topic_name("/robot/cmd_vel").unwrap(),
            "rt/robot/cmd_vel"
        );
        assert!(dds_topic_name("/bad//name").is_err());
        assert_eq!(
            dds_type_name("sensor_msgs/msg/LaserScan").unwrap(),
            "sensor_msgs::msg::dds_::LaserScan_"
        );
        assert!(dds_type_name("sensor_msgs/LaserScan").is_err());
        assert_eq!(
            ros2_type_name("geometry_msgs::msg::dds_::TwistStamped_").as_deref(),
            Some("geometry_msgs/msg/TwistStamped")
        );
        assert_eq!(ros2_type_name("DDS::Thing"), None);
    }

    #[test]
    fn bytes_cross_unchanged() {
        let cdr = trace::live::twist(robot::Command {
            v: 0.3,
            omega: -0.1,
        });
        let body = RawCdr::to_bytes(&cdr).unwrap();
        assert_eq!(&body[..], &cdr[4..]);
        let back = RawDecoder
            .decode_bytes(&body, RawCdr::output_encoding())
            .unwrap();
        assert_eq!(back, cdr);
        assert!(
            RawCdr::to_bytes(&vec![0, 0, 0, 0, 1]).is_err(),
            "big-endian"
        );
    }

    #[test]
    fn qos_matches_ros2s_defaults() {
        let sensor = policies(Qos::Sensor, false);
        assert_eq!(sensor.reliability(), Some(policy::Reliability::BestEffort));
        for qos in [Qos::Sensor, Qos::Reliable, Qos::Latched] {
            assert!(
                policies(qos, true).reliable_max_blocking_time().is_some(),
                "{qos:?}: writers are reliable"
            );
        }
        assert!(
            policies(Qos::Reliable, false)
                .reliable_max_blocking_time()
                .is_some()
        );
        for writer in [false, true] {
            assert_eq!(
                policies(Qos::Latched, writer).durability(),
                Some(policy::Durability::TransientLocal)
            );
        }
    }

    fn options(vars: &[(&str, &str)]) -> Result<Ros2Options, EnvironmentError> {
        Ros2Options::from_environment("n", |k| {
            vars.iter()
                .find(|(key, _)| *key == k)
                .map(|(_, v)| v.to_string())
        })
    }

    #[test]
    fn ros2s_environment_places_the_node() {
        let o = options(&[]).unwrap();
        assert_eq!((o.domain_id, o.discovery), (0, Discovery::Subnet));
        let o = options(&[("ROS_DOMAIN_ID", "42"), ("ROS_LOCALHOST_ONLY", "1")]).unwrap();
        assert_eq!((o.domain_id, o.discovery), (42, Discovery::Localhost));
        // The newer variable wins over the older one.
        let o = options(&[
            ("ROS_AUTOMATIC_DISCOVERY_RANGE", "SUBNET"),
            ("ROS_LOCALHOST_ONLY", "1"),
        ])
        .unwrap();
        assert_eq!(o.discovery, Discovery::Subnet);
        let o = options(&[("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")]).unwrap();
        assert_eq!(o.discovery, Discovery::Localhost);
        for (key, value, says) in [
            ("ROS_DOMAIN_ID", "233", "0 to 232"),
            ("ROS_DOMAIN_ID", "x", "0 to 232"),
            (
                "ROS_AUTOMATIC_DISCOVERY_RANGE",
                "OFF",
                "would find no robot",
            ),
            ("ROS_AUTOMATIC_DISCOVERY_RANGE", "LAN", "expected SUBNET"),
        ] {
            let e = options(&[(key, value)]).unwrap_err().to_string();
            assert!(e.contains(key) && e.contains(says), "{e}");
        }
    }
}
