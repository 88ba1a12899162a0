# A block of the synthetic single-lead ECG (docs/ECG.md), published on `ecg` with every sample
# the stream released since the previous block: each sample once, in order. The stream releases
# whole blocks of round(ecg_block_s * sample_rate_hz) samples (default ecg_block_s 0.05 s: 25
# samples at 500 Hz), each at the node's first tick after its last sample is final, so a block
# may hold several of them when a tick covers more (time_scale > 1); ecg_block_s 0 publishes
# at every tick what became final. Every R peak is a model beat: the sample nearest each beat
# instant carries it (r_peak_offsets, with the heartbeat topic's beat_index).
# A P wave comes before its R peak, so the stream runs latency_s of simulated time behind the
# model: a block is published when the model is latency_s past its last sample.
# header.stamp is the true time of samples_mv[0] on ROS time (ROS time = node start time +
# simulated time, as on every other topic); sample k of the block is at
# header.stamp + k / sample_rate_hz.

std_msgs/Header header

# Simulated time of samples_mv[0] since the model was started or reset [s]
# (first_sample_index / sample_rate_hz).
float64 sim_time_s
# Number of samples_mv[0] since the model was started or reset. The next block starts at
# first_sample_index + len(samples_mv) unless samples were lost; it starts again from 0 (or
# near it) after a reset, and at a new number after a sample rate change.
uint64 first_sample_index
# Samples per second of simulated time [Hz].
float64 sample_rate_hz
# How far behind the model's clock the stream is published [s of simulated time].
float64 latency_s
# The lead's name (a single synthetic lead with ECGSYN's morphology).
string lead
# The unit of samples_mv: always "mV".
string unit
# The ECG samples [mV], float64: exactly the values the batch synthesiser writes
# (`sh_cardio simulate --ecg`) for the same seed and settings.
float64[] samples_mv
# Positions in samples_mv of the samples that carry a model R peak.
uint32[] r_peak_offsets
# The beat_index (as on `heartbeat`) of each of those R peaks, parallel to r_peak_offsets.
uint64[] r_peak_beat_indices
