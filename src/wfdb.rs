//! PhysioNet WFDB records, written from this crate's signals: a header (`.hea`), one signal file
//! (`.dat`, format 16) holding every signal, multi-frequency if the signals' rates differ, and
//! an MIT-format annotation file (`.atr`).
//!
//! Written from PhysioNet's specifications (WFDB Applications Guide: `header(5)`, `signal(5)`,
//! `annot(5)`) and checked against the `wfdb` Python package (`tests/ecg_wfdb.rs`). The
//! encoders are sans-io (bytes and text from values); [`writer`] puts them into files that
//! appear only when the record is complete and never replace an existing record.
//!
//! | module | owns |
//! |---|---|
//! | [`header`] | the record and signal specification lines, info comments |
//! | [`signal`] | physical values to ADC units, format 16 frames, checksums |
//! | [`annotation`] | MIT annotation words: codes, SKIP, the time-resolution note, the end mark |
//! | [`writer`] | a record on disk: no-clobber, complete-or-nothing files |

pub mod annotation;
pub mod header;
pub mod signal;
pub mod writer;

pub use annotation::AnnotationCode;
pub use header::{RecordSpec, SignalSpec};
pub use writer::{RecordWriter, WfdbError, WrittenRecord};
