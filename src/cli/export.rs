//! `sh_cardio export FILE --csv DIR`: one CSV per topic (see docs/RECORDING.md).

use std::path::PathBuf;

use sh_cardio::record::export::{export_csv, Decoders};

/// Arguments of `sh_cardio export`.
#[derive(Debug, clap::Args)]
pub struct ExportArgs {
    /// The MCAP recording (this project's or rosbag2's, for the same types).
    file: PathBuf,
    /// Directory for the CSV files (created if missing): one `<topic>.csv` per topic.
    #[arg(long, value_name = "DIR")]
    csv: PathBuf,
    /// Only these topics (relative or absolute names); default: all.
    #[arg(long, num_args = 1..)]
    topics: Vec<String>,
}

pub fn run(args: ExportArgs) -> anyhow::Result<()> {
    let decoders = Decoders::project();
    let report = export_csv(&args.file, &args.csv, &args.topics, &decoders)?;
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
