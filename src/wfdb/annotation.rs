//! MIT-format annotations (`annot(5)`): 16-bit little-endian words, the top 6 bits a code A, the
//! low 10 bits the time I since the previous annotation. An interval over 1023 is preceded by a
//! SKIP (A = 59, I = 0, then the interval as a 32-bit PDP-11 long: high 16 bits first, each half
//! least significant byte first) and written with I = 0; AUX (A = 63) carries I bytes of text,
//! padded to even length; a zero word ends the file.
//!
//! Annotation times count ticks of the file's time resolution. Without a statement that is the
//! record's frame rate; a multi-frequency record annotated at its ECG's sample rate says so
//! first, as the WFDB library does (`lib/annot.c`): a NOTE at time 0 whose text is
//! `## time resolution: <ticks per second>`. The WFDB library and `wfdb.rdann` both read it.

/// Annotation codes used here (`<wfdb/ecgcodes.h>`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AnnotationCode {
    /// `N`, a normal beat.
    Normal,
    /// A comment.
    Note,
}

impl AnnotationCode {
    /// The 6-bit code.
    pub fn code(self) -> u16 {
        match self {
            AnnotationCode::Normal => 1,
            AnnotationCode::Note => 22,
        }
    }
}

const SKIP: u16 = 59;
const AUX: u16 = 63;
/// The largest interval an annotation word holds.
const MAX_INTERVAL: u64 = 1023;
/// The largest interval one SKIP holds (`MAXSKIP` of the WFDB library).
const MAX_SKIP: u64 = 0x7fff_ffff;

fn word(out: &mut Vec<u8>, code: u16, interval: u16) {
    out.extend_from_slice(&((code << 10) | (interval & 0x3ff)).to_le_bytes());
}

/// Writes annotations in time order, keeping the time of the last one.
#[derive(Debug, Clone, Default)]
pub struct AnnotationEncoder {
    last_tick: u64,
}

impl AnnotationEncoder {
    /// An encoder at time 0.
    pub fn new() -> AnnotationEncoder {
        AnnotationEncoder::default()
    }

    /// The time-resolution note; must come first (time 0).
    pub fn time_resolution(&mut self, out: &mut Vec<u8>, ticks_per_s: f64) {
        let text = format!("## time resolution: {ticks_per_s}");
        word(out, AnnotationCode::Note.code(), 0);
        word(out, AUX, text.len() as u16);
        out.extend_from_slice(text.as_bytes());
        if text.len() % 2 == 1 {
            out.push(0);
        }
    }

    /// An annotation at `tick` (≥ the previous one's).
    pub fn annotate(&mut self, out: &mut Vec<u8>, tick: u64, code: AnnotationCode) {
        debug_assert!(tick >= self.last_tick);
        let mut delta = tick.saturating_sub(self.last_tick);
        while delta > MAX_SKIP {
            skip(out, MAX_SKIP);
            delta -= MAX_SKIP;
        }
        if delta > MAX_INTERVAL {
            skip(out, delta);
            delta = 0;
        }
        word(out, code.code(), delta as u16);
        self.last_tick = tick;
    }

    /// The time of the last annotation, ticks.
    pub fn last_tick(&self) -> u64 {
        self.last_tick
    }

    /// The end-of-file word.
    pub fn end(&self, out: &mut Vec<u8>) {
        word(out, 0, 0);
    }
}

fn skip(out: &mut Vec<u8>, interval: u64) {
    word(out, SKIP, 0);
    let n = interval as u32;
    out.extend_from_slice(&((n >> 16) as u16).to_le_bytes());
    out.extend_from_slice(&(n as u16).to_le_bytes());
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn short_intervals_fit_the_word_and_long_ones_take_a_skip() {
        let mut enc = AnnotationEncoder::new();
        let mut out = Vec::new();
        enc.annotate(&mut out, 500, AnnotationCode::Normal);
        enc.annotate(&mut out, 500 + 70_000, AnnotationCode::Normal);
        enc.end(&mut out);
        assert_eq!(
            out,
            [
                // N after 500: 1 << 10 | 500 = 0x05f4
                0xf4, 0x05, //
                // SKIP 70000 = 0x0001_1170: word 0xec00, then high half 0x0001, low half 0x1170
                0x00, 0xec, 0x01, 0x00, 0x70, 0x11, //
                // N with I = 0
                0x00, 0x04, //
                0x00, 0x00
            ]
        );
    }

    #[test]
    fn the_time_resolution_note_is_the_wfdb_librarys() {
        let mut out = Vec::new();
        AnnotationEncoder::new().time_resolution(&mut out, 500.0);
        let text = b"## time resolution: 500";
        assert_eq!(out[..4], [0x00, 22 << 2, text.len() as u8, 63 << 2]);
        assert_eq!(&out[4..4 + text.len()], text);
        assert_eq!(out.len(), 4 + text.len() + 1, "odd length padded");
    }
}
