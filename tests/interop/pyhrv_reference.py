"""pyHRV's HRV values for RR windows, the reference tests/hrv_pyhrv.rs compares against.

Reads JSON on stdin: {"windows": [{"rri_ms": [...]}, ...]} and prints one JSON object per
window (a list), with pyHRV 0.5.0's own outputs under the names of sh_cardio's `HrvMetrics`
fields where the quantity is the same one, and `pyhrv_*` names where it is pyHRV's own. pyHRV
takes NN intervals only (no onset times): a removed beat is not a gap for it, its time axis is
the running sum of the intervals.

Every value is what pyHRV's public functions return with their defaults:
  - time domain: `nni_parameters`, `sdnn`, `rmssd`, `sdsd`, `nn50`, `nn20`, `hr_parameters`;
  - Poincaré: `poincare` (SD1, SD2, SD1/SD2);
  - `sample_entropy` (nolds.sampen, dim 2, r = 0.2·std(nn, ddof=-1));
  - `dfa` (nolds.dfa, α1 over 4-16 beats, α2 over 17-64, tiling boxes, RANSAC fit of the
    log-log points). RANSAC draws random subsets from numpy's global generator, so it is seeded
    before every window (`RANSAC_SEED`) and the output does not change between runs. The
    least-squares slope through the same log-log points (what a plain fit gives, and what
    sh_cardio fits) is reported too, as `pyhrv_dfa_alpha{1,2}_lstsq`;
  - `welch_psd` (4 Hz cubic `interp1d`, mean removed, Hamming window, nperseg = nfft = 4096,
    which SciPy cuts to the signal's length below 300 s: one periodogram, zero-padded) and
    `lomb_psd` (256 frequencies 0-0.41 Hz), both in their default `mode="normal"` without
    showing the figure. Band powers, LF/HF, n.u., total and peaks are pyHRV's own.
NaN and ±inf become null.

Runtime shim: none. pyHRV 0.5.0, biosppy 2.2.4, nolds 0.6.2 and spectrum 0.10.0 run on numpy
2.4 / SciPy 1.17 as they are (tests/requirements-nodeps.txt says why they are installed without
their declared dependencies). Only the matplotlib backend is set to Agg before pyHRV imports
pyplot, so that no display is needed.
"""

import json
import math
import os
import sys
import warnings

os.environ["MPLBACKEND"] = "Agg"

import numpy as np  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import nolds  # noqa: E402
import pyhrv.frequency_domain as fd  # noqa: E402
import pyhrv.nonlinear as nl  # noqa: E402
import pyhrv.time_domain as td  # noqa: E402

warnings.simplefilter("ignore")

# Seed of numpy's global generator before each window's DFA (nolds' RANSAC fit draws from it).
RANSAC_SEED = 0


def clean(v):
    v = float(v)
    return v if math.isfinite(v) else None


def bands(prefix, r):
    """pyHRV's frequency parameters of one PSD method (`fft` or `lomb`)."""
    vlf, lf, hf = r[f"{prefix}_abs"]
    lf_nu, hf_nu = r[f"{prefix}_norm"]
    _, lf_peak, hf_peak = r[f"{prefix}_peak"]
    return {
        "vlf_power_ms2": vlf,
        "lf_power_ms2": lf,
        "hf_power_ms2": hf,
        "total_power_ms2": r[f"{prefix}_total"],
        "lf_hf_ratio": r[f"{prefix}_ratio"],
        "lf_nu": lf_nu,
        "hf_nu": hf_nu,
        "lf_peak_hz": lf_peak,
        "hf_peak_hz": hf_peak,
    }


def dfa(nn):
    np.random.seed(RANSAC_SEED)
    r = nl.dfa(nn, show=False)
    plt.close("all")
    out = {"dfa_alpha1": r["dfa_alpha1"], "dfa_alpha2": r["dfa_alpha2"]}
    # the same log-log points, fitted by least squares
    for name, scales in (("1", range(4, 17)), ("2", range(17, 65))):
        try:
            _, (log_n, log_f, _) = nolds.dfa(nn, scales, overlap=False, fit_exp="poly", debug_data=True)
            out[f"pyhrv_dfa_alpha{name}_lstsq"] = np.polyfit(log_n, log_f, 1)[0]
        except ValueError:
            out[f"pyhrv_dfa_alpha{name}_lstsq"] = float("nan")
    return out


def window(rri):
    nn = np.asarray(rri, dtype=float)
    hr = td.hr_parameters(nn)
    p = nl.poincare(nn, show=False)
    plt.close("all")
    out = {
        "mean_rr_ms": td.nni_parameters(nn)["nni_mean"],
        "sdnn_ms": td.sdnn(nn)["sdnn"],
        "rmssd_ms": td.rmssd(nn)["rmssd"],
        "sdsd_ms": td.sdsd(nn)["sdsd"],
        "pnn50_percent": td.nn50(nn)["pnn50"],
        "pnn20_percent": td.nn20(nn)["pnn20"],
        "mean_hr_bpm": hr["hr_mean"],
        "sd_hr_bpm": hr["hr_std"],
        "sd1_ms": p["sd1"],
        "sd2_ms": p["sd2"],
        # pyHRV's own `sd_ratio` is SD2/SD1
        "sd1_sd2_ratio": p["sd1"] / p["sd2"],
        "sample_entropy": nl.sample_entropy(nn)["sampen"],
    }
    out.update(dfa(nn))
    welch = fd.welch_psd(nn, show=False)
    plt.close("all")
    out.update(bands("fft", welch))
    lomb = fd.lomb_psd(nn, show=False)
    plt.close("all")
    # normalised Lomb-Scargle powers (scaled by 1e6), not ms²
    out.update({f"pyhrv_lomb_{k.replace('_ms2', '')}": v for k, v in bands("lomb", lomb).items()})
    return {k: clean(v) for k, v in out.items()}


def main():
    request = json.load(sys.stdin)
    json.dump([window(w["rri_ms"]) for w in request["windows"]], sys.stdout)


if __name__ == "__main__":
    main()
