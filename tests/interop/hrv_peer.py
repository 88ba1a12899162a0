"""An independent DDS peer for the sh_cardio hrv node: Eclipse Cyclone DDS through its Python
binding, with no ROS installation. It reads what a ROS 2 subscriber on rmw_cyclonedds reads:
rt/<ns>/heartbeat (sh_cardio_msgs::msg::dds_::Heartbeat_) and rt/<ns>/hrv
(sh_cardio_msgs::msg::dds_::HrvMetrics_), final structs in XCDR1 (plain CDR).

Modes:
  listen DOMAIN SECONDS --heartbeat TOPIC... --hrv TOPIC... [--ready] [--until-idle S]
      records every heartbeat and hrv sample on the given ROS topic names for SECONDS;
      --ready: first waits (up to 120 s) until every hrv reader has matched a writer, then
      prints the line "ready" (so a test starts its source only once nothing can be missed);
      --until-idle S: ends earlier, S seconds after the last hrv sample once one arrived;
      --count N: ends earlier, 1 s after every hrv topic has N samples (to catch any beyond N)
      and, with --heartbeats M, every heartbeat topic M (a test counts, SECONDS only bounds);
  inject DOMAIN SECONDS --heartbeat-out TOPIC --hrv TOPIC
      is the source itself: publishes a crafted heartbeat stream (good beats with bad ones
      mixed in: NaN, zero and negative RR, RR of 5 s, a duplicate and an out-of-order index, a
      gap of 3 lost beats) and records the hrv samples.
Prints one JSON object: {"heartbeats": {topic: [[beat_index, beat_time_s, rr_interval_s,
stamp_ns], ...]}, "hrv": {topic: [{field: value, ...}, ...]}, "injected": {...}}. NaN is printed
as null. The Rust test (tests/hrv_node.rs) checks it. CYCLONEDDS_URI must keep Cyclone on
loopback (the Rust test sets it).
"""

import json
import math
import os
import sys
import time
from dataclasses import dataclass, fields

from cyclonedds.core import Listener, Policy, Qos
from cyclonedds.domain import DomainParticipant
from cyclonedds.idl import IdlStruct
from cyclonedds.idl.annotations import final
from cyclonedds.idl.types import float64, int32, sequence, uint32, uint64
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic

MSG_DIR = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "msg", "msg")


@dataclass
@final
class Time_(IdlStruct, typename="builtin_interfaces::msg::dds_::Time_"):
    sec: int32
    nanosec: uint32


@dataclass
@final
class Header_(IdlStruct, typename="std_msgs::msg::dds_::Header_"):
    stamp: Time_
    frame_id: str


@dataclass
@final
class Heartbeat_(IdlStruct, typename="sh_cardio_msgs::msg::dds_::Heartbeat_"):
    header: Header_
    beat_index: uint64
    beat_time_s: float64
    rr_interval_s: float64
    heart_rate_bpm: float64
    systolic_mmhg: float64
    diastolic_mmhg: float64
    contractility_mmhg: float64
    theta_cna_s: float64
    theta_vna_s: float64
    xi_cna_s: float64
    xi_vna_s: float64
    theta_cna_nominal_s: float64
    theta_vna_nominal_s: float64


@dataclass
@final
class HrvMetrics_(IdlStruct, typename="sh_cardio_msgs::msg::dds_::HrvMetrics_"):
    header: Header_
    window_start: Time_
    window_end: Time_
    window_s: float64
    window_covered_s: float64
    beats_used: uint32
    beats_corrected: uint32
    beats_missing: uint64
    beats_refused: uint64
    beats_received: uint64
    source_restarts: uint32
    mean_rr_ms: float64
    sdnn_ms: float64
    rmssd_ms: float64
    sdsd_ms: float64
    pnn50_percent: float64
    pnn20_percent: float64
    mean_hr_bpm: float64
    sd_hr_bpm: float64
    vlf_power_ms2: float64
    lf_power_ms2: float64
    hf_power_ms2: float64
    total_power_ms2: float64
    lf_hf_ratio: float64
    lf_nu: float64
    hf_nu: float64
    lf_peak_hz: float64
    hf_peak_hz: float64
    sd1_ms: float64
    sd2_ms: float64
    sd1_sd2_ratio: float64
    dfa_alpha1: float64
    dfa_alpha2: float64
    sample_entropy: float64
    not_computed: sequence[str]
    method: str
    method_summary: str
    interpolation_rate_hz: float64
    artefact_correction: bool


def check_against_msg_file():
    """The fields above are those of msg/msg/HrvMetrics.msg, in order (fails loudly on drift)."""
    with open(os.path.join(MSG_DIR, "HrvMetrics.msg"), encoding="utf-8") as f:
        names = [line.split("#")[0].split()[1] for line in f if line.split("#")[0].strip()]
    ours = [f.name for f in fields(HrvMetrics_)]
    if names != ours:
        raise SystemExit(f"hrv_peer.py HrvMetrics_ drifted from HrvMetrics.msg: {ours} != {names}")


def dds_topic(name):
    return "rt" + name if name.startswith("/") else "rt/" + name


def qos(depth):
    """rmw_cyclonedds: reliable keep-last, XCDR1 (plain CDR) data representation."""
    return Qos(
        Policy.Reliability.Reliable(max_blocking_time=1_000_000_000),
        Policy.Durability.Volatile,
        Policy.History.KeepLast(depth),
        Policy.DataRepresentation(use_cdrv0_representation=True),
    )


class Collect(Listener):
    def __init__(self, samples):
        super().__init__()
        self.samples = samples

    def on_data_available(self, reader):
        for sample in reader.take(1024):
            self.samples.append(sample)


def stamp_ns(t):
    return t.sec * 1_000_000_000 + t.nanosec


def as_json(sample):
    out = {}
    for f in fields(sample):
        value = getattr(sample, f.name)
        if isinstance(value, Header_):
            value = stamp_ns(value.stamp)
        elif isinstance(value, Time_):
            value = stamp_ns(value)
        elif isinstance(value, float) and not math.isfinite(value):
            value = None
        elif isinstance(value, list):
            value = list(value)
        out[f.name] = value
    return out


def injected_stream(count):
    """(beat_index, beat_time_s, rr_interval_s) of a source at 0.8 s +- a 0.25 Hz sine with bad
    beats mixed in; returns the stream and what a correct window makes of it."""
    beats, t, index = [], 0.0, 0
    bad = {"non_finite": 0, "non_positive_rr": 0, "rr_out_of_range": 0, "duplicate_index": 0,
           "out_of_order_index": 0}
    missing = 0
    for k in range(count):
        rr = 0.8 + 0.03 * math.sin(2 * math.pi * 0.25 * t)
        t += rr
        beats.append((index, t, rr))
        if k == 20:
            beats.append((index + 1, t + 0.8, float("nan"))); bad["non_finite"] += 1; index += 1; t += 0.8
        if k == 40:
            beats.append((index + 1, t + 0.8, 0.0)); bad["non_positive_rr"] += 1; index += 1; t += 0.8
        if k == 60:
            beats.append((index + 1, t + 0.8, -0.8)); bad["non_positive_rr"] += 1; index += 1; t += 0.8
        if k == 80:
            beats.append((index + 1, t + 5.0, 5.0)); bad["rr_out_of_range"] += 1; index += 1; t += 5.0
        if k == 100:
            beats.append((index, t, rr)); bad["duplicate_index"] += 1
        if k == 120:
            beats.append((index - 2, t - 1.6, rr)); bad["out_of_order_index"] += 1
        if k == 140:
            index += 3; missing += 3  # three beats lost: the next index jumps by 4
        index += 1
    return beats, {"refused": sum(bad.values()), "per_reason": bad, "missing": missing}


def wait_for(seconds, idle_s, expected, hrv, beats_expected=0, heartbeats=None):
    """Sleeps `seconds`, or less: with `idle_s`, until `idle_s` passed without a new hrv sample
    after the first; with `expected`, until 1 s after every hrv topic has that many samples
    (and every heartbeat topic `beats_expected`)."""
    end = time.monotonic() + seconds
    last_count, last_change = 0, time.monotonic()
    while time.monotonic() < end:
        time.sleep(0.05)
        count = sum(len(samples) for samples in hrv.values())
        if (
            expected is not None
            and all(len(samples) >= expected for samples in hrv.values())
            and all(len(samples) >= beats_expected for samples in (heartbeats or {}).values())
        ):
            time.sleep(1.0)
            return
        if count != last_count:
            last_count, last_change = count, time.monotonic()
        elif idle_s is not None and count and time.monotonic() - last_change > idle_s:
            return


def main():
    check_against_msg_file()
    mode, domain_id, seconds = sys.argv[1], int(sys.argv[2]), float(sys.argv[3])
    args = sys.argv[4:]

    def names(flag):
        out, take = [], False
        for a in args:
            if a.startswith("--"):
                take = a == flag
            elif take:
                out.append(a)
        return out

    participant = DomainParticipant(domain_id)
    heartbeats, hrv, readers = {}, {}, []
    for name in names("--heartbeat"):
        heartbeats[name] = []
        topic = Topic(participant, dds_topic(name), Heartbeat_, qos=qos(100_000))
        readers.append(DataReader(participant, topic, qos=qos(100_000),
                                  listener=Collect(heartbeats[name])))
    for name in names("--hrv"):
        hrv[name] = []
        topic = Topic(participant, dds_topic(name), HrvMetrics_, qos=qos(10_000))
        readers.append(DataReader(participant, topic, qos=qos(10_000), listener=Collect(hrv[name])))
    if "--ready" in args:
        deadline = time.monotonic() + 120.0
        while time.monotonic() < deadline and not all(
                r.get_matched_publications() for r in readers[len(heartbeats):]):
            time.sleep(0.05)
        print("ready", flush=True)
    injected = None
    if mode == "inject":
        out = names("--heartbeat-out")[0]
        topic = Topic(participant, dds_topic(out), Heartbeat_, qos=qos(100_000))
        writer = DataWriter(participant, topic, qos=qos(100_000))
        deadline = time.monotonic() + 120.0
        while not writer.get_matched_subscriptions() and time.monotonic() < deadline:
            time.sleep(0.05)
        time.sleep(1.0)  # the hrv node's reader and ours see the same stream from here
        beats, injected = injected_stream(400)
        origin_ns = time.time_ns()
        for index, t, rr in beats:
            stamp = origin_ns + int(round(t * 1e9))
            header = Header_(Time_(stamp // 1_000_000_000, stamp % 1_000_000_000), "")
            hr = 60.0 / rr if rr and math.isfinite(rr) and rr > 0 else float("nan")
            writer.write(Heartbeat_(header, index, t, rr, hr, 120.0, 80.0, 40.0,
                                    3.0, 3.0, 0.0, 0.0, 3.0, 3.0))
        injected["sent"] = len(beats)
        injected["good"] = len(beats) - injected["refused"]
    idle_s = float(names("--until-idle")[0]) if names("--until-idle") else None
    count = int(names("--count")[0]) if names("--count") else None
    beats_expected = int(names("--heartbeats")[0]) if names("--heartbeats") else 0
    wait_for(seconds, idle_s, count, hrv, beats_expected, heartbeats)
    result = {
        "heartbeats": {
            name: [[s.beat_index, s.beat_time_s if math.isfinite(s.beat_time_s) else None,
                    s.rr_interval_s if math.isfinite(s.rr_interval_s) else None,
                    stamp_ns(s.header.stamp)] for s in samples]
            for name, samples in heartbeats.items()
        },
        "hrv": {name: [as_json(s) for s in samples] for name, samples in hrv.items()},
        "injected": injected,
    }
    print(json.dumps(result))


if __name__ == "__main__":
    main()
