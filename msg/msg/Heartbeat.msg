# One message per heartbeat (reliable, keep-last deep enough that no beat is lost).
# header.stamp is the beat onset t_i (simulated time mapped onto ROS time).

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
# Effective cardiac sympathetic delay theta_cna + xi_cna in force over the RR interval [s].
float64 theta_cna_s
# Effective vascular sympathetic delay theta_vna + xi_vna in force over the RR interval [s].
float64 theta_vna_s
# Noise part xi_cna of the cardiac delay in force over the RR interval [s].
float64 xi_cna_s
# Noise part xi_vna of the vascular delay in force over the RR interval [s].
float64 xi_vna_s
