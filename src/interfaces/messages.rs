//! The topics' message types, mirroring `msg/msg/*.msg` field by field (same order, same names,
//! same types: `float64` = `f64`, `uint64` = `u64`, `string` = `String`). The units are in the
//! names; the `.msg` comments say what each field means.

use serde::{Deserialize, Serialize};

use super::builtin::{Header, Time};
use super::{Dependency, RosInterface, TypeName, PACKAGE};

/// Types that a stamped message (one starting with a `std_msgs/Header`) depends on.
const STAMPED_DEPENDENCIES: &[Dependency] = &[Dependency::of::<Header>(), Dependency::of::<Time>()];

/// `sh_cardio_msgs/msg/BloodPressure` (topic `blood_pressure`).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct BloodPressure {
    /// Stamp: the simulated instant on ROS time.
    pub header: Header,
    /// Arterial pressure p(t) [mmHg].
    pub pressure_mmhg: f64,
    /// dp/dt [mmHg/s].
    pub dp_dt_mmhg_per_s: f64,
    /// Windkessel time constant τ_v [s].
    pub tau_v_s: f64,
    /// True during systole.
    pub in_systole: bool,
    /// Simulated time since start or reset [s].
    pub sim_time_s: f64,
}

/// `sh_cardio_msgs/msg/NeuralActivity` (topic `neural_activity`). Activities are dimensionless.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct NeuralActivity {
    /// Stamp: the simulated instant on ROS time.
    pub header: Header,
    /// ν_b, baroreceptor activity.
    pub baroreceptor_activity: f64,
    /// ν_s, sympathetic activity.
    pub sympathetic_activity: f64,
    /// ν_p, parasympathetic activity.
    pub parasympathetic_activity: f64,
    /// ν_s(t − θ_cNa(t)), reaching the heart.
    pub sympathetic_activity_delayed_cardiac: f64,
    /// ν_s(t − θ_vNa(t)), reaching the vessels.
    pub sympathetic_activity_delayed_vascular: f64,
    /// ν_p(t − θ_p), reaching the sinus node.
    pub parasympathetic_activity_delayed: f64,
    /// Cardiac noradrenaline c_cNa.
    pub c_cna: f64,
    /// Vascular noradrenaline c_vNa.
    pub c_vna: f64,
    /// Sinus-node phase φ, 0..1.
    pub sinus_phase: f64,
    /// Simulated time since start or reset [s].
    pub sim_time_s: f64,
}

/// `sh_cardio_msgs/msg/Heartbeat` (topic `heartbeat`, one per beat).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Heartbeat {
    /// Stamp: the beat onset t_i on ROS time.
    pub header: Header,
    /// Beat number since start or reset.
    pub beat_index: u64,
    /// Beat onset t_i, simulated time [s].
    pub beat_time_s: f64,
    /// RR interval that ended at this beat [s].
    pub rr_interval_s: f64,
    /// 60 / rr_interval_s [1/min].
    pub heart_rate_bpm: f64,
    /// Systolic peak d + S [mmHg].
    pub systolic_mmhg: f64,
    /// Diastolic pressure d [mmHg].
    pub diastolic_mmhg: f64,
    /// Contractility S [mmHg].
    pub contractility_mmhg: f64,
    /// Effective cardiac delay over the RR interval, `theta_cna_nominal_s + xi_cna_s` [s].
    pub theta_cna_s: f64,
    /// Effective vascular delay over the RR interval, `theta_vna_nominal_s + xi_vna_s` [s].
    pub theta_vna_s: f64,
    /// ξ_cNa in force over the RR interval [s].
    pub xi_cna_s: f64,
    /// ξ_vNa in force over the RR interval [s].
    pub xi_vna_s: f64,
    /// Nominal θ_cNa over the RR interval [s].
    pub theta_cna_nominal_s: f64,
    /// Nominal θ_vNa over the RR interval [s].
    pub theta_vna_nominal_s: f64,
}

/// `sh_cardio_msgs/msg/SimulationStatus` (topic `status`, about 1 Hz).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct SimulationStatus {
    /// Stamp: the simulated instant on ROS time.
    pub header: Header,
    /// Simulated time since start or reset [s].
    pub sim_time_s: f64,
    /// Wall time since the driver started [s].
    pub wall_time_s: f64,
    /// Requested simulated/wall time ratio.
    pub time_scale: f64,
    /// Achieved simulated/wall time ratio over the last status period.
    pub real_time_factor: f64,
    /// Integration steps since start or reset.
    pub steps: u64,
    /// Timer ticks that did not run on time (every period a tick overran).
    pub late_ticks: u64,
    /// Beats since start or reset.
    pub beats: u64,
    /// Sensor-topic rate [Hz].
    pub publish_rate_hz: f64,
    /// Nominal θ_cNa [s].
    pub theta_cna_s: f64,
    /// Nominal θ_vNa [s].
    pub theta_vna_s: f64,
    /// Noise half-width ξ̂_cNa [s].
    pub xi_cna_s: f64,
    /// Noise half-width ξ̂_vNa [s].
    pub xi_vna_s: f64,
    /// `per-beat` or `per-step`.
    pub noise_mode: String,
    /// Respiration on or off.
    pub respiration: bool,
    /// Starting preset name.
    pub preset: String,
    /// Current noise seed.
    pub seed: u64,
    /// Recorder writing.
    pub recording: bool,
    /// File being recorded.
    pub recording_path: String,
    /// Messages recorded.
    pub recorded_messages: u64,
    /// Messages the recorder dropped.
    pub recording_dropped_messages: u64,
    /// Last recorder error.
    pub recording_error: String,
    /// Stamp lag behind the node's time mapping after the last tick (at time_scale 1: behind
    /// the wall clock) [s].
    pub stamp_lag_s: f64,
    /// What a cohort file gave this patient, a YAML flow mapping; empty for a lone node.
    pub cohort_values: String,
}

/// `sh_cardio_msgs/msg/HrvMetrics` (topic `hrv` of the `sh_cardio hrv` node): the HRV panel of
/// one window. The metric fields carry the names of [`crate::hrv::HrvMetrics`]; a metric that
/// was not computed is NaN here and named, with its reason, in `not_computed`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct HrvMetrics {
    /// Stamp: the window end (the newest beat's stamp).
    pub header: Header,
    /// Stamp of the oldest beat used.
    pub window_start: Time,
    /// Stamp of the newest beat used.
    pub window_end: Time,
    /// Configured window length [s].
    pub window_s: f64,
    /// Newest minus oldest beat onset of the beats used [s].
    pub window_covered_s: f64,
    /// Beats the metrics were computed from.
    pub beats_used: u32,
    /// Of those, beats changed by artefact correction.
    pub beats_corrected: u32,
    /// Beats lost (gaps in `beat_index`) since the node started.
    pub beats_missing: u64,
    /// Beats refused since the node started.
    pub beats_refused: u64,
    /// Heartbeat messages received since the node started.
    pub beats_received: u64,
    /// Source restarts since the node started (each empties the window).
    pub source_restarts: u32,
    /// Mean NN interval [ms].
    pub mean_rr_ms: f64,
    /// SDNN [ms].
    pub sdnn_ms: f64,
    /// RMSSD [ms].
    pub rmssd_ms: f64,
    /// SDSD [ms].
    pub sdsd_ms: f64,
    /// pNN50 [%].
    pub pnn50_percent: f64,
    /// pNN20 [%].
    pub pnn20_percent: f64,
    /// Mean heart rate [1/min].
    pub mean_hr_bpm: f64,
    /// Standard deviation of the heart rate [1/min].
    pub sd_hr_bpm: f64,
    /// VLF power [ms²].
    pub vlf_power_ms2: f64,
    /// LF power [ms²].
    pub lf_power_ms2: f64,
    /// HF power [ms²].
    pub hf_power_ms2: f64,
    /// Total power [ms²].
    pub total_power_ms2: f64,
    /// LF / HF.
    pub lf_hf_ratio: f64,
    /// LF [n.u.].
    pub lf_nu: f64,
    /// HF [n.u.].
    pub hf_nu: f64,
    /// LF peak [Hz].
    pub lf_peak_hz: f64,
    /// HF peak [Hz].
    pub hf_peak_hz: f64,
    /// Poincaré SD1 [ms].
    pub sd1_ms: f64,
    /// Poincaré SD2 [ms].
    pub sd2_ms: f64,
    /// SD1 / SD2.
    pub sd1_sd2_ratio: f64,
    /// DFA α1.
    pub dfa_alpha1: f64,
    /// DFA α2.
    pub dfa_alpha2: f64,
    /// Sample entropy.
    pub sample_entropy: f64,
    /// `field:reason_code` of every metric without a value.
    pub not_computed: Vec<String>,
    /// Method preset name.
    pub method: String,
    /// One-line description of the method.
    pub method_summary: String,
    /// Resampling rate of the spectrum [Hz].
    pub interpolation_rate_hz: f64,
    /// Whether artefact correction ran.
    pub artefact_correction: bool,
}

/// `sh_cardio_msgs/msg/Cohort` (topic `/cohort` of a ward): the patients one process hosts,
/// their namespaces, seeds and the values the cohort file gave them (parallel arrays).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Cohort {
    /// Stamp: when the ward started.
    pub header: Header,
    /// The cohort seed.
    pub cohort_seed: u64,
    /// Namespace prefix.
    pub namespace_prefix: String,
    /// The cohort file's path, empty when none.
    pub cohort_file: String,
    /// Each patient's index.
    pub patient_index: Vec<u32>,
    /// Each patient's namespace.
    pub patient_namespace: Vec<String>,
    /// Each patient's model seed.
    pub patient_seed: Vec<u64>,
    /// Each patient's values from the cohort file, as a YAML flow mapping.
    pub patient_values: Vec<String>,
}

/// `sh_cardio_msgs/msg/HrvSummary` (topic `/hrv_summary` of a ward monitor): every followed
/// patient's regime and latest figures at a glance (parallel arrays).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct HrvSummary {
    /// Stamp: when the summary was made (wall clock).
    pub header: Header,
    /// Patients followed.
    pub patients: u32,
    /// Patients in the regular regime.
    pub regular: u32,
    /// Patients in a periodic-k regime.
    pub periodic: u32,
    /// Patients in the irregular regime.
    pub irregular: u32,
    /// Patients with no window analysed yet.
    pub awaiting: u32,
    /// Patients whose window has refused at least one beat.
    pub refusing: u32,
    /// Each patient's namespace.
    pub patient_namespace: Vec<String>,
    /// Each patient's regime label, empty while none.
    pub patient_regime: Vec<String>,
    /// Distinct RR values of each latest window.
    pub patient_rr_distinct: Vec<u32>,
    /// Source time of each latest window's last beat [s].
    pub patient_window_end_s: Vec<f64>,
    /// Beats in each latest window.
    pub patient_beats_used: Vec<u32>,
    /// Mean heart rate of each latest window [bpm].
    pub patient_mean_hr_bpm: Vec<f64>,
    /// SDNN of each latest window [ms].
    pub patient_sdnn_ms: Vec<f64>,
    /// RMSSD of each latest window [ms].
    pub patient_rmssd_ms: Vec<f64>,
    /// Heartbeats received from each patient.
    pub patient_beats_received: Vec<u64>,
    /// Beats refused, per patient.
    pub patient_beats_refused: Vec<u64>,
    /// Beats missing, per patient.
    pub patient_beats_missing: Vec<u64>,
    /// Source restarts, per patient.
    pub patient_source_restarts: Vec<u32>,
}

/// `sh_cardio_msgs/msg/Ecg` (topic `ecg`): one block of the synthetic ECG, every sample the
/// stream released since the previous block.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Ecg {
    /// Stamp: the time of `samples_mv[0]` on ROS time.
    pub header: Header,
    /// Simulated time of `samples_mv[0]` since start or reset [s].
    pub sim_time_s: f64,
    /// Number of `samples_mv[0]` since start or reset.
    pub first_sample_index: u64,
    /// Sample rate [Hz].
    pub sample_rate_hz: f64,
    /// How far the stream runs behind the model [s].
    pub latency_s: f64,
    /// Lead name.
    pub lead: String,
    /// Unit of `samples_mv` (`mV`).
    pub unit: String,
    /// The samples [mV].
    pub samples_mv: Vec<f64>,
    /// Positions in `samples_mv` of the R-peak samples.
    pub r_peak_offsets: Vec<u32>,
    /// Beat index of each R peak, parallel to `r_peak_offsets`.
    pub r_peak_beat_indices: Vec<u64>,
}

macro_rules! message_interface {
    ($rust:ty, $name:literal) => {
        impl ros2_client::Message for $rust {}
        impl RosInterface for $rust {
            const TYPE: TypeName = TypeName::msg(PACKAGE, $name);
            const DEPENDENCIES: &'static [Dependency] = STAMPED_DEPENDENCIES;
            const DEFINITION: &'static str = include_str!(concat!("../../msg/msg/", $name, ".msg"));
        }
    };
}

message_interface!(BloodPressure, "BloodPressure");
message_interface!(NeuralActivity, "NeuralActivity");
message_interface!(Heartbeat, "Heartbeat");
message_interface!(SimulationStatus, "SimulationStatus");
message_interface!(HrvMetrics, "HrvMetrics");
message_interface!(Cohort, "Cohort");
message_interface!(HrvSummary, "HrvSummary");
message_interface!(Ecg, "Ecg");

/// Builds a header stamped at `nanos` nanoseconds of ROS time.
pub fn header_at(nanos: i64) -> Header {
    Header {
        stamp: Time::from_nanos(nanos),
        frame_id: String::new(),
    }
}
