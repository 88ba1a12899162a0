"""A real ROS 2 client of the sh_cardio hrv node: rclpy on Fast DDS (ROS 2 Kilted from PyPI)
with sh_cardio_msgs (HrvMetrics, ComputeHrv) built by colcon from msg/, as a ROS user has them.
Both nodes run in the root namespace with their default (fastdds) service mapping.

    RMW_IMPLEMENTATION=rmw_fastrtps_cpp python tests/interop/rclpy_hrv_peer.py

One session, every step bounded, printed as ONE JSON object (NaN as null; the assertions are
in tests/hrv_node.rs):
  1. /hrv samples arrive (their window_s and counts);
  2. /hrv parameters: get, set window_s 60 (accepted), then refusals (window_s 5, method
     kubios, update_period_s "fast"), get again; the first sample after the change;
  3. /compute_hrv: the current window on request;
  4. /reset of the simulator: the first sample that shows the source restart;
  5. what the hrv node logged on /rosout (its start, the parameter change, the restart).
"""

import json
import math
import threading
import time

import rclpy
from rcl_interfaces.msg import Log
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from sh_cardio_msgs.msg import HrvMetrics
from sh_cardio_msgs.srv import ComputeHrv, Reset

TIMEOUT_S = 120.0


def plain(msg):
    """An HrvMetrics as a dict: stamps in ns, NaN as None."""
    out = {}
    for name in msg.get_fields_and_field_types():
        value = getattr(msg, name)
        if hasattr(value, "stamp"):
            value = value.stamp.sec * 1_000_000_000 + value.stamp.nanosec
        elif hasattr(value, "nanosec"):
            value = value.sec * 1_000_000_000 + value.nanosec
        elif isinstance(value, float) and not math.isfinite(value):
            value = None
        elif not isinstance(value, (int, float, str, bool)):
            value = list(value)
        out[name] = value
    return out


class Session:
    def __init__(self):
        rclpy.init()
        self.node = Node("hrv_peer")
        self.samples, self.lock = [], threading.Lock()
        qos = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE,
                         history=HistoryPolicy.KEEP_LAST, depth=100)
        self.node.create_subscription(HrvMetrics, "/hrv", self.on_hrv, qos)
        # /rosout as rcl offers it: reliable, transient-local, keep-last 1000 (so the node's
        # start-up line, logged before we joined, arrives too).
        self.rosout = []
        rosout_qos = QoSProfile(depth=1000, durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self.node.create_subscription(Log, "/rosout", self.on_rosout, rosout_qos)
        self.executor = SingleThreadedExecutor()
        self.executor.add_node(self.node)
        self.thread = threading.Thread(target=self.executor.spin, daemon=True)
        self.thread.start()

    def close(self):
        """Stops the spinning thread before the node and the context go: destroying them under
        a thread still inside rcl's wait aborts the process."""
        self.executor.shutdown(timeout_sec=5.0)
        self.thread.join(timeout=5.0)
        self.node.destroy_node()
        rclpy.try_shutdown()

    def on_hrv(self, msg):
        with self.lock:
            self.samples.append(plain(msg))

    def on_rosout(self, msg):
        if msg.name == "hrv":
            with self.lock:
                self.rosout.append({"level": int(msg.level), "msg": msg.msg})

    def logged(self, text):
        """Waits (at most TIMEOUT_S) until a /rosout record of the hrv node contains `text`."""
        deadline = time.monotonic() + TIMEOUT_S
        while time.monotonic() < deadline:
            with self.lock:
                if any(text in r["msg"] for r in self.rosout):
                    return True
            time.sleep(0.05)
        return False

    def first(self, predicate, after=0):
        """The first sample (index >= after) meeting `predicate`, waiting at most TIMEOUT_S."""
        deadline = time.monotonic() + TIMEOUT_S
        while time.monotonic() < deadline:
            with self.lock:
                for sample in self.samples[after:]:
                    if predicate(sample):
                        return sample
            time.sleep(0.05)
        return None

    def count(self):
        with self.lock:
            return len(self.samples)

    def wait(self, future):
        done = threading.Event()
        future.add_done_callback(lambda _f: done.set())
        done.wait(TIMEOUT_S)
        return future.result() if future.done() else None

    def call(self, client, request):
        """One call of `client`, which the caller created at start-up: a service's reply is
        volatile, so it is lost if the server has not yet matched the client's reply reader
        (`wait_for_service` sees only the client's side). Made early, the client is matched
        long before its first call; `/reset` is not sent twice, which would restart twice."""
        if not client.wait_for_service(timeout_sec=TIMEOUT_S):
            return None
        return self.wait(client.call_async(request))


def results(reply):
    return None if reply is None else [{"successful": r.successful, "reason": r.reason} for r in reply.results]


def main():
    s = Session()
    # Every client first: discovery matches them while the first 20 beats arrive.
    params = AsyncParameterClient(s.node, "/hrv")
    compute = s.node.create_client(ComputeHrv, "/compute_hrv")
    reset = s.node.create_client(Reset, "/reset")
    out = {"first": s.first(lambda m: m["beats_used"] >= 20)}
    out["parameter_services"] = params.wait_for_services(timeout_sec=TIMEOUT_S)
    names = ["window_s", "update_period_s", "method", "artefact_correction"]

    def get():
        reply = s.wait(params.get_parameters(names))
        if reply is None:
            return None
        return {n: [v.double_value, v.string_value, v.bool_value, v.type] for n, v in zip(names, reply.values)}

    out["get_before"] = get()
    mark = s.count()
    out["set_window"] = results(s.wait(params.set_parameters([Parameter("window_s", Parameter.Type.DOUBLE, 60.0)])))
    out["after_set"] = s.first(lambda m: m["window_s"] == 60.0, after=mark)
    out["refused"] = [
        results(s.wait(params.set_parameters([Parameter("window_s", Parameter.Type.DOUBLE, 5.0)]))),
        results(s.wait(params.set_parameters([Parameter("method", Parameter.Type.STRING, "kubios")]))),
        results(s.wait(params.set_parameters([Parameter("update_period_s", Parameter.Type.STRING, "fast")]))),
    ]
    out["get_after"] = get()
    mark = s.count()
    out["after_refusals"] = s.first(lambda m: True, after=mark)

    reply = s.call(compute, ComputeHrv.Request())
    out["compute"] = None if reply is None else {
        "success": reply.success, "message": reply.message, "metrics": plain(reply.metrics)}

    before = s.first(lambda m: True, after=s.count())
    reply = s.call(reset, Reset.Request())
    out["reset"] = None if reply is None else {"success": reply.success, "message": reply.message}
    restarts = before["source_restarts"] if before else 0
    out["before_reset"] = before
    out["after_reset"] = s.first(lambda m: m["source_restarts"] > restarts)
    out["samples"] = s.count()
    s.logged("the source restarted")
    with s.lock:
        out["rosout"] = list(s.rosout)
    print(json.dumps(out), flush=True)
    s.close()


if __name__ == "__main__":
    main()
