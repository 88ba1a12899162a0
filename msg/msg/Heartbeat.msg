# One message per heartbeat (reliable, keep-last deep enough that no beat is lost).
# header.stamp is the beat onset t_i (simulated time mapped onto ROS time).
# Every delay field describes the same RR interval, the one that ended at this beat:
# theta_*_s = theta_*_nominal_s + xi_*_s exactly. Values are means over the interval's
# integration steps (they differ from the step values only with per-step noise, or when a
# command changed delays or noise inside the interval).

std_msgs/Header header

# Beat number since the model was started or reset, increasing by one per beat.
uint64 beat_index
# Beat onset t_i in simulated time since start or reset [s].
float64 beat_time_s
# RR interval T = t_i - t_(i-1) that ended at this beat [s].
float64 rr_interval_s
# Instantaneous heart rate 60 / rr_interval_s [1/min].
float64 heart_rate_bpm
# Systolic (peak) pressure of the cycle starting at this beat, d + S [mmHg].
float64 systolic_mmhg
# Diastolic pressure d = p(t_i) at contraction onset [mmHg].
float64 diastolic_mmhg
# Contractility S of this beat [mmHg].
float64 contractility_mmhg
# Effective cardiac sympathetic delay in force over the RR interval,
# theta_cna_nominal_s + xi_cna_s [s].
float64 theta_cna_s
# Effective vascular sympathetic delay in force over the RR interval,
# theta_vna_nominal_s + xi_vna_s [s].
float64 theta_vna_s
# Noise part xi_cna of the cardiac delay in force over the RR interval (per-beat noise: drawn
# at the previous beat for this interval) [s].
float64 xi_cna_s
# Noise part xi_vna of the vascular delay in force over the RR interval [s].
float64 xi_vna_s
# Nominal cardiac sympathetic delay theta_cna (the parameter, without noise) over the RR
# interval [s]. Last in the message so that readers of the older layout still decode the rest.
float64 theta_cna_nominal_s
# Nominal vascular sympathetic delay theta_vna over the RR interval [s].
float64 theta_vna_nominal_s
