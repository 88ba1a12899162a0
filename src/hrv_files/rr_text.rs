//! RR-interval text files, in seconds. Two layouts are accepted, told apart by the first data
//! line:
//!
//! - **one column** (PhysioNet nsr2db as RHRV redistributes it, the committed `data/nsr2db/`):
//!   the first value is the time of the first beat (an offset, not an interval), each further
//!   value an RR interval; beat `i` is at the offset plus the first `i` intervals;
//! - **two columns** `time_s rr_s` (separated by spaces, tabs, a comma or a semicolon, as
//!   `ann2rr -V` and spreadsheet exports write them): each line is one beat, its onset time
//!   and the interval that ended at it.
//!
//! Blank lines and lines starting with `#` are skipped; a first line that is not numeric in
//! the two-column layout (e.g. `time,rr`) is taken as a header. Every other line must have
//! the layout's number of numbers, or the file is refused with that line. Values are taken as
//! they are (seconds; a millisecond file shows up as every beat refused as out of range).
//!
//! [`crate::batch::histogram::read_real_rr`] reads the same one-column files through
//! [`intervals`].

use std::path::Path;

use super::{number, read_text, text_beats, BeatFile, FileBeat, HrvFileError, InputFormat};

/// The data lines of `text`: (1-based line number, trimmed text), blank and `#` lines skipped.
fn data_lines(text: &str) -> impl Iterator<Item = (usize, &str)> {
    text.lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'))
}

fn fields(line: &str) -> Vec<&str> {
    line.split(|c: char| c.is_whitespace() || c == ',' || c == ';')
        .filter(|f| !f.is_empty())
        .collect()
}

/// A one-column file: the offset of its first beat [s] and each interval [s] with its line.
#[derive(Debug, Clone, PartialEq)]
pub struct Intervals {
    /// Time of the first beat [s] (the first line).
    pub offset_s: f64,
    /// `(line, rr_s)` for every further line.
    pub rr_s: Vec<(usize, f64)>,
}

/// Parses a one-column RR file: offset line, then one interval per line.
pub fn intervals(path: &Path, text: &str) -> Result<Intervals, HrvFileError> {
    let mut lines = data_lines(text);
    let Some((line, first)) = lines.next() else {
        return Err(HrvFileError::Empty {
            path: path.into(),
            what: "no RR values (only blank or # lines)",
        });
    };
    let one = |line: usize, record: &str, what: &str| -> Result<f64, HrvFileError> {
        let f = fields(record);
        if f.len() != 1 {
            return Err(HrvFileError::malformed(
                path,
                line,
                record,
                format!(
                    "{} values, expected one (the file's first line has one)",
                    f.len()
                ),
            ));
        }
        number(f[0], what).map_err(|r| HrvFileError::malformed(path, line, record, r))
    };
    let offset_s = one(line, first, "the offset (time of the first beat)")?;
    let rr_s = lines
        .map(|(line, record)| Ok((line, one(line, record, "the RR interval [s]")?)))
        .collect::<Result<Vec<_>, HrvFileError>>()?;
    if rr_s.is_empty() {
        return Err(HrvFileError::Empty {
            path: path.into(),
            what: "an offset line but no RR intervals",
        });
    }
    Ok(Intervals { offset_s, rr_s })
}

/// Reads the beats of an RR text file in either layout.
pub fn read(path: &Path) -> Result<BeatFile, HrvFileError> {
    let text = read_text(path)?;
    let columns = data_lines(&text).next().map(|(_, l)| fields(l).len());
    let beats = match columns {
        Some(2) => two_columns(path, &text)?,
        _ => one_column(path, &text)?,
    };
    Ok(text_beats(InputFormat::RrText, beats))
}

fn one_column(path: &Path, text: &str) -> Result<Vec<FileBeat>, HrvFileError> {
    let parsed = intervals(path, text)?;
    let mut time_s = parsed.offset_s;
    Ok(parsed
        .rr_s
        .iter()
        .enumerate()
        .map(|(i, &(_, rr_s))| {
            time_s += rr_s;
            FileBeat {
                beat_index: i as u64 + 1,
                time_s,
                rr_s,
            }
        })
        .collect())
}

fn two_columns(path: &Path, text: &str) -> Result<Vec<FileBeat>, HrvFileError> {
    let mut beats = Vec::new();
    for (n, (line, record)) in data_lines(text).enumerate() {
        let f = fields(record);
        let bad = |reason: String| HrvFileError::malformed(path, line, record, reason);
        if f.len() != 2 {
            return Err(bad(format!(
                "{} values, expected two (time_s rr_s) like the first line",
                f.len()
            )));
        }
        let parsed = number(f[0], "the beat time [s]")
            .and_then(|t| Ok((t, number(f[1], "the RR interval [s]")?)));
        let (time_s, rr_s) = match parsed {
            Ok(pair) => pair,
            // A textual first line (`time,rr`) is a header.
            Err(_) if n == 0 && f.iter().all(|x| x.parse::<f64>().is_err()) => continue,
            Err(reason) => return Err(bad(reason)),
        };
        beats.push(FileBeat {
            beat_index: beats.len() as u64 + 1,
            time_s,
            rr_s,
        });
    }
    if beats.is_empty() {
        return Err(HrvFileError::Empty {
            path: path.into(),
            what: "a header line but no beats",
        });
    }
    Ok(beats)
}
