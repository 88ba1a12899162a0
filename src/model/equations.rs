//! The algebraic relations of the SH model, as pure functions of their inputs. Equation numbers
//! refer to the seed paper (Dudkowska & Makowiec); `MODEL.md` restates them.
//!
//! Hill-type saturations are on the hot path (four per RK4 stage), so [`Hill`] precomputes
//! `x̂ⁿ`-free forms and picks a cheap power for the exponents the paper uses (2 and 1.5).

use super::elementary;

/// `2/π`: the mean of `|sin|`, which replaces the respiratory term when respiration is off.
pub const MEAN_ABS_SIN: f64 = std::f64::consts::FRAC_2_PI;

/// Phase-effectiveness curve constants of eq. (8): `F(φ) = φ^1.3 (φ - 0.45) (1-φ)³ / (0.2³ + (1-φ)³)`.
pub const F_PHASE_EXPONENT: f64 = elementary::PHASE_EXPONENT;
/// Phase at which vagal action changes sign in F(φ).
pub const F_PHASE_ZERO: f64 = 0.45;
/// `(1 - 0.8)³`, the half-saturation constant of the (1-φ)³ factor in F(φ).
pub const F_PHASE_HALF_CUBE: f64 = 0.008;

/// The saturating sigmoid `sat(x; x̂, n) = x + (x̂ - x)·xⁿ/(x̂ⁿ + xⁿ)` for x > 0, 0 for x ≤ 0.
///
/// It follows x for small x and levels off at x̂. `x̂ⁿ` is computed once; `xⁿ` uses a multiply
/// (n = 2) or a square root (n = 1.5, exact in IEEE arithmetic) for the paper's exponents, and
/// [`pow`] otherwise, so the hot path has one division and usually no transcendental call.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hill {
    x_hat: f64,
    x_hat_n: f64,
    n: f64,
    kind: HillKind,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum HillKind {
    Square,
    ThreeHalves,
    General,
}

impl Hill {
    /// A saturation at level `x_hat` with exponent `n`.
    pub fn new(x_hat: f64, n: f64) -> Hill {
        let kind = if n == 2.0 {
            HillKind::Square
        } else if n == 1.5 {
            HillKind::ThreeHalves
        } else {
            HillKind::General
        };
        let mut hill = Hill {
            x_hat,
            x_hat_n: 0.0,
            n,
            kind,
        };
        hill.x_hat_n = hill.power(x_hat);
        hill
    }

    #[inline(always)]
    fn power(&self, x: f64) -> f64 {
        match self.kind {
            HillKind::Square => x * x,
            HillKind::ThreeHalves => x * x.sqrt(),
            HillKind::General => pow(x, self.n),
        }
    }

    /// `sat(x; x̂, n)`.
    #[inline(always)]
    pub fn sat(&self, x: f64) -> f64 {
        let (num, den) = self.sat_fraction(x);
        num / den
    }

    /// `sat(x)` as a fraction `(num, den)` with `den > 0`: `(x x̂ⁿ + x̂ xⁿ) / (x̂ⁿ + xⁿ)`, the same
    /// function with the division left to the caller, who can often fold it into another one
    /// (τ_v inside dp/dt = -p/τ_v needs only one division this way). `(0, 1)` for x ≤ 0.
    #[inline(always)]
    pub fn sat_fraction(&self, x: f64) -> (f64, f64) {
        if x <= 0.0 {
            return (0.0, 1.0);
        }
        let xn = self.power(x);
        (x * self.x_hat_n + self.x_hat * xn, self.x_hat_n + xn)
    }
}

/// `xʸ` for x > 0, portable and fast (see [`super::elementary`]).
#[inline]
pub fn pow(x: f64, y: f64) -> f64 {
    elementary::pow(x, y)
}

/// `eˣ`, portable and fast (see [`super::elementary`]).
#[inline]
pub fn exp(x: f64) -> f64 {
    elementary::exp(x)
}

/// `sin x` from the pure-Rust `libm` crate, not the platform's C library (see
/// [`super::elementary`] for why).
#[inline]
pub fn sin(x: f64) -> f64 {
    libm::sin(x)
}

/// Phase effectiveness F(φ), eq. (8): how strongly vagal activity slows the sinus node at phase
/// φ. Zero for φ ≤ 0; (1 - φ) is clamped at 0 so F vanishes at and beyond φ = 1.
#[inline(always)]
pub fn phase_effectiveness(phi: f64) -> f64 {
    if phi <= 0.0 {
        return 0.0;
    }
    let one_minus = (1.0 - phi).max(0.0);
    let cube = one_minus * one_minus * one_minus;
    elementary::phase_power(phi) * (phi - F_PHASE_ZERO) * cube / (F_PHASE_HALF_CUBE + cube)
}

/// Respiratory drive `R(t) = |sin(π f_r t + Δφ)|`, or its mean 2/π with respiration off.
/// `t_s` in seconds, `f_r_hz` in Hz, `delta_phi_rad` in radians.
#[inline]
pub fn respiration(on: bool, t_s: f64, f_r_hz: f64, delta_phi_rad: f64) -> f64 {
    if on {
        sin(std::f64::consts::PI * f_r_hz * t_s + delta_phi_rad).abs()
    } else {
        MEAN_ABS_SIN
    }
}

/// Baroreceptor activity, eq. (1): `ν_b = k1 (p - p0) + k2 dp/dt`.
#[inline]
pub fn baroreceptor(
    k1_per_mmhg: f64,
    k2_s_per_mmhg: f64,
    p0_mmhg: f64,
    p_mmhg: f64,
    dp_dt_mmhg_per_s: f64,
) -> f64 {
    k1_per_mmhg * (p_mmhg - p0_mmhg) + k2_s_per_mmhg * dp_dt_mmhg_per_s
}

/// Sympathetic activity, eq. (2): `ν_s = max(0, ν_s0 - k_s^b ν_b + k_s^r R_s)`.
#[inline]
pub fn sympathetic(nu_s0: f64, k_s_b: f64, k_s_r: f64, nu_b: f64, r_s: f64) -> f64 {
    (nu_s0 - k_s_b * nu_b + k_s_r * r_s).max(0.0)
}

/// Parasympathetic activity, eq. (3): `ν_p = max(0, ν_p0 + k_p^b ν_b + k_p^r R_p)`.
#[inline]
pub fn parasympathetic(nu_p0: f64, k_p_b: f64, k_p_r: f64, nu_b: f64, r_p: f64) -> f64 {
    (nu_p0 + k_p_b * nu_b + k_p_r * r_p).max(0.0)
}

/// Contractility of the beat starting now, eqs. (9)-(10), mmHg:
/// `S' = S0 + k_S^c c_cNa + k_S^t T`, then `S = S' + (Ŝ - S') S'^{n_S} / (S'^{n_S} + Ŝ^{n_S})`.
/// `rr_interval_s` is the period that just ended.
#[inline]
pub fn contractility_mmhg(
    s0_mmhg: f64,
    k_s_c_mmhg: f64,
    k_s_t_mmhg_per_s: f64,
    saturation: &Hill,
    c_cna: f64,
    rr_interval_s: f64,
) -> f64 {
    let s_prime = s0_mmhg + k_s_c_mmhg * c_cna + k_s_t_mmhg_per_s * rr_interval_s;
    saturation.sat(s_prime)
}

/// Systolic pressure pulse, eq. (13): `p = d + S x e^(1-x)` with `x = (t - t_i)/τ_sys`, and its
/// analytic derivative `dp/dt = (S/τ_sys)(1 - x) e^(1-x)`. Returns (mmHg, mmHg/s).
#[inline]
pub fn systolic_pulse(d_mmhg: f64, s_mmhg: f64, tau_sys_s: f64, x: f64) -> (f64, f64) {
    let e = exp(1.0 - x);
    (d_mmhg + s_mmhg * x * e, s_mmhg / tau_sys_s * (1.0 - x) * e)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Hand-computed values carry this tolerance (they were worked to 12 digits).
    const HAND_TOL: f64 = 1e-10;

    #[test]
    fn sat_matches_the_two_power_form_by_hand() {
        // sat(1; 2, 2) = 1 + (2-1)·1/(4+1) = 1.2
        assert!((Hill::new(2.0, 2.0).sat(1.0) - 1.2).abs() < HAND_TOL);
        // sat(0.5; 1, 1.5) = 0.5 + 0.5·0.5^1.5/(1 + 0.5^1.5) = 0.5 + 0.5·0.353553390593/1.353553390593
        assert!((Hill::new(1.0, 1.5).sat(0.5) - 0.630_601_937_482).abs() < 1e-11);
        // general exponent agrees with the direct formula
        let (x, xh, n) = (0.7_f64, 1.9_f64, 2.5_f64);
        let direct = x + (xh - x) * x.powf(n) / (xh.powf(n) + x.powf(n));
        assert!((Hill::new(xh, n).sat(x) - direct).abs() < HAND_TOL);
        assert_eq!(Hill::new(2.0, 2.0).sat(0.0), 0.0);
        assert_eq!(Hill::new(2.0, 2.0).sat(-1.0), 0.0);
    }

    #[test]
    fn sat_levels_off_at_its_saturation_value() {
        let h = Hill::new(10.0, 1.5);
        // sat(x) - x̂ ≈ x̂ⁿ x^(1-n) for large x: 31.6e-4 at x = 1e8
        assert!((h.sat(1e8) - 10.0).abs() < 0.005);
        assert!(h.sat(1e-6) > 0.999e-6 && h.sat(1e-6) < 1.001e-6);
    }

    #[test]
    fn phase_effectiveness_by_hand() {
        // φ = 0.5: 0.5^1.3 · 0.05 · 0.125 / (0.008 + 0.125)
        let expected = 0.5_f64.powf(1.3) * 0.05 * 0.125 / 0.133;
        assert!((phase_effectiveness(0.5) - expected).abs() < HAND_TOL);
        assert!((phase_effectiveness(0.5) - 0.019_084_877_734).abs() < 1e-11);
        assert!(
            phase_effectiveness(0.3) < 0.0,
            "vagal action reverses before φ = 0.45"
        );
        assert_eq!(phase_effectiveness(0.45), 0.0);
        assert_eq!(phase_effectiveness(0.0), 0.0);
        assert_eq!(phase_effectiveness(1.0), 0.0);
        assert_eq!(phase_effectiveness(1.2), 0.0);
    }

    #[test]
    fn neural_activities_by_hand() {
        // p = 100, dp/dt = -40: ν_b = 0.02·50 + 0.00125·(-40) = 0.95
        let nu_b = baroreceptor(0.02, 0.00125, 50.0, 100.0, -40.0);
        assert!((nu_b - 0.95).abs() < HAND_TOL);
        // ν_s = 0.8 - 0.7·0.95 + 0.1·2/π
        let nu_s = sympathetic(0.8, 0.7, 0.1, nu_b, MEAN_ABS_SIN);
        assert!((nu_s - (0.135 + 0.1 * MEAN_ABS_SIN)).abs() < HAND_TOL);
        assert_eq!(sympathetic(0.8, 0.7, 0.1, 5.0, 1.0), 0.0, "clipped at zero");
        // ν_p = 0 + 0.3·0.95 + 0.1·1
        assert!((parasympathetic(0.0, 0.3, 0.1, nu_b, 1.0) - 0.385).abs() < HAND_TOL);
    }

    #[test]
    fn respiration_is_abs_sine_or_its_mean() {
        assert_eq!(respiration(false, 1.23, 0.2, 0.0), MEAN_ABS_SIN);
        // t = 2.5 s at 0.2 Hz: |sin(π/2)| = 1
        assert!((respiration(true, 2.5, 0.2, 0.0) - 1.0).abs() < HAND_TOL);
        assert!(respiration(true, 5.0, 0.2, 0.0).abs() < 1e-12);
    }

    #[test]
    fn contractility_by_hand() {
        // S' = 25 + 40·0.5 + 10·0.8 = 53; S = 53 + 17·53^2.5/(53^2.5 + 70^2.5)
        let sp = 53.0_f64;
        let expected = sp + (70.0 - sp) * sp.powf(2.5) / (sp.powf(2.5) + 70.0_f64.powf(2.5));
        let s = contractility_mmhg(25.0, 40.0, 10.0, &Hill::new(70.0, 2.5), 0.5, 0.8);
        assert!((s - expected).abs() < HAND_TOL);
        assert!((s - 58.657_750_315).abs() < 1e-8);
    }

    #[test]
    fn systolic_pulse_peaks_at_d_plus_s_after_tau_sys() {
        let (p, dp) = systolic_pulse(80.0, 60.0, 0.125, 1.0);
        assert!((p - 140.0).abs() < HAND_TOL);
        assert!(dp.abs() < HAND_TOL);
        let (p0, dp0) = systolic_pulse(80.0, 60.0, 0.125, 0.0);
        assert_eq!(p0, 80.0);
        assert!((dp0 - 60.0 / 0.125 * std::f64::consts::E).abs() < 1e-9);
    }
}
