//! `sh_cardio sweep` arguments.

/// Arguments of `sh_cardio sweep`.
#[derive(Debug, clap::Args)]
pub struct SweepArgs {}

pub fn run(_args: SweepArgs) -> anyhow::Result<()> {
    anyhow::bail!("`sweep` is being written")
}
