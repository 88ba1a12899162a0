//! The grid of a regime map: two or three axes, each one model parameter (or several set to
//! the same value, `xi_cna_s+xi_vna_s`) with its values, the numbering of the points, and the
//! parameters of each point. Pure: no I/O, no clocks.
//!
//! Points are numbered with the first axis fastest: point `i` has coordinates
//! `(i mod nx, (i / nx) mod ny, i / (nx·ny))`. The number is what seeds and shards are derived
//! from, so it is part of a map's identity (the axes' order and values are in its metadata).

use serde::{Deserialize, Serialize};
use serde_yaml::Value;

use crate::model::{ParamError, Params};

use super::error::MapError;

/// Most values one axis may have.
pub const MAX_AXIS_VALUES: usize = 10_000;
/// Most points a grid may have (the product of its axes' lengths).
pub const MAX_POINTS: u64 = 1_000_000;
/// Most runs a map may ask for: points × seeds per point.
pub const MAX_RUNS: u64 = 10_000_000;

/// Slack on `(to - from) / step` so that `0:4:0.05` includes 4 despite rounding.
const RANGE_SLACK: f64 = 1e-9;
/// Values are rounded to this many parts of a unit, as `sweep` rounds its values, so that
/// `0 + 33·0.05` is 1.65 and a map's column matches a sweep's rows.
const VALUE_ROUNDING: f64 = 1e12;

/// One axis: the parameters it sets (one, or several set together) and its values in order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Axis {
    /// Model parameter names as in config/default.yaml (`theta_cna_s`, `initial.p_mmhg`).
    pub params: Vec<String>,
    /// The values, strictly increasing, in the parameters' units.
    pub values: Vec<f64>,
}

impl Axis {
    /// Parses `NAME=FROM:TO:STEP` (both ends included when the range is a whole number of
    /// steps) or `NAME=V1,V2,...` (strictly increasing). `NAME` may be `A+B` to set several
    /// parameters to each value. The length is checked before anything is allocated.
    pub fn parse(spec: &str) -> Result<Axis, MapError> {
        let bad = |reason: &str| MapError::BadAxis {
            spec: spec.to_owned(),
            reason: reason.to_owned(),
        };
        let (names, values) = spec
            .split_once('=')
            .ok_or_else(|| bad("expected NAME=FROM:TO:STEP or NAME=V1,V2,..."))?;
        let params: Vec<String> = names.split('+').map(|n| n.trim().to_owned()).collect();
        if params.iter().any(String::is_empty) {
            return Err(bad("empty parameter name"));
        }
        let number = |text: &str| -> Result<f64, MapError> {
            let v: f64 = text
                .trim()
                .parse()
                .map_err(|_| bad(&format!("`{text}` is not a number")))?;
            if v.is_finite() {
                Ok(v)
            } else {
                Err(bad(&format!("`{text}` is not a finite number")))
            }
        };
        let values = match values.split(':').collect::<Vec<_>>()[..] {
            [from, to, step] => range(spec, number(from)?, number(to)?, number(step)?)?,
            [list] => {
                let values = list.split(',').map(number).collect::<Result<Vec<_>, _>>()?;
                if values.len() > MAX_AXIS_VALUES {
                    return Err(MapError::AxisTooLong {
                        axis: spec.to_owned(),
                        count: values.len() as f64,
                        max: MAX_AXIS_VALUES,
                    });
                }
                if values.windows(2).any(|w| w[1] <= w[0]) {
                    return Err(bad("list values must be strictly increasing"));
                }
                values
            }
            _ => return Err(bad("expected FROM:TO:STEP or a comma-separated list")),
        };
        Ok(Axis { params, values })
    }

    /// The name of the axis and of its Parquet column: the parameter names joined by `+`.
    pub fn name(&self) -> String {
        self.params.join("+")
    }

    /// Number of values.
    pub fn len(&self) -> usize {
        self.values.len()
    }

    /// Whether the axis has no values (never true for a parsed axis).
    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }
}

/// `from + i·step` for i = 0, 1, ... while ≤ `to`, rounded as `sweep` rounds.
fn range(spec: &str, from: f64, to: f64, step: f64) -> Result<Vec<f64>, MapError> {
    let bad = |reason: String| MapError::BadAxis {
        spec: spec.to_owned(),
        reason,
    };
    if step <= 0.0 {
        return Err(bad(format!("step = {step} must be > 0")));
    }
    if to < from {
        return Err(bad(format!("to = {to} is below from = {from}")));
    }
    // counted in f64 first: a tiny step must be refused, not allocated
    let count = ((to - from) / step + RANGE_SLACK).floor() + 1.0;
    if count.is_nan() || count > MAX_AXIS_VALUES as f64 {
        return Err(MapError::AxisTooLong {
            axis: spec.to_owned(),
            count,
            max: MAX_AXIS_VALUES,
        });
    }
    Ok((0..count as usize)
        .map(|i| ((from + i as f64 * step) * VALUE_ROUNDING).round() / VALUE_ROUNDING)
        .collect())
}

/// Two or three axes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Grid {
    /// x (fastest), y and optionally z.
    pub axes: Vec<Axis>,
}

/// Where a point lies: its number and its index on each axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct GridPoint {
    /// The point's number (first axis fastest).
    pub index: u64,
    /// Index on each axis (unused entries 0).
    pub coords: [usize; 3],
}

impl Grid {
    /// A grid of `axes` (two or three), refused when a parameter repeats, is unknown or not a
    /// number in `base`, an axis value is outside its parameter's valid range, or the grid
    /// has more than [`MAX_POINTS`] points or `seeds` × points exceeds [`MAX_RUNS`].
    pub fn new(axes: Vec<Axis>, base: &Params, seeds: u32) -> Result<Grid, MapError> {
        let mut names: Vec<&str> = Vec::new();
        for axis in &axes {
            for name in &axis.params {
                if names.contains(&name.as_str()) {
                    return Err(MapError::DuplicateParameter { name: name.clone() });
                }
                names.push(name);
            }
        }
        let grid = Grid { axes };
        grid.check_size(seeds)?;
        let tree = serde_yaml::to_value(base).unwrap_or(Value::Null);
        for axis in &grid.axes {
            check_axis(axis, base, &tree)?;
        }
        Ok(grid)
    }

    /// Checks the shape alone: two or three axes, each with 1 ..= [`MAX_AXIS_VALUES`] values, at
    /// most [`MAX_POINTS`] points and [`MAX_RUNS`] runs with `seeds` per point. Also what a grid
    /// read back from a file must pass before anything is sized by it.
    pub fn check_size(&self, seeds: u32) -> Result<(), MapError> {
        if !(2..=3).contains(&self.axes.len()) {
            return Err(MapError::BadAxis {
                spec: format!("{} axes", self.axes.len()),
                reason: "a map has two or three axes".into(),
            });
        }
        for axis in &self.axes {
            if axis.is_empty() || axis.len() > MAX_AXIS_VALUES {
                return Err(MapError::AxisTooLong {
                    axis: axis.name(),
                    count: axis.len() as f64,
                    max: MAX_AXIS_VALUES,
                });
            }
        }
        let points: f64 = self.axes.iter().map(|a| a.len() as f64).product();
        if points > MAX_POINTS as f64 {
            return Err(MapError::GridTooLarge {
                what: "points",
                count: points,
                max: MAX_POINTS,
            });
        }
        if points * f64::from(seeds) > MAX_RUNS as f64 {
            return Err(MapError::GridTooLarge {
                what: "runs (points × seeds)",
                count: points * f64::from(seeds),
                max: MAX_RUNS,
            });
        }
        Ok(())
    }

    /// Number of points.
    pub fn len(&self) -> u64 {
        self.axes.iter().map(|a| a.len() as u64).product()
    }

    /// Whether the grid has no points (never true for a built grid).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The point numbered `index` (< [`Grid::len`]).
    pub fn point(&self, index: u64) -> GridPoint {
        let mut coords = [0; 3];
        let mut rest = index;
        for (axis, c) in self.axes.iter().zip(coords.iter_mut()) {
            let n = axis.len() as u64;
            *c = (rest % n) as usize;
            rest /= n;
        }
        GridPoint { index, coords }
    }

    /// The value of each axis at `point`.
    pub fn values(&self, point: GridPoint) -> Vec<f64> {
        self.axes
            .iter()
            .zip(point.coords)
            .map(|(axis, c)| axis.values[c])
            .collect()
    }

    /// `base` with every axis parameter set to its value at `point`, validated once after all
    /// are set (so that e.g. ξ̂ and θ may move together). A refusal means the combination is
    /// outside the model's domain (ξ̂ > θ): the point is recorded as invalid, not run.
    pub fn params(&self, base: &Params, point: GridPoint) -> Result<Params, ParamError> {
        let settings: Vec<(&str, f64)> = self
            .axes
            .iter()
            .zip(self.values(point))
            .flat_map(|(axis, v)| axis.params.iter().map(move |n| (n.as_str(), v)))
            .collect();
        with_values(base, &settings)
    }
}

/// Checks that every parameter of `axis` exists and is numeric in `tree` (`base` serialized)
/// and that each value alone is in the parameter's range.
fn check_axis(axis: &Axis, base: &Params, tree: &Value) -> Result<(), MapError> {
    for name in &axis.params {
        let slot = name.split('.').try_fold(tree, |node, part| node.get(part));
        if !matches!(slot, Some(Value::Number(_))) {
            return Err(MapError::UnknownParameter {
                axis: axis.name(),
                name: name.clone(),
            });
        }
        for &value in &axis.values {
            match with_values(base, &[(name.as_str(), value)]) {
                Err(err @ (ParamError::OutOfRange { .. } | ParamError::NotFinite { .. }))
                    if error_names(&err) == name =>
                {
                    return Err(MapError::OutOfRange {
                        axis: axis.name(),
                        source: err,
                    })
                }
                _ => {}
            }
        }
    }
    Ok(())
}

fn error_names(err: &ParamError) -> &str {
    match err {
        ParamError::OutOfRange { name, .. } | ParamError::NotFinite { name, .. } => name,
        _ => "",
    }
}

/// `base` with each named numeric parameter set, then validated.
fn with_values(base: &Params, settings: &[(&str, f64)]) -> Result<Params, ParamError> {
    let mut params = base.clone();
    let mut tree = serde_yaml::to_value(&params).unwrap_or(Value::Null);
    for (name, value) in settings {
        let slot = name
            .split('.')
            .try_fold(&mut tree, |node, part| node.get_mut(part));
        if let Some(slot @ Value::Number(_)) = slot {
            *slot = Value::from(*value);
        }
    }
    if let Ok(set) = serde_yaml::from_value::<Params>(tree) {
        params = set;
    }
    params.validate()?;
    Ok(params)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn axis(spec: &str) -> Axis {
        Axis::parse(spec).unwrap()
    }

    #[test]
    fn ranges_include_both_ends_and_round_like_sweep() {
        let a = axis("theta_cna_s=0:4:0.05");
        assert_eq!(a.len(), 81);
        assert_eq!(a.values[33], 1.65);
        assert_eq!(a.values[80], 4.0);
        assert_eq!(axis("k_vna=1,1.2,2.2").values, vec![1.0, 1.2, 2.2]);
        assert_eq!(
            axis("xi_cna_s+xi_vna_s=0,1").params,
            ["xi_cna_s", "xi_vna_s"]
        );
        assert_eq!(axis("theta_p_s=0.5").values, vec![0.5]);
    }

    #[test]
    fn malformed_axes_are_refused_with_the_reason() {
        for spec in [
            "theta_cna_s",
            "=1,2",
            "theta_cna_s=1:2",
            "theta_cna_s=a:2:0.1",
            "theta_cna_s=0:1:0",
            "theta_cna_s=0:1:-1",
            "theta_cna_s=2:1:0.1",
            "theta_cna_s=2,1",
            "theta_cna_s=1,1",
            "theta_cna_s=nan",
            "theta_cna_s=0:inf:1",
        ] {
            assert!(
                matches!(Axis::parse(spec), Err(MapError::BadAxis { .. })),
                "{spec}"
            );
        }
    }

    #[test]
    fn a_tiny_step_is_refused_before_anything_is_allocated() {
        let err = Axis::parse("theta_cna_s=0:4:1e-300").unwrap_err();
        assert!(
            matches!(err, MapError::AxisTooLong { max: MAX_AXIS_VALUES, count, .. } if count > 1e299),
            "{err}"
        );
        assert_eq!(
            Axis::parse("theta_cna_s=0:0.9999:0.0001").unwrap().len(),
            10_000
        );
        assert!(matches!(
            Axis::parse("theta_cna_s=0:1:0.00001"),
            Err(MapError::AxisTooLong { .. })
        ));
    }

    #[test]
    fn grids_refuse_unknown_duplicate_out_of_range_and_enormous() {
        let base = Params::default();
        let grid = |x: &str, y: &str, seeds| Grid::new(vec![axis(x), axis(y)], &base, seeds);
        assert!(grid("theta_cna_s=0:4:0.1", "theta_vna_s=1,2", 1).is_ok());
        assert!(matches!(
            grid("theta_cna=0,1", "theta_vna_s=1", 1),
            Err(MapError::UnknownParameter { name, .. }) if name == "theta_cna"
        ));
        assert!(matches!(
            grid("respiration=0,1", "theta_vna_s=1", 1),
            Err(MapError::UnknownParameter { .. })
        ));
        assert!(matches!(
            grid("theta_cna_s=0,1", "theta_cna_s+theta_vna_s=1", 1),
            Err(MapError::DuplicateParameter { .. })
        ));
        let err = grid("theta_cna_s=0,31", "theta_vna_s=1", 1).unwrap_err();
        assert!(
            matches!(&err, MapError::OutOfRange { source: ParamError::OutOfRange { value, max, .. }, .. } if *value == 31.0 && *max == 30.0),
            "{err}"
        );
        assert!(grid("initial.p_mmhg=80,90", "theta_vna_s=1", 1).is_ok());
        assert!(matches!(
            grid("theta_cna_s=0:9.999:0.001", "theta_vna_s=0:0.101:0.001", 1),
            Err(MapError::GridTooLarge { what: "points", .. })
        ));
        assert!(matches!(
            grid("theta_cna_s=0:1:0.001", "theta_vna_s=0:1:0.01", 100),
            Err(MapError::GridTooLarge { .. })
        ));
        let one_axis = Grid::new(vec![axis("theta_cna_s=1,2")], &base, 1);
        assert!(matches!(one_axis, Err(MapError::BadAxis { .. })));
    }

    #[test]
    fn noise_beyond_its_delay_is_a_point_to_skip_not_a_bad_axis() {
        let base = Params::default();
        let grid = Grid::new(
            vec![axis("theta_cna_s=0.5,2"), axis("xi_cna_s=0,1")],
            &base,
            1,
        )
        .unwrap();
        assert!(grid.params(&base, grid.point(3)).is_ok()); // θ 2, ξ̂ 1
        assert!(matches!(
            grid.params(&base, grid.point(2)), // θ 0.5, ξ̂ 1
            Err(ParamError::NoiseExceedsDelay { .. })
        ));
    }

    #[test]
    fn points_are_numbered_first_axis_fastest() {
        let base = Params::default();
        let grid = Grid::new(
            vec![
                axis("theta_cna_s=1,2,3"),
                axis("theta_vna_s=1,2"),
                axis("xi_cna_s+xi_vna_s=0,0.5"),
            ],
            &base,
            1,
        )
        .unwrap();
        assert_eq!(grid.len(), 12);
        let p = grid.point(7); // 7 = 1 + 3·(0 + 2·1)
        assert_eq!(p.coords, [1, 0, 1]);
        assert_eq!(grid.values(p), vec![2.0, 1.0, 0.5]);
        let params = grid.params(&base, p).unwrap();
        assert_eq!(
            (
                params.theta_cna_s,
                params.theta_vna_s,
                params.xi_cna_s,
                params.xi_vna_s
            ),
            (2.0, 1.0, 0.5, 0.5)
        );
    }
}
