"""Reads EDF+ files back with two readers this project did not write (tests/ecg_edf.rs):
`pyedflib` (a binding of EDFlib, which checks a file against the EDF+ rules and refuses one
that breaks them) and `edfio`.

stdin: {"files": ["PATH.edf", ...]}; stdout: per file {"pyedflib": {...}, "edfio": {...}}, each
with the file type (pyedflib), the signals' labels, rates, units, transducers, the data-record
layout, the header's identification, every physical sample of every signal, and the annotations
(onset s, text, duration) as the reader returns them.
"""
import json
import sys

import edfio
import pyedflib


def with_pyedflib(path):
    f = pyedflib.EdfReader(path)
    try:
        n = f.signals_in_file
        onsets, durations, texts = f.readAnnotations()
        return {
            "filetype": {pyedflib.FILETYPE_EDFPLUS: "EDF+", pyedflib.FILETYPE_EDF: "EDF"}.get(
                f.filetype, str(f.filetype)
            ),
            "labels": f.getSignalLabels(),
            "rates_hz": [float(f.getSampleFrequency(i)) for i in range(n)],
            "units": [f.getPhysicalDimension(i) for i in range(n)],
            "transducers": [f.getTransducer(i) for i in range(n)],
            "duration_s": float(f.getFileDuration()),
            "records": int(f.datarecords_in_file),
            "record_duration_s": float(f.datarecord_duration),
            "patient_name": f.getPatientName(),
            "equipment": f.getEquipment(),
            "signals": [[float(v) for v in f.readSignal(i)] for i in range(n)],
            "annotations": {
                "onset_s": [float(o) for o in onsets],
                "text": [str(t) for t in texts],
                # -1: no duration given
                "duration_s": [float(d) for d in durations],
            },
        }
    finally:
        f.close()


def with_edfio(path):
    edf = edfio.read_edf(path)
    return {
        "labels": [s.label for s in edf.signals],
        "rates_hz": [float(s.sampling_frequency) for s in edf.signals],
        "units": [s.physical_dimension for s in edf.signals],
        "duration_s": float(edf.duration),
        "records": int(edf.num_data_records),
        "record_duration_s": float(edf.data_record_duration),
        "patient_name": edf.patient.name,
        "equipment": edf.recording.equipment_code,
        "signals": [[float(v) for v in s.data] for s in edf.signals],
        "annotations": {
            "onset_s": [float(a.onset) for a in edf.annotations],
            "text": [a.text for a in edf.annotations],
            "duration_s": [None if a.duration is None else float(a.duration) for a in edf.annotations],
        },
    }


request = json.load(sys.stdin)
json.dump(
    [{"pyedflib": with_pyedflib(p), "edfio": with_edfio(p)} for p in request["files"]],
    sys.stdout,
)
