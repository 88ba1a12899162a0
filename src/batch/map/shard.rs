//! Which points of a map one process computes: shard `K` of `N` takes the points whose number
//! is ≡ K (mod N). Pure: the environment is passed in as a lookup function.
//!
//! Strided rather than contiguous blocks because the cost of a point is not uniform over the
//! grid: points where ξ̂ > θ are refused without running, diverging runs stop early, and both
//! come in contiguous regions. Taking every N-th point gives every shard the same mix, so the
//! shards of an array job finish together and a cluster's wall time is the slowest shard's.
//!
//! Without `--shard`, the shard comes from the cluster's job-array variables:
//! - Slurm: `SLURM_ARRAY_TASK_ID` and `SLURM_ARRAY_TASK_COUNT` (with `SLURM_ARRAY_TASK_MIN`
//!   and `SLURM_ARRAY_TASK_STEP` so that `--array=1-8` or `--array=0-14:2` work too);
//! - Kubernetes Indexed Jobs: `JOB_COMPLETION_INDEX`, with the count in
//!   [`SHARD_COUNT_VARIABLE`] (Kubernetes does not pass the Job's `completions` to its pods;
//!   set the variable to the same number in the pod template).
//!
//! Otherwise the whole map is one shard, 0/1.

use std::fmt;
use std::str::FromStr;

use super::error::MapError;

/// Most shards a map may be split into.
pub const MAX_SHARDS: u32 = 1_000_000;

/// The variable giving the number of shards next to Kubernetes' `JOB_COMPLETION_INDEX`.
pub const SHARD_COUNT_VARIABLE: &str = "SH_CARDIO_SHARD_COUNT";

/// Shard `index` of `count`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// K, 0 ≤ K < N.
    pub index: u32,
    /// N ≥ 1.
    pub count: u32,
}

/// Where the shard came from, for the log line.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ShardSource {
    /// `--shard K/N`.
    Flag,
    /// Slurm's job-array variables.
    Slurm,
    /// Kubernetes' `JOB_COMPLETION_INDEX` and [`SHARD_COUNT_VARIABLE`].
    Kubernetes,
    /// Nothing: the whole map.
    Whole,
}

impl Shard {
    /// The whole map.
    pub const WHOLE: Shard = Shard { index: 0, count: 1 };

    /// Shard `index` of `count`, checked.
    pub fn new(index: u64, count: u64, spec: &str) -> Result<Shard, MapError> {
        let bad = |reason: String| MapError::BadShard {
            spec: spec.to_owned(),
            reason,
        };
        if count == 0 || count > u64::from(MAX_SHARDS) {
            return Err(bad(format!("N = {count}: allowed 1 ..= {MAX_SHARDS}")));
        }
        if index >= count {
            return Err(bad(format!("K = {index} must be below N = {count}")));
        }
        Ok(Shard {
            index: index as u32,
            count: count as u32,
        })
    }

    /// Whether point `point_index` belongs to this shard.
    pub fn contains(self, point_index: u64) -> bool {
        point_index % u64::from(self.count) == u64::from(self.index)
    }

    /// The numbers of this shard's points among `total`, ascending.
    pub fn points(self, total: u64) -> impl Iterator<Item = u64> {
        (u64::from(self.index)..total).step_by(self.count as usize)
    }

    /// How many of `total` points this shard holds.
    pub fn len(self, total: u64) -> u64 {
        let (k, n) = (u64::from(self.index), u64::from(self.count));
        if total > k {
            (total - k).div_ceil(n)
        } else {
            0
        }
    }

    /// Whether this shard holds none of `total` points.
    pub fn is_empty(self, total: u64) -> bool {
        self.len(total) == 0
    }

    /// The shard's file name, `shard-K-of-N.parquet` with K and N zero-padded to the same width
    /// so that a directory listing sorts them.
    pub fn file_name(self) -> String {
        let width = self.count.to_string().len().max(4);
        format!(
            "shard-{:0width$}-of-{:0width$}.parquet",
            self.index, self.count
        )
    }

    /// The shard named by `--shard` (if given), else by the environment (`var` looks a
    /// variable up), else the whole map.
    pub fn select(
        flag: Option<&str>,
        var: impl Fn(&str) -> Option<String>,
    ) -> Result<(Shard, ShardSource), MapError> {
        if let Some(spec) = flag {
            return Ok((spec.parse()?, ShardSource::Flag));
        }
        if let Some(id) = var("SLURM_ARRAY_TASK_ID") {
            let number = |name: &str, default: u64| -> Result<u64, MapError> {
                var(name).map_or(Ok(default), |v| parse_count(name, &v))
            };
            let id = parse_count("SLURM_ARRAY_TASK_ID", &id)?;
            let count = match var("SLURM_ARRAY_TASK_COUNT") {
                Some(v) => parse_count("SLURM_ARRAY_TASK_COUNT", &v)?,
                None => return Err(missing("SLURM_ARRAY_TASK_COUNT", "SLURM_ARRAY_TASK_ID")),
            };
            let (min, step) = (
                number("SLURM_ARRAY_TASK_MIN", 0)?,
                number("SLURM_ARRAY_TASK_STEP", 1)?,
            );
            let spec = format!("SLURM_ARRAY_TASK_ID={id} of SLURM_ARRAY_TASK_COUNT={count}");
            let index = id
                .checked_sub(min)
                .map(|d| d / step.max(1))
                .unwrap_or(u64::MAX);
            return Ok((Shard::new(index, count, &spec)?, ShardSource::Slurm));
        }
        if let Some(index) = var("JOB_COMPLETION_INDEX") {
            let index = parse_count("JOB_COMPLETION_INDEX", &index)?;
            let count = match var(SHARD_COUNT_VARIABLE) {
                Some(v) => parse_count(SHARD_COUNT_VARIABLE, &v)?,
                None => return Err(missing(SHARD_COUNT_VARIABLE, "JOB_COMPLETION_INDEX")),
            };
            let spec = format!("JOB_COMPLETION_INDEX={index} of {SHARD_COUNT_VARIABLE}={count}");
            return Ok((Shard::new(index, count, &spec)?, ShardSource::Kubernetes));
        }
        Ok((Shard::WHOLE, ShardSource::Whole))
    }
}

fn parse_count(name: &str, text: &str) -> Result<u64, MapError> {
    text.trim().parse().map_err(|_| MapError::BadShard {
        spec: format!("{name}={text}"),
        reason: "not a whole number ≥ 0".into(),
    })
}

fn missing(name: &str, beside: &str) -> MapError {
    MapError::BadShard {
        spec: format!("{beside} without {name}"),
        reason: format!("set {name} too, or pass --shard K/N"),
    }
}

impl FromStr for Shard {
    type Err = MapError;
    /// `K/N`.
    fn from_str(spec: &str) -> Result<Shard, MapError> {
        let bad = || MapError::BadShard {
            spec: spec.to_owned(),
            reason: "expected K/N with whole numbers 0 ≤ K < N".into(),
        };
        let (k, n) = spec.split_once('/').ok_or_else(bad)?;
        let k: u64 = k.trim().parse().map_err(|_| bad())?;
        let n: u64 = n.trim().parse().map_err(|_| bad())?;
        Shard::new(k, n, spec)
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashMap;

    fn env(pairs: &[(&str, &str)]) -> impl Fn(&str) -> Option<String> {
        let map: HashMap<String, String> = pairs
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
        move |name| map.get(name).cloned()
    }

    #[test]
    fn shards_partition_the_points_with_a_stride() {
        let shards: Vec<Shard> = (0..4).map(|k| Shard::new(k, 4, "").unwrap()).collect();
        let mut seen: Vec<u64> = shards.iter().flat_map(|s| s.points(10)).collect();
        seen.sort();
        assert_eq!(seen, (0..10).collect::<Vec<_>>());
        assert_eq!(shards[1].points(10).collect::<Vec<_>>(), vec![1, 5, 9]);
        assert_eq!(
            shards.iter().map(|s| s.len(10)).collect::<Vec<_>>(),
            [3, 3, 2, 2]
        );
        assert!(shards[3].contains(7) && !shards[3].contains(8));
        assert!(Shard::new(5, 8, "").unwrap().is_empty(3));
        assert_eq!(shards[2].file_name(), "shard-0002-of-0004.parquet");
    }

    #[test]
    fn bad_shard_specs_are_refused_with_the_reason() {
        for spec in ["4/4", "5/4", "0/0", "1", "a/2", "-1/2", "1/2000000"] {
            let err = spec.parse::<Shard>().unwrap_err();
            assert!(matches!(err, MapError::BadShard { .. }), "{spec}: {err}");
        }
        assert_eq!(
            "3/4".parse::<Shard>().unwrap(),
            Shard { index: 3, count: 4 }
        );
        assert!("4/4"
            .parse::<Shard>()
            .unwrap_err()
            .to_string()
            .contains("K = 4 must be below N = 4"));
    }

    #[test]
    fn the_environment_names_the_shard_when_no_flag_does() {
        let slurm = env(&[
            ("SLURM_ARRAY_TASK_ID", "2"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
        ]);
        assert_eq!(
            Shard::select(None, &slurm).unwrap(),
            (Shard { index: 2, count: 4 }, ShardSource::Slurm)
        );
        assert_eq!(
            Shard::select(Some("1/3"), &slurm).unwrap().0,
            Shard { index: 1, count: 3 }
        );
        // --array=1-4 and --array=0-6:2
        let one_based = env(&[
            ("SLURM_ARRAY_TASK_ID", "4"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
        ]);
        assert_eq!(
            Shard::select(None, one_based).unwrap().0,
            Shard { index: 3, count: 4 }
        );
        let stepped = env(&[
            ("SLURM_ARRAY_TASK_ID", "6"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
            ("SLURM_ARRAY_TASK_STEP", "2"),
        ]);
        assert_eq!(
            Shard::select(None, stepped).unwrap().0,
            Shard { index: 3, count: 4 }
        );
        let k8s = env(&[("JOB_COMPLETION_INDEX", "5"), (SHARD_COUNT_VARIABLE, "10")]);
        assert_eq!(
            Shard::select(None, k8s).unwrap(),
            (
                Shard {
                    index: 5,
                    count: 10
                },
                ShardSource::Kubernetes
            )
        );
        assert!(Shard::select(None, env(&[("JOB_COMPLETION_INDEX", "5")])).is_err());
        assert!(Shard::select(
            None,
            env(&[
                ("SLURM_ARRAY_TASK_ID", "x"),
                ("SLURM_ARRAY_TASK_COUNT", "2")
            ])
        )
        .is_err());
        assert_eq!(
            Shard::select(None, env(&[])).unwrap(),
            (Shard::WHOLE, ShardSource::Whole)
        );
    }
}
