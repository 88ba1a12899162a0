//! From the model's values to the wire messages.

use crate::interfaces::messages::header_at;
use crate::interfaces::{BloodPressure, Ecg, Heartbeat, NeuralActivity};
use crate::model::{Beat, Sample};

use super::ecg_stream::{EcgBlock, LEAD, UNIT};

/// `blood_pressure` from a sample stamped at `stamp_ns` (ROS time).
pub fn blood_pressure(sample: &Sample, stamp_ns: i64) -> BloodPressure {
    BloodPressure {
        header: header_at(stamp_ns),
        pressure_mmhg: sample.pressure_mmhg,
        dp_dt_mmhg_per_s: sample.dp_dt_mmhg_per_s,
        tau_v_s: sample.tau_v_s,
        in_systole: sample.in_systole,
        sim_time_s: sample.t_s,
    }
}

/// `neural_activity` from a sample stamped at `stamp_ns`.
pub fn neural_activity(sample: &Sample, stamp_ns: i64) -> NeuralActivity {
    NeuralActivity {
        header: header_at(stamp_ns),
        baroreceptor_activity: sample.nu_b,
        sympathetic_activity: sample.nu_s,
        parasympathetic_activity: sample.nu_p,
        sympathetic_activity_delayed_cardiac: sample.nu_s_delayed_cna,
        sympathetic_activity_delayed_vascular: sample.nu_s_delayed_vna,
        parasympathetic_activity_delayed: sample.nu_p_delayed,
        c_cna: sample.c_cna,
        c_vna: sample.c_vna,
        sinus_phase: sample.phi,
        sim_time_s: sample.t_s,
    }
}

/// `ecg` from a block whose first sample maps to `stamp_ns`, published `latency_s` behind the
/// model.
pub fn ecg(block: EcgBlock, stamp_ns: i64, latency_s: f64) -> Ecg {
    Ecg {
        header: header_at(stamp_ns),
        sim_time_s: block.first_t_s,
        first_sample_index: block.first_index,
        sample_rate_hz: block.sample_rate_hz,
        latency_s,
        lead: LEAD.into(),
        unit: UNIT.into(),
        samples_mv: block.samples_mv,
        r_peak_offsets: block.r_peaks.iter().map(|&(offset, _)| offset).collect(),
        r_peak_beat_indices: block.r_peaks.iter().map(|&(_, beat)| beat).collect(),
    }
}

/// `heartbeat` from a beat whose onset maps to `stamp_ns`.
pub fn heartbeat(beat: &Beat, stamp_ns: i64) -> Heartbeat {
    Heartbeat {
        header: header_at(stamp_ns),
        beat_index: beat.index,
        beat_time_s: beat.t_s,
        rr_interval_s: beat.rr_interval_s,
        heart_rate_bpm: if beat.rr_interval_s > 0.0 {
            60.0 / beat.rr_interval_s
        } else {
            0.0
        },
        systolic_mmhg: beat.systolic_mmhg,
        diastolic_mmhg: beat.diastolic_mmhg,
        contractility_mmhg: beat.contractility_mmhg,
        theta_cna_s: beat.theta_cna_s,
        theta_vna_s: beat.theta_vna_s,
        xi_cna_s: beat.xi_cna_s,
        xi_vna_s: beat.xi_vna_s,
        theta_cna_nominal_s: beat.theta_cna_nominal_s,
        theta_vna_nominal_s: beat.theta_vna_nominal_s,
    }
}
