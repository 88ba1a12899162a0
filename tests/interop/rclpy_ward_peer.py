"""A real ROS 2 peer of a ward (`sh_cardio cohort`): rclpy on Fast DDS (ROS 2 Kilted from PyPI)
with sh_cardio_msgs built by colcon, as a ROS user would look at a cohort:

  * the graph: every patient's node (`/patient_007/sh_cardio`), its topics and services, and
    /cohort (sh_cardio_msgs/msg/Cohort, transient-local: a late joiner gets it);
  * every patient's `heartbeat` until BEATS beats each, and its `status` (the values the cohort
    file gave it);
  * the first patient's parameters (`<ns>/sh_cardio/get_parameters`), and its `set_delays`
    service; then the beats that follow: the first patient's carry the new delay, the others'
    their own.

Every wait is for a condition, bounded by a generous deadline. Prints one JSON object: the data,
faithfully reported; the assertions live in the Rust tests (tests/ward.rs, tests/ward_hosts.rs).

    python rclpy_ward_peer.py BEATS THETA_CNA_S NAMESPACE...
"""

import json
import math
import sys
import time

import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rcl_interfaces.srv import GetParameters
from sh_cardio_msgs.msg import Cohort, Heartbeat, SimulationStatus
from sh_cardio_msgs.srv import SetDelays

DEADLINE_S = 180.0


def main():
    beats_wanted, theta, namespaces = int(sys.argv[1]), float(sys.argv[2]), sys.argv[3:]
    rclpy.init()
    node = Node("ward_checker")
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    deadline = time.monotonic() + DEADLINE_S

    def spin_until(predicate):
        while time.monotonic() < deadline and not predicate():
            executor.spin_once(timeout_sec=0.05)
        return predicate()

    received = {ns: [] for ns in namespaces}
    heartbeat_qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
    for ns in namespaces:
        node.create_subscription(
            Heartbeat, f"{ns}/heartbeat", lambda m, ns=ns: received[ns].append((m.beat_index, m.theta_cna_s)),
            heartbeat_qos,
        )
    plans = []
    latched = QoSProfile(
        depth=1,
        history=HistoryPolicy.KEEP_LAST,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL,
    )
    node.create_subscription(
        Cohort, "/cohort",
        lambda m: plans.append(
            {"namespace": list(m.patient_namespace), "seed": list(m.patient_seed), "values": list(m.patient_values)}
        ),
        latched,
    )
    statuses = {ns: [] for ns in namespaces}
    for ns in namespaces:
        node.create_subscription(
            SimulationStatus, f"{ns}/status", lambda m, ns=ns: statuses[ns].append(m.cohort_values), latched
        )

    def graph():
        return sorted(node.get_node_names_and_namespaces(), key=lambda p: (p[1], p[0]))

    # The clients now, not when they are called: a reply is lost if the server has not yet
    # matched the client's reply reader (wait_for_service sees only the client's side), and
    # discovery matches them while the beats arrive. set_delays is not sent twice.
    first = namespaces[0]
    params = node.create_client(GetParameters, f"{first}/sh_cardio/get_parameters")
    client = node.create_client(SetDelays, f"{first}/set_delays")

    wanted_nodes = {("sh_cardio", ns) for ns in namespaces}
    spin_until(lambda: wanted_nodes <= set(graph()))
    spin_until(
        lambda: plans and all(len(v) >= beats_wanted for v in received.values()) and all(statuses.values())
    )
    topics = {name: types for name, types in node.get_topic_names_and_types()}
    services = {name: types for name, types in node.get_service_names_and_types()}

    parameters = None
    if params.wait_for_service(timeout_sec=max(0.0, deadline - time.monotonic())):
        future = params.call_async(GetParameters.Request(names=["time_scale", "theta_cna_s", "seed"]))
        spin_until(future.done)
        if future.done():
            values = future.result().values
            parameters = {
                "time_scale": values[0].double_value,
                "theta_cna_s": values[1].double_value,
                "seed": values[2].integer_value,
            }
    set_delays = {"error": "set_delays not available"}
    if client.wait_for_service(timeout_sec=max(0.0, deadline - time.monotonic())):
        future = client.call_async(SetDelays.Request(theta_cna_s=theta, theta_vna_s=theta))
        spin_until(future.done)
        set_delays = (
            {"success": future.result().success, "message": future.result().message}
            if future.done()
            else {"error": "no reply"}
        )
        counts = {ns: len(v) for ns, v in received.items()}
        # The first patient's beats carry the new delay; every patient has beaten a few more
        # times since, so the others had every chance to show a wrong one.
        spin_until(
            lambda: any(abs(t - theta) < 1e-9 for _, t in received[first])
            and all(len(received[ns]) >= counts[ns] + 5 for ns in namespaces)
        )
    result = {
        "rmw": rclpy.get_rmw_implementation_identifier(),
        "nodes": [[ns, name] for name, ns in graph()],
        "topics": {name: types for name, types in topics.items() if any(name.startswith(ns) for ns in namespaces) or name == "/cohort"},
        "services": {name: types for name, types in services.items() if any(name.startswith(ns) for ns in namespaces)},
        "cohort": plans[-1] if plans else None,
        "status_cohort_values": {ns: v[-1] if v else None for ns, v in statuses.items()},
        "parameters": parameters,
        "set_delays": set_delays,
        "beats": {ns: [[i, t if math.isfinite(t) else None] for i, t in v] for ns, v in received.items()},
        "complete": all(len(v) >= beats_wanted for v in received.values()),
    }
    print(json.dumps(result))
    node.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    main()
