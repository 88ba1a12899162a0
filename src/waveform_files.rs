//! The waveform files of one run or export: a WFDB record, an EDF+ file, or both, fed the
//! same samples and beat annotations and put in place together.
//!
//! Why one type: `simulate --wfdb/--edf` and `export --wfdb/--edf` write the same two files
//! from different sources (a running simulation, a recording). What they share is here once:
//! which files exist, that every sample and annotation goes to each, and the all-or-nothing
//! finish (the EDF+ file is linked first; if the record then fails, the EDF+ file is taken
//! back, so a caller gets everything it asked for or nothing). The methods are generic over
//! the caller's error type, which wraps [`WfdbError`] and [`EdfError`].

use std::path::Path;

use crate::edf::writer::EdfIdentity;
use crate::edf::{EdfError, EdfWriter, WrittenEdf};
use crate::wfdb::{AnnotationCode, RecordSpec, RecordWriter, WfdbError, WrittenRecord};

/// Where the files go: the record's directory (its name is the spec's) and the EDF+ file.
#[derive(Debug, Clone, Copy, Default)]
pub struct WaveformTargets<'a> {
    /// The directory of the WFDB record `DIR/NAME`, if one is wanted.
    pub wfdb_dir: Option<&'a Path>,
    /// The EDF+ file and its header's identification, if one is wanted.
    pub edf: Option<(&'a Path, &'a EdfIdentity)>,
}

/// The files being written; neither is in place before [`WaveformFiles::finish`].
pub struct WaveformFiles {
    wfdb: Option<RecordWriter>,
    edf: Option<EdfWriter>,
}

/// What [`WaveformFiles::finish`] put in place.
#[derive(Debug)]
pub struct WrittenWaveforms {
    pub record: Option<WrittenRecord>,
    pub edf: Option<WrittenEdf>,
}

impl WrittenWaveforms {
    /// Beat annotations written (the same in both files).
    pub fn beats(&self) -> u64 {
        match (&self.record, &self.edf) {
            (Some(record), _) => record.annotations,
            (None, Some(edf)) => edf.annotations,
            (None, None) => 0,
        }
    }
}

impl WaveformFiles {
    /// Starts the files `targets` asks for with the signals of `spec` and beat annotations at
    /// `annotation_ticks_per_s`; each refuses an existing file.
    pub fn create<E>(
        spec: RecordSpec,
        annotation_ticks_per_s: f64,
        targets: WaveformTargets<'_>,
    ) -> Result<WaveformFiles, E>
    where
        E: From<WfdbError> + From<EdfError>,
    {
        let edf = match targets.edf {
            Some((path, identity)) => Some(EdfWriter::create(
                path,
                &spec,
                annotation_ticks_per_s,
                identity,
            )?),
            None => None,
        };
        let wfdb = match targets.wfdb_dir {
            Some(dir) => Some(RecordWriter::create(dir, spec, annotation_ticks_per_s)?),
            None => None,
        };
        Ok(WaveformFiles { wfdb, edf })
    }

    /// One sample of signal `signal` (its position in the spec; physical units, NaN invalid)
    /// to every file.
    pub fn push<E>(&mut self, signal: usize, value: f64) -> Result<(), E>
    where
        E: From<WfdbError> + From<EdfError>,
    {
        if let Some(w) = &mut self.wfdb {
            w.push(signal, value)?;
        }
        if let Some(w) = &mut self.edf {
            w.push(signal, value)?;
        }
        Ok(())
    }

    /// A normal beat (`N`) at `tick` (annotation ticks since sample 0, non-decreasing) in
    /// every file.
    pub fn annotate<E>(&mut self, tick: u64) -> Result<(), E>
    where
        E: From<WfdbError> + From<EdfError>,
    {
        if let Some(w) = &mut self.wfdb {
            w.annotate(tick, AnnotationCode::Normal)?;
        }
        if let Some(w) = &mut self.edf {
            w.annotate(tick)?;
        }
        Ok(())
    }

    /// Puts the files in place, the EDF+ file first; if the record then fails, the EDF+ file
    /// just linked is taken back.
    pub fn finish<E>(self) -> Result<WrittenWaveforms, E>
    where
        E: From<WfdbError> + From<EdfError>,
    {
        let edf = self.edf.map(EdfWriter::finish).transpose()?;
        let record = match self.wfdb.map(RecordWriter::finish).transpose() {
            Ok(record) => record,
            Err(err) => {
                if let Some(edf) = &edf {
                    let _ = std::fs::remove_file(&edf.path);
                }
                return Err(err.into());
            }
        };
        Ok(WrittenWaveforms { record, edf })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::wfdb::SignalSpec;

    /// The tests' error: either format's.
    type AnyError = Box<dyn std::error::Error>;

    /// A record `r` at 4 frames/s: ECG 2 samples a frame, ABP 1.
    fn spec() -> RecordSpec {
        RecordSpec {
            name: "r".to_string(),
            frame_rate_hz: 4.0,
            signals: vec![SignalSpec::ecg_mv(2), SignalSpec::abp_mmhg(1)],
            comments: vec![],
        }
    }

    fn identity() -> EdfIdentity {
        EdfIdentity {
            patient: "patient_007".to_string(),
            equipment: "sh_cardio".to_string(),
            transducers: vec!["synthetic".to_string(), "model".to_string()],
        }
    }

    /// Two seconds of both signals and three beats.
    fn feed(files: &mut WaveformFiles) {
        for frame in 0..8u32 {
            files.push::<AnyError>(0, 0.1 * f64::from(frame)).unwrap();
            files.push::<AnyError>(0, -0.1).unwrap();
            files.push::<AnyError>(1, 90.0 + f64::from(frame)).unwrap();
        }
        for tick in [1, 6, 13] {
            files.annotate::<AnyError>(tick).unwrap();
        }
    }

    /// The files in `dir`: the record `r` if `wfdb`, and the EDF+ file `edf_name`, fed.
    fn fed(dir: &Path, wfdb: bool, edf_name: &str) -> WaveformFiles {
        let edf_path = dir.join(edf_name);
        let identity = identity();
        let targets = WaveformTargets {
            wfdb_dir: wfdb.then_some(dir),
            edf: Some((&edf_path, &identity)),
        };
        let mut files = WaveformFiles::create::<AnyError>(spec(), 8.0, targets).unwrap();
        feed(&mut files);
        files
    }

    #[test]
    fn both_files_get_every_sample_and_beat() {
        let dir = tempfile::tempdir().unwrap();
        let written = fed(dir.path(), true, "r.edf").finish::<AnyError>().unwrap();
        let record = written.record.as_ref().expect("a record");
        let edf = written.edf.as_ref().expect("an EDF+ file");
        assert_eq!(record.frames, 8);
        assert_eq!(record.annotations, 3);
        assert_eq!(edf.annotations, 3);
        assert_eq!(edf.samples, vec![16, 8], "two 1-s data records");
        assert_eq!(written.beats(), 3);
        for name in ["r.hea", "r.dat", "r.atr", "r.edf"] {
            assert!(dir.path().join(name).is_file(), "{name} missing");
        }
    }

    #[test]
    fn one_file_alone_is_written_alone() {
        let dir = tempfile::tempdir().unwrap();
        let written = fed(dir.path(), false, "only.edf")
            .finish::<AnyError>()
            .unwrap();
        assert!(written.record.is_none());
        assert_eq!(written.beats(), 3, "the EDF+ file's count");
        let names: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .collect();
        assert_eq!(names, vec!["only.edf".to_string()]);
    }

    /// A record that cannot be put in place (its header appeared meanwhile) takes back the
    /// EDF+ file it had just linked: everything or nothing.
    #[test]
    fn a_record_that_fails_at_the_end_takes_the_edf_file_back() {
        let dir = tempfile::tempdir().unwrap();
        let files = fed(dir.path(), true, "r.edf");
        std::fs::write(dir.path().join("r.hea"), "someone else's\n").unwrap();
        let err = files.finish::<AnyError>().unwrap_err();
        assert!(err.downcast_ref::<WfdbError>().is_some(), "{err}");
        assert!(
            !dir.path().join("r.edf").exists(),
            "the EDF+ file was left in place"
        );
        assert_eq!(
            std::fs::read_to_string(dir.path().join("r.hea")).unwrap(),
            "someone else's\n",
            "the existing file was touched"
        );
        assert!(!dir.path().join("r.dat").exists());
    }
}
