//! `sh_cardio`: the command-line entry point. Parses arguments and hands over to the library;
//! every subcommand's logic lives in `sh_cardio::*` (see the crate doc's Layout section).

mod cli;

use clap::Parser;

fn main() -> std::process::ExitCode {
    // `--ros-args ... [--]` sections follow rcl's rules, not clap's: take them out first.
    let (ordinary, ros) = sh_cardio::config::ros_args::split_command_line(std::env::args_os());
    let ros_tokens: Vec<String> = ros
        .iter()
        .map(|t| t.to_string_lossy().into_owned())
        .collect();
    let args = cli::Cli::parse_from(ordinary);
    match cli::run(args, &ros_tokens) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("error: {err:#}");
            std::process::ExitCode::FAILURE
        }
    }
}
