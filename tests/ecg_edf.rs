//! The EDF+ files `simulate --edf` writes, read back by two readers this project did not write
//! (`pyedflib`, a binding of EDFlib, which refuses a file that breaks the EDF+ rules, and
//! `edfio`; pinned in tests/requirements.txt; tests/interop/ecg_edf_read.py): an EDF+ file
//! with the ECG and the pressure at their rates and units, whole 1-s data records; every sample
//! within the format's quantisation of what was written; an `N` annotation at exactly the time
//! of every model beat the file covers, and no other.

#[path = "ecg_support/mod.rs"]
mod ecg_support;
#[path = "sandbox/mod.rs"]
mod sandbox;

use ecg_support::{make_case_with, python, regimes, Case, ABP_RATE_HZ};
use serde_json::{json, Value};

/// Half an ADC unit (1000 per mV, 100 per mmHg), plus the readers' floating-point scaling.
const ECG_QUANTUM_MV: f64 = 0.5e-3 + 1e-12;
const ABP_QUANTUM_MMHG: f64 = 0.5e-2 + 1e-9;

/// The ECG column of the case's CSV (full precision).
fn ecg_written(case: &Case) -> Vec<f64> {
    std::fs::read_to_string(&case.csv)
        .unwrap()
        .lines()
        .skip(1)
        .map(|line| line.split(',').nth(1).unwrap().parse().unwrap())
        .collect()
}

fn floats(v: &Value) -> Vec<f64> {
    serde_json::from_value(v.clone()).unwrap()
}

fn worst(read: &[f64], written: impl Iterator<Item = f64>) -> f64 {
    read.iter()
        .zip(written)
        .map(|(r, w)| (r - w).abs())
        .fold(0.0, f64::max)
}

fn check(case: &Case, reader: &str, read: &Value) {
    let what = format!("{reader}: {} at {} Hz", case.regime, case.rate_hz);
    let (_, written) = case.edf.as_ref().unwrap();
    let records = written.records;
    assert!(records >= 599, "{what}: {records} records");
    assert_eq!(read["labels"], json!(["ECG", "ABP"]), "{what}");
    assert_eq!(read["units"], json!(["mV", "mmHg"]), "{what}");
    assert_eq!(
        read["rates_hz"],
        json!([case.rate_hz, ABP_RATE_HZ]),
        "{what}"
    );
    assert_eq!(read["records"].as_u64(), Some(records), "{what}");
    assert_eq!(read["record_duration_s"].as_f64(), Some(1.0), "{what}");
    assert_eq!(read["duration_s"].as_f64(), Some(records as f64), "{what}");

    // every sample, where the WFDB record has it: the ECG as the CSV, the pressure as the run
    let ecg = floats(&read["signals"][0]);
    let abp = floats(&read["signals"][1]);
    assert_eq!(ecg.len() as f64, records as f64 * case.rate_hz, "{what}");
    assert_eq!(abp.len() as f64, records as f64 * ABP_RATE_HZ, "{what}");
    let ecg_off = worst(&ecg, ecg_written(case).into_iter());
    assert!(ecg_off <= ECG_QUANTUM_MV, "{what}: ECG off by {ecg_off} mV");
    assert!(ecg_off > 1e-6, "{what}: {ecg_off}: quantised values");
    let abp_off = worst(&abp, case.run.samples.iter().map(|s| s.pressure_mmhg));
    assert!(
        abp_off <= ABP_QUANTUM_MMHG,
        "{what}: ABP off by {abp_off} mmHg"
    );

    // an N at every model beat inside the file, at its sample's time, and nothing else
    let onsets = floats(&read["annotations"]["onset_s"]);
    let expected: Vec<i64> = case
        .beats
        .iter()
        .map(|b| case.r_sample(b))
        .filter(|&s| (s as f64) < records as f64 * case.rate_hz)
        .collect();
    assert!(expected.len() > 500, "{what}: {} beats", expected.len());
    assert_eq!(written.annotations, expected.len() as u64, "{what}");
    let samples: Vec<i64> = onsets
        .iter()
        .map(|t| (t * case.rate_hz).round() as i64)
        .collect();
    assert_eq!(samples, expected, "{what}: annotations");
    for (t, s) in onsets.iter().zip(&expected) {
        let exact = *s as f64 / case.rate_hz;
        assert!((t - exact).abs() < 1e-7, "{what}: onset {t} for sample {s}");
    }
    assert!(read["annotations"]["text"]
        .as_array()
        .unwrap()
        .iter()
        .all(|t| t == "N"));
}

#[test]
fn edf_plus_reads_back_in_two_readers_with_every_sample_and_an_n_at_every_model_beat() {
    let dir = tempfile::tempdir().unwrap();
    let regimes = regimes();
    let cases = [
        make_case_with(dir.path(), regimes[1].0, &regimes[1].1, 500.0, 0.05, true),
        make_case_with(dir.path(), regimes[2].0, &regimes[2].1, 250.0, 0.0, true),
    ];
    let files: Vec<String> = cases
        .iter()
        .map(|c| c.edf.as_ref().unwrap().0.display().to_string())
        .collect();
    let read = python("tests/interop/ecg_edf_read.py", &json!({ "files": files }));
    assert_eq!(read.len(), cases.len());
    for (case, read) in cases.iter().zip(&read) {
        let edflib = &read["pyedflib"];
        assert_eq!(edflib["filetype"], "EDF+", "EDFlib reads it as EDF+");
        check(case, "pyedflib", edflib);
        check(case, "edfio", &read["edfio"]);
        // the identification: EDF+ subfields (EDFlib shows their underscores as spaces)
        let name = format!(
            "test case {}_{}hz_{}uv",
            case.regime,
            case.rate_hz,
            (case.noise_mv * 1000.0).round()
        );
        assert_eq!(edflib["patient_name"], name.replace('_', " ").as_str());
        assert_eq!(
            read["edfio"]["patient_name"],
            name.replace(' ', "_").as_str()
        );
        assert_eq!(read["edfio"]["equipment"], "sh_cardio_tests");
        assert_eq!(edflib["transducers"], json!(["synthetic ECG", "model ABP"]));
        // the two readers see the same values
        for k in 0..2 {
            let a = floats(&edflib["signals"][k]);
            let b = floats(&read["edfio"]["signals"][k]);
            assert_eq!(a.len(), b.len());
            let off = worst(&a, b.into_iter());
            assert!(off < 1e-9, "signal {k}: the readers differ by {off}");
        }
    }
}
