"""Reads WFDB records back with the `wfdb` package (tests/ecg_wfdb.rs).

stdin: {"records": ["DIR/NAME", ...]}; stdout: one JSON object per record with what
`wfdb.rdrecord` (multi-frequency, smooth_frames=False) and `wfdb.rdann` return: rates, names,
units, samples per frame, header checksums, the checksum of the digital samples read, every
physical sample of every signal, and the annotations (sample, symbol) with their time resolution.
"""
import json
import sys

import numpy as np
import wfdb


def read(path):
    rec = wfdb.rdrecord(path, smooth_frames=False, physical=True)
    digital = wfdb.rdrecord(path, smooth_frames=False, physical=False)
    ann = wfdb.rdann(path, "atr")
    return {
        "fs": float(rec.fs),
        "sig_len": int(rec.sig_len),
        "sig_name": list(rec.sig_name),
        "units": list(rec.units),
        "samps_per_frame": [int(n) for n in rec.samps_per_frame],
        "header_checksum": [int(c) for c in rec.checksum],
        "read_checksum": [
            int(((int(np.sum(d.astype(np.int64))) + 32768) % 65536) - 32768)
            for d in digital.e_d_signal
        ],
        # WFDB's invalid sample reads as NaN: null in JSON
        "signals": [[None if np.isnan(v) else float(v) for v in s] for s in rec.e_p_signal],
        "ann_fs": float(ann.fs),
        "ann_sample": [int(s) for s in ann.sample],
        "ann_symbol": list(ann.symbol),
    }


request = json.load(sys.stdin)
json.dump([read(path) for path in request["records"]], sys.stdout)
