//! Regime maps: the model over a grid of two parameters (the paper's two delays, θ_cNa ×
//! θ_vNa), optionally a third (e.g. the noise ξ̂) and several seeds per point; per point the RR
//! statistics, pressures, the number of distinct RR values and the regime they make
//! (regular / periodic-k / irregular). Split into shards for a cluster's job array, each shard
//! one Parquet file, merged into one.
//!
//! | module | owns |
//! |---|---|
//! | [`grid`] | axes, their values and limits, point numbering, a point's parameters (pure) |
//! | [`seeds`] | every run's seed from the map's seed and the run's number (SplitMix64, pure) |
//! | [`regime`] | the regime rule: distinct RR values at a stated tolerance (pure; lives in [`crate::hrv::regime`], which the ward monitor shares) |
//! | [`shard`] | which points a shard takes (every N-th), from `--shard` or the job-array environment (pure) |
//! | [`spec`] | a map's identity: grid, run settings, program version |
//! | [`point`] | one point's runs and its row |
//! | [`table`] | the Parquet files: schema, metadata, writing (atomic) and reading |
//! | [`run`] | computing one shard on all cores, resuming |
//! | [`merge`] | checking and merging the shards |
//! | [`figures`] | the heat maps of regime and RR spread |
//!
//! A point's row depends only on the map's identity and the point's number, never on the
//! shard, thread or order it was computed in: its seeds come from its number, and its run is
//! [`crate::batch::attractor::after_transient`], the same run a `sweep` makes for one value.

pub mod error;
pub mod figures;
pub mod grid;
pub mod merge;
pub mod point;
pub use crate::hrv::regime;
pub mod run;
pub mod seeds;
pub mod shard;
pub mod spec;
pub mod table;

pub use error::MapError;
pub use grid::{Axis, Grid};
pub use point::PointResult;
pub use shard::{Shard, ShardSource};
pub use spec::MapSpec;
