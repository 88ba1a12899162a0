"""R-peak detection, HRV and delineation of WFDB records by tools this project did not write
(tests/ecg_detect.rs): NeuroKit2 0.3.0 (`ecg_clean` + `ecg_peaks` with several of its
detectors, `hrv_time`, `ecg_delineate`) and wfdb's XQRS.

stdin: {"cases": [{"record": "DIR/NAME", "delineate_s": S or null, "edge_s": S,
"detectors": [...] (optional: a subset of DETECTORS and "xqrs"; default all)}, ...]}.
stdout: one JSON object per case: {"fs", "peaks": {detector: [sample, ...]},
"hrv": {"sdnn_ms", "rmssd_ms"} (NeuroKit2's, from its default detector's peaks, without those in
the last edge_s of the record, where a QRS cut by the record's end can show a peak that is not
its R),
"waves": {ECG_P_Onsets: [...], ...} (dwt delineation of the first S seconds, null for NaN)}.
"""
import json
import sys
import warnings

import numpy as np
import neurokit2 as nk
import wfdb
import wfdb.processing

warnings.filterwarnings("ignore")

# NeuroKit2 detectors run after NeuroKit2's default cleaning (0.5 Hz high-pass, 50 Hz notch)
DETECTORS = ["neurokit", "martinez2004", "rodrigues2021", "pantompkins1985"]


def case(spec):
    rec = wfdb.rdrecord(spec["record"], smooth_frames=False, channel_names=["ECG"])
    ann = wfdb.rdann(spec["record"], "atr")
    fs = float(ann.fs)
    ecg = np.asarray(rec.e_p_signal[0], dtype=float)
    clean = nk.ecg_clean(ecg, sampling_rate=fs)
    wanted = spec.get("detectors") or DETECTORS + ["xqrs"]
    peaks = {}
    for method in DETECTORS:
        if method in wanted or method == "neurokit":  # neurokit's peaks give the HRV below
            _, info = nk.ecg_peaks(clean, sampling_rate=fs, method=method)
            peaks[method] = [int(p) for p in info["ECG_R_Peaks"]]
    if "xqrs" in wanted:
        peaks["xqrs"] = [int(p) for p in wfdb.processing.xqrs_detect(ecg, fs=fs, verbose=False)]
    last = len(ecg) - spec["edge_s"] * fs
    hrv_peaks = np.asarray([p for p in peaks["neurokit"] if p < last])
    hrv = nk.hrv_time(hrv_peaks, sampling_rate=fs)
    out = {
        "fs": fs,
        "peaks": peaks,
        "hrv": {
            "sdnn_ms": float(hrv["HRV_SDNN"].iloc[0]),
            "rmssd_ms": float(hrv["HRV_RMSSD"].iloc[0]),
        },
        "waves": None,
    }
    if spec.get("delineate_s"):
        n = int(spec["delineate_s"] * fs)
        rpeaks = [p for p in peaks["neurokit"] if p < n]
        _, waves = nk.ecg_delineate(clean[:n], {"ECG_R_Peaks": rpeaks}, sampling_rate=fs, method="dwt")
        out["waves"] = {
            "ECG_R_Peaks": rpeaks,
            **{
                k: [None if (v is None or np.isnan(v)) else int(v) for v in vals]
                for k, vals in waves.items()
            },
        }
    return out


request = json.load(sys.stdin)
json.dump([case(c) for c in request["cases"]], sys.stdout)
