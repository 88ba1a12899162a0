//! The CSV files batch runs write and read: a header row, then one record per line, numbers in
//! Rust's shortest round-trip form (reading a value back gives the same f64, bit for bit).

use std::io::{BufRead, BufReader, BufWriter, Write};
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

fn create(path: &Path) -> Result<BufWriter<std::fs::File>, BatchError> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(BatchError::io(dir))?;
    }
    Ok(BufWriter::new(
        std::fs::File::create(path).map_err(BatchError::io(path))?,
    ))
}

/// Writes `header`, then one line per item via `row` (which writes the fields, no newline).
fn write_table<T>(
    path: &Path,
    header: &str,
    items: &[T],
    row: impl Fn(&mut BufWriter<std::fs::File>, &T) -> std::io::Result<()>,
) -> Result<(), BatchError> {
    let mut w = create(path)?;
    let mut write_all = || -> std::io::Result<()> {
        writeln!(w, "{header}")?;
        for item in items {
            row(&mut w, item)?;
            writeln!(w)?;
        }
        w.flush()
    };
    write_all().map_err(BatchError::io(path))
}

/// Writes one beat per line under [`BEAT_COLUMNS`]. Each line describes one RR interval, the
/// one that ended at that beat: `theta_*_s = theta_*_nominal_s + xi_*_s`.
pub fn write_beats(path: &Path, beats: &[Beat]) -> Result<(), BatchError> {
    write_table(path, BEAT_COLUMNS, beats, |w, b| {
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
    })
}

/// Writes one sample per line under [`SAMPLE_COLUMNS`].
pub fn write_samples(path: &Path, samples: &[Sample]) -> Result<(), BatchError> {
    write_table(path, SAMPLE_COLUMNS, samples, |w, s| {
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
    })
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
