//! A parameter swept over a range — the paper's bifurcation diagrams of RR against θ_cNa at
//! fixed θ_vNa — one independent run per value, on all cores (rayon).

use std::sync::atomic::{AtomicUsize, Ordering};

use rayon::prelude::*;
use serde_yaml::Value;

use crate::model::Params;

use super::attractor;
use super::BatchError;

/// Which RR intervals of each run go into the diagram.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, Default)]
pub enum Points {
    /// Every RR interval after the transient (the diagram shows the whole band the period
    /// visits).
    #[default]
    All,
    /// Only local extrema of the RR series (RR[i] above or below both neighbours), and the
    /// mean for a regular series: the classic bifurcation-diagram reduction.
    Extrema,
}

/// A sweep request.
#[derive(Debug, Clone)]
pub struct SweepSpec {
    /// Parameters for every run, except the swept one.
    pub base: Params,
    /// Delay-noise seed, the same for every value.
    pub seed: u64,
    /// Name of the swept model parameter, as in the config file (e.g. `theta_cna_s`).
    pub param: String,
    /// First value.
    pub from: f64,
    /// Last value (included when the range is a whole number of steps).
    pub to: f64,
    /// Increment, > 0.
    pub step: f64,
    /// Simulated time per value, s.
    pub duration_s: f64,
    /// Discarded start of each run, s.
    pub transient_s: f64,
    /// Which RR intervals to keep.
    pub points: Points,
}

/// The result for one value.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepPoint {
    /// The swept parameter's value.
    pub value: f64,
    /// The kept RR intervals, s.
    pub rr_s: Vec<f64>,
    /// Why this value produced nothing (invalid combination, model divergence).
    pub failure: Option<String>,
}

/// Returns `base` with model parameter `name` set to `value` (any numeric field, e.g.
/// `theta_cna_s`, `k_vna`, `initial.p_mmhg`), checked by the model's validation.
pub fn with_param(base: &Params, name: &str, value: f64) -> Result<Params, BatchError> {
    let mut tree = serde_yaml::to_value(base).map_err(|e| BatchError::Invalid(e.to_string()))?;
    let mut slot = &mut tree;
    for part in name.split('.') {
        slot = match slot.get_mut(part) {
            Some(s) => s,
            None => {
                return Err(BatchError::Invalid(format!(
                    "unknown model parameter `{name}` (see config/default.yaml for the names)"
                )))
            }
        };
    }
    if !matches!(slot, Value::Number(_)) {
        return Err(BatchError::Invalid(format!(
            "model parameter `{name}` is not numeric"
        )));
    }
    *slot = Value::from(value);
    let params: Params =
        serde_yaml::from_value(tree).map_err(|e| BatchError::Invalid(e.to_string()))?;
    params.validate()?;
    Ok(params)
}

/// Most values in one sweep: 250 times the paper's 401-value diagrams; a point per pixel of
/// the widest figure several times over. Larger grids belong to `map` on a cluster.
pub const MAX_VALUES: usize = 100_000;

/// Most simulated time of one sweep, all values together, s: a sweep keeps every RR interval
/// of every run in memory (about 24 bytes per interval with its row, an interval per ~0.8 s:
/// some 300 MB at this bound), and takes about 15 minutes of two cores. The paper's sweep
/// (401 values × 1000 s) is 4·10^5 s.
pub const MAX_SIMULATED_S: f64 = 1e7;

/// Largest magnitude of a swept value: every model parameter lives far below it in its unit,
/// so a larger number is a typo, not an experiment.
pub const MAX_ABS_VALUE: f64 = 1e6;

/// Most worker threads of a sweep: a thread per core on the largest single machines; each
/// thread costs its stack and allocator arena and adds nothing past the core count.
pub const MAX_THREADS: usize = 1024;

impl SweepSpec {
    /// The swept values: `from + i·step` for i = 0, 1, ... while ≤ `to` (+ a rounding margin).
    /// Refuses (before allocating) a step that is not positive, ends that are not finite or
    /// beyond [`MAX_ABS_VALUE`], and more than [`MAX_VALUES`] values.
    pub fn values(&self) -> Result<Vec<f64>, BatchError> {
        let n = self.count()?;
        // rounded to 1e-12 so that 0 + 165·0.01 is 1.65, as a reader of the CSV expects
        Ok((0..n)
            .map(|i| ((self.from + i as f64 * self.step) * 1e12).round() / 1e12)
            .collect())
    }

    /// How many values the sweep has, checked as [`SweepSpec::values`] says.
    pub fn count(&self) -> Result<usize, BatchError> {
        if !(self.step.is_finite() && self.step > 0.0) {
            return Err(BatchError::Invalid(format!(
                "sweep step = {} must be > 0",
                self.step
            )));
        }
        if !(self.from.is_finite() && self.to.is_finite() && self.to >= self.from) {
            return Err(BatchError::Invalid(format!(
                "sweep from = {}, to = {}: need finite values with to ≥ from",
                self.from, self.to
            )));
        }
        let range = (-MAX_ABS_VALUE, MAX_ABS_VALUE);
        BatchError::check_range("from", self.from, range, false)?;
        BatchError::check_range("to", self.to, range, false)?;
        let n = ((self.to - self.from) / self.step + 1e-9).floor() + 1.0;
        // n is finite or +inf here (finite ends, a positive step)
        if n > MAX_VALUES as f64 {
            return Err(BatchError::TooManyValues {
                from: self.from,
                to: self.to,
                step: self.step,
                values: n,
                max: MAX_VALUES,
            });
        }
        Ok(n as usize)
    }

    /// Checks everything before a run starts: the values ([`SweepSpec::count`]), each run's
    /// length (as a single run's), and the sweep's total simulated time against
    /// [`MAX_SIMULATED_S`]. Returns the number of values.
    pub fn check(&self) -> Result<usize, BatchError> {
        let n = self.count()?;
        BatchError::check_range(
            "duration_s",
            self.duration_s,
            (super::run::MIN_DURATION_S, super::run::MAX_DURATION_S),
            false,
        )?;
        BatchError::check_range(
            "transient_s",
            self.transient_s,
            (0.0, self.duration_s),
            false,
        )?;
        let total_s = n as f64 * self.duration_s;
        if total_s > MAX_SIMULATED_S {
            return Err(BatchError::SweepTooLong {
                values: n,
                duration_s: self.duration_s,
                total_s,
                max_s: MAX_SIMULATED_S,
            });
        }
        Ok(n)
    }
}

/// Runs the sweep on rayon's pool; `progress(done, total)` is called after each value.
pub fn sweep(
    spec: &SweepSpec,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Vec<SweepPoint>, BatchError> {
    spec.check()?;
    let values = spec.values()?;
    // fail fast on a name that does not exist or a base that cannot run
    with_param(&spec.base, &spec.param, values[0]).or_else(|e| match e {
        BatchError::Params(_) => Ok(spec.base.clone()),
        other => Err(other),
    })?;
    let done = AtomicUsize::new(0);
    let total = values.len();
    let points = values
        .par_iter()
        .map(|&value| {
            let point = match with_param(&spec.base, &spec.param, value) {
                Err(e) => SweepPoint {
                    value,
                    rr_s: vec![],
                    failure: Some(e.to_string()),
                },
                Ok(params) => {
                    // the run a map point makes (`batch::map`), so the two agree bit for bit
                    match attractor::after_transient(
                        &params,
                        spec.seed,
                        spec.duration_s,
                        spec.transient_s,
                    ) {
                        Ok(run) => SweepPoint {
                            value,
                            rr_s: select(&run.rr_s, spec.points),
                            failure: None,
                        },
                        Err(e) => SweepPoint {
                            value,
                            rr_s: vec![],
                            failure: Some(e.to_string()),
                        },
                    }
                }
            };
            progress(done.fetch_add(1, Ordering::Relaxed) + 1, total);
            point
        })
        .collect();
    Ok(points)
}

fn select(rr: &[f64], points: Points) -> Vec<f64> {
    match points {
        Points::All => rr.to_vec(),
        Points::Extrema => {
            let extrema: Vec<f64> = rr
                .windows(3)
                .filter(|w| (w[1] > w[0] && w[1] > w[2]) || (w[1] < w[0] && w[1] < w[2]))
                .map(|w| w[1])
                .collect();
            if extrema.is_empty() && !rr.is_empty() {
                vec![rr.iter().sum::<f64>() / rr.len() as f64]
            } else {
                extrema
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_include_both_ends_without_accumulating_error() {
        let spec = SweepSpec {
            base: Params::default(),
            seed: 1,
            param: "theta_cna_s".into(),
            from: 0.0,
            to: 4.0,
            step: 0.01,
            duration_s: 10.0,
            transient_s: 5.0,
            points: Points::All,
        };
        let v = spec.values().unwrap();
        assert_eq!(v.len(), 401);
        assert_eq!(v[400], 4.0);
        assert_eq!(v[165], 1.65);
        assert!(SweepSpec {
            step: 0.0,
            ..spec.clone()
        }
        .values()
        .is_err());
        assert!(SweepSpec {
            to: -1.0,
            ..spec.clone()
        }
        .values()
        .is_err());
    }

    #[test]
    fn absurd_sweeps_are_refused_before_anything_is_allocated() {
        let spec = SweepSpec {
            base: Params::default(),
            seed: 1,
            param: "theta_cna_s".into(),
            from: 0.0,
            to: 4.0,
            step: 0.01,
            duration_s: 1000.0,
            transient_s: 500.0,
            points: Points::All,
        };
        assert_eq!(spec.check().unwrap(), 401);
        for step in [1e-9, 1e-300, f64::MIN_POSITIVE] {
            let err = SweepSpec {
                step,
                ..spec.clone()
            }
            .values()
            .unwrap_err();
            assert!(
                matches!(
                    err,
                    BatchError::TooManyValues {
                        max: MAX_VALUES,
                        ..
                    }
                ),
                "{err}"
            );
        }
        let err = SweepSpec {
            to: 1e300,
            ..spec.clone()
        }
        .check()
        .unwrap_err();
        assert!(
            matches!(err, BatchError::OutOfRange { name: "to", .. }),
            "{err}"
        );
        let err = SweepSpec {
            duration_s: 1e300,
            ..spec.clone()
        }
        .check()
        .unwrap_err();
        assert!(
            matches!(
                err,
                BatchError::OutOfRange {
                    name: "duration_s",
                    ..
                }
            ),
            "{err}"
        );
        let err = SweepSpec {
            duration_s: 1e6,
            ..spec
        }
        .check()
        .unwrap_err();
        assert!(
            matches!(err, BatchError::SweepTooLong { values: 401, .. }),
            "{err}"
        );
    }

    #[test]
    fn with_param_sets_nested_numeric_fields_and_refuses_others() {
        let p = with_param(&Params::default(), "theta_cna_s", 3.0).unwrap();
        assert_eq!(p.theta_cna_s, 3.0);
        let p = with_param(&Params::default(), "initial.p_mmhg", 90.0).unwrap();
        assert_eq!(p.initial.p_mmhg, 90.0);
        assert!(with_param(&Params::default(), "theta", 3.0).is_err());
        assert!(with_param(&Params::default(), "respiration", 1.0).is_err());
        assert!(matches!(
            with_param(&Params::default(), "theta_cna_s", -1.0),
            Err(BatchError::Params(_))
        ));
    }

    #[test]
    fn extrema_keep_turning_points_or_the_mean() {
        assert_eq!(
            select(&[1.0, 3.0, 2.0, 0.5, 1.0], Points::Extrema),
            vec![3.0, 0.5]
        );
        let flat = select(&[0.8, 0.8, 0.8], Points::Extrema);
        assert!(flat.len() == 1 && (flat[0] - 0.8).abs() < 1e-15);
        assert_eq!(select(&[1.0, 2.0], Points::All), vec![1.0, 2.0]);
    }
}
