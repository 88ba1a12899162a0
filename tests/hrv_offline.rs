//! The offline `sh_cardio hrv --input FILE`: each input format is read, each bad input is
//! refused with its path and line or counted per reason, the windows and their CSV have the
//! expected shape, the report is a real PNG, and the command gives the library's numbers.

use std::path::{Path, PathBuf};

use sh_cardio::batch::csv::BEAT_COLUMNS;
use sh_cardio::hrv::metrics::FIELDS;
use sh_cardio::hrv::{self, Method};
use sh_cardio::hrv_files::{self, run, summary, table, FileBeat, HrvFileError, InputFormat};
use sh_cardio::interfaces::messages::header_at;
use sh_cardio::interfaces::{
    ros2msg_schema, Heartbeat, HrvMetrics as HrvMetricsMessage, NeuralActivity, RosInterface,
};
use sh_cardio::record::export::{export_csv, Decoders};
use sh_cardio::record::profile::serialize_cdr;
use sh_cardio::record::writer::WriterOptions;
use sh_cardio::record::{QosProfile, Ros2Writer, TopicSpec};
use sh_cardio::ros::hrv_node::driver::HrvDriver;
use sh_cardio::ros::hrv_node::live_window::LiveWindow;
use sh_cardio::ros::hrv_node::message::fill_metrics;
use sh_cardio::ros::hrv_node::panel::Panel;
use sh_cardio::ros::hrv_node::settings::HrvSettings;

const NSR001: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/data/nsr2db/nsr001_rr_secs.txt"
);

fn write(dir: &tempfile::TempDir, name: &str, text: &str) -> PathBuf {
    let path = dir.path().join(name);
    std::fs::write(&path, text).unwrap();
    path
}

/// A `beats.csv` with the columns `sh_cardio simulate` writes; other columns are zero.
fn beats_csv(beats: &[(u64, f64, f64)]) -> String {
    let extra = BEAT_COLUMNS.split(',').count() - 3;
    let mut text = format!("{BEAT_COLUMNS}\n");
    for (index, t_s, rr_s) in beats {
        text.push_str(&format!("{index},{t_s},{rr_s}{}\n", ",0".repeat(extra)));
    }
    text
}

/// `n` beats of a slow RR oscillation (0.1 Hz, LF) around 0.8 s, starting at `t0_s`.
fn oscillating(n: usize, t0_s: f64) -> Vec<(u64, f64, f64)> {
    let mut t = t0_s;
    (1..=n as u64)
        .map(|i| {
            let rr = 0.8 + 0.05 * (2.0 * std::f64::consts::PI * 0.1 * t).sin();
            t += rr;
            (i, t, rr)
        })
        .collect()
}

fn heartbeat(index: u64, time_s: f64, rr_s: f64) -> Heartbeat {
    Heartbeat {
        beat_index: index,
        beat_time_s: time_s,
        rr_interval_s: rr_s,
        heart_rate_bpm: 60.0 / rr_s,
        ..Heartbeat::default()
    }
}

/// An MCAP file written with the project's recorder writer: `heartbeat_topics` each carry
/// `beats`, and a `neural_activity` topic with one message is always there.
fn write_mcap(path: &Path, heartbeat_topics: &[&str], beats: &[(u64, f64, f64)]) {
    let file = std::fs::File::create(path).unwrap();
    let mut writer = Ros2Writer::new(file, WriterOptions::default()).unwrap();
    let other = writer
        .add_topic(&TopicSpec::new(
            "neural_activity",
            NeuralActivity::TYPE.ros_name(),
            ros2msg_schema::<NeuralActivity>(),
            QosProfile::default(),
        ))
        .unwrap();
    writer
        .write(
            other,
            1,
            1,
            &serialize_cdr(&NeuralActivity::default()).unwrap(),
        )
        .unwrap();
    for topic in heartbeat_topics {
        let channel = writer
            .add_topic(&TopicSpec::new(
                *topic,
                Heartbeat::TYPE.ros_name(),
                ros2msg_schema::<Heartbeat>(),
                QosProfile::default(),
            ))
            .unwrap();
        for &(i, t, rr) in beats {
            let payload = serialize_cdr(&heartbeat(i, t, rr)).unwrap();
            let ns = (t * 1e9) as u64;
            writer.write(channel, ns, ns, &payload).unwrap();
        }
    }
    writer.finish().unwrap();
}

fn as_tuples(beats: &[FileBeat]) -> Vec<(u64, f64, f64)> {
    beats
        .iter()
        .map(|b| (b.beat_index, b.time_s, b.rr_s))
        .collect()
}

#[test]
fn a_one_column_rr_file_gives_beats_at_the_offset_plus_the_intervals() {
    let dir = tempfile::tempdir().unwrap();
    let path = write(&dir, "rr.txt", "# nsr-like\n100.5\n0.5\n\n0.75\n0.25\n");
    assert_eq!(InputFormat::detect(&path).unwrap(), InputFormat::RrText);
    let file = hrv_files::read(&path, None, None).unwrap();
    assert_eq!(
        as_tuples(&file.beats),
        vec![(1, 101.0, 0.5), (2, 101.75, 0.75), (3, 102.0, 0.25)]
    );
}

#[test]
fn a_two_column_rr_file_with_a_header_gives_its_times_and_intervals() {
    let dir = tempfile::tempdir().unwrap();
    let path = write(&dir, "rr.csv", "time,rr\n1.0,0.8\n1.8;0.8\n2.7\t0.9\n");
    let file = hrv_files::read(&path, None, None).unwrap();
    assert_eq!(file.format, InputFormat::RrText);
    assert_eq!(
        as_tuples(&file.beats),
        vec![(1, 1.0, 0.8), (2, 1.8, 0.8), (3, 2.7, 0.9)]
    );
}

#[test]
fn beats_csv_is_detected_and_read_by_column_name() {
    let dir = tempfile::tempdir().unwrap();
    let beats = oscillating(5, 0.0);
    let path = write(&dir, "beats.csv", &beats_csv(&beats));
    assert_eq!(InputFormat::detect(&path).unwrap(), InputFormat::BeatsCsv);
    let file = hrv_files::read(&path, None, None).unwrap();
    assert_eq!(as_tuples(&file.beats), beats);
}

#[test]
fn the_heartbeat_topic_of_a_recording_is_read_and_other_topics_are_ignored() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.mcap");
    let beats = oscillating(50, 10.0);
    write_mcap(&path, &["heartbeat"], &beats);
    assert_eq!(InputFormat::detect(&path).unwrap(), InputFormat::Mcap);
    let file = hrv_files::read(&path, None, None).unwrap();
    assert_eq!(file.source.as_deref(), Some("/heartbeat"));
    assert_eq!(file.undecodable, 0);
    assert_eq!(as_tuples(&file.beats), beats);
}

#[test]
fn several_heartbeat_topics_need_a_topic_and_one_is_chosen_by_namespace() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("two.mcap");
    write_mcap(
        &path,
        &["/p1/heartbeat", "/p2/heartbeat"],
        &oscillating(20, 0.0),
    );
    let err = hrv_files::read(&path, None, None).unwrap_err();
    assert!(
        matches!(&err, HrvFileError::AmbiguousTopic { topics, .. } if topics.len() == 2),
        "{err}"
    );
    let file = hrv_files::read(&path, None, Some("/p2/heartbeat")).unwrap();
    assert_eq!(file.source.as_deref(), Some("/p2/heartbeat"));
    assert_eq!(file.beats.len(), 20);
}

#[test]
fn a_recording_without_heartbeat_is_refused_naming_the_topics_it_has() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("no_beats.mcap");
    write_mcap(&path, &[], &[]);
    let err = hrv_files::read(&path, None, None).unwrap_err();
    let text = err.to_string();
    assert!(
        matches!(err, HrvFileError::NoHeartbeatTopic { .. }),
        "{text}"
    );
    assert!(text.contains("no_beats.mcap"), "{text}");
    assert!(
        text.contains("/neural_activity (sh_cardio_msgs/msg/NeuralActivity)"),
        "{text}"
    );
}

#[test]
fn empty_and_malformed_files_are_refused_with_path_line_and_text() {
    let dir = tempfile::tempdir().unwrap();
    for (name, text) in [
        ("empty.txt", ""),
        ("blank.txt", "\n# nothing\n\n"),
        ("offset.txt", "12.5\n"),
    ] {
        let path = write(&dir, name, text);
        let err = hrv_files::read(&path, None, None).unwrap_err();
        assert!(matches!(err, HrvFileError::Empty { .. }), "{name}: {err}");
        assert!(err.to_string().contains(name), "{err}");
    }
    let path = write(&dir, "bad.txt", "225.8\n0.69\n0.7x1\n0.70\n");
    let err = hrv_files::read(&path, None, None).unwrap_err();
    assert!(
        matches!(&err, HrvFileError::Malformed { line: 3, text, .. } if text == "0.7x1"),
        "{err}"
    );
    assert!(
        err.to_string()
            .starts_with(&format!("{}:3: `0.7x1`", path.display())),
        "{err}"
    );
    let path = write(&dir, "cols.txt", "1.0 0.8\n1.8 0.8 9\n");
    let err = hrv_files::read(&path, None, None).unwrap_err();
    assert!(
        matches!(err, HrvFileError::Malformed { line: 2, .. }),
        "{err}"
    );
    let path = write(&dir, "header_only.csv", &beats_csv(&[]));
    let err = hrv_files::read(&path, None, None).unwrap_err();
    assert!(matches!(err, HrvFileError::Empty { .. }), "{err}");
    let path = write(&dir, "no_rr.csv", "index,t_s\n1,0.8\n");
    let err = hrv_files::read(&path, Some(InputFormat::BeatsCsv), None).unwrap_err();
    assert!(
        matches!(
            err,
            HrvFileError::MissingColumn {
                column: "rr_interval_s",
                ..
            }
        ),
        "{err}"
    );
    let err = hrv_files::read(&dir.path().join("absent.txt"), None, None).unwrap_err();
    assert!(matches!(err, HrvFileError::Io { .. }), "{err}");
}

fn run_default(beats: &[FileBeat], window_s: f64) -> run::RunResult {
    let method = Method::neurokit2();
    let cfg = run::RunConfig {
        window: hrv::window::WindowConfig {
            window_s,
            ..Default::default()
        },
        ..Default::default()
    };
    run::run_windows(beats, &cfg, |s| hrv::analyse(s, &method), |_| {}).unwrap()
}

#[test]
fn bad_beats_are_counted_per_reason_and_never_reach_a_value() {
    let dir = tempfile::tempdir().unwrap();
    let mut beats = oscillating(800, 0.0);
    // Non-finite, zero, negative and too long intervals, then a burst of 3000 duplicates.
    beats[100].2 = f64::NAN;
    beats[101].2 = f64::INFINITY;
    beats[200].2 = 0.0;
    beats[201].2 = -0.8;
    beats[300].2 = 3.5;
    let dup = beats[400];
    let burst: Vec<_> = std::iter::repeat_n(dup, 3000).collect();
    beats.splice(401..401, burst);
    let path = write(&dir, "bad_beats.csv", &beats_csv(&beats));
    let file = hrv_files::read(&path, None, None).unwrap();
    assert_eq!(file.beats.len(), 3800);
    let result = run_default(&file.beats, 300.0);
    let r = result.counts.refused;
    assert_eq!(
        (r.non_finite, r.non_positive_rr, r.rr_out_of_range),
        (2, 2, 1)
    );
    assert_eq!(r.duplicate_index, 3000);
    assert_eq!(result.counts.accepted, 800 - 5);
    assert!(!result.windows.is_empty());
    for w in &result.windows {
        for f in FIELDS {
            if let Ok(v) = (f.get)(&w.metrics) {
                assert!(v.is_finite(), "{} = {v}", f.name);
            }
        }
    }
    let csv = dir.path().join("out.csv");
    table::write(&csv, &result.windows).unwrap();
    let text = std::fs::read_to_string(&csv).unwrap();
    assert!(
        !text.to_lowercase().contains("nan") && !text.contains("inf"),
        "{text}"
    );
    let s = summary::summary(
        "bad_beats.csv",
        &file,
        &run::RunConfig::default(),
        &result,
        "m",
    );
    assert!(s.contains("beats read: 3800\n"), "{s}");
    assert!(
        s.contains("beats refused: 3005 (non_finite 2, non_positive_rr 2, rr_out_of_range 1, duplicate_index 3000)"),
        "{s}"
    );
}

#[test]
fn the_csv_has_a_row_per_step_and_a_column_per_metric() {
    let beats: Vec<FileBeat> = (1..=750u64)
        .map(|i| FileBeat {
            beat_index: i,
            time_s: 0.8 * i as f64,
            rr_s: 0.8,
        })
        .collect();
    let result = run_default(&beats, 300.0);
    // First beat 0.8 s, last 600 s: ends 300.8 + 5k below 600 → k = 0..=59.
    assert_eq!(result.windows.len(), 60);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("w.csv");
    table::write(&path, &result.windows).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 61);
    let header: Vec<&str> = lines[0].split(',').collect();
    assert_eq!(
        header[..6],
        [
            "window",
            "start_s",
            "end_s",
            "beats",
            "beats_missing",
            "beats_corrected"
        ]
    );
    assert_eq!(header.len(), 6 + FIELDS.len() + 1);
    assert_eq!(*header.last().unwrap(), "not_computed");
    for (name, f) in header[6..].iter().zip(FIELDS) {
        assert_eq!(*name, f.name);
    }
    for line in &lines[1..] {
        assert_eq!(line.split(',').count(), header.len(), "{line}");
    }
    let first: Vec<&str> = lines[1].split(',').collect();
    assert_eq!(first[3], "375"); // beats 1..=375: onsets 0.8 ..= 300 s
    assert_eq!(first[6], "800"); // mean RR of a constant 0.8 s series
}

#[test]
fn a_60_s_window_marks_lf_not_computed_with_its_reason() {
    let beats = file_beats(oscillating(400, 0.0));
    let result = run_default(&beats, 60.0);
    assert!(result.windows.len() > 10);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("w.csv");
    table::write(&path, &result.windows).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let lf = header.iter().position(|c| *c == "lf_power_ms2").unwrap();
    for line in text.lines().skip(1) {
        let cells: Vec<&str> = line.split(',').collect();
        assert_eq!(cells[lf], "", "{line}");
        let reasons: Vec<&str> = cells.last().unwrap().split(';').collect();
        assert!(reasons.contains(&"lf_power_ms2:window_too_short"), "{line}");
    }
}

#[test]
fn the_summary_states_counts_windows_method_and_medians() {
    let dir = tempfile::tempdir().unwrap();
    let beats: Vec<(u64, f64, f64)> = (1..=750u64).map(|i| (i, 0.8 * i as f64, 0.8)).collect();
    let path = write(&dir, "beats.csv", &beats_csv(&beats));
    let file = hrv_files::read(&path, None, None).unwrap();
    let result = run_default(&file.beats, 300.0);
    let method = Method::neurokit2();
    let s = summary::summary(
        "beats.csv",
        &file,
        &run::RunConfig::default(),
        &result,
        &method.summary(),
    );
    for expected in [
        "input: beats.csv (beats-csv)\n",
        "beats read: 750\n",
        "beats accepted: 750\n",
        "beats refused: 0 (none)\n",
        "windows: 60 (300 s long, every 5 s)\n",
        "artefact correction: off\n",
        &format!("method: {}\n", method.summary()),
    ] {
        assert!(s.contains(expected), "missing {expected:?} in\n{s}");
    }
    let mean_rr = s
        .lines()
        .find(|l| l.trim_start().starts_with("mean_rr_ms"))
        .unwrap();
    assert!(
        mean_rr.contains("800.0000 ms") && mean_rr.ends_with("(60/60)"),
        "{mean_rr}"
    );
}

fn decode(path: &Path) -> image::RgbImage {
    image::open(path).unwrap().to_rgb8()
}

/// Pixels of the quadrant (col, row) of the 2×2 grid below the title that are coloured (data,
/// the light band shading) and that are dark (text, axes, lines).
fn quadrant_ink(img: &image::RgbImage, col: u32, row: u32) -> (usize, usize) {
    let top = 50;
    let (w, h) = (img.width() / 2, (img.height() - top) / 2);
    let (mut coloured, mut dark) = (0, 0);
    for y in top + row * h..top + (row + 1) * h {
        for x in col * w..(col + 1) * w {
            let p = img.get_pixel(x, y).0;
            let (max, min) = (*p.iter().max().unwrap(), *p.iter().min().unwrap());
            coloured += usize::from(max - min > 30);
            dark += usize::from(max < 100);
        }
    }
    (coloured, dark)
}

#[test]
fn the_report_png_has_four_drawn_panels() {
    let dir = tempfile::tempdir().unwrap();
    let path = write(&dir, "beats.csv", &beats_csv(&oscillating(900, 0.0)));
    let png = dir.path().join("report.png");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_sh_cardio"))
        .args(["hrv", "--input"])
        .arg(&path)
        .arg("--plot")
        .arg(&png)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let img = decode(&png);
    assert_eq!(img.dimensions(), sh_cardio::plot::HRV_REPORT_SIZE_PX);
    let panels = [(0, 0), (1, 0), (0, 1), (1, 1)].map(|(c, r)| quadrant_ink(&img, c, r));
    let [tacho, psd, poincare, dfa] = panels;
    assert!(tacho.0 > 2000, "tachogram line: {tacho:?}");
    assert!(psd.0 > 20_000, "PSD bands shaded: {psd:?}");
    assert!(
        poincare.0 > 500,
        "Poincaré points and ellipse: {poincare:?}"
    );
    assert!(dfa.1 > 500, "DFA panel text: {dfa:?}");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains(&format!("wrote {}", png.display())),
        "{stdout}"
    );
}

#[test]
fn the_command_on_nsr001_prints_and_writes_the_library_numbers() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("nsr001.csv");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_sh_cardio"))
        .args(["hrv", "--input", NSR001, "--step-s", "60", "--csv"])
        .arg(&csv)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let file = hrv_files::read(Path::new(NSR001), None, None).unwrap();
    let cfg = run::RunConfig {
        step_s: 60.0,
        ..Default::default()
    };
    let method = Method::neurokit2();
    let result = run::run_windows(&file.beats, &cfg, |s| hrv::analyse(s, &method), |_| {}).unwrap();
    assert!(result.windows.len() > 200);
    let written = std::fs::read_to_string(&csv).unwrap();
    let expected: Vec<String> = std::iter::once(table::header())
        .chain(
            result
                .windows
                .iter()
                .enumerate()
                .map(|(i, w)| table::row(i, w)),
        )
        .collect();
    assert_eq!(written.lines().collect::<Vec<_>>(), expected);
    let stdout = String::from_utf8_lossy(&out.stdout);
    let expected_summary = summary::summary(NSR001, &file, &cfg, &result, &method.summary());
    assert!(stdout.starts_with(&expected_summary), "{stdout}");
}

fn file_beats(beats: impl IntoIterator<Item = (u64, f64, f64)>) -> Vec<FileBeat> {
    beats
        .into_iter()
        .map(|(i, t, rr)| FileBeat {
            beat_index: i,
            time_s: t,
            rr_s: rr,
        })
        .collect()
}

/// Makes beat `k` ectopic: early by 0.3 s, the next interval compensating.
fn inject_ectopic(beats: &mut [FileBeat], k: usize) {
    beats[k].rr_s -= 0.3;
    beats[k].time_s -= 0.3;
    beats[k + 1].rr_s += 0.3;
}

#[test]
fn artefact_correction_reports_corrected_beats_on_injected_ectopics() {
    let mut beats = file_beats(oscillating(800, 0.0));
    inject_ectopic(&mut beats, 500);
    let method = Method::neurokit2();
    let cfg = run::RunConfig {
        artefact_correction: true,
        ..Default::default()
    };
    let result = run::run_windows(&beats, &cfg, |s| hrv::analyse(s, &method), |_| {}).unwrap();
    assert_eq!(
        result.correction_failed.0, 0,
        "{:?}",
        result.correction_failed.1
    );
    // Windows that hold the ectopic pair with a beat after it: at a window's very end the
    // compensating interval is the last one, and the detection (NeuroKit2's too) needs the
    // beats around it.
    let with_ectopic = result
        .windows
        .iter()
        .filter(|w| w.start_s <= beats[500].time_s && beats[502].time_s <= w.end_s);
    assert!(with_ectopic.clone().count() > 0);
    assert!(with_ectopic.clone().all(|w| w.corrected.unwrap() > 0));
    let clean = result.windows.first().unwrap();
    assert_eq!(clean.corrected, Some(0));
}

/// The lines of docs/HRV.md's CSV column tables, generated from the one column table.
fn documented_columns() -> Vec<String> {
    let window = table::WINDOW_COLUMNS
        .iter()
        .map(|(name, meaning)| format!("| `{name}` | {meaning} |"));
    let metrics = FIELDS.iter().map(|f| {
        let unit = if f.unit.is_empty() { "–" } else { f.unit };
        format!("| `{}` | {unit} |", f.name)
    });
    window.chain(metrics).collect()
}

#[test]
fn docs_list_every_csv_column_in_table_order() {
    let docs =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/HRV.md")).unwrap();
    let section = docs
        .split("## Offline command")
        .nth(1)
        .expect("docs/HRV.md has the section");
    let mut at = 0;
    for line in documented_columns() {
        match section[at..].find(&line) {
            Some(i) => at += i + line.len(),
            None => panic!("docs/HRV.md, Offline command: missing or out of order: {line}"),
        }
    }
}

/// A stream with what a real one carries: an ectopic beat, three lost messages, and a source
/// reset (index and onset start over) after 700 beats.
fn eventful_stream() -> Vec<FileBeat> {
    let restarted = oscillating(500, 2.0)
        .into_iter()
        .map(|(i, t, rr)| (i - 1, t, rr));
    let mut beats = file_beats(oscillating(700, 0.0).into_iter().chain(restarted));
    inject_ectopic(&mut beats, 300);
    beats.drain(400..403);
    beats
}

/// The live node's driver, with the node's own window and analysis, fed `beats` as heartbeat
/// messages stamped at their onsets.
fn live_messages(beats: &[FileBeat], settings: HrvSettings) -> Vec<HrvMetricsMessage> {
    let mut driver = HrvDriver::new(settings, LiveWindow::new(), Panel);
    beats
        .iter()
        .filter_map(|b| {
            let stamp_ns = 1_000_000_000_000 + (b.time_s * 1e9).round() as i64;
            driver.on_heartbeat(&Heartbeat {
                header: header_at(stamp_ns),
                ..heartbeat(b.beat_index, b.time_s, b.rr_s)
            })
        })
        .collect()
}

#[test]
fn with_partial_windows_the_rows_are_the_live_nodes_messages_bit_for_bit() {
    let beats = eventful_stream();
    for (method, correction) in [
        ("neurokit2", false),
        ("neurokit2", true),
        ("task_force", false),
    ] {
        let settings = HrvSettings {
            window_s: 120.0,
            update_period_s: 5.0,
            method: method.into(),
            artefact_correction: correction,
        };
        let cfg = run::RunConfig {
            window: hrv::window::WindowConfig {
                window_s: settings.window_s,
                ..Default::default()
            },
            step_s: settings.update_period_s,
            artefact_correction: correction,
            partial_windows: true,
            keep_window: None,
        };
        let m = Method::from_name(method).unwrap();
        let rows = run::run_windows(&beats, &cfg, |s| hrv::analyse(s, &m), |_| {}).unwrap();
        let live = live_messages(&beats, settings);
        assert!(live.len() > 150, "{} updates", live.len());
        assert_eq!(rows.windows.len(), live.len(), "{method} {correction}");
        for (row, message) in rows.windows.iter().zip(&live) {
            let mut expected = message.clone();
            fill_metrics(&row.metrics, &mut expected);
            // Debug text: equal values, NaN for NaN (a metric not computed) included.
            assert_eq!(format!("{expected:?}"), format!("{message:?}"));
            assert_eq!(message.window_covered_s, row.end_s - row.start_s);
            let end_ns = 1_000_000_000_000 + (row.end_s * 1e9).round() as i64;
            assert_eq!(message.window_end.to_nanos(), end_ns);
            assert_eq!(message.beats_corrected as usize, row.corrected.unwrap_or(0));
        }
        if correction {
            assert!(
                live.iter().any(|m| m.beats_corrected > 0),
                "the ectopic beat"
            );
        }
        assert_eq!(live.last().unwrap().source_restarts, 1);
        assert!(live.iter().any(|m| m.beats_missing == 3));
    }
}

#[test]
fn by_default_only_full_windows_are_kept_and_they_are_a_tail_of_each_stretch() {
    let beats = eventful_stream();
    let cfg = |partial_windows| run::RunConfig {
        window: hrv::window::WindowConfig {
            window_s: 120.0,
            ..Default::default()
        },
        partial_windows,
        ..Default::default()
    };
    let m = Method::neurokit2();
    let run = |partial| run::run_windows(&beats, &cfg(partial), |s| hrv::analyse(s, &m), |_| {});
    let (all, full) = (run(true).unwrap().windows, run(false).unwrap().windows);
    // Each stretch (before and after the reset) loses the updates of its first 120 s: 23 at
    // 5-s steps (due at 5 ... 115 s from its first beat).
    assert_eq!(all.len() - full.len(), 2 * 23);
    // The full windows are those due 120 s or more after their stretch's first beat.
    let restart = beats.iter().position(|b| b.beat_index == 0).unwrap();
    let mut stretch_start_s = beats[0].time_s;
    let mut previous_end_s = f64::MIN;
    let mut expected = Vec::new();
    for row in &all {
        if row.end_s < previous_end_s {
            stretch_start_s = beats[restart].time_s;
        }
        previous_end_s = row.end_s;
        if row.end_s - stretch_start_s >= 120.0 {
            expected.push(format!("{row:?}"));
        }
    }
    let full_rows: Vec<String> = full.iter().map(|r| format!("{r:?}")).collect();
    assert_eq!(full_rows, expected);
    assert!(full.iter().all(|r| r.end_s - r.start_s > 110.0));
}

/// The cells of one CSV line (quoted cells may hold commas).
fn csv_cells(line: &str) -> Vec<String> {
    let (mut cells, mut cell, mut quoted) = (Vec::new(), String::new(), false);
    for c in line.chars() {
        match c {
            '"' => quoted = !quoted,
            ',' if !quoted => cells.push(std::mem::take(&mut cell)),
            _ => cell.push(c),
        }
    }
    cells.push(cell);
    cells
}

#[test]
fn hrv_messages_in_a_recording_export_to_one_row_each_with_not_computed_in_one_cell() {
    let messages = live_messages(&eventful_stream(), HrvSettings::default());
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("hrv.mcap");
    let mut writer = Ros2Writer::new(
        std::fs::File::create(&path).unwrap(),
        WriterOptions::default(),
    )
    .unwrap();
    let channel = writer
        .add_topic(&TopicSpec::new(
            "/patient_a/hrv",
            HrvMetricsMessage::TYPE.ros_name(),
            ros2msg_schema::<HrvMetricsMessage>(),
            QosProfile::default(),
        ))
        .unwrap();
    for (k, m) in messages.iter().enumerate() {
        let ns = 1_000 + k as u64;
        writer
            .write(channel, ns, ns, &serialize_cdr(m).unwrap())
            .unwrap();
    }
    writer.finish().unwrap();

    let out = dir.path().join("csv");
    let report = export_csv(&path, &out, &[], &Decoders::project()).unwrap();
    assert!(report.skipped.is_empty(), "{:?}", report.skipped);
    let (csv, rows) = &report.files["/patient_a/hrv"];
    assert_eq!(*rows as usize, messages.len());
    let text = std::fs::read_to_string(csv).unwrap();
    let mut lines = text.lines();
    let header = csv_cells(lines.next().unwrap());
    let column = |name: &str| header.iter().position(|h| h == name).unwrap();
    let (not_computed, mean_rr) = (column("not_computed"), column("mean_rr_ms"));
    let lf = column("lf_power_ms2");
    // The first windows lack LF, full ones have everything: one column either way.
    assert!(!messages[0].not_computed.is_empty());
    assert!(
        messages.iter().any(|m| m.not_computed.is_empty()),
        "{:?}",
        messages.last().unwrap().not_computed
    );
    for (line, m) in lines.zip(&messages) {
        let cells = csv_cells(line);
        assert_eq!(cells.len(), header.len(), "{line}");
        assert_eq!(cells[not_computed], m.not_computed.join(";"));
        assert_eq!(cells[mean_rr].parse::<f64>().unwrap(), m.mean_rr_ms);
        let lf_cell: f64 = cells[lf].parse().unwrap();
        assert_eq!(
            lf_cell.to_bits(),
            m.lf_power_ms2.to_bits(),
            "NaN when not computed"
        );
    }
}
