//! How the metrics are computed: resampling, detrending, the PSD estimator and its segmenting,
//! the band edges, the DFA scales and the sample-entropy parameters.
//!
//! Two presets. [`Method::neurokit2`] (the default) is what NeuroKit2 0.3.0's `hrv_time`,
//! `hrv_frequency` and `hrv_nonlinear` do, read from its source, given `{"RRI": ms,
//! "RRI_Time": s}`: quadratic-spline resampling at 100 Hz (not 4 Hz), no detrending, Welch with
//! one Hann segment of half the series, 50 % overlap and twice that many FFT points, frequencies
//! below 4 / duration dropped. [`Method::task_force`] is the Task Force (1996) / Kubios practice:
//! 4 Hz cubic spline, smoothness-priors detrending (λ = 500), Welch with 256-s Hann segments and
//! 50 % overlap. docs/HRV.md, "Methods", says where they differ and by how much.

use std::fmt;

/// A frequency band [lo, hi) [Hz].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Band {
    /// Lower edge, included [Hz].
    pub lo_hz: f64,
    /// Upper edge, excluded [Hz].
    pub hi_hz: f64,
}

/// How the RR series is turned into an evenly sampled signal before the PSD.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Interpolation {
    /// Quadratic B-spline through the beats (SciPy `interp1d(kind="quadratic")`, NeuroKit2's default).
    Quadratic,
    /// Cubic B-spline with not-a-knot ends (SciPy `CubicSpline`, Kubios).
    Cubic,
}

impl Interpolation {
    /// The spline degree.
    pub fn degree(self) -> usize {
        match self {
            Interpolation::Quadratic => 2,
            Interpolation::Cubic => 3,
        }
    }
}

/// What slow trend is removed from the resampled series before the PSD (the mean always is).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Detrending {
    /// Mean removal only (NeuroKit2: `signal_psd` subtracts the mean, nothing else).
    None,
    /// Tarvainen et al. (2002) smoothness priors with regularisation `lambda` (Kubios: 500),
    /// applied to the resampled series.
    SmoothnessPriors {
        /// Regularisation parameter λ (dimensionless).
        lambda: f64,
    },
}

/// How long each Welch segment is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Segmenting {
    /// NeuroKit2's rule: `min_frequency = 2·fs / (N/2)`, `nperseg = int(2 / min_frequency · fs)`,
    /// capped at `N/2`: one segment of half the series, so a 300-s window gives three
    /// half-overlapping 150-s segments.
    NeuroKit2,
    /// Segments of a fixed duration [s], or the whole series when it is shorter.
    Fixed {
        /// Segment length [s].
        segment_s: f64,
    },
}

/// The lowest frequency kept in the PSD.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PsdFloor {
    /// NeuroKit2: frequencies below `2·fs / (N/2)` (= 4 / duration) are dropped before the bands.
    NeuroKit2,
    /// Keep every frequency from 0 Hz.
    Zero,
}

/// Welch's averaged periodogram.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Welch {
    /// Segment length.
    pub segmenting: Segmenting,
    /// Overlap of consecutive segments, fraction of a segment (0.5: `noverlap = nperseg // 2`).
    pub overlap: f64,
    /// FFT points per segment, as a multiple of the segment length (NeuroKit2: 2, zero-padded).
    pub nfft_factor: usize,
    /// Lowest frequency kept.
    pub floor: PsdFloor,
}

/// The Task Force bands.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bands {
    /// Very low frequency (NeuroKit2: 0.0033-0.04 Hz, its ULF below; Kubios: 0-0.04 Hz).
    pub vlf: Band,
    /// Low frequency, 0.04-0.15 Hz.
    pub lf: Band,
    /// High frequency, 0.15-0.4 Hz.
    pub hf: Band,
}

/// Shortest window [s] a band's power is reported for (Task Force 1996: the recording should
/// last about ten cycles of the band's slowest component; "about 1 min for HF, 2 min for LF").
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BandMinima {
    /// VLF [s].
    pub vlf_s: f64,
    /// LF [s].
    pub lf_s: f64,
    /// HF [s].
    pub hf_s: f64,
}

/// The range of box sizes [beats] one DFA exponent is fitted over.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scales {
    /// Every integer box size `min..=max`.
    Range {
        /// Smallest box [beats].
        min: usize,
        /// Largest box [beats].
        max: usize,
    },
    /// NeuroKit2's α2: `min..=floor((N + 1) / 10)`, computed only when that top is ≥ `min + 1`.
    UpToTenth {
        /// Smallest box [beats].
        min: usize,
    },
}

/// Detrended fluctuation analysis (Peng et al. 1995), first-order detrending.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dfa {
    /// Short-term exponent α1.
    pub alpha1: Scales,
    /// Long-term exponent α2.
    pub alpha2: Scales,
    /// Boxes overlap by half a box (NeuroKit2: starts `0, s/2, s, …` while `< N − s`) instead
    /// of tiling the series.
    pub overlap: bool,
    /// Fewest beats for α1 at all (NeuroKit2: 12).
    pub min_beats: usize,
}

/// Sample entropy (Richman & Moorman 2000).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SampleEntropy {
    /// Embedding dimension m.
    pub dimension: usize,
    /// Tolerance r as a multiple of the RR standard deviation (n − 1).
    pub tolerance_sd: f64,
}

/// What pNN50 / pNN20 are a percentage of.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PnnDenominator {
    /// The successive differences (Task Force).
    Differences,
    /// The differences plus one, i.e. the intervals (NeuroKit2's `len(diff_rri) + 1`).
    DifferencesPlusOne,
}

/// How the metrics are computed.
#[derive(Debug, Clone, PartialEq)]
pub struct Method {
    /// The preset's name (`neurokit2`, `task_force`).
    pub name: &'static str,
    /// Spline kind for resampling.
    pub interpolation: Interpolation,
    /// Resampling rate [Hz].
    pub interpolation_rate_hz: f64,
    /// Trend removal.
    pub detrending: Detrending,
    /// PSD estimator.
    pub welch: Welch,
    /// Band edges.
    pub bands: Bands,
    /// Shortest windows the band powers are reported for.
    pub band_minima: BandMinima,
    /// DFA exponents.
    pub dfa: Dfa,
    /// Sample entropy.
    pub sample_entropy: SampleEntropy,
    /// pNNx denominator.
    pub pnn_denominator: PnnDenominator,
    /// Two beats are successive when their onset times differ from the later RR by at most this
    /// [ms] (NeuroKit2's `_intervals_successive`, 10 ms); other differences (across a removed
    /// beat) are left out of RMSSD, SDSD, pNNx and Poincaré.
    pub successive_tolerance_ms: f64,
}

/// A method name that is not a preset.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum MethodError {
    /// `name` is not one of [`Method::NAMES`].
    #[error("unknown HRV method `{name}` (known: neurokit2, task_force)")]
    Unknown {
        /// What was asked for.
        name: String,
    },
}

/// The Task Force LF and HF bands (both presets).
const LF: Band = Band {
    lo_hz: 0.04,
    hi_hz: 0.15,
};
const HF: Band = Band {
    lo_hz: 0.15,
    hi_hz: 0.4,
};
/// Task Force 1996: about 1 min for HF, 2 min for LF; VLF is given the LF minimum (a 0.04-Hz
/// cycle is 25 s; the Task Force advises against VLF from short recordings at all).
const TASK_FORCE_MINIMA: BandMinima = BandMinima {
    vlf_s: 120.0,
    lf_s: 120.0,
    hf_s: 60.0,
};

impl Default for Method {
    fn default() -> Self {
        Method::neurokit2()
    }
}

impl Method {
    /// The preset names [`Method::from_name`] accepts.
    pub const NAMES: [&'static str; 2] = ["neurokit2", "task_force"];

    /// NeuroKit2 0.3.0's defaults, as its source does them (see the module doc). Powers are
    /// reported in ms² (`normalize=False`); NeuroKit2's own default divides the PSD by its
    /// maximum, which leaves ratios unchanged but makes its `HRV_LF` etc. dimensionless.
    pub fn neurokit2() -> Method {
        Method {
            name: "neurokit2",
            interpolation: Interpolation::Quadratic,
            interpolation_rate_hz: 100.0,
            detrending: Detrending::None,
            welch: Welch {
                segmenting: Segmenting::NeuroKit2,
                overlap: 0.5,
                nfft_factor: 2,
                floor: PsdFloor::NeuroKit2,
            },
            bands: Bands {
                vlf: Band {
                    lo_hz: 0.0033,
                    hi_hz: 0.04,
                },
                lf: LF,
                hf: HF,
            },
            band_minima: TASK_FORCE_MINIMA,
            dfa: Dfa {
                alpha1: Scales::Range { min: 4, max: 11 },
                alpha2: Scales::UpToTenth { min: 12 },
                overlap: true,
                min_beats: 12,
            },
            sample_entropy: SampleEntropy {
                dimension: 2,
                tolerance_sd: 0.2,
            },
            pnn_denominator: PnnDenominator::DifferencesPlusOne,
            successive_tolerance_ms: 10.0,
        }
    }

    /// Task Force (1996) / Kubios practice: 4 Hz cubic spline, smoothness priors λ = 500,
    /// Welch with 256-s Hann segments overlapping 50 %, VLF from 0 Hz, DFA α1 over 4-16 and α2
    /// over 16-64 beats in tiling boxes, pNNx over the differences.
    pub fn task_force() -> Method {
        Method {
            name: "task_force",
            interpolation: Interpolation::Cubic,
            interpolation_rate_hz: 4.0,
            detrending: Detrending::SmoothnessPriors { lambda: 500.0 },
            welch: Welch {
                segmenting: Segmenting::Fixed { segment_s: 256.0 },
                overlap: 0.5,
                nfft_factor: 1,
                floor: PsdFloor::Zero,
            },
            bands: Bands {
                vlf: Band {
                    lo_hz: 0.0,
                    hi_hz: 0.04,
                },
                lf: LF,
                hf: HF,
            },
            band_minima: TASK_FORCE_MINIMA,
            dfa: Dfa {
                alpha1: Scales::Range { min: 4, max: 16 },
                alpha2: Scales::Range { min: 16, max: 64 },
                overlap: false,
                min_beats: 32,
            },
            sample_entropy: SampleEntropy {
                dimension: 2,
                tolerance_sd: 0.2,
            },
            pnn_denominator: PnnDenominator::Differences,
            successive_tolerance_ms: 10.0,
        }
    }

    /// The preset called `name` (`neurokit2`, `task_force`).
    pub fn from_name(name: &str) -> Result<Method, MethodError> {
        match name {
            "neurokit2" => Ok(Method::neurokit2()),
            "task_force" => Ok(Method::task_force()),
            other => Err(MethodError::Unknown { name: other.into() }),
        }
    }

    /// One line a reader of the numbers needs: interpolation kind and rate, detrending, PSD
    /// estimator with its segmenting, window and overlap.
    pub fn summary(&self) -> String {
        let kind = match self.interpolation {
            Interpolation::Quadratic => "quadratic",
            Interpolation::Cubic => "cubic",
        };
        let detrend = match self.detrending {
            Detrending::None => "no detrending (mean removed)".to_string(),
            Detrending::SmoothnessPriors { lambda } => format!("smoothness priors lambda={lambda}"),
        };
        let segment = match self.welch.segmenting {
            Segmenting::NeuroKit2 => "segment N/2".to_string(),
            Segmenting::Fixed { segment_s } => format!("segment {segment_s} s"),
        };
        format!(
            "{}: {kind} spline {} Hz, {detrend}, Welch Hann {segment} overlap {}% nfft {}x segment",
            self.name,
            self.interpolation_rate_hz,
            self.welch.overlap * 100.0,
            self.welch.nfft_factor
        )
    }
}

impl fmt::Display for Method {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.summary())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn both_presets_are_found_by_name_and_others_are_refused() {
        for name in Method::NAMES {
            assert_eq!(Method::from_name(name).unwrap().name, name);
        }
        assert_eq!(Method::default(), Method::neurokit2());
        let err = Method::from_name("kubios").unwrap_err();
        assert_eq!(
            err,
            MethodError::Unknown {
                name: "kubios".into()
            }
        );
        assert!(err.to_string().contains("neurokit2, task_force"));
    }

    #[test]
    fn the_summary_names_rate_kind_detrending_and_segmenting() {
        let nk = Method::neurokit2().summary();
        assert!(nk.contains("quadratic spline 100 Hz"), "{nk}");
        assert!(nk.contains("no detrending"), "{nk}");
        assert!(nk.contains("segment N/2 overlap 50%"), "{nk}");
        let tf = Method::task_force().summary();
        assert!(tf.contains("cubic spline 4 Hz"), "{tf}");
        assert!(tf.contains("lambda=500"), "{tf}");
        assert!(tf.contains("segment 256 s"), "{tf}");
        assert!(!tf.contains('\n') && !nk.contains('\n'));
    }
}
