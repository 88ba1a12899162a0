"""A real ROS 2 peer for the sh_cardio node: rclpy on Fast DDS (ROS 2 Kilted from PyPI).

Where tests/interop/cyclone_peer.py speaks DDS by hand, this peer is what a ROS user runs: rclpy
with rmw_fastrtps_cpp and the sh_cardio_msgs package built by colcon from msg/ (see
scripts/setup-ros2-env.sh). The node must use its default service mapping (`fastdds`).

    source DIR/ws/install/setup.bash
    RMW_IMPLEMENTATION=rmw_fastrtps_cpp ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST \\
        DIR/venv/bin/python tests/interop/rclpy_peer.py [--namespace NS] MODE [options]

Each mode prints ONE JSON object on stdout: the data, faithfully reported. The assertions live
in the Rust test (tests/node_rclpy.rs). The exit status is 0 unless the peer itself broke (a
missing reply or sample is data, reported as such). Modes:

  graph       the node, its topics with their types and publishers' QoS, its services
  topics      every topic with rclpy's default QoS, a transient-local late joiner on status,
              a best-effort reader on blood_pressure, /clock and /rosout
  services    every service with good values and every refusal, and what heartbeat and status
              show after each; stamp - wall time before and after 20 resets
  parameters  AsyncParameterClient list/get/describe/get_types/set/set_atomically, refusals,
              /parameter_events; stamp - wall time before and after time_scale changes
  simtime     a use_sim_time node following /clock (the node should run at time_scale 10)
  beats       every heartbeat for N s (the node should run at time_scale 100)
  latency     blood_pressure for N s: receive time - header.stamp (and - source timestamp)
  ecg         every ecg block until they span N s of simulated time (the node should run at
              time_scale 10): headers, samples and R peaks, floats exact

Every wait is for a condition (a count, a status showing a change) with a generous deadline,
so that a loaded machine makes the peer slower, never its report different; what a machine
achieves in wall time is what the benches print (cargo bench --bench node_timing).

Times: "wall" is this host's system clock (ns since the epoch), the clock the node maps its
stamps onto at time_scale 1. `received_timestamp` and `source_timestamp` are the ones rmw hands
to a subscription callback that takes message info (Fast DDS's reception and source times).
"""

import argparse
import json
import math
import os
import sys
import threading
import time

import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from rclpy.qos import (
    DurabilityPolicy,
    HistoryPolicy,
    QoSProfile,
    ReliabilityPolicy,
    qos_profile_parameter_events,
    qos_profile_sensor_data,
)

from rcl_interfaces.msg import Log, ParameterEvent, ParameterType, ParameterValue
from rcl_interfaces.msg import Parameter as ParameterMsg
from rosgraph_msgs.msg import Clock
from sh_cardio_msgs.msg import BloodPressure, Ecg, Heartbeat, NeuralActivity, SimulationStatus
from sh_cardio_msgs.srv import Reset, SetDelays, SetNoise, StartRecording, StopRecording

# Longest wait for discovery of the node, its topics and services (seconds when idle; only a
# defect makes it expire, however loaded the machine).
DISCOVERY_TIMEOUT_S = 120.0
# Longest wait for one service reply; a request without a reply is sent again every RESEND_S
# (the first may race the matching of the reply path).
CALL_TIMEOUT_S = 60.0
RESEND_S = 3.0
# Longest wait for a change to show in status or heartbeat, or for a count of messages.
OBSERVE_TIMEOUT_S = 120.0
# The node's integration step h, ns: its stamps are t = 0 of the run plus whole steps.
STEP_NS = 1_000_000

# rclpy's default subscription QoS: keep-last 10, reliable, volatile.
DEFAULT_QOS = QoSProfile(depth=10)
# The status topic's own QoS, for a late joiner: keep-last 1, reliable, transient-local.
LATE_JOINER_QOS = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
# rclpy's TimeSource subscribes /clock like this (rclcpp's ClockQoS): best effort, keep-last 1.
CLOCK_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT)
# /rosout as rcl offers it: reliable, transient-local, keep-last 1000.
ROSOUT_QOS = QoSProfile(depth=1000, durability=DurabilityPolicy.TRANSIENT_LOCAL)

PARAMETER_SERVICES = (
    "describe_parameters",
    "get_parameter_types",
    "get_parameters",
    "list_parameters",
    "set_parameters",
    "set_parameters_atomically",
)
NODE_SERVICES = ("set_delays", "set_noise", "reset", "start_recording", "stop_recording")
DATA_TOPICS = ("blood_pressure", "neural_activity", "heartbeat", "status")


# ---------------------------------------------------------------------------------------------
# Helpers


def wall_ns():
    return time.time_ns()


def stamp_ns(stamp):
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def run_origin_ns(msg):
    """ROS time of t = 0 of the run a stamped message with `sim_time_s` belongs to, ns: the node
    stamps t = 0 + round(t * 1e9), so this changes exactly when a reset or preset restarts."""
    return stamp_ns(msg.header.stamp) - round(msg.sim_time_s * 1e9)


def plain_run_origin_ns(status):
    """`run_origin_ns` of a status as `to_plain` gives it (None for None)."""
    if not status:
        return None
    return status["header"]["stamp"]["ns"] - round(status["sim_time_s"] * 1e9)


def to_plain(value):
    """A ROS message (any type) as JSON-ready data; builtin_interfaces/Time as {sec, nanosec, ns}."""
    if hasattr(value, "get_fields_and_field_types"):
        out = {name: to_plain(getattr(value, name)) for name in value.get_fields_and_field_types()}
        if set(out) == {"sec", "nanosec"}:
            out["ns"] = stamp_ns(value)
        return out
    if isinstance(value, float):
        return value if math.isfinite(value) else repr(value)
    if isinstance(value, (list, tuple)) or type(value).__name__ == "array" or hasattr(value, "tolist"):
        return [to_plain(v) for v in (value.tolist() if hasattr(value, "tolist") else value)]
    if isinstance(value, bytes):
        return list(value)
    return value


def json_safe(value):
    """`value` with every non-finite float written as a string ("nan", "inf"): strict JSON."""
    if isinstance(value, float) and not math.isfinite(value):
        return repr(value)
    if isinstance(value, dict):
        return {k: json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_safe(v) for v in value]
    return value


def quantile(values, q):
    """The q-quantile by rank (nearest rank), None when empty."""
    if not values:
        return None
    ordered = sorted(values)
    rank = max(1, min(len(ordered), math.ceil(q * len(ordered))))
    return ordered[rank - 1]


def summary(values):
    """count, min, p50, p99, max of a list of numbers."""
    return {
        "count": len(values),
        "min": min(values) if values else None,
        "p50": quantile(values, 0.5),
        "p99": quantile(values, 0.99),
        "max": max(values) if values else None,
    }


def qos_plain(qos):
    if qos is None:
        return None
    return {
        "reliability": qos.reliability.name,
        "durability": qos.durability.name,
        "history": qos.history.name,
        "depth": qos.depth,
    }


def wait_until(predicate, timeout_s, poll_s=0.02):
    """Polls `predicate` until it is true or `timeout_s` passed; returns its last value."""
    deadline = time.monotonic() + timeout_s
    while True:
        value = predicate()
        if value or time.monotonic() >= deadline:
            return value
        time.sleep(poll_s)


def parameter_value_plain(value):
    """rcl_interfaces/ParameterValue as {type, value}."""
    kinds = {
        ParameterType.PARAMETER_NOT_SET: None,
        ParameterType.PARAMETER_BOOL: "bool_value",
        ParameterType.PARAMETER_INTEGER: "integer_value",
        ParameterType.PARAMETER_DOUBLE: "double_value",
        ParameterType.PARAMETER_STRING: "string_value",
        ParameterType.PARAMETER_BYTE_ARRAY: "byte_array_value",
        ParameterType.PARAMETER_BOOL_ARRAY: "bool_array_value",
        ParameterType.PARAMETER_INTEGER_ARRAY: "integer_array_value",
        ParameterType.PARAMETER_DOUBLE_ARRAY: "double_array_value",
        ParameterType.PARAMETER_STRING_ARRAY: "string_array_value",
    }
    field = kinds.get(value.type)
    return {"type": value.type, "value": to_plain(getattr(value, field)) if field else None}


class Recorder:
    """A subscription that keeps every sample with its arrival: `wall_ns` taken first thing in
    the callback, and rmw's `received_ns` / `source_ns` from the message info."""

    def __init__(self, peer, msg_type, topic, qos, keep=True):
        self.samples = []  # (msg, wall_ns, received_ns, source_ns)
        self.lock = threading.Lock()
        self.keep = keep
        self.count = 0
        self.created_ns = wall_ns()
        self.subscription = peer.node.create_subscription(msg_type, topic, self._on_message, qos)

    def _on_message(self, msg, info):
        now = wall_ns()
        with self.lock:
            self.count += 1
            if self.keep:
                self.samples.append((msg, now, info.get("received_timestamp"), info.get("source_timestamp")))

    def snapshot(self):
        with self.lock:
            return list(self.samples)

    def since(self, t_ns):
        """Samples that arrived at or after wall time `t_ns`."""
        return [s for s in self.snapshot() if s[1] >= t_ns]

    def latest(self):
        with self.lock:
            return self.samples[-1] if self.samples else None

    def matched(self):
        return self.subscription.get_publisher_count() > 0


class Peer:
    """One rclpy node, spun by an executor on a background thread; the mode's code runs on the
    main thread and waits on futures and recorded samples."""

    def __init__(self, args, name, use_sim_time=False):
        rclpy.init()
        overrides = [Parameter("use_sim_time", Parameter.Type.BOOL, True)] if use_sim_time else []
        self.node = Node(name, parameter_overrides=overrides)
        self.namespace = args.namespace.strip("/")
        self.target = args.node_name
        self.executor = SingleThreadedExecutor()
        self.executor.add_node(self.node)
        self.thread = threading.Thread(target=self._spin, daemon=True)
        self.thread.start()

    def _spin(self):
        try:
            self.executor.spin()
        except Exception:  # shutdown while spinning
            pass

    def name(self, relative):
        """The node's name for `relative` (`/NS/relative`)."""
        return f"/{self.namespace}/{relative}" if self.namespace else f"/{relative}"

    def node_fqn(self):
        return self.name(self.target)

    def close(self):
        """Stops the spinning thread and waits for it before the node and the context go:
        destroying them under a thread still inside rcl's wait aborts the process."""
        self.executor.shutdown(timeout_sec=5.0)
        self.thread.join(timeout=5.0)
        self.node.destroy_node()
        rclpy.try_shutdown()

    def wait_future(self, future, timeout_s):
        done = threading.Event()
        future.add_done_callback(lambda _f: done.set())
        done.wait(timeout_s)
        return future.result() if future.done() else None

    def client(self, srv_type, relative):
        return self.node.create_client(srv_type, self.name(relative))

    def call(self, client, request, timeout_s=CALL_TIMEOUT_S):
        """Calls the service; sends again every RESEND_S without a reply. Returns
        {reply, attempts, seconds} or {error, attempts}."""
        started = time.monotonic()
        deadline = started + timeout_s
        if not client.wait_for_service(timeout_sec=timeout_s):
            return {"error": f"service {client.srv_name} not available", "attempts": 0}
        attempts = 0
        while time.monotonic() < deadline:
            attempts += 1
            future = client.call_async(request)
            reply = self.wait_future(future, min(RESEND_S, max(0.0, deadline - time.monotonic())))
            if reply is not None:
                return {"reply": to_plain(reply), "attempts": attempts, "seconds": time.monotonic() - started}
            client.remove_pending_request(future)
        return {"error": f"no reply from {client.srv_name}", "attempts": attempts}


def rosout_records(recorder, node_name):
    """The /rosout records whose logger is the node (name or namespaced name)."""
    out = []
    for msg, wall, _received, _source in recorder.snapshot():
        if msg.name == node_name or msg.name.endswith("." + node_name) or node_name in msg.name:
            out.append({"level": msg.level, "name": msg.name, "msg": msg.msg, "stamp_ns": stamp_ns(msg.stamp), "wall_ns": wall})
    return out


def stamp_offsets_ms(samples):
    """header.stamp - arrival (rmw reception time, else callback wall time), ms."""
    return [(stamp_ns(m.header.stamp) - (rcv or wall)) / 1e6 for m, wall, rcv, _src in samples]


def offset_window(recorder, seconds):
    """Median stamp - arrival over the next `seconds` of samples on `recorder`, ms."""
    start = wall_ns()
    time.sleep(seconds)
    window = [s for s in recorder.snapshot() if s[1] >= start]
    offsets = stamp_offsets_ms(window)
    return {"median_ms": quantile(offsets, 0.5), "samples": len(offsets)}


# ---------------------------------------------------------------------------------------------
# graph


def mode_graph(peer, args):
    node = peer.node
    fqn_ns = "/" + peer.namespace if peer.namespace else "/"
    wanted_services = {peer.name(s) for s in NODE_SERVICES} | {
        f"{peer.node_fqn()}/{s}" for s in PARAMETER_SERVICES
    }
    # /rosout, /parameter_events and /clock (the node's spinner reads it for use_sim_time) too:
    # the test checks their types.
    wanted_topics = {peer.name(t) for t in DATA_TOPICS} | {"/rosout", "/parameter_events", "/clock"}
    started = time.monotonic()

    def complete():
        if (peer.target, fqn_ns) not in node.get_node_names_and_namespaces():
            return False
        services = {n for n, _ in node.get_service_names_and_types()}
        topics = {n for n, _ in node.get_topic_names_and_types()}
        return wanted_services <= services and wanted_topics <= topics

    found = wait_until(complete, args.timeout_s, poll_s=0.1)
    discovered_s = time.monotonic() - started
    time.sleep(args.settle_s)  # endpoints that arrive a little later (/clock, /rosout)

    own = node.get_name()
    topics = {n: list(t) for n, t in node.get_topic_names_and_types()}
    services = {n: list(t) for n, t in node.get_service_names_and_types() if not n.startswith(f"/{own}/")}
    def endpoints(infos):
        return [
            {
                "node_name": i.node_name,
                "node_namespace": i.node_namespace,
                "topic_type": i.topic_type,
                "qos": qos_plain(i.qos_profile),
            }
            for i in infos
            if i.node_name != own
        ]

    # Every endpoint of every topic, with its node, type and offered / requested QoS (the depth
    # is not carried by discovery: 0 / UNKNOWN history).
    publishers = {topic: endpoints(node.get_publishers_info_by_topic(topic)) for topic in topics}
    subscribers = {topic: endpoints(node.get_subscriptions_info_by_topic(topic)) for topic in topics}
    by_node = {}
    if found:
        by_node = {
            "publishers": {n: list(t) for n, t in node.get_publisher_names_and_types_by_node(peer.target, fqn_ns)},
            "subscribers": {n: list(t) for n, t in node.get_subscriber_names_and_types_by_node(peer.target, fqn_ns)},
            "services": {n: list(t) for n, t in node.get_service_names_and_types_by_node(peer.target, fqn_ns)},
        }
    return {
        "complete": bool(found),
        "discovered_s": discovered_s,
        "nodes": [{"name": n, "namespace": ns} for n, ns in node.get_node_names_and_namespaces() if n != own],
        "topics": topics,
        "services": services,
        "publishers": publishers,
        "subscribers": subscribers,
        "by_node": by_node,
        "clock_types": topics.get("/clock", []),
    }


# ---------------------------------------------------------------------------------------------
# topics


def data_summary(recorder, fields):
    samples = recorder.snapshot()
    stamps = [stamp_ns(m.header.stamp) for m, *_ in samples]
    offsets = stamp_offsets_ms(samples)
    tenth = max(1, len(offsets) // 10)
    out = {
        "count": len(samples),
        "stamps_increasing": all(b > a for a, b in zip(stamps, stamps[1:])),
        "first": to_plain(samples[0][0]) if samples else None,
        "last": to_plain(samples[-1][0]) if samples else None,
        "fields": {f: summary([getattr(m, f) for m, *_ in samples]) for f in fields},
        "stamp_minus_receive_ms": summary(offsets),
        "stamp_minus_receive_ms_first_tenth_median": quantile(offsets[:tenth], 0.5),
        "stamp_minus_receive_ms_last_tenth_median": quantile(offsets[-tenth:], 0.5),
        "received_timestamp_present": bool(samples) and all(s[2] for s in samples),
    }
    if samples and hasattr(samples[0][0], "sim_time_s"):
        sims = [m.sim_time_s for m, *_ in samples]
        out["sim_time_increasing"] = all(b > a for a, b in zip(sims, sims[1:]))
    return out


def late_join_status(peer, status, attempts):
    """A transient-local, depth-1 reader of `status` created while the node runs: does it get
    a sample published before it existed?

    Each attempt starts just after the default reader `status` received a sample, so the next
    one is a publish period (1 s) away, and creates the late joiner then. Its history is the
    sample just received; but should discovery take longer than the period (a starved
    machine), the node's next status replaces that sample in its depth-1 history before it is
    sent, and the late joiner's first sample is the new one: right for transient-local, and no
    proof of it. Such an attempt is counted, its reader destroyed, and the next attempt made.
    A volatile writer never matches this reader (it offers less durability than requested),
    so the test's `count >= 1` fails for it. (A volatile reader is no control: RustDDS's
    transient-local writers offer their history to every reliable reader that matches, volatile
    or not, and Fast DDS's volatile reader takes it; DDS allows that.)
    Returns the last attempt's report with the number of attempts made."""
    report = {}
    for attempt in range(1, attempts + 1):
        seen = status.count
        wait_until(lambda: status.count > seen, OBSERVE_TIMEOUT_S)
        early_before = [stamp_ns(m.header.stamp) for m, *_ in status.snapshot()]
        late = Recorder(peer, SimulationStatus, peer.name("status"), LATE_JOINER_QOS)
        matched = wait_until(late.matched, DISCOVERY_TIMEOUT_S)
        matched_ns = wall_ns() if matched else None
        wait_until(lambda: late.count > 0, OBSERVE_TIMEOUT_S)
        late_samples = late.snapshot()
        early_all = [stamp_ns(m.header.stamp) for m, *_ in status.snapshot()]
        late_first = late_samples[0] if late_samples else None
        report = {
            "attempts": attempt,
            "created_ns": late.created_ns,
            "matched_ns": matched_ns,
            "count": len(late_samples),
            "first": to_plain(late_first[0]) if late_first else None,
            "first_received_ns": late_first[1] if late_first else None,
            "first_stamp_ns": stamp_ns(late_first[0].header.stamp) if late_first else None,
            # the default reader's last stamp before the late joiner was created
            "early_reader_last_stamp_before_creation_ns": early_before[-1] if early_before else None,
            "first_stamp_seen_by_early_reader": bool(late_first) and stamp_ns(late_first[0].header.stamp) in early_all,
            "first_is_history": False,
        }
        if late_first:
            first_stamp = report["first_stamp_ns"]
            # No later than a sample the default reader had before this reader existed.
            report["first_is_history"] = bool(early_before) and first_stamp <= early_before[-1]
            # Published before this reader matched. (Stamps are wall time within milliseconds
            # at time_scale 1; the match time is taken after it.)
            report["first_stamp_before_match"] = matched_ns is not None and first_stamp < matched_ns
            report["first_after_creation_s"] = (late_first[1] - late.created_ns) / 1e9
        if report["first_is_history"]:
            return report
        peer.node.destroy_subscription(late.subscription)
    return report


def mode_topics(peer, args):
    rosout = Recorder(peer, Log, "/rosout", ROSOUT_QOS)
    bp = Recorder(peer, BloodPressure, peer.name("blood_pressure"), DEFAULT_QOS)
    bp_best_effort = Recorder(peer, BloodPressure, peer.name("blood_pressure"), qos_profile_sensor_data)
    na = Recorder(peer, NeuralActivity, peer.name("neural_activity"), DEFAULT_QOS)
    hb = Recorder(peer, Heartbeat, peer.name("heartbeat"), DEFAULT_QOS)
    status = Recorder(peer, SimulationStatus, peer.name("status"), DEFAULT_QOS)
    clock = Recorder(peer, Clock, "/clock", CLOCK_QOS)

    first_bp = wait_until(lambda: bp.count > 0, DISCOVERY_TIMEOUT_S)
    listen_start = wall_ns()
    # The late joiner: created after the node and the other readers have run a while.
    time.sleep(args.late_join_after_s)
    late_report = late_join_status(peer, status, args.late_join_attempts)
    remaining = args.seconds - (wall_ns() - listen_start) / 1e9
    if remaining > 0:
        time.sleep(remaining)
    # On until every stream delivered what the test counts.
    wait_until(
        lambda: min(bp.count, bp_best_effort.count, na.count, clock.count) >= args.min_samples
        and hb.count >= args.min_beats
        and status.count >= args.min_statuses,
        OBSERVE_TIMEOUT_S,
    )

    clock_samples = clock.snapshot()
    clock_ns = [stamp_ns(m.clock) for m, *_ in clock_samples]
    return {
        "listen_s": (wall_ns() - listen_start) / 1e9,
        "first_blood_pressure": bool(first_bp),
        "blood_pressure": data_summary(bp, ["pressure_mmhg", "dp_dt_mmhg_per_s", "tau_v_s", "sim_time_s"]),
        "blood_pressure_best_effort": data_summary(bp_best_effort, ["pressure_mmhg", "sim_time_s"]),
        "neural_activity": data_summary(
            na,
            [
                "baroreceptor_activity",
                "sympathetic_activity",
                "parasympathetic_activity",
                "c_cna",
                "c_vna",
                "sinus_phase",
                "sim_time_s",
            ],
        ),
        "heartbeat": dict(
            data_summary(hb, ["rr_interval_s", "heart_rate_bpm", "systolic_mmhg", "diastolic_mmhg", "contractility_mmhg"]),
            beat_indices=[m.beat_index for m, *_ in hb.snapshot()],
            beats=[to_plain(m) for m, *_ in hb.snapshot()],
        ),
        "status": dict(data_summary(status, ["sim_time_s", "wall_time_s", "real_time_factor"]), all=[to_plain(m) for m, *_ in status.snapshot()]),
        "status_late_joiner": late_report,
        "clock": {
            "count": len(clock_samples),
            "increasing": all(b > a for a, b in zip(clock_ns, clock_ns[1:])),
            "first_ns": clock_ns[0] if clock_ns else None,
            "last_ns": clock_ns[-1] if clock_ns else None,
            "clock_minus_receive_ms": summary([(c - (rcv or w)) / 1e6 for c, (_m, w, rcv, _s) in zip(clock_ns, clock_samples)]),
        },
        "rosout": rosout_records(rosout, peer.target),
        "rosout_count_all": rosout.count,
    }


# ---------------------------------------------------------------------------------------------
# services


class Observer:
    """heartbeat, status and /rosout, recorded for the services and parameters modes."""

    def __init__(self, peer):
        self.peer = peer
        self.hb = Recorder(peer, Heartbeat, peer.name("heartbeat"), QoSProfile(depth=1000))
        self.status = Recorder(peer, SimulationStatus, peer.name("status"), LATE_JOINER_QOS)
        self.bp = Recorder(peer, BloodPressure, peer.name("blood_pressure"), DEFAULT_QOS)
        self.rosout = Recorder(peer, Log, "/rosout", ROSOUT_QOS)

    def ready(self):
        return wait_until(lambda: self.status.count > 0 and self.hb.count > 0 and self.bp.count > 0, DISCOVERY_TIMEOUT_S)

    def status_now(self):
        latest = self.status.latest()
        return to_plain(latest[0]) if latest else None

    def next_status(self, timeout_s=OBSERVE_TIMEOUT_S):
        """The first status that arrives after now (so it reflects everything done before)."""
        start = wall_ns()
        got = wait_until(lambda: self.status.since(start), timeout_s)
        return to_plain(got[0][0]) if got else None

    def status_where(self, predicate, timeout_s=OBSERVE_TIMEOUT_S):
        start = wall_ns()

        def find():
            for m, *_ in self.status.since(start):
                if predicate(m):
                    return m
            return None

        found = wait_until(find, timeout_s)
        return to_plain(found) if found else None

    def beats_since(self, t_ns):
        return [to_plain(m) for m, *_ in self.hb.since(t_ns)]

    def beat_where(self, t_ns, predicate, timeout_s=OBSERVE_TIMEOUT_S):
        def find():
            for m, *_ in self.hb.since(t_ns):
                if predicate(m):
                    return m
            return None

        found = wait_until(find, timeout_s)
        return to_plain(found) if found else None

    def beats_after(self, t_ns, n, timeout_s=OBSERVE_TIMEOUT_S):
        """At least `n` beats that arrived after `t_ns` (fewer when the wait runs out)."""
        wait_until(lambda: len(self.hb.since(t_ns)) >= n, timeout_s)
        return self.beats_since(t_ns)


def delay_state(status):
    keys = ("theta_cna_s", "theta_vna_s", "xi_cna_s", "xi_vna_s", "noise_mode", "seed", "respiration", "preset")
    return {k: status.get(k) for k in keys} if status else None


def refusal_block(peer, obs, client, requests):
    """Sends each refused request; then reports every reply, the distinct delay/noise states that
    status showed from the first request until two status periods after the last, and the beats
    that kept arriving meanwhile."""
    before = delay_state(obs.next_status())
    start = wall_ns()
    replies = []
    for label, request in requests:
        result = peer.call(client, request)
        result["label"] = label
        replies.append(result)
    # Two status samples after the last refusal: the node has had time to apply anything.
    obs.next_status()
    last = obs.next_status()
    after = delay_state(last)
    # Publishing went on: a sample simulated after that status arrives.
    went_on = last is not None and wait_until(
        lambda: any(m.sim_time_s > last["sim_time_s"] for m, *_ in obs.bp.since(start)), OBSERVE_TIMEOUT_S
    )
    states = []
    for m, *_ in obs.status.since(start):
        s = delay_state(to_plain(m))
        if s not in states:
            states.append(s)
    beats = obs.beats_since(start)
    return {
        "state_before": before,
        "state_after": after,
        "states_seen": states,
        "replies": replies,
        "beats_during": len(beats),
        "beat_theta_cna_s_seen": sorted({b["theta_cna_s"] for b in beats}),
        "bp_samples_during": len(obs.bp.since(start)),
        "bp_after_refusals": bool(went_on),
        "seconds": (wall_ns() - start) / 1e9,
    }


def set_delays_request(theta_cna_s, theta_vna_s):
    r = SetDelays.Request()
    r.theta_cna_s, r.theta_vna_s = float(theta_cna_s), float(theta_vna_s)
    return r


def set_noise_request(xi_cna_s, xi_vna_s, noise_mode="", reseed=False, seed=0):
    r = SetNoise.Request()
    r.xi_cna_s, r.xi_vna_s, r.noise_mode, r.reseed, r.seed = float(xi_cna_s), float(xi_vna_s), noise_mode, reseed, seed
    return r


def reset_request(reseed=False, seed=0):
    r = Reset.Request()
    r.reseed, r.seed = reseed, seed
    return r


def noise_beats(beats, nominal_cna, nominal_vna):
    """For each beat: effective θ, ξ, θ - nominal (should equal ξ), and the nominal fields when
    the message has them."""
    out = []
    for b in beats:
        item = {
            "beat_index": b["beat_index"],
            "theta_cna_s": b["theta_cna_s"],
            "xi_cna_s": b["xi_cna_s"],
            "theta_vna_s": b["theta_vna_s"],
            "xi_vna_s": b["xi_vna_s"],
            "theta_cna_minus_nominal_s": b["theta_cna_s"] - b.get("theta_cna_nominal_s", nominal_cna),
            "theta_vna_minus_nominal_s": b["theta_vna_s"] - b.get("theta_vna_nominal_s", nominal_vna),
        }
        for k in ("theta_cna_nominal_s", "theta_vna_nominal_s"):
            if k in b:
                item[k] = b[k]
        out.append(item)
    return out


def restarts(peer, obs, reset_client, count):
    """`count` resets, one after the other: for each, the wall clock just before the request
    and just after the reply, and the t = 0 (on ROS time) of the first blood_pressure sample of
    the run it started (None if none arrived)."""
    latest = obs.bp.latest()
    previous = run_origin_ns(latest[0]) if latest else None
    out = []
    for _ in range(count):
        sent = wall_ns()
        call = peer.call(reset_client, reset_request(False, 0))
        replied = wall_ns()

        def new_run():
            for m, *_ in obs.bp.since(sent):
                if run_origin_ns(m) != previous:
                    return m
            return None

        first = wait_until(new_run, OBSERVE_TIMEOUT_S)
        origin = run_origin_ns(first) if first else None
        out.append({"call": call, "sent_ns": sent, "replied_ns": replied, "origin_ns": origin})
        previous = origin if origin is not None else previous
        time.sleep(0.053)  # not a multiple of the 10 ms tick: resets land at varying points
    return out


def mode_services(peer, args):
    obs = Observer(peer)
    clients = {
        "set_delays": peer.client(SetDelays, "set_delays"),
        "set_noise": peer.client(SetNoise, "set_noise"),
        "reset": peer.client(Reset, "reset"),
        "start_recording": peer.client(StartRecording, "start_recording"),
        "stop_recording": peer.client(StopRecording, "stop_recording"),
    }
    out = {"ready": bool(obs.ready()), "initial_status": obs.next_status()}
    out["stamp_minus_receive_initial_ms"] = offset_window(obs.bp, 1.0)

    # set_delays, accepted
    t = wall_ns()
    call = peer.call(clients["set_delays"], set_delays_request(2.5, 1.5))
    out["set_delays"] = {
        "call": call,
        "status_after": obs.status_where(lambda m: m.theta_cna_s == 2.5 and m.theta_vna_s == 1.5),
        "first_beat_with_new_delays": obs.beat_where(t, lambda m: m.theta_cna_s == 2.5 and m.theta_vna_s == 1.5),
    }

    # set_delays, refused: nothing changes, publishing goes on
    inf = float("inf")
    out["set_delays_refused"] = refusal_block(
        peer,
        obs,
        clients["set_delays"],
        [
            ("theta_cna_s=-1", set_delays_request(-1.0, 1.5)),
            ("theta_vna_s=-1", set_delays_request(2.5, -1.0)),
            ("theta_cna_s=NaN", set_delays_request(float("nan"), 1.5)),
            ("theta_cna_s=+inf", set_delays_request(inf, 1.5)),
            ("theta_vna_s=-inf", set_delays_request(2.5, -inf)),
            ("theta_cna_s=31", set_delays_request(31.0, 1.5)),
        ],
    )

    # set_noise, accepted (per-beat, reseeded): status shows it, beats carry ξ
    t = wall_ns()
    call = peer.call(clients["set_noise"], set_noise_request(0.5, 0.25, "per-beat", True, 42))
    status = obs.status_where(lambda m: m.xi_cna_s == 0.5 and m.xi_vna_s == 0.25 and m.seed == 42)
    beats = obs.beats_after(t, args.noise_beats)
    out["set_noise"] = {
        "call": call,
        "status_after": status,
        # beats whose RR interval began after the change (the first may straddle it)
        "beats": noise_beats(beats[1:], 2.5, 1.5),
    }

    # set_noise, refused
    out["set_noise_refused"] = refusal_block(
        peer,
        obs,
        clients["set_noise"],
        [
            ("xi_cna_s=-1", set_noise_request(-1.0, 0.25)),
            ("xi_vna_s=-1", set_noise_request(0.5, -1.0)),
            ("xi_cna_s=NaN", set_noise_request(float("nan"), 0.25)),
            ("xi_cna_s=+inf", set_noise_request(inf, 0.25)),
            ("xi_vna_s=-inf", set_noise_request(0.5, -inf)),
            ("noise_mode=continuous", set_noise_request(0.5, 0.25, "continuous")),
            ("xi_cna_s=3>theta_cna_s=2.5", set_noise_request(3.0, 0.25)),
            ("xi_vna_s=2>theta_vna_s=1.5", set_noise_request(0.5, 2.0)),
        ],
    )
    # ξ̂ > θ through set_delays: a new delay below the noise half-width is refused too
    out["set_delays_below_noise_refused"] = refusal_block(
        peer, obs, clients["set_delays"], [("theta_cna_s=0.4<xi_cna_s=0.5", set_delays_request(0.4, 1.5))]
    )

    # per-step mode, then an empty mode keeps it
    call = peer.call(clients["set_noise"], set_noise_request(0.2, 0.2, "per-step"))
    status = obs.status_where(lambda m: m.noise_mode == "per-step" and m.xi_cna_s == 0.2)
    call_keep = peer.call(clients["set_noise"], set_noise_request(0.1, 0.1, ""))
    status_keep = obs.status_where(lambda m: m.xi_cna_s == 0.1)
    out["set_noise_per_step"] = {"call": call, "status_after": status, "keep_call": call_keep, "keep_status_after": status_keep}
    # back to no noise for what follows
    out["set_noise_off"] = peer.call(clients["set_noise"], set_noise_request(0.0, 0.0, "per-beat"))

    # reset: sim time and beat index restart; reseed sets the seed
    before = obs.next_status()
    t = wall_ns()
    call = peer.call(clients["reset"], reset_request(False, 0))
    out["reset"] = {
        "call": call,
        "status_before": before,
        # the first status of the new run (one of the old run may still be on its way)
        "status_after": obs.status_where(lambda m: before is not None and m.sim_time_s < before["sim_time_s"]),
        "first_beat_after": obs.beat_where(t, lambda m: True),
        "beat_indices_after": [b["beat_index"] for b in obs.beats_after(t, 3)][:10],
    }
    call = peer.call(clients["reset"], reset_request(True, 7))
    out["reset_reseed"] = {"call": call, "status_after": obs.status_where(lambda m: m.seed == 7)}

    # recording
    path = os.path.join(args.record_dir, "rclpy_run.mcap")
    rec = {"path": path}
    rec["stop_when_idle"] = peer.call(clients["stop_recording"], StopRecording.Request())
    start_req = StartRecording.Request()
    start_req.path = path
    rec["start"] = peer.call(clients["start_recording"], start_req)
    rec["status_recording"] = obs.status_where(lambda m: m.recording)
    rec["start_again"] = peer.call(clients["start_recording"], start_req)
    rec["status_recorded"] = obs.status_where(lambda m: m.recording and m.recorded_messages > 0)
    rec["stop"] = peer.call(clients["stop_recording"], StopRecording.Request())
    rec["status_after_stop"] = obs.status_where(lambda m: not m.recording)
    rec["file_size_bytes"] = os.path.getsize(path) if os.path.exists(path) else None
    bad = StartRecording.Request()
    bad.path = os.path.join(args.record_dir, "no_such_dir", "x.mcap")
    rec["start_unwritable"] = peer.call(clients["start_recording"], bad)
    rec["status_after_unwritable"] = obs.next_status()
    if rec["status_after_unwritable"] and rec["status_after_unwritable"].get("recording"):
        rec["cleanup_stop"] = peer.call(clients["stop_recording"], StopRecording.Request())
    out["recording"] = rec

    # 20 resets, each a re-anchor of sim time: where each new run's t = 0 lies on ROS time
    # against the request and the reply (the test checks it lies between them)
    out["resets"] = {"count": args.resets, "restarts": restarts(peer, obs, clients["reset"], args.resets)}
    out["final_status"] = obs.next_status()
    out["rosout"] = rosout_records(obs.rosout, peer.target)
    return out


# ---------------------------------------------------------------------------------------------
# parameters


def param(name, value):
    """rcl_interfaces/Parameter with the type that Python's `value` has (int stays integer)."""
    return Parameter(name, value=value).to_parameter_msg()


def results_plain(response):
    if response is None:
        return None
    if hasattr(response, "results"):
        return [{"successful": r.successful, "reason": r.reason} for r in response.results]
    return {"successful": response.result.successful, "reason": response.result.reason}


def descriptor_plain(d):
    return {
        "name": d.name,
        "type": d.type,
        "description": d.description,
        "additional_constraints": d.additional_constraints,
        "read_only": d.read_only,
        "dynamic_typing": d.dynamic_typing,
        "floating_point_range": [
            {"from_value": r.from_value, "to_value": r.to_value, "step": r.step} for r in d.floating_point_range
        ],
        "integer_range": [{"from_value": r.from_value, "to_value": r.to_value, "step": r.step} for r in d.integer_range],
    }


def mode_parameters(peer, args):
    obs = Observer(peer)
    events = Recorder(peer, ParameterEvent, "/parameter_events", qos_profile_parameter_events)
    client = AsyncParameterClient(peer.node, peer.node_fqn())
    # The node's service clients too, at the start: a reply is lost if the node has not yet
    # matched the client's reply reader (wait_for_service sees only the client's side).
    set_delays = peer.client(SetDelays, "set_delays")
    reset = peer.client(Reset, "reset")
    out = {"ready": bool(obs.ready()), "services_ready": client.wait_for_services(timeout_sec=DISCOVERY_TIMEOUT_S)}

    def wait(future):
        return peer.wait_future(future, CALL_TIMEOUT_S)

    def get(names):
        reply = wait(client.get_parameters(names))
        return {n: parameter_value_plain(v) for n, v in zip(names, reply.values)} if reply else None

    listed = wait(client.list_parameters())
    names = sorted(listed.result.names) if listed else []
    out["list"] = {"names": names, "prefixes": list(listed.result.prefixes) if listed else None}
    out["get"] = get(names)
    described = wait(client.describe_parameters(names))
    out["describe"] = [descriptor_plain(d) for d in described.descriptors] if described else None
    types = wait(client.get_parameter_types(names))
    out["get_types"] = dict(zip(names, list(types.types))) if types else None
    out["get_unknown"] = get(["no_such_parameter"])

    # set, accepted: the model follows (status), get reads it back, /parameter_events reports it
    t = wall_ns()
    out["set"] = results_plain(wait(client.set_parameters([param("theta_cna_s", 2.5)])))
    out["set_status_after"] = obs.status_where(lambda m: m.theta_cna_s == 2.5)
    out["set_beat_after"] = obs.beat_where(t, lambda m: m.theta_cna_s == 2.5)
    out["set_get_after"] = get(["theta_cna_s"])

    # refusals, one per request, then all at once
    refusals = [
        ("theta_cna_s=-1.0", [param("theta_cna_s", -1.0)]),
        ("theta_cna_s=NaN", [param("theta_cna_s", float("nan"))]),
        ("theta_cna_s=+inf", [param("theta_cna_s", float("inf"))]),
        ("theta_cna_s=3 (integer)", [param("theta_cna_s", 3)]),
        ("xi_cna_s=3.0>theta_cna_s", [param("xi_cna_s", 3.0)]),
        ("noise_mode=continuous", [param("noise_mode", "continuous")]),
        ("time_scale=2000.0", [param("time_scale", 2000.0)]),
        ("publish_rate_hz=0.0", [param("publish_rate_hz", 0.0)]),
        ("preset=nonsense", [param("preset", "nonsense")]),
        ("no_such_parameter=1.0", [param("no_such_parameter", 1.0)]),
    ]
    before = get(names)
    state_before = delay_state(obs.next_status())
    out["refused"] = []
    for label, params in refusals:
        out["refused"].append({"label": label, "results": results_plain(wait(client.set_parameters(params)))})
    obs.next_status()
    out["refused_state_before"] = state_before
    out["refused_state_after"] = delay_state(obs.next_status())
    after = get(names)
    out["refused_changed_values"] = {n: [before[n], after[n]] for n in names if before and after and before[n] != after[n]}

    # set_parameters_atomically: all or nothing
    out["atomic"] = results_plain(
        wait(client.set_parameters_atomically([param("theta_cna_s", 3.0), param("theta_vna_s", 2.0)]))
    )
    out["atomic_status_after"] = obs.status_where(lambda m: m.theta_cna_s == 3.0 and m.theta_vna_s == 2.0)
    out["atomic_get_after"] = get(["theta_cna_s", "theta_vna_s"])
    out["atomic_refused"] = results_plain(
        wait(client.set_parameters_atomically([param("theta_cna_s", 2.0), param("xi_cna_s", -1.0)]))
    )
    obs.next_status()
    out["atomic_refused_status_after"] = delay_state(obs.next_status())
    out["atomic_refused_get_after"] = get(["theta_cna_s", "xi_cna_s"])

    # two parameters in one (non-atomic) set_parameters request
    out["set_two"] = results_plain(wait(client.set_parameters([param("theta_cna_s", 2.8), param("theta_vna_s", 1.9)])))
    out["set_two_status_after"] = obs.status_where(lambda m: m.theta_cna_s == 2.8 and m.theta_vna_s == 1.9)
    obs.next_status()
    out["set_two_state_after"] = delay_state(obs.next_status())
    out["set_two_get_after"] = get(["theta_cna_s", "theta_vna_s"])

    # a service call is mirrored into the parameters
    out["service_set_delays"] = peer.call(set_delays, set_delays_request(2.2, 1.8))
    obs.status_where(lambda m: m.theta_cna_s == 2.2)
    out["service_mirrored_get"] = get(["theta_cna_s", "theta_vna_s"])

    # live publish_rate_hz: the node reports it, and samples go on arriving
    out["publish_rate_set"] = results_plain(wait(client.set_parameters([param("publish_rate_hz", 50.0)])))
    at_50 = obs.status_where(lambda m: m.publish_rate_hz == 50.0)
    out["publish_rate_status"] = at_50
    out["publish_rate_samples_after"] = bool(at_50) and bool(
        wait_until(lambda: any(m.sim_time_s > at_50["sim_time_s"] for m, *_ in obs.bp.snapshot()), OBSERVE_TIMEOUT_S)
    )
    out["publish_rate_restore"] = results_plain(wait(client.set_parameters([param("publish_rate_hz", 100.0)])))

    # time_scale set to its current value 1 again and again: no change, so the pacing must be
    # left alone (a reset after them shows where the mapping stands)
    replies = [results_plain(wait(client.set_parameters([param("time_scale", 1.0)]))) for _ in range(args.reanchors)]
    out["time_scale_reanchors"] = {
        "count": args.reanchors,
        "all_succeeded": all(r and r[0]["successful"] for r in replies),
    }
    # a reset after them: its run starts on the wall clock, between request and reply
    out["reset_after_reanchors"] = restarts(peer, obs, reset, 1)[0]

    # time_scale 10 and back to 1: simulated time runs ahead of the node's wall time (status
    # shows sim_time_s - wall_time_s growing, which at time_scale 1 can never be above 0), and
    # the stamps stay simulated time on ROS time (stamp - sim_time_s, the run's t = 0, unchanged)
    def sim_minus_wall(status):
        return status["sim_time_s"] - status["wall_time_s"] if status else None

    status_before = obs.next_status()
    out["time_scale_set"] = results_plain(wait(client.set_parameters([param("time_scale", 10.0)])))
    out["time_scale_status"] = obs.status_where(
        lambda m: m.time_scale == 10.0 and m.sim_time_s - m.wall_time_s > sim_minus_wall(status_before) + 1.0
    )
    out["time_scale_restore"] = results_plain(wait(client.set_parameters([param("time_scale", 1.0)])))
    status_after = obs.status_where(lambda m: m.time_scale == 1.0)
    latest = obs.bp.latest()
    out["time_scale_10"] = {
        "status_sim_minus_wall_before_s": sim_minus_wall(status_before),
        "status_sim_minus_wall_after_s": sim_minus_wall(status_after),
        "run_origin_before_ns": plain_run_origin_ns(status_before),
        "run_origin_after_ns": plain_run_origin_ns(status_after),
        "run_origin_last_sample_ns": run_origin_ns(latest[0]) if latest else None,
    }

    time.sleep(0.5)  # the last events
    node_events = []
    for msg, *_ in events.snapshot():
        if msg.node != peer.node_fqn():
            continue
        node_events.append(
            {
                "new": {p.name: parameter_value_plain(p.value) for p in msg.new_parameters},
                "changed": {p.name: parameter_value_plain(p.value) for p in msg.changed_parameters},
                "deleted": [p.name for p in msg.deleted_parameters],
            }
        )
    out["parameter_events"] = node_events
    out["parameter_events_all_nodes"] = sorted({msg.node for msg, *_ in events.snapshot()})
    out["rosout"] = rosout_records(obs.rosout, peer.target)
    return out


# ---------------------------------------------------------------------------------------------
# simtime


def mode_simtime(peer, args):
    node = peer.node
    clock = node.get_clock()
    clock_msgs = Recorder(peer, Clock, "/clock", CLOCK_QOS)
    bp = Recorder(peer, BloodPressure, peer.name("blood_pressure"), DEFAULT_QOS)
    ticks = []
    # a timer on ROS time: driven by /clock, it fires time_scale times per wall second
    timer = node.create_timer(args.timer_period_s, lambda: ticks.append(clock.now().nanoseconds))
    active = wait_until(lambda: clock.now().nanoseconds > 0 and bp.count > 0, DISCOVERY_TIMEOUT_S)
    ros0, wall0, ticks0 = clock.now().nanoseconds, time.monotonic(), len(ticks)

    def ahead_of_wall_s():
        return (clock.now().nanoseconds - ros0) / 1e9 - (time.monotonic() - wall0)

    # On until ROS time is `ahead_s` ahead of this host's wall clock (only a clock faster than
    # the wall, the node's /clock at time_scale > 1, gets there) and the timer fired enough.
    ahead = wait_until(
        lambda: ahead_of_wall_s() > args.ahead_s and len(ticks) - ticks0 >= args.timer_fires, OBSERVE_TIMEOUT_S
    )
    ros1, wall1, ticks1 = clock.now().nanoseconds, time.monotonic(), len(ticks)
    latest = bp.latest()
    timer.cancel()
    wall_s = wall1 - wall0
    ros_s = (ros1 - ros0) / 1e9
    # /clock is the node's stamps: t = 0 of the run plus whole steps
    origin = run_origin_ns(latest[0]) if latest else None
    clock_values = [stamp_ns(m.clock) for m, *_ in clock_msgs.snapshot()]
    return {
        "use_sim_time": node.get_parameter("use_sim_time").value,
        "clock_type": clock.clock_type.name,
        "ros_time_is_active": bool(getattr(clock, "ros_time_is_active", False)),
        "clock_active": bool(active),
        "clock_messages": clock_msgs.count,
        "clock_values_off_the_step_grid": sum(1 for c in clock_values if origin is None or (c - origin) % STEP_NS),
        "clock_increasing": all(b > a for a, b in zip(clock_values, clock_values[1:])),
        "ros_ahead_of_wall": bool(ahead),
        "wall_s": wall_s,
        "ros_time_advance_s": ros_s,
        "ratio": ros_s / wall_s if wall_s > 0 else None,
        "timer_period_s": args.timer_period_s,
        "timer_fired": ticks1 - ticks0,
        # the node's clock against the newest sample's stamp (both simulated time on ROS time)
        "now_minus_last_bp_stamp_s": (clock.now().nanoseconds - stamp_ns(latest[0].header.stamp)) / 1e9 if latest else None,
        "system_now_minus_ros_now_s": (time.time_ns() - clock.now().nanoseconds) / 1e9,
    }


# ---------------------------------------------------------------------------------------------
# beats


def mode_beats(peer, args):
    hb = Recorder(peer, Heartbeat, peer.name("heartbeat"), QoSProfile(depth=args.depth))
    first = wait_until(lambda: hb.count > 0, DISCOVERY_TIMEOUT_S)
    start = time.monotonic()
    time.sleep(args.seconds)
    wait_until(lambda: hb.count >= args.min_beats, OBSERVE_TIMEOUT_S)
    seconds = time.monotonic() - start
    samples = hb.snapshot()
    indices = [m.beat_index for m, *_ in samples]
    stamps = [stamp_ns(m.header.stamp) for m, *_ in samples]
    gaps = [(a, b) for a, b in zip(indices, indices[1:]) if b != a + 1]
    return {
        "received_any": bool(first),
        "seconds": seconds,
        "count": len(indices),
        "first_index": indices[0] if indices else None,
        "last_index": indices[-1] if indices else None,
        "contiguous": not gaps,
        "gaps": gaps[:20],
        "gap_count": len(gaps),
        "missing": sum(b - a - 1 for a, b in gaps if b > a),
        "out_of_order": sum(1 for a, b in zip(indices, indices[1:]) if b <= a),
        "duplicates": len(indices) - len(set(indices)),
        "stamps_increasing": all(b > a for a, b in zip(stamps, stamps[1:])),
        "rr_interval_s": summary([m.rr_interval_s for m, *_ in samples]),
        "beats_per_wall_s": len(indices) / seconds if seconds else None,
    }


# ---------------------------------------------------------------------------------------------
# latency


def mode_latency(peer, args):
    bp = Recorder(peer, BloodPressure, peer.name("blood_pressure"), DEFAULT_QOS)
    first = wait_until(lambda: bp.count > 0, DISCOVERY_TIMEOUT_S)
    time.sleep(args.warmup_s)
    start = wall_ns()
    time.sleep(args.seconds)
    wait_until(lambda: len(bp.since(start)) >= args.min_samples, OBSERVE_TIMEOUT_S)
    samples = bp.since(start)
    receive_minus_stamp = []
    receive_minus_source = []
    callback_minus_stamp = []
    for m, wall, received, source in samples:
        stamp = stamp_ns(m.header.stamp)
        callback_minus_stamp.append((wall - stamp) / 1e3)
        if received:
            receive_minus_stamp.append((received - stamp) / 1e3)
            if source:
                receive_minus_source.append((received - source) / 1e3)
    seconds = (wall_ns() - start) / 1e9
    return {
        "received_any": bool(first),
        "seconds": seconds,
        "count": len(samples),
        "rate_hz": len(samples) / seconds if seconds else None,
        "receive_minus_stamp_us": summary(receive_minus_stamp),
        "receive_minus_source_us": summary(receive_minus_source),
        "callback_minus_stamp_us": summary(callback_minus_stamp),
    }


# ---------------------------------------------------------------------------------------------
# ecg


def mode_ecg(peer, args):
    ecg = Recorder(peer, Ecg, peer.name("ecg"), QoSProfile(depth=args.depth))

    def spanned():
        got = ecg.snapshot()
        if not got:
            return 0.0
        first, last = got[0][0], got[-1][0]
        return (last.first_sample_index + len(last.samples_mv) - first.first_sample_index) / first.sample_rate_hz

    first = wait_until(lambda: ecg.count > 0, DISCOVERY_TIMEOUT_S)
    wait_until(lambda: spanned() >= args.sim_seconds, args.deadline_s)
    samples = ecg.snapshot()
    return {
        "received_any": bool(first),
        "spanned_s": spanned(),
        "blocks": [
            {
                "stamp_ns": stamp_ns(m.header.stamp),
                "sim_time_s": m.sim_time_s,
                "first_sample_index": m.first_sample_index,
                "sample_rate_hz": m.sample_rate_hz,
                "latency_s": m.latency_s,
                "lead": m.lead,
                "unit": m.unit,
                "samples_mv": [float(v) for v in m.samples_mv],
                "r_peak_offsets": [int(v) for v in m.r_peak_offsets],
                "r_peak_beat_indices": [int(v) for v in m.r_peak_beat_indices],
            }
            for m, *_ in samples
        ],
    }


# ---------------------------------------------------------------------------------------------


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--namespace", default="", help="the node's namespace (default: /)")
    parser.add_argument("--node-name", default="sh_cardio", help="the node's name")
    sub = parser.add_subparsers(dest="mode", required=True)
    p = sub.add_parser("graph", help="node, topics, services as rclpy's graph API sees them")
    p.add_argument("--timeout-s", type=float, default=DISCOVERY_TIMEOUT_S)
    p.add_argument("--settle-s", type=float, default=1.5, help="wait after everything wanted was found")
    p = sub.add_parser("topics", help="every topic with rclpy's default QoS, late joiner, best effort, /clock, /rosout")
    p.add_argument("--seconds", type=float, default=6.0)
    p.add_argument("--late-join-after-s", type=float, default=2.5)
    p.add_argument(
        "--late-join-attempts",
        type=int,
        default=5,
        help="late joiners on status tried until one gets a sample from before it existed",
    )
    p.add_argument("--min-samples", type=int, default=0, help="then on until each 100 Hz stream and /clock gave this many")
    p.add_argument("--min-beats", type=int, default=0, help="... and heartbeat this many")
    p.add_argument("--min-statuses", type=int, default=0, help="... and status this many")
    p = sub.add_parser("services", help="every service, good values and refusals")
    p.add_argument("--record-dir", required=True, help="a writable temporary directory for start_recording")
    p.add_argument("--noise-beats", type=int, default=5, help="beats to collect after set_noise")
    p.add_argument("--resets", type=int, default=20)
    p = sub.add_parser("parameters", help="AsyncParameterClient against the node's parameter services")
    p.add_argument("--reanchors", type=int, default=20, help="time_scale := 1.0 sets for the stamp check")
    p = sub.add_parser("simtime", help="a use_sim_time node following /clock")
    p.add_argument("--timer-period-s", type=float, default=1.0)
    p.add_argument("--ahead-s", type=float, default=5.0, help="on until ROS time is this far ahead of wall time")
    p.add_argument("--timer-fires", type=int, default=10, help="... and the timer fired this often")
    p = sub.add_parser("beats", help="every heartbeat for N s")
    p.add_argument("--seconds", type=float, default=10.0)
    p.add_argument("--min-beats", type=int, default=0, help="then on until this many beats arrived")
    p.add_argument("--depth", type=int, default=1000, help="reader keep-last depth (the node keeps 1000)")
    p = sub.add_parser("latency", help="blood_pressure: receive time - header.stamp")
    p.add_argument("--seconds", type=float, default=10.0)
    p.add_argument("--min-samples", type=int, default=0, help="then on until this many samples arrived")
    p.add_argument("--warmup-s", type=float, default=1.0)
    p = sub.add_parser("ecg", help="every ecg block until they span N s of simulated time")
    p.add_argument("--sim-seconds", type=float, default=60.0)
    p.add_argument("--deadline-s", type=float, default=120.0, help="give up after this long")
    p.add_argument("--depth", type=int, default=1000, help="reader keep-last depth")
    args = parser.parse_args()

    modes = {
        "graph": mode_graph,
        "topics": mode_topics,
        "services": mode_services,
        "parameters": mode_parameters,
        "simtime": mode_simtime,
        "beats": mode_beats,
        "latency": mode_latency,
        "ecg": mode_ecg,
    }
    peer = Peer(args, f"rclpy_peer_{args.mode}", use_sim_time=args.mode == "simtime")
    try:
        result = modes[args.mode](peer, args)
        result["mode"] = args.mode
        result["rmw"] = rclpy.get_rmw_implementation_identifier()
        # The data first: nothing in the teardown below can lose it.
        print(json.dumps(json_safe(result), allow_nan=False, default=str), flush=True)
    finally:
        peer.close()


if __name__ == "__main__":
    main()
