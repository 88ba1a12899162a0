//! The Parquet files of a map: one per shard, and the merged one. One column table drives the
//! schema, the writer and the reader.
//!
//! Columns, in order: `point_index` (uint64), one float64 column per axis named after it
//! (`theta_cna_s`, `xi_cna_s+xi_vna_s`), then the statistics of [`PointResult`] under their
//! field names (`seed` uint64, `seeds` int32, `beats` uint64, `rr_*_s`, `*_mmhg` and
//! `regime_agreement` float64, `rr_distinct` uint64, `period` int32, `regime` and `failure`
//! UTF-8 strings). Every column is required; statistics of points that did not run are NaN.
//! Rows are in point order. Pages are Snappy-compressed.
//!
//! Key-value metadata: `sh_cardio.map` (the [`MapSpec`] as JSON: grid, run settings, base
//! parameters, program version), `sh_cardio.shard` (`K/N`, or `merged`) and
//! `sh_cardio.version`.

use std::fs::File;
use std::path::Path;
use std::sync::Arc;

use parquet::basic::{Compression, LogicalType, Repetition, Type as PhysicalType};
use parquet::data_type::{ByteArray, ByteArrayType, DoubleType, Int32Type, Int64Type};
use parquet::file::metadata::KeyValue;
use parquet::file::properties::WriterProperties;
use parquet::file::reader::{FileReader, SerializedFileReader};
use parquet::file::writer::SerializedFileWriter;
use parquet::record::Field;
use parquet::schema::types::Type;

use crate::record::atomic_file::AtomicFile;

use super::error::MapError;
use super::point::PointResult;
use super::shard::Shard;
use super::spec::MapSpec;

/// Metadata key of the map's identity.
pub const SPEC_KEY: &str = "sh_cardio.map";
/// Metadata key of the shard (`K/N`, or [`MERGED`]).
pub const SHARD_KEY: &str = "sh_cardio.shard";
/// Metadata key of the program version.
pub const VERSION_KEY: &str = "sh_cardio.version";
/// The shard value of a merged map.
pub const MERGED: &str = "merged";

/// A column's Parquet type.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    /// INT64 with the unsigned 64-bit logical type.
    U64,
    /// INT32.
    I32,
    /// DOUBLE.
    F64,
    /// BYTE_ARRAY with the STRING logical type.
    Text,
}

/// One value of a row.
enum Cell<'a> {
    U64(u64),
    I32(i32),
    F64(f64),
    Text(&'a str),
}

/// A statistics column: name, type, and how to get and set it on a row.
struct Column {
    name: &'static str,
    kind: Kind,
    get: fn(&PointResult) -> Cell<'_>,
    set: fn(&mut PointResult, &Field) -> bool,
}

macro_rules! column {
    ($name:ident, U64) => {
        Column {
            name: stringify!($name),
            kind: Kind::U64,
            get: |r| Cell::U64(r.$name as u64),
            set: |r, f| match f {
                Field::ULong(v) => {
                    r.$name = *v as _;
                    true
                }
                _ => false,
            },
        }
    };
    ($name:ident, I32) => {
        Column {
            name: stringify!($name),
            kind: Kind::I32,
            get: |r| Cell::I32(r.$name as i32),
            set: |r, f| match f {
                Field::Int(v) => {
                    r.$name = *v as _;
                    true
                }
                _ => false,
            },
        }
    };
    ($name:ident, F64) => {
        Column {
            name: stringify!($name),
            kind: Kind::F64,
            get: |r| Cell::F64(r.$name),
            set: |r, f| match f {
                Field::Double(v) => {
                    r.$name = *v;
                    true
                }
                _ => false,
            },
        }
    };
    ($name:ident, Text) => {
        Column {
            name: stringify!($name),
            kind: Kind::Text,
            get: |r| Cell::Text(&r.$name),
            set: |r, f| match f {
                Field::Str(v) => {
                    r.$name = v.clone();
                    true
                }
                _ => false,
            },
        }
    };
}

/// The first column, before the axes.
const INDEX: Column = column!(point_index, U64);

/// The columns after the axes, in file order.
const STATISTICS: [Column; 16] = [
    column!(seed, U64),
    column!(seeds, I32),
    column!(beats, U64),
    column!(rr_mean_s, F64),
    column!(rr_sd_s, F64),
    column!(rr_min_s, F64),
    column!(rr_max_s, F64),
    column!(systolic_mean_mmhg, F64),
    column!(diastolic_mean_mmhg, F64),
    column!(rr_distinct, U64),
    column!(period, I32),
    column!(regime, Text),
    column!(regime_agreement, F64),
    column!(rr_mean_across_seeds_sd_s, F64),
    column!(rr_sd_across_seeds_sd_s, F64),
    column!(failure, Text),
];

/// Column names and kinds of a map with these axes, in file order (`point_index` first).
fn layout(spec: &MapSpec) -> Vec<(String, Kind)> {
    let mut columns = vec![(INDEX.name.to_owned(), INDEX.kind)];
    columns.extend(spec.grid.axes.iter().map(|a| (a.name(), Kind::F64)));
    columns.extend(STATISTICS.iter().map(|c| (c.name.to_owned(), c.kind)));
    columns
}

fn schema(spec: &MapSpec) -> Result<Type, parquet::errors::ParquetError> {
    let fields = layout(spec)
        .into_iter()
        .map(|(name, kind)| {
            let (physical, logical) = match kind {
                Kind::U64 => (PhysicalType::INT64, Some(LogicalType::integer(64, false))),
                Kind::I32 => (PhysicalType::INT32, None),
                Kind::F64 => (PhysicalType::DOUBLE, None),
                Kind::Text => (PhysicalType::BYTE_ARRAY, Some(LogicalType::String)),
            };
            Type::primitive_type_builder(&name, physical)
                .with_repetition(Repetition::REQUIRED)
                .with_logical_type(logical)
                .build()
                .map(Arc::new)
        })
        .collect::<Result<Vec<_>, _>>()?;
    Type::group_type_builder("sh_cardio_map")
        .with_fields(fields)
        .build()
}

/// The cell of `row` in column `i` of [`layout`].
fn cell<'a>(spec: &MapSpec, row: &'a PointResult, i: usize) -> Cell<'a> {
    let axes = spec.grid.axes.len();
    match i {
        0 => (INDEX.get)(row),
        i if i <= axes => Cell::F64(row.axis_values[i - 1]),
        i => (STATISTICS[i - 1 - axes].get)(row),
    }
}

/// Writes `rows` (in point order) to `path` atomically: a temporary file beside it, fsync,
/// rename. `shard` is `None` for a merged map.
pub fn write(
    path: &Path,
    spec: &MapSpec,
    shard: Option<Shard>,
    rows: &[PointResult],
) -> Result<(), MapError> {
    let io = MapError::io(path);
    let damaged = |e: parquet::errors::ParquetError| MapError::Damaged {
        path: path.to_owned(),
        reason: format!("cannot write: {e}"),
    };
    let metadata = vec![
        KeyValue::new(SPEC_KEY.into(), spec.to_json()),
        KeyValue::new(
            SHARD_KEY.into(),
            shard.map_or(MERGED.into(), |s| s.to_string()),
        ),
        KeyValue::new(VERSION_KEY.into(), spec.program_version.clone()),
    ];
    let properties = WriterProperties::builder()
        .set_compression(Compression::SNAPPY)
        .set_created_by(format!("sh_cardio {}", spec.program_version))
        .set_key_value_metadata(Some(metadata))
        .build();
    let file = AtomicFile::create(path).map_err(io)?;
    let mut writer = SerializedFileWriter::new(
        file,
        Arc::new(schema(spec).map_err(damaged)?),
        Arc::new(properties),
    )
    .map_err(damaged)?;
    let mut group = writer.next_row_group().map_err(damaged)?;
    let mut i = 0;
    while let Some(mut column) = group.next_column().map_err(damaged)? {
        let cells = rows.iter().map(|r| cell(spec, r, i));
        let written = match layout(spec)[i].1 {
            Kind::U64 => column.typed::<Int64Type>().write_batch(
                &cells
                    .map(|c| if let Cell::U64(v) = c { v as i64 } else { 0 })
                    .collect::<Vec<_>>(),
                None,
                None,
            ),
            Kind::I32 => column.typed::<Int32Type>().write_batch(
                &cells
                    .map(|c| if let Cell::I32(v) = c { v } else { 0 })
                    .collect::<Vec<_>>(),
                None,
                None,
            ),
            Kind::F64 => column.typed::<DoubleType>().write_batch(
                &cells
                    .map(|c| if let Cell::F64(v) = c { v } else { f64::NAN })
                    .collect::<Vec<_>>(),
                None,
                None,
            ),
            Kind::Text => column.typed::<ByteArrayType>().write_batch(
                &cells
                    .map(|c| ByteArray::from(if let Cell::Text(v) = c { v } else { "" }))
                    .collect::<Vec<_>>(),
                None,
                None,
            ),
        };
        written.map_err(damaged)?;
        column.close().map_err(damaged)?;
        i += 1;
    }
    group.close().map_err(damaged)?;
    let file = writer.into_inner().map_err(damaged)?;
    file.commit().map_err(MapError::io(path))
}

/// A shard or merged map as read back.
#[derive(Debug, Clone)]
pub struct MapFile {
    /// The map it belongs to.
    pub spec: MapSpec,
    /// Its shard, `None` for a merged map.
    pub shard: Option<Shard>,
    /// Its rows, in file order.
    pub rows: Vec<PointResult>,
}

/// Reads a file [`write`] wrote. Anything else — not Parquet, truncated, other columns,
/// metadata missing or unreadable — is [`MapError::Damaged`] naming what is wrong.
pub fn read(path: &Path) -> Result<MapFile, MapError> {
    let damaged = |reason: String| MapError::Damaged {
        path: path.to_owned(),
        reason,
    };
    let file = File::open(path).map_err(MapError::io(path))?;
    // the parquet crate may panic on some malformed input: a damaged file, not a crash
    let reader = std::panic::catch_unwind(move || SerializedFileReader::new(file))
        .map_err(|_| damaged("the Parquet reader gave up on its structure".into()))?
        .map_err(|e| damaged(e.to_string()))?;
    let kv = reader
        .metadata()
        .file_metadata()
        .key_value_metadata()
        .cloned()
        .unwrap_or_default();
    let (spec, shard) = identity_of(&kv).map_err(damaged)?;
    let expected: Vec<String> = layout(&spec).into_iter().map(|(n, _)| n).collect();
    let found: Vec<String> = reader
        .metadata()
        .file_metadata()
        .schema_descr()
        .columns()
        .iter()
        .map(|c| c.name().to_owned())
        .collect();
    if found != expected {
        return Err(damaged(format!("columns {found:?}, expected {expected:?}")));
    }
    let rows = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| read_rows(&reader, &spec)))
        .map_err(|_| damaged("the Parquet reader gave up on a page".into()))?
        .map_err(damaged)?;
    Ok(MapFile { spec, shard, rows })
}

fn read_rows(
    reader: &SerializedFileReader<File>,
    spec: &MapSpec,
) -> Result<Vec<PointResult>, String> {
    let axes = spec.grid.axes.len();
    let mut rows = Vec::new();
    for row in reader.get_row_iter(None).map_err(|e| e.to_string())? {
        let row = row.map_err(|e| e.to_string())?;
        let mut result = blank(axes);
        for (i, (name, field)) in row.get_column_iter().enumerate() {
            let ok = match (i, field) {
                (0, f) => (INDEX.set)(&mut result, f),
                (i, Field::Double(v)) if (1..=axes).contains(&i) => {
                    result.axis_values[i - 1] = *v;
                    true
                }
                (i, f) if i > axes => (STATISTICS[i - 1 - axes].set)(&mut result, f),
                _ => false,
            };
            if !ok {
                return Err(format!("column `{name}` has an unexpected value {field}"));
            }
        }
        rows.push(result);
    }
    Ok(rows)
}

fn blank(axes: usize) -> PointResult {
    PointResult::empty(0, vec![f64::NAN; axes])
}

/// The map and shard a file belongs to, from its footer alone (the rows are not read).
pub fn read_identity(path: &Path) -> Result<(MapSpec, Option<Shard>), MapError> {
    let damaged = |reason: String| MapError::Damaged {
        path: path.to_owned(),
        reason,
    };
    let file = File::open(path).map_err(MapError::io(path))?;
    let reader = std::panic::catch_unwind(move || SerializedFileReader::new(file))
        .map_err(|_| damaged("the Parquet reader gave up on its structure".into()))?
        .map_err(|e| damaged(e.to_string()))?;
    let kv = reader
        .metadata()
        .file_metadata()
        .key_value_metadata()
        .cloned()
        .unwrap_or_default();
    identity_of(&kv).map_err(damaged)
}

/// The map and shard named by a file's key-value metadata.
fn identity_of(kv: &[KeyValue]) -> Result<(MapSpec, Option<Shard>), String> {
    let value = |key: &str| {
        kv.iter()
            .find(|e| e.key == key)
            .and_then(|e| e.value.clone())
    };
    let spec: MapSpec =
        serde_json::from_str(&value(SPEC_KEY).ok_or(format!("no `{SPEC_KEY}` metadata"))?)
            .map_err(|e| format!("`{SPEC_KEY}` metadata: {e}"))?;
    let shard = match value(SHARD_KEY).as_deref() {
        Some(MERGED) => None,
        Some(text) => Some(text.parse().map_err(|e: MapError| e.to_string())?),
        None => return Err(format!("no `{SHARD_KEY}` metadata")),
    };
    // nothing is sized by a grid read from a file before it passes the limits a new one does
    spec.grid
        .check_size(spec.seeds_per_point)
        .map_err(|e| format!("`{SPEC_KEY}` metadata: {e}"))?;
    Ok((spec, shard))
}
