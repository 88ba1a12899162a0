//! The ECG of a batch run, written as the run goes: `ecg.csv` (`t_s,ecg_mv,r_peak_beat`), a
//! WFDB record and an EDF+ file (both: ECG, arterial pressure at its own rate, an `N`
//! annotation at every model beat), any of them.
//!
//! [`EcgRecorder::observe`] is shown the simulation after every step (transient included, so
//! the stream is causal from t = 0); it feeds the [`EcgSynthesiser`] and writes what it
//! releases from the end of the transient on, so memory stays bounded however long the run.
//! The record starts at the first frame boundary at or after the transient; arterial pressure
//! is taken at the integration step nearest each of its sample times (within h/2). The EDF+
//! file holds the same samples from the same start (its data records are whole seconds, so it
//! ends at the last whole second the WFDB record holds).

use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use crate::ecg::{EcgConfig, EcgSample, EcgSynthesiser, Respiration};
use crate::edf::writer::EdfIdentity;
use crate::edf::WrittenEdf;
use crate::model::{Beat, Simulation};
use crate::record::atomic_file::AtomicFile;
use crate::waveform_files::{WaveformFiles, WaveformTargets};
use crate::wfdb::writer::samples_per_frame;
use crate::wfdb::{RecordSpec, SignalSpec, WrittenRecord};

use super::run::RunSpec;
use super::BatchError;

/// Columns of `ecg.csv`.
pub const ECG_COLUMNS: &str = "t_s,ecg_mv,r_peak_beat";

/// Which ECG outputs a run writes.
#[derive(Debug, Clone)]
pub struct EcgSpec {
    /// The synthesiser's settings.
    pub config: EcgConfig,
    /// Seed of the ECG's noise (its own stream, see [`crate::ecg::noise`]).
    pub seed: u64,
    /// `ecg.csv`, if wanted.
    pub csv: Option<PathBuf>,
    /// The WFDB record as `DIR/NAME`, if wanted.
    pub wfdb: Option<PathBuf>,
    /// The EDF+ file, if wanted.
    pub edf: Option<PathBuf>,
    /// Arterial pressure's rate in the WFDB record and the EDF+ file, Hz: the record's frame rate
    /// (the ECG's rate must be a whole multiple of it).
    pub abp_rate_hz: f64,
    /// Info lines for the record's header.
    pub comments: Vec<String>,
    /// The EDF+ header's patient name and equipment subfields.
    pub edf_identity: EdfIdentity,
}

/// What the ECG outputs hold at the end.
#[derive(Debug, Clone, PartialEq)]
pub struct EcgReport {
    /// ECG samples written (after the transient).
    pub samples: u64,
    /// Samples that carry a model R peak.
    pub r_peaks: u64,
    /// Time of the last sample written, s: the run's end less [`crate::ecg::LATENCY_S`] (later samples
    /// would need beats after the end).
    pub last_sample_s: f64,
    /// The WFDB record, if one was written.
    pub record: Option<WrittenRecord>,
    /// The EDF+ file, if one was written.
    pub edf: Option<WrittenEdf>,
}

/// The waveform files of a run (a WFDB record, an EDF+ file or both) and where the run's
/// samples fall in them.
struct WaveformSink {
    files: WaveformFiles,
    /// First ECG sample index of the record.
    first_ecg_index: u64,
    /// Model time of the record's sample 0, s.
    first_frame_s: f64,
    abp_rate_hz: f64,
    /// Number of the next pressure sample.
    next_abp: u64,
}

/// Where the samples go.
struct Sinks {
    csv: Option<(PathBuf, BufWriter<AtomicFile>)>,
    waveforms: Option<WaveformSink>,
    report: EcgReport,
    row: String,
}

/// Steps between the calls that take the final samples: the synthesiser computes what one call
/// releases as one block, and a block of about 5 samples (10 steps at 1 ms and 500 Hz) costs
/// a sample well under half what one sample a call does (`sh_cardio bench`). The samples are
/// the same however they are taken.
const TAKE_EVERY_STEPS: u64 = 10;

/// Feeds the synthesiser from a running simulation and writes its samples.
pub struct EcgRecorder {
    synth: EcgSynthesiser,
    first_index: u64,
    sinks: Sinks,
    /// The simulation's time at the last step shown, s.
    now_s: f64,
}

/// `DIR/NAME` split into the directory and the record name.
fn record_path(path: &Path) -> (PathBuf, String) {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    (dir, name)
}

impl EcgRecorder {
    /// Checks the settings and opens the outputs (nothing is in place until [`Self::finish`]).
    pub fn new(spec: &EcgSpec, run: &RunSpec) -> Result<EcgRecorder, BatchError> {
        let synth = EcgSynthesiser::new(spec.config, spec.seed, Respiration::of(&run.params))?;
        let ecg_rate = spec.config.sample_rate_hz;
        let csv = match &spec.csv {
            Some(path) => {
                let file = AtomicFile::create(path).map_err(BatchError::io(path))?;
                let mut out = BufWriter::new(file);
                writeln!(out, "{ECG_COLUMNS}").map_err(BatchError::io(path))?;
                Some((path.clone(), out))
            }
            None => None,
        };
        let mut first_index = (run.transient_s * ecg_rate).ceil() as u64;
        let waveforms = if spec.wfdb.is_some() || spec.edf.is_some() {
            let sink = Self::open_waveforms(spec, run)?;
            first_index = sink.first_ecg_index;
            Some(sink)
        } else {
            None
        };
        Ok(EcgRecorder {
            synth,
            first_index,
            sinks: Sinks {
                csv,
                waveforms,
                report: EcgReport {
                    samples: 0,
                    r_peaks: 0,
                    last_sample_s: f64::NAN,
                    record: None,
                    edf: None,
                },
                row: String::with_capacity(64),
            },
            now_s: 0.0,
        })
    }

    /// Opens the WFDB record and/or the EDF+ file (neither is in place until the end).
    fn open_waveforms(spec: &EcgSpec, run: &RunSpec) -> Result<WaveformSink, BatchError> {
        let ecg_rate = spec.config.sample_rate_hz;
        let frame_rate = spec.abp_rate_hz;
        let spf = samples_per_frame("ECG", ecg_rate, frame_rate)?;
        let (dir, name) = match &spec.wfdb {
            Some(path) => record_path(path),
            None => (PathBuf::from("."), "edf".to_string()),
        };
        let first_frame = (run.transient_s * frame_rate).ceil() as u64;
        let first_frame_s = first_frame as f64 / frame_rate;
        let mut comments = spec.comments.clone();
        comments.push(format!(
            "sample 0 is model time {first_frame_s} s; ECG {ecg_rate} Hz, ABP {frame_rate} Hz; \
             N annotations at the model's beats, time resolution {ecg_rate} Hz"
        ));
        let record = RecordSpec {
            name,
            frame_rate_hz: frame_rate,
            signals: vec![SignalSpec::ecg_mv(spf), SignalSpec::abp_mmhg(1)],
            comments,
        };
        let targets = WaveformTargets {
            wfdb_dir: spec.wfdb.as_ref().map(|_| dir.as_path()),
            edf: spec.edf.as_deref().map(|path| (path, &spec.edf_identity)),
        };
        Ok(WaveformSink {
            files: WaveformFiles::create::<BatchError>(record, ecg_rate, targets)?,
            first_ecg_index: first_frame * spf as u64,
            first_frame_s,
            abp_rate_hz: frame_rate,
            next_abp: 0,
        })
    }

    /// Takes the step just made: `beat` is what it returned.
    pub fn observe(&mut self, sim: &Simulation, beat: Option<&Beat>) -> Result<(), BatchError> {
        if let Some(beat) = beat {
            self.synth.push_beat(beat.into())?;
        }
        if let Some(sink) = &mut self.sinks.waveforms {
            let h = sim.params().step_s;
            let (first_frame_s, abp_rate_hz) = (sink.first_frame_s, sink.abp_rate_hz);
            let due = |k: u64| ((first_frame_s + k as f64 / abp_rate_hz) / h).round() as u64;
            // every sample due by now, from this step (the one nearest it when h ≤ 1/rate)
            while due(sink.next_abp) <= sim.steps() {
                sink.files
                    .push::<BatchError>(1, sim.sample().pressure_mmhg)?;
                sink.next_abp += 1;
            }
        }
        self.now_s = sim.time_s();
        if sim.steps().is_multiple_of(TAKE_EVERY_STEPS) {
            self.take()?;
        }
        Ok(())
    }

    /// Writes the samples final at the last step shown.
    fn take(&mut self) -> Result<(), BatchError> {
        for sample in self.synth.ready(self.now_s) {
            if sample.index >= self.first_index {
                self.sinks.write(&sample)?;
            }
        }
        Ok(())
    }

    /// Writes what is final at the run's end, then puts the outputs in place: the CSV, then
    /// the record.
    pub fn finish(mut self) -> Result<EcgReport, BatchError> {
        self.take()?;
        self.sinks.finish()
    }
}

impl Sinks {
    fn write(&mut self, sample: &EcgSample) -> Result<(), BatchError> {
        self.report.samples += 1;
        self.report.last_sample_s = sample.t_s;
        if let Some((path, out)) = &mut self.csv {
            use std::fmt::Write as _;
            self.row.clear();
            let _ = write!(self.row, "{},{},", sample.t_s, sample.ecg_mv);
            if let Some(beat) = sample.r_peak_beat {
                let _ = write!(self.row, "{beat}");
            }
            self.row.push('\n');
            out.write_all(self.row.as_bytes())
                .map_err(BatchError::io(path.as_path()))?;
        }
        if let Some(sink) = &mut self.waveforms {
            sink.files.push::<BatchError>(0, sample.ecg_mv)?;
            if sample.r_peak_beat.is_some() {
                let tick = sample.index - sink.first_ecg_index;
                sink.files.annotate::<BatchError>(tick)?;
            }
        }
        self.report.r_peaks += u64::from(sample.r_peak_beat.is_some());
        Ok(())
    }

    fn finish(mut self) -> Result<EcgReport, BatchError> {
        if let Some((path, out)) = self.csv.take() {
            let file = out
                .into_inner()
                .map_err(|e| BatchError::io(path.as_path())(e.into_error()))?;
            file.commit().map_err(BatchError::io(path.as_path()))?;
        }
        if let Some(sink) = self.waveforms.take() {
            let written = sink.files.finish::<BatchError>()?;
            self.report.record = written.record;
            self.report.edf = written.edf;
        }
        Ok(self.report)
    }
}
