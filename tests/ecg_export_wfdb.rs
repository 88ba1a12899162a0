//! `sh_cardio export FILE.mcap --wfdb DIR/NAME` on a recording of `blood_pressure` (100 Hz, one
//! message dropped) and `heartbeat`, read back by the `wfdb` package: the pressure at its rate
//! within quantisation, the dropped sample invalid (NaN), an `N` at every beat at 1 ms; an
//! existing record refused and left as it was.

#[path = "ecg_support/mod.rs"]
mod ecg_support;
#[path = "sandbox/mod.rs"]
mod sandbox;

use std::path::Path;
use std::process::Command;

use ecg_support::python;
use serde_json::json;
use sh_cardio::interfaces::{ros2msg_schema, BloodPressure, Heartbeat, RosInterface};
use sh_cardio::model::{Params, Simulation};
use sh_cardio::record::profile::serialize_cdr;
use sh_cardio::record::writer::WriterOptions;
use sh_cardio::record::{QosProfile, Ros2Writer, TopicSpec};

const RATE_HZ: f64 = 100.0;
const DROPPED: usize = 1234;

/// Writes 60 s of the model as the node records it; returns (pressure samples, beat times).
fn write_recording(path: &Path) -> (Vec<(f64, f64)>, Vec<f64>) {
    let mut writer = Ros2Writer::new(
        std::fs::File::create(path).unwrap(),
        WriterOptions::default(),
    )
    .unwrap();
    let topic = |name: &str, ty: String, schema: String| {
        TopicSpec::new(name, ty, schema, QosProfile::default())
    };
    let bp = writer
        .add_topic(&topic(
            "blood_pressure",
            BloodPressure::TYPE.ros_name(),
            ros2msg_schema::<BloodPressure>(),
        ))
        .unwrap();
    let hb = writer
        .add_topic(&topic(
            "heartbeat",
            Heartbeat::TYPE.ros_name(),
            ros2msg_schema::<Heartbeat>(),
        ))
        .unwrap();
    let mut sim = Simulation::new(Params::default(), 1).unwrap();
    let (mut pressures, mut beats) = (Vec::new(), Vec::new());
    for step in 1..=60_000u64 {
        let beat = sim.step().unwrap();
        let ns = step * 1_000_000;
        if let Some(beat) = beat {
            let msg = Heartbeat {
                beat_index: beat.index,
                beat_time_s: beat.t_s,
                rr_interval_s: beat.rr_interval_s,
                ..Heartbeat::default()
            };
            writer
                .write(hb, ns, ns, &serialize_cdr(&msg).unwrap())
                .unwrap();
            beats.push(beat.t_s);
        }
        if step % 10 == 0 {
            let s = sim.sample();
            pressures.push((s.t_s, s.pressure_mmhg));
            if pressures.len() == DROPPED + 1 {
                continue; // a publication the recorder never saw
            }
            let msg = BloodPressure {
                pressure_mmhg: s.pressure_mmhg,
                sim_time_s: s.t_s,
                ..BloodPressure::default()
            };
            writer
                .write(bp, ns, ns, &serialize_cdr(&msg).unwrap())
                .unwrap();
        }
    }
    writer.finish().unwrap();
    (pressures, beats)
}

fn export(dir: &Path) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_sh_cardio"))
        .current_dir(dir)
        .args(["export", "run.mcap", "--wfdb", "out/run"])
        .output()
        .unwrap()
}

#[test]
fn a_recording_exports_its_pressure_and_beats_as_a_record_wfdb_reads() {
    let dir = tempfile::tempdir().unwrap();
    let (pressures, beats) = write_recording(&dir.path().join("run.mcap"));
    std::fs::create_dir(dir.path().join("out")).unwrap();
    let out = export(dir.path());
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let record = dir.path().join("out/run").display().to_string();
    let read = python(
        "tests/interop/ecg_wfdb_read.py",
        &json!({ "records": [record] }),
    );
    let read = &read[0];
    assert_eq!(read["fs"].as_f64(), Some(RATE_HZ));
    assert_eq!(read["sig_name"], json!(["ABP"]));
    assert_eq!(read["header_checksum"], read["read_checksum"]);
    let abp: Vec<Option<f64>> = serde_json::from_value(read["signals"][0].clone()).unwrap();
    assert_eq!(abp.len(), pressures.len());
    for (i, (value, (_, mmhg))) in abp.iter().zip(&pressures).enumerate() {
        match value {
            None => assert_eq!(i, DROPPED, "only the dropped sample is invalid"),
            Some(v) => assert!(
                (v - mmhg).abs() <= 0.005 + 1e-9,
                "sample {i}: {v} vs {mmhg}"
            ),
        }
    }
    assert!(abp[DROPPED].is_none());
    // N at every beat after the first pressure sample, in ms since it
    let start = pressures[0].0;
    let expected: Vec<i64> = beats
        .iter()
        .filter(|&&t| t >= start && t < pressures.last().unwrap().0 + 0.01)
        .map(|t| ((t - start) * 1000.0).round() as i64)
        .collect();
    assert_eq!(read["ann_fs"].as_f64(), Some(1000.0));
    let samples: Vec<i64> = serde_json::from_value(read["ann_sample"].clone()).unwrap();
    assert_eq!(samples, expected);
    assert!(samples.len() > 55);

    // a second export onto the same record is refused and changes nothing
    let before: Vec<Vec<u8>> = ["hea", "dat", "atr"]
        .iter()
        .map(|e| std::fs::read(dir.path().join(format!("out/run.{e}"))).unwrap())
        .collect();
    let again = export(dir.path());
    assert!(!again.status.success());
    let stderr = String::from_utf8_lossy(&again.stderr);
    assert!(stderr.contains("run.hea exists"), "{stderr}");
    let after: Vec<Vec<u8>> = ["hea", "dat", "atr"]
        .iter()
        .map(|e| std::fs::read(dir.path().join(format!("out/run.{e}"))).unwrap())
        .collect();
    assert_eq!(before, after);
}
