//! `sh_cardio export FILE --wfdb DIR/NAME` and `--edf FILE`: a recording as a PhysioNet WFDB
//! record and/or an EDF+ file. Arterial
//! pressure from `blood_pressure` at the rate it was published; when the recording has an
//! `ecg` topic, the ECG at its own rate before it (a multi-frequency record, as `simulate
//! --wfdb` writes) with an `N` annotation on every R peak the ECG marks, at the ECG's sample
//! resolution; without one, an `N` at every `heartbeat` beat at 1 ms.
//!
//! Times are the model's (`sim_time_s`, `beat_time_s`, `first_sample_index`), so a recording
//! made at any `time_scale` gives the heart's own clock, and a node recorded from its start
//! gives the ECG samples `simulate --wfdb --transient-s 0` writes for the same seed. A sample
//! the recording lacks (a dropped message) is WFDB's invalid value (−32768), counted; the
//! record ends where the model restarts or the ECG's rate changes, and says so.
//!
//! | module | owns |
//! |---|---|
//! | [`layout`] | the record's time base from the recording's first messages: rates, sample 0, signals |
//! | [`assembler`] | each message's place in the record: frames, gaps, annotations, where it ends |
//!
//! `--edf FILE` writes the same signals and beats as an EDF+ file ([`crate::edf`]), with or
//! without the WFDB record, from the same scan: the same samples from the same sample 0, in
//! whole-second data records.
//!
//! This file is the shell: two scans of the input (the first messages, then all of them), the
//! files ([`crate::waveform_files`]), and the errors with the input's name.

pub mod assembler;
pub mod layout;

use std::collections::BTreeMap;
use std::convert::Infallible;
use std::io::BufReader;
use std::path::{Path, PathBuf};

use crate::edf::writer::EdfIdentity;
use crate::edf::{EdfError, WrittenEdf};
use crate::interfaces::{BloodPressure, Ecg, Heartbeat, RosInterface};
use crate::waveform_files::{WaveformFiles, WaveformTargets};
use crate::wfdb::{RecordSpec, WfdbError, WrittenRecord};

use self::assembler::{Assembler, Reading, RecordEnd, RecordSink, Tally};
use self::layout::{EcgStart, Layout, LayoutError, RecordingStart, RATE_PROBE_MESSAGES};
use super::profile::deserialize_cdr;
use super::scan::{scan, BadCrcPolicy, ScanError, ScanEvent};
use super::topic_matches;

pub use self::layout::Signal;

/// Why a recording could not be exported. No file of the record (or the EDF+ file) is left
/// behind.
#[derive(Debug, thiserror::Error)]
pub enum ExportWaveformsError {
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
    /// The namespace asked for has no such `blood_pressure` topic.
    #[error(
        "{path} has no blood_pressure topic with two messages or more in namespace /{namespace} \
         (topics: {topics})"
    )]
    NoPressureInNamespace {
        path: PathBuf,
        namespace: String,
        topics: String,
    },
    /// The recording's rates do not make a record: the pressure not at a steady whole-number
    /// rate, or the ECG's rate not a whole multiple of it. Not recoverable for this file
    /// (export it `--csv`).
    #[error("{path}")]
    Layout {
        path: PathBuf,
        #[source]
        source: LayoutError,
    },
    /// The record could not be written (or exists already).
    #[error(transparent)]
    Wfdb(#[from] WfdbError),
    /// The EDF+ file could not be written (or exists already).
    #[error(transparent)]
    Edf(#[from] EdfError),
}

/// The ECG part of an export.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EcgExport {
    /// Sample rate, Hz.
    pub rate_hz: f64,
    /// `first_sample_index` of the record's sample 0.
    pub origin_index: u64,
}

/// What an export wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct WaveformsExport {
    /// The WFDB record, if one was asked for.
    pub record: Option<WrittenRecord>,
    /// The EDF+ file, if one was asked for.
    pub edf: Option<WrittenEdf>,
    /// Pressure rate (the frame rate), Hz.
    pub rate_hz: f64,
    /// Model time of sample 0, s.
    pub start_s: f64,
    /// The ECG, when the recording had one.
    pub ecg: Option<EcgExport>,
    /// Samples missing or left out, per signal.
    pub tally: Tally,
    /// Pressure samples the recording lacked, written as invalid.
    pub missing_samples: u64,
    /// Beats annotated (R peaks with an ECG, heartbeats without), in the WFDB record if one
    /// was written, else in the EDF+ file.
    pub beats: u64,
    /// Where and why the record ends.
    pub end: RecordEnd,
}

/// The topics an export reads: those of the first `blood_pressure` channel's namespace, or of
/// the namespace asked for.
#[derive(Default)]
struct Channels {
    /// The namespace asked for (`patient_007/`, empty for the root), if one was.
    wanted: Option<String>,
    /// Every channel: `topic (schema)`, for the error that finds no pressure.
    topics: Vec<String>,
    /// Channel id → what it carries.
    used: BTreeMap<u16, Kind>,
    /// The namespace of the pressure channel (its topic less `blood_pressure`), once found.
    namespace: Option<String>,
    /// Channels of the other kinds seen before it: (id, kind, topic).
    waiting: Vec<(u16, Kind, String)>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Pressure,
    Beat,
    Ecg,
}

impl Kind {
    const ALL: [(Kind, &'static str); 3] = [
        (Kind::Pressure, "blood_pressure"),
        (Kind::Beat, "heartbeat"),
        (Kind::Ecg, "ecg"),
    ];

    fn type_name(self) -> String {
        match self {
            Kind::Pressure => BloodPressure::TYPE.ros_name(),
            Kind::Beat => Heartbeat::TYPE.ros_name(),
            Kind::Ecg => Ecg::TYPE.ros_name(),
        }
    }
}

impl Channels {
    /// The channels of the namespace `wanted` (`/patient_007`, `patient_007/`; `/` the root),
    /// or of the first pressure channel's if `None`.
    fn new(wanted: Option<&str>) -> Channels {
        Channels {
            wanted: wanted.map(|ns| match ns.trim_matches('/') {
                "" => String::new(),
                ns => format!("{ns}/"),
            }),
            ..Channels::default()
        }
    }

    /// The namespace asked for, as `/NS` (for errors).
    fn wanted_name(&self) -> Option<String> {
        self.wanted
            .as_deref()
            .map(|ns| ns.trim_end_matches('/').to_string())
    }

    /// Takes a channel: the first pressure channel (of the wanted namespace, if one was asked
    /// for) fixes the namespace; a heartbeat or ecg channel counts only in it (a ward's
    /// recording holds every patient's).
    fn add(&mut self, id: u16, topic: &str, schema: &str) {
        self.topics.push(format!("{topic} ({schema})"));
        let Some((kind, name)) = Kind::ALL
            .into_iter()
            .find(|(kind, name)| topic_matches(topic, name) && schema == kind.type_name())
        else {
            return;
        };
        let bare = topic.trim_start_matches('/');
        let namespace = &bare[..bare.len() - name.len()];
        if self.namespace.is_some() {
            if kind != Kind::Pressure {
                self.add_in_namespace(id, kind, bare);
            }
        } else if kind == Kind::Pressure {
            if self.wanted.as_deref().is_some_and(|w| w != namespace) {
                return;
            }
            self.namespace = Some(namespace.to_string());
            self.used.insert(id, kind);
            for (id, kind, topic) in std::mem::take(&mut self.waiting) {
                self.add_in_namespace(id, kind, &topic);
            }
        } else {
            self.waiting.push((id, kind, bare.to_string()));
        }
    }

    fn add_in_namespace(&mut self, id: u16, kind: Kind, bare_topic: &str) {
        let name = Kind::ALL.iter().find(|(k, _)| *k == kind).map(|(_, n)| *n);
        let namespace = self.namespace.as_deref().unwrap_or_default();
        let wanted = name.map(|n| format!("{namespace}{n}"));
        let taken = self.used.values().any(|k| *k == kind);
        if !taken && wanted.as_deref() == Some(bare_topic) {
            self.used.insert(id, kind);
        }
    }
}

/// One scan of `input`, `visit` seeing each message the export reads, decoded, in file order,
/// until it returns `false`; returns the channels found.
fn read(
    input: &Path,
    namespace: Option<&str>,
    mut visit: impl FnMut(Reading<'_>) -> Result<bool, ExportWaveformsError>,
) -> Result<Channels, ExportWaveformsError> {
    let read_error = |source| ExportWaveformsError::Read {
        path: input.to_path_buf(),
        source,
    };
    let file = std::fs::File::open(input).map_err(|e| read_error(ScanError::Io(e)))?;
    let mut schemas: BTreeMap<u16, String> = BTreeMap::new();
    let mut channels = Channels::new(namespace);
    let mut done = false;
    let result = scan(BufReader::new(file), BadCrcPolicy::Drop, |event| {
        match event {
            ScanEvent::Schema { id, name, .. } => {
                schemas.insert(id, name.to_string());
            }
            ScanEvent::Channel(c) => {
                let schema = schemas.get(&c.schema_id).cloned().unwrap_or_default();
                channels.add(c.id, &c.topic, &schema);
            }
            ScanEvent::Message { header, data } if !done => {
                // A message that does not decode is one the recording lacks.
                let more = match channels.used.get(&header.channel_id) {
                    Some(Kind::Pressure) => deserialize_cdr::<BloodPressure>(data)
                        .map(|m| {
                            visit(Reading::Pressure {
                                t_s: m.sim_time_s,
                                mmhg: m.pressure_mmhg,
                            })
                        })
                        .unwrap_or(Ok(true))?,
                    Some(Kind::Beat) => deserialize_cdr::<Heartbeat>(data)
                        .map(|m| visit(Reading::Beat { t_s: m.beat_time_s }))
                        .unwrap_or(Ok(true))?,
                    Some(Kind::Ecg) => deserialize_cdr::<Ecg>(data)
                        .map(|m| visit(Reading::Ecg(&m)))
                        .unwrap_or(Ok(true))?,
                    None => true,
                };
                done = !more;
            }
            _ => {}
        }
        Ok::<(), ExportWaveformsError>(())
    });
    result.map_err(|err| match err.into_visit() {
        Ok(visit) => visit,
        Err(source) => read_error(source),
    })?;
    Ok(channels)
}

/// The recording's first pressure times and first ECG block (the first scan: it stops once it
/// has both, or reads to the end for an ECG that never comes).
fn probe(
    input: &Path,
    namespace: Option<&str>,
) -> Result<(RecordingStart, Channels), ExportWaveformsError> {
    let mut start = RecordingStart::default();
    let mut pressure_done = false;
    let channels = read(input, namespace, |reading| {
        match reading {
            Reading::Pressure { t_s, .. } if !pressure_done => {
                let goes_back = start
                    .pressure_times_s
                    .last()
                    .is_some_and(|&last| t_s < last);
                if goes_back || !t_s.is_finite() {
                    pressure_done = true;
                } else {
                    start.pressure_times_s.push(t_s);
                    pressure_done = start.pressure_times_s.len() >= RATE_PROBE_MESSAGES;
                }
            }
            Reading::Ecg(block) if start.ecg.is_none() => {
                start.ecg = Some(EcgStart {
                    sim_time_s: block.sim_time_s,
                    first_sample_index: block.first_sample_index,
                    sample_rate_hz: block.sample_rate_hz,
                });
            }
            _ => {}
        }
        Ok(!(pressure_done && start.ecg.is_some()))
    })?;
    Ok((start, channels))
}

/// The assembler writes straight into the export's files.
impl RecordSink for WaveformFiles {
    type Error = ExportWaveformsError;

    fn push(&mut self, position: usize, value: f64) -> Result<(), ExportWaveformsError> {
        WaveformFiles::push(self, position, value)
    }

    fn annotate(&mut self, tick: u64) -> Result<(), ExportWaveformsError> {
        WaveformFiles::annotate(self, tick)
    }
}

/// Where an export writes (a WFDB record `DIR/NAME`, an EDF+ file, or both), and whose topics.
#[derive(Debug, Clone, Copy, Default)]
pub struct ExportTargets<'a> {
    pub wfdb: Option<&'a Path>,
    pub edf: Option<&'a Path>,
    /// The patient's namespace in a ward's recording (`/patient_007`; `/` the root); `None`:
    /// the first `blood_pressure` topic's.
    pub namespace: Option<&'a str>,
}

/// The EDF+ header's identification: the patient's namespace (`patient_007`, or `sh_cardio_node`
/// for a node in the root namespace) and where each signal comes from.
fn edf_identity(channels: &Channels, layout: &Layout) -> EdfIdentity {
    let namespace = channels
        .namespace
        .as_deref()
        .unwrap_or_default()
        .trim_matches('/');
    let mut transducers = Vec::with_capacity(2);
    if layout.ecg.is_some() {
        transducers.push("synthetic ECG from the recording's ecg topic".to_string());
    }
    transducers.push("model arterial pressure from blood_pressure".to_string());
    EdfIdentity {
        patient: if namespace.is_empty() {
            "sh_cardio_node".to_string()
        } else {
            namespace.replace('/', "_")
        },
        equipment: format!("sh_cardio_{}", env!("CARGO_PKG_VERSION")),
        transducers,
    }
}

/// The header's info line on where the record's parts come from.
fn provenance(layout: &Layout) -> String {
    let (start_s, abp_hz) = (layout.start_s, layout.frame_rate_hz);
    match layout.ecg {
        Some(ecg) => format!(
            "sample 0 is model time {start_s} s (ecg sample {}); ECG {} Hz from ecg, ABP \
             {abp_hz} Hz from blood_pressure; N at every R peak the ecg messages mark, time \
             resolution {} Hz",
            ecg.origin_index, ecg.rate_hz, ecg.rate_hz
        ),
        None => format!(
            "sample 0 is model time {start_s} s; ABP {abp_hz} Hz from blood_pressure; N at every \
             heartbeat, time resolution {} Hz",
            layout.annotation_ticks_per_s()
        ),
    }
}

/// Writes the WFDB record and/or the EDF+ file of `targets` from the recording `input`.
pub fn export_waveforms(
    input: &Path,
    targets: ExportTargets<'_>,
    comments: Vec<String>,
) -> Result<WaveformsExport, ExportWaveformsError> {
    let (start, channels) = probe(input, targets.namespace)?;
    let layout = Layout::plan(&start).map_err(|source| match source {
        LayoutError::NoPressure => match channels.wanted_name() {
            Some(namespace) => ExportWaveformsError::NoPressureInNamespace {
                path: input.to_path_buf(),
                namespace,
                topics: channels.topics.join(", "),
            },
            None => ExportWaveformsError::NoPressure {
                path: input.to_path_buf(),
                topics: channels.topics.join(", "),
            },
        },
        source => ExportWaveformsError::Layout {
            path: input.to_path_buf(),
            source,
        },
    })?;
    let dir = targets
        .wfdb
        .and_then(Path::parent)
        .filter(|d| !d.as_os_str().is_empty());
    let name = targets
        .wfdb
        .map(|r| r.file_name().unwrap_or_default().to_string_lossy())
        .unwrap_or_else(|| "edf".into());
    let mut comments = comments;
    comments.push(provenance(&layout));
    let spec = RecordSpec {
        name: name.into_owned(),
        frame_rate_hz: layout.frame_rate_hz,
        signals: layout.signal_specs(),
        comments,
    };
    let identity = edf_identity(&channels, &layout);
    let waveform_targets = WaveformTargets {
        wfdb_dir: targets.wfdb.map(|_| dir.unwrap_or(Path::new("."))),
        edf: targets.edf.map(|path| (path, &identity)),
    };
    let mut files = WaveformFiles::create::<ExportWaveformsError>(
        spec,
        layout.annotation_ticks_per_s(),
        waveform_targets,
    )?;
    let mut assembler = Assembler::new(layout);
    read(input, targets.namespace, |reading| {
        assembler.take(reading, &mut files)
    })?;
    let (tally, end) = assembler.finish();
    let written = files.finish::<ExportWaveformsError>()?;
    Ok(WaveformsExport {
        beats: written.beats(),
        record: written.record,
        edf: written.edf,
        rate_hz: layout.frame_rate_hz,
        start_s: layout.start_s,
        ecg: layout.ecg.map(|ecg| EcgExport {
            rate_hz: ecg.rate_hz,
            origin_index: ecg.origin_index,
        }),
        missing_samples: tally.pressure_missing,
        tally,
        end,
    })
}
