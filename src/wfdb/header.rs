//! The header file (`header(5)`): a record line (`NAME nsig frame_rate frames`), one signal
//! specification line per signal (`file format[xspf] gain(baseline)/units adc_res adc_zero
//! initial checksum block_size description`), and info comments (`# …`) after them.

use super::signal::SignalTally;

/// One signal of a record.
#[derive(Debug, Clone, PartialEq)]
pub struct SignalSpec {
    /// The description field (e.g. `ECG`, `ABP`).
    pub description: String,
    /// Physical unit, no whitespace (e.g. `mV`, `mmHg`).
    pub units: String,
    /// ADC units per physical unit.
    pub gain: f64,
    /// The ADC value of 0 physical units.
    pub baseline: i32,
    /// Samples of this signal per frame: its rate is `samples_per_frame × frame_rate_hz`.
    pub samples_per_frame: usize,
}

impl SignalSpec {
    /// A synthetic ECG lead in mV at 1 µV resolution (±32.767 mV).
    pub fn ecg_mv(samples_per_frame: usize) -> SignalSpec {
        SignalSpec {
            description: "ECG".to_string(),
            units: "mV".to_string(),
            gain: 1000.0,
            baseline: 0,
            samples_per_frame,
        }
    }

    /// Arterial blood pressure in mmHg at 0.01 mmHg resolution, 0 mmHg at −25000 so that the
    /// model's whole allowed range (up to 500 mmHg) fits.
    pub fn abp_mmhg(samples_per_frame: usize) -> SignalSpec {
        SignalSpec {
            description: "ABP".to_string(),
            units: "mmHg".to_string(),
            gain: 100.0,
            baseline: -25000,
            samples_per_frame,
        }
    }
}

/// A record: its name, frame rate and signals (all in one format-16 file).
#[derive(Debug, Clone, PartialEq)]
pub struct RecordSpec {
    /// Record name: letters, digits and underscores only.
    pub name: String,
    /// Frames per second, Hz: the rate of a signal with one sample per frame.
    pub frame_rate_hz: f64,
    /// The signals, in file order.
    pub signals: Vec<SignalSpec>,
    /// Info lines, without the leading `#`.
    pub comments: Vec<String>,
}

/// Whether `name` is a legal record name (`header(5)`: letters, digits and underscores).
pub fn is_record_name(name: &str) -> bool {
    !name.is_empty() && name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
}

/// A number as the header writes it: the shortest form that reads back as the same `f64`.
fn number(x: f64) -> String {
    format!("{x}")
}

/// The header text of `spec` once `frames` frames with these tallies are written.
pub fn header_text(spec: &RecordSpec, frames: u64, tallies: &[SignalTally]) -> String {
    let mut text = format!(
        "{} {} {} {}\n",
        spec.name,
        spec.signals.len(),
        number(spec.frame_rate_hz),
        frames
    );
    let file = format!("{}.dat", spec.name);
    for (signal, tally) in spec.signals.iter().zip(tallies) {
        let format = if signal.samples_per_frame == 1 {
            "16".to_string()
        } else {
            format!("16x{}", signal.samples_per_frame)
        };
        text.push_str(&format!(
            "{file} {format} {}({})/{} 16 0 {} {} 0 {}\n",
            number(signal.gain),
            signal.baseline,
            signal.units,
            tally.initial,
            tally.checksum,
            signal.description
        ));
    }
    for comment in &spec.comments {
        text.push_str(&format!("# {comment}\n"));
    }
    text
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_multi_frequency_header_names_samples_per_frame_gain_baseline_and_units() {
        let spec = RecordSpec {
            name: "run_1".to_string(),
            frame_rate_hz: 125.0,
            signals: vec![SignalSpec::ecg_mv(4), SignalSpec::abp_mmhg(1)],
            comments: vec!["seed 1".to_string()],
        };
        let tallies = [
            SignalTally {
                initial: -12,
                checksum: 345,
                samples: 400,
                clipped: 0,
            },
            SignalTally {
                initial: -16000,
                checksum: -2,
                samples: 100,
                clipped: 0,
            },
        ];
        assert_eq!(
            header_text(&spec, 100, &tallies),
            "run_1 2 125 100\n\
             run_1.dat 16x4 1000(0)/mV 16 0 -12 345 0 ECG\n\
             run_1.dat 16 100(-25000)/mmHg 16 0 -16000 -2 0 ABP\n\
             # seed 1\n"
        );
    }

    #[test]
    fn record_names_are_letters_digits_and_underscores() {
        assert!(is_record_name("sh_cardio_01"));
        for bad in ["", "a-b", "a.b", "a b", "é"] {
            assert!(!is_record_name(bad), "{bad}");
        }
    }
}
