# The ward monitor's view of every patient it follows (`sh_cardio hrv --patients`), at a
# glance: which patients are in which regime, who is refusing beats. Published on
# /hrv_summary every summary_period_s of wall time, transient-local with depth 1, so a display
# that joins late gets the current picture at once. A ward split over monitor processes has one
# publisher per process, each describing its own patients.
# The patient_* arrays are parallel: entry k describes one patient, from its latest `hrv`.

std_msgs/Header header

# Patients this monitor follows.
uint32 patients
# How many are in each regime (the rule of the regime maps, docs/MAP.md, applied to each
# patient's latest window: the number of distinct RR values at 5 ms).
uint32 regular
uint32 periodic
uint32 irregular
# Patients with no window analysed yet.
uint32 awaiting
# Patients whose window has refused at least one beat since the monitor started.
uint32 refusing

# Its ROS namespace, e.g. /patient_007.
string[] patient_namespace
# regular | periodic-k | irregular, or empty while no window has been analysed.
string[] patient_regime
# Distinct RR values in the latest window (1 regular, k periodic-k; 0 no window yet).
uint32[] patient_rr_distinct
# Source time (the simulator's beat time) of the latest window's last beat, s.
float64[] patient_window_end_s
# Beats in the latest window.
uint32[] patient_beats_used
# Mean heart rate of the latest window, beats per minute (NaN while none).
float64[] patient_mean_hr_bpm
# SDNN and RMSSD of the latest window, ms (NaN while none or not computed).
float64[] patient_sdnn_ms
float64[] patient_rmssd_ms
# Heartbeat messages received, beats refused by the window, beats missing (gaps in
# beat_index) and source restarts, since the monitor started.
uint64[] patient_beats_received
uint64[] patient_beats_refused
uint64[] patient_beats_missing
uint32[] patient_source_restarts
