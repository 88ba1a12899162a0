//! Shared model options (--config, --preset, --set) for subcommands that build a model.
