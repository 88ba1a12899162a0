//! The one error type of regime maps, with the numbers that explain each refusal.

use std::path::PathBuf;

use crate::model::ParamError;

/// Why a map (or one shard of it, or a merge) could not be computed or written.
///
/// Every variant is reported before anything is overwritten: grid and shard checks run before
/// any compute, shards are written atomically, and a merge writes nothing unless every check
/// passed. None is cured by retrying the same command except [`MapError::Io`] (disk full,
/// permissions) and [`MapError::Incomplete`] (run the missing shards first).
#[derive(Debug, thiserror::Error)]
pub enum MapError {
    /// An axis specification that is not `NAME=FROM:TO:STEP` or `NAME=V1,V2,...`.
    #[error("axis `{spec}`: {reason}")]
    BadAxis { spec: String, reason: String },
    /// An axis names a model parameter that does not exist (or is not a number).
    #[error("axis `{axis}`: unknown model parameter `{name}` (the numeric keys of config/default.yaml's `model:` section)")]
    UnknownParameter { axis: String, name: String },
    /// An axis value outside the parameter's valid range (the model's own validation).
    #[error("axis `{axis}`: {source}")]
    OutOfRange {
        axis: String,
        #[source]
        source: ParamError,
    },
    /// Two axes set the same parameter.
    #[error("parameter `{name}` is on two axes")]
    DuplicateParameter { name: String },
    /// One axis has more values than [`super::grid::MAX_AXIS_VALUES`].
    #[error("axis `{axis}` has {} values: at most {max} per axis", number(*count))]
    AxisTooLong {
        axis: String,
        count: f64,
        max: usize,
    },
    /// The grid has more points (or runs, with seeds) than the limits allow.
    #[error("the grid has {} {what}: at most {max}", number(*count))]
    GridTooLarge {
        what: &'static str,
        count: f64,
        max: u64,
    },
    /// A run-length, seed-count or thread-count setting outside its stated range.
    #[error("{name} = {}: allowed {} ..= {}", number(*value), number(*min), number(*max))]
    BadSetting {
        name: &'static str,
        value: f64,
        min: f64,
        max: f64,
    },
    /// The transient is not shorter than the run.
    #[error("transient_s = {transient_s} s leaves nothing of duration_s = {duration_s} s")]
    NoBeatsKept { transient_s: f64, duration_s: f64 },
    /// `--shard` that is not `K/N` with 0 ≤ K < N ≤ [`super::shard::MAX_SHARDS`].
    #[error("shard `{spec}`: {reason}")]
    BadShard { spec: String, reason: String },
    /// A shard file of another map (other grid, settings or program version) where this
    /// map's shard, or another shard of the map being merged, was expected.
    #[error(
        "{path}: belongs to another map: {field} differs (expected {expected}, found {found})"
    )]
    OtherMap {
        path: PathBuf,
        field: String,
        expected: String,
        found: String,
    },
    /// A file that is not a readable shard or map (truncated, not Parquet, wrong columns).
    #[error("{path}: damaged or not a map shard: {reason}")]
    Damaged { path: PathBuf, reason: String },
    /// A merge found no shard files.
    #[error("{dir}: no shard files (shard-*-of-*.parquet)")]
    NoShards { dir: PathBuf },
    /// A merge found shards missing: which shards, and how many points they hold.
    #[error("{missing_points} of {total_points} points are missing: shards {missing_shards} of {shard_count} have not been written (rerun them, e.g. sbatch --array={missing_shards} ...)")]
    Incomplete {
        missing_points: u64,
        total_points: u64,
        missing_shards: String,
        shard_count: u32,
    },
    /// A file could not be read or written.
    #[error("{path}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// A figure could not be drawn.
    #[error(transparent)]
    Plot(#[from] crate::plot::PlotError),
}

impl MapError {
    /// An I/O error on `path`.
    pub fn io(path: impl Into<PathBuf>) -> impl FnOnce(std::io::Error) -> MapError {
        let path = path.into();
        move |source| MapError::Io { path, source }
    }
}

/// A number as people write it: `1000`, `0.05`, but `1e300` rather than 301 digits.
fn number(value: f64) -> String {
    if value == 0.0 || (1e-4..1e15).contains(&value.abs()) || !value.is_finite() {
        format!("{value}")
    } else {
        format!("{value:e}")
    }
}
