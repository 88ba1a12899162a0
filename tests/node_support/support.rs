//! Shared by the `tests/node_*.rs` integration tests: an in-process node on its own DDS domain
//! (in the test process's private network namespace, see `tests/sandbox`; loopback only as well,
//! environment ignored) and a second, independent ros2-client `Context` that
//! subscribes and calls services, as a separate ROS 2 process would. RustDDS never matches a
//! reader and a writer of the same participant, hence the second context. Every wait has a
//! timeout, and every timeout is generous: the tests must pass on a starved machine (two CPU
//! hogs on two cores), so they wait for a condition and then assert exactly what the node's
//! logic guarantees, never how fast it got there. Wall-clock figures are what
//! `cargo bench --bench node_timing` prints.

#![allow(dead_code)]

use std::future::Future;
use std::time::{Duration, Instant};

use ros2_client::{Name, Node, NodeName, NodeOptions, ServiceMapping, Subscription};
use serde::de::DeserializeOwned;
use sh_cardio::interfaces::{RosInterface, RosService, Time};
use sh_cardio::model::{Params, Preset};
use sh_cardio::ports::{MemorySink, MessageSink, Outgoing};
use sh_cardio::ros::network::loopback_context;
use sh_cardio::ros::{run_node, NodeConfig, NodeSetup, RunReport};
use tokio::sync::oneshot;

/// Longest wait for discovery and matching on loopback (seconds when idle; only a defect
/// makes it expire, however loaded the machine).
pub const MATCH_TIMEOUT: Duration = Duration::from_secs(120);
/// Longest wait for one service reply.
pub const CALL_TIMEOUT: Duration = Duration::from_secs(60);
/// Longest wait for a stream to deliver what a test waits for (a number of samples, a status
/// showing a change).
pub const DATA_TIMEOUT: Duration = Duration::from_secs(120);
/// How long one round of waiting for a service's match lasts (see [`call`]).
const SERVICE_WAIT_ROUND: Duration = Duration::from_secs(1);
/// A subscriber history deep enough that a test taking samples late loses none (100 s of a
/// 100 Hz topic).
pub const DEEP: usize = 10_000;

/// A node running inside this test process.
pub struct TestNode {
    pub runtime: tokio::runtime::Runtime,
    stop: Option<oneshot::Sender<()>>,
    task: Option<tokio::task::JoinHandle<Result<RunReport, sh_cardio::ros::NodeError>>>,
    pub sink: MemorySink,
    pub domain_id: u16,
}

/// The setup every test starts from: printed preset, seed 1, the given domain, loopback only.
pub fn setup(domain_id: u16) -> NodeSetup {
    NodeSetup {
        node: NodeConfig {
            domain_id: Some(domain_id),
            ..NodeConfig::default()
        },
        params: Params::preset(Preset::Printed),
        seed: 1,
        preset: "printed".into(),
        honour_environment: false,
    }
}

impl TestNode {
    /// Starts the node of `setup` with a memory sink.
    pub fn start(setup: NodeSetup) -> TestNode {
        crate::sandbox::confine();
        let _ = env_logger::builder().is_test(true).try_init();
        let runtime = tokio::runtime::Builder::new_multi_thread()
            .worker_threads(2)
            .enable_all()
            .build()
            .expect("tokio runtime");
        let sink = MemorySink::default();
        let (stop, stopped) = oneshot::channel::<()>();
        let domain_id = setup.node.domain_id.expect("tests pin the domain");
        let boxed: Box<dyn MessageSink> = Box::new(sink.clone());
        let task = runtime.spawn(run_node(setup, Some(boxed), async {
            let _ = stopped.await;
        }));
        TestNode {
            runtime,
            stop: Some(stop),
            task: Some(task),
            sink,
            domain_id,
        }
    }

    /// Panics with the node's error if it has stopped by itself.
    pub fn assert_running(&mut self) {
        if self.task.as_ref().is_some_and(|t| t.is_finished()) {
            let task = self.task.take().expect("task");
            let result = self
                .runtime
                .block_on(task)
                .expect("the node task did not panic");
            panic!("the node stopped by itself: {result:?}");
        }
    }

    /// Stops the node (as SIGINT would) and returns its report.
    pub fn stop(mut self) -> RunReport {
        let _ = self.stop.take().expect("not stopped").send(());
        let task = self.task.take().expect("not stopped");
        self.runtime
            .block_on(async { tokio::time::timeout(Duration::from_secs(60), task).await })
            .expect("the node stops within 60 s of the shutdown signal")
            .expect("the node task did not panic")
            .expect("the node ran without error")
    }
}

/// An independent ROS 2 participant on the node's domain.
pub struct Peer {
    pub node: Node,
}

impl Peer {
    /// A peer node `name` on `domain_id` (loopback), with its spinner running on `runtime`.
    pub fn new(runtime: &tokio::runtime::Runtime, domain_id: u16, name: &str) -> Peer {
        Peer::with_options(
            runtime,
            domain_id,
            name,
            NodeOptions::new().enable_rosout(false),
        )
    }

    /// A peer that also reads `/rosout` (see [`Peer::rosout`]).
    pub fn reading_rosout(runtime: &tokio::runtime::Runtime, domain_id: u16, name: &str) -> Peer {
        Peer::with_options(
            runtime,
            domain_id,
            name,
            NodeOptions::new().enable_rosout(false).read_rosout(true),
        )
    }

    fn with_options(
        runtime: &tokio::runtime::Runtime,
        domain_id: u16,
        name: &str,
        options: NodeOptions,
    ) -> Peer {
        crate::sandbox::confine();
        let context = loopback_context(domain_id).expect("loopback context");
        let mut node = context
            .new_node(NodeName::new("/", name).expect("node name"), options)
            .expect("peer node");
        let spinner = node.spinner().expect("spinner");
        runtime.spawn(async move {
            let _ = spinner.spin().await;
        });
        Peer { node }
    }

    /// The `/rosout` subscription of a peer made with [`Peer::reading_rosout`].
    pub fn rosout(&self) -> &Subscription<ros2_client::Log> {
        self.node.rosout_subscription().expect("peer reads /rosout")
    }

    /// Subscribes to `topic` (relative to the root namespace unless it starts with `/`) with
    /// a reliable, keep-last `depth` QoS.
    pub fn subscribe<T: RosInterface + DeserializeOwned>(
        &mut self,
        topic: &str,
        depth: usize,
    ) -> Subscription<T> {
        let qos = ros2_client::QosProfile::subscription_default()
            .reliability(ros2_client::qos::Reliability::Reliable {
                when_full: ros2_client::qos::WhenFull::DEFAULT,
            })
            .history(ros2_client::qos::History::KeepLast { depth });
        self.subscribe_with(topic, qos)
    }

    /// Subscribes to `topic` with a best-effort, keep-last 10 QoS (as rclcpp's `ClockQoS` or
    /// the sensor-data profile).
    pub fn subscribe_best_effort<T: RosInterface + DeserializeOwned>(
        &mut self,
        topic: &str,
    ) -> Subscription<T> {
        let qos = ros2_client::QosProfile::subscription_default()
            .history(ros2_client::qos::History::KeepLast { depth: 10 });
        self.subscribe_with(topic, qos)
    }

    /// Subscribes to `topic` with `qos`.
    pub fn subscribe_with<T: RosInterface + DeserializeOwned>(
        &mut self,
        topic: &str,
        qos: ros2_client::QosProfile,
    ) -> Subscription<T> {
        let name = Name::parse(topic).expect("topic name");
        let topic = self
            .node
            .create_topic(&name, T::TYPE.message_type_name(), &qos)
            .expect("topic");
        self.node
            .create_subscription::<T>(&topic, Some(qos))
            .expect("subscription")
    }

    /// A client of the node's service `name` with the given mapping.
    pub fn client<S: RosService>(
        &mut self,
        name: &str,
        mapping: ServiceMapping,
    ) -> ros2_client::Client<S::Request, S::Response> {
        let qos = sh_cardio::ros::qos::service();
        self.node
            .create_client::<S::Request, S::Response>(
                mapping,
                &Name::parse(name).expect("service name"),
                &S::service_type_name(),
                qos.clone(),
                qos,
            )
            .expect("client")
    }
}

/// Runs `future` on `runtime`, failing the test after `timeout` with `what`.
pub fn within<T>(
    runtime: &tokio::runtime::Runtime,
    timeout: Duration,
    what: &str,
    future: impl Future<Output = T>,
) -> T {
    runtime
        .block_on(async { tokio::time::timeout(timeout, future).await })
        .unwrap_or_else(|_| panic!("timed out after {timeout:?} waiting for {what}"))
}

/// Waits for the first message on `subscription` (discovery and matching included).
pub fn first_message<T: 'static + DeserializeOwned>(
    runtime: &tokio::runtime::Runtime,
    subscription: &Subscription<T>,
    what: &str,
) -> T {
    within(runtime, MATCH_TIMEOUT, what, async {
        subscription.async_take().await.expect("readable").0
    })
}

/// Every message arriving on `subscription` during `duration`, with its arrival instant.
pub fn collect_for<T: 'static + DeserializeOwned>(
    runtime: &tokio::runtime::Runtime,
    subscription: &Subscription<T>,
    duration: Duration,
) -> Vec<(T, Instant)> {
    runtime.block_on(async {
        let deadline = tokio::time::Instant::now() + duration;
        let mut received = Vec::new();
        while let Ok(result) = tokio::time::timeout_at(deadline, subscription.async_take()).await {
            let (message, _) = result.expect("readable");
            received.push((message, Instant::now()));
        }
        received
    })
}

/// Calls a service once the server is matched.
pub fn call<Req, Resp>(
    runtime: &tokio::runtime::Runtime,
    peer: &Peer,
    client: &ros2_client::Client<Req, Resp>,
    request: Req,
) -> Resp
where
    Req: ros2_client::Message + Clone + 'static,
    Resp: ros2_client::Message + 'static,
{
    within(runtime, MATCH_TIMEOUT, "the service to be matched", async {
        // ros2-client's wait looks at the match state when it starts and then only when a
        // discovery event reaches it, through a queue of 8 that drops what does not fit: on a
        // loaded machine the one event that matters can be dropped, and the wait never ends.
        // A fresh wait starts from the match state, so wait in rounds.
        while tokio::time::timeout(SERVICE_WAIT_ROUND, client.wait_for_service(&peer.node))
            .await
            .is_err()
        {}
    });
    within(runtime, CALL_TIMEOUT, "the service reply", async {
        client
            .async_call_service(request)
            .await
            .expect("service call")
    })
}

/// Waits until `predicate` holds for a message on `subscription`, returning it.
pub fn wait_for<T: 'static + DeserializeOwned>(
    runtime: &tokio::runtime::Runtime,
    subscription: &Subscription<T>,
    timeout: Duration,
    what: &str,
    predicate: impl Fn(&T) -> bool,
) -> T {
    within(runtime, timeout, what, async {
        loop {
            let (message, _) = subscription.async_take().await.expect("readable");
            if predicate(&message) {
                return message;
            }
        }
    })
}

/// Takes messages from `subscription` until `done` holds for all taken so far, failing the
/// test after [`DATA_TIMEOUT`] with `what`.
pub fn collect_until<T: 'static + DeserializeOwned>(
    runtime: &tokio::runtime::Runtime,
    subscription: &Subscription<T>,
    what: &str,
    done: impl Fn(&[T]) -> bool,
) -> Vec<T> {
    let mut received = Vec::new();
    within(runtime, DATA_TIMEOUT, what, async {
        while !done(&received) {
            let (message, _) = subscription.async_take().await.expect("readable");
            received.push(message);
        }
    });
    received
}

/// The next `n` messages on `subscription` (discovery and matching included).
pub fn collect_n<T: 'static + DeserializeOwned>(
    runtime: &tokio::runtime::Runtime,
    subscription: &Subscription<T>,
    n: usize,
    what: &str,
) -> Vec<T> {
    collect_until(runtime, subscription, what, |got| got.len() >= n)
}

/// A ROS time stamp in ns.
pub fn stamp_ns(stamp: &Time) -> i64 {
    stamp.to_nanos()
}

/// The model's default integration step h, ns: the node maps wall time to whole steps.
pub const STEP_NS: i64 = 1_000_000;
/// How far the wall clock a test reads (`SystemTime`) and the monotonic clock the node paces
/// with may come apart during a test. The node reads both together at start; NTP slews them
/// alike, so only a step of the wall clock would move them apart.
pub const CLOCKS_TOLERANCE_NS: i64 = 3_000_000;

/// The wall clock, ns since the Unix epoch (ROS time at `time_scale` 1).
pub fn wall_now_ns() -> i64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .expect("after 1970")
        .as_nanos() as i64
}

/// The ROS time of t = 0 of the run a message stamped `stamp` at simulated `sim_time_s`
/// belongs to, ns: the node stamps `origin + round(t × 10⁹)`, so this changes exactly when a
/// `reset` or `preset` starts a new run.
pub fn run_origin_ns(stamp: &Time, sim_time_s: f64) -> i64 {
    stamp_ns(stamp) - (sim_time_s * 1e9).round() as i64
}

/// What the node published through its sink, in order, of the kind `pick` selects
/// (e.g. `|m| match m { Outgoing::BloodPressure(b) => Some(b.clone()), _ => None }`).
pub fn published<T>(sink: &MemorySink, pick: impl Fn(&Outgoing) -> Option<T>) -> Vec<T> {
    sink.snapshot()
        .messages
        .iter()
        .filter_map(|m| pick(&m.payload))
        .collect()
}

/// Asserts that `received` is the run of `published` that starts at `received[0]`, in order,
/// each message equal, with at most `allowed_missing` of that run missing (the publications
/// DDS refused, which the node counts). Returns how many were missing.
pub fn assert_in_order_with_at_most<T: PartialEq + std::fmt::Debug>(
    received: &[T],
    published: &[T],
    allowed_missing: u64,
    what: &str,
) -> u64 {
    let first = received
        .first()
        .unwrap_or_else(|| panic!("{what}: none received"));
    let mut at = published
        .iter()
        .position(|p| p == first)
        .unwrap_or_else(|| panic!("{what}: the first received was never published: {first:?}"));
    let mut missing = 0u64;
    for (i, message) in received.iter().enumerate() {
        let found = published[at..]
            .iter()
            .position(|p| p == message)
            .unwrap_or_else(|| {
                panic!(
                    "{what}: received message {i} is not published after message {}: {message:?}",
                    i.saturating_sub(1)
                )
            });
        missing += found as u64;
        at += found + 1;
    }
    assert!(
        missing <= allowed_missing,
        "{what}: {missing} published messages did not arrive between the first and the last \
         received, but DDS refused only {allowed_missing} publications"
    );
    missing
}
