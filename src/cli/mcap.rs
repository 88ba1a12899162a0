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
        /// Drop the messages of chunks whose CRC does not match (default: keep what parses).
        #[arg(long)]
        drop_bad_crc: bool,
    },
}

pub fn run(args: McapArgs) -> anyhow::Result<()> {
    match args.command {
        McapCommand::Info { file } => {
            let info =
                info::info_file(&file).with_context(|| format!("reading {}", file.display()))?;
            print!("{info}");
            Ok(())
        }
        McapCommand::Recover {
            input,
            output,
            drop_bad_crc,
        } => {
            let policy = if drop_bad_crc {
                BadCrcPolicy::Drop
            } else {
                BadCrcPolicy::Keep
            };
            let report = recover::recover_file(&input, &output, policy)?;
            print!("{report}");
            println!("wrote {}", output.display());
            Ok(())
        }
    }
}
