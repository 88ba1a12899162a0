//! `sh_cardio simulate` arguments.

/// Arguments of `sh_cardio simulate`.
#[derive(Debug, clap::Args)]
pub struct SimulateArgs {}

pub fn run(_args: SimulateArgs) -> anyhow::Result<()> {
    anyhow::bail!("`simulate` is being written")
}
