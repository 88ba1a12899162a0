//! The CSV files batch runs write and read: a header row, then one record per line, numbers in
//! Rust's shortest round-trip form (reading a value back gives the same f64, bit for bit).

use std::io::{BufRead, BufReader, Write};
use std::path::Path;

use crate::model::{Beat, Sample};

use super::BatchError;

/// Columns of `beats.csv`.
pub const BEAT_COLUMNS: &str = "index,t_s,rr_interval_s,systolic_mmhg,diastolic_mmhg,\
contractility_mmhg,theta_cna_s,theta_vna_s,xi_cna_s,xi_vna_s,theta_cna_nominal_s,theta_vna_nominal_s";

/// Columns of `samples.csv`.
pub const SAMPLE_COLUMNS: &str = "t_s,pressure_mmhg,dp_dt_mmhg_per_s,nu_b,nu_s,nu_p,\
nu_s_delayed_cna,nu_s_delayed_vna,nu_p_delayed,c_cna,c_vna,phi,tau_v_s,theta_cna_s,theta_vna_s,\
in_systole";

/// Columns of `sweep.csv`.
pub const SWEEP_COLUMNS: &str = "param_value,rr_interval_s";

fn create(path: &Path) -> Result<std::fs::File, BatchError> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(BatchError::io(dir))?;
    }
    std::fs::File::create(path).map_err(BatchError::io(path))
}

/// Bytes of whole rows a [`CsvStream`] gathers before writing them out.
pub const STREAM_BUFFER_BYTES: usize = 64 * 1024;

/// A CSV file written row by row as the rows are made, in bounded memory. The header is on
/// disk as soon as the stream is created; rows gather in a buffer of whole lines that goes to
/// the file in one `write` when it passes [`STREAM_BUFFER_BYTES`] or on [`CsvStream::flush`].
/// So whatever is in the file at any moment is the header and complete rows: a run killed
/// (even by SIGKILL) leaves a valid CSV of the rows written before its last flush. (Only a
/// kill that lands inside the `write` system call itself could cut its last line.)
#[derive(Debug)]
pub struct CsvStream<W: Write = std::fs::File> {
    out: W,
    path: std::path::PathBuf,
    buffer: Vec<u8>,
    rows: u64,
}

impl CsvStream {
    /// Creates `path` (and its folder) and writes `header` to it.
    pub fn create(path: &Path, header: &str) -> Result<Self, BatchError> {
        CsvStream::new(create(path)?, path, header)
    }
}

impl<W: Write> CsvStream<W> {
    /// A stream onto `out`, named `path` in errors, starting with `header`.
    pub fn new(out: W, path: &Path, header: &str) -> Result<Self, BatchError> {
        let mut stream = CsvStream {
            out,
            path: path.to_owned(),
            buffer: Vec::with_capacity(STREAM_BUFFER_BYTES + 1024),
            rows: 0,
        };
        stream.buffer.extend_from_slice(header.as_bytes());
        stream.buffer.push(b'\n');
        stream.flush()?;
        Ok(stream)
    }

    /// Appends one row: `fields` writes its fields (no newline) into the buffer.
    pub fn row(
        &mut self,
        fields: impl FnOnce(&mut Vec<u8>) -> std::io::Result<()>,
    ) -> Result<(), BatchError> {
        let start = self.buffer.len();
        if let Err(e) = fields(&mut self.buffer) {
            self.buffer.truncate(start);
            return Err(BatchError::Io {
                path: self.path.clone(),
                source: e,
            });
        }
        self.buffer.push(b'\n');
        self.rows += 1;
        if self.buffer.len() >= STREAM_BUFFER_BYTES {
            self.flush()?;
        }
        Ok(())
    }

    /// Writes the buffered rows to the file.
    pub fn flush(&mut self) -> Result<(), BatchError> {
        let result = self
            .out
            .write_all(&self.buffer)
            .and_then(|()| self.out.flush());
        self.buffer.clear();
        result.map_err(BatchError::io(&self.path))
    }

    /// Rows appended so far.
    pub fn rows(&self) -> u64 {
        self.rows
    }

    /// Flushes and returns the writer.
    pub fn finish(mut self) -> Result<W, BatchError> {
        self.flush()?;
        Ok(self.out)
    }
}

/// Writes `header`, then one line per item via `row` (which writes the fields, no newline).
fn write_table<T>(
    path: &Path,
    header: &str,
    items: &[T],
    row: impl Fn(&mut Vec<u8>, &T) -> std::io::Result<()>,
) -> Result<(), BatchError> {
    let mut stream = CsvStream::create(path, header)?;
    for item in items {
        stream.row(|w| row(w, item))?;
    }
    stream.finish().map(drop)
}

/// One `beats.csv` row under [`BEAT_COLUMNS`]: the RR interval that ended at this beat, with
/// `theta_*_s = theta_*_nominal_s + xi_*_s`.
pub fn beat_row(w: &mut Vec<u8>, b: &Beat) -> std::io::Result<()> {
    write!(
        w,
        "{},{},{},{},{},{},{},{},{},{},{},{}",
        b.index,
        b.t_s,
        b.rr_interval_s,
        b.systolic_mmhg,
        b.diastolic_mmhg,
        b.contractility_mmhg,
        b.theta_cna_s,
        b.theta_vna_s,
        b.xi_cna_s,
        b.xi_vna_s,
        b.theta_cna_nominal_s,
        b.theta_vna_nominal_s
    )
}

/// One `samples.csv` row under [`SAMPLE_COLUMNS`].
pub fn sample_row(w: &mut Vec<u8>, s: &Sample) -> std::io::Result<()> {
    write!(
        w,
        "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
        s.t_s,
        s.pressure_mmhg,
        s.dp_dt_mmhg_per_s,
        s.nu_b,
        s.nu_s,
        s.nu_p,
        s.nu_s_delayed_cna,
        s.nu_s_delayed_vna,
        s.nu_p_delayed,
        s.c_cna,
        s.c_vna,
        s.phi,
        s.tau_v_s,
        s.theta_cna_s,
        s.theta_vna_s,
        u8::from(s.in_systole)
    )
}

/// Writes one beat per line under [`BEAT_COLUMNS`] (see [`beat_row`]).
pub fn write_beats(path: &Path, beats: &[Beat]) -> Result<(), BatchError> {
    write_table(path, BEAT_COLUMNS, beats, beat_row)
}

/// Writes one sample per line under [`SAMPLE_COLUMNS`].
pub fn write_samples(path: &Path, samples: &[Sample]) -> Result<(), BatchError> {
    write_table(path, SAMPLE_COLUMNS, samples, sample_row)
}

/// Writes `(param_value, rr_interval_s)` rows under [`SWEEP_COLUMNS`].
pub fn write_sweep(path: &Path, rows: &[(f64, f64)]) -> Result<(), BatchError> {
    write_table(path, SWEEP_COLUMNS, rows, |w, (value, rr)| {
        write!(w, "{value},{rr}")
    })
}

/// Reads one numeric column, by header name, from a CSV file with a header row (such as
/// `beats.csv`).
pub fn read_column(path: &Path, column: &str) -> Result<Vec<f64>, BatchError> {
    let file = std::fs::File::open(path).map_err(BatchError::io(path))?;
    let mut lines = BufReader::new(file).lines();
    let header = match lines.next() {
        Some(line) => line.map_err(BatchError::io(path))?,
        None => {
            return Err(BatchError::Parse {
                path: path.into(),
                line: 1,
                reason: "empty file: expected a header row".into(),
            })
        }
    };
    let index = header
        .trim()
        .split(',')
        .position(|c| c.trim() == column)
        .ok_or_else(|| BatchError::Parse {
            path: path.into(),
            line: 1,
            reason: format!("no column `{column}` in header `{}`", header.trim()),
        })?;
    let mut values = Vec::new();
    for (i, line) in lines.enumerate() {
        let line = line.map_err(BatchError::io(path))?;
        if line.trim().is_empty() {
            continue;
        }
        let field = line
            .split(',')
            .nth(index)
            .ok_or_else(|| BatchError::Parse {
                path: path.into(),
                line: i + 2,
                reason: format!("fewer fields than the header (no `{column}`)"),
            })?;
        let value = field.trim().parse::<f64>().map_err(|e| BatchError::Parse {
            path: path.into(),
            line: i + 2,
            reason: format!(
                "`{}` in column `{column}` is not a number: {e}",
                field.trim()
            ),
        })?;
        values.push(value);
    }
    Ok(values)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn beats_round_trip_bit_for_bit() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("b.csv");
        let beat = Beat {
            index: 3,
            t_s: 501.123_456_789_012_3,
            rr_interval_s: 0.1 + 0.2,
            systolic_mmhg: 139.0,
            diastolic_mmhg: 88.8,
            contractility_mmhg: 50.2,
            theta_cna_s: 1.65 - 0.3,
            theta_vna_s: 1.7 + 0.05,
            xi_cna_s: -0.3,
            xi_vna_s: 0.05,
            theta_cna_nominal_s: 1.65,
            theta_vna_nominal_s: 1.7,
        };
        write_beats(&path, &[beat, beat]).unwrap();
        let rr = read_column(&path, "rr_interval_s").unwrap();
        assert_eq!(rr, vec![0.1 + 0.2, 0.1 + 0.2]);
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(text.starts_with("index,t_s,rr_interval_s,systolic_mmhg,diastolic_mmhg,"));
        assert_eq!(
            read_column(&path, "theta_cna_nominal_s").unwrap(),
            vec![1.65, 1.65]
        );
        assert_eq!(read_column(&path, "xi_vna_s").unwrap(), vec![0.05, 0.05]);
    }

    #[test]
    fn a_stream_holds_the_header_and_whole_rows_at_every_write() {
        let mut writes: Vec<Vec<u8>> = Vec::new();
        struct Recorder<'a>(&'a mut Vec<Vec<u8>>);
        impl Write for Recorder<'_> {
            fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
                self.0.push(buf.to_vec());
                Ok(buf.len())
            }
            fn flush(&mut self) -> std::io::Result<()> {
                Ok(())
            }
        }
        let mut stream =
            CsvStream::new(Recorder(&mut writes), Path::new("x.csv"), SWEEP_COLUMNS).unwrap();
        for i in 0..20_000 {
            stream.row(|w| write!(w, "{i},0.8")).unwrap();
        }
        assert_eq!(stream.rows(), 20_000);
        stream.finish().unwrap();
        assert!(writes.len() > 3, "{} writes", writes.len());
        assert!(writes[0].starts_with(b"param_value,rr_interval_s\n"));
        assert!(
            writes.iter().all(|w| w.ends_with(b"\n")),
            "every write ends a line"
        );
        let text: Vec<u8> = writes.concat();
        assert_eq!(text.split(|&b| b == b'\n').count(), 20_002);
    }

    #[test]
    fn a_full_disk_is_reported_once_with_the_path() {
        let err = write_sweep(Path::new("/dev/full"), &vec![(1.0, 0.8); 10_000]).unwrap_err();
        let text = format!("{:#}", anyhow::Error::new(err));
        assert_eq!(text.matches("No space left on device").count(), 1, "{text}");
        assert!(text.starts_with("/dev/full: "), "{text}");
    }

    #[test]
    fn a_bad_field_is_reported_with_file_and_line() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("b.csv");
        std::fs::write(&path, "t_s,rr_interval_s\n1,0.8\n2,abc\n").unwrap();
        let err = read_column(&path, "rr_interval_s").unwrap_err().to_string();
        assert!(err.contains("b.csv:3:") && err.contains("abc"), "{err}");
        let err = read_column(&path, "nope").unwrap_err().to_string();
        assert!(err.contains("no column `nope`"), "{err}");
    }
}
