# Heart-rate-variability metrics of one sliding window of heartbeats, published by the
# `sh_cardio hrv` node on `hrv` every update_period_s and on request (service `compute_hrv`).
# header.stamp is the window end: the stamp of the newest beat in the window.
#
# A metric the window cannot support (too few beats, a band longer than the window, a ratio
# with a zero denominator) is NaN here AND listed in not_computed as `field:reason_code`
# (reason codes: too_few_beats, window_too_short, undefined, not_requested). A NaN never
# stands for a number: every metric not listed is finite.
# RR-derived values are in milliseconds as every HRV toolbox reports them.

std_msgs/Header header

# --- the window ---
# Stamp of the oldest beat used (the window start).
builtin_interfaces/Time window_start
# Stamp of the newest beat used (the window end; = header.stamp).
builtin_interfaces/Time window_end
# Configured window length (parameter window_s) [s].
float64 window_s
# Time the beats used actually cover, newest minus oldest beat onset [s]; shorter than
# window_s while the window fills.
float64 window_covered_s
# Beats (RR intervals) in the window that the metrics were computed from.
uint32 beats_used
# Of those, beats changed by artefact correction (0 when artefact_correction is off).
uint32 beats_corrected
# Beats lost since this node started: the sum of the gaps in beat_index.
uint64 beats_missing
# Beats refused since this node started (non-finite, zero or negative RR, RR outside
# 0.2-3 s, duplicate or out-of-order beat_index, onset not after the previous beat's).
uint64 beats_refused
# Heartbeat messages received by this node since it started (accepted or not).
uint64 beats_received
# Times the source restarted since this node started (beat_index back to 0 or far down,
# e.g. after a `reset`); each restart empties the window and restarts the update schedule.
uint32 source_restarts

# --- time domain ---
# Mean of the normal-to-normal (NN) intervals [ms].
float64 mean_rr_ms
# Standard deviation of the NN intervals (sample, n - 1) [ms].
float64 sdnn_ms
# Root mean square of successive differences [ms].
float64 rmssd_ms
# Standard deviation of successive differences [ms].
float64 sdsd_ms
# Percentage of successive differences over 50 ms [%].
float64 pnn50_percent
# Percentage of successive differences over 20 ms [%].
float64 pnn20_percent
# Mean instantaneous heart rate 60000 / RR [1/min].
float64 mean_hr_bpm
# Standard deviation of the instantaneous heart rate [1/min].
float64 sd_hr_bpm

# --- frequency domain (Task Force bands: VLF <= 0.04 Hz, LF 0.04-0.15 Hz, HF 0.15-0.4 Hz) ---
# Power below 0.04 Hz [ms^2].
float64 vlf_power_ms2
# Power in 0.04-0.15 Hz [ms^2].
float64 lf_power_ms2
# Power in 0.15-0.4 Hz [ms^2].
float64 hf_power_ms2
# Power up to 0.4 Hz [ms^2].
float64 total_power_ms2
# LF / HF (dimensionless).
float64 lf_hf_ratio
# LF / (LF + HF) x 100 [n.u.].
float64 lf_nu
# HF / (LF + HF) x 100 [n.u.].
float64 hf_nu
# Frequency of the PSD maximum in LF [Hz].
float64 lf_peak_hz
# Frequency of the PSD maximum in HF [Hz].
float64 hf_peak_hz

# --- nonlinear ---
# Poincare SD1 (short-term variability) [ms].
float64 sd1_ms
# Poincare SD2 (long-term variability) [ms].
float64 sd2_ms
# SD1 / SD2 (dimensionless).
float64 sd1_sd2_ratio
# Detrended fluctuation analysis short-term exponent alpha1 (dimensionless).
float64 dfa_alpha1
# DFA long-term exponent alpha2 (dimensionless; needs a long enough window).
float64 dfa_alpha2
# Sample entropy (dimensionless).
float64 sample_entropy

# Metrics without a value, each `field:reason_code` (e.g. `lf_power_ms2:window_too_short`).
string[] not_computed

# --- how the numbers were computed ---
# Method preset (parameter method): `neurokit2` (NeuroKit2 0.3.0's defaults) or `task_force`.
string method
# One line: interpolation kind and rate, detrending, PSD estimator and its segmenting.
string method_summary
# Rate the RR series is resampled at for the spectrum [Hz].
float64 interpolation_rate_hz
# Whether Lipponen & Tarvainen (2019) artefact correction ran (parameter artefact_correction).
bool artefact_correction
