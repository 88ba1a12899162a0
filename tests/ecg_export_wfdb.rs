//! `sh_cardio export FILE.mcap --wfdb DIR/NAME`, read back by the `wfdb` package
//! (`rdrecord(smooth_frames=False)`, `rdann`):
//!
//! * a recording without an `ecg` topic (`blood_pressure` at 100 Hz with one message dropped,
//!   `heartbeat`): the pressure at its rate within quantisation, the dropped sample invalid,
//!   an `N` at every beat at 1 ms; an existing record refused and left as it was;
//! * a recording made as the node makes one (its ECG stream and message conversion): the ECG
//!   at 500 Hz beside the pressure, every sample within half a µV of `samples_mv`, a dropped
//!   block invalid, an `N` on every R peak the blocks mark, which are the recorded heartbeats'
//!   nearest samples; the record ends where the model restarts, or where the ECG's rate
//!   changes, and says so; an ECG rate that is no whole multiple of the pressure's is refused
//!   with both rates, nothing written;
//! * a ward's recording (two patients' namespaces): `--namespace` exports the one asked for
//!   (the first without it), one it lacks is refused by name;
//! * a real node recorded at `time_scale` 10 (over DDS, in the sandbox, domain 80): the
//!   exported ECG is `simulate --wfdb`'s for the same seed and settings, sample for sample in
//!   the record's integers, with the same annotations.

#[path = "ecg_support/mod.rs"]
mod ecg_support;
#[path = "node_support/process.rs"]
mod process;
#[path = "sandbox/mod.rs"]
mod sandbox;

use std::path::Path;
use std::process::Command;
use std::time::Duration;

use ecg_support::python;
use serde_json::{json, Value};
use sh_cardio::ecg::{EcgConfig, Respiration};
use sh_cardio::interfaces::{ros2msg_schema, BloodPressure, Ecg, Heartbeat, RosInterface};
use sh_cardio::model::{Params, Simulation};
use sh_cardio::ports::EcgSettings;
use sh_cardio::record::profile::serialize_cdr;
use sh_cardio::record::writer::{ChannelId, WriterOptions};
use sh_cardio::record::{QosProfile, Ros2Writer, TopicSpec};
use sh_cardio::ros::convert;
use sh_cardio::ros::ecg_stream::EcgStream;

const RATE_HZ: f64 = 100.0;
const DROPPED: usize = 1234;
/// The ECG's rate in the synthetic recordings, Hz.
const ECG_HZ: f64 = 500.0;
/// The ECG block (tick) the recorder never saw.
const DROPPED_BLOCK: usize = 2345;
/// Half an ADC unit of the ECG (1 µV per unit), mV, and of the pressure (0.01 mmHg), mmHg.
const ECG_HALF_UNIT_MV: f64 = 0.0005;
const ABP_HALF_UNIT_MMHG: f64 = 0.005;
/// Floating-point slack on top of half a unit.
const SLACK: f64 = 1e-9;

/// What a synthetic recording holds: pressure samples (model time, mmHg) in publication order
/// (the dropped one included), heartbeat times, and the ECG samples of the first run by index
/// with the beat whose R peak each carries (those of the dropped block marked).
#[derive(Default)]
struct Recorded {
    pressures: Vec<(f64, f64)>,
    beats: Vec<f64>,
    ecg: Vec<EcgRecorded>,
}

#[derive(Clone, Copy)]
struct EcgRecorded {
    mv: f64,
    r_peak: bool,
    dropped: bool,
}

/// How a synthetic recording ends.
#[derive(Clone, Copy, PartialEq)]
enum Ending {
    /// After 60 s, the model restarts and runs 20 s more (ECG flushed first, as the node does).
    Restart,
    /// After 30 s the ECG switches to 250 Hz for the rest of 60 s.
    RateChange,
}

/// The writer and its channels.
struct Recording {
    writer: Ros2Writer<std::fs::File>,
    bp: ChannelId,
    hb: ChannelId,
    ecg: Option<ChannelId>,
}

impl Recording {
    fn new(path: &Path, with_ecg: bool) -> Recording {
        let mut writer = Ros2Writer::new(
            std::fs::File::create(path).unwrap(),
            WriterOptions::default(),
        )
        .unwrap();
        let mut topic = |name: &str, ty: String, schema: String| {
            writer
                .add_topic(&TopicSpec::new(name, ty, schema, QosProfile::default()))
                .unwrap()
        };
        let bp = topic(
            "blood_pressure",
            BloodPressure::TYPE.ros_name(),
            ros2msg_schema::<BloodPressure>(),
        );
        let hb = topic(
            "heartbeat",
            Heartbeat::TYPE.ros_name(),
            ros2msg_schema::<Heartbeat>(),
        );
        let ecg = with_ecg.then(|| topic("ecg", Ecg::TYPE.ros_name(), ros2msg_schema::<Ecg>()));
        Recording {
            writer,
            bp,
            hb,
            ecg,
        }
    }

    fn write<T: serde::Serialize>(&mut self, channel: ChannelId, ns: u64, message: &T) {
        self.writer
            .write(channel, ns, ns, &serialize_cdr(message).unwrap())
            .unwrap();
    }
}

/// Writes `seconds` of a model run as the node records it at real time with 1-ms steps and a
/// 100 Hz tick: beats as they happen, then the pressure and (with `ecg`) the ECG block of the
/// tick. Records what it wrote into `recorded` (the ECG only if `ecg_of_run` is set).
fn write_run(
    rec: &mut Recording,
    ns_offset: u64,
    seconds: u64,
    mut stream: Option<&mut EcgStream>,
    recorded: &mut Recorded,
    ecg_of_run: bool,
    mut at_tick: impl FnMut(u64, &mut Option<&mut EcgStream>),
) -> Simulation {
    let mut sim = Simulation::new(Params::default(), 1).unwrap();
    let mut tick = 0usize;
    for step in 1..=seconds * 1000 {
        let ns = ns_offset + step * 1_000_000;
        if let Some(beat) = sim.step().unwrap() {
            if let Some(s) = stream.as_deref_mut() {
                s.on_beat(&beat).unwrap();
            }
            let msg = convert::heartbeat(&beat, ns as i64);
            rec.write(rec.hb, ns, &msg);
            recorded.beats.push(beat.t_s);
        }
        if step % 10 != 0 {
            continue;
        }
        tick += 1;
        at_tick(step, &mut stream);
        let s = sim.sample();
        recorded.pressures.push((s.t_s, s.pressure_mmhg));
        if recorded.pressures.len() != DROPPED + 1 || ns_offset > 0 {
            let msg = convert::blood_pressure(&s, ns as i64);
            rec.write(rec.bp, ns, &msg);
        }
        let Some(stream) = stream.as_deref_mut() else {
            continue;
        };
        if let Some(block) = stream.take_block(sim.time_s()) {
            let dropped = tick == DROPPED_BLOCK;
            if ecg_of_run {
                record_block(recorded, &block.samples_mv, &block.r_peaks, dropped);
            }
            if !dropped {
                let msg = convert::ecg(block, ns as i64, 0.5);
                rec.write(rec.ecg.unwrap(), ns, &msg);
            }
        }
    }
    sim
}

fn record_block(recorded: &mut Recorded, samples: &[f64], peaks: &[(u32, u64)], dropped: bool) {
    for (k, &mv) in samples.iter().enumerate() {
        recorded.ecg.push(EcgRecorded {
            mv,
            r_peak: peaks.iter().any(|&(o, _)| o as usize == k),
            dropped,
        });
    }
}

fn ecg_settings(rate_hz: f64) -> EcgSettings {
    EcgSettings {
        enabled: true,
        config: EcgConfig {
            sample_rate_hz: rate_hz,
            noise_mv: 0.05,
            ..EcgConfig::default()
        },
        block_s: sh_cardio::ports::DEFAULT_ECG_BLOCK_S,
    }
}

/// 60 s of the model without an ECG topic; returns what was recorded.
fn write_pressure_recording(path: &Path) -> Recorded {
    let mut rec = Recording::new(path, false);
    let mut recorded = Recorded::default();
    write_run(&mut rec, 0, 60, None, &mut recorded, false, |_, _| {});
    rec.writer.finish().unwrap();
    recorded
}

/// A recording with the node's ECG stream, ending as `ending` says.
fn write_ecg_recording(path: &Path, ending: Ending) -> Recorded {
    let mut rec = Recording::new(path, true);
    let mut recorded = Recorded::default();
    let params = Params::default();
    let mut stream = EcgStream::new(ecg_settings(ECG_HZ), 1, Respiration::of(&params)).unwrap();
    let seconds = 60;
    let sim = write_run(
        &mut rec,
        0,
        seconds,
        Some(&mut stream),
        &mut recorded,
        true,
        |step, stream| {
            if ending == Ending::RateChange && step == 30_000 {
                let s = stream.as_deref_mut().unwrap();
                s.apply(ecg_settings(250.0)).unwrap();
            }
        },
    );
    if ending == Ending::Restart {
        // the old run's last samples first, then the new run from t = 0 (index 0)
        let block = stream.finish_run(sim.time_s()).unwrap();
        record_block(&mut recorded, &block.samples_mv, &block.r_peaks, false);
        let ns = seconds * 1_000_000_000 + 1;
        rec.write(rec.ecg.unwrap(), ns, &convert::ecg(block, ns as i64, 0.5));
        stream.restart(1, Respiration::of(&params));
        let mut later = Recorded::default();
        write_run(
            &mut rec,
            ns,
            20,
            Some(&mut stream),
            &mut later,
            false,
            |_, _| {},
        );
    }
    rec.writer.finish().unwrap();
    recorded
}

fn export(dir: &Path, input: &str, record: &str) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_sh_cardio"))
        .current_dir(dir)
        .args(["export", input, "--wfdb", record])
        .output()
        .unwrap()
}

fn exported(dir: &Path, input: &str, record: &str) -> (Value, String) {
    let out = export(dir, input, record);
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "{stderr}");
    let path = dir.join(record).display().to_string();
    let read = python(
        "tests/interop/ecg_wfdb_read.py",
        &json!({ "records": [path] }),
    );
    (read[0].clone(), stderr)
}

fn signal(read: &Value, k: usize) -> Vec<Option<f64>> {
    serde_json::from_value(read["signals"][k].clone()).unwrap()
}

fn ints(v: &Value) -> Vec<i64> {
    serde_json::from_value(v.clone()).unwrap()
}

#[test]
fn a_recording_exports_its_pressure_and_beats_as_a_record_wfdb_reads() {
    let dir = tempfile::tempdir().unwrap();
    let recorded = write_pressure_recording(&dir.path().join("run.mcap"));
    let pressures = &recorded.pressures;
    std::fs::create_dir(dir.path().join("out")).unwrap();
    let (read, _) = exported(dir.path(), "run.mcap", "out/run");
    assert_eq!(read["fs"].as_f64(), Some(RATE_HZ));
    assert_eq!(read["sig_name"], json!(["ABP"]));
    assert_eq!(read["header_checksum"], read["read_checksum"]);
    let abp = signal(&read, 0);
    assert_eq!(abp.len(), pressures.len());
    for (i, (value, (_, mmhg))) in abp.iter().zip(pressures).enumerate() {
        match value {
            None => assert_eq!(i, DROPPED, "only the dropped sample is invalid"),
            Some(v) => assert!(
                (v - mmhg).abs() <= ABP_HALF_UNIT_MMHG + SLACK,
                "sample {i}: {v} vs {mmhg}"
            ),
        }
    }
    assert!(abp[DROPPED].is_none());
    // N at every beat after the first pressure sample, in ms since it
    let start = pressures[0].0;
    let expected: Vec<i64> = recorded
        .beats
        .iter()
        .filter(|&&t| t >= start && t < pressures.last().unwrap().0 + 0.01)
        .map(|t| ((t - start) * 1000.0).round() as i64)
        .collect();
    assert_eq!(read["ann_fs"].as_f64(), Some(1000.0));
    let samples = ints(&read["ann_sample"]);
    assert_eq!(samples, expected);
    assert!(samples.len() > 55);

    // a second export onto the same record is refused and changes nothing
    let before: Vec<Vec<u8>> = ["hea", "dat", "atr"]
        .iter()
        .map(|e| std::fs::read(dir.path().join(format!("out/run.{e}"))).unwrap())
        .collect();
    let again = export(dir.path(), "run.mcap", "out/run");
    assert!(!again.status.success());
    let stderr = String::from_utf8_lossy(&again.stderr);
    assert!(stderr.contains("run.hea exists"), "{stderr}");
    let after: Vec<Vec<u8>> = ["hea", "dat", "atr"]
        .iter()
        .map(|e| std::fs::read(dir.path().join(format!("out/run.{e}"))).unwrap())
        .collect();
    assert_eq!(before, after);
}

/// The ECG and its annotations in `read` are those `recorded`: within half a unit, the
/// dropped block invalid, an `N` on each R-peak sample, each the nearest sample to a recorded
/// heartbeat. Returns the number of R peaks.
fn assert_ecg_is_the_recorded(read: &Value, recorded: &Recorded) -> usize {
    let ecg = signal(read, 0);
    assert!(ecg.len() <= recorded.ecg.len());
    assert!(
        ecg.len() as f64 >= 29.0 * ECG_HZ,
        "{} ECG samples",
        ecg.len()
    );
    for (i, (got, want)) in ecg.iter().zip(&recorded.ecg).enumerate() {
        match got {
            None => assert!(want.dropped, "sample {i} invalid but recorded"),
            Some(v) => {
                assert!(!want.dropped, "sample {i} of the dropped block has {v}");
                assert!(
                    (v - want.mv).abs() <= ECG_HALF_UNIT_MV + SLACK,
                    "sample {i}: {v} vs {}",
                    want.mv
                );
            }
        }
    }
    assert!(
        recorded.ecg.iter().filter(|s| s.dropped).count() >= 5,
        "a block was dropped"
    );
    let marked: Vec<i64> = (0..ecg.len())
        .filter(|&i| recorded.ecg[i].r_peak && !recorded.ecg[i].dropped)
        .map(|i| i as i64)
        .collect();
    let beats: Vec<i64> = recorded
        .beats
        .iter()
        .map(|t| (t * ECG_HZ).round() as i64)
        .filter(|&i| i < ecg.len() as i64 && !recorded.ecg[i as usize].dropped)
        .collect();
    assert_eq!(marked, beats, "the R-peak marks are the heartbeats");
    assert_eq!(read["ann_fs"].as_f64(), Some(ECG_HZ));
    assert_eq!(ints(&read["ann_sample"]), marked);
    let symbols: Vec<String> = serde_json::from_value(read["ann_symbol"].clone()).unwrap();
    assert!(symbols.iter().all(|s| s == "N"));
    marked.len()
}

#[test]
fn a_recorded_ecg_is_exported_at_its_rate_with_its_r_peaks_until_the_model_restarts() {
    let dir = tempfile::tempdir().unwrap();
    let recorded = write_ecg_recording(&dir.path().join("run.mcap"), Ending::Restart);
    let (read, stderr) = exported(dir.path(), "run.mcap", "run");
    assert_eq!(read["fs"].as_f64(), Some(RATE_HZ));
    assert_eq!(read["sig_name"], json!(["ECG", "ABP"]));
    assert_eq!(read["units"], json!(["mV", "mmHg"]));
    assert_eq!(read["samps_per_frame"], json!([5, 1]));
    assert_eq!(read["header_checksum"], read["read_checksum"]);
    // The first run only: 60 s of ECG from sample 0 (30,001 samples, the last in no whole frame).
    assert_eq!(recorded.ecg.len(), 30_001);
    let frames = read["sig_len"].as_u64().unwrap();
    assert_eq!(frames, 6000);
    let peaks = assert_ecg_is_the_recorded(&read, &recorded);
    assert!(peaks > 55, "{peaks} R peaks");
    // Pressure: frame 0 is model time 0, which no tick published; the dropped one invalid.
    let abp = signal(&read, 1);
    assert_eq!(abp.len(), 6000);
    assert!(abp[0].is_none());
    for (k, value) in abp.iter().enumerate().skip(1) {
        let (t, mmhg) = recorded.pressures[k - 1];
        assert!((t * RATE_HZ).round() as usize == k);
        match value {
            None => assert_eq!(k - 1, DROPPED, "frame {k}"),
            Some(v) => assert!((v - mmhg).abs() <= ABP_HALF_UNIT_MMHG + SLACK, "frame {k}"),
        }
    }
    assert!(abp[DROPPED + 1].is_none());
    assert!(
        stderr.contains("the record ends where the model restarted"),
        "{stderr}"
    );
}

/// The names in `dir`, sorted.
fn names(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

/// `sh_cardio export ARGS…` in `dir`.
fn export_with(dir: &Path, args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_sh_cardio"))
        .current_dir(dir)
        .arg("export")
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn the_export_as_edf_plus_holds_the_records_samples_and_beats_in_two_readers() {
    let dir = tempfile::tempdir().unwrap();
    write_ecg_recording(&dir.path().join("run.mcap"), Ending::Restart);
    let both = export_with(
        dir.path(),
        &["run.mcap", "--wfdb", "run", "--edf", "both.edf"],
    );
    let stdout = String::from_utf8_lossy(&both.stdout);
    assert!(
        both.status.success(),
        "{}",
        String::from_utf8_lossy(&both.stderr)
    );
    assert!(
        stdout.contains("wrote EDF+ file both.edf (60 data records of 1 s"),
        "{stdout}"
    );
    let alone = export_with(dir.path(), &["run.mcap", "--edf", "alone.edf"]);
    assert!(alone.status.success());
    let bytes = std::fs::read(dir.path().join("both.edf")).unwrap();
    assert_eq!(
        bytes,
        std::fs::read(dir.path().join("alone.edf")).unwrap(),
        "the EDF+ file is the same with or without the record"
    );
    let record = dir.path().join("run").display().to_string();
    let wfdb = &python(
        "tests/interop/ecg_wfdb_read.py",
        &json!({ "records": [record] }),
    )[0];
    let file = dir.path().join("both.edf").display().to_string();
    let edf = &python("tests/interop/ecg_edf_read.py", &json!({ "files": [file] }))[0];
    assert_eq!(edf["pyedflib"]["filetype"], "EDF+");
    assert_eq!(edf["edfio"]["patient_name"], "sh_cardio_node");
    // 30,001 ECG samples from sample 0 (60.002 s), 6000 pressure frames: 60 whole records
    let records = 60;
    for reader in ["pyedflib", "edfio"] {
        let read = &edf[reader];
        assert_eq!(read["labels"], json!(["ECG", "ABP"]), "{reader}");
        assert_eq!(read["rates_hz"], json!([ECG_HZ, RATE_HZ]), "{reader}");
        assert_eq!(read["records"].as_u64(), Some(records), "{reader}");
        // each sample is the record's; WFDB's invalid ones are EDF's digital minimum
        for (k, invalid) in [(0, -32.768), (1, -77.68)] {
            let in_edf: Vec<f64> = serde_json::from_value(read["signals"][k].clone()).unwrap();
            let in_wfdb = signal(wfdb, k);
            let rate = [ECG_HZ, RATE_HZ][k];
            assert_eq!(in_edf.len() as f64, records as f64 * rate, "{reader} {k}");
            let mut invalids = 0;
            for (i, (e, w)) in in_edf.iter().zip(&in_wfdb).enumerate() {
                let want = w.unwrap_or(invalid);
                invalids += usize::from(w.is_none());
                assert!(
                    (e - want).abs() < 1e-9,
                    "{reader} signal {k} sample {i}: {e} vs {want}"
                );
            }
            assert!(
                invalids >= 1,
                "{reader} signal {k}: the dropped samples are in the file"
            );
        }
        let onsets: Vec<f64> =
            serde_json::from_value(read["annotations"]["onset_s"].clone()).unwrap();
        let ticks: Vec<i64> = onsets.iter().map(|t| (t * ECG_HZ).round() as i64).collect();
        let expected: Vec<i64> = ints(&wfdb["ann_sample"])
            .into_iter()
            .filter(|&s| (s as f64) < records as f64 * ECG_HZ)
            .collect();
        assert!(expected.len() > 55, "{} beats", expected.len());
        assert_eq!(
            ticks, expected,
            "{reader}: an N at every R peak the record annotates"
        );
    }

    // an export onto the EDF+ file is refused by name: the file stays, no record is made
    let again = export_with(
        dir.path(),
        &["run.mcap", "--wfdb", "other", "--edf", "both.edf"],
    );
    assert!(!again.status.success());
    let stderr = String::from_utf8_lossy(&again.stderr);
    assert!(
        stderr.contains("both.edf exists: an EDF+ file is never overwritten"),
        "{stderr}"
    );
    assert_eq!(std::fs::read(dir.path().join("both.edf")).unwrap(), bytes);
    let names = names(dir.path());
    assert_eq!(
        names,
        [
            "alone.edf",
            "both.edf",
            "run.atr",
            "run.dat",
            "run.hea",
            "run.mcap"
        ]
    );
}

/// One patient of [`write_ward_recording`]: (model time s, mmHg) per tick, beat times s.
#[derive(Clone, Default)]
struct PatientRun {
    pressures: Vec<(f64, f64)>,
    beats: Vec<f64>,
}

/// A ward's recording: `/patient_000` and `/patient_001` (the printed defaults, and
/// θ_cNa = 3 s), `blood_pressure` and `heartbeat` each, 30 s at 100 Hz, interleaved tick by
/// tick as the ward's recorder writes them. Returns what each patient's topics hold.
fn write_ward_recording(path: &Path) -> Vec<PatientRun> {
    let mut writer = Ros2Writer::new(
        std::fs::File::create(path).unwrap(),
        WriterOptions::default(),
    )
    .unwrap();
    let mut channels = Vec::new();
    let mut sims = Vec::new();
    for (k, theta) in [(0, 2.0), (1, 3.0)] {
        let ns = format!("/patient_{k:03}");
        let mut topic = |name: &str, ty: String, schema: String| {
            writer
                .add_topic(&TopicSpec::new(
                    format!("{ns}/{name}"),
                    ty,
                    schema,
                    QosProfile::default(),
                ))
                .unwrap()
        };
        let bp = topic(
            "blood_pressure",
            BloodPressure::TYPE.ros_name(),
            ros2msg_schema::<BloodPressure>(),
        );
        let hb = topic(
            "heartbeat",
            Heartbeat::TYPE.ros_name(),
            ros2msg_schema::<Heartbeat>(),
        );
        channels.push((bp, hb));
        let params = Params {
            theta_cna_s: theta,
            ..Params::default()
        };
        sims.push(Simulation::new(params, 1 + k).unwrap());
    }
    let mut out = vec![PatientRun::default(); 2];
    for step in 1..=30_000u64 {
        let ns = step * 1_000_000;
        for (k, sim) in sims.iter_mut().enumerate() {
            let (bp, hb) = channels[k];
            if let Some(beat) = sim.step().unwrap() {
                let msg = serialize_cdr(&convert::heartbeat(&beat, ns as i64)).unwrap();
                writer.write(hb, ns, ns, &msg).unwrap();
                out[k].beats.push(beat.t_s);
            }
            if step % 10 == 0 {
                let sample = sim.sample();
                let msg = serialize_cdr(&convert::blood_pressure(&sample, ns as i64)).unwrap();
                writer.write(bp, ns, ns, &msg).unwrap();
                out[k].pressures.push((sample.t_s, sample.pressure_mmhg));
            }
        }
    }
    writer.finish().unwrap();
    out
}

#[test]
fn a_wards_recording_exports_the_patient_asked_for_and_refuses_one_it_lacks() {
    let dir = tempfile::tempdir().unwrap();
    let patients = write_ward_recording(&dir.path().join("ward.mcap"));
    assert_ne!(patients[0].beats, patients[1].beats, "the patients differ");
    let read = |record: &str| {
        let path = dir.path().join(record).display().to_string();
        python(
            "tests/interop/ecg_wfdb_read.py",
            &json!({ "records": [path] }),
        )[0]
        .clone()
    };
    for (args, k) in [
        (&["--wfdb", "first"][..], 0),
        (&["--wfdb", "second", "--namespace", "/patient_001"][..], 1),
        (
            &["--wfdb", "second_again", "--namespace", "patient_001/"][..],
            1,
        ),
    ] {
        let mut all = vec!["ward.mcap"];
        all.extend_from_slice(args);
        let out = export_with(dir.path(), &all);
        assert!(
            out.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let record = read(args[1]);
        let PatientRun { pressures, beats } = &patients[k];
        let abp = signal(&record, 0);
        assert_eq!(abp.len(), pressures.len(), "{args:?}");
        for (i, (v, (_, mmhg))) in abp.iter().zip(pressures).enumerate() {
            let v = v.unwrap_or_else(|| panic!("{args:?}: sample {i} invalid"));
            assert!(
                (v - mmhg).abs() <= ABP_HALF_UNIT_MMHG + SLACK,
                "{args:?} {i}"
            );
        }
        let start = pressures[0].0;
        let expected: Vec<i64> = beats
            .iter()
            .filter(|&&t| t >= start && t < pressures.last().unwrap().0 + 0.01)
            .map(|t| ((t - start) * 1000.0).round() as i64)
            .collect();
        assert!(expected.len() > 20, "{args:?}");
        assert_eq!(
            ints(&record["ann_sample"]),
            expected,
            "{args:?}: the patient's own beats"
        );
    }
    let missing = export_with(
        dir.path(),
        &["ward.mcap", "--edf", "x.edf", "--namespace", "/patient_009"],
    );
    assert!(!missing.status.success());
    let stderr = String::from_utf8_lossy(&missing.stderr);
    assert!(
        stderr.contains(
            "no blood_pressure topic with two messages or more in namespace /patient_009"
        ) && stderr.contains("/patient_001/blood_pressure"),
        "{stderr}"
    );
    assert!(!dir.path().join("x.edf").exists());
    let csv_only = export_with(
        dir.path(),
        &["ward.mcap", "--csv", "csv", "--namespace", "/patient_001"],
    );
    assert!(!csv_only.status.success());
    assert!(String::from_utf8_lossy(&csv_only.stderr)
        .contains("--namespace chooses the patient of --wfdb/--edf"));
    assert!(!dir.path().join("csv").exists());
}

#[test]
fn the_record_ends_where_the_ecg_rate_changes_and_says_so() {
    let dir = tempfile::tempdir().unwrap();
    let recorded = write_ecg_recording(&dir.path().join("run.mcap"), Ending::RateChange);
    let (read, stderr) = exported(dir.path(), "run.mcap", "run");
    assert!(
        stderr.contains("the ECG's rate changed from 500 Hz to 250 Hz"),
        "{stderr}"
    );
    // ECG at 500 Hz up to the change (at 30 s of the model, 29.5 s of the ECG), nothing after
    let ecg = signal(&read, 0);
    assert!(ecg.len() <= 15_000, "{}", ecg.len());
    assert_ecg_is_the_recorded(&read, &recorded);
}

#[test]
fn an_ecg_rate_that_is_no_multiple_of_the_pressures_is_refused_and_nothing_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let mut rec = Recording::new(&dir.path().join("run.mcap"), true);
    let params = Params::default();
    let mut stream = EcgStream::new(ecg_settings(250.0), 1, Respiration::of(&params)).unwrap();
    let mut recorded = Recorded::default();
    write_run(
        &mut rec,
        0,
        10,
        Some(&mut stream),
        &mut recorded,
        true,
        |_, _| {},
    );
    rec.writer.finish().unwrap();
    let out = export(dir.path(), "run.mcap", "run");
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("ECG at 250 Hz is not a whole multiple of the frame rate 100 Hz"),
        "{stderr}"
    );
    let names = names(dir.path());
    assert_eq!(
        names,
        ["run.mcap"],
        "nothing of the record, no temporary file"
    );
}

#[test]
fn a_node_recorded_at_time_scale_ten_exports_the_ecg_simulate_writes_for_the_same_seed() {
    const NOISE: [&str; 2] = ["ecg_noise_mv:=0.05", "ecg_wander_mv:=0.02"];
    let dir = tempfile::tempdir().unwrap();
    let mcap = dir.path().join("node.mcap");
    // 9 wall s at time_scale 10: about 90 s of model time, recorded from t = 0
    let mut args = vec!["--duration-s", "9", "--time-scale", "10"];
    args.extend_from_slice(&process::VARYING_SOURCE);
    args.extend(["--record", mcap.to_str().unwrap(), "--ros-args"]);
    for p in NOISE {
        args.extend(["-p", p]);
    }
    let mut node = process::spawn_node(80, &args);
    let status = process::wait_with_timeout(&mut node, Duration::from_secs(120), "the node");
    assert!(status.success(), "{}", process::stderr_of(&mut node));
    let (live, stderr) = exported(dir.path(), "node.mcap", "live");
    // The pressure is published once per tick: 100 Hz of wall time, 10 Hz of model time.
    assert_eq!(live["fs"].as_f64(), Some(10.0), "{stderr}");
    assert_eq!(live["samps_per_frame"], json!([50, 1]));

    let mut sim: Vec<&str> = vec![
        "simulate",
        "--transient-s",
        "0",
        "--duration-s",
        "200",
        "--beats",
        "beats.csv",
        "--wfdb",
        "batch",
        "--wfdb-abp-rate-hz",
        "10",
        "--ecg-noise-mv",
        "0.05",
        "--ecg-wander-mv",
        "0.02",
    ];
    sim.extend_from_slice(&process::VARYING_SOURCE);
    let out = Command::new(env!("CARGO_BIN_EXE_sh_cardio"))
        .current_dir(dir.path())
        .args(&sim)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let record = dir.path().join("batch").display().to_string();
    let batch = &python(
        "tests/interop/ecg_wfdb_read.py",
        &json!({ "records": [record] }),
    )[0];
    let (live_ecg, batch_ecg) = (signal(&live, 0), signal(batch, 0));
    assert!(
        live_ecg.len() as f64 >= 60.0 * ECG_HZ,
        "{} samples",
        live_ecg.len()
    );
    assert!(batch_ecg.len() > live_ecg.len());
    // The live stream loses nothing here (the recorder gets every block): every sample the
    // batch run's, to the bit of the record (1 µV units).
    let mut equal = 0;
    for (i, (l, b)) in live_ecg.iter().zip(&batch_ecg).enumerate() {
        let l = l.unwrap_or_else(|| panic!("live sample {i} invalid"));
        assert_eq!(Some(l), *b, "sample {i}");
        equal += 1;
    }
    let ann = |r: &Value| ints(&r["ann_sample"]);
    let live_ann = ann(&live);
    let batch_ann: Vec<i64> = ann(batch)
        .into_iter()
        .filter(|&s| s < live_ecg.len() as i64)
        .collect();
    assert_eq!(live_ann, batch_ann);
    assert!(live_ann.len() > 50, "{} beats", live_ann.len());
    eprintln!(
        "live export: {equal} ECG samples and {} R peaks, all simulate --wfdb's",
        live_ann.len()
    );
}
