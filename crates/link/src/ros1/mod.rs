//! A ROS 1 node: registers with the master over XML-RPC, answers the slave API (peers ask it
//! for a topic's TCPROS port; the master tells it of new publishers), and moves messages
//! over TCPROS. One thread per listener and per connection; publishing writes to every
//! connected subscriber with a short timeout, so a stuck one is dropped, never waited for.

mod tcpros;
mod types;
mod xmlrpc;

use crate::{Delivery, Link, LinkError, Middleware, Outlet, Qos, Sample};
use std::collections::{BTreeMap, BTreeSet};
use std::io::Write;
use std::net::{Shutdown, TcpListener, TcpStream};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, Receiver, Sender};
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::{Duration, Instant};
use xmlrpc::Value;

/// How long a write to one subscriber may block before it is dropped.
const WRITE_TIMEOUT: Duration = Duration::from_millis(200);

/// Where the node finds the master and how peers find the node.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Ros1Options {
    /// The master, e.g. `http://127.0.0.1:11311/` (what `ROS_MASTER_URI` says).
    pub master_uri: String,
    /// The name or address peers reach this machine by (what `ROS_IP` or `ROS_HOSTNAME`
    /// says; `localhost` only works when everything runs on this machine).
    pub host: String,
    /// The node's name, e.g. `/bfuse_drive`.
    pub name: String,
}

impl Ros1Options {
    /// The node `name` on the master `ROS_MASTER_URI` names, reachable as `ROS_IP` or
    /// `ROS_HOSTNAME` (ROS's own defaults otherwise), `var` looking each variable up (none if
    /// unset or empty). The link itself reads no environment.
    pub fn from_environment(name: &str, var: impl Fn(&str) -> Option<String>) -> Ros1Options {
        Ros1Options {
            master_uri: var("ROS_MASTER_URI").unwrap_or_else(|| "http://localhost:11311/".into()),
            host: var("ROS_IP")
                .or_else(|| var("ROS_HOSTNAME"))
                .unwrap_or_else(|| "localhost".into()),
            name: format!("/{name}"),
        }
    }
}

/// A ROS 1 node in pure Rust. Dropping it unregisters its topics and closes its connections.
pub struct Ros1Node {
    inner: Arc<Inner>,
    listeners: Vec<u16>,
}

struct Inner {
    options: Ros1Options,
    api_uri: String,
    tcpros_port: u16,
    publications: Mutex<BTreeMap<String, Arc<Publication>>>,
    subscriptions: Mutex<BTreeMap<String, Arc<Subscription>>>,
    closing: AtomicBool,
    stop_requested: AtomicBool,
}

struct Publication {
    topic: String,
    kind: types::Ros1Type,
    latched: bool,
    subscribers: Mutex<Vec<TcpStream>>,
    last: Mutex<Option<Vec<u8>>>,
}

struct Subscription {
    topic: String,
    /// The type asked for; `None` takes the publishers' type.
    kind: Option<types::Ros1Type>,
    sender: Mutex<Sender<Delivery>>,
    /// Publishers (their slave URIs) connected or being connected.
    connected: Mutex<BTreeSet<String>>,
    streams: Mutex<Vec<TcpStream>>,
}

/// A lock that a panicked holder did not poison for the rest: the data is plain.
fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

/// `sensor_msgs/msg/LaserScan` → the ROS 1 type `sensor_msgs/LaserScan`.
fn ros1_type(ros2: &str) -> Result<types::Ros1Type, LinkError> {
    types::find(&ros2.replacen("/msg/", "/", 1))
        .ok_or_else(|| LinkError::UnsupportedType(ros2.to_string()))
}

/// A topic name as the master knows it: relative names (`scan`) are global (`/scan`) for a
/// node in the root namespace.
fn global(topic: &str) -> String {
    if topic.starts_with('/') {
        topic.to_string()
    } else {
        format!("/{topic}")
    }
}

/// A reply's value when its code is 1 (success).
fn success(reply: Value, what: &str) -> Result<Value, LinkError> {
    let parts = reply.as_array().unwrap_or(&[]);
    match parts {
        [code, _, value] if code.as_int() == Some(1) => Ok(value.clone()),
        [_, status, _] => Err(LinkError::Refused(format!(
            "{what}: {}",
            status.as_str().unwrap_or("refused")
        ))),
        _ => Err(LinkError::Refused(format!("{what}: a malformed reply"))),
    }
}

impl Inner {
    fn master(&self, method: &str, params: Vec<Value>) -> Result<Value, LinkError> {
        let mut all = vec![Value::Str(self.options.name.clone())];
        all.extend(params);
        let reply = xmlrpc::call(&self.options.master_uri, method, &all).map_err(|reason| {
            LinkError::Master {
                uri: self.options.master_uri.clone(),
                reason,
            }
        })?;
        success(reply, method)
    }

    fn closing(&self) -> bool {
        self.closing.load(Ordering::SeqCst)
    }

    /// The slave API: what peers and the master ask of this node.
    fn answer(self: &Arc<Self>, method: &str, params: &[Value]) -> Value {
        let ok = |v| xmlrpc::reply(1, "", v);
        let topic = params.get(1).and_then(Value::as_str).unwrap_or("");
        match method {
            "requestTopic" => {
                let tcpros = params.get(2).and_then(Value::as_array).is_some_and(|ps| {
                    ps.iter().any(|p| {
                        p.as_array().and_then(|a| a.first()).and_then(Value::as_str)
                            == Some("TCPROS")
                    })
                });
                if !lock(&self.publications).contains_key(topic) {
                    xmlrpc::reply(0, &format!("not a publisher of {topic}"), Value::Int(0))
                } else if !tcpros {
                    xmlrpc::reply(0, "only TCPROS is spoken here", Value::Int(0))
                } else {
                    ok(Value::Array(vec![
                        Value::Str("TCPROS".into()),
                        Value::Str(self.options.host.clone()),
                        Value::Int(i32::from(self.tcpros_port)),
                    ]))
                }
            }
            "publisherUpdate" => {
                let uris: Vec<String> = params
                    .get(2)
                    .and_then(Value::as_array)
                    .unwrap_or(&[])
                    .iter()
                    .filter_map(|v| v.as_str().map(str::to_string))
                    .collect();
                let subscription = lock(&self.subscriptions).get(topic).cloned();
                if let Some(s) = subscription {
                    self.connect_publishers(&s, &uris);
                }
                ok(Value::Int(0))
            }
            "getPid" => ok(Value::Int(std::process::id() as i32)),
            "getMasterUri" => ok(Value::Str(self.options.master_uri.clone())),
            "getPublications" | "getSubscriptions" => {
                let list: Vec<Value> = if method == "getPublications" {
                    lock(&self.publications)
                        .values()
                        .map(|p| pair(&p.topic, p.kind.name))
                        .collect()
                } else {
                    lock(&self.subscriptions)
                        .values()
                        .map(|s| pair(&s.topic, s.kind.map_or("*", |k| k.name)))
                        .collect()
                };
                ok(Value::Array(list))
            }
            "getBusInfo" | "getBusStats" => ok(Value::Array(Vec::new())),
            "paramUpdate" => ok(Value::Int(0)),
            "shutdown" => {
                self.stop_requested.store(true, Ordering::SeqCst);
                ok(Value::Int(0))
            }
            other => xmlrpc::reply(-1, &format!("unknown method {other}"), Value::Int(0)),
        }
    }

    /// Connects to publishers not yet connected; one thread each.
    fn connect_publishers(self: &Arc<Self>, s: &Arc<Subscription>, uris: &[String]) {
        for uri in uris {
            if !lock(&s.connected).insert(uri.clone()) {
                continue;
            }
            let (inner, s, uri) = (Arc::clone(self), Arc::clone(s), uri.clone());
            std::thread::spawn(move || {
                if let Err(e) = inner.receive(&s, &uri)
                    && !inner.closing()
                {
                    let _ = lock(&s.sender).send(Err(e));
                }
                lock(&s.connected).remove(&uri);
            });
        }
    }

    /// Asks a publisher for the topic, connects, and delivers its messages until it closes.
    fn receive(&self, s: &Subscription, publisher: &str) -> Result<(), LinkError> {
        let params = [
            Value::Str(self.options.name.clone()),
            Value::Str(s.topic.clone()),
            Value::Array(vec![Value::Array(vec![Value::Str("TCPROS".into())])]),
        ];
        let reply = xmlrpc::call(publisher, "requestTopic", &params).map_err(LinkError::Network)?;
        let protocol = success(reply, "requestTopic")?;
        let (host, port) = match protocol.as_array() {
            Some([name, host, port]) if name.as_str() == Some("TCPROS") => (
                host.as_str().unwrap_or_default().to_string(),
                port.as_int().unwrap_or_default(),
            ),
            _ => return Err(LinkError::Refused(format!("{publisher} offers no TCPROS"))),
        };
        let port = u16::try_from(port)
            .map_err(|_| LinkError::Refused(format!("{publisher}: port {port}")))?;
        let mut stream = TcpStream::connect((host.as_str(), port))
            .map_err(|e| LinkError::Network(format!("{host}:{port}: {e}")))?;
        stream.set_nodelay(true).ok();
        let (type_name, md5, definition) = match s.kind {
            Some(k) => (k.name, k.md5, k.definition),
            None => ("*", "*", ""),
        };
        let header = tcpros::header(&[
            ("callerid", &self.options.name),
            ("topic", &s.topic),
            ("type", type_name),
            ("md5sum", md5),
            ("message_definition", definition),
            ("tcp_nodelay", "1"),
        ]);
        stream
            .write_all(&header)
            .map_err(|e| LinkError::Network(e.to_string()))?;
        let reply =
            tcpros::read_header(&mut stream).map_err(|e| LinkError::Network(e.to_string()))?;
        if let Some(error) = tcpros::field(&reply, "error") {
            return Err(LinkError::Refused(format!(
                "{} ({publisher}): {error}",
                s.topic
            )));
        }
        let actual = tcpros::field(&reply, "type")
            .unwrap_or(type_name)
            .to_string();
        if !trace::ros1::converts(&actual) {
            return Err(LinkError::UnsupportedType(actual));
        }
        let ros2 = trace::ros1::ros2_type_name(&actual);
        if let Ok(clone) = stream.try_clone() {
            lock(&s.streams).push(clone);
        }
        loop {
            let data = match tcpros::read_block(&mut stream, tcpros::MAX_MESSAGE) {
                Ok(data) => data,
                // The publisher went away (or this node is closing): not an error to report.
                Err(e) if e.kind() == std::io::ErrorKind::UnexpectedEof || self.closing() => {
                    return Ok(());
                }
                Err(e) => return Err(LinkError::Network(format!("{}: {e}", s.topic))),
            };
            let delivery = trace::ros1::to_cdr(&actual, &data)
                .map(|cdr| Sample {
                    type_name: ros2.clone(),
                    cdr,
                    received: Instant::now(),
                })
                .map_err(|e| LinkError::Message(format!("{}: {e}", s.topic)));
            if lock(&s.sender).send(delivery).is_err() || self.closing() {
                return Ok(());
            }
        }
    }

    /// A subscriber connecting over TCPROS: check its header, answer, add it.
    fn accept_subscriber(&self, mut stream: TcpStream) -> Result<(), String> {
        stream.set_read_timeout(Some(xmlrpc::CALL_TIMEOUT)).ok();
        let fields = tcpros::read_header(&mut stream).map_err(|e| e.to_string())?;
        let topic = tcpros::field(&fields, "topic").unwrap_or("");
        let md5 = tcpros::field(&fields, "md5sum").unwrap_or("*");
        let publication = lock(&self.publications).get(topic).cloned();
        let refuse = |mut stream: TcpStream, why: String| {
            let _ = stream.write_all(&tcpros::header(&[("error", &why)]));
            Err(why)
        };
        let Some(p) = publication else {
            return refuse(
                stream,
                format!("{} does not publish {topic:?}", self.options.name),
            );
        };
        if md5 != "*" && md5 != p.kind.md5 {
            return refuse(
                stream,
                format!(
                    "{topic} carries {} here, {} asked for another type ({}, md5sum {md5})",
                    p.kind.name,
                    tcpros::field(&fields, "callerid").unwrap_or("a subscriber"),
                    tcpros::field(&fields, "type").unwrap_or("?"),
                ),
            );
        }
        let header = tcpros::header(&[
            ("callerid", &self.options.name),
            ("topic", topic),
            ("type", p.kind.name),
            ("md5sum", p.kind.md5),
            ("message_definition", p.kind.definition),
            ("latching", if p.latched { "1" } else { "0" }),
        ]);
        stream.set_nodelay(true).ok();
        stream.set_write_timeout(Some(WRITE_TIMEOUT)).ok();
        stream.write_all(&header).map_err(|e| e.to_string())?;
        if tcpros::field(&fields, "probe") == Some("1") {
            return Ok(());
        }
        // Under the subscribers' lock, so no message falls between the latched one and
        // the stream joining.
        let mut subscribers = lock(&p.subscribers);
        if let Some(last) = lock(&p.last).as_ref() {
            tcpros::write_message(&mut stream, last).map_err(|e| e.to_string())?;
        }
        subscribers.push(stream);
        Ok(())
    }
}

fn pair(topic: &str, type_name: &str) -> Value {
    Value::Array(vec![Value::Str(topic.into()), Value::Str(type_name.into())])
}

/// Accepts connections until the node closes, handing each to `handle` on its own thread.
fn serve(listener: TcpListener, inner: Arc<Inner>, handle: fn(&Arc<Inner>, TcpStream)) {
    std::thread::spawn(move || {
        for stream in listener.incoming() {
            if inner.closing() {
                break;
            }
            if let Ok(stream) = stream {
                let inner = Arc::clone(&inner);
                std::thread::spawn(move || handle(&inner, stream));
            }
        }
    });
}

fn handle_xmlrpc(inner: &Arc<Inner>, mut stream: TcpStream) {
    stream.set_read_timeout(Some(xmlrpc::CALL_TIMEOUT)).ok();
    stream.set_write_timeout(Some(xmlrpc::CALL_TIMEOUT)).ok();
    let body = match xmlrpc::read_http(&mut stream).and_then(|(_, body)| xmlrpc::parse_call(&body))
    {
        Ok((method, params)) => xmlrpc::response_body(&inner.answer(&method, &params)),
        Err(e) => xmlrpc::fault_body(&e),
    };
    let _ = xmlrpc::write_response(&mut stream, &body);
}

fn handle_tcpros(inner: &Arc<Inner>, stream: TcpStream) {
    // A refused or broken subscriber only loses its own connection.
    let _ = inner.accept_subscriber(stream);
}

impl Ros1Node {
    /// Starts the node: opens its two listeners and checks that the master answers.
    pub fn new(options: Ros1Options) -> Result<Ros1Node, LinkError> {
        let network = |e: std::io::Error| LinkError::Network(e.to_string());
        let api = TcpListener::bind(("0.0.0.0", 0)).map_err(network)?;
        let tcpros = TcpListener::bind(("0.0.0.0", 0)).map_err(network)?;
        let api_port = api.local_addr().map_err(network)?.port();
        let tcpros_port = tcpros.local_addr().map_err(network)?.port();
        let inner = Arc::new(Inner {
            api_uri: format!("http://{}:{api_port}/", options.host),
            options,
            tcpros_port,
            publications: Mutex::new(BTreeMap::new()),
            subscriptions: Mutex::new(BTreeMap::new()),
            closing: AtomicBool::new(false),
            stop_requested: AtomicBool::new(false),
        });
        inner.master("getUri", Vec::new())?;
        serve(api, Arc::clone(&inner), handle_xmlrpc);
        serve(tcpros, Arc::clone(&inner), handle_tcpros);
        Ok(Ros1Node {
            inner,
            listeners: vec![api_port, tcpros_port],
        })
    }

    /// Sets a boolean on the parameter server (e.g. `/use_sim_time`).
    pub fn set_param(&self, key: &str, value: bool) -> Result<(), LinkError> {
        self.inner
            .master("setParam", vec![Value::Str(key.into()), Value::Bool(value)])
            .map(drop)
    }

    /// A boolean from the parameter server; `None` when it is not set (or not a boolean).
    pub fn get_param(&self, key: &str) -> Result<Option<bool>, LinkError> {
        match self.inner.master("getParam", vec![Value::Str(key.into())]) {
            Ok(Value::Bool(b)) => Ok(Some(b)),
            Ok(Value::Int(i)) => Ok(Some(i != 0)),
            Ok(_) | Err(LinkError::Refused(_)) => Ok(None),
            Err(e) => Err(e),
        }
    }
}

impl Link for Ros1Node {
    fn subscribe(
        &self,
        topic: &str,
        type_name: Option<&str>,
        _qos: Qos,
    ) -> Result<Receiver<Delivery>, LinkError> {
        let topic = &global(topic);
        let kind = type_name.map(ros1_type).transpose()?;
        let (sender, receiver) = mpsc::channel();
        let s = Arc::new(Subscription {
            topic: topic.to_string(),
            kind,
            sender: Mutex::new(sender),
            connected: Mutex::new(BTreeSet::new()),
            streams: Mutex::new(Vec::new()),
        });
        lock(&self.inner.subscriptions).insert(topic.to_string(), Arc::clone(&s));
        let publishers = self.inner.master(
            "registerSubscriber",
            vec![
                Value::Str(topic.into()),
                Value::Str(kind.map_or("*", |k| k.name).into()),
                Value::Str(self.inner.api_uri.clone()),
            ],
        )?;
        let uris: Vec<String> = publishers
            .as_array()
            .unwrap_or(&[])
            .iter()
            .filter_map(|v| v.as_str().map(str::to_string))
            .collect();
        self.inner.connect_publishers(&s, &uris);
        Ok(receiver)
    }

    fn advertise(
        &self,
        topic: &str,
        type_name: &str,
        qos: Qos,
    ) -> Result<Box<dyn Outlet>, LinkError> {
        let topic = &global(topic);
        let kind = ros1_type(type_name)?;
        let latched = qos == Qos::Latched;
        let p = Arc::new(Publication {
            topic: topic.to_string(),
            kind,
            latched,
            subscribers: Mutex::new(Vec::new()),
            last: Mutex::new(None),
        });
        lock(&self.inner.publications).insert(topic.to_string(), Arc::clone(&p));
        self.inner.master(
            "registerPublisher",
            vec![
                Value::Str(topic.into()),
                Value::Str(kind.name.into()),
                Value::Str(self.inner.api_uri.clone()),
            ],
        )?;
        Ok(Box::new(Ros1Outlet { publication: p }))
    }

    fn stop_requested(&self) -> bool {
        self.inner.stop_requested.load(Ordering::SeqCst)
    }

    fn middleware(&self) -> Middleware {
        Middleware::Ros1
    }
}

impl Drop for Ros1Node {
    fn drop(&mut self) {
        let inner = &self.inner;
        inner.closing.store(true, Ordering::SeqCst);
        let api = Value::Str(inner.api_uri.clone());
        for topic in lock(&inner.publications).keys() {
            let _ = inner.master(
                "unregisterPublisher",
                vec![Value::Str(topic.clone()), api.clone()],
            );
        }
        for (topic, s) in lock(&inner.subscriptions).iter() {
            let _ = inner.master(
                "unregisterSubscriber",
                vec![Value::Str(topic.clone()), api.clone()],
            );
            for stream in lock(&s.streams).iter() {
                let _ = stream.shutdown(Shutdown::Both);
            }
        }
        for p in lock(&inner.publications).values() {
            for stream in lock(&p.subscribers).iter() {
                let _ = stream.shutdown(Shutdown::Both);
            }
        }
        // Wake the listeners so their threads see the node closing.
        for port in &self.listeners {
            let _ = TcpStream::connect_timeout(
                &std::net::SocketAddr::from(([127, 0, 0, 1], *port)),
                Duration::from_millis(200),
            );
        }
    }
}

struct Ros1Outlet {
    publication: Arc<Publication>,
}

impl Outlet for Ros1Outlet {
    fn publish(&self, cdr: &[u8]) -> Result<(), LinkError> {
        let p = &self.publication;
        let data = trace::ros1::from_cdr(p.kind.name, cdr)
            .map_err(|e| LinkError::Message(format!("{}: {e}", p.topic)))?;
        // A subscriber whose write fails or times out is dropped; the rest still get it.
        let mut subscribers = lock(&p.subscribers);
        subscribers.retain_mut(|s| tcpros::write_message(s, &data).is_ok());
        if p.latched {
            *lock(&p.last) = Some(data);
        }
        Ok(())
    }

    fn subscribers(&self) -> usize {
        lock(&self.publication.subscribers).len()
    }
}

#[cfg(test)]
mod tests {
    //! Two nodes and a stand-in master in one process: the protocol end to end, no ROS
    //! install needed (tools/ros/run.sh checks it against the real roscore).
    use super::*;
    use std::sync::mpsc::RecvTimeoutError;

    /// The master's side of registration: who publishes and subscribes what.
    #[derive(Default)]
    struct Registry {
        publishers: BTreeMap<String, Vec<String>>,
        subscribers: BTreeMap<String, Vec<String>>,
        params: BTreeMap<String, Value>,
        calls: Vec<String>,
    }

    /// A master on a loopback port answering what a node asks, as rosmaster does.
    fn master() -> (String, Arc<Mutex<Registry>>) {
        let listener = TcpListener::bind(("127.0.0.1", 0)).unwrap();
        let uri = format!(
            "http://127.0.0.1:{}/",
            listener.local_addr().unwrap().port()
        );
        let registry = Arc::new(Mutex::new(Registry::default()));
        let shared = Arc::clone(&registry);
        std::thread::spawn(move || {
            for stream in listener.incoming() {
                let Ok(mut stream) = stream else { continue };
                let (_, body) = xmlrpc::read_http(&mut stream).unwrap();
                let (method, params) = xmlrpc::parse_call(&body).unwrap();
                let s = |i: usize| params[i].as_str().unwrap_or_default().to_string();
                let mut r = lock(&shared);
                r.calls.push(method.clone());
                let uris = |list: &[String]| {
                    Value::Array(list.iter().map(|u| Value::Str(u.clone())).collect())
                };
                let reply = match method.as_str() {
                    "getUri" => xmlrpc::reply(1, "", Value::Str("http://master/".into())),
                    "registerPublisher" => {
                        r.publishers.entry(s(1)).or_default().push(s(3));
                        let publishers = uris(&r.publishers[&s(1)]);
                        for sub in r.subscribers.get(&s(1)).cloned().unwrap_or_default() {
                            let update = [
                                Value::Str("/master".into()),
                                Value::Str(s(1)),
                                publishers.clone(),
                            ];
                            xmlrpc::call(&sub, "publisherUpdate", &update).unwrap();
                        }
                        xmlrpc::reply(1, "", uris(r.subscribers.get(&s(1)).map_or(&[][..], |v| v)))
                    }
                    "registerSubscriber" => {
                        r.subscribers.entry(s(1)).or_default().push(s(3));
                        xmlrpc::reply(1, "", uris(r.publishers.get(&s(1)).map_or(&[][..], |v| v)))
                    }
                    "setParam" => {
                        r.params.insert(s(1), params[2].clone());
                        xmlrpc::reply(1, "", Value::Int(0))
                    }
                    "getParam" => match r.params.get(&s(1)) {
                        Some(v) => xmlrpc::reply(1, "", v.clone()),
                        None => xmlrpc::reply(-1, "not set", Value::Int(0)),
                    },
                    _ => xmlrpc::reply(1, "", Value::Int(1)),
                };
                drop(r);
                xmlrpc::write_response(&mut stream, &xmlrpc::response_body(&reply)).unwrap();
            }
        });
        (uri, registry)
    }

    fn node(master: &str, name: &str) -> Ros1Node {
        Ros1Node::new(Ros1Options {
            master_uri: master.to_string(),
            host: "127.0.0.1".into(),
            name: name.into(),
        })
        .unwrap()
    }

    fn bool_cdr(v: bool) -> Vec<u8> {
        vec![0, 1, 0, 0, u8::from(v)]
    }

    /// Publishes until the subscriber has one (a connection takes a moment to set up).
    fn first(outlet: &dyn Outlet, rx: &Receiver<Delivery>, cdr: &[u8]) -> Sample {
        for _ in 0..500 {
            outlet.publish(cdr).unwrap();
            match rx.recv_timeout(Duration::from_millis(10)) {
                Ok(d) => return d.unwrap(),
                Err(RecvTimeoutError::Timeout) => {}
                Err(e) => panic!("{e}"),
            }
        }
        panic!("no message arrived in 5 s");
    }

    #[test]
    fn messages_flow_whichever_side_registers_first() {
        let (master, _) = master();
        let (a, b) = (node(&master, "/a"), node(&master, "/b"));
        // Subscriber first: the master tells it of the publisher later (publisherUpdate).
        let early = b
            .subscribe("/early", Some("std_msgs/msg/Bool"), Qos::Reliable)
            .unwrap();
        let out = a
            .advertise("/early", "std_msgs/msg/Bool", Qos::Reliable)
            .unwrap();
        let got = first(&*out, &early, &bool_cdr(true));
        assert_eq!(got.type_name, "std_msgs/msg/Bool");
        assert_eq!(got.cdr, bool_cdr(true));
        // Publisher first: registration hands the subscriber its URI.
        let out = a
            .advertise("/late", "geometry_msgs/msg/Twist", Qos::Reliable)
            .unwrap();
        let any_type = b.subscribe("/late", None, Qos::Reliable).unwrap();
        let twist = trace::live::twist(robot::Command {
            v: 0.3,
            omega: -0.1,
        });
        let got = first(&*out, &any_type, &twist);
        assert_eq!(
            got.type_name, "geometry_msgs/msg/Twist",
            "the publisher's type"
        );
        assert_eq!(got.cdr, twist);
        assert_eq!(out.subscribers(), 1);
    }

    #[test]
    fn a_latched_topic_hands_its_last_message_to_late_subscribers() {
        let (master, _) = master();
        let (a, b) = (node(&master, "/a"), node(&master, "/b"));
        let out = a
            .advertise("/latched", "std_msgs/msg/Bool", Qos::Latched)
            .unwrap();
        out.publish(&bool_cdr(true)).unwrap();
        let rx = b
            .subscribe("/latched", Some("std_msgs/msg/Bool"), Qos::Reliable)
            .unwrap();
        let got = rx.recv_timeout(Duration::from_secs(5)).unwrap().unwrap();
        assert_eq!(got.cdr, bool_cdr(true));
    }

    #[test]
    fn a_subscriber_of_another_type_is_refused_with_a_reason() {
        let (master, _) = master();
        let (a, b) = (node(&master, "/a"), node(&master, "/b"));
        let _out = a
            .advertise("/scan", "std_msgs/msg/Bool", Qos::Reliable)
            .unwrap();
        let rx = b
            .subscribe("/scan", Some("sensor_msgs/msg/LaserScan"), Qos::Reliable)
            .unwrap();
        let error = rx
            .recv_timeout(Duration::from_secs(5))
            .unwrap()
            .unwrap_err();
        let text = error.to_string();
        assert!(text.contains("/scan carries std_msgs/Bool here"), "{text}");
        assert!(text.contains("sensor_msgs/LaserScan"), "{text}");
    }

    #[test]
    fn dropping_a_node_unregisters_it_and_params_round_trip() {
        let (master, registry) = master();
        let a = node(&master, "/a");
        assert_eq!(a.get_param("/use_sim_time").unwrap(), None);
        a.set_param("/use_sim_time", true).unwrap();
        assert_eq!(a.get_param("/use_sim_time").unwrap(), Some(true));
        let _out = a
            .advertise("/x", "std_msgs/msg/Bool", Qos::Reliable)
            .unwrap();
        let _rx = a
            .subscribe("/y", Some("std_msgs/msg/Bool"), Qos::Reliable)
            .unwrap();
        drop(a);
        let calls = lock(&registry).calls.clone();
        assert!(
            calls.contains(&"unregisterPublisher".to_string()),
            "{calls:?}"
        );
        assert!(
            calls.contains(&"unregisterSubscriber".to_string()),
            "{calls:?}"
        );
    }

    #[test]
    fn an_unreachable_master_is_a_clear_error() {
        let port = TcpListener::bind(("127.0.0.1", 0))
            .unwrap()
            .local_addr()
            .unwrap()
            .port();
        let error = Ros1Node::new(Ros1Options {
            master_uri: format!("http://127.0.0.1:{port}/"),
            host: "127.0.0.1".into(),
            name: "/a".into(),
        })
        .err()
        .unwrap();
        assert!(matches!(error, LinkError::Master { .. }), "{error}");
        assert!(error.to_string().contains("is roscore running"));
    }

    #[test]
    fn unsupported_types_are_refused_before_any_traffic() {
        let (master, _) = master();
        let a = node(&master, "/a");
        assert!(matches!(
            a.advertise("/img", "sensor_msgs/msg/Image", Qos::Reliable),
            Err(LinkError::UnsupportedType(_))
        ));
    }
}
