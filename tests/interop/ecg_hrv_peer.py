"""Beats detected in an ECG, sent to the sh_cardio hrv node as a Cyclone DDS peer
(tests/ecg_hrv_node.rs): publishes rt/heartbeat (sh_cardio_msgs::msg::dds_::Heartbeat_) and
records rt/hrv (HrvMetrics_), with the types and QoS of tests/interop/hrv_peer.py.

usage: ecg_hrv_peer.py DOMAIN SECONDS COUNT, stdin: {"beats": [[beat_index, beat_time_s,
rr_interval_s], ...]}. Waits (up to 120 s) until the hrv node's heartbeat reader and hrv writer
have matched ours, publishes the beats in order (stamp = a fixed origin + beat_time_s, heart
rate 60/RR, the other fields zero), then listens until COUNT hrv samples arrived (and 1 s more,
to catch any beyond) or SECONDS passed. Prints one JSON object: {"origin_ns", "sent",
"hrv": [{field: value, ...}, ...]}. CYCLONEDDS_URI must keep Cyclone on loopback (the Rust
test sets it).
"""

import json
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from hrv_peer import (  # noqa: E402  (the hrv peer's types, QoS and JSON form)
    Collect,
    Header_,
    Heartbeat_,
    HrvMetrics_,
    Time_,
    as_json,
    check_against_msg_file,
    dds_topic,
    qos,
)

from cyclonedds.domain import DomainParticipant  # noqa: E402
from cyclonedds.pub import DataWriter  # noqa: E402
from cyclonedds.sub import DataReader  # noqa: E402
from cyclonedds.topic import Topic  # noqa: E402

# The stamps' origin: any fixed ROS time (here 2026-01-01), so the test can map them back.
ORIGIN_NS = 1_767_225_600 * 1_000_000_000
# Beats written per burst, and the pause between bursts: the node's reader moves beats onto
# its channel as they come, this only keeps the reliable writer's window short.
BURST, PAUSE_S = 50, 0.05


def main():
    check_against_msg_file()
    domain_id, seconds, count = int(sys.argv[1]), float(sys.argv[2]), int(sys.argv[3])
    beats = json.load(sys.stdin)["beats"]
    participant = DomainParticipant(domain_id)
    hb_topic = Topic(participant, dds_topic("/heartbeat"), Heartbeat_, qos=qos(100_000))
    writer = DataWriter(participant, hb_topic, qos=qos(100_000))
    hrv, hrv_topic = [], Topic(participant, dds_topic("/hrv"), HrvMetrics_, qos=qos(10_000))
    reader = DataReader(participant, hrv_topic, qos=qos(10_000), listener=Collect(hrv))
    deadline = time.monotonic() + 120.0
    while time.monotonic() < deadline and not (
        writer.get_matched_subscriptions() and reader.get_matched_publications()
    ):
        time.sleep(0.05)
    time.sleep(1.0)
    for k, (index, t, rr) in enumerate(beats):
        stamp = ORIGIN_NS + int(round(t * 1e9))
        header = Header_(Time_(stamp // 1_000_000_000, stamp % 1_000_000_000), "")
        writer.write(Heartbeat_(header, index, t, rr, 60.0 / rr, 0.0, 0.0, 0.0,
                                0.0, 0.0, 0.0, 0.0, 0.0, 0.0))
        if k % BURST == BURST - 1:
            time.sleep(PAUSE_S)
    end = time.monotonic() + seconds
    while time.monotonic() < end and len(hrv) < count:
        time.sleep(0.05)
    time.sleep(1.0)
    print(json.dumps({"origin_ns": ORIGIN_NS, "sent": len(beats),
                      "hrv": [as_json(s) for s in list(hrv)]}))


if __name__ == "__main__":
    main()
