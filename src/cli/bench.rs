//! `sh_cardio bench` arguments.

/// Arguments of `sh_cardio bench`.
#[derive(Debug, clap::Args)]
pub struct BenchArgs {}

pub fn run(_args: BenchArgs) -> anyhow::Result<()> {
    anyhow::bail!("`bench` is being written")
}
