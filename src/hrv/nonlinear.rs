//! Nonlinear measures: Poincaré SD1/SD2, detrended fluctuation analysis (α1, α2) and sample
//! entropy, as NeuroKit2's `hrv_nonlinear` (`_hrv_nonlinear_poincare`, `_hrv_dfa` →
//! `fractal_dfa`, `entropy_sample`) computes them.

use super::method::{Dfa, Method, SampleEntropy, Scales};
use super::metrics::{Metric, NotComputed};
use super::series::RrSeries;
use super::time_domain::{mean, sample_sd, successive_pairs};

/// Fewest beats for Poincaré (two successive pairs for a sample SD).
pub const MIN_BEATS_POINCARE: usize = 3;
/// Relative floor below which a DFA box's residual variance counts as none (NeuroKit2:
/// `var > 1e-8 · max(var)`).
const DFA_VARIANCE_FLOOR: f64 = 1e-8;
/// NeuroKit2's `np.isclose(x, 0)` in `_phi_divide`: absolute 1e-8.
const SAMPEN_ZERO: f64 = 1e-8;

/// The nonlinear part of the panel.
#[derive(Debug, Clone, PartialEq)]
pub struct Nonlinear {
    /// SD1 [ms].
    pub sd1_ms: Metric,
    /// SD2 [ms].
    pub sd2_ms: Metric,
    /// SD1 / SD2.
    pub sd1_sd2_ratio: Metric,
    /// DFA α1.
    pub dfa_alpha1: Metric,
    /// DFA α2.
    pub dfa_alpha2: Metric,
    /// Sample entropy.
    pub sample_entropy: Metric,
}

/// The nonlinear measures of `series`.
pub fn nonlinear(series: &RrSeries, method: &Method) -> Nonlinear {
    let (sd1_ms, sd2_ms) = poincare(series, method);
    Nonlinear {
        sd1_ms,
        sd2_ms,
        sd1_sd2_ratio: sd1_ms.and_then(|a| {
            let b = sd2_ms?;
            if b > 0.0 {
                Ok(a / b)
            } else {
                Err(NotComputed::Undefined)
            }
        }),
        dfa_alpha1: dfa_alpha(&series.rr_ms, &method.dfa, method.dfa.alpha1),
        dfa_alpha2: dfa_alpha(&series.rr_ms, &method.dfa, method.dfa.alpha2),
        sample_entropy: sample_entropy(&series.rr_ms, method.sample_entropy),
    }
}

/// SD1 and SD2: sample SDs of (RRᵢ − RRᵢ₊₁)/√2 and (RRᵢ + RRᵢ₊₁)/√2 over successive pairs.
fn poincare(series: &RrSeries, method: &Method) -> (Metric, Metric) {
    let pairs = successive_pairs(series, method);
    if series.len() < MIN_BEATS_POINCARE || pairs.len() < 2 {
        let e = Err(NotComputed::TooFewBeats {
            have: series.len(),
            need: MIN_BEATS_POINCARE,
        });
        return (e, e);
    }
    // the SD of the sums and differences, then /√2: constant RR gives exactly zero
    let r2 = std::f64::consts::SQRT_2;
    let minus: Vec<f64> = pairs.iter().map(|(a, b)| a - b).collect();
    let plus: Vec<f64> = pairs.iter().map(|(a, b)| a + b).collect();
    (Ok(sample_sd(&minus) / r2), Ok(sample_sd(&plus) / r2))
}

/// The box sizes of one exponent for `n` beats, or why there are none.
fn scales(n: usize, dfa: &Dfa, scales: Scales) -> Result<Vec<usize>, NotComputed> {
    let too_few = |need: usize| NotComputed::TooFewBeats { have: n, need };
    if n < dfa.min_beats {
        return Err(too_few(dfa.min_beats));
    }
    match scales {
        Scales::Range { min, max } => {
            // overlapping boxes start below n − s; tiling needs two boxes of the largest size
            let need = if dfa.overlap { max + 1 } else { 2 * max };
            if n < need {
                return Err(too_few(need));
            }
            Ok((min..=max).collect())
        }
        Scales::UpToTenth { min } => {
            let top = (n + 1) as f64 / 10.0;
            if top < (min + 1) as f64 {
                return Err(too_few(10 * (min + 1) - 1));
            }
            Ok((min..=top as usize).collect())
        }
    }
}

/// F(s): root mean residual variance of the integrated series' linear fits in boxes of `s`.
fn fluctuation(profile: &[f64], s: usize, overlap: bool) -> Option<f64> {
    let n = profile.len();
    let starts: Vec<usize> = if overlap {
        (0..n.saturating_sub(s)).step_by((s / 2).max(1)).collect()
    } else {
        (0..n / s).map(|b| b * s).collect()
    };
    let x_mean = (s as f64 - 1.0) / 2.0;
    let sxx: f64 = (0..s).map(|x| (x as f64 - x_mean).powi(2)).sum();
    let mut vars = Vec::with_capacity(starts.len());
    let mut groups = starts.chunks_exact(BOXES_TOGETHER);
    for group in &mut groups {
        vars.extend(residual_variances::<BOXES_TOGETHER>(profile, group, s, sxx));
    }
    for &start in groups.remainder() {
        vars.extend(residual_variances::<1>(profile, &[start], s, sxx));
    }
    let max = vars.iter().copied().fold(0.0, f64::max);
    let kept: Vec<f64> = vars
        .into_iter()
        .filter(|&v| v > DFA_VARIANCE_FLOOR * max)
        .collect();
    if kept.is_empty() {
        return None;
    }
    Some(mean(&kept).sqrt())
}

/// DFA boxes summed side by side in [`residual_variances`].
const BOXES_TOGETHER: usize = 4;

/// The residual variance of the least-squares line through each of the `L` boxes
/// `profile[start..start + s]`, `starts.len() == L`. The boxes are summed side by side: each
/// box's sums are the same serial sums, in the same order, as alone (so the same rounding), but
/// `L` independent chains of additions keep the FPU busy where one would wait on itself.
/// `sxx` is `Σ (x − x̄)²` over `x = 0, 1, …, s − 1`.
fn residual_variances<const L: usize>(
    profile: &[f64],
    starts: &[usize],
    s: usize,
    sxx: f64,
) -> [f64; L] {
    let boxes: [&[f64]; L] = std::array::from_fn(|b| &profile[starts[b]..starts[b] + s]);
    let x_mean = (s as f64 - 1.0) / 2.0;
    let mut sum = [0.0; L];
    for x in 0..s {
        for (total, y) in sum.iter_mut().zip(&boxes) {
            *total += y[x];
        }
    }
    let y_mean = sum.map(|total| total / s as f64);
    let (mut sxy, mut syy) = ([0.0; L], [0.0; L]);
    // x − x̄ counted in f64 (exact: half-integers): the same values as `x as f64 − x̄`,
    // without an integer conversion per point
    let mut dx = -x_mean;
    for x in 0..s {
        for (b, y) in boxes.iter().enumerate() {
            let dy = y[x] - y_mean[b];
            sxy[b] += dx * dy;
            syy[b] += dy * dy;
        }
        dx += 1.0;
    }
    std::array::from_fn(|b| ((syy[b] - sxy[b] * sxy[b] / sxx) / s as f64).max(0.0))
}

/// One DFA exponent with what it was fitted to, for a plot: F(s) at each box size and the
/// line `log10 F = alpha · log10 s + intercept_log10`.
#[derive(Debug, Clone, PartialEq)]
pub struct DfaCurve {
    /// Box sizes [beats].
    pub scales: Vec<usize>,
    /// Fluctuation F(s) at each box size [ms].
    pub fluctuation_ms: Vec<f64>,
    /// The scaling exponent (the slope; the same in any logarithm base).
    pub alpha: f64,
    /// Intercept of the fitted line in log10 units (log10 ms).
    pub intercept_log10: f64,
}

/// The DFA exponent over `which` scales and the fluctuations it is the slope of (log₂ F(s)
/// against log₂ s), for the report's log-log plot. `analyse` reports the same `alpha`.
pub fn dfa_curve(rr_ms: &[f64], dfa: &Dfa, which: Scales) -> Result<DfaCurve, NotComputed> {
    let sizes = scales(rr_ms.len(), dfa, which)?;
    let m = mean(rr_ms);
    let mut acc = 0.0;
    let profile: Vec<f64> = rr_ms
        .iter()
        .map(|r| {
            acc += r - m;
            acc
        })
        .collect();
    let mut points = Vec::with_capacity(sizes.len());
    let mut fluctuation_ms = Vec::with_capacity(sizes.len());
    for &s in &sizes {
        let f = fluctuation(&profile, s, dfa.overlap).ok_or(NotComputed::Undefined)?;
        fluctuation_ms.push(f);
        points.push(((s as f64).log2(), f.log2()));
    }
    let alpha = slope(&points).ok_or(NotComputed::Undefined)?;
    let n = points.len() as f64;
    let xm = points.iter().map(|p| p.0).sum::<f64>() / n;
    let ym = points.iter().map(|p| p.1).sum::<f64>() / n;
    Ok(DfaCurve {
        scales: sizes,
        fluctuation_ms,
        alpha,
        intercept_log10: (ym - alpha * xm) * std::f64::consts::LOG10_2,
    })
}

/// The DFA exponent over `which` scales: the slope of log₂ F(s) against log₂ s.
fn dfa_alpha(rr: &[f64], dfa: &Dfa, which: Scales) -> Metric {
    dfa_curve(rr, dfa, which).map(|c| c.alpha)
}

/// Least-squares slope of y on x.
fn slope(points: &[(f64, f64)]) -> Option<f64> {
    if points.len() < 2 {
        return None;
    }
    let n = points.len() as f64;
    let xm = points.iter().map(|p| p.0).sum::<f64>() / n;
    let ym = points.iter().map(|p| p.1).sum::<f64>() / n;
    let sxy: f64 = points.iter().map(|p| (p.0 - xm) * (p.1 - ym)).sum();
    let sxx: f64 = points.iter().map(|p| (p.0 - xm).powi(2)).sum();
    let b = sxy / sxx;
    b.is_finite().then_some(b)
}

/// Sample entropy −ln(A/B): B pairs of m-point templates within r (Chebyshev, ≤ r), A of
/// those that still match at m + 1; the same N − m templates for both, self-matches
/// excluded; r = `tolerance_sd` × SD(RR). Undefined when r = 0 (constant RR) or when there
/// are no m or no m + 1 matches (NeuroKit2 returns ±inf there).
fn sample_entropy(rr: &[f64], se: SampleEntropy) -> Metric {
    let m = se.dimension;
    let n = rr.len();
    if n < m + 2 || n < 2 {
        return Err(NotComputed::TooFewBeats {
            have: n,
            need: (m + 2).max(2),
        });
    }
    let r = se.tolerance_sd * sample_sd(rr);
    if r <= 0.0 || m == 0 {
        return Err(NotComputed::Undefined);
    }
    let templates = n - m;
    let (b, a) = matching_pairs(rr, m, r);
    let pairs = (templates * (templates - 1)) as f64 / 2.0;
    let (phi_m, phi_m1) = (b as f64 / pairs, a as f64 / pairs);
    if phi_m.abs() <= SAMPEN_ZERO {
        return Err(NotComputed::Undefined);
    }
    let ratio = phi_m1 / phi_m;
    if ratio.abs() <= SAMPEN_ZERO {
        return Err(NotComputed::Undefined);
    }
    Ok(-ratio.ln())
}

/// Sample entropy's counts over the `N − m` templates of `m` points: `(B, A)`, the pairs
/// within `r` (Chebyshev, ≤ r) at `m` points and of those the pairs still within `r` at
/// `m + 1`. Pairs are visited in order of their first value, so that once it differs by more
/// than `r` no later template can match (the same counts as all pairs, in a fraction of the
/// time); the templates are copied out in that order, so that the candidates for one
/// template are a run of neighbouring rows.
fn matching_pairs(rr: &[f64], m: usize, r: f64) -> (u64, u64) {
    let templates = rr.len() - m;
    let mut order: Vec<usize> = (0..templates).collect();
    // the order of equal first values does not matter: a pair's match does not depend on it
    order.sort_unstable_by(|&x, &y| rr[x].total_cmp(&rr[y]));
    // template p's values rr[order[p]..=order[p] + m], one row after the other
    let width = m + 1;
    let rows: Vec<f64> = order
        .iter()
        .flat_map(|&i| &rr[i..i + width])
        .copied()
        .collect();
    let first = |p: usize| rows[p * width];
    let (mut b, mut a) = (0u64, 0u64);
    // the end of the run of templates whose first value is within r of template p's
    let mut end = 0;
    for p in 0..templates {
        end = end.max(p + 1);
        while end < templates && first(end) - first(p) <= r {
            end += 1;
        }
        let this = &rows[p * width..(p + 1) * width];
        for other in rows[(p + 1) * width..end * width].chunks_exact(width) {
            let close = |k: usize| (this[k] - other[k]).abs() <= r;
            let within_m = (1..m).all(close);
            b += u64::from(within_m);
            a += u64::from(within_m && close(m));
        }
    }
    (b, a)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn series(rr: Vec<f64>) -> RrSeries {
        RrSeries::from_rr_ms(rr).unwrap()
    }

    /// A deterministic pseudo-random sequence in [0, 1) (no RNG dependency in the core).
    fn uniform(n: usize, mut state: u64) -> Vec<f64> {
        (0..n)
            .map(|_| {
                state = state
                    .wrapping_mul(6_364_136_223_846_793_005)
                    .wrapping_add(1_442_695_040_888_963_407);
                (state >> 11) as f64 / (1u64 << 53) as f64
            })
            .collect()
    }

    #[test]
    fn poincare_of_alternating_intervals_is_all_sd1() {
        let rr: Vec<f64> = (0..51)
            .map(|i| if i % 2 == 0 { 800.0 } else { 900.0 })
            .collect();
        let nl = nonlinear(&series(rr), &Method::neurokit2());
        // (a − b)/√2 = ±100/√2 alternating: SD1 ≈ 70.7; a + b constant: SD2 = 0
        assert!((nl.sd1_ms.unwrap() - 100.0 / 2f64.sqrt() * (50.0f64 / 49.0).sqrt()).abs() < 1e-9);
        assert!(nl.sd2_ms.unwrap().abs() < 1e-9);
        let flat = nonlinear(&series(vec![800.0; 20]), &Method::neurokit2());
        assert_eq!(flat.sd2_ms, Ok(0.0));
        assert_eq!(flat.sd1_sd2_ratio, Err(NotComputed::Undefined));
    }

    #[test]
    fn white_noise_has_alpha1_near_one_half_and_a_random_walk_near_three_halves() {
        let noise: Vec<f64> = uniform(2000, 7).iter().map(|u| 800.0 + 100.0 * u).collect();
        let a_noise = dfa_alpha(
            &noise,
            &Method::neurokit2().dfa,
            Scales::Range { min: 4, max: 11 },
        )
        .unwrap();
        assert!((a_noise - 0.5).abs() < 0.15, "{a_noise}");
        let mut level = 800.0;
        let walk: Vec<f64> = uniform(2000, 9)
            .iter()
            .map(|u| {
                level += u - 0.5;
                level
            })
            .collect();
        let a_walk = dfa_alpha(
            &walk,
            &Method::neurokit2().dfa,
            Scales::Range { min: 4, max: 11 },
        )
        .unwrap();
        assert!((a_walk - 1.5).abs() < 0.15, "{a_walk}");
    }

    #[test]
    fn the_dfa_curve_is_what_alpha_is_fitted_to() {
        let rr: Vec<f64> = uniform(400, 7).iter().map(|u| 800.0 + 50.0 * u).collect();
        let dfa = Method::neurokit2().dfa;
        let curve = dfa_curve(&rr, &dfa, dfa.alpha1).unwrap();
        assert_eq!(curve.scales, (4..=11).collect::<Vec<_>>());
        assert_eq!(Ok(curve.alpha), dfa_alpha(&rr, &dfa, dfa.alpha1));
        // the fitted line lies within the scatter of the points it was fitted to
        let residuals: Vec<f64> = curve
            .scales
            .iter()
            .zip(&curve.fluctuation_ms)
            .map(|(&s, &f)| f.log10() - (curve.alpha * (s as f64).log10() + curve.intercept_log10))
            .collect();
        assert!(residuals.iter().sum::<f64>().abs() < 1e-9, "{residuals:?}");
        assert!(residuals.iter().all(|r| r.abs() < 0.2), "{residuals:?}");
    }

    #[test]
    fn dfa_needs_its_scales_and_constant_rr_is_undefined() {
        let nk = Method::neurokit2();
        let short = series(vec![800.0; 11]);
        assert_eq!(
            nonlinear(&short, &nk).dfa_alpha1,
            Err(NotComputed::TooFewBeats { have: 11, need: 12 })
        );
        let mid = series(uniform(100, 3).iter().map(|u| 800.0 + 50.0 * u).collect());
        let nl = nonlinear(&mid, &nk);
        assert!(nl.dfa_alpha1.is_ok());
        assert_eq!(
            nl.dfa_alpha2,
            Err(NotComputed::TooFewBeats {
                have: 100,
                need: 129
            })
        );
        let tf = nonlinear(&mid, &Method::task_force());
        assert_eq!(
            tf.dfa_alpha2,
            Err(NotComputed::TooFewBeats {
                have: 100,
                need: 128
            })
        );
        let flat = nonlinear(&series(vec![800.0; 400]), &nk);
        assert_eq!(flat.dfa_alpha1, Err(NotComputed::Undefined));
        assert_eq!(flat.sample_entropy, Err(NotComputed::Undefined));
    }

    #[test]
    fn the_sorted_pair_counts_are_those_of_every_pair() {
        // a few repeated values, so that ties in the first point are crossed too
        let rr: Vec<f64> = (0..300)
            .map(|i| 800.0 + ((i * 37 % 101) as f64 * 1.7).round() + 20.0 * (i as f64 * 0.3).sin())
            .collect();
        for (m, r) in [(1, 5.0), (2, 8.0), (3, 15.0), (2, 0.5)] {
            let templates = rr.len() - m;
            let within = |i: usize, j: usize, len: usize| {
                (0..len).all(|k| (rr[i + k] - rr[j + k]).abs() <= r)
            };
            let (mut b, mut a) = (0, 0);
            for i in 0..templates {
                for j in i + 1..templates {
                    if within(i, j, m) {
                        b += 1;
                        a += u64::from(within(i, j, m + 1));
                    }
                }
            }
            assert_eq!(matching_pairs(&rr, m, r), (b, a), "m {m} r {r}");
        }
    }

    #[test]
    fn sample_entropy_is_low_for_a_periodic_series_and_high_for_noise() {
        let periodic: Vec<f64> = (0..300).map(|i| [800.0, 850.0, 900.0][i % 3]).collect();
        let p = sample_entropy(&periodic, Method::neurokit2().sample_entropy).unwrap();
        assert!(p.abs() < 0.05, "{p}");
        let noise: Vec<f64> = uniform(300, 5).iter().map(|u| 800.0 + 100.0 * u).collect();
        let q = sample_entropy(&noise, Method::neurokit2().sample_entropy).unwrap();
        assert!(q > 1.5, "{q}");
    }
}
