//! Time-stamped annotation lists (TALs, EDF+ specification section 2.2.2): `+onset`, byte 20,
//! the annotation text, byte 20, byte 0; the onset in seconds after the file's start, with a
//! decimal fraction. The first TAL of every data record is its time keeping: the record's start
//! with an empty annotation (section 2.2.4). Unused bytes of the annotation signal are 0.

/// The separator after an onset and after each annotation (byte 20).
const SEPARATOR: u8 = 0x14;
/// Decimal places an onset is written with: 0.1 µs, below every sample period this crate writes.
pub const ONSET_DECIMALS: u32 = 7;

/// The onset of `tick` at `ticks_per_s`, s, as written: `+` then the seconds with up to
/// [`ONSET_DECIMALS`] decimals and no trailing zeros. For a whole tick rate the division is
/// done in integers, so the onset is the tick's exact time rounded to the last place.
pub fn onset(tick: u64, ticks_per_s: f64) -> String {
    let scale = 10u128.pow(ONSET_DECIMALS);
    let units = if ticks_per_s.fract() == 0.0 && (1.0..1e12).contains(&ticks_per_s) {
        let rate = ticks_per_s as u128;
        (tick as u128 * scale * 2 + rate) / (rate * 2)
    } else {
        (tick as f64 / ticks_per_s * scale as f64).round() as u128
    };
    let (whole, fraction) = (units / scale, units % scale);
    if fraction == 0 {
        return format!("+{whole}");
    }
    let digits = format!("{fraction:0width$}", width = ONSET_DECIMALS as usize);
    format!("+{whole}.{}", digits.trim_end_matches('0'))
}

/// Bytes of the time-keeping TAL whose onset is `onset`.
pub fn time_keeping_len(onset: &str) -> usize {
    annotation_len(onset, "")
}

/// Appends the time-keeping TAL of a data record that starts at `onset`: an empty annotation.
pub fn time_keeping(out: &mut Vec<u8>, onset: &str) {
    annotation(out, onset, "");
}

/// Bytes of the TAL of `text` at `onset`.
pub fn annotation_len(onset: &str, text: &str) -> usize {
    onset.len() + text.len() + 3
}

/// Appends the TAL of one annotation `text` at `onset` (no duration).
pub fn annotation(out: &mut Vec<u8>, onset: &str, text: &str) {
    out.extend_from_slice(onset.as_bytes());
    out.push(SEPARATOR);
    out.extend_from_slice(text.as_bytes());
    out.extend_from_slice(&[SEPARATOR, 0]);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn onsets_are_exact_decimal_seconds_without_trailing_zeros() {
        assert_eq!(onset(0, 500.0), "+0");
        assert_eq!(onset(1000, 500.0), "+2");
        assert_eq!(onset(1, 500.0), "+0.002");
        assert_eq!(onset(250_001, 500.0), "+500.002");
        assert_eq!(onset(7, 125.0), "+0.056");
        assert_eq!(
            onset(1, 360.0),
            "+0.0027778",
            "rounded at the seventh place"
        );
        assert_eq!(onset(359, 360.0), "+0.9972222");
        assert_eq!(onset(1, 3.0), "+0.3333333");
        assert_eq!(
            onset(3, 62.5),
            "+0.048",
            "a fractional rate in floating point"
        );
        // every onset of an hour at 1000 Hz reads back as its tick
        for tick in (0..3_600_000u64).step_by(997) {
            let text = onset(tick, 1000.0);
            let back: f64 = text[1..].parse().unwrap();
            assert_eq!((back * 1000.0).round() as u64, tick, "{text}");
        }
    }

    #[test]
    fn tals_are_onset_separators_text_and_a_zero() {
        let mut out = Vec::new();
        time_keeping(&mut out, "+12");
        assert_eq!(out, b"+12\x14\x14\x00");
        assert_eq!(out.len(), time_keeping_len("+12"));
        out.clear();
        annotation(&mut out, "+12.346", "N");
        assert_eq!(out, b"+12.346\x14N\x14\x00");
        assert_eq!(out.len(), annotation_len("+12.346", "N"));
    }
}
