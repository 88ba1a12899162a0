//! `sh_cardio reproduce` arguments.

/// Arguments of `sh_cardio reproduce`.
#[derive(Debug, clap::Args)]
pub struct ReproduceArgs {}

pub fn run(_args: ReproduceArgs) -> anyhow::Result<()> {
    anyhow::bail!("`reproduce` is being written")
}
