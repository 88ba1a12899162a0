"""A Cyclone DDS subscriber of the node's `ecg` topic (sh_cardio_msgs/msg/Ecg), by hand, as
rmw_cyclonedds puts it on the wire: topic rt/<namespace>ecg, DDS type
sh_cardio_msgs::msg::dds_::Ecg_, a final struct in XCDR1.

It takes every block until the samples it received span SIM_SECONDS of simulated time from
the first one (or DEADLINE_S of wall time pass), then prints one JSON object on stdout: every
block's header fields in arrival order and all their samples and R peaks, floats in Python's
shortest round-trip form (so the Rust test reads back the exact float64 sent). The checks are
in the Rust test (tests/node_ecg.rs).

Usage: python ecg_cyclone_peer.py DOMAIN_ID SIM_SECONDS DEADLINE_S [TOPIC]
CYCLONEDDS_URI must keep Cyclone on loopback (the Rust test sets it).
"""

import json
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from cyclone_peer import Ecg_, Receiver, qos  # noqa: E402
from cyclonedds.domain import DomainParticipant  # noqa: E402
from cyclonedds.sub import DataReader  # noqa: E402
from cyclonedds.topic import Topic  # noqa: E402


def main():
    uri = os.environ.get("CYCLONEDDS_URI", "")
    if '<NetworkInterface address="127.0.0.1"' not in uri or "<AllowMulticast>false</AllowMulticast>" not in uri:
        sys.exit("refusing to start: CYCLONEDDS_URI must pin Cyclone DDS to 127.0.0.1 without multicast")
    domain_id = int(sys.argv[1])
    sim_seconds = float(sys.argv[2])
    deadline = time.monotonic() + float(sys.argv[3])
    topic = sys.argv[4] if len(sys.argv) > 4 else "ecg"
    participant = DomainParticipant(domain_id)
    blocks = []
    listener = Receiver(blocks)
    reader = DataReader(participant, Topic(participant, f"rt/{topic.strip('/')}", Ecg_), qos(1000), listener=listener)

    def spanned():
        got = list(blocks)
        if not got:
            return 0.0
        first, last = got[0], got[-1]
        return (last.first_sample_index + len(last.samples_mv) - first.first_sample_index) / first.sample_rate_hz

    while spanned() < sim_seconds and time.monotonic() < deadline:
        time.sleep(0.05)
    listener.closed = True
    got = list(blocks)
    del reader
    print(
        json.dumps(
            {
                "spanned_s": spanned(),
                "blocks": [
                    {
                        "stamp_ns": b.header.stamp.sec * 1_000_000_000 + b.header.stamp.nanosec,
                        "sim_time_s": b.sim_time_s,
                        "first_sample_index": b.first_sample_index,
                        "sample_rate_hz": b.sample_rate_hz,
                        "latency_s": b.latency_s,
                        "lead": b.lead,
                        "unit": b.unit,
                        "samples_mv": list(b.samples_mv),
                        "r_peak_offsets": list(b.r_peak_offsets),
                        "r_peak_beat_indices": list(b.r_peak_beat_indices),
                    }
                    for b in got
                ],
            }
        )
    )


if __name__ == "__main__":
    main()
