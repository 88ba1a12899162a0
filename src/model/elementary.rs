//! Portable, fast `ln` and `exp` for the model's hot path.
//!
//! Why not `f64::powf`/`exp`: those call the platform's C library, whose results (to the last
//! bit) can depend on the library version and on CPU dispatch (glibc picks FMA variants at run
//! time), and "same seed, same output on every machine" is a promise of this crate. The pure-Rust
//! `libm` crate is portable but its `pow` costs more than the rest of a step. These two functions
//! use only IEEE-754 basic operations (+ - × ÷, no fused multiply-add: Rust never contracts), so
//! they round identically everywhere, and are accurate to a few ulp on the model's arguments
//! (tested against `std` below).
//!
//! `ln`: `x = m·2^e` with `m ∈ [√½, √2)`, `ln m = 2 atanh(s)`, `s = (m-1)/(m+1)`, `|s| ≤ 0.1716`,
//! series to s²¹ (truncation < 2·10⁻¹⁹). `exp`: `y = k ln 2 + r`, `|r| ≤ ln2/2`, Taylor to r¹³
//! (truncation < 5·10⁻¹⁸), scaled by 2^k through the exponent bits. `ln 2` is split in a high part
//! exact in 32 bits and a low remainder (Cody-Waite) so `k ln 2` adds no rounding error.

/// High part of ln 2 (the 32 leading bits; `k · LN2_HI` is exact for |k| < 2²⁰).
const LN2_HI: f64 = f64::from_bits(0x3fe6_2e42_fee0_0000); // 6.93147180369123816490e-01
/// ln 2 - LN2_HI.
const LN2_LO: f64 = f64::from_bits(0x3dea_39ef_3579_3c76); // 1.90821492927058770002e-10
const INV_LN2: f64 = std::f64::consts::LOG2_E;
const SQRT2: f64 = std::f64::consts::SQRT_2;

/// Natural logarithm of a positive, finite `x`. Returns NaN for x ≤ 0 or NaN, +∞ for +∞.
#[inline]
pub const fn ln(x: f64) -> f64 {
    if x.is_nan() || x <= 0.0 || x == f64::INFINITY {
        return if x == f64::INFINITY { x } else { f64::NAN };
    }
    let (mut x, mut e) = (x, 0i64);
    if x < f64::MIN_POSITIVE {
        x *= 18_014_398_509_481_984.0; // 2^54: bring subnormals into the normal range
        e -= 54;
    }
    let bits = x.to_bits();
    e += ((bits >> 52) & 0x7ff) as i64 - 1023;
    let mut m = f64::from_bits((bits & 0x000f_ffff_ffff_ffff) | 0x3ff0_0000_0000_0000);
    if m > SQRT2 {
        m *= 0.5;
        e += 1;
    }
    let s = (m - 1.0) / (m + 1.0);
    let s2 = s * s;
    // atanh(s)/s = Σ s^(2j)/(2j+1), j = 0..=10
    let mut series = 1.0 / 21.0;
    let mut denom = 19.0;
    while denom > 2.0 {
        series = series * s2 + 1.0 / denom;
        denom -= 2.0;
    }
    let series = series * s2; // Σ_{j≥1}; the j = 0 term is added last, below, for accuracy
    let ln_m = 2.0 * s + 2.0 * s * series;
    let ef = e as f64;
    ef * LN2_HI + (ln_m + ef * LN2_LO)
}

/// `eʸ` for finite `y`; 0 below about -708 (underflow), +∞ above about 709.
#[inline]
pub const fn exp(y: f64) -> f64 {
    if y.is_nan() {
        return y;
    }
    if y > 709.78 {
        return f64::INFINITY;
    }
    if y < -708.39 {
        return 0.0;
    }
    let kf = {
        let t = y * INV_LN2;
        (if t >= 0.0 { t + 0.5 } else { t - 0.5 }) as i64 as f64
    };
    let r = (y - kf * LN2_HI) - kf * LN2_LO;
    // Taylor series of e^r to r^13, Horner form
    let mut p = INV_FACTORIAL[13];
    let mut i = 12;
    while i > 0 {
        p = p * r + INV_FACTORIAL[i];
        i -= 1;
    }
    let er = p * r + 1.0;
    // 2^k, split in two factors so that k down to -1074 stays representable
    let k = kf as i64;
    let (k1, k2) = (k / 2, k - k / 2);
    er * f64::from_bits(((k1 + 1023) as u64) << 52) * f64::from_bits(((k2 + 1023) as u64) << 52)
}

/// `1/k!` for k = 0..=13 (every k! here is exact in f64, so each entry is one rounding).
const INV_FACTORIAL: [f64; 14] = {
    let mut table = [1.0; 14];
    let mut fact = 1.0;
    let mut k = 1;
    while k < 14 {
        fact *= k as f64;
        table[k] = 1.0 / fact;
        k += 1;
    }
    table
};

/// `x^y = exp(y ln x)` for positive `x`.
#[inline]
pub fn pow(x: f64, y: f64) -> f64 {
    exp(y * ln(x))
}

/// Mantissa bits that index the [`phase_power`] tables.
const TABLE_BITS: u32 = 7;
const TABLE_SIZE: usize = 1 << TABLE_BITS;
/// The exponent of the phase-effectiveness curve F(φ) (eq. 8).
pub const PHASE_EXPONENT: f64 = 1.3;
/// Binary exponents down to this one take the table path in [`phase_power`] (φ ≥ 2⁻⁶⁴).
const MIN_TABLE_EXPONENT: i64 = -64;

/// For each table cell j (mantissas in [1 + j/128, 1 + (j+1)/128)): `inv_c` ≈ 1/c at the
/// cell's midpoint c, rounded to f64, and `inv_c^(-1.3)` to full precision.
const PHASE_CELLS: [(f64, f64); TABLE_SIZE] = {
    let mut cells = [(0.0, 0.0); TABLE_SIZE];
    let mut j = 0;
    while j < TABLE_SIZE {
        let c = 1.0 + (j as f64 + 0.5) / TABLE_SIZE as f64;
        let inv_c = 1.0 / c;
        cells[j] = (inv_c, exp(-PHASE_EXPONENT * ln(inv_c)));
        j += 1;
    }
    cells
};

/// `2^(1.3·e)` for e = 0, -1, ..., -64.
const PHASE_SCALES: [f64; 65] = {
    let mut scales = [0.0; 65];
    let mut i = 0;
    while i < 65 {
        scales[i] = exp(-PHASE_EXPONENT * (i as f64) * std::f64::consts::LN_2);
        i += 1;
    }
    scales
};

/// Binomial coefficients C(1.3, k) for k = 1..=6: `(1+t)^1.3 = 1 + Σ C(1.3,k) tᵏ`.
const PHASE_BINOMIAL: [f64; 7] = {
    let mut b = [1.0; 7];
    let mut k = 1;
    while k < 7 {
        b[k] = b[k - 1] * (PHASE_EXPONENT - (k - 1) as f64) / k as f64;
        k += 1;
    }
    b
};

/// `φ^1.3` for the phase-effectiveness curve, the one transcendental call in every RK4 stage,
/// made cheap and still portable: with `φ = m·2^e`, `m = (1+t)/inv_c` for the table cell of m,
///
/// `φ^1.3 = 2^(1.3e) · inv_c^(-1.3) · (1+t)^1.3`,  `|t| < 2⁻⁸`,
///
/// two table reads and a degree-6 binomial series (truncation < 10⁻¹⁷) evaluated in Estrin form
/// so its dependency chain is short. Tables are computed at compile time by [`exp`]/[`ln`].
/// Arguments ≤ 0 give 0 (F vanishes there); φ < 2⁻⁶⁴ falls back to [`pow`].
#[inline(always)]
pub fn phase_power(phi: f64) -> f64 {
    if phi <= 0.0 {
        return 0.0;
    }
    let bits = phi.to_bits();
    let e = ((bits >> 52) & 0x7ff) as i64 - 1023;
    if !(MIN_TABLE_EXPONENT..=1023).contains(&e) {
        return phase_power_slow(phi);
    }
    let m = f64::from_bits((bits & 0x000f_ffff_ffff_ffff) | 0x3ff0_0000_0000_0000);
    let j = ((bits >> (52 - TABLE_BITS)) as usize) & (TABLE_SIZE - 1);
    let (inv_c, cell) = PHASE_CELLS[j];
    let t = m * inv_c - 1.0;
    let b = &PHASE_BINOMIAL;
    let t2 = t * t;
    let t4 = t2 * t2;
    let series = t * (b[1] + b[2] * t) + t2 * t * (b[3] + b[4] * t) + t4 * t * (b[5] + b[6] * t);
    let scale = if e <= 0 {
        PHASE_SCALES[(-e) as usize]
    } else {
        exp(PHASE_EXPONENT * e as f64 * std::f64::consts::LN_2)
    };
    scale * cell * (1.0 + series)
}

/// The rare path of [`phase_power`], kept out of line so the hot loop stays small.
#[cold]
#[inline(never)]
fn phase_power_slow(phi: f64) -> f64 {
    pow(phi, PHASE_EXPONENT)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Accepted relative error against the platform's correctly-rounded-in-practice libm.
    const REL_TOL: f64 = 4e-15;

    fn rel(a: f64, b: f64) -> f64 {
        ((a - b) / b).abs()
    }

    #[test]
    fn ln_agrees_with_std_over_many_magnitudes() {
        let mut x = 1e-300;
        while x < 1e300 {
            for f in [1.0, 1.2345, 1.4141, 1.5, 1.999] {
                let v = x * f;
                let err = (ln(v) - v.ln()).abs() / v.ln().abs().max(1.0);
                assert!(err < REL_TOL, "ln({v}) off by {err}");
            }
            x *= 7.3;
        }
        assert_eq!(ln(1.0), 0.0);
        assert!(ln(0.0).is_nan() && ln(-1.0).is_nan());
        assert!(rel(ln(5e-320), (5e-320f64).ln()) < REL_TOL, "subnormal");
    }

    #[test]
    fn exp_agrees_with_std_over_its_range() {
        let mut y = -700.0;
        while y < 700.0 {
            assert!(rel(exp(y), y.exp()) < REL_TOL, "exp({y})");
            y += 0.3719;
        }
        for y in [-1e-9, 0.0, 1e-9, 0.5, -0.5, 1.0] {
            assert!(rel(exp(y), y.exp()) < REL_TOL, "exp({y})");
        }
        assert_eq!(exp(0.0), 1.0);
        assert_eq!(exp(-800.0), 0.0);
    }

    #[test]
    fn phase_power_agrees_with_std_on_the_unit_interval_and_beyond() {
        for i in 1..=200_000 {
            let phi = i as f64 / 100_000.0;
            assert!(rel(phase_power(phi), phi.powf(1.3)) < REL_TOL, "φ = {phi}");
        }
        for phi in [1e-3, 1e-9, 1e-19, 3.0, 1e10] {
            assert!(rel(phase_power(phi), phi.powf(1.3)) < REL_TOL, "φ = {phi}");
        }
        // below 2⁻⁶⁴ the fallback exp(1.3 ln φ) loses |1.3 ln φ| ulp to the argument's rounding
        assert!(rel(phase_power(1e-30), 1e-30f64.powf(1.3)) < 100.0 * f64::EPSILON);
        assert_eq!(phase_power(0.0), 0.0);
        assert_eq!(phase_power(-0.5), 0.0);
    }

    #[test]
    fn pow_of_the_phase_exponent_agrees_with_std_on_the_unit_interval() {
        for i in 1..=100_000 {
            let phi = i as f64 / 100_000.0;
            assert!(rel(pow(phi, 1.3), phi.powf(1.3)) < REL_TOL, "φ = {phi}");
        }
        assert!(rel(pow(1e-6, 1.3), 1e-6f64.powf(1.3)) < REL_TOL);
    }
}
