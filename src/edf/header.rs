//! The EDF+ header: 256 bytes for the file, 256 for each signal, every field ASCII, left
//! aligned and padded with spaces to its width (EDF+ specification, sections 2.1 and 2.2).
//! The signals' scaling maps digital values linearly onto physical ones:
//! `physical = (digital − digital_min)·(physical_max − physical_min)/(digital_max − digital_min)
//! + physical_min`; [`EdfSignal::from_wfdb`] chooses the limits so that this equals a WFDB
//! signal's `(digital − baseline)/gain` exactly.

use crate::wfdb::SignalSpec;

/// The label of the annotation signal (`EDF Annotations`, padded to 16 by the header).
pub const ANNOTATION_LABEL: &str = "EDF Annotations";
/// Bytes of the file's part of the header.
const FILE_HEADER_BYTES: usize = 256;
/// Bytes of each signal's part of the header.
const SIGNAL_HEADER_BYTES: usize = 256;

/// One signal of the file (the annotation signal included).
#[derive(Debug, Clone, PartialEq)]
pub struct EdfSignal {
    /// Label, at most 16 characters (`ECG`, `ABP`, [`ANNOTATION_LABEL`]).
    pub label: String,
    /// Transducer type, at most 80.
    pub transducer: String,
    /// Physical dimension (unit), at most 8 (`mV`, `mmHg`).
    pub dimension: String,
    /// The physical value of `digital_min`, in `dimension`.
    pub physical_min: f64,
    /// The physical value of `digital_max`, in `dimension`.
    pub physical_max: f64,
    pub digital_min: i32,
    pub digital_max: i32,
    /// Prefiltering, at most 80.
    pub prefiltering: String,
    /// Samples (16-bit integers) in each data record.
    pub samples_per_record: usize,
}

impl EdfSignal {
    /// The signal `spec` of a WFDB record, at `samples_per_record`: the same digital values mean
    /// the same physical ones (digital range ±32767 and −32768, WFDB's "invalid" value, which EDF
    /// readers show as the physical minimum).
    pub fn from_wfdb(spec: &SignalSpec, samples_per_record: usize, transducer: &str) -> EdfSignal {
        let physical = |digital: i32| (digital - spec.baseline) as f64 / spec.gain;
        EdfSignal {
            label: spec.description.clone(),
            transducer: transducer.to_string(),
            dimension: spec.units.clone(),
            physical_min: physical(i16::MIN as i32),
            physical_max: physical(i16::MAX as i32),
            digital_min: i16::MIN as i32,
            digital_max: i16::MAX as i32,
            prefiltering: "none".to_string(),
            samples_per_record,
        }
    }

    /// The annotation signal with room for `bytes` bytes of annotations per data record
    /// (rounded up to whole 16-bit samples).
    pub fn annotations(bytes: usize) -> EdfSignal {
        EdfSignal {
            label: ANNOTATION_LABEL.to_string(),
            transducer: String::new(),
            dimension: String::new(),
            physical_min: -1.0,
            physical_max: 1.0,
            digital_min: i16::MIN as i32,
            digital_max: i16::MAX as i32,
            prefiltering: String::new(),
            samples_per_record: bytes.div_ceil(2),
        }
    }
}

/// The file's header.
#[derive(Debug, Clone, PartialEq)]
pub struct EdfHeader {
    /// Local patient identification (EDF+: `code sex birthdate name`, `X` for unknown, no
    /// spaces inside a subfield), at most 80 characters.
    pub patient: String,
    /// Local recording identification (EDF+: `Startdate dd-MMM-yyyy admin technician
    /// equipment`, or `Startdate X …`), at most 80.
    pub recording: String,
    /// `dd.mm.yy`.
    pub start_date: String,
    /// `hh.mm.ss`.
    pub start_time: String,
    /// Data records in the file.
    pub records: u64,
    /// Duration of a data record, s.
    pub record_duration_s: f64,
    /// The signals in file order, the annotation signal last.
    pub signals: Vec<EdfSignal>,
}

/// A header field that does not fit its width, or is not printable ASCII.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("EDF header field {field} `{value}` must be printable ASCII of at most {width} characters")]
pub struct FieldError {
    pub field: &'static str,
    pub value: String,
    pub width: usize,
}

/// A number as the header writes it: the shortest form that reads back as the same `f64`.
fn number(x: f64) -> String {
    format!("{x}")
}

/// Appends `value` left aligned in `width` bytes.
fn field(
    out: &mut Vec<u8>,
    name: &'static str,
    value: &str,
    width: usize,
) -> Result<(), FieldError> {
    if value.len() > width || !value.bytes().all(|b| (0x20..=0x7e).contains(&b)) {
        return Err(FieldError {
            field: name,
            value: value.to_string(),
            width,
        });
    }
    out.extend_from_slice(value.as_bytes());
    out.resize(out.len() + width - value.len(), b' ');
    Ok(())
}

impl EdfHeader {
    /// Bytes of the whole header.
    pub fn bytes(&self) -> usize {
        FILE_HEADER_BYTES + SIGNAL_HEADER_BYTES * self.signals.len()
    }

    /// Bytes of one data record.
    pub fn record_bytes(&self) -> usize {
        self.signals.iter().map(|s| 2 * s.samples_per_record).sum()
    }

    /// The header as it goes at the start of the file.
    pub fn encode(&self) -> Result<Vec<u8>, FieldError> {
        let mut out = Vec::with_capacity(self.bytes());
        field(&mut out, "version", "0", 8)?;
        field(&mut out, "patient", &self.patient, 80)?;
        field(&mut out, "recording", &self.recording, 80)?;
        field(&mut out, "start date", &self.start_date, 8)?;
        field(&mut out, "start time", &self.start_time, 8)?;
        field(&mut out, "header bytes", &self.bytes().to_string(), 8)?;
        field(&mut out, "reserved", "EDF+C", 44)?;
        field(&mut out, "data records", &self.records.to_string(), 8)?;
        field(
            &mut out,
            "record duration",
            &number(self.record_duration_s),
            8,
        )?;
        field(&mut out, "signals", &self.signals.len().to_string(), 4)?;
        // each field for every signal, then the next field
        let s = &self.signals;
        for x in s {
            field(&mut out, "label", &x.label, 16)?;
        }
        for x in s {
            field(&mut out, "transducer", &x.transducer, 80)?;
        }
        for x in s {
            field(&mut out, "physical dimension", &x.dimension, 8)?;
        }
        for x in s {
            field(&mut out, "physical minimum", &number(x.physical_min), 8)?;
        }
        for x in s {
            field(&mut out, "physical maximum", &number(x.physical_max), 8)?;
        }
        for x in s {
            field(&mut out, "digital minimum", &x.digital_min.to_string(), 8)?;
        }
        for x in s {
            field(&mut out, "digital maximum", &x.digital_max.to_string(), 8)?;
        }
        for x in s {
            field(&mut out, "prefiltering", &x.prefiltering, 80)?;
        }
        for x in s {
            field(
                &mut out,
                "samples per record",
                &x.samples_per_record.to_string(),
                8,
            )?;
        }
        for _ in s {
            field(&mut out, "reserved", "", 32)?;
        }
        debug_assert_eq!(out.len(), self.bytes());
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn header() -> EdfHeader {
        EdfHeader {
            patient: "X X X sh_cardio".to_string(),
            recording: "Startdate X X X sh_cardio".to_string(),
            start_date: "01.01.85".to_string(),
            start_time: "00.00.00".to_string(),
            records: 600,
            record_duration_s: 1.0,
            signals: vec![
                EdfSignal::from_wfdb(&SignalSpec::ecg_mv(4), 500, "synthetic"),
                EdfSignal::from_wfdb(&SignalSpec::abp_mmhg(1), 125, "model"),
                EdfSignal::annotations(301),
            ],
        }
    }

    #[test]
    fn the_header_has_its_fields_at_their_offsets() {
        let bytes = header().encode().unwrap();
        assert_eq!(bytes.len(), 256 * 4);
        let text = String::from_utf8(bytes).unwrap();
        let at = |from: usize, width: usize| text[from..from + width].trim_end().to_string();
        assert_eq!(at(0, 8), "0");
        assert_eq!(at(8, 80), "X X X sh_cardio");
        assert_eq!(at(168, 8), "01.01.85");
        assert_eq!(at(184, 8), "1024");
        assert_eq!(at(192, 44), "EDF+C");
        assert_eq!(at(236, 8), "600");
        assert_eq!(at(244, 8), "1");
        assert_eq!(at(252, 4), "3");
        // labels of the three signals, then their transducers
        assert_eq!(at(256, 16), "ECG");
        assert_eq!(at(256 + 32, 16), ANNOTATION_LABEL);
        let mins = 256 + 3 * (16 + 80 + 8);
        assert_eq!(at(mins, 8), "-32.768");
        assert_eq!(at(mins + 8, 8), "-77.68");
        assert_eq!(at(mins + 24, 8), "32.767");
        assert_eq!(at(mins + 32, 8), "577.67");
        let spr = 256 + 3 * (16 + 80 + 8 * 5 + 80);
        assert_eq!(at(spr, 8), "500");
        assert_eq!(
            at(spr + 16, 8),
            "151",
            "301 bytes round up to whole samples"
        );
    }

    #[test]
    fn the_scaling_gives_a_wfdb_signals_physical_values() {
        for spec in [SignalSpec::ecg_mv(1), SignalSpec::abp_mmhg(1)] {
            let s = EdfSignal::from_wfdb(&spec, 1, "");
            for d in [-32767, -13000, -1, 0, 1, 1234, 32767] {
                let edf = (d - s.digital_min) as f64 * (s.physical_max - s.physical_min)
                    / (s.digital_max - s.digital_min) as f64
                    + s.physical_min;
                let wfdb = (d - spec.baseline) as f64 / spec.gain;
                assert!(
                    (edf - wfdb).abs() < 1e-9,
                    "{}: {d} → {edf} vs {wfdb}",
                    spec.units
                );
            }
        }
    }

    #[test]
    fn a_field_too_long_or_not_ascii_is_refused_by_name() {
        let mut h = header();
        h.patient = "x".repeat(81);
        let err = h.encode().unwrap_err();
        assert_eq!(err.field, "patient");
        h.patient = "Zoë".to_string();
        assert_eq!(h.encode().unwrap_err().field, "patient");
        let mut h = header();
        h.signals[0].label = "a label of seventeen".to_string();
        assert!(h.encode().unwrap_err().to_string().contains("label"));
    }
}
