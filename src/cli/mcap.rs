//! `sh_cardio mcap info FILE` and `sh_cardio mcap recover IN OUT` (see docs/RECORDING.md).

use std::path::PathBuf;

use anyhow::Context;
use sh_cardio::record::{info, recover, scan::BadCrcPolicy};

/// Arguments of `sh_cardio mcap`.
#[derive(Debug, clap::Args)]
pub struct McapArgs {
    #[command(subcommand)]
    command: McapCommand,
}

#[derive(Debug, clap::Subcommand)]
enum McapCommand {
    /// Topics with types and message counts, time range, metadata, and whether the file is
    /// complete (also works on a truncated file).
    Info {
        /// The MCAP file.
        file: PathBuf,
    },
    /// Rebuild a valid, indexed MCAP from a truncated or damaged one, keeping every complete
    /// message (like `mcap recover`).
    Recover {
        /// The damaged file (read only).
        input: PathBuf,
        /// The repaired file to write.
        output: PathBuf,
        /// Keep the messages of damaged chunks (CRC mismatch, broken compression) where they
        /// still parse; they may be altered (default: drop such chunks' messages, as `mcap
        /// recover` does).
        #[arg(long)]
        keep_bad_crc: bool,
    },
}

pub fn run(args: McapArgs) -> anyhow::Result<()> {
    match args.command {
        McapCommand::Info { file } => {
            let info =
                info::info_file(&file).with_context(|| format!("reading {}", file.display()))?;
            print_ignoring_closed_pipe(&info.to_string())
        }
        McapCommand::Recover {
            input,
            output,
            keep_bad_crc,
        } => {
            let policy = if keep_bad_crc {
                BadCrcPolicy::Keep
            } else {
                BadCrcPolicy::Drop
            };
            let report = recover::recover_file(&input, &output, policy).with_context(|| {
                format!("recovering {} into {}", input.display(), output.display())
            })?;
            print_ignoring_closed_pipe(&format!("{report}wrote {}\n", output.display()))
        }
    }
}

/// Prints to stdout; a reader that went away (`| head`) is not an error.
fn print_ignoring_closed_pipe(text: &str) -> anyhow::Result<()> {
    use std::io::Write as _;
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        other => Ok(other?),
    }
}
