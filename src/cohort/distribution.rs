//! A model parameter's value across a cohort: fixed, or drawn from a uniform, normal or
//! log-normal distribution truncated to the parameter's valid range.
//!
//! Every draw is made from its own PCG64 stream, seeded from the cohort seed, the patient's
//! index and the parameter's name ([`draw_seed`]), so a patient's values depend on nothing
//! else: patient 7 of a cohort of 10 has the values of patient 7 of a cohort of 100, and adding
//! a distributed parameter to the file changes no other parameter's draws. The uniform and
//! normal draws are written out (53-bit uniform, Box-Muller with the pure-Rust `libm`), not
//! taken from a distribution whose algorithm may change between crate versions. Truncation is
//! by rejection; a distribution that puts less than [`MIN_MASS_IN_RANGE`] of its mass in the
//! valid range is refused when the file is read, so a draw never spins.

use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;

/// Smallest accepted probability of the valid range under a distribution.
pub const MIN_MASS_IN_RANGE: f64 = 0.01;
/// Rejections before a draw gives up; with at least [`MIN_MASS_IN_RANGE`] of the mass in range
/// the chance of reaching it is below 10⁻⁴³.
const MAX_REJECTIONS: u32 = 10_000;

/// How one parameter varies across the cohort.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Distribution {
    /// The same value for every patient.
    Fixed(f64),
    /// Uniform on `[low, high]`.
    Uniform {
        /// Lower bound.
        low: f64,
        /// Upper bound.
        high: f64,
    },
    /// Normal with `mean` and standard deviation `sd`, truncated to the valid range.
    Normal {
        /// Mean.
        mean: f64,
        /// Standard deviation (> 0).
        sd: f64,
    },
    /// Log-normal: ln x is normal with mean ln `median` and standard deviation `sigma`,
    /// truncated to the valid range.
    LogNormal {
        /// Median (> 0).
        median: f64,
        /// Standard deviation of ln x (> 0).
        sigma: f64,
    },
}

/// Why a distribution cannot be used for a parameter.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DistributionError {
    /// A number of the distribution is not finite, or a width is not positive.
    #[error("{parameter}: {what} = {value} must be {expected}")]
    BadArgument {
        /// The parameter.
        parameter: String,
        /// Which argument (`sd`, `low`, ...).
        what: &'static str,
        /// Its value.
        value: f64,
        /// What it must be.
        expected: &'static str,
    },
    /// The distribution reaches outside the parameter's valid range (a fixed value or uniform
    /// bound outside it), or puts too little mass inside it to be truncated to it.
    #[error("{parameter}: {distribution} lies outside the valid range {min} ..= {max} ({reason})")]
    OutOfRange {
        /// The parameter.
        parameter: String,
        /// The distribution, as written.
        distribution: String,
        /// The valid range.
        min: f64,
        /// The valid range.
        max: f64,
        /// Which part is outside.
        reason: String,
    },
}

impl std::fmt::Display for Distribution {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            Distribution::Fixed(v) => write!(f, "{v}"),
            Distribution::Uniform { low, high } => write!(f, "uniform({low}, {high})"),
            Distribution::Normal { mean, sd } => write!(f, "normal(mean {mean}, sd {sd})"),
            Distribution::LogNormal { median, sigma } => {
                write!(f, "log_normal(median {median}, sigma {sigma})")
            }
        }
    }
}

/// Φ, the standard normal CDF.
fn normal_cdf(z: f64) -> f64 {
    0.5 * libm::erfc(-z / std::f64::consts::SQRT_2)
}

impl Distribution {
    /// Checks the distribution against `parameter`'s valid range `min ..= max`, without
    /// drawing anything.
    pub fn check(&self, parameter: &str, (min, max): (f64, f64)) -> Result<(), DistributionError> {
        let bad = |what, value, expected| DistributionError::BadArgument {
            parameter: parameter.into(),
            what,
            value,
            expected,
        };
        let outside = |reason: String| DistributionError::OutOfRange {
            parameter: parameter.into(),
            distribution: self.to_string(),
            min,
            max,
            reason,
        };
        let in_range = |v: f64| v >= min && v <= max;
        match *self {
            Distribution::Fixed(v) if !v.is_finite() => Err(bad("value", v, "finite")),
            Distribution::Fixed(v) if !in_range(v) => Err(outside(format!("the value {v}"))),
            Distribution::Fixed(_) => Ok(()),
            Distribution::Uniform { low, high } => {
                for (what, v) in [("low", low), ("high", high)] {
                    if !v.is_finite() {
                        return Err(bad(what, v, "finite"));
                    }
                    if !in_range(v) {
                        return Err(outside(format!("{what} = {v}")));
                    }
                }
                if low > high {
                    return Err(bad("low", low, "at most high"));
                }
                Ok(())
            }
            Distribution::Normal { mean, sd } => {
                if !mean.is_finite() {
                    return Err(bad("mean", mean, "finite"));
                }
                if !(sd.is_finite() && sd > 0.0) {
                    return Err(bad("sd", sd, "finite and > 0"));
                }
                let mass = normal_cdf((max - mean) / sd) - normal_cdf((min - mean) / sd);
                self.enough_mass(mass, outside)
            }
            Distribution::LogNormal { median, sigma } => {
                if !(median.is_finite() && median > 0.0) {
                    return Err(bad("median", median, "finite and > 0"));
                }
                if !(sigma.is_finite() && sigma > 0.0) {
                    return Err(bad("sigma", sigma, "finite and > 0"));
                }
                let z = |x: f64| {
                    if x <= 0.0 {
                        f64::NEG_INFINITY
                    } else {
                        (libm::log(x) - libm::log(median)) / sigma
                    }
                };
                let mass = normal_cdf(z(max)) - normal_cdf(z(min));
                self.enough_mass(mass, outside)
            }
        }
    }

    fn enough_mass(
        &self,
        mass: f64,
        outside: impl FnOnce(String) -> DistributionError,
    ) -> Result<(), DistributionError> {
        if mass >= MIN_MASS_IN_RANGE {
            Ok(())
        } else {
            Err(outside(format!(
                "{:.2e} of its probability is inside; at least {MIN_MASS_IN_RANGE} is needed to \
                 truncate it there",
                mass.max(0.0)
            )))
        }
    }

    /// One value for the patient whose stream is `rng`, inside `min ..= max` (the range
    /// [`Distribution::check`] accepted). `None` only if [`MAX_REJECTIONS`] draws in a row fell
    /// outside, which a checked distribution does not do.
    pub fn draw(&self, rng: &mut Pcg64, (min, max): (f64, f64)) -> Option<f64> {
        let unit = |rng: &mut Pcg64| (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64);
        // Box-Muller: u1 in (0, 1] so the logarithm is finite.
        let standard_normal = |rng: &mut Pcg64| {
            let u1 = 1.0 - unit(rng);
            let u2 = unit(rng);
            libm::sqrt(-2.0 * libm::log(u1)) * libm::cos(2.0 * std::f64::consts::PI * u2)
        };
        match *self {
            Distribution::Fixed(v) => Some(v),
            Distribution::Uniform { low, high } => Some(low + (high - low) * unit(rng)),
            Distribution::Normal { mean, sd } => (0..MAX_REJECTIONS)
                .map(|_| mean + sd * standard_normal(rng))
                .find(|v| *v >= min && *v <= max),
            Distribution::LogNormal { median, sigma } => (0..MAX_REJECTIONS)
                .map(|_| median * libm::exp(sigma * standard_normal(rng)))
                .find(|v| *v >= min && *v <= max),
        }
    }
}

/// splitmix64's finaliser: a bijection of u64 that scatters nearby inputs.
pub fn mix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// FNV-1a of a name: stable across runs, platforms and Rust versions (unlike `std`'s hasher).
fn name_hash(name: &str) -> u64 {
    name.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// The model seed of patient `index` of a cohort seeded `cohort_seed`.
pub fn patient_seed(cohort_seed: u64, index: u32) -> u64 {
    mix64(mix64(cohort_seed) ^ u64::from(index))
}

/// The seed of the stream `parameter` of patient `index` is drawn from.
pub fn draw_seed(cohort_seed: u64, index: u32, parameter: &str) -> u64 {
    mix64(patient_seed(cohort_seed, index) ^ mix64(name_hash(parameter)))
}

/// The stream for one draw.
pub fn draw_rng(cohort_seed: u64, index: u32, parameter: &str) -> Pcg64 {
    Pcg64::seed_from_u64(draw_seed(cohort_seed, index, parameter))
}

#[cfg(test)]
mod tests {
    use super::*;

    const RANGE: (f64, f64) = (0.0, 30.0);

    #[test]
    fn draws_stay_in_the_range_and_follow_their_distribution() {
        let normal = Distribution::Normal { mean: 1.0, sd: 0.5 };
        normal.check("theta_cna_s", RANGE).unwrap();
        let values: Vec<f64> = (0..20_000)
            .map(|i| {
                normal
                    .draw(&mut draw_rng(1, i, "theta_cna_s"), RANGE)
                    .unwrap()
            })
            .collect();
        assert!(values.iter().all(|v| (0.0..=30.0).contains(v)));
        // A normal truncated at 2 sd below its mean: mean 1 + 0.5·φ(2)/Φ(2) ≈ 1.0276.
        let mean = values.iter().sum::<f64>() / values.len() as f64;
        assert!((mean - 1.0276).abs() < 0.01, "mean {mean}");
        let uniform = Distribution::Uniform {
            low: 2.0,
            high: 3.0,
        };
        for i in 0..1000 {
            let v = uniform.draw(&mut draw_rng(9, i, "x"), RANGE).unwrap();
            assert!((2.0..=3.0).contains(&v));
        }
        let log_normal = Distribution::LogNormal {
            median: 1.2,
            sigma: 0.2,
        };
        let mut below = 0;
        for i in 0..10_000 {
            if log_normal
                .draw(&mut draw_rng(3, i, "k_vna"), RANGE)
                .unwrap()
                < 1.2
            {
                below += 1;
            }
        }
        assert!(
            (4800..=5200).contains(&below),
            "{below} of 10000 below the median"
        );
    }

    #[test]
    fn a_patients_draw_depends_only_on_the_cohort_seed_its_index_and_the_name() {
        let d = Distribution::Uniform {
            low: 1.0,
            high: 2.0,
        };
        let once = d.draw(&mut draw_rng(42, 7, "theta_cna_s"), RANGE);
        let again = d.draw(&mut draw_rng(42, 7, "theta_cna_s"), RANGE);
        assert_eq!(once.map(f64::to_bits), again.map(f64::to_bits));
        assert_ne!(once, d.draw(&mut draw_rng(42, 8, "theta_cna_s"), RANGE));
        assert_ne!(once, d.draw(&mut draw_rng(42, 7, "theta_vna_s"), RANGE));
        assert_ne!(patient_seed(42, 7), patient_seed(43, 7));
    }

    #[test]
    fn distributions_outside_the_range_are_refused_with_the_parameter() {
        let e = Distribution::Uniform {
            low: -1.0,
            high: 2.0,
        }
        .check("theta_cna_s", RANGE)
        .unwrap_err();
        assert!(
            e.to_string()
                .starts_with("theta_cna_s: uniform(-1, 2) lies outside"),
            "{e}"
        );
        let e = Distribution::Normal {
            mean: -10.0,
            sd: 1.0,
        }
        .check("theta_cna_s", RANGE)
        .unwrap_err();
        assert!(matches!(e, DistributionError::OutOfRange { .. }), "{e}");
        let e = Distribution::Normal { mean: 1.0, sd: 0.0 }
            .check("theta_cna_s", RANGE)
            .unwrap_err();
        assert!(
            matches!(e, DistributionError::BadArgument { what: "sd", .. }),
            "{e}"
        );
        assert!(Distribution::Fixed(31.0)
            .check("theta_cna_s", RANGE)
            .is_err());
        assert!(Distribution::Fixed(f64::NAN)
            .check("theta_cna_s", RANGE)
            .is_err());
        // Mostly outside but with enough mass inside: accepted, and truncated.
        let edge = Distribution::Normal {
            mean: -0.5,
            sd: 1.0,
        };
        edge.check("theta_cna_s", RANGE).unwrap();
        assert!(
            edge.draw(&mut draw_rng(1, 0, "theta_cna_s"), RANGE)
                .unwrap()
                >= 0.0
        );
    }
}
