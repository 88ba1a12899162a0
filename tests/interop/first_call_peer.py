"""Fresh service clients' first calls, as `ros2 service call` makes them (bench, not a test).

    first_call_peer.py CLIENTS

Makes CLIENTS clients of the node's `set_delays` one after the other (the first in a fresh
process and participant), each: `wait_for_service`, one call with the node's running delays
(1.65 s, which changes nothing), no resend, at most 10 s for the reply; then destroys it.
Prints one JSON line: per client the seconds `wait_for_service` took and the seconds from then to
the reply (null: none in 10 s). scripts/bench-first-calls.sh runs it; see rustdds change 5 in
patches/rustdds/PATCH.md for what it found."""

import json
import os
import sys
import threading
import time

import rclpy
from rclpy.executors import SingleThreadedExecutor
from sh_cardio_msgs.srv import SetDelays

REPLY_TIMEOUT_S = 10.0


def main():
    clients = int(sys.argv[1])
    rclpy.init()
    node = rclpy.create_node("first_call_peer")
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    threading.Thread(target=executor.spin, daemon=True).start()
    out = {"wait_s": [], "reply_s": []}
    for _ in range(clients):
        client = node.create_client(SetDelays, "/set_delays")
        started = time.monotonic()
        available = client.wait_for_service(timeout_sec=60.0)
        waited = time.monotonic()
        reply_s = None
        if available:
            done = threading.Event()
            future = client.call_async(SetDelays.Request(theta_cna_s=1.65, theta_vna_s=1.65))
            future.add_done_callback(lambda _f: done.set())
            if done.wait(REPLY_TIMEOUT_S):
                reply_s = time.monotonic() - waited
        out["wait_s"].append(round(waited - started, 4))
        out["reply_s"].append(None if reply_s is None else round(reply_s, 4))
        node.destroy_client(client)
    print(json.dumps(out), flush=True)
    # rclpy's teardown with the executor's thread still in spin aborts the process; the
    # figures are out, so leave at once
    os._exit(0)


if __name__ == "__main__":
    main()
