//! [`EcgTrace`]: each `ecg` topic's samples again, one live-view message per sample, on a
//! channel of its own (`<ecg topic>/trace`).
//!
//! Why: a Foxglove or Lichtblick Plot series takes one value per message, and an `ecg` message
//! is a block of samples (25 at the default 500 Hz and `ecg_block_s` 0.05), so a Plot of
//! `/ecg.samples_mv[0]` shows one sample in 25: a 20-Hz trace that misses most R peaks. The
//! trace channel gives the Plot every sample at its own time, so the ECG strip is the full-rate
//! waveform whatever the block size. It exists only in the live view (DDS and recordings carry
//! the blocks); its messages are JSON, one of the encodings the Foxglove apps decode without
//! a schema of ours in a ROS package:
//!
//! ```json
//! {"header":{"stamp":{"sec":1766318400,"nsec":2000000},"frame_id":""},
//!  "sample_index":1,"sim_time_s":0.002,"mv":-0.0123,"r_peak":false}
//! ```
//!
//! `header.stamp` (and the message's log time) is the sample's true time on ROS time: the
//! block's stamp plus `k / sample_rate_hz`, rounded to the nanosecond. A sample's value is
//! written with Rust's shortest round-trip formatting, so it parses back to the same `f64`.

use crate::interfaces::{Ecg, RosInterface};

use super::server::{ChannelFactory, LiveChannel, LiveViewError};

/// The trace channel of the `ecg` topic `ecg_topic`.
pub fn trace_topic(ecg_topic: &str) -> String {
    format!("{ecg_topic}/trace")
}

/// The trace's schema name (JSON Schema `title`).
pub const SCHEMA_NAME: &str = "sh_cardio.EcgTraceSample";

/// The JSON Schema of one trace message.
pub const JSON_SCHEMA: &str = r#"{"title":"sh_cardio.EcgTraceSample","description":"One sample of the synthetic ECG (sh_cardio_msgs/msg/Ecg), live view only","type":"object","properties":{"header":{"type":"object","properties":{"stamp":{"type":"object","properties":{"sec":{"type":"integer"},"nsec":{"type":"integer"}},"required":["sec","nsec"]},"frame_id":{"type":"string"}},"required":["stamp","frame_id"]},"sample_index":{"type":"integer","description":"first_sample_index + position in the block"},"sim_time_s":{"type":"number","description":"simulated time of the sample since start or reset [s]"},"mv":{"type":"number","description":"the lead's voltage [mV]"},"r_peak":{"type":"boolean","description":"the sample carries a model R peak"}},"required":["header","sample_index","sim_time_s","mv","r_peak"]}"#;

/// One `ecg` topic's trace channel.
#[derive(Clone)]
pub struct EcgTrace {
    channel: LiveChannel,
}

impl EcgTrace {
    /// The trace of the `ecg` topic `ecg_topic`, on `factory`'s live view.
    pub fn open(factory: &ChannelFactory, ecg_topic: &str) -> Result<EcgTrace, LiveViewError> {
        let channel = factory.json_channel(
            &trace_topic(ecg_topic),
            SCHEMA_NAME,
            JSON_SCHEMA.as_bytes().to_vec(),
        )?;
        Ok(EcgTrace { channel })
    }

    /// The trace of `topic` if its type (`ros_type`, e.g. `sh_cardio_msgs/msg/Ecg`) is `Ecg`;
    /// `None` for other types, and when the live view refuses the channel (logged).
    pub fn for_topic(factory: &ChannelFactory, topic: &str, ros_type: &str) -> Option<EcgTrace> {
        if ros_type != Ecg::TYPE.ros_name() {
            return None;
        }
        EcgTrace::open(factory, topic)
            .map_err(|e| log::warn!("live view: {}", crate::error_text::one_line(&e)))
            .ok()
    }

    /// Whether a client is subscribed.
    pub fn is_watched(&self) -> bool {
        self.channel.is_watched()
    }

    /// Sends every sample of `block` (stamped `stamp_ns`, its first sample's time on ROS time,
    /// ns), when a client is subscribed.
    pub fn log(&self, block: &Ecg, stamp_ns: u64) {
        if !self.is_watched() {
            return;
        }
        for (stamp_ns, json) in messages(block, stamp_ns) {
            self.channel.log_bytes(json.as_bytes(), stamp_ns);
        }
    }
}

/// The trace messages of `block`, each with its stamp (ns on ROS time).
fn messages(block: &Ecg, stamp_ns: u64) -> impl Iterator<Item = (u64, String)> + '_ {
    let step_ns = if block.sample_rate_hz > 0.0 {
        1e9 / block.sample_rate_hz
    } else {
        0.0
    };
    let mut peaks = block.r_peak_offsets.iter().copied().peekable();
    block
        .samples_mv
        .iter()
        .enumerate()
        .map(move |(k, &mv)| {
            let at_ns = stamp_ns + (k as f64 * step_ns).round() as u64;
            while peaks.next_if(|&o| (o as usize) < k).is_some() {}
            let r_peak = peaks.next_if_eq(&(k as u32)).is_some();
            let index = block.first_sample_index + k as u64;
            let sim_time_s = if block.sample_rate_hz > 0.0 {
                index as f64 / block.sample_rate_hz
            } else {
                block.sim_time_s
            };
            let json = format!(
                r#"{{"header":{{"stamp":{{"sec":{},"nsec":{}}},"frame_id":""}},"sample_index":{index},"sim_time_s":{sim_time_s:?},"mv":{},"r_peak":{r_peak}}}"#,
                at_ns / 1_000_000_000,
                at_ns % 1_000_000_000,
                json_number(mv),
            );
            (at_ns, json)
        })
}

/// `v` as a JSON number (JSON has no NaN or infinity: those become `null`, which a sample
/// never is).
fn json_number(v: f64) -> String {
    if v.is_finite() {
        format!("{v:?}")
    } else {
        "null".into()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn block() -> Ecg {
        Ecg {
            first_sample_index: 250,
            sample_rate_hz: 500.0,
            sim_time_s: 0.5,
            samples_mv: vec![0.1, -0.25, 1.125, 1e-7],
            r_peak_offsets: vec![2],
            r_peak_beat_indices: vec![7],
            ..Ecg::default()
        }
    }

    #[test]
    fn one_message_per_sample_at_its_own_time_with_its_exact_value() {
        let stamp = 1_766_318_400_999_000_000;
        let out: Vec<(u64, String)> = messages(&block(), stamp).collect();
        assert_eq!(out.len(), 4);
        for (k, (at, json)) in out.iter().enumerate() {
            assert_eq!(*at, stamp + 2_000_000 * k as u64);
            let v: serde_json::Value = serde_json::from_str(json).unwrap();
            assert_eq!(v["sample_index"], 250 + k as u64);
            assert_eq!(
                v["mv"].as_f64().unwrap().to_bits(),
                block().samples_mv[k].to_bits()
            );
            assert_eq!(v["r_peak"], k == 2);
            assert_eq!(
                v["header"]["stamp"]["sec"].as_u64().unwrap() * 1_000_000_000
                    + v["header"]["stamp"]["nsec"].as_u64().unwrap(),
                *at
            );
            assert_eq!(v["sim_time_s"].as_f64(), Some((250 + k) as f64 / 500.0));
        }
        // the second sample crosses into the next second
        assert_eq!(out[1].0, 1_766_318_401_001_000_000);
    }

    #[test]
    fn the_schema_is_json_and_names_every_field_a_message_has() {
        let schema: serde_json::Value = serde_json::from_str(JSON_SCHEMA).unwrap();
        assert_eq!(schema["title"], SCHEMA_NAME);
        let (_, json) = messages(&block(), 0).next().unwrap();
        let message: serde_json::Value = serde_json::from_str(&json).unwrap();
        let declared = schema["properties"].as_object().unwrap();
        for key in message.as_object().unwrap().keys() {
            assert!(declared.contains_key(key), "{key} is not in the schema");
        }
        for key in schema["required"].as_array().unwrap() {
            assert!(
                message.get(key.as_str().unwrap()).is_some(),
                "{key} missing"
            );
        }
        assert_eq!(trace_topic("/patient_003/ecg"), "/patient_003/ecg/trace");
    }
}
