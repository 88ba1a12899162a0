//! [`RawCdr`]: republishing a recorded payload without decoding it.
//!
//! A DDS writer serializes a sample as the 4-byte encapsulation header followed by the CDR
//! body, with alignment counted from the start of the body. A serde tuple of `u8` makes the CDR
//! serializer emit each byte as-is (no length prefix, no padding), so serializing the recorded
//! body this way reproduces the recorded payload byte for byte.

use serde::ser::{Serialize, SerializeTuple, Serializer};

/// A little-endian CDR body (the recorded payload without its encapsulation header).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RawCdr(pub Vec<u8>);

impl RawCdr {
    /// The body of a recorded payload, if it is little-endian plain CDR (`00 01 xx xx`), which
    /// is what the publisher's serializer writes. `None` for anything else (big-endian, XCDR2).
    pub fn from_payload(payload: &[u8]) -> Option<Self> {
        match payload {
            [0x00, 0x01, _, _, body @ ..] => Some(Self(body.to_vec())),
            _ => None,
        }
    }
}

impl Serialize for RawCdr {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let mut tuple = serializer.serialize_tuple(self.0.len())?;
        for byte in &self.0 {
            tuple.serialize_element(byte)?;
        }
        tuple.end()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::interfaces::{messages::header_at, to_cdr, Heartbeat};

    #[test]
    fn a_raw_body_serializes_to_the_recorded_payload_byte_for_byte() {
        let beat = Heartbeat {
            header: header_at(1_234_567_890),
            beat_index: 7,
            rr_interval_s: 0.8123,
            systolic_mmhg: 139.5,
            ..Heartbeat::default()
        };
        let recorded = to_cdr(&beat).unwrap();
        let raw = RawCdr::from_payload(&recorded).unwrap();
        assert_eq!(to_cdr(&raw).unwrap(), recorded);
    }

    #[test]
    fn big_endian_payloads_are_not_taken_as_raw_little_endian() {
        assert!(RawCdr::from_payload(&[0, 0, 0, 0, 1, 2]).is_none());
        assert!(RawCdr::from_payload(&[0, 1]).is_none());
    }
}
