//! One point of a map: its runs (one per seed) and what the map keeps of them.

use crate::batch::attractor::{self, Attractor};
use crate::batch::stats::Summary;
use crate::batch::BatchError;

use super::regime::{distinct_values, regime_of, Regime};
use super::seeds::run_seed;
use super::spec::MapSpec;

/// What did not run, as the `period` column marks it (regimes use 0 and up).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NotRun {
    /// The parameter combination is outside the model's domain (e.g. ξ̂ > θ): nothing ran.
    Invalid,
    /// The model left its physiological domain in at least one of the point's runs.
    Diverged,
    /// A run kept no beat after its transient.
    NoBeats,
}

impl NotRun {
    /// The `regime` label.
    pub fn label(self) -> &'static str {
        match self {
            NotRun::Invalid => "invalid",
            NotRun::Diverged => "diverged",
            NotRun::NoBeats => "no-beats",
        }
    }

    /// The `period` number: -1, -2, -3.
    pub fn period(self) -> i32 {
        match self {
            NotRun::Invalid => -1,
            NotRun::Diverged => -2,
            NotRun::NoBeats => -3,
        }
    }
}

/// One row of a map. With several seeds per point, RR and pressure statistics pool the beats
/// of every run; the regime is the most common one among the runs (ties: the first run's
/// order), `rr_distinct` the lower median, and the two `*_across_seeds_sd_s` columns give the
/// spread between the runs.
#[derive(Debug, Clone, PartialEq)]
pub struct PointResult {
    /// The point's number.
    pub point_index: u64,
    /// The value of each axis, in axis order.
    pub axis_values: Vec<f64>,
    /// The seed of the point's first run (the others follow in the stream, [`super::seeds`]).
    pub seed: u64,
    /// Runs made for this point.
    pub seeds: u32,
    /// Beats kept, all runs together.
    pub beats: u64,
    /// Mean RR interval, s.
    pub rr_mean_s: f64,
    /// Standard deviation of the RR intervals (population), s.
    pub rr_sd_s: f64,
    /// Shortest RR interval, s.
    pub rr_min_s: f64,
    /// Longest RR interval, s.
    pub rr_max_s: f64,
    /// Mean systolic pressure, mmHg.
    pub systolic_mean_mmhg: f64,
    /// Mean diastolic pressure, mmHg.
    pub diastolic_mean_mmhg: f64,
    /// Distinct RR values in the attractor ([`super::regime`]).
    pub rr_distinct: u64,
    /// 1 regular, k periodic-k, 0 irregular; negative: [`NotRun`].
    pub period: i32,
    /// `regular`, `periodic-k`, `irregular`, or a [`NotRun`] label.
    pub regime: String,
    /// Fraction of the point's runs whose regime is `regime`.
    pub regime_agreement: f64,
    /// Standard deviation across the runs of each run's mean RR, s (0 for one run).
    pub rr_mean_across_seeds_sd_s: f64,
    /// Standard deviation across the runs of each run's RR SD, s (0 for one run).
    pub rr_sd_across_seeds_sd_s: f64,
    /// Why the point has no statistics; empty when it has.
    pub failure: String,
}

/// Computes point `index` of `spec`.
pub fn compute(spec: &MapSpec, index: u64) -> PointResult {
    let point = spec.grid.point(index);
    let mut result = PointResult::empty(index, spec.grid.values(point));
    result.seed = run_seed(spec.map_seed, index, 0, spec.seeds_per_point);
    result.seeds = spec.seeds_per_point;
    let params = match spec.grid.params(&spec.base, point) {
        Ok(params) => params,
        Err(e) => return result.not_run(NotRun::Invalid, e.to_string()),
    };
    let mut runs = Vec::with_capacity(spec.seeds_per_point as usize);
    for replica in 0..spec.seeds_per_point {
        let seed = run_seed(spec.map_seed, index, replica, spec.seeds_per_point);
        match attractor::after_transient(&params, seed, spec.duration_s, spec.transient_s) {
            Ok(run) if run.rr_s.is_empty() => {
                return result.not_run(
                    NotRun::NoBeats,
                    format!("seed {seed}: no beat after the transient"),
                )
            }
            Ok(run) => runs.push(run),
            Err(e @ BatchError::Params(_)) => {
                return result.not_run(NotRun::Invalid, e.to_string())
            }
            Err(e) => return result.not_run(NotRun::Diverged, format!("seed {seed}: {e}")),
        }
    }
    result.summarise(&runs);
    result
}

impl PointResult {
    /// A row with no statistics yet (NaN, zero, empty).
    pub(super) fn empty(point_index: u64, axis_values: Vec<f64>) -> PointResult {
        PointResult {
            point_index,
            axis_values,
            seed: 0,
            seeds: 0,
            beats: 0,
            rr_mean_s: f64::NAN,
            rr_sd_s: f64::NAN,
            rr_min_s: f64::NAN,
            rr_max_s: f64::NAN,
            systolic_mean_mmhg: f64::NAN,
            diastolic_mean_mmhg: f64::NAN,
            rr_distinct: 0,
            period: 0,
            regime: String::new(),
            regime_agreement: f64::NAN,
            rr_mean_across_seeds_sd_s: f64::NAN,
            rr_sd_across_seeds_sd_s: f64::NAN,
            failure: String::new(),
        }
    }

    fn not_run(mut self, why: NotRun, failure: String) -> PointResult {
        self.period = why.period();
        self.regime = why.label().to_owned();
        self.failure = failure;
        self
    }

    /// Fills the statistics from the point's runs (at least one, each with beats).
    fn summarise(&mut self, runs: &[Attractor]) {
        let pooled = |pick: fn(&Attractor) -> &Vec<f64>| -> Vec<f64> {
            runs.iter().flat_map(|r| pick(r).iter().copied()).collect()
        };
        let rr = pooled(|r| &r.rr_s);
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
        if let Some(s) = Summary::of(&rr) {
            (self.rr_mean_s, self.rr_sd_s, self.rr_min_s, self.rr_max_s) =
                (s.mean, s.sd, s.min, s.max);
        }
        self.beats = rr.len() as u64;
        self.systolic_mean_mmhg = mean(&pooled(|r| &r.systolic_mmhg));
        self.diastolic_mean_mmhg = mean(&pooled(|r| &r.diastolic_mmhg));
        let per_run: Vec<Summary> = runs.iter().filter_map(|r| Summary::of(&r.rr_s)).collect();
        let sd_of = |v: Vec<f64>| Summary::of(&v).map_or(f64::NAN, |s| s.sd);
        self.rr_mean_across_seeds_sd_s = sd_of(per_run.iter().map(|s| s.mean).collect());
        self.rr_sd_across_seeds_sd_s = sd_of(per_run.iter().map(|s| s.sd).collect());
        let mut distinct: Vec<u64> = runs.iter().map(|r| distinct_values(&r.rr_s)).collect();
        let regimes: Vec<Regime> = distinct.iter().filter_map(|&d| regime_of(d)).collect();
        let (regime, count) = most_common(&regimes);
        self.regime = regime.label();
        self.period = regime.period();
        self.regime_agreement = count as f64 / runs.len() as f64;
        distinct.sort_unstable();
        self.rr_distinct = distinct[(distinct.len() - 1) / 2];
    }
}

/// The most common regime and how often it occurs; ties go to the one seen first.
fn most_common(regimes: &[Regime]) -> (Regime, usize) {
    let mut best = (regimes[0], 0);
    for r in regimes {
        let count = regimes.iter().filter(|x| *x == r).count();
        if count > best.1 {
            best = (*r, count);
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_most_common_regime_wins_and_ties_go_to_the_first() {
        use Regime::*;
        assert_eq!(most_common(&[Irregular, Regular, Regular]), (Regular, 2));
        assert_eq!(most_common(&[Periodic(2), Regular]), (Periodic(2), 1));
    }
}
