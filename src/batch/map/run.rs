//! Computing one shard of a map into its Parquet file, on all cores, resuming: a shard whose
//! file is already there and complete is not computed again.
//!
//! A shard's file appears only when complete (temporary file, fsync, rename), so a task killed
//! mid-way (pre-empted, `scancel`, out of time) leaves at most a `.NAME.PID.N.partial`
//! temporary file; the next run of the shard removes it and computes the shard again. A file
//! under the shard's name that does not read back as this shard of this map is refused, never
//! overwritten: it is someone's data.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use rayon::prelude::*;

use super::error::MapError;
use super::point::{compute, PointResult};
use super::shard::Shard;
use super::spec::MapSpec;
use super::table;

/// What [`run_shard`] did.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ShardOutcome {
    /// The shard was computed and written: its path and point count.
    Written { path: PathBuf, points: u64 },
    /// A complete file of this shard was already there.
    AlreadyComplete { path: PathBuf, points: u64 },
}

/// Computes `shard` of `spec` into `dir` (created if missing) on the current rayon pool;
/// `progress(done, total)` after each point.
pub fn run_shard(
    spec: &MapSpec,
    shard: Shard,
    dir: &Path,
    progress: &(dyn Fn(u64, u64) + Sync),
) -> Result<ShardOutcome, MapError> {
    std::fs::create_dir_all(dir).map_err(MapError::io(dir))?;
    let path = dir.join(shard.file_name());
    check_siblings(spec, shard, dir)?;
    let total = spec.grid.len();
    if path.exists() {
        let found = table::read(&path)?;
        check_rows(&path, shard, total, &found.rows)?;
        return Ok(ShardOutcome::AlreadyComplete {
            path,
            points: found.rows.len() as u64,
        });
    }
    remove_partials(dir, &shard.file_name())?;
    let points: Vec<u64> = shard.points(total).collect();
    let done = AtomicU64::new(0);
    let rows: Vec<PointResult> = points
        .par_iter()
        .map(|&i| {
            let row = compute(spec, i);
            progress(
                done.fetch_add(1, Ordering::Relaxed) + 1,
                points.len() as u64,
            );
            row
        })
        .collect();
    table::write(&path, spec, Some(shard), &rows)?;
    Ok(ShardOutcome::Written {
        path,
        points: rows.len() as u64,
    })
}

/// Refuses to add a shard to a directory holding shards of another map or another split.
fn check_siblings(spec: &MapSpec, shard: Shard, dir: &Path) -> Result<(), MapError> {
    for (path, _) in shard_files(dir)? {
        let (found, found_shard) = table::read_identity(&path)?;
        if let Some((field, expected, found)) = spec.difference(&found) {
            return Err(MapError::OtherMap {
                path,
                field,
                expected,
                found,
            });
        }
        match found_shard {
            Some(s) if s.count == shard.count => {}
            other => {
                return Err(MapError::OtherMap {
                    path,
                    field: "shard count".into(),
                    expected: shard.count.to_string(),
                    found: other.map_or(table::MERGED.into(), |s| s.count.to_string()),
                })
            }
        }
    }
    Ok(())
}

/// Checks that `rows` are exactly `shard`'s points of a `total`-point map, in order.
pub fn check_rows(
    path: &Path,
    shard: Shard,
    total: u64,
    rows: &[PointResult],
) -> Result<(), MapError> {
    let expected = shard.len(total);
    let in_order = rows.iter().map(|r| r.point_index).eq(shard.points(total));
    if rows.len() as u64 != expected || !in_order {
        return Err(MapError::Damaged {
            path: path.to_owned(),
            reason: format!(
                "holds {} rows, not the {expected} points of shard {shard} in order",
                rows.len()
            ),
        });
    }
    Ok(())
}

/// The shard files in `dir` (`shard-K-of-N.parquet`), sorted by name, each with its shard as
/// the name gives it.
pub fn shard_files(dir: &Path) -> Result<Vec<(PathBuf, Shard)>, MapError> {
    let mut files = Vec::new();
    for entry in std::fs::read_dir(dir).map_err(MapError::io(dir))? {
        let entry = entry.map_err(MapError::io(dir))?;
        let name = entry.file_name().to_string_lossy().into_owned();
        if let Some(shard) = parse_file_name(&name) {
            files.push((entry.path(), shard));
        }
    }
    files.sort_by(|a, b| a.0.cmp(&b.0));
    Ok(files)
}

/// The shard a file name `shard-K-of-N.parquet` names.
fn parse_file_name(name: &str) -> Option<Shard> {
    let rest = name.strip_prefix("shard-")?.strip_suffix(".parquet")?;
    let (k, n) = rest.split_once("-of-")?;
    let shard = Shard::new(k.parse().ok()?, n.parse().ok()?, name).ok()?;
    (shard.file_name() == name).then_some(shard)
}

/// Removes the temporary files a killed writer of `file_name` left in `dir`.
fn remove_partials(dir: &Path, file_name: &str) -> Result<(), MapError> {
    let prefix = format!(".{file_name}.");
    for entry in std::fs::read_dir(dir).map_err(MapError::io(dir))?.flatten() {
        let name = entry.file_name().to_string_lossy().into_owned();
        if name.starts_with(&prefix) && name.ends_with(".partial") {
            std::fs::remove_file(entry.path()).map_err(MapError::io(entry.path()))?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_canonical_shard_names_are_shards() {
        assert_eq!(
            parse_file_name("shard-0002-of-0004.parquet"),
            Some(Shard { index: 2, count: 4 })
        );
        assert_eq!(parse_file_name("shard-2-of-4.parquet"), None);
        assert_eq!(parse_file_name("shard-0004-of-0004.parquet"), None);
        assert_eq!(
            parse_file_name(".shard-0002-of-0004.parquet.1.0.partial"),
            None
        );
        assert_eq!(parse_file_name("map.parquet"), None);
    }
}
