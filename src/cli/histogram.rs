//! `sh_cardio histogram` arguments.

/// Arguments of `sh_cardio histogram`.
#[derive(Debug, clap::Args)]
pub struct HistogramArgs {}

pub fn run(_args: HistogramArgs) -> anyhow::Result<()> {
    anyhow::bail!("`histogram` is being written")
}
