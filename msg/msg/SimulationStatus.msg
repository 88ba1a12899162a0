# State of the running simulation, published about once per second (wall time).

std_msgs/Header header

# Simulated time since the model was started or reset [s].
float64 sim_time_s
# Wall time since the real-time driver started [s].
float64 wall_time_s
# Requested ratio of simulated to wall time (1 = real time, 0 = paused).
float64 time_scale
# Achieved ratio of simulated to wall time over the last status period.
float64 real_time_factor
# Integration steps since start or reset.
uint64 steps
# Timer ticks that did not run on time: every publish period a tick overran (a 5 s stop at
# 100 Hz counts 500); the model catches up at the next tick that runs.
uint64 late_ticks
# Beats since start or reset.
uint64 beats
# Publication rate of blood_pressure and neural_activity [Hz].
float64 publish_rate_hz
# Nominal cardiac sympathetic delay theta_cna [s].
float64 theta_cna_s
# Nominal vascular sympathetic delay theta_vna [s].
float64 theta_vna_s
# Half-width of the uniform noise on theta_cna, xi ~ U[-xi_cna, +xi_cna] [s].
float64 xi_cna_s
# Half-width of the uniform noise on theta_vna [s].
float64 xi_vna_s
# When the delay noise is drawn: "per-beat" or "per-step".
string noise_mode
# True when respiration modulates the neural activities, false when its mean 2/pi is used.
bool respiration
# Name of the parameter preset the run started from ("printed", "original-cvna", "figure-fit").
string preset
# Seed of the delay-noise random generator currently in use.
uint64 seed
# True while the built-in MCAP recorder is writing.
bool recording
# Path of the file being recorded (empty when not recording).
string recording_path
# Messages written to the recording since it started.
uint64 recorded_messages
# Messages the recorder dropped because its queue was full.
uint64 recording_dropped_messages
# Last recorder error (empty when none).
string recording_error
# How far the stamps published at the last tick lag the node's time mapping (start wall time
# + wall time elapsed x time_scale) [s]. At time_scale 1: header stamp behind the wall clock,
# below one integration step plus the tick's publication time.
float64 stamp_lag_s
# What the cohort file gave this patient (`sh_cardio cohort`), as a YAML flow mapping, e.g.
# {k_vna: 2.13, theta_cna_s: 1.71, t0_s: 1.09}; {} when the file gave it nothing; empty for
# a node that is not part of a ward. The same text as its entry on /cohort.
# The fields above keep their order, so readers of an older layout still decode them.
string cohort_values
