//! `sh_cardio replay` arguments (owned by the replay work).

/// Arguments of `sh_cardio replay`.
#[derive(Debug, clap::Args)]
pub struct ReplayArgs {}

pub fn run(_args: ReplayArgs) -> anyhow::Result<()> {
    anyhow::bail!("`replay` is being written")
}
