//! `beats.csv` as `sh_cardio simulate` writes it ([`crate::batch::csv::BEAT_COLUMNS`]): a
//! header row, then one beat per line. Only three columns are read, found by name so extra or
//! reordered columns do not matter: `index` (beat number), `t_s` (onset) and `rr_interval_s`.

use std::path::Path;

use super::{number, read_text, text_beats, BeatFile, FileBeat, HrvFileError, InputFormat};

/// The beat-number column.
pub const INDEX_COLUMN: &str = "index";
/// The beat-onset column [s].
pub const TIME_COLUMN: &str = "t_s";
/// The RR-interval column [s]; its presence in the first line identifies the format.
pub const RR_COLUMN: &str = "rr_interval_s";

/// Reads every beat of a `beats.csv` file.
pub fn read(path: &Path) -> Result<BeatFile, HrvFileError> {
    let text = read_text(path)?;
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty());
    let Some((_, header)) = lines.next() else {
        return Err(HrvFileError::Empty {
            path: path.into(),
            what: "no header row",
        });
    };
    let names: Vec<&str> = header.split(',').map(str::trim).collect();
    let column = |column: &'static str| {
        names
            .iter()
            .position(|n| *n == column)
            .ok_or_else(|| HrvFileError::MissingColumn {
                path: path.into(),
                column,
                header: header.chars().take(120).collect(),
            })
    };
    let (index_at, time_at, rr_at) = (
        column(INDEX_COLUMN)?,
        column(TIME_COLUMN)?,
        column(RR_COLUMN)?,
    );
    let mut beats = Vec::new();
    for (line, record) in lines {
        let fields: Vec<&str> = record.split(',').collect();
        if fields.len() != names.len() {
            return Err(HrvFileError::malformed(
                path,
                line,
                record,
                format!("{} fields, the header has {}", fields.len(), names.len()),
            ));
        }
        let bad = |reason| HrvFileError::malformed(path, line, record, reason);
        let beat_index = fields[index_at].trim().parse::<u64>().map_err(|e| {
            bad(format!(
                "{INDEX_COLUMN} `{}` is not a beat number: {e}",
                fields[index_at].trim()
            ))
        })?;
        beats.push(FileBeat {
            beat_index,
            time_s: number(fields[time_at], TIME_COLUMN).map_err(bad)?,
            rr_s: number(fields[rr_at], RR_COLUMN).map_err(bad)?,
        });
    }
    if beats.is_empty() {
        return Err(HrvFileError::Empty {
            path: path.into(),
            what: "a header row but no beats",
        });
    }
    Ok(text_beats(InputFormat::BeatsCsv, beats))
}
