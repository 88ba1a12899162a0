//! `sh_cardio export FILE --csv DIR`: one CSV file per topic with every decoded field.
//!
//! Payloads are decoded with the Rust mirrors of the message types (`crate::interfaces`),
//! chosen by the channel's schema name; a message becomes columns by flattening its serde
//! form (`header.stamp.sec`, `pressure_mmhg`, …). Topics whose type has no mirror are skipped
//! and reported, not guessed at. An `Ecg` block, whose length varies, becomes one row per
//! sample instead ([`ECG_SAMPLE_COLUMNS`]), so the file reads like `simulate --ecg`'s.
//!
//! The CSV files appear only when the whole export succeeded: each is written under a
//! temporary name beside its final one ([`super::atomic_file::AtomicFile`]) and all are moved into
//! place at the end, so a failed export leaves no partial CSV and keeps the files an earlier
//! export wrote. A CSV path that is the input itself (by device and inode) is refused.

use std::collections::BTreeMap;
use std::convert::Infallible;
use std::fs::File;
use std::io::{BufReader, BufWriter, Write};
use std::path::{Path, PathBuf};

use serde_yaml::{Mapping, Value};

use crate::interfaces::Ecg;

use super::atomic_file::{same_file, AtomicFile, FileIdentity};
use super::profile::{deserialize_cdr, PayloadError};
use super::scan::{scan, BadCrcPolicy, ScanError, ScanEvent};

/// Decodes one payload into its CSV rows (serde forms), appended to the list: one row for
/// most types, one per sample for an ECG block.
pub type DecodeFn = fn(&[u8], &mut Vec<Value>) -> Result<(), PayloadError>;

fn decode_as<T: serde::de::DeserializeOwned + serde::Serialize>(
    payload: &[u8],
    rows: &mut Vec<Value>,
) -> Result<(), PayloadError> {
    let value: T = deserialize_cdr(payload)?;
    // serde_yaml's mapping keeps field order (serde_json's would sort the columns).
    rows.push(serde_yaml::to_value(&value).expect("message types serialize to a YAML value"));
    Ok(())
}

/// The columns of an ECG sample row, after `log_time_ns,publish_time_ns` (the block's): the
/// sample's number since start or reset, its ROS time (`header.stamp` + round(k·10⁹ / f_s)
/// for the block's k-th sample), its simulated time `index / f_s` (the very expression the
/// synthesiser uses, so the value equals `simulate --ecg`'s `t_s`), its value, and the beat
/// whose R peak it carries (empty when none): the last three are `simulate --ecg`'s columns.
pub const ECG_SAMPLE_COLUMNS: [&str; 5] =
    ["sample_index", "stamp_ns", "t_s", "ecg_mv", "r_peak_beat"];

fn decode_ecg_samples(payload: &[u8], rows: &mut Vec<Value>) -> Result<(), PayloadError> {
    let block: Ecg = deserialize_cdr(payload)?;
    let stamp_ns =
        i64::from(block.header.stamp.sec) * 1_000_000_000 + i64::from(block.header.stamp.nanosec);
    let mut peaks = block
        .r_peak_offsets
        .iter()
        .zip(&block.r_peak_beat_indices)
        .peekable();
    for (k, &ecg_mv) in block.samples_mv.iter().enumerate() {
        let index = block.first_sample_index + k as u64;
        let r_peak_beat = match peaks.next_if(|(offset, _)| **offset as usize == k) {
            Some((_, beat)) => Value::from(*beat),
            None => Value::Null,
        };
        let offset_ns = (k as f64 * 1e9 / block.sample_rate_hz).round() as i64;
        let cells = [
            Value::from(index),
            Value::from(stamp_ns + offset_ns),
            Value::from(index as f64 / block.sample_rate_hz),
            Value::from(ecg_mv),
            r_peak_beat,
        ];
        let row: Mapping = ECG_SAMPLE_COLUMNS
            .iter()
            .map(|c| Value::from(*c))
            .zip(cells)
            .collect();
        rows.push(Value::Mapping(row));
    }
    Ok(())
}

/// Decoders by ROS type name (`pkg/msg/Type`).
#[derive(Default, Clone)]
pub struct Decoders {
    by_type: BTreeMap<String, DecodeFn>,
}

impl Decoders {
    /// No decoders.
    pub fn empty() -> Self {
        Self::default()
    }

    /// Registers `T` for `type_name`: one row per message, its fields as columns.
    pub fn register<T: serde::de::DeserializeOwned + serde::Serialize>(
        &mut self,
        type_name: &str,
    ) -> &mut Self {
        self.by_type.insert(type_name.to_string(), decode_as::<T>);
        self
    }

    /// Registers `decode` for `type_name`.
    pub fn register_fn(&mut self, type_name: &str, decode: DecodeFn) -> &mut Self {
        self.by_type.insert(type_name.to_string(), decode);
        self
    }

    /// The decoder for `type_name`.
    pub fn get(&self, type_name: &str) -> Option<DecodeFn> {
        self.by_type.get(type_name).copied()
    }

    /// Decoders for every type this project publishes (`crate::interfaces`), by ROS name; an
    /// `Ecg` block as one row per sample.
    pub fn project() -> Self {
        use crate::interfaces::{
            BloodPressure, Clock, Heartbeat, HrvMetrics, NeuralActivity, RosInterface,
            SimulationStatus,
        };
        let mut d = Self::empty();
        d.register::<BloodPressure>(&BloodPressure::TYPE.ros_name())
            .register::<NeuralActivity>(&NeuralActivity::TYPE.ros_name())
            .register::<Heartbeat>(&Heartbeat::TYPE.ros_name())
            .register::<SimulationStatus>(&SimulationStatus::TYPE.ros_name())
            .register::<Clock>(&Clock::TYPE.ros_name())
            .register::<HrvMetrics>(&HrvMetrics::TYPE.ros_name())
            .register_fn(&Ecg::TYPE.ros_name(), decode_ecg_samples);
        d
    }

    /// Registered type names.
    pub fn types(&self) -> impl Iterator<Item = &str> {
        self.by_type.keys().map(String::as_str)
    }
}

/// Flattens a serde value into `(column, cell)` pairs: nested fields join with `.`, array
/// elements get their index; except a list of strings, empty or not (e.g.
/// `HrvMetrics.not_computed`, whose length changes from message to message), which is one cell,
/// its items joined by `;`, so that every row of a topic has the same columns.
pub fn flatten(prefix: &str, value: &Value, out: &mut Vec<(String, String)>) {
    let join = |key: &str| {
        if prefix.is_empty() {
            key.to_string()
        } else {
            format!("{prefix}.{key}")
        }
    };
    match value {
        Value::Mapping(map) => {
            for (key, v) in map {
                let key = match key {
                    Value::String(s) => s.clone(),
                    other => serde_yaml::to_string(other)
                        .unwrap_or_default()
                        .trim()
                        .to_string(),
                };
                flatten(&join(&key), v, out);
            }
        }
        Value::Tagged(tagged) => flatten(prefix, &tagged.value, out),
        // An empty list too: its column must exist when a topic's first message has none.
        Value::Sequence(items) if items.iter().all(Value::is_string) => {
            let texts: Vec<&str> = items.iter().filter_map(Value::as_str).collect();
            out.push((prefix.to_string(), csv_quote(&texts.join(";"))));
        }
        Value::Sequence(items) => {
            for (i, v) in items.iter().enumerate() {
                flatten(&join(&i.to_string()), v, out);
            }
        }
        Value::String(s) => out.push((prefix.to_string(), csv_quote(s))),
        Value::Null => out.push((prefix.to_string(), String::new())),
        Value::Bool(b) => out.push((prefix.to_string(), b.to_string())),
        Value::Number(n) => out.push((prefix.to_string(), number_cell(n))),
    }
}

/// A number as a CSV cell: integers as they are, floats with the shortest exact form.
fn number_cell(n: &serde_yaml::Number) -> String {
    if let Some(i) = n.as_i64() {
        i.to_string()
    } else if let Some(u) = n.as_u64() {
        u.to_string()
    } else {
        let f = n.as_f64().unwrap_or(f64::NAN);
        format!("{f:?}")
    }
}

fn csv_quote(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// The CSV file name of a topic: `/ns/blood_pressure` → `ns_blood_pressure.csv`.
pub fn csv_name(topic: &str) -> String {
    format!("{}.csv", topic.trim_start_matches('/').replace('/', "_"))
}

/// What an export wrote.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ExportReport {
    /// Topic → (file, rows).
    pub files: BTreeMap<String, (PathBuf, u64)>,
    /// Topic → type name, for topics skipped because no decoder knows the type.
    pub skipped: BTreeMap<String, String>,
    /// Messages whose payload did not decode (first error per topic).
    pub decode_errors: BTreeMap<String, (u64, String)>,
}

/// Why an export failed. Whatever the variant, no CSV file of this export was left behind.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    /// The output directory or a CSV file could not be created (permissions, read-only file
    /// system). Not recoverable without another directory.
    #[error("cannot create {path}")]
    Create {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// Writing a CSV file failed (full disk, I/O error).
    #[error("writing {path} failed")]
    Write {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// A CSV file would replace the input (the input is that file, by device and inode).
    #[error(
        "the output {} is the input {} (device {}, inode {})",
        output.display(), input.display(), identity.device, identity.inode
    )]
    SameFile {
        input: PathBuf,
        output: PathBuf,
        identity: FileIdentity,
    },
    /// The input could not be opened or is not MCAP.
    #[error("reading {path}")]
    Read {
        path: PathBuf,
        #[source]
        source: ScanError<Infallible>,
    },
}

struct Sheet {
    out: BufWriter<AtomicFile>,
    path: PathBuf,
    columns: Vec<String>,
    rows: u64,
}

impl Sheet {
    /// Starts `path` with its header line; the file appears there on [`Self::commit`].
    fn create(path: PathBuf, columns: Vec<String>) -> Result<Self, ExportError> {
        let file = AtomicFile::create(&path).map_err(|source| ExportError::Create {
            path: path.clone(),
            source,
        })?;
        let mut sheet = Sheet {
            out: BufWriter::new(file),
            path,
            columns,
            rows: 0,
        };
        let header: String = sheet.columns.iter().map(|c| format!(",{c}")).collect();
        let line = format!("log_time_ns,publish_time_ns{header}\n");
        sheet.write(line.as_bytes())?;
        Ok(sheet)
    }

    fn write(&mut self, bytes: &[u8]) -> Result<(), ExportError> {
        self.out
            .write_all(bytes)
            .map_err(|source| ExportError::Write {
                path: self.path.clone(),
                source,
            })
    }

    /// Flushes what is buffered; the file is complete but not yet in place.
    fn finish(self) -> Result<(PathBuf, AtomicFile), ExportError> {
        match self.out.into_inner() {
            Ok(file) => Ok((self.path, file)),
            Err(err) => Err(ExportError::Write {
                path: self.path,
                source: err.into_error(),
            }),
        }
    }
}

/// Writes `dir/<topic>.csv` for every topic of `input` (or of `topics`, if not empty) whose
/// type `decoders` knows. Columns: `log_time_ns`, `publish_time_ns`, then the message fields
/// in `.msg` order. Every row of a file has the columns of its first message.
pub fn export_csv(
    input: &Path,
    dir: &Path,
    topics: &[String],
    decoders: &Decoders,
) -> Result<ExportReport, ExportError> {
    let read_error = |source| ExportError::Read {
        path: input.to_path_buf(),
        source: ScanError::Io(source),
    };
    let file = File::open(input).map_err(read_error)?;
    let identity = FileIdentity::of(&file.metadata().map_err(read_error)?);
    let created_dir = !dir.exists();
    std::fs::create_dir_all(dir).map_err(|source| ExportError::Create {
        path: dir.to_path_buf(),
        source,
    })?;
    let result = export_into(file, identity, input, dir, topics, decoders);
    if result.is_err() && created_dir {
        // Only succeeds if the directory is still empty: nothing of ours is in it.
        let _ = std::fs::remove_dir(dir);
    }
    result
}

/// [`export_csv`] once the input is open and `dir` exists.
fn export_into(
    file: File,
    identity: FileIdentity,
    input: &Path,
    dir: &Path,
    topics: &[String],
    decoders: &Decoders,
) -> Result<ExportReport, ExportError> {
    let mut report = ExportReport::default();
    let mut schemas: BTreeMap<u16, String> = BTreeMap::new();
    // channel id → (topic, decoder)
    let mut channels: BTreeMap<u16, (String, Option<DecodeFn>)> = BTreeMap::new();
    let mut sheets: BTreeMap<u16, Sheet> = BTreeMap::new();
    let mut values = Vec::new();
    let mut cells = Vec::new();
    let mut row = String::new();
    let wanted =
        |topic: &str| topics.is_empty() || topics.iter().any(|t| super::topic_matches(topic, t));
    let result = scan(BufReader::new(file), BadCrcPolicy::Drop, |event| {
        match event {
            ScanEvent::Schema { id, name, .. } => {
                schemas.insert(id, name.to_string());
            }
            ScanEvent::Channel(c) => {
                let type_name = schemas.get(&c.schema_id).cloned().unwrap_or_default();
                let decoder = if wanted(&c.topic) {
                    let d = decoders.get(&type_name);
                    if d.is_none() {
                        report.skipped.insert(c.topic.clone(), type_name);
                    }
                    d
                } else {
                    None
                };
                channels.insert(c.id, (c.topic, decoder));
            }
            ScanEvent::Message { header, data } => {
                let Some((topic, Some(decode))) = channels.get(&header.channel_id) else {
                    return Ok(());
                };
                values.clear();
                if let Err(err) = decode(data, &mut values) {
                    let entry = report
                        .decode_errors
                        .entry(topic.clone())
                        .or_insert((0, err.to_string()));
                    entry.0 += 1;
                    return Ok(());
                }
                for value in &values {
                    cells.clear();
                    flatten("", value, &mut cells);
                    let time = (header.log_time, header.publish_time);
                    let at = SheetAt {
                        dir,
                        input,
                        identity,
                        topic,
                    };
                    write_row(
                        &mut sheets,
                        header.channel_id,
                        &at,
                        time,
                        &cells,
                        &mut report,
                        &mut row,
                    )?;
                }
            }
            _ => {}
        }
        Ok::<(), ExportError>(())
    });
    result.map_err(|err| match err.into_visit() {
        Ok(visit) => visit,
        Err(source) => ExportError::Read {
            path: input.to_path_buf(),
            source,
        },
    })?;
    // Every file is written out before the first one is moved into place, so a full disk
    // cannot leave half of the export behind.
    let mut finished = Vec::with_capacity(sheets.len());
    for (id, sheet) in sheets {
        if let Some((topic, _)) = channels.get(&id) {
            if let Some(entry) = report.files.get_mut(topic) {
                entry.1 = sheet.rows;
            }
        }
        finished.push(sheet.finish()?);
    }
    for (path, file) in finished {
        file.commit()
            .map_err(|source| ExportError::Write { path, source })?;
    }
    Ok(report)
}

/// Where a topic's sheet goes and what it must not overwrite.
struct SheetAt<'a> {
    dir: &'a Path,
    input: &'a Path,
    identity: FileIdentity,
    topic: &'a str,
}

/// Writes one row of `cells` to the sheet of `channel` (created, with the columns of this first
/// row, when the channel has none yet), `time` being the message's (log, publish) times.
fn write_row(
    sheets: &mut BTreeMap<u16, Sheet>,
    channel: u16,
    at: &SheetAt<'_>,
    time: (u64, u64),
    cells: &[(String, String)],
    report: &mut ExportReport,
    row: &mut String,
) -> Result<(), ExportError> {
    let sheet = match sheets.entry(channel) {
        std::collections::btree_map::Entry::Occupied(e) => e.into_mut(),
        std::collections::btree_map::Entry::Vacant(e) => {
            let path = at.dir.join(csv_name(at.topic));
            let same = same_file(at.identity, &path).map_err(|source| ExportError::Create {
                path: path.clone(),
                source,
            })?;
            if same {
                return Err(ExportError::SameFile {
                    input: at.input.to_path_buf(),
                    output: path,
                    identity: at.identity,
                });
            }
            let columns: Vec<String> = cells.iter().map(|(k, _)| k.clone()).collect();
            report.files.insert(at.topic.to_string(), (path.clone(), 0));
            e.insert(Sheet::create(path, columns)?)
        }
    };
    let by_name: BTreeMap<&str, &str> = cells
        .iter()
        .map(|(k, v)| (k.as_str(), v.as_str()))
        .collect();
    row.clear();
    row.push_str(&format!("{},{}", time.0, time.1));
    for c in &sheet.columns {
        row.push(',');
        row.push_str(by_name.get(c.as_str()).copied().unwrap_or(""));
    }
    row.push('\n');
    sheet.write(row.as_bytes())?;
    sheet.rows += 1;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nested_fields_flatten_to_dotted_columns_in_field_order() {
        let value: Value = serde_yaml::from_str(
            "header: {stamp: {sec: 1, nanosec: 2}, frame_id: 'a,b'}\nv: [1.5, 2.0]",
        )
        .unwrap();
        let mut out = Vec::new();
        flatten("", &value, &mut out);
        let keys: Vec<_> = out.iter().map(|(k, _)| k.as_str()).collect();
        assert_eq!(
            keys,
            [
                "header.stamp.sec",
                "header.stamp.nanosec",
                "header.frame_id",
                "v.0",
                "v.1"
            ]
        );
        assert_eq!(out[2].1, "\"a,b\"");
        assert_eq!(csv_name("/ns/blood_pressure"), "ns_blood_pressure.csv");
    }

    #[test]
    fn a_list_of_strings_is_one_cell_whatever_its_length() {
        let cells = |yaml: &str| {
            let mut out = Vec::new();
            flatten("", &serde_yaml::from_str(yaml).unwrap(), &mut out);
            out
        };
        let two =
            cells("not_computed: ['lf_power_ms2:window_too_short', 'dfa_alpha2:too_few_beats']");
        assert_eq!(
            two,
            [(
                "not_computed".to_string(),
                "lf_power_ms2:window_too_short;dfa_alpha2:too_few_beats".to_string()
            )]
        );
        let none = cells("not_computed: []");
        assert_eq!(none, [("not_computed".to_string(), String::new())]);
    }
}
