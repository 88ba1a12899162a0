//! An EDF+ file on disk: data records appended as every signal's samples for them arrive (the
//! ECG runs half a second behind the pressure), the header written last with the number of
//! records, the file linked into place only when complete ([`crate::new_file`]): an existing
//! file is refused by name and left as it was, a write that fails half-way leaves nothing.
//!
//! Data records last a whole number of seconds, the fewest in which every signal has a whole
//! number of samples (1 s for the whole-number rates this crate writes). Samples that do not
//! fill a last record are left out (counted), as are annotations after the last record. A
//! record is written once every signal has filled the record after it as well (or at the end),
//! so an annotation that comes after its samples (an exported ECG block's R peaks follow its
//! samples) still goes in its own record. Each record's annotation signal has room for its time
//! keeping and ten beats a second; a beat that does not fit, or comes more than a record late,
//! goes in the next record with its own onset (EDF+ allows an annotation in any record), so
//! none is lost however fast the heart.

use std::collections::VecDeque;
use std::io;
use std::path::{Path, PathBuf};

use crate::new_file::{occupied, NewFile};
use crate::wfdb::signal::to_adu;
use crate::wfdb::RecordSpec;

use super::annotation::{
    annotation, annotation_len, onset, time_keeping, time_keeping_len, ONSET_DECIMALS,
};
use super::header::{EdfHeader, EdfSignal, FieldError};

/// The annotation text of a beat: `N`, the MIT code of a normal beat (as in the `.atr` file).
pub const BEAT_TEXT: &str = "N";
/// Beats a second each record's annotation signal has room for (600 per minute).
pub const BEATS_PER_S_ROOM: usize = 10;
/// The longest data record tried, s.
const MAX_RECORD_S: u32 = 60;

/// Why an EDF+ file could not be written. Whatever the variant, nothing was left behind and no
/// existing file was changed.
#[derive(Debug, thiserror::Error)]
pub enum EdfError {
    /// The file exists: refused, nothing overwritten. Choose another name or remove it.
    #[error("{path} exists: an EDF+ file is never overwritten (choose another file name)")]
    Exists { path: PathBuf },
    /// No data-record duration of 1 to 60 s holds a whole number of this signal's samples.
    #[error(
        "{signal} at {rate_hz} Hz has no whole number of samples in any data record of 1 to \
         {MAX_RECORD_S} s (EDF+ needs one)"
    )]
    NoWholeRecord { signal: String, rate_hz: f64 },
    /// A header field does not fit (a long patient or equipment name).
    #[error(transparent)]
    Header(#[from] FieldError),
    /// An annotation before the previous one.
    #[error("annotation at tick {tick} comes before the previous one at {previous}")]
    AnnotationOutOfOrder { tick: u64, previous: u64 },
    /// The file could not be created or written (permissions, full disk).
    #[error("{path}")]
    Io {
        path: PathBuf,
        #[source]
        source: io::Error,
    },
}

/// Who and what the file is of: the header's identification fields.
#[derive(Debug, Clone, PartialEq)]
pub struct EdfIdentity {
    /// The patient's name subfield (spaces become underscores), e.g. `patient_007`.
    pub patient: String,
    /// The equipment subfield of the recording field, e.g. `sh_cardio_0.9.0`.
    pub equipment: String,
    /// Each data signal's transducer field, in order.
    pub transducers: Vec<String>,
}

/// What was written.
#[derive(Debug, Clone, PartialEq)]
pub struct WrittenEdf {
    pub path: PathBuf,
    /// Data records in the file.
    pub records: u64,
    /// Duration of one, s.
    pub record_duration_s: f64,
    /// Per data signal: samples in the file.
    pub samples: Vec<u64>,
    /// Per data signal: samples clipped to the format's range (or NaN), among them.
    pub clipped: Vec<u64>,
    /// Per data signal: samples left out at the end (not a whole record).
    pub left_out: Vec<u64>,
    /// The time every signal had samples for beyond the last record, s: less than a record.
    pub left_out_s: f64,
    /// Beat annotations written.
    pub annotations: u64,
    /// Beat annotations after the last record, left out.
    pub annotations_left_out: u64,
}

/// Per data signal: scaling and what is waiting for its record.
struct Channel {
    gain: f64,
    baseline: i32,
    per_record: usize,
    pending: VecDeque<i16>,
    samples: u64,
    clipped: u64,
}

/// An EDF+ file being written: samples per signal, beat annotations in time order.
pub struct EdfWriter {
    file: NewFile,
    header: EdfHeader,
    channels: Vec<Channel>,
    /// Beat ticks not yet in a record.
    beats: VecDeque<u64>,
    last_tick: u64,
    ticks_per_s: f64,
    record_s: u32,
    annotation_room: usize,
    annotations: u64,
    buffer: Vec<u8>,
    tal: Vec<u8>,
}

/// The fewest whole seconds (1 to [`MAX_RECORD_S`]) in which each rate has a whole number of
/// samples.
fn record_duration_s(rates: &[(&str, f64)]) -> Result<u32, EdfError> {
    let whole = |x: f64| (x - x.round()).abs() <= 1e-9 * x.max(1.0) && x.round() >= 1.0;
    for d in 1..=MAX_RECORD_S {
        if rates.iter().all(|(_, r)| whole(r * d as f64)) {
            return Ok(d);
        }
    }
    let (signal, rate_hz) = rates
        .iter()
        .find(|(_, r)| !whole(*r))
        .copied()
        .unwrap_or(("?", f64::NAN));
    Err(EdfError::NoWholeRecord {
        signal: signal.to_string(),
        rate_hz,
    })
}

/// `text` as one EDF+ subfield: no spaces, printable ASCII (others become `_`), `X` if empty.
fn subfield(text: &str) -> String {
    let s: String = text
        .chars()
        .map(|c| if c.is_ascii_graphic() { c } else { '_' })
        .collect();
    if s.is_empty() {
        "X".to_string()
    } else {
        s
    }
}

impl EdfWriter {
    /// Starts the EDF+ file `path` with the signals of `record` (their rates from its frame
    /// rate; names, units and scaling as in the WFDB record) and beat annotations at
    /// `annotation_ticks_per_s`. Refuses an existing `path`.
    pub fn create(
        path: &Path,
        record: &RecordSpec,
        annotation_ticks_per_s: f64,
        identity: &EdfIdentity,
    ) -> Result<EdfWriter, EdfError> {
        if occupied(path) {
            return Err(EdfError::Exists {
                path: path.to_path_buf(),
            });
        }
        let rates: Vec<(&str, f64)> = record
            .signals
            .iter()
            .map(|s| {
                (
                    s.description.as_str(),
                    s.samples_per_frame as f64 * record.frame_rate_hz,
                )
            })
            .collect();
        let record_s = record_duration_s(&rates)?;
        let mut signals = Vec::with_capacity(record.signals.len() + 1);
        let mut channels = Vec::with_capacity(record.signals.len());
        for (k, (spec, (_, rate))) in record.signals.iter().zip(&rates).enumerate() {
            let per_record = (rate * record_s as f64).round() as usize;
            let transducer = identity.transducers.get(k).map_or("", String::as_str);
            signals.push(EdfSignal::from_wfdb(spec, per_record, transducer));
            channels.push(Channel {
                gain: spec.gain,
                baseline: spec.baseline,
                per_record,
                pending: VecDeque::with_capacity(2 * per_record),
                samples: 0,
                clipped: 0,
            });
        }
        // the longest onsets (10 digits of seconds, 7 decimals): time keeping and ten beats a second
        let longest = format!("+{}.{}", u32::MAX, "9".repeat(ONSET_DECIMALS as usize));
        let room = time_keeping_len(&longest)
            + BEATS_PER_S_ROOM * record_s as usize * annotation_len(&longest, BEAT_TEXT);
        let annotation_signal = EdfSignal::annotations(room);
        let annotation_room = 2 * annotation_signal.samples_per_record;
        signals.push(annotation_signal);
        let header = EdfHeader {
            patient: format!("X X X {}", subfield(&identity.patient)),
            recording: format!("Startdate X X X {}", subfield(&identity.equipment)),
            // a simulation has no calendar date ("Startdate X" above): a fixed one, the earliest
            // the two-digit year holds, so that the same run gives the same bytes
            start_date: "01.01.85".to_string(),
            start_time: "00.00.00".to_string(),
            records: 0,
            record_duration_s: record_s as f64,
            signals,
        };
        let bytes = header.encode()?;
        let mut file = NewFile::create(path.to_path_buf()).map_err(|source| EdfError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        file.write(&bytes).map_err(|source| EdfError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Ok(EdfWriter {
            buffer: Vec::with_capacity(1 << 16),
            tal: Vec::with_capacity(annotation_room),
            file,
            header,
            channels,
            beats: VecDeque::with_capacity(16),
            last_tick: 0,
            ticks_per_s: annotation_ticks_per_s,
            record_s,
            annotation_room,
            annotations: 0,
        })
    }

    fn io_error(&self) -> impl FnOnce(io::Error) -> EdfError {
        let path = self.file.target().to_path_buf();
        move |source| EdfError::Io { path, source }
    }

    /// Adds one sample of data signal `signal` (physical units; NaN is written as the digital
    /// minimum and counted as clipped).
    pub fn push(&mut self, signal: usize, value: f64) -> Result<(), EdfError> {
        let channel = &mut self.channels[signal];
        let (adu, clipped) = to_adu(value, channel.gain, channel.baseline);
        channel.pending.push_back(adu);
        channel.samples += 1;
        channel.clipped += u64::from(clipped);
        if channel.pending.len() >= 2 * channel.per_record {
            self.write_complete_records(1)?;
        }
        Ok(())
    }

    /// Adds a beat annotation at `tick` (annotation ticks since sample 0), written in the
    /// record that holds it.
    pub fn annotate(&mut self, tick: u64) -> Result<(), EdfError> {
        let previous = self.last_tick;
        if tick < previous {
            return Err(EdfError::AnnotationOutOfOrder { tick, previous });
        }
        self.last_tick = tick;
        self.beats.push_back(tick);
        Ok(())
    }

    /// Encodes every record all signals have the samples for, and `hold` more after it.
    fn write_complete_records(&mut self, hold: usize) -> Result<(), EdfError> {
        while self
            .channels
            .iter()
            .all(|c| c.pending.len() >= (1 + hold) * c.per_record)
        {
            for c in &mut self.channels {
                for adu in c.pending.drain(..c.per_record) {
                    self.buffer.extend_from_slice(&adu.to_le_bytes());
                }
            }
            let k = self.header.records;
            let end_tick = (k + 1) as f64 * self.record_s as f64 * self.ticks_per_s;
            self.tal.clear();
            time_keeping(&mut self.tal, &onset(k * u64::from(self.record_s), 1.0));
            while let Some(&tick) = self.beats.front() {
                if tick as f64 >= end_tick {
                    break;
                }
                let at = onset(tick, self.ticks_per_s);
                if self.tal.len() + annotation_len(&at, BEAT_TEXT) > self.annotation_room {
                    break; // the next record takes it
                }
                annotation(&mut self.tal, &at, BEAT_TEXT);
                self.beats.pop_front();
                self.annotations += 1;
            }
            self.tal.resize(self.annotation_room, 0);
            self.buffer.extend_from_slice(&self.tal);
            self.header.records += 1;
            if self.buffer.len() >= 1 << 15 {
                let error = self.io_error();
                self.file.write(&self.buffer).map_err(error)?;
                self.buffer.clear();
            }
        }
        Ok(())
    }

    /// Writes what is left and the header, and links the file into place.
    pub fn finish(mut self) -> Result<WrittenEdf, EdfError> {
        self.write_complete_records(0)?;
        let error = self.io_error();
        self.file.write(&self.buffer).map_err(error)?;
        let header = self.header.encode()?;
        let error = self.io_error();
        self.file.write_at(0, &header).map_err(error)?;
        let records = self.header.records;
        let written = WrittenEdf {
            path: self.file.target().to_path_buf(),
            records,
            record_duration_s: self.record_s as f64,
            samples: self
                .channels
                .iter()
                .map(|c| records * c.per_record as u64)
                .collect(),
            clipped: self.channels.iter().map(|c| c.clipped).collect(),
            left_out: self
                .channels
                .iter()
                .map(|c| c.samples - records * c.per_record as u64)
                .collect(),
            left_out_s: self
                .channels
                .iter()
                .map(|c| {
                    let left = c.samples - records * c.per_record as u64;
                    left as f64 * self.record_s as f64 / c.per_record as f64
                })
                .fold(f64::INFINITY, f64::min),
            annotations: self.annotations,
            annotations_left_out: self.beats.len() as u64,
        };
        let path = written.path.clone();
        self.file.link().map_err(|source| {
            if source.kind() == io::ErrorKind::AlreadyExists {
                EdfError::Exists { path }
            } else {
                EdfError::Io { path, source }
            }
        })?;
        Ok(written)
    }

    /// The header as it stands (the record count grows as records are written).
    pub fn header(&self) -> &EdfHeader {
        &self.header
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::wfdb::SignalSpec;

    fn spec(frame_rate_hz: f64) -> RecordSpec {
        RecordSpec {
            name: "r".to_string(),
            frame_rate_hz,
            signals: vec![SignalSpec::ecg_mv(2), SignalSpec::abp_mmhg(1)],
            comments: vec![],
        }
    }

    fn identity() -> EdfIdentity {
        EdfIdentity {
            patient: "patient 7".to_string(),
            equipment: "sh_cardio".to_string(),
            transducers: vec!["synthetic".to_string(), "model".to_string()],
        }
    }

    fn words(bytes: &[u8]) -> Vec<i16> {
        bytes
            .chunks(2)
            .map(|b| i16::from_le_bytes([b[0], b[1]]))
            .collect()
    }

    #[test]
    fn records_hold_each_signal_in_turn_then_their_annotations() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("r.edf");
        // 4 Hz frames: ECG 8 samples a record, ABP 4
        let mut w = EdfWriter::create(&path, &spec(4.0), 8.0, &identity()).unwrap();
        for k in 0..4 {
            w.push(1, 100.0 + k as f64).unwrap();
        }
        w.annotate(3).unwrap();
        for k in 0..8 {
            w.push(0, k as f64 * 0.001).unwrap();
        }
        for k in 0..9 {
            w.push(0, 1.0 + k as f64).unwrap();
        }
        assert_eq!(
            w.header().records,
            0,
            "held while the pressure has no second record"
        );
        for k in 0..3 {
            w.push(1, 50.0 + k as f64).unwrap();
        }
        // late: after the samples of its record and of the next
        w.annotate(7).unwrap();
        w.annotate(9).unwrap();
        w.push(1, 53.0).unwrap();
        assert_eq!(
            w.header().records,
            1,
            "once both signals fill the record after it"
        );
        w.push(1, 54.0).unwrap();
        let written = w.finish().unwrap();
        assert_eq!(written.records, 2);
        assert_eq!(written.samples, [16, 8]);
        assert_eq!(written.left_out, [1, 1]);
        assert_eq!(
            written.left_out_s, 0.125,
            "an ECG sample at 8 Hz, an ABP sample at 4"
        );
        assert_eq!(written.clipped, [0, 0]);
        assert_eq!((written.annotations, written.annotations_left_out), (3, 0));

        let bytes = std::fs::read(&path).unwrap();
        let header_bytes = 256 * 4;
        let text = String::from_utf8_lossy(&bytes[..header_bytes]).to_string();
        assert_eq!(text[236..244].trim_end(), "2", "the record count");
        assert_eq!(text[8..88].trim_end(), "X X X patient_7");
        assert_eq!(text[88..168].trim_end(), "Startdate X X X sh_cardio");
        let room = written_room(&text);
        let record = 2 * (8 + 4) + room;
        assert_eq!(bytes.len(), header_bytes + 2 * record);
        let first = &bytes[header_bytes..header_bytes + record];
        assert_eq!(words(&first[..16]), [0, 1, 2, 3, 4, 5, 6, 7]);
        assert_eq!(
            words(&first[16..24]),
            [-15000, -14900, -14800, -14700],
            "ABP at 100 per mmHg from -25000"
        );
        let tal = &first[24..];
        assert!(
            tal.starts_with(b"+0\x14\x14\x00+0.375\x14N\x14\x00+0.875\x14N\x14\x00"),
            "{tal:?}"
        );
        assert!(tal[25..].iter().all(|&b| b == 0));
        let second = &bytes[header_bytes + record..];
        assert_eq!(words(&second[..4]), [1000, 2000]);
        assert!(
            second[24..].starts_with(b"+1\x14\x14\x00+1.125\x14N\x14\x00\x00"),
            "the late beats in their own records"
        );
        assert!(std::fs::read_dir(dir.path()).unwrap().count() == 1);
    }

    fn written_room(header: &str) -> usize {
        // the annotation signal is the third: its samples per record after 2 data signals
        let spr = 256 + 3 * (16 + 80 + 8 * 5 + 80);
        2 * header[spr + 16..spr + 24]
            .trim_end()
            .parse::<usize>()
            .unwrap()
    }

    #[test]
    fn beats_that_do_not_fit_a_record_go_in_the_next_and_late_ones_are_left_out() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("fast.edf");
        let mut w = EdfWriter::create(&path, &spec(1.0), 1000.0, &identity()).unwrap();
        // 40 beats in the first second, none later: more than one record's room
        for t in 0..40 {
            w.annotate(t * 25).unwrap();
        }
        w.annotate(5000).unwrap();
        for _ in 0..3 {
            w.push(0, 0.0).unwrap();
            w.push(0, 0.0).unwrap();
            w.push(1, 0.0).unwrap();
        }
        let written = w.finish().unwrap();
        assert_eq!(written.records, 3);
        assert_eq!(written.annotations, 40, "every beat of the file's time");
        assert_eq!(
            written.annotations_left_out, 1,
            "the beat at 5 s is after the end"
        );
        let bytes = std::fs::read(&path).unwrap();
        let text = String::from_utf8_lossy(&bytes).to_string();
        for t in 0..40u64 {
            let at = onset(t * 25, 1000.0);
            assert_eq!(text.matches(&format!("{at}\x14N")).count(), 1, "{at}");
        }
    }

    #[test]
    fn an_existing_file_is_refused_and_one_that_appears_is_not_replaced() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("r.edf");
        std::fs::write(&path, b"precious").unwrap();
        let err = EdfWriter::create(&path, &spec(4.0), 8.0, &identity())
            .err()
            .unwrap();
        assert!(err.to_string().contains("r.edf exists"), "{err}");
        std::fs::remove_file(&path).unwrap();
        let w = EdfWriter::create(&path, &spec(4.0), 8.0, &identity()).unwrap();
        std::fs::write(&path, b"someone else's").unwrap();
        assert!(matches!(w.finish(), Err(EdfError::Exists { .. })));
        assert_eq!(std::fs::read(&path).unwrap(), b"someone else's");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[test]
    fn the_record_lasts_the_fewest_seconds_with_whole_samples() {
        assert_eq!(
            record_duration_s(&[("ECG", 500.0), ("ABP", 125.0)]).unwrap(),
            1
        );
        assert_eq!(
            record_duration_s(&[("ECG", 250.0), ("ABP", 62.5)]).unwrap(),
            2
        );
        let err = record_duration_s(&[("ABP", 1.0 / 61.0)]).unwrap_err();
        assert!(err.to_string().starts_with("ABP at 0.01639"), "{err}");
    }
}
