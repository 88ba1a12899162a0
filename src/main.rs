//! `sh_cardio`: the command-line entry point. Parses arguments and hands over to the library;
//! every subcommand's logic lives in `sh_cardio::*` (see the crate doc's Layout section).

mod cli;

use clap::Parser;

fn main() -> std::process::ExitCode {
    let args = cli::Cli::parse();
    match cli::run(args) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("error: {err:#}");
            std::process::ExitCode::FAILURE
        }
    }
}
