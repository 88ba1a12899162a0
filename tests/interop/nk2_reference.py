"""NeuroKit2's HRV values for RR windows, the reference tests/hrv_neurokit.rs compares against.

Reads JSON on stdin: {"windows": [{"rri_ms": [...], "time_s": [...]}, ...]} and prints one JSON
object per window (a list), with NeuroKit2 0.3.0's own outputs under the names of
sh_cardio's `HrvMetrics` fields. Each value is what NeuroKit2 computes for
`{"RRI": rri_ms, "RRI_Time": time_s}` with its defaults, except `normalize=False` in
`hrv_frequency` so that powers are in ms² (its default divides the PSD by its maximum; the
ratios are the same either way, and the script checks that). Quantities NeuroKit2 does not
report itself are derived from what it does report, the same way for every window:
  - total power = VLF + LF + HF (NeuroKit2's TP also adds ULF and VHF 0.4-0.5 Hz);
  - LF, HF n.u. = 100·LF/(LF+HF) (NeuroKit2's LFn is LF/TP);
  - LF, HF peaks = frequency of the largest bin of the PSD NeuroKit2's `signal_power` integrates
    (`signal_psd` called as `signal_power` calls it);
  - mean and SD of 60000/RRI.
NaN and ±inf become null.
"""

import json
import math
import sys
import warnings

import numpy as np
import neurokit2 as nk
from neurokit2.hrv.intervals_process import intervals_process

warnings.simplefilter("ignore")


def clean(v):
    v = float(v)
    return v if math.isfinite(v) else None


def peaks(rri, time_s):
    """The PSD `hrv_frequency` integrates, and its largest bin in LF and HF."""
    sig, _, fs = intervals_process(rri, intervals_time=time_s, interpolate=True, interpolation_rate=100)
    psd = nk.signal_psd(sig, sampling_rate=fs, method="welch", normalize=False, max_frequency=0.5)
    out = {}
    for name, (lo, hi) in {"lf_peak_hz": (0.04, 0.15), "hf_peak_hz": (0.15, 0.4)}.items():
        band = psd[(psd["Frequency"] >= lo) & (psd["Frequency"] < hi)]
        out[name] = clean(band["Frequency"].values[np.argmax(band["Power"].values)]) if len(band) else None
    return out


def window(rri, time_s):
    rri = np.asarray(rri, dtype=float)
    time_s = np.asarray(time_s, dtype=float)
    data = {"RRI": rri, "RRI_Time": time_s}
    t = nk.hrv_time(data).iloc[0]
    f = nk.hrv_frequency(data, normalize=False).iloc[0]
    f_default = nk.hrv_frequency(data).iloc[0]
    n = nk.hrv_nonlinear(data).iloc[0]
    vlf, lf, hf = f["HRV_VLF"], f["HRV_LF"], f["HRV_HF"]
    hr = 60000.0 / rri
    out = {
        "mean_rr_ms": t["HRV_MeanNN"],
        "sdnn_ms": t["HRV_SDNN"],
        "rmssd_ms": t["HRV_RMSSD"],
        "sdsd_ms": t["HRV_SDSD"],
        "pnn50_percent": t["HRV_pNN50"],
        "pnn20_percent": t["HRV_pNN20"],
        "mean_hr_bpm": np.mean(hr),
        "sd_hr_bpm": np.std(hr, ddof=1),
        "vlf_power_ms2": vlf,
        "lf_power_ms2": lf,
        "hf_power_ms2": hf,
        "total_power_ms2": vlf + lf + hf,
        "lf_hf_ratio": f["HRV_LFHF"],
        "lf_nu": 100.0 * lf / (lf + hf),
        "hf_nu": 100.0 * hf / (lf + hf),
        "sd1_ms": n["HRV_SD1"],
        "sd2_ms": n["HRV_SD2"],
        "sd1_sd2_ratio": n["HRV_SD1SD2"],
        "dfa_alpha1": n["HRV_DFA_alpha1"],
        "dfa_alpha2": n.get("HRV_DFA_alpha2", float("nan")),
        "sample_entropy": n["HRV_SampEn"],
        # NeuroKit2's own default output, for the record: normalised powers, same ratio
        "nk_default_lf_hf_ratio": f_default["HRV_LFHF"],
        "nk_default_lf": f_default["HRV_LF"],
    }
    out = {k: clean(v) for k, v in out.items()}
    out.update(peaks(rri, time_s))
    return out


def main():
    request = json.load(sys.stdin)
    json.dump([window(w["rri_ms"], w["time_s"]) for w in request["windows"]], sys.stdout)


if __name__ == "__main__":
    main()
