"""A Cyclone DDS peer of the ward monitor (`sh_cardio hrv --patients`): reads /hrv_summary
(sh_cardio_msgs::msg::dds_::HrvSummary_, transient-local) and every listed patient's `hrv`, and
in one mode is the ward itself, publishing crafted heartbeats.

Modes:
  inject DOMAIN_ID
      publishes three crafted patients on /patient_000..002/heartbeat once the monitor's readers
      have matched: 000 beats at RR 1.0 s (regular), 001 alternates 0.8 / 1.2 s (period 2), 002
      at RR 1.0 s with three bad beats (NaN, negative and zero RR) mixed in. Then waits until the
      latest summary has received every beat of every patient and each patient's window reaches
      its last scheduled update.
  listen DOMAIN_ID MIN_WINDOW_END_S NAMESPACE...
      waits until the latest summary covers every NAMESPACE with a window ending at or after
      MIN_WINDOW_END_S of source time (a real ward, past its transient).

Every wait is for a condition with a generous deadline. Prints one JSON object:
  {"summary": {field: value, ...} (the latest), "summaries": count, "hrv": {ns: [last hrv]},
   "injected": {ns: {"sent": n, "refused": k, "last_time_s": t}} or null, "complete": bool}
NaN is printed as null. CYCLONEDDS_URI must keep Cyclone on loopback (the Rust test sets it).
"""

import json
import math
import os
import sys
import time
from dataclasses import dataclass, fields

from cyclonedds.domain import DomainParticipant
from cyclonedds.idl import IdlStruct
from cyclonedds.idl.annotations import final
from cyclonedds.idl.types import float64, sequence, uint32, uint64
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic

from hrv_peer import Collect, Header_, Heartbeat_, HrvMetrics_, Time_, as_json, qos
from ward_peer import latched  # reliable, transient-local, depth 1: as /cohort, so /hrv_summary

MSG_DIR = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "msg", "msg")
DEADLINE_S = 180.0
BEATS = 130
UPDATE_PERIOD_S = 5.0


@dataclass
@final
class HrvSummary_(IdlStruct, typename="sh_cardio_msgs::msg::dds_::HrvSummary_"):
    header: Header_
    patients: uint32
    regular: uint32
    periodic: uint32
    irregular: uint32
    awaiting: uint32
    refusing: uint32
    patient_namespace: sequence[str]
    patient_regime: sequence[str]
    patient_rr_distinct: sequence[uint32]
    patient_window_end_s: sequence[float64]
    patient_beats_used: sequence[uint32]
    patient_mean_hr_bpm: sequence[float64]
    patient_sdnn_ms: sequence[float64]
    patient_rmssd_ms: sequence[float64]
    patient_beats_received: sequence[uint64]
    patient_beats_refused: sequence[uint64]
    patient_beats_missing: sequence[uint64]
    patient_source_restarts: sequence[uint32]


def check_against_msg_file():
    """The fields above are those of msg/msg/HrvSummary.msg, in order (fails loudly on drift)."""
    with open(os.path.join(MSG_DIR, "HrvSummary.msg"), encoding="utf-8") as f:
        names = [line.split("#")[0].split()[1] for line in f if line.split("#")[0].strip()]
    ours = [f.name for f in fields(HrvSummary_)]
    if names != ours:
        raise SystemExit(f"HrvSummary_ drifted from HrvSummary.msg: {ours} != {names}")


def summary_json(s):
    out = {}
    for f in fields(s):
        value = getattr(s, f.name)
        if isinstance(value, Header_):
            continue
        if isinstance(value, list):
            value = [None if isinstance(v, float) and not math.isfinite(v) else v for v in value]
        out[f.name] = value
    return out


def crafted():
    """(namespace, [(beat_index, beat_time_s, rr_s)], refused) of the three crafted patients."""
    out = []
    for k, pattern in enumerate(("regular", "alternating", "refusing")):
        beats, t, refused = [], 0.0, 0
        for i in range(BEATS):
            rr = (0.8 if i % 2 == 0 else 1.2) if pattern == "alternating" else 1.0
            t += rr
            beats.append((len(beats), t, rr))
            if pattern == "refusing" and i in (20, 40, 60):
                bad = {20: float("nan"), 40: -1.0, 60: 0.0}[i]
                beats.append((len(beats), t + 0.5, bad))
                refused += 1
                t += 0.5
        out.append((f"/patient_{k:03}", beats, refused))
    return out


def main():
    check_against_msg_file()
    mode, domain_id = sys.argv[1], int(sys.argv[2])
    participant = DomainParticipant(domain_id)
    summaries = []
    summary_reader = DataReader(
        participant, Topic(participant, "rt/hrv_summary", HrvSummary_), latched(), listener=Collect(summaries)
    )
    if mode == "inject":
        streams = crafted()
        namespaces = [ns for ns, _, _ in streams]
        min_end = None
    else:
        min_end, namespaces, streams = float(sys.argv[3]), sys.argv[4:], []
    hrv = {ns: [] for ns in namespaces}
    hrv_readers = [
        DataReader(participant, Topic(participant, f"rt{ns}/hrv", HrvMetrics_), qos(1000), listener=Collect(hrv[ns]))
        for ns in namespaces
    ]
    deadline = time.monotonic() + DEADLINE_S
    injected = None
    if streams:
        writers = {
            ns: DataWriter(participant, Topic(participant, f"rt{ns}/heartbeat", Heartbeat_), qos(1000))
            for ns, _, _ in streams
        }
        # Both directions: the monitor's heartbeat readers matched (ours know them) and its hrv
        # writers matched (our readers know them). Each side learns of the other on its own, so
        # the monitor may still not know our hrv readers; a volatile writer never sends a reader
        # what it wrote before it knew it, and the first update follows the sixth beat, a few
        # ms into the burst. The second's settle lets the monitor's side catch up (as the
        # other peers that write, hrv_peer.py and ecg_hrv_peer.py, do).
        while time.monotonic() < deadline and not (
            all(w.get_matched_subscriptions() for w in writers.values())
            and all(r.get_matched_publications() for r in hrv_readers)
        ):
            time.sleep(0.05)
        time.sleep(1.0)
        origin_ns = time.time_ns()
        injected = {}
        for ns, beats, refused in streams:
            for index, t, rr in beats:
                stamp = origin_ns + int(round(t * 1e9))
                header = Header_(Time_(stamp // 1_000_000_000, stamp % 1_000_000_000), "")
                hr = 60.0 / rr if math.isfinite(rr) and rr > 0 else float("nan")
                writers[ns].write(Heartbeat_(header, index, t, rr, hr, 120.0, 80.0, 40.0,
                                             1.65, 1.65, 0.0, 0.0, 1.65, 1.65))
            good = [t for _, t, rr in beats if math.isfinite(rr) and rr > 0]
            # Periodic updates the monitor makes of this stream: one per grid point of
            # UPDATE_PERIOD_S from its first beat up to its last good beat (no stream ends near
            # one, so float rounding cannot move the count).
            due = math.floor((good[-1] - good[0]) / UPDATE_PERIOD_S)
            injected[ns] = {"sent": len(beats), "refused": refused, "last_time_s": good[-1], "updates_due": due}


    def complete():
        if not summaries:
            return False
        s = summaries[-1]
        if list(s.patient_namespace) != namespaces:
            return False
        if injected is not None:
            # The driver notes a beat's update before it takes the next beat, so a summary that
            # has received every beat holds every update.
            return all(
                s.patient_beats_received[k] == injected[ns]["sent"] and len(hrv[ns]) >= injected[ns]["updates_due"]
                for k, ns in enumerate(namespaces)
            )
        return all(math.isfinite(e) and e >= min_end for e in s.patient_window_end_s) and all(
            hrv[ns] for ns in namespaces
        )

    while time.monotonic() < deadline and not complete():
        time.sleep(0.05)
    done = complete()
    del summary_reader, hrv_readers
    print(json.dumps({
        "summary": summary_json(summaries[-1]) if summaries else None,
        "summaries": len(summaries),
        "hrv": {ns: as_json(v[-1]) if v else None for ns, v in hrv.items()},
        "hrv_count": {ns: len(v) for ns, v in hrv.items()},
        "injected": injected,
        "complete": done,
    }))


if __name__ == "__main__":
    main()
