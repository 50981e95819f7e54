//! A link within one process: what is published on a topic reaches every subscriber of that
//! topic at once. It lets the live loops be tested as they run on a robot, with no network.

use crate::{Delivery, Link, LinkError, Middleware, Outlet, Qos, Sample};
use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, Receiver, Sender};
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::Instant;

/// A link whose topics live in this process. Clones share the topics, so one clone can play
/// the robot while another is handed to the code under test.
#[derive(Clone, Default)]
pub struct MemoryLink {
    inner: Arc<Inner>,
}

#[derive(Default)]
struct Inner {
    topics: Mutex<BTreeMap<String, Topic>>,
    stop: AtomicBool,
}

#[derive(Default)]
struct Topic {
    type_name: Option<String>,
    subscribers: Vec<(Option<String>, Sender<Delivery>)>,
    /// The last message of a latched topic.
    latched: Option<Vec<u8>>,
}

fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

impl MemoryLink {
    /// A link with no topics.
    pub fn new() -> MemoryLink {
        MemoryLink::default()
    }

    /// Asks every user of this link to stop, as a master's shutdown would.
    pub fn request_stop(&self) {
        self.inner.stop.store(true, Ordering::SeqCst);
    }
}

fn sample(type_name: &str, cdr: &[u8]) -> Delivery {
    Ok(Sample {
        type_name: type_name.to_string(),
        cdr: cdr.to_vec(),
        received: Instant::now(),
    })
}

impl Link for MemoryLink {
    fn subscribe(
        &self,
        topic: &str,
        type_name: Option<&str>,
        _qos: Qos,
    ) -> Result<Receiver<Delivery>, LinkError> {
        let (sender, receiver) = mpsc::channel();
        let mut topics = lock(&self.inner.topics);
        let t = topics.entry(topic.to_string()).or_default();
        if let (Some(last), Some(published)) = (&t.latched, &t.type_name)
            && type_name.is_none_or(|w| w == published)
        {
            let _ = sender.send(sample(published, last));
        }
        t.subscribers.push((type_name.map(str::to_string), sender));
        Ok(receiver)
    }

    fn advertise(
        &self,
        topic: &str,
        type_name: &str,
        qos: Qos,
    ) -> Result<Box<dyn Outlet>, LinkError> {
        lock(&self.inner.topics)
            .entry(topic.to_string())
            .or_default()
            .type_name = Some(type_name.to_string());
        Ok(Box::new(MemoryOutlet {
            link: self.clone(),
            topic: topic.to_string(),
            type_name: type_name.to_string(),
            latched: qos == Qos::Latched,
        }))
    }

    fn stop_requested(&self) -> bool {
        self.inner.stop.load(Ordering::SeqCst)
    }

    fn middleware(&self) -> Middleware {
        Middleware::Memory
    }
}

struct MemoryOutlet {
    link: MemoryLink,
    topic: String,
    type_name: String,
    latched: bool,
}

impl Outlet for MemoryOutlet {
    fn publish(&self, cdr: &[u8]) -> Result<(), LinkError> {
        let mut topics = lock(&self.link.inner.topics);
        let t = topics.entry(self.topic.clone()).or_default();
        // A subscriber that asked for another type does not hear this one; one that hung
        // up is forgotten.
        t.subscribers.retain(|(wanted, sender)| {
            wanted.as_ref().is_some_and(|w| *w != self.type_name)
                || sender.send(sample(&self.type_name, cdr)).is_ok()
        });
        if self.latched {
            t.latched = Some(cdr.to_vec());
        }
        Ok(())
    }

    fn subscribers(&self) -> usize {
        lock(&self.link.inner.topics)
            .get(&self.topic)
            .map_or(0, |t| t.subscribers.len())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_reach_subscribers_and_latched_ones_late_joiners() {
        let link = MemoryLink::new();
        let early = link
            .subscribe("/a", Some("std_msgs/msg/Bool"), Qos::Reliable)
            .unwrap();
        let out = link
            .advertise("/a", "std_msgs/msg/Bool", Qos::Latched)
            .unwrap();
        assert_eq!(out.subscribers(), 1);
        out.publish(&[0, 1, 0, 0, 1]).unwrap();
        assert_eq!(early.try_recv().unwrap().unwrap().cdr, [0, 1, 0, 0, 1]);
        let late = link.subscribe("/a", None, Qos::Latched).unwrap();
        assert_eq!(
            late.try_recv().unwrap().unwrap().type_name,
            "std_msgs/msg/Bool"
        );
        let other = link
            .subscribe("/a", Some("std_msgs/msg/String"), Qos::Reliable)
            .unwrap();
        out.publish(&[0, 1, 0, 0, 0]).unwrap();
        assert!(other.try_recv().is_err(), "another type is not delivered");
        assert!(!link.stop_requested());
        link.clone().request_stop();
        assert!(link.stop_requested());
    }
}
