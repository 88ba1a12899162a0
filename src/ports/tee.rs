//! [`Tee`]: the recorder and a second consumer of every publication (the live view) behind
//! one [`MessageSink`], so that the node, a ward's fan-in and the recording services keep
//! talking to one sink. The recording services and `status` are the recorder's alone.

use super::message::PublishedMessage;
use super::sink::{MessageSink, RecordingStatus, StartError, StopError};
use super::topic::TopicInfo;

/// Every message to `first` (the recorder) and, when it wants it, to `second`.
pub struct Tee {
    first: Box<dyn MessageSink>,
    second: Box<dyn MessageSink>,
}

impl Tee {
    /// `first` answers the recording services and `status`; `second` only listens.
    pub fn new(first: Box<dyn MessageSink>, second: Box<dyn MessageSink>) -> Tee {
        Tee { first, second }
    }
}

impl MessageSink for Tee {
    fn advertise(&mut self, topics: &[TopicInfo]) {
        self.first.advertise(topics);
        self.second.advertise(topics);
    }

    /// Copies the message for `second` only when it wants this topic now.
    fn on_message(&mut self, message: PublishedMessage) {
        if self.second.wants(message.topic_index) {
            self.second.on_message(message.clone());
        }
        self.first.on_message(message);
    }

    fn wants(&self, topic_index: usize) -> bool {
        self.first.wants(topic_index) || self.second.wants(topic_index)
    }

    fn status(&self) -> RecordingStatus {
        self.first.status()
    }

    fn start(&mut self, path: Option<&str>) -> Result<String, StartError> {
        self.first.start(path)
    }

    fn stop(&mut self) -> Result<(String, u64), StopError> {
        self.first.stop()
    }

    fn finish(&mut self) {
        self.first.finish();
        self.second.finish();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::interfaces::{Clock, RosInterface, Time};
    use crate::ports::{MemorySink, Outgoing, TopicQos};

    /// A listener that wants only topic 1.
    struct Picky(MemorySink);

    impl MessageSink for Picky {
        fn advertise(&mut self, topics: &[TopicInfo]) {
            self.0.advertise(topics);
        }
        fn on_message(&mut self, message: PublishedMessage) {
            self.0.on_message(message);
        }
        fn wants(&self, topic_index: usize) -> bool {
            topic_index == 1
        }
    }

    fn message(topic_index: usize) -> PublishedMessage {
        PublishedMessage {
            topic_index,
            log_time_ns: 7,
            publish_time_ns: 7,
            payload: Outgoing::Clock(Clock {
                clock: Time::from_nanos(7),
            }),
        }
    }

    #[test]
    fn the_recorder_gets_everything_and_the_listener_what_it_wants() {
        let recorder = MemorySink::default();
        let listener = MemorySink::default();
        let mut tee = Tee::new(
            Box::new(recorder.clone()),
            Box::new(Picky(listener.clone())),
        );
        let topic = TopicInfo {
            topic: "/clock".into(),
            type_name: Clock::TYPE,
            qos: TopicQos {
                reliable: false,
                transient_local: false,
                depth: 1,
            },
        };
        tee.advertise(&[topic.clone(), topic]);
        tee.on_message(message(0));
        tee.on_message(message(1));
        tee.finish();
        let indices = |s: &MemorySink| -> Vec<usize> {
            s.snapshot()
                .messages
                .iter()
                .map(|m| m.topic_index)
                .collect()
        };
        assert_eq!(indices(&recorder), [0, 1]);
        assert_eq!(indices(&listener), [1]);
        assert_eq!(listener.snapshot().topics.len(), 2);
        assert!(recorder.snapshot().finished);
        assert!(matches!(tee.stop(), Err(StopError::NoRecorder)));
    }
}
