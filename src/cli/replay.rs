//! `sh_cardio replay FILE [--rate R] [--loop] [--topics ...]` (see docs/RECORDING.md).

use std::path::PathBuf;
use std::time::Duration;

use anyhow::Context as _;
use sh_cardio::live_view::LiveViewBind;
use sh_cardio::replay::{self, load, ReplayOptions};
use sh_cardio::ros::network::choose_network;
use sh_cardio::ros::NodeConfig;

use super::limits;

/// Arguments of `sh_cardio replay`.
#[derive(Debug, clap::Args)]
pub struct ReplayArgs {
    /// The MCAP recording (this project's or rosbag2's).
    file: PathBuf,
    #[arg(long, default_value_t = 1.0, value_parser = limits::REPLAY_RATE,
        help = limits::REPLAY_RATE.help("Speed relative to the recording (1 = as recorded, 10 = ten times faster)."))]
    rate: f64,
    /// Start over after the last message, until Ctrl-C.
    #[arg(long = "loop")]
    loop_playback: bool,
    /// Only these topics (relative or absolute names); default: all.
    #[arg(long, num_args = 1..)]
    topics: Vec<String>,
    /// Do not publish /clock (by default it is published from the recorded stamps unless the
    /// recording has its own /clock topic).
    #[arg(long)]
    no_clock: bool,
    #[arg(long, value_name = "SECONDS", value_parser = limits::REPLAY_WAIT_S,
        help = limits::REPLAY_WAIT_S.help("Wait up to this many seconds for a subscriber on every topic before starting."))]
    wait_for_subscribers: Option<f64>,
    #[arg(long, default_value_t = 0.0, value_name = "SECONDS", value_parser = limits::REPLAY_WAIT_S,
        help = limits::REPLAY_WAIT_S.help("Pause this many seconds before the first message."))]
    delay: f64,
    #[arg(long, value_name = "PORT", value_parser = limits::FOXGLOVE_PORT,
        help = limits::FOXGLOVE_PORT.help("Also serve the replayed topics over the Foxglove WebSocket protocol on this port, on 127.0.0.1 (0 = off, the default; see docs/LIVEVIEW.md)."))]
    foxglove_port: Option<u16>,
}

pub fn run(args: ReplayArgs) -> anyhow::Result<()> {
    // Loopback only: a replay has no configuration that could open it.
    let live_view = LiveViewBind::from_settings(
        args.foxglove_port.unwrap_or(0),
        sh_cardio::live_view::DEFAULT_ADDRESS,
        false,
    )?;
    let recording = load(&args.file, &args.topics)?;
    for (topic, why) in &recording.skipped {
        eprintln!("skipping {topic}: {why}");
    }
    let options = ReplayOptions {
        rate: args.rate,
        loop_playback: args.loop_playback,
        publish_clock: !args.no_clock,
        wait_for_subscribers: args.wait_for_subscribers.map(Duration::from_secs_f64),
        // In range: the flags' parsers bound them (`limits::REPLAY_WAIT_S`).
        delay: Duration::from_secs_f64(args.delay),
        ..ReplayOptions::default()
    };
    // Same discovery rules as the node: loopback unless ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET
    // (or config node.network: subnet), ROS_DOMAIN_ID honoured.
    let choice = choose_network(&NodeConfig::default(), |k| std::env::var(k).ok())?;
    eprintln!(
        "replaying {} messages on {} topics from {} at rate {} (domain {}, {:?}: {})",
        recording.messages.len(),
        recording.channels.len(),
        args.file.display(),
        args.rate,
        choice.domain_id,
        choice.range,
        choice.reason
    );
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .context("starting the tokio runtime")?;
    let report = runtime.block_on(replay::run(
        choice,
        live_view,
        recording,
        options,
        super::node::shutdown_signal(&runtime, None),
    ))?;
    for (topic, n) in &report.published {
        eprintln!("{topic}: {n} messages");
    }
    eprintln!(
        "{} passes, {} /clock messages, {} not published, max lateness {:?}",
        report.passes, report.clock_messages, report.not_published, report.max_lateness
    );
    Ok(())
}
