//! The WFDB records `simulate --wfdb` writes, read back by the `wfdb` package (PyPI, pinned in
//! tests/requirements.txt; tests/interop/ecg_wfdb_read.py): the header's rates, names, units
//! and checksums; every ECG and pressure sample within the format's quantisation of what was
//! written; an `N` annotation at exactly the sample of every model beat.

#[path = "ecg_support/mod.rs"]
mod ecg_support;
#[path = "sandbox/mod.rs"]
mod sandbox;

use ecg_support::{make_case, python, regimes, Case, ABP_RATE_HZ};
use serde_json::{json, Value};

/// Half an ADC unit: 1000 units per mV (ECG), 100 per mmHg (ABP); plus rounding of the reader's
/// `(d − baseline)/gain` in floating point.
const ECG_QUANTUM_MV: f64 = 0.5e-3 + 1e-12;
const ABP_QUANTUM_MMHG: f64 = 0.5e-2 + 1e-9;

fn ecg_csv(case: &Case) -> Vec<(f64, f64, Option<u64>)> {
    std::fs::read_to_string(&case.csv)
        .unwrap()
        .lines()
        .skip(1)
        .map(|line| {
            let mut cells = line.split(',');
            let t: f64 = cells.next().unwrap().parse().unwrap();
            let v: f64 = cells.next().unwrap().parse().unwrap();
            let beat = cells
                .next()
                .filter(|c| !c.is_empty())
                .map(|c| c.parse().unwrap());
            (t, v, beat)
        })
        .collect()
}

fn check(case: &Case, read: &Value) {
    let what = format!("{} at {} Hz", case.regime, case.rate_hz);
    let spf = (case.rate_hz / ABP_RATE_HZ) as u64;
    assert_eq!(read["fs"].as_f64(), Some(ABP_RATE_HZ), "{what}: frame rate");
    assert_eq!(read["sig_name"], json!(["ECG", "ABP"]), "{what}");
    assert_eq!(read["units"], json!(["mV", "mmHg"]), "{what}");
    assert_eq!(read["samps_per_frame"], json!([spf, 1]), "{what}");
    assert_eq!(
        read["header_checksum"], read["read_checksum"],
        "{what}: checksums"
    );
    let frames = read["sig_len"].as_u64().unwrap();
    let ecg: Vec<f64> = serde_json::from_value(read["signals"][0].clone()).unwrap();
    let abp: Vec<f64> = serde_json::from_value(read["signals"][1].clone()).unwrap();
    assert_eq!(ecg.len() as u64, frames * spf, "{what}");
    assert_eq!(abp.len() as u64, frames, "{what}");

    // the ECG: what the CSV holds (full precision), sample for sample
    let written = ecg_csv(case);
    assert!(written.len() >= ecg.len() && written.len() < ecg.len() + spf as usize);
    let worst = ecg
        .iter()
        .zip(&written)
        .map(|(r, w)| (r - w.1).abs())
        .fold(0.0, f64::max);
    assert!(worst <= ECG_QUANTUM_MV, "{what}: ECG off by {worst} mV");
    assert!(
        worst > 1e-6,
        "{what}: {worst} — the values must have been quantised"
    );
    // the pressure: the run's samples at the same steps
    let abp_written = &case.run.samples;
    assert!(abp_written.len() >= abp.len());
    let worst = abp
        .iter()
        .zip(abp_written)
        .map(|(r, s)| (r - s.pressure_mmhg).abs())
        .fold(0.0, f64::max);
    assert!(worst <= ABP_QUANTUM_MMHG, "{what}: ABP off by {worst} mmHg");

    // annotations: N at every model beat's sample, at the ECG's resolution
    assert_eq!(read["ann_fs"].as_f64(), Some(case.rate_hz), "{what}");
    let samples: Vec<i64> = serde_json::from_value(read["ann_sample"].clone()).unwrap();
    let expected: Vec<i64> = case.beats.iter().map(|b| case.r_sample(b)).collect();
    assert_eq!(samples, expected, "{what}: annotations");
    assert!(expected.len() > 500, "{what}: {} beats", expected.len());
    assert!(read["ann_symbol"]
        .as_array()
        .unwrap()
        .iter()
        .all(|s| s == "N"));
    // and the CSV marks the same samples with the beat indices
    let marked: Vec<u64> = written.iter().filter_map(|w| w.2).collect();
    let indices: Vec<u64> = case.beats.iter().map(|b| b.index).collect();
    assert_eq!(
        marked[..indices.len()],
        indices[..],
        "{what}: CSV R-peak column"
    );
}

#[test]
fn wfdb_reads_back_every_sample_within_quantisation_and_an_n_at_every_model_beat() {
    let dir = tempfile::tempdir().unwrap();
    let regimes = regimes();
    let cases = [
        make_case(dir.path(), regimes[1].0, &regimes[1].1, 500.0, 0.05),
        make_case(dir.path(), regimes[2].0, &regimes[2].1, 250.0, 0.0),
        make_case(dir.path(), regimes[0].0, &regimes[0].1, 125.0, 0.0),
    ];
    let records: Vec<String> = cases
        .iter()
        .map(|c| c.record.display().to_string())
        .collect();
    let read = python(
        "tests/interop/ecg_wfdb_read.py",
        &json!({ "records": records }),
    );
    assert_eq!(read.len(), cases.len());
    for (case, read) in cases.iter().zip(&read) {
        check(case, read);
    }
}
