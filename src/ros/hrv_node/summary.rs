//! The ward monitor's summary: every followed patient's latest window in one place, the
//! `/hrv_summary` message made from it, and a headline for the log. Pure: the runner feeds it
//! what each patient's driver computed and asks for the message on its timer.
//!
//! A patient's regime is [`crate::hrv::regime`]'s rule (the regime maps' own) over its latest
//! window: the number of distinct RR values at 5 ms. A window still holding a run's transient
//! or a parameter change reads as what it holds, so a patient settles into its regime once its
//! window has moved past them (docs/WARD.md, "The ward monitor").

use crate::hrv::regime::{regime_of, Regime};
use crate::interfaces::{HrvMetrics as HrvMetricsMessage, HrvSummary, Time};

use super::driver::{DriverCounts, StoreCounts, WindowFacts};

/// One patient as the summary sees it.
#[derive(Debug, Clone, PartialEq)]
struct PatientView {
    namespace: String,
    /// The latest window and its figures, `None` before the first.
    latest: Option<Latest>,
    counts: DriverCounts,
    store: StoreCounts,
}

#[derive(Debug, Clone, PartialEq)]
struct Latest {
    facts: WindowFacts,
    beats_used: u32,
    mean_hr_bpm: f64,
    sdnn_ms: f64,
    rmssd_ms: f64,
}

impl PatientView {
    fn regime(&self) -> Option<Regime> {
        self.latest
            .as_ref()
            .and_then(|l| regime_of(l.facts.rr_distinct))
    }
}

/// Every followed patient's latest window, in the order the monitor was given them.
#[derive(Debug, Clone, PartialEq)]
pub struct WardSummary {
    patients: Vec<PatientView>,
}

impl WardSummary {
    /// A summary of `namespaces`, none analysed yet.
    pub fn new(namespaces: impl IntoIterator<Item = String>) -> Self {
        WardSummary {
            patients: namespaces
                .into_iter()
                .map(|namespace| PatientView {
                    namespace,
                    latest: None,
                    counts: DriverCounts::default(),
                    store: StoreCounts::default(),
                })
                .collect(),
        }
    }

    /// Patient `slot`'s counters after a beat (refused beats change them without an update).
    pub fn on_counts(&mut self, slot: usize, counts: DriverCounts, store: StoreCounts) {
        if let Some(p) = self.patients.get_mut(slot) {
            p.counts = counts;
            p.store = store;
        }
    }

    /// Patient `slot` computed `message` over a window that looked like `facts`.
    pub fn on_update(&mut self, slot: usize, message: &HrvMetricsMessage, facts: WindowFacts) {
        if let Some(p) = self.patients.get_mut(slot) {
            p.latest = Some(Latest {
                facts,
                beats_used: message.beats_used,
                mean_hr_bpm: message.mean_hr_bpm,
                sdnn_ms: message.sdnn_ms,
                rmssd_ms: message.rmssd_ms,
            });
        }
    }

    /// The `/hrv_summary` message, stamped `stamp`.
    pub fn message(&self, stamp: Time) -> HrvSummary {
        let mut out = HrvSummary {
            patients: saturate(self.patients.len()),
            ..HrvSummary::default()
        };
        out.header.stamp = stamp;
        for p in &self.patients {
            match p.regime() {
                Some(Regime::Regular) => out.regular += 1,
                Some(Regime::Periodic(_)) => out.periodic += 1,
                Some(Regime::Irregular) => out.irregular += 1,
                None => out.awaiting += 1,
            }
            if p.store.refused > 0 {
                out.refusing += 1;
            }
            let latest = p.latest.as_ref();
            let figure = |f: fn(&Latest) -> f64| latest.map_or(f64::NAN, f);
            out.patient_namespace.push(p.namespace.clone());
            out.patient_regime
                .push(p.regime().map(Regime::label).unwrap_or_default());
            out.patient_rr_distinct.push(latest.map_or(0, |l| {
                u32::try_from(l.facts.rr_distinct).unwrap_or(u32::MAX)
            }));
            out.patient_window_end_s.push(figure(|l| l.facts.end_s));
            out.patient_beats_used
                .push(latest.map_or(0, |l| l.beats_used));
            out.patient_mean_hr_bpm.push(figure(|l| l.mean_hr_bpm));
            out.patient_sdnn_ms.push(figure(|l| l.sdnn_ms));
            out.patient_rmssd_ms.push(figure(|l| l.rmssd_ms));
            out.patient_beats_received.push(p.counts.received);
            out.patient_beats_refused.push(p.store.refused);
            out.patient_beats_missing.push(p.store.missing);
            out.patient_source_restarts.push(p.store.restarts);
        }
        out
    }

    /// One line for the log: the regime counts, then every patient not regular (by regime)
    /// and every patient refusing beats, e.g. `20 patients: 18 regular, 1 periodic, 1
    /// irregular, 0 awaiting; periodic-2: /patient_003; irregular: /patient_007; refusing
    /// beats: none`.
    pub fn headline(&self) -> String {
        let m = self.message(Time::default());
        let mut by_regime: std::collections::BTreeMap<String, Vec<&str>> = Default::default();
        for p in &self.patients {
            if let Some(r) = p.regime().filter(|r| *r != Regime::Regular) {
                by_regime.entry(r.label()).or_default().push(&p.namespace);
            }
        }
        let mut line = format!(
            "{} patients: {} regular, {} periodic, {} irregular, {} awaiting",
            m.patients, m.regular, m.periodic, m.irregular, m.awaiting
        );
        for (label, names) in &by_regime {
            line.push_str(&format!("; {label}: {}", names.join(" ")));
        }
        let refusing: Vec<String> = self
            .patients
            .iter()
            .filter(|p| p.store.refused > 0)
            .map(|p| format!("{} ({})", p.namespace, p.store.refused))
            .collect();
        line.push_str("; refusing beats: ");
        if refusing.is_empty() {
            line.push_str("none");
        } else {
            line.push_str(&refusing.join(" "));
        }
        line
    }
}

fn saturate(n: usize) -> u32 {
    u32::try_from(n).unwrap_or(u32::MAX)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn update(beats_used: u32, hr: f64) -> HrvMetricsMessage {
        HrvMetricsMessage {
            beats_used,
            mean_hr_bpm: hr,
            sdnn_ms: 2.0,
            rmssd_ms: 1.0,
            ..HrvMetricsMessage::default()
        }
    }

    fn facts(end_s: f64, rr_distinct: u64) -> WindowFacts {
        WindowFacts { end_s, rr_distinct }
    }

    fn ward() -> WardSummary {
        WardSummary::new((0..4).map(|i| format!("/patient_{i:03}")))
    }

    #[test]
    fn patients_are_counted_by_the_regime_of_their_latest_window() {
        let mut w = ward();
        w.on_update(0, &update(50, 60.0), facts(100.0, 1));
        w.on_update(1, &update(50, 70.0), facts(100.0, 2));
        w.on_update(2, &update(50, 80.0), facts(100.0, 400));
        let m = w.message(Time::from_nanos(5));
        assert_eq!(m.header.stamp, Time::from_nanos(5));
        assert_eq!(
            (m.patients, m.regular, m.periodic, m.irregular, m.awaiting),
            (4, 1, 1, 1, 1)
        );
        assert_eq!(
            m.patient_regime,
            ["regular", "periodic-2", "irregular", ""].map(String::from)
        );
        assert_eq!(m.patient_rr_distinct, [1, 2, 400, 0]);
        assert_eq!(m.patient_mean_hr_bpm[..3], [60.0, 70.0, 80.0]);
        assert!(m.patient_mean_hr_bpm[3].is_nan(), "no window yet");
        assert_eq!(m.patient_window_end_s[0], 100.0);
        // A later window replaces the earlier one.
        w.on_update(1, &update(50, 70.0), facts(105.0, 1));
        let m = w.message(Time::default());
        assert_eq!((m.regular, m.periodic), (2, 0));
    }

    #[test]
    fn a_patient_refusing_beats_is_counted_and_named() {
        let mut w = ward();
        let store = StoreCounts {
            refused: 3,
            ..StoreCounts::default()
        };
        let counts = DriverCounts {
            received: 10,
            accepted: 7,
            updates: 0,
        };
        w.on_counts(2, counts, store);
        let m = w.message(Time::default());
        assert_eq!(m.refusing, 1);
        assert_eq!(m.patient_beats_refused, [0, 0, 3, 0]);
        assert_eq!(m.patient_beats_received, [0, 0, 10, 0]);
        assert!(
            w.headline().ends_with("refusing beats: /patient_002 (3)"),
            "{}",
            w.headline()
        );
    }

    #[test]
    fn the_headline_names_every_patient_out_of_the_regular_regime() {
        let mut w = ward();
        for slot in 0..4 {
            w.on_update(slot, &update(50, 60.0), facts(100.0, 1));
        }
        w.on_update(3, &update(50, 60.0), facts(100.0, 2));
        w.on_update(1, &update(50, 60.0), facts(100.0, 2));
        assert_eq!(
            w.headline(),
            "4 patients: 2 regular, 2 periodic, 0 irregular, 0 awaiting; periodic-2: \
             /patient_001 /patient_003; refusing beats: none"
        );
    }

    #[test]
    fn every_array_has_one_entry_per_patient() {
        let m = ward().message(Time::default());
        let lengths = [
            m.patient_namespace.len(),
            m.patient_regime.len(),
            m.patient_rr_distinct.len(),
            m.patient_window_end_s.len(),
            m.patient_beats_used.len(),
            m.patient_mean_hr_bpm.len(),
            m.patient_sdnn_ms.len(),
            m.patient_rmssd_ms.len(),
            m.patient_beats_received.len(),
            m.patient_beats_refused.len(),
            m.patient_beats_missing.len(),
            m.patient_source_restarts.len(),
        ];
        assert_eq!(lengths, [4; 12]);
    }
}
