"""Reads a sh_cardio map Parquet file with pyarrow and with polars, checks its schema and
metadata, and prints its columns as JSON (floats as float.hex, so the Rust side can compare
bits) for each reader. Used by tests/map_parquet.rs.

    python read_map.py FILE AXIS [AXIS ...]
"""
import json
import sys

import polars as pl
import pyarrow as pa
import pyarrow.parquet as pq

path, axes = sys.argv[1], sys.argv[2:]
STATISTICS = [
    ("seed", pa.uint64()), ("seeds", pa.int32()), ("beats", pa.uint64()),
    ("rr_mean_s", pa.float64()), ("rr_sd_s", pa.float64()), ("rr_min_s", pa.float64()),
    ("rr_max_s", pa.float64()), ("systolic_mean_mmhg", pa.float64()),
    ("diastolic_mean_mmhg", pa.float64()), ("rr_distinct", pa.uint64()), ("period", pa.int32()),
    ("regime", pa.string()), ("regime_agreement", pa.float64()),
    ("rr_mean_across_seeds_sd_s", pa.float64()), ("rr_sd_across_seeds_sd_s", pa.float64()),
    ("failure", pa.string()),
]
expected = [("point_index", pa.uint64())] + [(a, pa.float64()) for a in axes] + STATISTICS

table = pq.read_table(path)
got = [(f.name, f.type) for f in table.schema]
assert got == expected, f"pyarrow schema {got} != {expected}"
assert all(not f.nullable or table.column(f.name).null_count == 0 for f in table.schema)

meta = pq.read_metadata(path).metadata
spec = json.loads(meta[b"sh_cardio.map"])
assert meta[b"sh_cardio.shard"] == b"merged", meta[b"sh_cardio.shard"]
assert meta[b"sh_cardio.version"].decode() == spec["program_version"]
assert [a["params"] for a in spec["grid"]["axes"]] == [a.split("+") for a in axes], spec["grid"]
n_points = 1
for a in spec["grid"]["axes"]:
    n_points *= len(a["values"])
assert table.num_rows == n_points, (table.num_rows, n_points)


def encode(values):
    return [v.hex() if isinstance(v, float) else v for v in values]


frame = pl.read_parquet(path)
polars_types = {
    pa.uint64(): pl.UInt64, pa.int32(): pl.Int32, pa.float64(): pl.Float64, pa.string(): pl.String,
}
assert frame.columns == [name for name, _ in expected], frame.columns
for name, kind in expected:
    assert frame.schema[name] == polars_types[kind], (name, frame.schema[name])

print(json.dumps({
    "pyarrow": {name: encode(table.column(name).to_pylist()) for name, _ in expected},
    "polars": {name: encode(frame[name].to_list()) for name, _ in expected},
    "regimes": sorted(set(frame["regime"].to_list())),
}))
