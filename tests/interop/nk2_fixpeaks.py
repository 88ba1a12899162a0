"""NeuroKit2 reference for tests/hrv_artefacts.rs: Lipponen & Tarvainen (2019) artefact
detection and correction as `nk.signal_fixpeaks(method="kubios")` does it.

Usage: python nk2_fixpeaks.py CASES.json OUT.json

CASES.json: {"sampling_rate": 1000, "cases": [{"name": str, "rr_ms": [...], "time_s": [...]}]}
(time_s may be null: then the onsets are the running sum of rr_ms, as intervals_to_peaks does).

OUT.json, per case:
  first        one detection pass (the private `_find_artifacts`) on the bare intervals'
               peaks, nk.intervals_to_peaks(rr_ms): indices per class ("ectopic", "missed",
               "extra", "longshort"); peak index k is beat k - 1, 0 the leading peak
  subspaces    that pass's rr, drrs, mrrs, s12, s22, as float64 bit patterns
  peaks        the peaks of the timed series, nk.intervals_to_peaks(rr_ms, time_s)
  clean        signal_fixpeaks(peaks, sampling_rate, iterative=True, method="kubios")
  last         the artefact indices signal_fixpeaks returns (its last applied pass)
"""

import json
import sys

import neurokit2 as nk
import numpy as np
from neurokit2.signal.signal_fixpeaks import _find_artifacts

CLASSES = ("ectopic", "missed", "extra", "longshort")


def bits(values):
    """float64 values as their IEEE bit patterns (u64): exact through any JSON parser."""
    return [int(b) for b in np.asarray(values, dtype=np.float64).view(np.uint64)]


def run(case, sampling_rate):
    rr_ms = np.asarray(case["rr_ms"], dtype=float)
    bare = nk.intervals_to_peaks(rr_ms, sampling_rate=sampling_rate)
    first, sub = _find_artifacts(bare, sampling_rate=sampling_rate)
    time_s = case.get("time_s")
    if time_s is None:
        peaks = bare
    else:
        time_s = np.asarray(time_s, dtype=float)
        peaks = nk.intervals_to_peaks(rr_ms, intervals_time=time_s, sampling_rate=sampling_rate)
    info, clean = nk.signal_fixpeaks(peaks, sampling_rate=sampling_rate, iterative=True, method="kubios")
    return {
        "name": case["name"],
        "peaks": [int(p) for p in peaks],
        "first": {c: [int(i) for i in first[c]] for c in CLASSES},
        "subspaces": {k: bits(sub[k]) for k in ("rr", "drrs", "mrrs", "s12", "s22")},
        "clean": [int(p) for p in clean],
        "last": {c: [int(i) for i in info[c]] for c in CLASSES},
    }


def main():
    with open(sys.argv[1]) as f:
        spec = json.load(f)
    rate = spec.get("sampling_rate", 1000)
    out = {"neurokit2": nk.__version__, "cases": [run(c, rate) for c in spec["cases"]]}
    with open(sys.argv[2], "w") as f:
        json.dump(out, f)


if __name__ == "__main__":
    main()
