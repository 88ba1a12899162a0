//! The regime of an attractor, read the way a bifurcation diagram is read: how many distinct
//! RR values the solution visits after its transient. Pure.
//!
//! # The rule
//! Sort the RR intervals and group them greedily: a value starts a new group when it lies more
//! than [`DISTINCT_TOLERANCE_S`] above the first value of the current group. The number of
//! groups is the number of distinct RR values (`rr_distinct`), and
//! - 1 group: **regular** (the spread max − min is at most the tolerance: the paper's
//!   "regular heart rate", [`REGULAR_SPREAD_S`], which `batch::stats` uses too);
//! - 2 ..= [`MAX_PERIOD`] groups: **periodic-k**, a cycle through k RR values (period
//!   doubling shows as 2, then 4, ...);
//! - more: **irregular**: the values fill a band, as a quasi-periodic, chaotic or noise-driven
//!   solution does (the rule does not tell these apart; the RR spread and SD columns measure
//!   the band).
//!
//! Two distinct values closer than the tolerance count as one, and a tight cluster lying within
//! two tolerances of another may be split in two; at 5 ms this is below what the paper's
//! diagrams resolve.

/// RR series whose spread (max - min) stays below this are "regular", s. The printed model's
/// regular solution varies by < 1 ms ("not settled to one point", as the paper says); the
/// oscillating ones by hundreds of ms.
pub const REGULAR_SPREAD_S: f64 = 0.005;

/// RR values closer than this are one value of the attractor, s.
pub const DISTINCT_TOLERANCE_S: f64 = REGULAR_SPREAD_S;

/// Most distinct values a periodic solution may have; more is irregular.
pub const MAX_PERIOD: u64 = 24;

/// What a solution does after its transient.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Regime {
    /// One RR value: a constant heart period.
    Regular,
    /// A cycle through `k` distinct RR values, 2 ≤ k ≤ [`MAX_PERIOD`].
    Periodic(u64),
    /// More than [`MAX_PERIOD`] distinct values.
    Irregular,
}

impl Regime {
    /// The label in tables and legends: `regular`, `periodic-k`, `irregular`.
    pub fn label(self) -> String {
        match self {
            Regime::Regular => "regular".into(),
            Regime::Periodic(k) => format!("periodic-{k}"),
            Regime::Irregular => "irregular".into(),
        }
    }

    /// The period as a number: 1 regular, k periodic-k, 0 irregular.
    pub fn period(self) -> i32 {
        match self {
            Regime::Regular => 1,
            Regime::Periodic(k) => k as i32,
            Regime::Irregular => 0,
        }
    }

    /// The regime of a period number as [`Regime::period`] gives it; `None` for the negative
    /// numbers that mark points which did not run.
    pub fn from_period(period: i32) -> Option<Regime> {
        match period {
            1 => Some(Regime::Regular),
            0 => Some(Regime::Irregular),
            k if k > 1 => Some(Regime::Periodic(k as u64)),
            _ => None,
        }
    }
}

/// Number of distinct RR values at [`DISTINCT_TOLERANCE_S`] (see the module doc); 0 for none.
pub fn distinct_values(rr_s: &[f64]) -> u64 {
    let mut sorted: Vec<f64> = rr_s.iter().copied().filter(|v| v.is_finite()).collect();
    sorted.sort_by(f64::total_cmp);
    let mut groups = 0;
    let mut start = f64::NEG_INFINITY;
    for v in sorted {
        if v - start > DISTINCT_TOLERANCE_S {
            groups += 1;
            start = v;
        }
    }
    groups
}

/// The regime with `distinct` distinct values; `None` for no values.
pub fn regime_of(distinct: u64) -> Option<Regime> {
    match distinct {
        0 => None,
        1 => Some(Regime::Regular),
        k if k <= MAX_PERIOD => Some(Regime::Periodic(k)),
        _ => Some(Regime::Irregular),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn classify(rr: &[f64]) -> Option<Regime> {
        regime_of(distinct_values(rr))
    }

    /// `cycle` repeated `n` times with a deterministic jitter of ±`jitter_s`.
    fn attractor(cycle: &[f64], n: usize, jitter_s: f64) -> Vec<f64> {
        (0..n)
            .map(|i| {
                let wobble = ((i * 7919) % 101) as f64 / 100.0 * 2.0 - 1.0;
                cycle[i % cycle.len()] + jitter_s * wobble
            })
            .collect()
    }

    #[test]
    fn constructed_attractors_of_period_one_two_and_three() {
        assert_eq!(
            classify(&attractor(&[0.945], 500, 0.0004)),
            Some(Regime::Regular)
        );
        assert_eq!(
            classify(&attractor(&[0.7, 0.9], 500, 0.001)),
            Some(Regime::Periodic(2))
        );
        let three = attractor(&[0.6, 0.8, 1.05], 600, 0.001);
        assert_eq!(distinct_values(&three), 3);
        assert_eq!(classify(&three), Some(Regime::Periodic(3)));
        assert_eq!(Regime::Periodic(3).label(), "periodic-3");
    }

    #[test]
    fn a_chaotic_sequence_is_irregular() {
        // the logistic map at r = 4 visits a continuum of values
        let mut x: f64 = 0.3;
        let rr: Vec<f64> = (0..500)
            .map(|_| {
                x = 4.0 * x * (1.0 - x);
                0.6 + 0.5 * x
            })
            .collect();
        assert!(distinct_values(&rr) > MAX_PERIOD);
        assert_eq!(classify(&rr), Some(Regime::Irregular));
    }

    #[test]
    fn the_tolerance_separates_values_and_nothing_is_not_a_regime() {
        let just_inside = [0.8, 0.8 + DISTINCT_TOLERANCE_S * 0.99];
        let just_outside = [0.8, 0.8 + DISTINCT_TOLERANCE_S * 1.01];
        assert_eq!(distinct_values(&just_inside), 1);
        assert_eq!(distinct_values(&just_outside), 2);
        assert_eq!(classify(&[]), None);
        assert_eq!(classify(&[f64::NAN]), None);
        for r in [Regime::Regular, Regime::Periodic(5), Regime::Irregular] {
            assert_eq!(Regime::from_period(r.period()), Some(r));
        }
        assert_eq!(Regime::from_period(-1), None);
    }
}
