//! The allowed range of every numeric flag, checked when the command line is parsed.
//!
//! Each range is a constant here, built from the library's own limit where there is one
//! (`batch::run::MAX_DURATION_S`, `batch::sweep::MAX_VALUES`, ...), and used twice: as the
//! flag's clap value parser (a value outside it stops with clap's usage error, exit status 2,
//! naming the flag, the value and the range) and in the flag's `--help` text
//! ([`FloatRange::help`], [`IntRange::help`]), so that what `--help` states is what is
//! enforced. Why each bound is where it is: docs/LIMITS.md.

use std::fmt;
use std::marker::PhantomData;

use sh_cardio::batch::{bench, histogram, reproduce, run, sweep};
use sh_cardio::config::node::{
    MAX_PUBLISH_RATE_HZ, MAX_SPIN_WAIT_US, MIN_PUBLISH_RATE_HZ, TIME_SCALE_RANGE,
};
use sh_cardio::model::params::MAX_DELAY_S;
use sh_cardio::replay::RATE_RANGE;
use sh_cardio::ros::hrv_node::settings::{UPDATE_PERIOD_RANGE_S, WINDOW_RANGE_S};

/// Simulated time of one batch run, s.
pub const RUN_DURATION_S: FloatRange =
    FloatRange::closed(run::MIN_DURATION_S, run::MAX_DURATION_S, "s");
/// Discarded start of a batch run, s (also below the run's duration: checked with it).
pub const TRANSIENT_S: FloatRange = FloatRange::closed(0.0, run::MAX_DURATION_S, "s");
/// Rate of `simulate --samples`, Hz (also at most one sample per step: checked with the model).
pub const SAMPLE_RATE_HZ: FloatRange =
    FloatRange::closed(run::MIN_SAMPLE_RATE_HZ, run::MAX_SAMPLE_RATE_HZ, "Hz");
/// The ECG's sample rate, Hz (the synthesiser's own range).
pub const ECG_RATE_HZ: FloatRange = FloatRange::closed(
    sh_cardio::ecg::config::SAMPLE_RATE_RANGE_HZ.0,
    sh_cardio::ecg::config::SAMPLE_RATE_RANGE_HZ.1,
    "Hz",
);
/// An ECG noise amplitude (white, wander, mains), mV.
pub const ECG_MV: FloatRange = FloatRange::closed(
    sh_cardio::ecg::config::AMPLITUDE_RANGE_MV.0,
    sh_cardio::ecg::config::AMPLITUDE_RANGE_MV.1,
    "mV",
);
/// The mains frequency, Hz (50 or 60: checked by the synthesiser).
pub const MAINS_HZ: FloatRange = FloatRange::closed(50.0, 60.0, "Hz");
/// The arterial pressure's rate in a WFDB record, Hz (also a whole divisor of the ECG rate:
/// checked when the record is opened).
pub const WFDB_ABP_RATE_HZ: FloatRange = FloatRange::closed(1.0, 1000.0, "Hz");
/// A mean delay θ or a noise half-width ξ̂, s (ξ̂ also at most its θ: checked by the model).
pub const DELAY_S: FloatRange = FloatRange::closed(0.0, MAX_DELAY_S, "s");
/// Either end of a swept range, in the swept parameter's unit.
pub const SWEEP_END: FloatRange =
    FloatRange::closed(-sweep::MAX_ABS_VALUE, sweep::MAX_ABS_VALUE, "");
/// The increment of a sweep, in the swept parameter's unit (the number of values is bounded
/// too: checked with the range).
pub const SWEEP_STEP: FloatRange = FloatRange::above(0.0, 2.0 * sweep::MAX_ABS_VALUE, "");
/// θ_cNa increment of `reproduce` and `bench` (their sweeps run over 0 ..= 4 s).
pub const THETA_SWEEP_STEP_S: FloatRange = FloatRange::above(0.0, 4.0, "s");
/// Simulated time of each `reproduce` run (it keeps their beats for the figures), s.
pub const REPRODUCE_DURATION_S: FloatRange =
    FloatRange::closed(run::MIN_DURATION_S, reproduce::MAX_RUN_DURATION_S, "s");
/// Discarded start of each `reproduce` run, s.
pub const REPRODUCE_TRANSIENT_S: FloatRange =
    FloatRange::closed(0.0, reproduce::MAX_RUN_DURATION_S, "s");
/// Simulated time per `bench` case, s.
pub const BENCH_DURATION_S: FloatRange =
    FloatRange::closed(run::MIN_DURATION_S, bench::MAX_DURATION_S, "s");
/// Worker threads of a sweep.
pub const THREADS: IntRange<usize> = IntRange::new(1, sweep::MAX_THREADS as u64, "");
/// A delay-noise seed (any u64).
pub const SEED: IntRange<u64> = IntRange::new(0, u64::MAX, "");
/// Bins per histogram.
pub const BINS: IntRange<usize> = IntRange::new(1, histogram::MAX_BINS as u64, "");
/// Panels per row of a histogram figure.
pub const COLUMNS: IntRange<usize> = IntRange::new(1, 64, "");
/// Wall time of `bench`'s wake-up measurement, s (0: skipped).
pub const WAKEUP_S: FloatRange = FloatRange::closed(0.0, 3600.0, "s");
/// Tick rate of `bench`'s wake-up measurement, Hz (the node's publish rate).
pub const WAKEUP_RATE_HZ: FloatRange =
    FloatRange::closed(MIN_PUBLISH_RATE_HZ, MAX_PUBLISH_RATE_HZ, "Hz");
/// Busy-wait before each deadline, µs (the node's spin_wait_us).
pub const SPIN_WAIT_US: IntRange<u32> = IntRange::new(0, MAX_SPIN_WAIT_US as u64, "µs");
/// Offline HRV window length, s: the live node's `window_s` range.
pub const HRV_WINDOW_S: FloatRange = FloatRange::closed(WINDOW_RANGE_S.0, WINDOW_RANGE_S.1, "s");
/// Offline HRV step between windows, s: the live node's `update_period_s` range.
pub const HRV_STEP_S: FloatRange =
    FloatRange::closed(UPDATE_PERIOD_RANGE_S.0, UPDATE_PERIOD_RANGE_S.1, "s");
/// The window `hrv --plot` shows (0-based; past the last is refused after the run).
pub const PLOT_WINDOW: IntRange<usize> = IntRange::new(0, u32::MAX as u64, "");
/// The live view's TCP port (0: no live view); the configuration's `node.foxglove_port`
/// checks the same range.
pub const FOXGLOVE_PORT: IntRange<u16> = IntRange::new(0, u16::MAX as u64, "");
/// Wall time a node (`node`, live `hrv`) runs before stopping by itself, s: from a
/// millisecond to about 31 years, so every real run fits and a typo such as 1e300 or 1e-300
/// does not.
pub const WALL_DURATION_S: FloatRange = FloatRange::closed(1e-3, 1e9, "s");
/// Wall time between two `/hrv_summary` messages of the ward monitor, s: from ten a second
/// to one an hour.
pub const SUMMARY_PERIOD_S: FloatRange = FloatRange::closed(0.1, 3600.0, "s");
/// Simulated seconds per wall second of the node (checked again with the configuration).
pub const TIME_SCALE: FloatRange = FloatRange::closed(TIME_SCALE_RANGE.0, TIME_SCALE_RANGE.1, "");
/// The node's publish rate, wall-clock Hz (checked again with the configuration).
pub const PUBLISH_RATE_HZ: FloatRange =
    FloatRange::closed(MIN_PUBLISH_RATE_HZ, MAX_PUBLISH_RATE_HZ, "Hz");
/// Replay speed relative to the recording.
pub const REPLAY_RATE: FloatRange = FloatRange::closed(RATE_RANGE.0, RATE_RANGE.1, "");
/// A wait of `replay` (`--delay`, `--wait-for-subscribers`), s: up to a day; a longer wait
/// is a job for the scheduler, and a typo such as 1e300 is refused.
pub const REPLAY_WAIT_S: FloatRange = FloatRange::closed(0.0, 86_400.0, "s");

/// A sweep's refusal with the flags that gave the refused numbers: `step_flag` is the
/// command's name for the increment, `duration_flag` its name for each run's length (`None`
/// where the length is fixed).
pub fn blame_sweep(
    err: sh_cardio::batch::BatchError,
    step_flag: &str,
    duration_flag: Option<&str>,
) -> anyhow::Error {
    use sh_cardio::batch::BatchError;
    let flags = match &err {
        BatchError::OutOfRange { name, .. } => format!("--{}", name.replace('_', "-")),
        BatchError::TooManyValues { .. } => format!("{step_flag} (with the range swept)"),
        BatchError::Invalid(_) => "--from and --to".to_owned(),
        BatchError::SweepTooLong { .. } => match duration_flag {
            Some(duration) => format!("{duration} and {step_flag}"),
            None => step_flag.to_owned(),
        },
        _ => return err.into(),
    };
    anyhow::Error::new(err).context(flags)
}

/// Why a flag's value was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LimitError {
    /// Not a number at all.
    #[error("`{text}` is not a number")]
    NotANumber { text: String },
    /// Not a whole number (or negative) where a count is expected.
    #[error("`{text}` is not a whole number in {range}")]
    NotAWholeNumber { text: String, range: String },
    /// NaN or an infinity.
    #[error("{value} is not a finite number; allowed: {range}")]
    NotFinite { value: f64, range: String },
    /// A number outside the range.
    #[error("{value} is outside the allowed range {range}")]
    OutOfRange { value: String, range: String },
}

/// A range of real numbers a flag accepts: `[min, max]`, or `(min, max]` when `min` itself is
/// excluded (a duration of 0 s is no run), in `unit`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FloatRange {
    /// Smallest value (or the bound above which values start).
    pub min: f64,
    /// Whether `min` itself is refused.
    pub min_exclusive: bool,
    /// Largest value accepted.
    pub max: f64,
    /// Unit for messages and help (empty for plain numbers).
    pub unit: &'static str,
}

impl FloatRange {
    /// `[min, max]`.
    pub const fn closed(min: f64, max: f64, unit: &'static str) -> Self {
        Self {
            min,
            min_exclusive: false,
            max,
            unit,
        }
    }

    /// `(min, max]`.
    pub const fn above(min: f64, max: f64, unit: &'static str) -> Self {
        Self {
            min,
            min_exclusive: true,
            max,
            unit,
        }
    }

    /// Whether `value` is inside.
    pub fn contains(&self, value: f64) -> bool {
        let above_min = if self.min_exclusive {
            value > self.min
        } else {
            value >= self.min
        };
        above_min && value <= self.max
    }

    /// `text` as a number inside the range.
    pub fn parse(&self, text: &str) -> Result<f64, LimitError> {
        let value: f64 = text.trim().parse().map_err(|_| LimitError::NotANumber {
            text: text.to_owned(),
        })?;
        if !value.is_finite() {
            return Err(LimitError::NotFinite {
                value,
                range: self.to_string(),
            });
        }
        if !self.contains(value) {
            return Err(LimitError::OutOfRange {
                value: format!("{}{}", number(value), unit_suffix(self.unit)),
                range: self.to_string(),
            });
        }
        Ok(value)
    }

    /// A flag's help: `text` and the range.
    pub fn help(&self, text: &str) -> String {
        format!("{text} Allowed: {self}.")
    }
}

impl fmt::Display for FloatRange {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let open = if self.min_exclusive { '(' } else { '[' };
        write!(
            f,
            "{open}{}, {}]{}",
            number(self.min),
            number(self.max),
            unit_suffix(self.unit)
        )
    }
}

impl clap::builder::TypedValueParser for FloatRange {
    type Value = f64;

    fn parse_ref(
        &self,
        cmd: &clap::Command,
        arg: Option<&clap::Arg>,
        value: &std::ffi::OsStr,
    ) -> Result<f64, clap::Error> {
        let range = *self;
        let check = move |text: &str| range.parse(text);
        check.parse_ref(cmd, arg, value)
    }
}

/// A range of whole numbers a flag accepts, `[min, max]`, read as `T`.
#[derive(Debug)]
pub struct IntRange<T> {
    /// Smallest value accepted.
    pub min: u64,
    /// Largest value accepted (at most `T`'s maximum).
    pub max: u64,
    /// Unit for messages and help (empty for counts).
    pub unit: &'static str,
    of: PhantomData<fn() -> T>,
}

impl<T> Clone for IntRange<T> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<T> Copy for IntRange<T> {}

impl<T> IntRange<T> {
    /// `[min, max]`.
    pub const fn new(min: u64, max: u64, unit: &'static str) -> Self {
        Self {
            min,
            max,
            unit,
            of: PhantomData,
        }
    }

    /// A flag's help: `text` and the range.
    pub fn help(&self, text: &str) -> String {
        format!("{text} Allowed: {self}.")
    }
}

impl<T: TryFrom<u64>> IntRange<T> {
    /// `text` as a whole number inside the range.
    pub fn parse(&self, text: &str) -> Result<T, LimitError> {
        let trimmed = text.trim();
        let value: u64 = trimmed.parse().map_err(|e: std::num::ParseIntError| {
            if *e.kind() == std::num::IntErrorKind::PosOverflow {
                LimitError::OutOfRange {
                    value: trimmed.to_owned(),
                    range: self.to_string(),
                }
            } else {
                LimitError::NotAWholeNumber {
                    text: text.to_owned(),
                    range: self.to_string(),
                }
            }
        })?;
        if !(self.min..=self.max).contains(&value) {
            return Err(LimitError::OutOfRange {
                value: format!("{value}{}", unit_suffix(self.unit)),
                range: self.to_string(),
            });
        }
        T::try_from(value).map_err(|_| LimitError::OutOfRange {
            value: value.to_string(),
            range: self.to_string(),
        })
    }
}

impl<T> fmt::Display for IntRange<T> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "[{}, {}]{}", self.min, self.max, unit_suffix(self.unit))
    }
}

impl<T: TryFrom<u64> + Clone + Send + Sync + 'static> clap::builder::TypedValueParser
    for IntRange<T>
{
    type Value = T;

    fn parse_ref(
        &self,
        cmd: &clap::Command,
        arg: Option<&clap::Arg>,
        value: &std::ffi::OsStr,
    ) -> Result<T, clap::Error> {
        let range = *self;
        let check = move |text: &str| range.parse(text);
        check.parse_ref(cmd, arg, value)
    }
}

/// A number as the help and messages show it: plain for everyday magnitudes, in exponent
/// form (`1e7`) for very large and very small ones.
fn number(value: f64) -> String {
    let magnitude = value.abs();
    if magnitude != 0.0 && !(1e-3..1e6).contains(&magnitude) {
        format!("{value:e}")
    } else {
        value.to_string()
    }
}

fn unit_suffix(unit: &str) -> String {
    if unit.is_empty() {
        String::new()
    } else {
        format!(" {unit}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_half_open_range_refuses_its_lower_end_and_everything_outside() {
        assert_eq!(RUN_DURATION_S.parse("1000"), Ok(1000.0));
        assert_eq!(RUN_DURATION_S.parse("1e7"), Ok(1e7));
        assert_eq!(REPLAY_WAIT_S.parse("0"), Ok(0.0));
        for text in ["0", "-3", "1e300", "1.00001e7"] {
            assert!(
                matches!(
                    SWEEP_STEP.parse(text).and(RUN_DURATION_S.parse(text)),
                    Err(LimitError::OutOfRange { .. })
                ),
                "{text}"
            );
        }
        for text in ["NaN", "inf", "-inf"] {
            assert!(
                matches!(
                    RUN_DURATION_S.parse(text),
                    Err(LimitError::NotFinite { .. })
                ),
                "{text}"
            );
        }
        assert!(matches!(
            RUN_DURATION_S.parse("ten"),
            Err(LimitError::NotANumber { .. })
        ));
        assert_eq!(TRANSIENT_S.parse("0"), Ok(0.0));
    }

    #[test]
    fn ranges_read_as_intervals_with_their_unit() {
        assert_eq!(RUN_DURATION_S.to_string(), "[1, 1e7] s");
        assert_eq!(SWEEP_STEP.to_string(), "(0, 2e6]");
        assert_eq!(DELAY_S.to_string(), "[0, 30] s");
        assert_eq!(BINS.to_string(), "[1, 10000]");
        let err = RUN_DURATION_S.parse("1e300").unwrap_err().to_string();
        assert_eq!(err, "1e300 s is outside the allowed range [1, 1e7] s");
    }

    #[test]
    fn whole_numbers_refuse_signs_fractions_and_overflow() {
        assert_eq!(BINS.parse("60"), Ok(60usize));
        assert_eq!(SEED.parse("18446744073709551615"), Ok(u64::MAX));
        assert!(matches!(
            SEED.parse("18446744073709551616"),
            Err(LimitError::OutOfRange { .. })
        ));
        for text in ["-1", "1.5", "1e3", "NaN"] {
            assert!(
                matches!(BINS.parse(text), Err(LimitError::NotAWholeNumber { .. })),
                "{text}"
            );
        }
        assert!(matches!(
            BINS.parse("4000000000"),
            Err(LimitError::OutOfRange { .. })
        ));
        assert!(matches!(
            THREADS.parse("0"),
            Err(LimitError::OutOfRange { .. })
        ));
    }
}
