"""A Cyclone DDS peer of a ward (`sh_cardio cohort`): subscribes to every listed patient's
`heartbeat`, waits until each has delivered BEATS beats (a condition, bounded by a generous
deadline), optionally calls one patient's `set_delays` (rmw_cyclonedds' request format, so the
ward must run with node.service_mapping=cyclonedds) and waits for that patient's beats to carry
the new delay, then prints one JSON object:

  {"patients": {"/patient_000": [[beat_index, rr_interval_s, theta_cna_s], ...], ...},
   "cohort": [the /cohort messages received], "set_delays": {...} or null,
   "complete": true|false}

With --stall, once it has BEATS beats of every patient, it opens a reader that is never read
(reliable, keep-all, room for one sample), prints "stalled" and sleeps until killed: a
subscriber that stays matched and stops acknowledging.

Usage: python ward_peer.py DOMAIN_ID BEATS NAMESPACE... [--set-delays NAMESPACE THETA_CNA THETA_VNA] [--stall]
CYCLONEDDS_URI must keep Cyclone on loopback, or on the two-host test's own veth link (the Rust
tests set it).
"""

import json
import os
import re
import sys
import time
from dataclasses import dataclass

from cyclonedds.core import Policy, Qos
from cyclonedds.domain import DomainParticipant
from cyclonedds.idl import IdlStruct
from cyclonedds.idl.annotations import final
from cyclonedds.idl.types import sequence, uint32, uint64
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic

from cyclone_peer import Client, Header_, Heartbeat_, Receiver, SetDelays_Request_, SetDelays_Response_, qos


@dataclass
@final
class Cohort_(IdlStruct, typename="sh_cardio_msgs::msg::dds_::Cohort_"):
    header: Header_
    cohort_seed: uint64
    namespace_prefix: str
    cohort_file: str
    patient_index: sequence[uint32]
    patient_namespace: sequence[str]
    patient_seed: sequence[uint64]
    patient_values: sequence[str]


def latched():
    """A late joiner's QoS for /cohort: reliable, transient-local, depth 1, plain CDR."""
    return Qos(
        Policy.Reliability.Reliable(max_blocking_time=100_000_000),
        Policy.Durability.TransientLocal,
        Policy.History.KeepLast(1),
        Policy.DataRepresentation(use_cdrv0_representation=True),
    )

DEADLINE_S = 120.0


def main():
    uri = os.environ.get("CYCLONEDDS_URI", "")
    loopback = '<NetworkInterface address="127.0.0.1"' in uri and "<AllowMulticast>false</AllowMulticast>" in uri
    # The two-host test's veth, in namespaces the test made: 198.18.0.0/15 exists nowhere else.
    test_link = re.search(r'<NetworkInterface address="198\.1[89]\.\d+\.\d+"', uri) is not None
    if not (loopback or test_link):
        sys.exit("refusing to start: CYCLONEDDS_URI must pin Cyclone DDS to 127.0.0.1 without multicast, "
                 "or to the two-host test's 198.18.0.0/15 link")
    args = sys.argv[1:]
    set_delays = None
    if "--set-delays" in args:
        at = args.index("--set-delays")
        set_delays = (args[at + 1], float(args[at + 2]), float(args[at + 3]))
        args = args[:at] + args[at + 4:]
    stall = "--stall" in args
    if stall:
        args.remove("--stall")
    domain_id, beats, namespaces = int(args[0]), int(args[1]), args[2:]
    participant = DomainParticipant(domain_id)
    received = {ns: [] for ns in namespaces}
    listeners = {ns: Receiver(received[ns]) for ns in namespaces}
    readers = [
        DataReader(participant, Topic(participant, f"rt{ns}/heartbeat", Heartbeat_), qos(1000), listener=listeners[ns])
        for ns in namespaces
    ]
    cohort = []
    cohort_reader = DataReader(participant, Topic(participant, "rt/cohort", Cohort_), latched(), listener=Receiver(cohort))
    deadline = time.monotonic() + DEADLINE_S
    while time.monotonic() < deadline and (not cohort or any(len(v) < beats for v in received.values())):
        time.sleep(0.02)
    if stall:
        # A subscriber that stops reading: a second reader of the same topics, reliable and
        # keep-all with room for one sample, that is never taken from. Its participant stays
        # alive (discovery goes on), so the writer keeps it matched, and Cyclone acknowledges
        # nothing past what fits: the writer's reliable send window fills.
        stuck = Qos(
            Policy.Reliability.Reliable(max_blocking_time=100_000_000),
            Policy.Durability.Volatile,
            Policy.History.KeepAll,
            Policy.ResourceLimits(max_samples=1, max_instances=1, max_samples_per_instance=1),
            Policy.DataRepresentation(use_cdrv0_representation=True),
        )
        stalled_readers = [
            DataReader(participant, Topic(participant, f"rt{ns}/heartbeat", Heartbeat_), stuck) for ns in namespaces
        ]
        for listener in listeners.values():
            listener.closed = True
        print("stalled", flush=True)
        while True:
            time.sleep(3600)
    result = {"set_delays": None}
    result["cohort"] = [
        {
            "cohort_seed": c.cohort_seed,
            "namespace_prefix": c.namespace_prefix,
            "patient_index": list(c.patient_index),
            "patient_namespace": list(c.patient_namespace),
            "patient_seed": list(c.patient_seed),
            "patient_values": list(c.patient_values),
        }
        for c in cohort
    ]
    del cohort_reader
    if set_delays is not None:
        ns, cna, vna = set_delays
        client = Client(participant, f"{ns.lstrip('/')}/set_delays", SetDelays_Request_, SetDelays_Response_)
        call_deadline = time.monotonic() + 120.0
        if not client.wait_matched(call_deadline):
            result["set_delays"] = {"error": "set_delays server never matched"}
        else:
            reply = client.call(call_deadline, cna, vna)
            result["set_delays"] = (
                {"error": "no reply"} if reply is None else {"success": reply.success, "message": reply.message}
            )
            until = time.monotonic() + 120.0
            while time.monotonic() < until and not any(abs(b.theta_cna_s - cna) < 1e-9 for b in list(received[ns])):
                time.sleep(0.02)
    for listener in listeners.values():
        listener.closed = True
    del readers
    result["complete"] = all(len(v) >= beats for v in received.values())
    result["patients"] = {
        ns: [[b.beat_index, b.rr_interval_s, b.theta_cna_s] for b in samples] for ns, samples in received.items()
    }
    print(json.dumps(result))


if __name__ == "__main__":
    main()
