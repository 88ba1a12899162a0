//! A map's Parquet file as other tools read it: pyarrow and polars (pinned in
//! tests/requirements.txt, in the sandbox's venv) find the documented schema and metadata and
//! the same values, bit for bit, as the Rust reader.

mod sandbox;

use std::process::Command;

use sh_cardio::batch::map::table;

#[test]
fn pyarrow_and_polars_read_the_schema_the_metadata_and_every_value() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("m");
    let status = Command::new(env!("CARGO_BIN_EXE_sh_cardio"))
        .args([
            "map",
            "--x",
            "theta_cna_s=1.5,3",
            "--y",
            "theta_vna_s=0.5,1.65",
        ])
        .args(["--z", "xi_cna_s+xi_vna_s=0,1", "--seeds", "2"])
        .args(["--duration-s", "300", "--transient-s", "100", "--out"])
        .arg(&out)
        .env_remove("SLURM_ARRAY_TASK_ID")
        .output()
        .unwrap();
    assert!(
        status.status.success(),
        "{}",
        String::from_utf8_lossy(&status.stderr)
    );
    let path = out.join("map.parquet");
    let axes = ["theta_cna_s", "theta_vna_s", "xi_cna_s+xi_vna_s"];
    let python = sandbox::python_env();
    let result = python
        .command()
        .arg(sandbox::repo().join("tests/map_support/read_map.py"))
        .arg(&path)
        .args(axes)
        .output()
        .unwrap();
    assert!(
        result.status.success(),
        "read_map.py: {}",
        String::from_utf8_lossy(&result.stderr)
    );
    let read: serde_json::Value = serde_json::from_slice(&result.stdout).unwrap();
    let rows = table::read(&path).unwrap().rows;
    // θ_vNa = 0.5 s with ξ̂ = 1 s is outside the model's domain: invalid rows with NaN too
    assert!(read["regimes"]
        .as_array()
        .unwrap()
        .iter()
        .any(|r| r == "invalid"));
    let hex = |v: f64| float_hex(v);
    for reader in ["pyarrow", "polars"] {
        let columns = &read[reader];
        let column = |name: &str| columns[name].as_array().unwrap().clone();
        assert_eq!(column("point_index").len(), rows.len(), "{reader}");
        for (i, row) in rows.iter().enumerate() {
            assert_eq!(column("point_index")[i], row.point_index, "{reader}");
            assert_eq!(column("seed")[i], row.seed, "{reader}");
            assert_eq!(column("regime")[i], row.regime.as_str(), "{reader}");
            assert_eq!(column("period")[i], row.period, "{reader}");
            for (axis, value) in axes.iter().zip(&row.axis_values) {
                assert_eq!(column(axis)[i], hex(*value).as_str(), "{reader} {axis}");
            }
            for (name, value) in [
                ("rr_mean_s", row.rr_mean_s),
                ("rr_sd_s", row.rr_sd_s),
                ("rr_max_s", row.rr_max_s),
                ("systolic_mean_mmhg", row.systolic_mean_mmhg),
                ("rr_mean_across_seeds_sd_s", row.rr_mean_across_seeds_sd_s),
            ] {
                assert_eq!(
                    column(name)[i],
                    hex(value).as_str(),
                    "{reader} {name} row {i}"
                );
            }
        }
    }
}

/// Python's `float.hex()` of `v`: `0x1.8000000000000p+0` (13 hex digits), `0x0.0p+0`, `nan`.
fn float_hex(v: f64) -> String {
    if v.is_nan() {
        return "nan".into();
    }
    if v.is_infinite() {
        return if v > 0.0 { "inf" } else { "-inf" }.into();
    }
    let sign = if v.is_sign_negative() { "-" } else { "" };
    let bits = v.to_bits();
    let exponent = ((bits >> 52) & 0x7ff) as i64;
    let mantissa = bits & ((1 << 52) - 1);
    if exponent == 0 && mantissa == 0 {
        return format!("{sign}0x0.0p+0");
    }
    let (lead, exp) = if exponent == 0 {
        (0, -1022)
    } else {
        (1, exponent - 1023)
    };
    format!("{sign}0x{lead}.{mantissa:013x}p{exp:+}")
}
