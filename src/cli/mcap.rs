//! `sh_cardio mcap` arguments (owned by the mcap work).

/// Arguments of `sh_cardio mcap`.
#[derive(Debug, clap::Args)]
pub struct McapArgs {}

pub fn run(_args: McapArgs) -> anyhow::Result<()> {
    anyhow::bail!("`mcap` is being written")
}
