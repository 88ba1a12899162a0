//! Merging the shards of a map: every shard file in a directory must belong to the same map
//! (grid, settings, program version) and the same split; the merge says which shards are
//! missing and returns the rows of all points in point order.

use std::path::Path;

use super::error::MapError;
use super::run::{check_rows, shard_files};
use super::table::{self, MapFile};

/// Reads and checks every shard in `dir`; the merged map when none is missing.
pub fn merge(dir: &Path) -> Result<MapFile, MapError> {
    let files = shard_files(dir)?;
    let Some((first_path, first_shard)) = files.first().cloned() else {
        return Err(MapError::NoShards {
            dir: dir.to_owned(),
        });
    };
    let reference = table::read(&first_path)?;
    let total = reference.spec.grid.len();
    let mut present = vec![false; first_shard.count as usize];
    let mut rows = Vec::new();
    for (path, named) in files {
        let file = if path == first_path {
            reference.clone()
        } else {
            table::read(&path)?
        };
        if let Some((field, expected, found)) = reference.spec.difference(&file.spec) {
            return Err(MapError::OtherMap {
                path,
                field,
                expected,
                found,
            });
        }
        if file.shard != Some(named) || named.count != first_shard.count {
            return Err(MapError::OtherMap {
                path,
                field: "shard".into(),
                expected: format!("K/{}", first_shard.count),
                found: file.shard.map_or(table::MERGED.into(), |s| s.to_string()),
            });
        }
        check_rows(&path, named, total, &file.rows)?;
        present[named.index as usize] = true;
        rows.extend(file.rows);
    }
    let missing: Vec<u32> = (0..first_shard.count)
        .filter(|&k| !present[k as usize])
        .collect();
    if !missing.is_empty() {
        let missing_points = missing
            .iter()
            .map(|&k| {
                super::shard::Shard {
                    index: k,
                    count: first_shard.count,
                }
                .len(total)
            })
            .sum();
        return Err(MapError::Incomplete {
            missing_points,
            total_points: total,
            missing_shards: ranges(&missing),
            shard_count: first_shard.count,
        });
    }
    rows.sort_by_key(|r| r.point_index);
    Ok(MapFile {
        spec: reference.spec,
        shard: None,
        rows,
    })
}

/// `1,3-5,9`: ascending numbers as ranges, in the syntax of `sbatch --array`.
pub fn ranges(numbers: &[u32]) -> String {
    let mut parts: Vec<String> = Vec::new();
    let mut i = 0;
    while i < numbers.len() {
        let start = numbers[i];
        while i + 1 < numbers.len() && numbers[i + 1] == numbers[i] + 1 {
            i += 1;
        }
        parts.push(if numbers[i] == start {
            start.to_string()
        } else {
            format!("{start}-{}", numbers[i])
        });
        i += 1;
    }
    parts.join(",")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn missing_shards_are_listed_as_array_ranges() {
        assert_eq!(ranges(&[1, 3, 4, 5, 9]), "1,3-5,9");
        assert_eq!(ranges(&[0]), "0");
        assert_eq!(ranges(&[]), "");
    }
}
