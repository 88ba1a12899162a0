"""The subscriber of the ward benchmark (scripts/bench-ward.sh): one Eclipse Cyclone DDS
participant with a reader on every sample topic of every patient of a ward (`blood_pressure`,
`neural_activity`, `heartbeat`, and `ecg` with --ecg), as rmw_cyclonedds would create them
(reliable, keep-last, plain CDR). Not a test: it measures.

  python ward_bench_peer.py DOMAIN N SECONDS [--prefix patient_] [--ecg] [--watch-pid PID]

Prints "matched" once every reader has matched its writer (the time since start is the
discovery time), then takes samples for SECONDS and prints one JSON object:
  {"discovery_s", "seconds", "samples": {topic: n}, "heartbeats": n, "beats_lost": n,
   "patients_with_beats": n, "watched_cpu_s": s}
With --watch-pid, `watched_cpu_s` is the CPU time (user + system, every thread) that process
(the ward) used over the measured window alone, from /proc/PID/stat: its steady state, without
start-up and discovery; otherwise null.
Beats lost are gaps in each patient's beat_index over the measured window (a reader history of
1000 beats, taken every 50 ms). Samples are taken in batches without listeners; the sensor
counts are what this Python process managed to take, which can be fewer than were delivered
(keep-last readers drop the oldest unread sample, and that never slows the writer down).
"""

import json
import os
import sys
import time

from cyclonedds.domain import DomainParticipant
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic

from cyclone_peer import BloodPressure_, Heartbeat_, NeuralActivity_
from hrv_peer import qos


def cpu_s(pid):
    """User + system CPU of process `pid` (all its threads), s, from /proc/PID/stat."""
    with open(f"/proc/{pid}/stat") as f:
        fields = f.read().rsplit(")", 1)[1].split()
    # fields[0] is field 3 (state); utime and stime are fields 14 and 15 (proc(5))
    return (int(fields[14 - 3]) + int(fields[15 - 3])) / os.sysconf("SC_CLK_TCK")


def main():
    args = sys.argv[1:]
    watch = None
    if "--watch-pid" in args:
        at = args.index("--watch-pid")
        watch = int(args[at + 1])
        del args[at:at + 2]
    prefix = "patient_"
    if "--prefix" in args:
        at = args.index("--prefix")
        prefix = args[at + 1]
        del args[at:at + 2]
    ecg = "--ecg" in args
    if ecg:
        args.remove("--ecg")
    domain, n, seconds = int(args[0]), int(args[1]), float(args[2])
    started = time.monotonic()
    participant = DomainParticipant(domain)
    kinds = [("blood_pressure", BloodPressure_, 100), ("neural_activity", NeuralActivity_, 100),
             ("heartbeat", Heartbeat_, 1000)]
    if ecg:
        from cyclone_peer import Ecg_
        kinds.append(("ecg", Ecg_, 100))
    readers = []
    for i in range(n):
        ns = f"/{prefix}{i:03}"
        for name, kind, depth in kinds:
            topic = Topic(participant, f"rt{ns}/{name}", kind)
            readers.append((name, i, DataReader(participant, topic, qos(depth))))
    deadline = started + 600.0
    while time.monotonic() < deadline and not all(r.get_matched_publications() for _, _, r in readers):
        time.sleep(0.05)
    discovery_s = time.monotonic() - started
    print("matched", flush=True)
    for _, _, r in readers:  # start the window empty
        r.take(N=100_000)
    samples = {name: 0 for name, _, _ in kinds}
    last_index = {}
    lost = 0
    beats = 0
    begin = time.monotonic()
    watched0 = cpu_s(watch) if watch else None
    while time.monotonic() - begin < seconds:
        for name, patient, r in readers:
            got = r.take(N=100_000)
            samples[name] += len(got)
            if name == "heartbeat":
                for b in got:
                    beats += 1
                    previous = last_index.get(patient)
                    if previous is not None and b.beat_index > previous + 1:
                        lost += b.beat_index - previous - 1
                    last_index[patient] = b.beat_index
        time.sleep(0.05)
    watched = cpu_s(watch) - watched0 if watch else None
    print(json.dumps({
        "discovery_s": discovery_s,
        "seconds": time.monotonic() - begin,
        "samples": samples,
        "heartbeats": beats,
        "beats_lost": lost,
        "patients_with_beats": len(last_index),
        "watched_cpu_s": watched,
    }), flush=True)


if __name__ == "__main__":
    main()
