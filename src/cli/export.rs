//! `sh_cardio export FILE --csv DIR`: one CSV per topic (see docs/RECORDING.md); and/or
//! `--wfdb DIR/NAME`: a WFDB record of the pressure and the beats (docs/ECG.md).

use std::path::PathBuf;

use sh_cardio::record::export::{export_csv, Decoders};
use sh_cardio::record::export_wfdb::export_wfdb;

/// Arguments of `sh_cardio export`.
#[derive(Debug, clap::Args)]
pub struct ExportArgs {
    /// The MCAP recording (this project's or rosbag2's, for the same types).
    file: PathBuf,
    /// Directory for the CSV files (created if missing): one `<topic>.csv` per topic.
    #[arg(long, value_name = "DIR", required_unless_present = "wfdb")]
    csv: Option<PathBuf>,
    /// Write a PhysioNet WFDB record DIR/NAME: arterial pressure from `blood_pressure` at its
    /// publish rate, an N annotation at every `heartbeat` beat (never over an existing record).
    #[arg(long, value_name = "DIR/NAME")]
    wfdb: Option<PathBuf>,
    /// Only these topics (relative or absolute names); default: all.
    #[arg(long, num_args = 1..)]
    topics: Vec<String>,
}

pub fn run(args: ExportArgs) -> anyhow::Result<()> {
    if let Some(record) = &args.wfdb {
        let comments = vec![format!("sh_cardio export of {}", args.file.display())];
        let out = export_wfdb(&args.file, record, comments)?;
        println!(
            "wrote WFDB record {} ({} Hz from model time {} s, {} samples, {} missing, {} beats)",
            record.display(),
            out.rate_hz,
            out.start_s,
            out.record.frames,
            out.missing_samples,
            out.beats
        );
    }
    let Some(csv) = &args.csv else {
        return Ok(());
    };
    let decoders = Decoders::project();
    let report = export_csv(&args.file, csv, &args.topics, &decoders)?;
    for (topic, (path, rows)) in &report.files {
        println!("{topic}: {rows} rows -> {}", path.display());
    }
    for (topic, type_name) in &report.skipped {
        eprintln!("skipped {topic}: no decoder for type {type_name:?}");
    }
    for (topic, (count, first)) in &report.decode_errors {
        eprintln!("{topic}: {count} messages did not decode (first: {first})");
    }
    if report.files.is_empty() {
        anyhow::bail!("no topic of {} could be exported", args.file.display());
    }
    Ok(())
}
