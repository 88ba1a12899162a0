//! What `sh_cardio mcap recover` and `sh_cardio export` do to the files around them when
//! things go wrong, through the real binary: an output that is the input under another name is
//! refused and the input stays whole; a failed run leaves no output and an existing output
//! untouched; a file cut inside its header is an error; write failures (`/dev/full`, a full
//! disk) are reported as writing the output.
//!
//! `SH_CARDIO_BIN=/path/to/sh_cardio` runs these against another build (e.g. an older one).

mod record_support;
#[path = "sandbox/mod.rs"]
mod sandbox;

use std::collections::BTreeMap;
use std::io::Cursor;
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use sh_cardio::record::writer::{Ros2Writer, WriterOptions};

/// The binary under test.
fn binary() -> PathBuf {
    std::env::var_os("SH_CARDIO_BIN")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_BIN_EXE_sh_cardio")))
}

/// A finished recording of the node's topics, a few seconds at 50 Hz (≈ 50 KB).
fn recording() -> Vec<u8> {
    let specs = record_support::topic_specs();
    let mut writer = Ros2Writer::new(Cursor::new(Vec::new()), WriterOptions::default()).unwrap();
    let channels: BTreeMap<String, _> = specs
        .iter()
        .map(|s| (s.topic.clone(), writer.add_topic(s).unwrap()))
        .collect();
    for (i, m) in record_support::sample_stream(4.0, 50.0).iter().enumerate() {
        writer
            .write(
                channels[m.topic],
                m.log_time_ns,
                m.publish_time_ns,
                &m.payload,
            )
            .unwrap();
        if i % 40 == 39 {
            writer.flush().unwrap();
        }
    }
    writer.finish().unwrap().0.into_inner()
}

fn run(args: &[&Path]) -> Output {
    Command::new(binary()).args(args).output().unwrap()
}

/// Runs with a file size limit of `max_file_bytes` (SIGXFSZ ignored, so a write past it fails
/// with EFBIG like a full disk, instead of killing the process).
fn run_with_file_limit(args: &[&Path], max_file_bytes: u64) -> Output {
    let mut command = Command::new(binary());
    command.args(args);
    // SAFETY: between fork and exec only async-signal-safe calls (signal, setrlimit).
    unsafe {
        command.pre_exec(move || {
            libc::signal(libc::SIGXFSZ, libc::SIG_IGN);
            let limit = libc::rlimit {
                rlim_cur: max_file_bytes,
                rlim_max: max_file_bytes,
            };
            if libc::setrlimit(libc::RLIMIT_FSIZE, &limit) != 0 {
                return Err(std::io::Error::last_os_error());
            }
            Ok(())
        });
    }
    command.output().unwrap()
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

fn names_in(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

fn p(path: &str) -> &Path {
    Path::new(path)
}

#[test]
fn recover_refuses_an_output_that_is_a_hard_link_to_the_input_and_leaves_the_input_whole() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("run.mcap");
    let link = dir.path().join("link.mcap");
    let bytes = recording();
    std::fs::write(&input, &bytes).unwrap();
    std::fs::hard_link(&input, &link).unwrap();
    let out = run(&[p("mcap"), p("recover"), &input, &link]);
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    assert!(stderr(&out).contains("same file"), "{}", stderr(&out));
    assert_eq!(
        std::fs::read(&input).unwrap(),
        bytes,
        "the input was changed"
    );
}

#[test]
fn recover_refuses_the_input_by_its_own_path_through_dotdot_or_a_symlink() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir(dir.path().join("sub")).unwrap();
    let input = dir.path().join("run.mcap");
    let bytes = recording();
    std::fs::write(&input, &bytes).unwrap();
    let symlink = dir.path().join("symlink.mcap");
    std::os::unix::fs::symlink(&input, &symlink).unwrap();
    let dotdot = dir.path().join("sub/../run.mcap");
    for output in [&input, &dotdot, &symlink] {
        let out = run(&[p("mcap"), p("recover"), &input, output]);
        assert_eq!(out.status.code(), Some(1), "{output:?}: {}", stderr(&out));
        assert!(stderr(&out).contains("same file"), "{}", stderr(&out));
        assert_eq!(std::fs::read(&input).unwrap(), bytes, "{output:?}");
    }
}

#[test]
fn a_failed_recovery_leaves_an_existing_output_as_it_was_and_nothing_else() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("garbage.mcap");
    let output = dir.path().join("out.mcap");
    std::fs::write(&input, b"this is not an MCAP file at all").unwrap();
    std::fs::write(&output, b"an earlier result").unwrap();
    let out = run(&[p("mcap"), p("recover"), &input, &output]);
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    assert_eq!(std::fs::read(&output).unwrap(), b"an earlier result");
    assert_eq!(names_in(dir.path()), ["garbage.mcap", "out.mcap"]);
}

#[test]
fn recover_of_a_file_cut_inside_its_header_fails_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("cut.mcap");
    let output = dir.path().join("out.mcap");
    std::fs::write(&input, &recording()[..20]).unwrap();
    let out = run(&[p("mcap"), p("recover"), &input, &output]);
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    assert!(stderr(&out).contains("no record"), "{}", stderr(&out));
    assert!(!output.exists(), "recover left {output:?}");
    assert_eq!(names_in(dir.path()), ["cut.mcap"]);

    let out = run(&[p("mcap"), p("info"), &input]);
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    assert!(stderr(&out).contains("no record"), "{}", stderr(&out));
}

#[test]
fn recover_into_dev_full_reports_a_write_error_not_a_read_error() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("run.mcap");
    std::fs::write(&input, recording()).unwrap();
    let out = run(&[p("mcap"), p("recover"), &input, p("/dev/full")]);
    let message = stderr(&out);
    assert_eq!(out.status.code(), Some(1), "{message}");
    assert!(message.contains("writing the output"), "{message}");
    assert!(!message.contains("reading the input"), "{message}");
    assert!(!std::fs::metadata("/dev/full").unwrap().is_file());
}

#[test]
fn recover_on_a_full_disk_reports_a_write_error_and_leaves_nothing_behind() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("run.mcap");
    let output = dir.path().join("out.mcap");
    let bytes = recording();
    assert!(bytes.len() > 32 * 1024);
    std::fs::write(&input, &bytes).unwrap();
    let out = run_with_file_limit(&[p("mcap"), p("recover"), &input, &output], 16 * 1024);
    let message = stderr(&out);
    assert_eq!(out.status.code(), Some(1), "{message}");
    assert!(message.contains("writing the output"), "{message}");
    assert!(!message.contains("reading the input"), "{message}");
    assert_eq!(names_in(dir.path()), ["run.mcap"]);
}

#[test]
fn export_on_a_full_disk_reports_a_write_error_and_leaves_no_csv() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("run.mcap");
    let csv = dir.path().join("csv");
    std::fs::write(&input, recording()).unwrap();
    let out = run_with_file_limit(&[p("export"), &input, p("--csv"), &csv], 4 * 1024);
    let message = stderr(&out);
    assert_eq!(out.status.code(), Some(1), "{message}");
    assert!(message.contains("writing"), "{message}");
    assert!(!message.contains("reading"), "{message}");
    assert!(
        !csv.exists() || names_in(&csv).is_empty(),
        "{:?}",
        names_in(&csv)
    );
}

#[test]
fn export_refuses_to_write_a_csv_over_its_input() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("run.mcap");
    let bytes = recording();
    std::fs::write(&input, &bytes).unwrap();
    // The input is also reachable as the CSV path of /heartbeat.
    std::fs::hard_link(&input, dir.path().join("heartbeat.csv")).unwrap();
    let out = run(&[p("export"), &input, p("--csv"), dir.path()]);
    let message = stderr(&out);
    assert_eq!(out.status.code(), Some(1), "{message}");
    assert!(message.contains("is the input"), "{message}");
    assert_eq!(
        std::fs::read(&input).unwrap(),
        bytes,
        "the input was changed"
    );
    assert_eq!(names_in(dir.path()), ["heartbeat.csv", "run.mcap"]);
}

#[test]
fn a_successful_recovery_and_export_leave_only_their_results() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("run.mcap");
    let output = dir.path().join("out.mcap");
    std::fs::write(&input, recording()).unwrap();
    std::fs::write(&output, b"replaced").unwrap();
    let out = run(&[p("mcap"), p("recover"), &input, &output]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(std::fs::read(&output).unwrap().starts_with(mcap::MAGIC));
    let out = run(&[p("export"), &input, p("--csv"), &dir.path().join("csv")]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert_eq!(names_in(dir.path()), ["csv", "out.mcap", "run.mcap"]);
    assert_eq!(
        names_in(&dir.path().join("csv")),
        [
            "blood_pressure.csv",
            "clock.csv",
            "heartbeat.csv",
            "neural_activity.csv",
            "status.csv"
        ]
    );
}
