//! The shape of one heartbeat: five Gaussian waves (P, Q, R, S, T) placed relative to the beat's
//! R peak, with the T wave stretched for the RR interval the beat ends.
//!
//! The constants are ECGSYN's (McSharry, Clifford, Tarassenko & Smith, "A dynamical model for
//! generating synthetic electrocardiogram signals", IEEE Trans. Biomed. Eng. 50(3):289-294, 2003,
//! Table 1, as in PhysioNet's `ecgsyn.c`): angles θᵢ = (−60°, −15°, 0°, 15°, 90°), z-positions
//! aᵢ = (1.2, −5, 30, −7.5, 0.75) and widths bᵢ = (0.25, 0.1, 0.1, 0.1, 0.4) rad. ECGSYN moves a
//! point round a limit cycle at ω = 2π/RR and pushes its z coordinate by
//! `ż = −Σ aᵢ Δθᵢ exp(−Δθᵢ²/2bᵢ²) − (z − z₀)`. Integrated over one passage of θ past θᵢ at the
//! reference rate ω₀ = 2π rad/s (60 bpm; the slow relaxation `−(z − z₀)` neglected), each term
//! is a Gaussian bump in time:
//!
//! `zᵢ(t) = (aᵢ bᵢ²/ω₀) exp(−(t − cᵢ)²/2σᵢ²)`, `cᵢ = θᵢ/ω₀`, `σᵢ = bᵢ/ω₀`,
//!
//! which is what this module evaluates, in closed form, at any sample time: no ODE, so nothing
//! depends on an integration step. One change to ECGSYN's timing: its Q, R and S at 60 bpm
//! (Q and S ±41.7 ms from R, σ 15.9 ms) make a QRS that NeuroKit2's delineators measure at
//! 150-230 ms, beyond the 120 ms upper limit of a normal QRS; the three are compressed in time
//! by [`QRS_TIME_SCALE`] (centres and widths; heights kept), which gives ≈ 90-100 ms. ECGSYN rescales z to the range −0.4 ..= 1.2 mV; here one
//! factor κ (mV per unit of z) is fixed so that the noise-free 60-bpm beat spans the same
//! 1.6 mV ([`Morphology::ecgsyn`] computes it), so amplitudes are `Aᵢ = κ aᵢ bᵢ²/ω₀`.
//!
//! Rate: ECGSYN scales its angles and widths with the record's *mean* rate. This model uses the
//! RR interval of each beat instead, and a named law: P, Q, R, S keep their 60-bpm times (PR and
//! QRS duration do not follow the rate; physiological PR shortening, ~20 ms from 60 to 120 bpm,
//! is not modelled), and the T wave is stretched about the QRS onset `q_on = c_Q − 2σ_Q` by
//! `f = (RR / 1 s)^(1/3)` — Fridericia's law — so that QT measured from `q_on` to the T peak, or
//! to any fixed point `c_T + kσ_T` of its descent, is `QT(RR) = QT(1 s)·(RR / 1 s)^(1/3)`:
//! Fridericia's corrected QTc = QT/RR^(1/3) does not change with rate (Bazett's QT/RR^(1/2) does,
//! by design of the law chosen). With T's end taken at `c_T + 2σ_T` the nominal QTc is
//! [`Morphology::nominal_qtc_s`] (≈ 421 ms).

/// The five waves in order.
pub const WAVE_NAMES: [&str; 5] = ["P", "Q", "R", "S", "T"];
const P: usize = 0;
const Q: usize = 1;
const R: usize = 2;
const S: usize = 3;
const T: usize = 4;

/// ECGSYN's angles θᵢ, degrees (Table 1 of McSharry et al. 2003; `ecgsyn.c`).
pub const ECGSYN_ANGLE_DEG: [f64; 5] = [-60.0, -15.0, 0.0, 15.0, 90.0];
/// ECGSYN's z-positions aᵢ (dimensionless).
pub const ECGSYN_A: [f64; 5] = [1.2, -5.0, 30.0, -7.5, 0.75];
/// ECGSYN's Gaussian widths bᵢ, rad.
pub const ECGSYN_B_RAD: [f64; 5] = [0.25, 0.1, 0.1, 0.1, 0.4];
/// ECGSYN's output range zmax − zmin = 1.2 − (−0.4), mV: the peak-to-peak of the 60-bpm beat.
pub const ECGSYN_RANGE_MV: f64 = 1.6;
/// Time compression of ECGSYN's Q, R and S (centres relative to R, and widths): see the
/// module docs.
pub const QRS_TIME_SCALE: f64 = 0.6;
/// The reference RR interval at which the constants hold (ω₀ = 2π/1 s, 60 bpm), s.
pub const REFERENCE_RR_S: f64 = 1.0;
/// RR intervals are clamped to this range before they shape a beat (s): outside it the T wave
/// law is extrapolated too far to mean anything (the model's RR stays well inside).
pub const RR_SHAPE_RANGE_S: (f64, f64) = (0.3, 2.0);
/// Each Gaussian is evaluated within this many widths of its centre and taken as 0 beyond:
/// `e^(−12.5) ≈ 3.7·10⁻⁶` of a wave's amplitude (under 0.005 µV for the 1.3-mV R wave), far
/// below any quantisation step (1 µV in the WFDB record).
pub const SUPPORT_WIDTHS: f64 = 5.0;
/// QRS onset, in widths of the Q wave before its centre (`q_on = c_Q − 2σ_Q`): the point the
/// T wave is stretched about, and where QT is measured from.
pub const QRS_ONSET_WIDTHS: f64 = 2.0;
/// T wave end, in widths of the T wave after its centre, for the nominal QT.
pub const T_END_WIDTHS: f64 = 2.0;

/// One Gaussian wave: `amplitude_mv · exp(−(t − t_R − centre_s)²/2 width_s²)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wave {
    /// Centre relative to the R peak, s (negative: before R).
    pub centre_s: f64,
    /// Standard deviation σ, s.
    pub width_s: f64,
    /// Peak height, mV.
    pub amplitude_mv: f64,
}

impl Wave {
    /// The wave at `dt_s` after the R peak, mV (0 beyond [`SUPPORT_WIDTHS`]).
    #[inline]
    pub fn at(&self, dt_s: f64) -> f64 {
        let x = (dt_s - self.centre_s) / self.width_s;
        if x.abs() > SUPPORT_WIDTHS {
            0.0
        } else {
            self.amplitude_mv * libm::exp(-0.5 * x * x)
        }
    }

    /// First time (relative to R) at which the wave is non-zero, s.
    pub fn start_s(&self) -> f64 {
        self.centre_s - SUPPORT_WIDTHS * self.width_s
    }

    /// Last time (relative to R) at which the wave is non-zero, s.
    pub fn end_s(&self) -> f64 {
        self.centre_s + SUPPORT_WIDTHS * self.width_s
    }
}

/// The five waves of the 60-bpm beat, and the law that adapts them to a beat's RR interval.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Morphology {
    /// P, Q, R, S, T at [`REFERENCE_RR_S`].
    pub reference: [Wave; 5],
    /// κ, mV per unit of ECGSYN's z.
    pub scale_mv: f64,
}

impl Morphology {
    /// ECGSYN's waves, scaled to its 1.6 mV range (see the module docs).
    pub fn ecgsyn() -> Morphology {
        let omega0 = 2.0 * std::f64::consts::PI / REFERENCE_RR_S;
        let unscaled: [Wave; 5] = std::array::from_fn(|i| {
            let time_scale = if (Q..=S).contains(&i) {
                QRS_TIME_SCALE
            } else {
                1.0
            };
            Wave {
                centre_s: time_scale * ECGSYN_ANGLE_DEG[i].to_radians() / omega0,
                width_s: time_scale * ECGSYN_B_RAD[i] / omega0,
                amplitude_mv: ECGSYN_A[i] * ECGSYN_B_RAD[i] * ECGSYN_B_RAD[i] / omega0,
            }
        });
        let (low, high) = extremes(&unscaled);
        let scale_mv = ECGSYN_RANGE_MV / (high - low);
        let reference = unscaled.map(|w| Wave {
            amplitude_mv: w.amplitude_mv * scale_mv,
            ..w
        });
        Morphology {
            reference,
            scale_mv,
        }
    }

    /// QRS onset relative to R, s (rate-independent).
    pub fn qrs_onset_s(&self) -> f64 {
        let q = self.reference[Q];
        q.centre_s - QRS_ONSET_WIDTHS * q.width_s
    }

    /// Fridericia's stretch of the T wave for an RR interval (s): `(RR / 1 s)^(1/3)` of the
    /// clamped RR.
    pub fn t_stretch(rr_interval_s: f64) -> f64 {
        let (lo, hi) = RR_SHAPE_RANGE_S;
        libm::cbrt(rr_interval_s.clamp(lo, hi) / REFERENCE_RR_S)
    }

    /// The waves of a beat that ends an RR interval of `rr_interval_s`.
    pub fn beat(&self, rr_interval_s: f64) -> [Wave; 5] {
        let f = Morphology::t_stretch(rr_interval_s);
        let onset = self.qrs_onset_s();
        let mut waves = self.reference;
        let t = &mut waves[T];
        t.centre_s = onset + (t.centre_s - onset) * f;
        t.width_s *= f;
        waves
    }

    /// Nominal QT at `rr_interval_s`: QRS onset to T end (`c_T + 2σ_T`), s.
    pub fn nominal_qt_s(&self, rr_interval_s: f64) -> f64 {
        let t = self.beat(rr_interval_s)[T];
        t.centre_s + T_END_WIDTHS * t.width_s - self.qrs_onset_s()
    }

    /// Nominal Fridericia QTc, `QT/RR^(1/3)` with RR in s: the same at every rate, s.
    pub fn nominal_qtc_s(&self) -> f64 {
        self.nominal_qt_s(REFERENCE_RR_S)
    }

    /// Nominal PR interval: P onset (`c_P − 2σ_P`) to QRS onset, s.
    pub fn nominal_pr_s(&self) -> f64 {
        let p = self.reference[P];
        self.qrs_onset_s() - (p.centre_s - QRS_ONSET_WIDTHS * p.width_s)
    }

    /// How long before its R peak a beat's earliest wave starts, s: the latency a causal stream
    /// needs (the waves before R do not depend on the rate).
    pub fn lead_s(&self) -> f64 {
        -self
            .reference
            .iter()
            .map(Wave::start_s)
            .fold(f64::INFINITY, f64::min)
    }

    /// The R wave's peak height, mV.
    pub fn r_amplitude_mv(&self) -> f64 {
        self.reference[R].amplitude_mv
    }
}

/// Sum of `waves` at `dt_s` after R, mV.
#[inline]
pub fn sum(waves: &[Wave; 5], dt_s: f64) -> f64 {
    waves.iter().map(|w| w.at(dt_s)).sum()
}

/// Minimum and maximum of one isolated beat's waves, on a 10-µs grid over the QRS (where both
/// extremes of ECGSYN's beat lie: the R peak and the S trough).
///
/// Found in two passes, because every patient's synthesiser makes one and a full scan (20 001
/// points, five `exp` each) took about 1 ms: a coarse pass on every [`COARSE`]-th grid point,
/// then the full grid for two coarse steps either side of the coarse extremes. The R peak and
/// the S trough are far wider than a coarse step, so the fine pass holds the grid's true
/// extremes and the result is the full scan's, to the bit (`extremes_equal_the_full_scan`).
fn extremes(waves: &[Wave; 5]) -> (f64, f64) {
    let value = |k: i64| sum(waves, k as f64 * EXTREMES_GRID_S);
    let n = (EXTREMES_SPAN_S / EXTREMES_GRID_S) as i64;
    let (mut k_low, mut k_high) = (0i64, 0i64);
    let (mut coarse_low, mut coarse_high) = (f64::INFINITY, f64::NEG_INFINITY);
    for k in (-n..=n).step_by(COARSE as usize) {
        let v = value(k);
        if v < coarse_low {
            (coarse_low, k_low) = (v, k);
        }
        if v > coarse_high {
            (coarse_high, k_high) = (v, k);
        }
    }
    let fine = |centre: i64| (centre - 2 * COARSE).max(-n)..=(centre + 2 * COARSE).min(n);
    let low = fine(k_low).map(value).fold(0.0f64, f64::min);
    let high = fine(k_high).map(value).fold(0.0f64, f64::max);
    (low, high)
}

/// The grid of [`extremes`], s.
const EXTREMES_GRID_S: f64 = 1e-5;
/// How far either side of R [`extremes`] looks, s.
const EXTREMES_SPAN_S: f64 = 0.1;
/// Grid points per step of [`extremes`]' coarse pass (1 ms).
const COARSE: i64 = 100;

#[cfg(test)]
mod tests {
    use super::*;

    /// The single-pass scan [`extremes`] replaced.
    fn full_scan(waves: &[Wave; 5]) -> (f64, f64) {
        let n = (EXTREMES_SPAN_S / EXTREMES_GRID_S) as i64;
        let (mut low, mut high) = (0.0f64, 0.0f64);
        for k in -n..=n {
            let v = sum(waves, k as f64 * EXTREMES_GRID_S);
            low = low.min(v);
            high = high.max(v);
        }
        (low, high)
    }

    #[test]
    fn extremes_equal_the_full_scan() {
        let morphology = Morphology::ecgsyn();
        let unscaled = morphology.reference.map(|w| Wave {
            amplitude_mv: w.amplitude_mv / morphology.scale_mv,
            ..w
        });
        let mut cases = vec![morphology.reference, unscaled];
        for rr_s in [0.3, 0.5, 0.8, 1.0, 1.3, 2.0] {
            cases.push(morphology.beat(rr_s));
        }
        for waves in &cases {
            let (low, high) = extremes(waves);
            let (full_low, full_high) = full_scan(waves);
            assert_eq!(low.to_bits(), full_low.to_bits(), "{waves:?}");
            assert_eq!(high.to_bits(), full_high.to_bits(), "{waves:?}");
            assert!(low < 0.0 && high > 0.0);
        }
    }

    fn peak_to_peak(waves: &[Wave; 5]) -> (f64, f64, f64) {
        // a fine scan over the whole beat, independent of `extremes`
        let (mut low, mut high, mut at) = (f64::MAX, f64::MIN, 0.0);
        for k in -60_000..=80_000 {
            let dt = k as f64 * 1e-5;
            let v = sum(waves, dt);
            low = low.min(v);
            if v > high {
                high = v;
                at = dt;
            }
        }
        (low, high, at)
    }

    #[test]
    fn the_sixty_bpm_beat_spans_ecgsyns_range_with_its_peak_on_r() {
        let m = Morphology::ecgsyn();
        let (low, high, at) = peak_to_peak(&m.reference);
        assert!((high - low - ECGSYN_RANGE_MV).abs() < 1e-9, "{low} {high}");
        // Q and S pull the maximum off t_R by less than a millisecond
        assert!(at.abs() < 1e-3, "peak at {at} s");
        assert!(high > 1.0 && high < 1.5, "R peak {high} mV");
    }

    #[test]
    fn the_t_wave_follows_fridericia_and_the_qrs_does_not_move() {
        let m = Morphology::ecgsyn();
        for rr in [0.5, 0.8, 1.0, 1.3] {
            let beat = m.beat(rr);
            let qtc = m.nominal_qt_s(rr) / libm::cbrt(rr);
            assert!((qtc - m.nominal_qtc_s()).abs() < 1e-12, "{rr}: {qtc}");
            assert_eq!(beat[..4], m.reference[..4]);
        }
        let bazett_short = m.nominal_qt_s(0.5) / 0.5f64.sqrt();
        let bazett_long = m.nominal_qt_s(1.3) / 1.3f64.sqrt();
        assert!(bazett_short > bazett_long + 0.02);
    }

    #[test]
    fn nothing_starts_earlier_than_the_lead() {
        let m = Morphology::ecgsyn();
        let lead = m.lead_s();
        for rr in [0.3, 1.0, 2.0] {
            assert!(m.beat(rr).iter().all(|w| w.start_s() >= -lead));
        }
        assert!(lead > 0.3 && lead < 0.45, "{lead}");
    }
}
