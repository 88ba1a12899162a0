//! A map's identity: grid, run settings and program version. Every shard file carries it (as
//! JSON in the Parquet key-value metadata), and a merge accepts only shards whose identity is
//! the same, field for field.

use serde::{Deserialize, Serialize};

use crate::model::Params;

use super::error::MapError;
use super::grid::Grid;
use super::regime::{DISTINCT_TOLERANCE_S, MAX_PERIOD};

/// Longest run per point, s of simulated time: memory per run grows with the beats (about 24
/// bytes per beat), and 10⁵ s is 100 times the paper's 1000 s.
pub const MAX_DURATION_S: f64 = 100_000.0;
/// Shortest run per point, s: one step of the finest step the model accepts is 1 µs, but a
/// run shorter than a millisecond has no beat to keep.
pub const MIN_DURATION_S: f64 = 0.001;
/// Most seeds per point.
pub const MAX_SEEDS_PER_POINT: u32 = 1_000;

/// Everything that decides a map's rows.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MapSpec {
    /// `sh_cardio`'s version: another version may compute other bits.
    pub program_version: String,
    /// The axes and their values.
    pub grid: Grid,
    /// Runs per point, each with its own seed (1 = one run per point).
    pub seeds_per_point: u32,
    /// The map's seed, from which every run's seed is derived ([`super::seeds`]).
    pub map_seed: u64,
    /// Simulated time per run, s, transient included.
    pub duration_s: f64,
    /// Discarded start of each run, s.
    pub transient_s: f64,
    /// The preset the base parameters started from.
    pub preset: String,
    /// Every model parameter not on an axis.
    pub base: Params,
    /// The regime rule's tolerance, s ([`super::regime`]).
    pub distinct_tolerance_s: f64,
    /// The regime rule's largest period.
    pub max_period: u64,
}

/// This program's version, as written into every shard.
pub const PROGRAM_VERSION: &str = env!("CARGO_PKG_VERSION");

impl MapSpec {
    /// A map of `grid` over `base`, checked: 1 ..= [`MAX_SEEDS_PER_POINT`] seeds, a duration in
    /// (0, [`MAX_DURATION_S`]] and a transient in [0, duration).
    pub fn new(
        grid: Grid,
        base: Params,
        preset: String,
        map_seed: u64,
        seeds_per_point: u32,
        (duration_s, transient_s): (f64, f64),
    ) -> Result<MapSpec, MapError> {
        let setting = |name, value: f64, min, max| {
            if value.is_finite() && value >= min && value <= max {
                Ok(())
            } else {
                Err(MapError::BadSetting {
                    name,
                    value,
                    min,
                    max,
                })
            }
        };
        setting(
            "seeds",
            f64::from(seeds_per_point),
            1.0,
            f64::from(MAX_SEEDS_PER_POINT),
        )?;
        setting("duration_s", duration_s, MIN_DURATION_S, MAX_DURATION_S)?;
        setting("transient_s", transient_s, 0.0, MAX_DURATION_S)?;
        if transient_s >= duration_s {
            return Err(MapError::NoBeatsKept {
                transient_s,
                duration_s,
            });
        }
        Ok(MapSpec {
            program_version: PROGRAM_VERSION.to_owned(),
            grid,
            seeds_per_point,
            map_seed,
            duration_s,
            transient_s,
            preset,
            base,
            distinct_tolerance_s: DISTINCT_TOLERANCE_S,
            max_period: MAX_PERIOD,
        })
    }

    /// The identity as it is stored in a shard's metadata.
    pub fn to_json(&self) -> String {
        serde_json::to_string(self).unwrap_or_default()
    }

    /// The first field in which `found` differs from `self`: its name and both values (as
    /// JSON), or `None` when they are the same map.
    pub fn difference(&self, found: &MapSpec) -> Option<(String, String, String)> {
        let (a, b) = (
            serde_json::to_value(self).ok()?,
            serde_json::to_value(found).ok()?,
        );
        let (serde_json::Value::Object(a), serde_json::Value::Object(b)) = (a, b) else {
            return None;
        };
        a.iter().find_map(|(key, expected)| {
            let got = b.get(key).cloned().unwrap_or(serde_json::Value::Null);
            (got != *expected).then(|| (key.clone(), short(expected), short(&got)))
        })
    }
}

/// A JSON value cut to a readable length for an error message.
fn short(value: &serde_json::Value) -> String {
    const MAX_CHARS: usize = 120;
    let text = value.to_string();
    if text.chars().count() <= MAX_CHARS {
        text
    } else {
        text.chars().take(MAX_CHARS).collect::<String>() + "…"
    }
}

#[cfg(test)]
mod tests {
    use super::super::grid::Axis;
    use super::*;

    fn spec(seeds: u32, length: (f64, f64)) -> Result<MapSpec, MapError> {
        let base = Params::default();
        let axes = vec![
            Axis::parse("theta_cna_s=1,2").unwrap(),
            Axis::parse("theta_vna_s=1.65").unwrap(),
        ];
        let grid = Grid::new(axes, &base, seeds)?;
        MapSpec::new(grid, base, "printed".into(), 1, seeds, length)
    }

    #[test]
    fn settings_outside_their_ranges_are_refused() {
        assert!(spec(1, (1000.0, 500.0)).is_ok());
        assert!(matches!(
            spec(0, (1000.0, 500.0)),
            Err(MapError::BadSetting { name: "seeds", .. })
        ));
        assert!(matches!(
            spec(1, (1e300, 500.0)),
            Err(MapError::BadSetting {
                name: "duration_s",
                ..
            })
        ));
        assert!(matches!(
            spec(1, (f64::NAN, 0.0)),
            Err(MapError::BadSetting { .. })
        ));
        assert!(matches!(
            spec(1, (100.0, -1.0)),
            Err(MapError::BadSetting {
                name: "transient_s",
                ..
            })
        ));
        assert!(matches!(
            spec(1, (100.0, 100.0)),
            Err(MapError::NoBeatsKept { .. })
        ));
    }

    #[test]
    fn the_difference_names_the_first_field_that_differs() {
        let a = spec(1, (1000.0, 500.0)).unwrap();
        assert_eq!(a.difference(&a.clone()), None);
        let b = MapSpec {
            duration_s: 2000.0,
            ..a.clone()
        };
        assert_eq!(
            a.difference(&b),
            Some(("duration_s".into(), "1000.0".into(), "2000.0".into()))
        );
        let back: MapSpec = serde_json::from_str(&a.to_json()).unwrap();
        assert_eq!(back, a);
    }
}
