//! `sh_cardio node` arguments (owned by the node work).

/// Arguments of `sh_cardio node`.
#[derive(Debug, clap::Args)]
pub struct NodeArgs {}

pub fn run(_args: NodeArgs) -> anyhow::Result<()> {
    anyhow::bail!("`node` is being written")
}
