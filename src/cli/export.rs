//! `sh_cardio export` arguments (owned by the export work).

/// Arguments of `sh_cardio export`.
#[derive(Debug, clap::Args)]
pub struct ExportArgs {}

pub fn run(_args: ExportArgs) -> anyhow::Result<()> {
    anyhow::bail!("`export` is being written")
}
