//! An analysis result ([`crate::hrv::HrvMetrics`]) as the wire message's metric fields: a value
//! where there is one, NaN plus a `field:reason_code` entry in `not_computed` where there is
//! not. A value that is not finite (which the analysis promises never to return) is treated as
//! `undefined` rather than passed off as a number.

use crate::hrv::{HrvMetrics, Metric, NotComputed};
use crate::interfaces::HrvMetrics as HrvMetricsMessage;

/// The value to publish for `metric`, noting it in `not_computed` when it has none.
fn published(name: &str, metric: Metric, not_computed: &mut Vec<String>) -> f64 {
    match metric {
        Ok(value) if value.is_finite() => value,
        Ok(_) => {
            not_computed.push(format!("{name}:{}", NotComputed::Undefined.code()));
            f64::NAN
        }
        Err(why) => {
            not_computed.push(format!("{name}:{}", why.code()));
            f64::NAN
        }
    }
}

/// Copies every metric of the panel into `message`. The destructuring names every field of
/// [`HrvMetrics`] without `..`, so a metric added to the analysis fails to compile here until
/// the message has it too.
macro_rules! copy_panel {
    ($metrics:expr, $message:expr, $($field:ident),* $(,)?) => {{
        let HrvMetrics { $($field),* } = $metrics;
        let mut not_computed = Vec::new();
        $( $message.$field = published(stringify!($field), *$field, &mut not_computed); )*
        $message.not_computed = not_computed;
    }};
}

/// Writes `metrics` into `message`'s metric fields and its `not_computed` list (replaced).
pub fn fill_metrics(metrics: &HrvMetrics, message: &mut HrvMetricsMessage) {
    copy_panel!(
        metrics,
        message,
        mean_rr_ms,
        sdnn_ms,
        rmssd_ms,
        sdsd_ms,
        pnn50_percent,
        pnn20_percent,
        mean_hr_bpm,
        sd_hr_bpm,
        vlf_power_ms2,
        lf_power_ms2,
        hf_power_ms2,
        total_power_ms2,
        lf_hf_ratio,
        lf_nu,
        hf_nu,
        lf_peak_hz,
        hf_peak_hz,
        sd1_ms,
        sd2_ms,
        sd1_sd2_ratio,
        dfa_alpha1,
        dfa_alpha2,
        sample_entropy,
    );
}

/// A panel with every metric `Err(why)` (a window without beats, and tests).
pub fn none_computed(why: NotComputed) -> HrvMetrics {
    HrvMetrics {
        mean_rr_ms: Err(why),
        sdnn_ms: Err(why),
        rmssd_ms: Err(why),
        sdsd_ms: Err(why),
        pnn50_percent: Err(why),
        pnn20_percent: Err(why),
        mean_hr_bpm: Err(why),
        sd_hr_bpm: Err(why),
        vlf_power_ms2: Err(why),
        lf_power_ms2: Err(why),
        hf_power_ms2: Err(why),
        total_power_ms2: Err(why),
        lf_hf_ratio: Err(why),
        lf_nu: Err(why),
        hf_nu: Err(why),
        lf_peak_hz: Err(why),
        hf_peak_hz: Err(why),
        sd1_ms: Err(why),
        sd2_ms: Err(why),
        sd1_sd2_ratio: Err(why),
        dfa_alpha1: Err(why),
        dfa_alpha2: Err(why),
        sample_entropy: Err(why),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::interfaces::definition::parse_fields;
    use crate::interfaces::RosInterface;

    #[test]
    fn a_metric_without_value_is_nan_and_listed_with_its_reason() {
        let mut metrics = none_computed(NotComputed::WindowTooShort {
            have_s: 30.0,
            need_s: 120.0,
        });
        metrics.rmssd_ms = Ok(42.5);
        metrics.sdnn_ms = Ok(f64::INFINITY);
        let mut message = HrvMetricsMessage::default();
        fill_metrics(&metrics, &mut message);
        assert_eq!(message.rmssd_ms, 42.5);
        assert!(message.lf_power_ms2.is_nan());
        assert!(
            message.sdnn_ms.is_nan(),
            "a non-finite value is not published"
        );
        assert_eq!(message.not_computed.len(), 22);
        assert!(message
            .not_computed
            .contains(&"lf_power_ms2:window_too_short".to_string()));
        assert!(message
            .not_computed
            .contains(&"sdnn_ms:undefined".to_string()));
        assert!(!message
            .not_computed
            .iter()
            .any(|e| e.starts_with("rmssd_ms:")));
    }

    #[test]
    fn every_listed_name_is_a_float64_field_of_the_message() {
        let fields = parse_fields(HrvMetricsMessage::DEFINITION).unwrap();
        let mut message = HrvMetricsMessage::default();
        fill_metrics(&none_computed(NotComputed::Undefined), &mut message);
        assert_eq!(message.not_computed.len(), 23, "the panel has 23 metrics");
        for entry in &message.not_computed {
            let (name, code) = entry.split_once(':').unwrap();
            assert_eq!(code, "undefined");
            let field = fields.iter().find(|f| f.name == name);
            assert_eq!(
                field.map(|f| f.type_name.as_str()),
                Some("float64"),
                "{name}"
            );
        }
    }
}
