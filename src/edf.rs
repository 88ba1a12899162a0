//! EDF+ files (European Data Format with annotations; Kemp & Olivan, Clin. Neurophysiol.
//! 114 (2003) 1755-1761, and the specification at edfplus.info): the signals and beats a WFDB
//! record of this crate holds, in the format that sleep, EEG and many HRV tools (EDFbrowser,
//! MNE, Kubios) open. One continuous file (`EDF+C`): a 256-byte header, 256 bytes per signal,
//! then data records of a fixed duration, each holding every signal's samples of that time
//! (16-bit two's complement, least significant byte first, one signal after the other) and an
//! `EDF Annotations` signal: the record's time-keeping annotation and an `N` (normal beat, the
//! MIT code the `.atr` file uses) at every R peak.
//!
//! Written from the specification and checked with two readers this crate did not write:
//! `pyedflib` (a binding of Teunis van Beelen's EDFlib, which refuses a file that breaks the
//! EDF+ rules) and `edfio` (`tests/ecg_edf.rs`). The encoders are sans-io (bytes from values);
//! [`writer`] puts them into a file that appears only when complete and never replaces one.
//!
//! | module | owns |
//! |---|---|
//! | [`header`] | the fixed-width ASCII header: identification, data-record layout, the signals' scaling |
//! | [`annotation`] | time-stamped annotation lists (TALs): onsets, the record's time keeping |
//! | [`writer`] | a file on disk: data records as samples arrive, the header completed at the end |

pub mod annotation;
pub mod header;
pub mod writer;

pub use header::{EdfHeader, EdfSignal};
pub use writer::{EdfError, EdfWriter, WrittenEdf};
