//! The node's [`Analyser`]: [`crate::hrv::analyse`] with the method preset the `method`
//! parameter names, after Lipponen & Tarvainen artefact correction
//! ([`crate::hrv::artefacts::correct`]) when `artefact_correction` is on.

use crate::hrv::{self, artefacts, Method, RrSeries};

use super::driver::{Analyser, Analysis};
use super::settings::HrvSettings;

/// The full HRV panel.
#[derive(Debug, Clone, Copy, Default)]
pub struct Panel;

impl Analyser for Panel {
    fn analyse(&self, series: &RrSeries, settings: &HrvSettings) -> Analysis {
        // The settings' check admits only names `Method::from_name` knows (a test holds the
        // two lists together); the default is the documented fallback all the same.
        let method = Method::from_name(&settings.method).unwrap_or_else(|_| Method::neurokit2());
        let corrected = if settings.artefact_correction {
            // A window too short for the detector is analysed as it is (its metrics then say
            // what they lack); nothing was corrected.
            artefacts::correct(series).ok()
        } else {
            None
        };
        let (series, beats_corrected) = match &corrected {
            Some(c) => (&c.series, c.corrected),
            None => (series, 0),
        };
        Analysis {
            metrics: hrv::analyse(series, &method),
            beats_used: series.rr_ms.len(),
            beats_corrected,
            method_summary: method.summary(),
            interpolation_rate_hz: method.interpolation_rate_hz,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ros::hrv_node::settings::METHODS;

    #[test]
    fn every_method_the_parameter_admits_is_a_preset() {
        for name in METHODS {
            assert!(Method::from_name(name).is_ok(), "{name}");
        }
    }

    #[test]
    fn a_regular_five_minute_window_gives_finite_physiological_numbers() {
        // 0.8 s ± a 0.25 Hz respiratory modulation of 30 ms.
        let mut series = RrSeries::default();
        let mut t = 0.0;
        while t < 300.0 {
            let rr_s = 0.8 + 0.03 * (2.0 * std::f64::consts::PI * 0.25 * t).sin();
            t += rr_s;
            series.time_s.push(t);
            series.rr_ms.push(rr_s * 1000.0);
        }
        let analysis = Panel.analyse(&series, &HrvSettings::default());
        let m = &analysis.metrics;
        assert!((m.mean_rr_ms.unwrap() - 800.0).abs() < 5.0);
        assert!((m.mean_hr_bpm.unwrap() - 75.0).abs() < 1.0);
        assert!(m.rmssd_ms.unwrap() > 0.0);
        let peak = m.hf_peak_hz.unwrap();
        assert!((0.2..0.3).contains(&peak), "HF peak at {peak} Hz");
        assert_eq!(analysis.beats_used, series.rr_ms.len());
        assert!(!analysis.method_summary.is_empty());
    }
}
