//! `sh_cardio export FILE --wfdb DIR/NAME`: a recording as a PhysioNet WFDB record: arterial
//! pressure from the `blood_pressure` topic at the rate it was published, and an `N` annotation
//! at every `heartbeat` beat (at 1 ms resolution).
//!
//! Times are the model's (`sim_time_s`, `beat_time_s`), so a recording made at any
//! `time_scale` gives the heart's own clock; sample 0 is the first pressure message. A sample
//! the recording lacks (a dropped message) is written as WFDB's invalid value (−32768) and
//! counted. A recording that restarts the model (time going back) ends the record there.
//! The signals are a list ([`Signal`]): an `ecg` topic, when the node has one, is a second
//! entry with its own rate, as `simulate --wfdb` writes it.

use std::collections::BTreeMap;
use std::convert::Infallible;
use std::io::BufReader;
use std::path::{Path, PathBuf};

use crate::interfaces::{BloodPressure, Heartbeat, RosInterface};
use crate::wfdb::writer::samples_per_frame;
use crate::wfdb::{AnnotationCode, RecordSpec, RecordWriter, SignalSpec, WfdbError, WrittenRecord};

use super::profile::deserialize_cdr;
use super::scan::{scan, BadCrcPolicy, ScanError, ScanEvent};
use super::topic_matches;

/// Annotation time resolution, ticks per second: beats at 1 ms.
pub const ANNOTATION_TICKS_PER_S: f64 = 1000.0;
/// Pressure messages used to find the publish rate.
const RATE_PROBE_MESSAGES: usize = 64;

/// Why a recording could not be exported. No file of the record is left behind.
#[derive(Debug, thiserror::Error)]
pub enum ExportWfdbError {
    /// The input could not be opened or is not MCAP.
    #[error("reading {path}")]
    Read {
        path: PathBuf,
        #[source]
        source: ScanError<Infallible>,
    },
    /// No `blood_pressure` topic of type `sh_cardio_msgs/msg/BloodPressure`, or fewer than two
    /// of its messages.
    #[error("{path} has no blood_pressure topic with two messages or more (topics: {topics})")]
    NoPressure { path: PathBuf, topics: String },
    /// The pressure messages are not at a steady rate (their times: first intervals).
    #[error("{path}: blood_pressure is not at a steady rate (median interval {median_s} s)")]
    NoRate { path: PathBuf, median_s: f64 },
    /// The record could not be written (or exists already).
    #[error(transparent)]
    Wfdb(#[from] WfdbError),
}

/// The signals of an exported record, in file order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Signal {
    /// `blood_pressure.pressure_mmhg`.
    ArterialPressure,
}

/// What an export wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct WfdbExport {
    pub record: WrittenRecord,
    /// Pressure rate (the frame rate), Hz.
    pub rate_hz: f64,
    /// Model time of sample 0, s.
    pub start_s: f64,
    /// Samples the recording lacked, written as invalid.
    pub missing_samples: u64,
    /// Heartbeats annotated.
    pub beats: u64,
}

/// Channel ids of the topics the export reads.
#[derive(Default)]
struct Channels {
    pressure: Option<u16>,
    heartbeat: Option<u16>,
    topics: Vec<String>,
}

/// One scan of `input`, `visit` seeing each pressure (sim time s, mmHg) and beat time (s) in
/// file order; returns the channels found.
fn read(
    input: &Path,
    mut visit: impl FnMut(Option<(f64, f64)>, Option<f64>) -> Result<bool, ExportWfdbError>,
) -> Result<Channels, ExportWfdbError> {
    let read_error = |source| ExportWfdbError::Read {
        path: input.to_path_buf(),
        source,
    };
    let file = std::fs::File::open(input).map_err(|e| read_error(ScanError::Io(e)))?;
    let mut schemas: BTreeMap<u16, String> = BTreeMap::new();
    let mut channels = Channels::default();
    let mut done = false;
    let result = scan(BufReader::new(file), BadCrcPolicy::Drop, |event| {
        match event {
            ScanEvent::Schema { id, name, .. } => {
                schemas.insert(id, name.to_string());
            }
            ScanEvent::Channel(c) => {
                let schema = schemas.get(&c.schema_id).cloned().unwrap_or_default();
                channels.topics.push(format!("{} ({schema})", c.topic));
                let is = |name: &str, ty: String| topic_matches(&c.topic, name) && schema == ty;
                if channels.pressure.is_none()
                    && is("blood_pressure", BloodPressure::TYPE.ros_name())
                {
                    channels.pressure = Some(c.id);
                }
                if channels.heartbeat.is_none() && is("heartbeat", Heartbeat::TYPE.ros_name()) {
                    channels.heartbeat = Some(c.id);
                }
            }
            ScanEvent::Message { header, data } if !done => {
                let id = Some(header.channel_id);
                if id == channels.pressure {
                    if let Ok(m) = deserialize_cdr::<BloodPressure>(data) {
                        done = !visit(Some((m.sim_time_s, m.pressure_mmhg)), None)?;
                    }
                } else if id == channels.heartbeat {
                    if let Ok(m) = deserialize_cdr::<Heartbeat>(data) {
                        done = !visit(None, Some(m.beat_time_s))?;
                    }
                }
            }
            _ => {}
        }
        Ok::<(), ExportWfdbError>(())
    });
    result.map_err(|err| match err.into_visit() {
        Ok(visit) => visit,
        Err(source) => read_error(source),
    })?;
    Ok(channels)
}

/// The pressure's start time and rate from its first messages.
fn probe_rate(input: &Path) -> Result<(f64, f64), ExportWfdbError> {
    let mut times = Vec::with_capacity(RATE_PROBE_MESSAGES);
    let channels = read(input, |pressure, _| {
        if let Some((t, _)) = pressure {
            times.push(t);
        }
        Ok(times.len() < RATE_PROBE_MESSAGES)
    })?;
    if times.len() < 2 {
        return Err(ExportWfdbError::NoPressure {
            path: input.to_path_buf(),
            topics: channels.topics.join(", "),
        });
    }
    let mut intervals: Vec<f64> = times.windows(2).map(|w| w[1] - w[0]).collect();
    intervals.sort_by(f64::total_cmp);
    let median_s = intervals[intervals.len() / 2];
    let rate_hz = (1.0 / median_s).round();
    if !(median_s > 0.0 && rate_hz >= 1.0 && (rate_hz * median_s - 1.0).abs() < 1e-3) {
        return Err(ExportWfdbError::NoRate {
            path: input.to_path_buf(),
            median_s,
        });
    }
    Ok((times[0], rate_hz))
}

/// Writes the record `record` (`DIR/NAME`) from the recording `input`.
pub fn export_wfdb(
    input: &Path,
    record: &Path,
    comments: Vec<String>,
) -> Result<WfdbExport, ExportWfdbError> {
    let (start_s, rate_hz) = probe_rate(input)?;
    let signals = [Signal::ArterialPressure];
    let specs = signals
        .iter()
        .map(|signal| match signal {
            Signal::ArterialPressure => Ok(SignalSpec::abp_mmhg(samples_per_frame(
                "ABP", rate_hz, rate_hz,
            )?)),
        })
        .collect::<Result<Vec<_>, WfdbError>>()?;
    let dir = record.parent().filter(|d| !d.as_os_str().is_empty());
    let name = record.file_name().unwrap_or_default().to_string_lossy();
    let mut comments = comments;
    comments.push(format!(
        "sample 0 is model time {start_s} s; ABP {rate_hz} Hz from blood_pressure; N at every \
         heartbeat, time resolution {ANNOTATION_TICKS_PER_S} Hz"
    ));
    let spec = RecordSpec {
        name: name.into_owned(),
        frame_rate_hz: rate_hz,
        signals: specs,
        comments,
    };
    let mut writer =
        RecordWriter::create(dir.unwrap_or(Path::new(".")), spec, ANNOTATION_TICKS_PER_S)?;
    let (mut next, mut missing, mut last_tick) = (0u64, 0u64, None);
    read(input, |pressure, beat| {
        if let Some((t, mmhg)) = pressure {
            let k = ((t - start_s) * rate_hz).round();
            if k < next as f64 - 0.5 {
                return Ok(false); // the model restarted: the record ends here
            }
            while (next as f64) < k {
                writer.push(0, f64::NAN)?;
                missing += 1;
                next += 1;
            }
            writer.push(0, mmhg)?;
            next += 1;
        }
        if let Some(t) = beat {
            let tick = ((t - start_s) * ANNOTATION_TICKS_PER_S).round();
            if tick >= 0.0 && last_tick.is_none_or(|last| tick as u64 > last) {
                writer.annotate(tick as u64, AnnotationCode::Normal)?;
                last_tick = Some(tick as u64);
            }
        }
        Ok(true)
    })?;
    let record = writer.finish()?;
    Ok(WfdbExport {
        beats: record.annotations,
        record,
        rate_hz,
        start_s,
        missing_samples: missing,
    })
}
