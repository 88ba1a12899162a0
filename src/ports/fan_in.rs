//! One recorder for many patients: [`FanIn`] hands each patient a [`MessageSink`] of its own
//! ([`FanIn::handle`]) and puts all their messages into one inner sink (one MCAP file for a
//! ward, with a channel per namespace).
//!
//! The inner sink is told the topics once, when every patient has advertised its own: the
//! patients' lists one after the other, an absolute topic that several patients share
//! (`/clock`) once. Each patient's topic indices are mapped onto that list. The handles are
//! called from the pool's simulation threads, so the inner sink sits behind a mutex held only
//! for one hand-off (the recorder itself only queues).

use std::collections::BTreeMap;
use std::sync::{Arc, Mutex, MutexGuard};

use super::message::PublishedMessage;
use super::sink::{MessageSink, RecordingStatus, StartError, StopError};
use super::topic::TopicInfo;

struct State {
    inner: Box<dyn MessageSink>,
    /// Each patient's advertised topics, until all have come.
    advertised: Vec<Option<Vec<TopicInfo>>>,
    /// Patient → its topic index → the inner sink's; empty until everyone advertised.
    index: Vec<Vec<usize>>,
}

/// The shared inner sink of a cohort.
#[derive(Clone)]
pub struct FanIn {
    state: Arc<Mutex<State>>,
}

/// One patient's way into a [`FanIn`].
pub struct FanInHandle {
    patient: usize,
    fan_in: FanIn,
}

impl FanIn {
    /// A fan-in of `patients` patients into `inner`.
    pub fn new(inner: Box<dyn MessageSink>, patients: usize) -> FanIn {
        FanIn {
            state: Arc::new(Mutex::new(State {
                inner,
                advertised: vec![None; patients],
                index: Vec::new(),
            })),
        }
    }

    /// The sink of patient `patient` (0-based, below the count given to [`FanIn::new`]).
    pub fn handle(&self, patient: usize) -> FanInHandle {
        FanInHandle {
            patient,
            fan_in: self.clone(),
        }
    }

    fn lock(&self) -> MutexGuard<'_, State> {
        self.state.lock().unwrap_or_else(|p| p.into_inner())
    }
}

/// The merged topic list and each patient's index map.
fn merge(lists: &[Vec<TopicInfo>]) -> (Vec<TopicInfo>, Vec<Vec<usize>>) {
    let mut merged: Vec<TopicInfo> = Vec::new();
    let mut by_name: BTreeMap<String, usize> = BTreeMap::new();
    let index = lists
        .iter()
        .map(|topics| {
            topics
                .iter()
                .map(|topic| {
                    *by_name.entry(topic.topic.clone()).or_insert_with(|| {
                        merged.push(topic.clone());
                        merged.len() - 1
                    })
                })
                .collect()
        })
        .collect();
    (merged, index)
}

impl MessageSink for FanInHandle {
    fn advertise(&mut self, topics: &[TopicInfo]) {
        let mut state = self.fan_in.lock();
        state.advertised[self.patient] = Some(topics.to_vec());
        if state.advertised.iter().all(Option::is_some) {
            let lists: Vec<Vec<TopicInfo>> = state.advertised.iter().flatten().cloned().collect();
            let (merged, index) = merge(&lists);
            state.index = index;
            state.inner.advertise(&merged);
        }
    }

    fn on_message(&mut self, mut message: PublishedMessage) {
        let mut state = self.fan_in.lock();
        let Some(&topic_index) = state
            .index
            .get(self.patient)
            .and_then(|map| map.get(message.topic_index))
        else {
            return; // not every patient has advertised yet: nothing is recorded yet
        };
        message.topic_index = topic_index;
        state.inner.on_message(message);
    }

    fn status(&self) -> RecordingStatus {
        self.fan_in.lock().inner.status()
    }

    fn start(&mut self, path: Option<&str>) -> Result<String, StartError> {
        self.fan_in.lock().inner.start(path)
    }

    fn stop(&mut self) -> Result<(String, u64), StopError> {
        self.fan_in.lock().inner.stop()
    }

    /// Finishes the shared recording once: the first patient's finish does it (at shutdown
    /// every patient finishes, and the inner sink finishes idempotently).
    fn finish(&mut self) {
        self.fan_in.lock().inner.finish();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::interfaces::{Clock, Heartbeat, RosInterface, Time};
    use crate::ports::{MemorySink, Outgoing, TopicQos};

    fn topic(name: &str) -> TopicInfo {
        TopicInfo {
            topic: name.into(),
            type_name: Heartbeat::TYPE,
            qos: TopicQos {
                reliable: true,
                transient_local: false,
                depth: 10,
            },
        }
    }

    fn message(topic_index: usize, stamp: u64) -> PublishedMessage {
        PublishedMessage {
            topic_index,
            log_time_ns: stamp,
            publish_time_ns: stamp,
            payload: Outgoing::Clock(Clock {
                clock: Time::from_nanos(stamp as i64),
            }),
        }
    }

    #[test]
    fn patients_topics_are_merged_with_shared_absolute_topics_once() {
        let memory = MemorySink::default();
        let fan_in = FanIn::new(Box::new(memory.clone()), 2);
        let mut a = fan_in.handle(0);
        let mut b = fan_in.handle(1);
        a.advertise(&[topic("/p_000/heartbeat"), topic("/clock")]);
        a.on_message(message(0, 1)); // before everyone advertised: not recorded
        assert!(memory.snapshot().topics.is_empty());
        b.advertise(&[topic("/p_001/heartbeat"), topic("/clock")]);
        let names: Vec<String> = memory
            .snapshot()
            .topics
            .into_iter()
            .map(|t| t.topic)
            .collect();
        assert_eq!(names, ["/p_000/heartbeat", "/clock", "/p_001/heartbeat"]);
        b.on_message(message(0, 2));
        b.on_message(message(1, 3));
        a.on_message(message(1, 4));
        let seen: Vec<(usize, u64)> = memory
            .snapshot()
            .messages
            .iter()
            .map(|m| (m.topic_index, m.log_time_ns))
            .collect();
        assert_eq!(seen, [(2, 2), (1, 3), (1, 4)]);
    }
}
