//! Command-line surface of the `sh_cardio` binary: one subcommand per job. Each subcommand's
//! arguments live in the module named for it; this file only lists them and dispatches.

mod bench;
mod cohort;
mod ecg_args;
mod export;
mod histogram;
mod hrv;
mod interrupt;
mod limits;
mod map;
mod mcap;
mod model_args;
mod node;
mod replay;
mod reproduce;
mod simulate;
mod sweep;

use clap::{Parser, Subcommand};

/// Seidel-Herzel baroreflex model with stochastic sympathetic delays: batch experiments and a
/// real-time ROS 2 node.
#[derive(Debug, Parser)]
#[command(name = "sh_cardio", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Run the model faster than real time and write per-beat (and optionally per-sample) CSV.
    Simulate(simulate::SimulateArgs),
    /// Bifurcation diagram: RR intervals against one swept parameter (all cores).
    Sweep(sweep::SweepArgs),
    /// Regime map over two or three parameters (all cores, shardable for a cluster), Parquet
    /// results and heat maps; `map merge DIR` joins the shards.
    Map(map::MapArgs),
    /// RR-interval histograms with a log-scale probability axis, model and/or real data.
    Histogram(histogram::HistogramArgs),
    /// Regenerate every figure of the paper the model can produce, with a claims report.
    Reproduce(reproduce::ReproduceArgs),
    /// Measure simulation speed (simulated seconds per CPU second) and sweep wall time.
    Bench(bench::BenchArgs),
    /// Run the real-time ROS 2 node (the main job).
    Node(node::NodeArgs),
    /// Run a ward: many simulated patients that differ, each a ROS 2 node in its own
    /// namespace, in one process and one DDS participant.
    Cohort(cohort::CohortArgs),
    /// MCAP file tools: info, recover.
    Mcap(mcap::McapArgs),
    /// Republish a recording on its topics with its original timing.
    Replay(replay::ReplayArgs),
    /// Export a recording to one CSV file per topic.
    Export(export::ExportArgs),
    /// Heart-rate variability: the live ROS 2 node (heartbeat in, hrv out), or with
    /// `--input FILE` the offline analysis of beats.csv, RR text or an MCAP recording.
    Hrv(hrv::HrvArgs),
}

/// Runs the parsed command line. `ros_tokens` are the arguments of its `--ros-args`
/// sections, which only `node` and `hrv` take.
pub fn run(cli: Cli, ros_tokens: &[String]) -> anyhow::Result<()> {
    if !ros_tokens.is_empty() && !matches!(cli.command, Command::Node(_) | Command::Hrv(_)) {
        anyhow::bail!("--ros-args is only for `sh_cardio node` and `sh_cardio hrv`");
    }
    match cli.command {
        Command::Simulate(args) => simulate::run(args),
        Command::Sweep(args) => sweep::run(args),
        Command::Map(args) => map::run(args),
        Command::Histogram(args) => histogram::run(args),
        Command::Reproduce(args) => reproduce::run(args),
        Command::Bench(args) => bench::run(args),
        Command::Node(args) => node::run(args, ros_tokens),
        Command::Cohort(args) => cohort::run(args),
        Command::Mcap(args) => mcap::run(args),
        Command::Replay(args) => replay::run(args),
        Command::Export(args) => export::run(args),
        Command::Hrv(args) => hrv::run(args, ros_tokens),
    }
}

#[cfg(test)]
mod tests {
    use std::any::TypeId;

    use clap::CommandFactory;

    /// Every numeric flag of every subcommand, as `subcommand path --flag`.
    fn numeric_flags(cmd: &clap::Command, path: &str, out: &mut Vec<(String, String)>) {
        let numeric = [
            TypeId::of::<f64>(),
            TypeId::of::<u64>(),
            TypeId::of::<usize>(),
            TypeId::of::<u32>(),
            TypeId::of::<u16>(),
            TypeId::of::<u8>(),
            TypeId::of::<i64>(),
        ];
        for arg in cmd.get_arguments() {
            let type_id = arg.get_value_parser().type_id();
            if numeric.iter().any(|t| type_id == *t) {
                let help = arg.get_help().map(|h| h.to_string()).unwrap_or_default();
                out.push((format!("{path} --{}", arg.get_long().unwrap_or("?")), help));
            }
        }
        for sub in cmd.get_subcommands() {
            numeric_flags(sub, &format!("{path} {}", sub.get_name()), out);
        }
    }

    #[test]
    fn every_numeric_flag_states_its_allowed_range_in_its_help() {
        let mut flags = Vec::new();
        numeric_flags(&super::Cli::command(), "sh_cardio", &mut flags);
        assert!(flags.len() > 30, "{flags:?}");
        for (flag, help) in &flags {
            assert!(
                help.contains(" Allowed: "),
                "{flag}: its help states no range: {help:?}"
            );
        }
    }
}
