//! One detection pass on a peak series: the dRR and mRR series, their time-varying thresholds,
//! the subspaces S11/S12 (ectopic) and S21/S22 (long/short), and the decision flow of
//! Lipponen & Tarvainen (2019), Figure 1, in NeuroKit2 0.3.0's reading of it
//! (`_find_artifacts`), including its quirks (listed where they occur).

use super::rolling::{mean, Rolling};
use super::{ArtefactConfig, BeatClass};

/// The quantities one pass computes on a peak series, indexed by peak (index 0 is the first
/// peak, whose interval is not observed). The same arrays NeuroKit2 returns in its `info`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Subspaces {
    /// Intervals [s]; `rr_s[0]` is the mean of the others (NeuroKit2 fills it so the median
    /// filter starts in a realistic range).
    pub rr_s: Vec<f64>,
    /// Differences of consecutive intervals divided by their threshold Th1 (S11); NaN where
    /// Th1 is 0.
    pub drrs: Vec<f64>,
    /// Deviation of each interval from the 11-beat median (negative ones doubled) divided by
    /// Th2; NaN where Th2 is 0.
    pub mrrs: Vec<f64>,
    /// Subspace S12: the larger (dRR > 0) or smaller (dRR < 0) neighbouring dRR.
    pub s12: Vec<f64>,
    /// Subspace S22: the smaller (dRR ≥ 0) or larger (dRR < 0) of the next two dRRs.
    pub s22: Vec<f64>,
    /// The 11-beat centred median of the intervals [s].
    pub medrr_s: Vec<f64>,
    /// The threshold Th2 of the median deviation [s] (used unnormalised in the missed and
    /// extra tests).
    pub th2_s: Vec<f64>,
}

/// Scratch buffers reused between passes.
#[derive(Debug, Default)]
pub(super) struct Scratch {
    rolling: Rolling,
    abs: Vec<f64>,
    th1: Vec<f64>,
    pad: Vec<f64>,
}

/// numpy's `max`/`min` of two values: NaN if either is NaN (Rust's `f64::max` would drop it).
fn np_max(a: f64, b: f64) -> f64 {
    if a.is_nan() || b.is_nan() {
        f64::NAN
    } else {
        a.max(b)
    }
}

fn np_min(a: f64, b: f64) -> f64 {
    if a.is_nan() || b.is_nan() {
        f64::NAN
    } else {
        a.min(b)
    }
}

/// `np.ediff1d(x, to_begin=0)` with element 0 replaced by the mean of the rest, as NeuroKit2
/// does for both rr and dRR (`x` has at least two elements).
fn diff_filled(x: &[f64], out: &mut Vec<f64>) {
    out.clear();
    out.push(0.0);
    out.extend(x.windows(2).map(|w| w[1] - w[0]));
    out[0] = mean(&out[1..]);
}

/// Divides `x` by `th` in place, NaN where `th` is 0 (`np.divide(..., where=th != 0)`).
fn normalise(x: &mut [f64], th: &[f64]) {
    for (v, t) in x.iter_mut().zip(th) {
        *v = if *t != 0.0 { *v / *t } else { f64::NAN };
    }
}

/// Computes every subspace of one pass. `peaks` has at least 3 elements (checked by callers),
/// so numpy's `reflect` padding by 2 is a single reflection.
pub(super) fn subspaces(
    peaks: &[i64],
    cfg: &ArtefactConfig,
    scratch: &mut Scratch,
    sub: &mut Subspaces,
) {
    debug_assert!(peaks.len() >= 3);
    let n = peaks.len();
    let sr = cfg.sampling_rate_hz;
    // rr: integer differences divided by the rate; rr[0] = mean(rr[1:]).
    sub.rr_s.clear();
    sub.rr_s.push(0.0);
    sub.rr_s
        .extend(peaks.windows(2).map(|w| (w[1] - w[0]) as f64 / sr));
    sub.rr_s[0] = mean(&sub.rr_s[1..]);

    diff_filled(&sub.rr_s, &mut sub.drrs);
    let (alpha, width) = (cfg.alpha, cfg.threshold_window_beats);
    scratch
        .rolling
        .threshold(&sub.drrs, alpha, width, &mut scratch.abs, &mut scratch.th1);
    normalise(&mut sub.drrs, &scratch.th1);

    // Reflect-pad by 2: [d2, d1, d0, d1, ..., d(n-2), d(n-1), d(n-2), d(n-3)].
    let d = &sub.drrs;
    scratch.pad.clear();
    scratch.pad.extend([d[2], d[1]]);
    scratch.pad.extend_from_slice(d);
    scratch.pad.extend([d[n - 2], d[n - 3]]);
    let pad = &scratch.pad;
    sub.s12.clear();
    sub.s22.clear();
    for i in 0..n {
        let c = pad[i + 2];
        // Comparisons with NaN are false: a NaN dRR leaves both subspaces at 0.
        sub.s12.push(if c > 0.0 {
            np_max(pad[i + 1], pad[i + 3])
        } else if c < 0.0 {
            np_min(pad[i + 1], pad[i + 3])
        } else {
            0.0
        });
        sub.s22.push(if c >= 0.0 {
            np_min(pad[i + 3], pad[i + 4])
        } else if c < 0.0 {
            np_max(pad[i + 3], pad[i + 4])
        } else {
            0.0
        });
    }

    scratch
        .rolling
        .median(&sub.rr_s, cfg.median_window_beats, &mut sub.medrr_s);
    sub.mrrs.clear();
    sub.mrrs
        .extend(sub.rr_s.iter().zip(&sub.medrr_s).map(|(r, m)| {
            let dev = r - m;
            if dev < 0.0 {
                dev * 2.0
            } else {
                dev
            }
        }));
    scratch
        .rolling
        .threshold(&sub.mrrs, alpha, width, &mut scratch.abs, &mut sub.th2_s);
    normalise(&mut sub.mrrs, &sub.th2_s);
}

/// What one pass found: (peak index, class), in increasing index order. `Long` and `Short`
/// together are NeuroKit2's `longshort` list.
pub(super) type Found = Vec<(usize, BeatClass)>;

/// The decision flow over peaks `0 .. n - 2` (NeuroKit2 stops two before the end).
///
/// Quirk kept from NeuroKit2: when the next beat is a long/short candidate too, each candidate
/// advances the loop by one, so the pair is skipped as a unit; and the "neither criterion"
/// test after the ectopic test can only fire for a NaN dRR.
pub(super) fn classify(sub: &Subspaces, cfg: &ArtefactConfig, found: &mut Found) {
    found.clear();
    let (drrs, mrrs) = (&sub.drrs, &sub.mrrs);
    let (c1, c2) = (cfg.c1, cfg.c2);
    let n = sub.rr_s.len();
    let mut i = 0;
    while i + 2 < n {
        let d = drrs[i];
        if d.abs() <= 1.0 {
            i += 1;
            continue;
        }
        let eq1 = d > 1.0 && sub.s12[i] < -c1 * d - c2;
        let eq2 = d < -1.0 && sub.s12[i] > -c1 * d + c2;
        if eq1 || eq2 {
            found.push((i, BeatClass::Ectopic));
            i += 1;
            continue;
        }
        if !(d.abs() > 1.0 || mrrs[i].abs() > 3.0) {
            i += 1;
            continue;
        }
        let mut candidates = [Some(i), None];
        if drrs[i + 1].abs() < drrs[i + 2].abs() {
            candidates[1] = Some(i + 1);
        }
        for j in candidates.into_iter().flatten() {
            if let Some(class) = long_short(sub, j) {
                found.push((j, class));
            }
            i += 1;
        }
    }
}

/// The long/short branch for beat `j`: `None` for a normal beat, else extra, missed, long or
/// short.
fn long_short(sub: &Subspaces, j: usize) -> Option<BeatClass> {
    let (d, m) = (sub.drrs[j], sub.mrrs[j]);
    let eq3 = d > 1.0 && sub.s22[j] < -1.0;
    let eq4 = m.abs() > 3.0;
    let eq5 = d < -1.0 && sub.s22[j] > 1.0;
    if !(eq3 || eq4 || eq5) {
        return None;
    }
    let (rr, med, th2) = (&sub.rr_s, sub.medrr_s[j], sub.th2_s[j]);
    let eq6 = (rr[j] / 2.0 - med).abs() < th2;
    let eq7 = (rr[j] + rr[j + 1] - med).abs() < th2;
    Some(if eq5 && eq7 {
        BeatClass::Extra
    } else if eq3 && eq6 {
        BeatClass::Missed
    } else if eq3 || (!eq5 && m > 0.0) {
        // NeuroKit2 lumps these as "longshort"; the paper's long beats are the eq3 ones and
        // those far above the median.
        BeatClass::Long
    } else {
        BeatClass::Short
    })
}
