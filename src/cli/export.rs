//! `sh_cardio export FILE --csv DIR`: one CSV per topic (see docs/RECORDING.md); and/or
//! `--wfdb DIR/NAME`: a WFDB record of the ECG, the pressure and the beats; and/or `--edf FILE`:
//! the same as an EDF+ file (docs/ECG.md).

use std::path::PathBuf;

use sh_cardio::record::export::{export_csv, Decoders};
use sh_cardio::record::export_waveforms::assembler::RecordEnd;
use sh_cardio::record::export_waveforms::{export_waveforms, ExportTargets, WaveformsExport};

use super::simulate::edf_summary;

/// Arguments of `sh_cardio export`.
#[derive(Debug, clap::Args)]
pub struct ExportArgs {
    /// The MCAP recording (this project's or rosbag2's, for the same types).
    file: PathBuf,
    /// Directory for the CSV files (created if missing): one `<topic>.csv` per topic.
    #[arg(long, value_name = "DIR", required_unless_present_any = ["wfdb", "edf"])]
    csv: Option<PathBuf>,
    /// Write a PhysioNet WFDB record DIR/NAME: the ECG from `ecg` at its rate (if recorded),
    /// arterial pressure from `blood_pressure` at its publish rate, an N annotation at every R
    /// peak the ECG marks (at every `heartbeat` without an ECG). Never over an existing record.
    #[arg(long, value_name = "DIR/NAME")]
    wfdb: Option<PathBuf>,
    /// Write an EDF+ file (e.g. run.edf) of the same signals and beats as --wfdb, in 1-s data
    /// records (with --wfdb or alone). Never over an existing file.
    #[arg(long, value_name = "FILE")]
    edf: Option<PathBuf>,
    /// With --wfdb/--edf: the patient whose topics to export, e.g. /patient_007 (a ward's
    /// recording holds every patient's; default: the first blood_pressure topic's namespace).
    #[arg(long, value_name = "NS")]
    namespace: Option<String>,
    /// Only these topics (relative or absolute names); default: all.
    #[arg(long, num_args = 1..)]
    topics: Vec<String>,
}

pub fn run(args: ExportArgs) -> anyhow::Result<()> {
    if args.namespace.is_some() && args.wfdb.is_none() && args.edf.is_none() {
        anyhow::bail!(
            "--namespace chooses the patient of --wfdb/--edf; for --csv, choose topics with --topics"
        );
    }
    if args.wfdb.is_some() || args.edf.is_some() {
        let comments = vec![format!("sh_cardio export of {}", args.file.display())];
        let targets = ExportTargets {
            wfdb: args.wfdb.as_deref(),
            edf: args.edf.as_deref(),
            namespace: args.namespace.as_deref(),
        };
        let out = export_waveforms(&args.file, targets, comments)?;
        print_wfdb_export(args.wfdb.as_deref(), &out);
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

/// What `export --wfdb`/`--edf` wrote, and where the record ends early.
fn print_wfdb_export(record: Option<&std::path::Path>, out: &WaveformsExport) {
    let ecg = match out.ecg {
        Some(ecg) => format!(
            "ECG {} Hz from ecg sample {}, {} samples ({} missing); ",
            ecg.rate_hz, ecg.origin_index, out.tally.ecg_samples, out.tally.ecg_missing
        ),
        None => "no ecg topic; ".to_string(),
    };
    let marks = if out.ecg.is_some() {
        "R peaks"
    } else {
        "beats"
    };
    let source = format!(
        "{ecg}ABP {} Hz from model time {} s, {} missing, {} left out",
        out.rate_hz, out.start_s, out.missing_samples, out.tally.pressure_left_out,
    );
    if let (Some(path), Some(written)) = (record, &out.record) {
        println!(
            "wrote WFDB record {} ({source}; {} frames; {} {marks})",
            path.display(),
            written.frames,
            out.beats
        );
    }
    if let Some(edf) = &out.edf {
        println!("wrote EDF+ file {}", edf_summary(edf));
        if out.record.is_none() {
            println!("  from the recording's {source}");
        }
    }
    if out.end != RecordEnd::EndOfRecording {
        eprintln!("note: the record ends {}", out.end);
    }
}
