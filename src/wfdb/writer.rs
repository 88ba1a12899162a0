//! A WFDB record on disk: `NAME.dat`, `NAME.atr` and `NAME.hea` written under temporary names in
//! the record's directory and linked into place only when the record is complete, header last.
//! Linking (not renaming) never replaces a file: a record that exists, or appears meanwhile, is
//! refused by name and left as it was; a record that fails half-way leaves nothing.

use std::io;
use std::path::{Path, PathBuf};

use crate::new_file::{occupied, NewFile};

use super::annotation::{AnnotationCode, AnnotationEncoder};
use super::header::{header_text, is_record_name, RecordSpec};
use super::signal::{to_adu, FrameEncoder, SignalTally};

/// Why a record could not be written. Whatever the variant, no file of the record was left
/// behind and no existing file was changed.
#[derive(Debug, thiserror::Error)]
pub enum WfdbError {
    /// A file of the record already exists: refused, nothing overwritten. Recoverable: choose
    /// another name or remove the old record.
    #[error("{path} exists: a WFDB record is never overwritten (choose another record name)")]
    RecordExists { path: PathBuf },
    /// The record name is not letters, digits and underscores (`header(5)`).
    #[error("record name `{name}` must be letters, digits and underscores only")]
    BadName { name: String },
    /// A signal rate that is not a whole multiple of the frame rate.
    #[error(
        "{signal} at {rate_hz} Hz is not a whole multiple of the frame rate {frame_rate_hz} Hz"
    )]
    RateNotMultiple {
        signal: String,
        rate_hz: f64,
        frame_rate_hz: f64,
    },
    /// An annotation before the previous one.
    #[error("annotation at tick {tick} comes before the previous one at {previous}")]
    AnnotationOutOfOrder { tick: u64, previous: u64 },
    /// A file could not be created or written (permissions, full disk).
    #[error("{path}")]
    Io {
        path: PathBuf,
        #[source]
        source: io::Error,
    },
}

/// One file of the record, under a temporary name until [`PendingFile::link`].
struct PendingFile(NewFile);

impl PendingFile {
    fn create(target: PathBuf) -> Result<PendingFile, WfdbError> {
        NewFile::create(target.clone())
            .map(PendingFile)
            .map_err(|source| WfdbError::Io {
                path: target,
                source,
            })
    }

    fn write(&mut self, bytes: &[u8]) -> Result<(), WfdbError> {
        self.0.write(bytes).map_err(|source| WfdbError::Io {
            path: self.0.target().to_path_buf(),
            source,
        })
    }

    /// Makes the content durable and links it at its target, which must not exist.
    fn link(self) -> Result<PathBuf, WfdbError> {
        let target = self.0.target().to_path_buf();
        self.0.link().map_err(|source| {
            if source.kind() == io::ErrorKind::AlreadyExists {
                WfdbError::RecordExists { path: target }
            } else {
                WfdbError::Io {
                    path: target,
                    source,
                }
            }
        })
    }
}

/// What was written.
#[derive(Debug, Clone, PartialEq)]
pub struct WrittenRecord {
    /// The header, signal and annotation files.
    pub files: Vec<PathBuf>,
    /// Frames in the record.
    pub frames: u64,
    /// Per signal: initial value, checksum, samples, clipped samples.
    pub tallies: Vec<SignalTally>,
    /// Annotations written (the time-resolution note not counted).
    pub annotations: u64,
}

/// A record being written: samples per signal, annotations in time order.
pub struct RecordWriter {
    spec: RecordSpec,
    dat: PendingFile,
    atr: PendingFile,
    hea_path: PathBuf,
    frames: FrameEncoder,
    annotations: AnnotationEncoder,
    annotation_count: u64,
    /// Annotations whose frame is not complete yet: written when it is, dropped if the record
    /// ends first (an annotation never points past the last sample).
    pending: std::collections::VecDeque<(u64, AnnotationCode)>,
    last_tick: u64,
    ticks_per_frame: f64,
    buffer: Vec<u8>,
}

impl RecordWriter {
    /// Starts the record `spec.name` in `dir`, annotated at `annotation_ticks_per_s`. Refuses a
    /// bad name and any existing `NAME.hea`, `NAME.dat` or `NAME.atr`.
    pub fn create(
        dir: &Path,
        spec: RecordSpec,
        annotation_ticks_per_s: f64,
    ) -> Result<RecordWriter, WfdbError> {
        if !is_record_name(&spec.name) {
            return Err(WfdbError::BadName { name: spec.name });
        }
        let path = |ext: &str| dir.join(format!("{}.{ext}", spec.name));
        for ext in ["hea", "dat", "atr"] {
            let target = path(ext);
            if occupied(&target) {
                return Err(WfdbError::RecordExists { path: target });
            }
        }
        let mut atr = PendingFile::create(path("atr"))?;
        let dat = PendingFile::create(path("dat"))?;
        let mut annotations = AnnotationEncoder::new();
        let mut buffer = Vec::with_capacity(1 << 16);
        annotations.time_resolution(&mut buffer, annotation_ticks_per_s);
        atr.write(&buffer)?;
        buffer.clear();
        let spf: Vec<usize> = spec.signals.iter().map(|s| s.samples_per_frame).collect();
        Ok(RecordWriter {
            ticks_per_frame: annotation_ticks_per_s / spec.frame_rate_hz,
            pending: std::collections::VecDeque::with_capacity(8),
            last_tick: 0,
            frames: FrameEncoder::new(&spf),
            hea_path: path("hea"),
            spec,
            dat,
            atr,
            annotations,
            annotation_count: 0,
            buffer,
        })
    }

    /// Adds one sample of `signal` (physical units).
    pub fn push(&mut self, signal: usize, value: f64) -> Result<(), WfdbError> {
        let s = &self.spec.signals[signal];
        let (adu, clipped) = to_adu(value, s.gain, s.baseline);
        self.frames.push(signal, adu, clipped);
        self.frames.drain_frames(&mut self.buffer);
        if self.buffer.len() >= 1 << 15 {
            self.dat.write(&self.buffer)?;
            self.buffer.clear();
        }
        if !self.pending.is_empty() {
            self.write_complete_annotations()?;
        }
        Ok(())
    }

    /// Writes the pending annotations that fall within complete frames.
    fn write_complete_annotations(&mut self) -> Result<(), WfdbError> {
        let end_tick = self.frames.frames() as f64 * self.ticks_per_frame;
        let mut bytes = Vec::new();
        while let Some(&(tick, code)) = self.pending.front() {
            if tick as f64 >= end_tick {
                break;
            }
            self.annotations.annotate(&mut bytes, tick, code);
            self.annotation_count += 1;
            self.pending.pop_front();
        }
        self.atr.write(&bytes)
    }

    /// Adds an annotation at `tick` (in annotation ticks since sample 0).
    /// Written once the frame holding `tick` is complete; dropped if the record ends before.
    pub fn annotate(&mut self, tick: u64, code: AnnotationCode) -> Result<(), WfdbError> {
        let previous = self.last_tick;
        if tick < previous {
            return Err(WfdbError::AnnotationOutOfOrder { tick, previous });
        }
        self.last_tick = tick;
        self.pending.push_back((tick, code));
        self.write_complete_annotations()
    }

    /// Writes what is left, the header, and links the three files into place (header last).
    pub fn finish(mut self) -> Result<WrittenRecord, WfdbError> {
        self.dat.write(&self.buffer)?;
        self.write_complete_annotations()?;
        let mut end = Vec::with_capacity(2);
        self.annotations.end(&mut end);
        self.atr.write(&end)?;
        let tallies = self.frames.tallies();
        let frames = self.frames.frames();
        let mut hea = PendingFile::create(self.hea_path.clone())?;
        hea.write(header_text(&self.spec, frames, &tallies).as_bytes())?;
        let mut linked = Vec::with_capacity(3);
        for file in [self.dat, self.atr, hea] {
            match file.link() {
                Ok(path) => linked.push(path),
                Err(err) => {
                    // ours, linked a moment ago: take them back so nothing half is left
                    for path in &linked {
                        let _ = std::fs::remove_file(path);
                    }
                    return Err(err);
                }
            }
        }
        Ok(WrittenRecord {
            files: linked,
            frames,
            tallies,
            annotations: self.annotation_count,
        })
    }

    /// The record's specification.
    pub fn spec(&self) -> &RecordSpec {
        &self.spec
    }
}

/// Checks that `rate_hz` is a whole multiple of `frame_rate_hz` and returns the multiple.
pub fn samples_per_frame(
    signal: &str,
    rate_hz: f64,
    frame_rate_hz: f64,
) -> Result<usize, WfdbError> {
    let ratio = rate_hz / frame_rate_hz;
    let n = ratio.round();
    if n < 1.0 || (ratio - n).abs() > 1e-9 * ratio {
        return Err(WfdbError::RateNotMultiple {
            signal: signal.to_string(),
            rate_hz,
            frame_rate_hz,
        });
    }
    Ok(n as usize)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::wfdb::SignalSpec;

    fn spec() -> RecordSpec {
        RecordSpec {
            name: "r".to_string(),
            frame_rate_hz: 100.0,
            signals: vec![SignalSpec::ecg_mv(2)],
            comments: vec![],
        }
    }

    #[test]
    fn a_complete_record_has_three_files_and_no_temporaries() {
        let dir = tempfile::tempdir().unwrap();
        let mut w = RecordWriter::create(dir.path(), spec(), 200.0).unwrap();
        for k in 0..7 {
            w.push(0, k as f64 * 0.001).unwrap();
        }
        w.annotate(3, AnnotationCode::Normal).unwrap();
        w.annotate(6, AnnotationCode::Normal).unwrap();
        let written = w.finish().unwrap();
        assert_eq!(written.frames, 3, "the seventh sample makes no whole frame");
        assert_eq!(
            written.annotations, 1,
            "nor does the annotation on it count"
        );
        let mut names: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .collect();
        names.sort();
        assert_eq!(names, ["r.atr", "r.dat", "r.hea"]);
        assert_eq!(std::fs::read(dir.path().join("r.dat")).unwrap().len(), 12);
        let hea = std::fs::read_to_string(dir.path().join("r.hea")).unwrap();
        assert_eq!(hea.lines().next(), Some("r 1 100 3"));
    }

    #[test]
    fn an_existing_file_of_the_record_is_refused_and_left_alone() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("r.atr"), b"precious").unwrap();
        let err = RecordWriter::create(dir.path(), spec(), 200.0)
            .err()
            .unwrap();
        assert!(err.to_string().contains("r.atr exists"), "{err}");
        assert_eq!(
            std::fs::read(dir.path().join("r.atr")).unwrap(),
            b"precious"
        );
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[test]
    fn a_file_that_appears_while_writing_is_not_replaced_and_ours_go() {
        let dir = tempfile::tempdir().unwrap();
        let mut w = RecordWriter::create(dir.path(), spec(), 200.0).unwrap();
        w.push(0, 0.5).unwrap();
        w.push(0, 0.5).unwrap();
        std::fs::write(dir.path().join("r.hea"), b"someone else's").unwrap();
        assert!(matches!(w.finish(), Err(WfdbError::RecordExists { .. })));
        let names: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .collect();
        assert_eq!(names, ["r.hea"]);
        assert_eq!(
            std::fs::read(dir.path().join("r.hea")).unwrap(),
            b"someone else's"
        );
    }

    #[test]
    fn rates_must_be_whole_multiples_of_the_frame_rate() {
        assert_eq!(samples_per_frame("ECG", 500.0, 125.0).unwrap(), 4);
        let err = samples_per_frame("ECG", 300.0, 125.0).unwrap_err();
        assert_eq!(
            err.to_string(),
            "ECG at 300 Hz is not a whole multiple of the frame rate 125 Hz"
        );
    }
}
