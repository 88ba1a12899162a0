//! Beats from files, for the offline `sh_cardio hrv --input FILE`: the readers of the three
//! inputs (this project's `beats.csv`, PhysioNet-style RR text, MCAP recordings of the
//! `heartbeat` topic), the windowed run over the beats read, and what it writes (the
//! `hrv_windows.csv` table and the summary).
//!
//! Unlike [`crate::hrv`] this module does I/O; the maths stays there. A reader only parses: it
//! turns each record into a [`FileBeat`] with the values the file holds, and refuses a file
//! it cannot parse with an [`HrvFileError`] naming the path, line and reason. Whether a beat is
//! usable (finite, 0.2-3 s, in index order) is decided by the same window the live node
//! uses ([`crate::hrv::window::BeatWindow`]), which counts the refused beats per reason.
//!
//! ## Layout
//! | module | owns |
//! |---|---|
//! | [`beats_csv`] | `beats.csv` as `sh_cardio simulate` writes it (columns `index`, `t_s`, `rr_interval_s`) |
//! | [`rr_text`] | RR text: one interval per line in seconds after an offset line (PhysioNet nsr2db as RHRV redistributes it), or two columns `time_s rr_s` |
//! | [`mcap`] | the `heartbeat` topic (`sh_cardio_msgs/msg/Heartbeat`, CDR) of an MCAP recording, this node's or a rosbag2 bag |
//! | [`run`] | the windowed run: beats through [`crate::hrv::window::BeatWindow`], one analysis per `step_s`, the window kept for the report |
//! | [`report`] | the PNG report's data from a run: tachogram, the kept window's PSD, Poincaré and DFA |
//! | [`table`] | `hrv_windows.csv`: window columns, one column per metric from [`crate::hrv::metrics::FIELDS`], `not_computed` |
//! | [`summary`] | the text printed on stdout: beats read and refused per reason, windows, the median of each metric |

pub mod beats_csv;
pub mod mcap;
pub mod report;
pub mod rr_text;
pub mod run;
pub mod summary;
pub mod table;

use std::path::{Path, PathBuf};

/// One beat as a file states it, before any check: the values may be NaN, negative or out of
/// order; the window decides.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FileBeat {
    /// Beat number as the source counts it (`index` of `beats.csv`, `beat_index` of a
    /// heartbeat message; the line's position among the intervals for RR text).
    pub beat_index: u64,
    /// Beat onset [s] on the source's clock.
    pub time_s: f64,
    /// The RR interval that ended at this beat [s].
    pub rr_s: f64,
}

/// The kinds of input file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum InputFormat {
    /// `beats.csv` from `sh_cardio simulate`.
    BeatsCsv,
    /// RR text (PhysioNet style): seconds, one per line after an offset line, or `time rr`.
    RrText,
    /// An MCAP recording with a `heartbeat` topic.
    Mcap,
}

impl InputFormat {
    /// The name `--format` takes and the summary prints.
    pub fn name(self) -> &'static str {
        match self {
            InputFormat::BeatsCsv => "beats-csv",
            InputFormat::RrText => "rr-text",
            InputFormat::Mcap => "mcap",
        }
    }

    /// Guesses the format of `path` from its first bytes, then its extension: the MCAP magic
    /// means MCAP; a first line naming the `rr_interval_s` column means `beats.csv`; a `.mcap`
    /// extension means MCAP (so a damaged recording is reported as one); anything else is RR
    /// text (whose reader then says which line it could not read).
    pub fn detect(path: &Path) -> Result<InputFormat, HrvFileError> {
        use std::io::Read;
        let mut head = Vec::with_capacity(4096);
        std::fs::File::open(path)
            .and_then(|f| f.take(4096).read_to_end(&mut head))
            .map_err(HrvFileError::io(path))?;
        if head.starts_with(::mcap::MAGIC) {
            return Ok(InputFormat::Mcap);
        }
        let first_line = String::from_utf8_lossy(&head)
            .lines()
            .next()
            .unwrap_or("")
            .to_string();
        if first_line
            .split(',')
            .any(|c| c.trim() == beats_csv::RR_COLUMN)
        {
            return Ok(InputFormat::BeatsCsv);
        }
        let extension = path.extension().and_then(|e| e.to_str()).unwrap_or("");
        if extension.eq_ignore_ascii_case("mcap") {
            return Ok(InputFormat::Mcap);
        }
        Ok(InputFormat::RrText)
    }
}

/// The beats of one file, in file order.
#[derive(Debug, Clone, PartialEq)]
pub struct BeatFile {
    /// The format it was read as.
    pub format: InputFormat,
    /// Every beat the file holds, as it holds it.
    pub beats: Vec<FileBeat>,
    /// Records that were present but could not be decoded into a beat (MCAP payloads that do
    /// not decode as `Heartbeat`); counted, not fatal.
    pub undecodable: u64,
    /// Where the data was cut short (a truncated or damaged recording read up to this point),
    /// if it was.
    pub stopped_early: Option<String>,
    /// Where the beats came from inside the file (the MCAP topic), if that is a choice.
    pub source: Option<String>,
}

/// Why a file gave no beats. Each variant names the file; none is recoverable without another
/// file (or, for [`HrvFileError::AmbiguousTopic`], a `--topic`).
#[derive(Debug, thiserror::Error)]
pub enum HrvFileError {
    /// The file could not be opened or read. The Display names the file; the I/O error is
    /// the source, which `{:#}` prints after it, once.
    #[error("{path}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// The file holds no data lines (nothing, only blank or comment lines, or only a header).
    #[error("{path}: empty: {what}")]
    Empty { path: PathBuf, what: &'static str },
    /// A line is not what the format says.
    #[error("{path}:{line}: `{text}`: {reason}")]
    Malformed {
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// The line as read (cut to 80 characters).
        text: String,
        reason: String,
    },
    /// A `beats.csv` header lacks a column the beats need.
    #[error("{path}:1: no column `{column}` in the header `{header}`")]
    MissingColumn {
        path: PathBuf,
        column: &'static str,
        header: String,
    },
    /// The MCAP file could not be read at all (not MCAP, no record readable).
    #[error("{path}: {reason}")]
    Mcap { path: PathBuf, reason: String },
    /// The recording has no `heartbeat` topic of type `sh_cardio_msgs/msg/Heartbeat`.
    #[error(
        "{path}: no `heartbeat` topic of type sh_cardio_msgs/msg/Heartbeat (topics: {})",
        list(topics)
    )]
    NoHeartbeatTopic {
        path: PathBuf,
        /// Every topic of the file with its type.
        topics: Vec<String>,
    },
    /// More than one `heartbeat` topic (several namespaces) and none chosen.
    #[error(
        "{path}: several heartbeat topics ({}): choose one with --topic",
        list(topics)
    )]
    AmbiguousTopic { path: PathBuf, topics: Vec<String> },
}

fn list(items: &[String]) -> String {
    if items.is_empty() {
        "none".into()
    } else {
        items.join(", ")
    }
}

impl HrvFileError {
    /// An I/O error on `path`.
    pub fn io(path: &Path) -> impl FnOnce(std::io::Error) -> HrvFileError + '_ {
        move |source| HrvFileError::Io {
            path: path.to_path_buf(),
            source,
        }
    }

    /// A malformed line (`line` 1-based), the text cut to 80 characters.
    pub(crate) fn malformed(
        path: &Path,
        line: usize,
        text: &str,
        reason: impl Into<String>,
    ) -> HrvFileError {
        HrvFileError::Malformed {
            path: path.to_path_buf(),
            line,
            text: text.chars().take(80).collect(),
            reason: reason.into(),
        }
    }
}

/// Reads the beats of `path` as `format` (detected with [`InputFormat::detect`] when `None`).
/// `topic` chooses among several heartbeat topics of a recording (ignored for text files).
pub fn read(
    path: &Path,
    format: Option<InputFormat>,
    topic: Option<&str>,
) -> Result<BeatFile, HrvFileError> {
    let format = match format {
        Some(f) => f,
        None => InputFormat::detect(path)?,
    };
    match format {
        InputFormat::BeatsCsv => beats_csv::read(path),
        InputFormat::RrText => rr_text::read(path),
        InputFormat::Mcap => mcap::read(path, topic),
    }
}

/// A text file's lines, read whole, for the line-oriented readers.
fn read_text(path: &Path) -> Result<String, HrvFileError> {
    std::fs::read_to_string(path).map_err(HrvFileError::io(path))
}

/// Parses one number of a line, the reason naming the column.
fn number(field: &str, what: &str) -> Result<f64, String> {
    field
        .trim()
        .parse::<f64>()
        .map_err(|e| format!("{what} `{}` is not a number: {e}", field.trim()))
}

/// A text file that may be the input wrapped as [`BeatFile`].
fn text_beats(format: InputFormat, beats: Vec<FileBeat>) -> BeatFile {
    BeatFile {
        format,
        beats,
        undecodable: 0,
        stopped_early: None,
        source: None,
    }
}
