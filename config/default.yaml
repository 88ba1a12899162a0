# sh_cardio default configuration: the Seidel-Herzel model as printed in Dudkowska & Makowiec,
# with their ĉ_vNa = 1.0 modification. Used by every subcommand when --config is not given (a
# copy is built into the binary), and by `sh_cardio node` — the README's run command.
#
# Layering, last wins: preset → this file → --set key=value (dotted keys, e.g.
# --set model.theta_cna_s=3.0; model keys may drop the prefix: --set theta_cna_s=3.0).
# A model key set to ~ keeps the preset's value. Unknown keys and bad values stop start-up
# with this file's name, the key and the reason.

# printed | original-cvna (ĉ_vNa = 10, Seidel & Herzel's value) | figure-fit (k_vNa = 2.2: a fit
# that brings the printed equations close to the paper's figures; not a correction).
preset: printed

# Seed of the delay-noise generator (PCG64). Same seed + same parameters = bit-identical output.
seed: 1

model:
  # --- baroreceptors, eq. (1): ν_b = k1 (p - p0) + k2 dp/dt
  k1_per_mmhg: 0.02          # k1, mmHg⁻¹
  k2_s_per_mmhg: 0.00125     # k2, s·mmHg⁻¹
  p0_mmhg: 50.0              # p^(0), mmHg
  # --- sympathetic activity, eq. (2): ν_s = max(0, ν_s0 - k_s^b ν_b + k_s^r R_s(t))
  nu_s0: 0.8                 # ν_s^(0), dimensionless
  k_s_b: 0.7                 # k_s^b, dimensionless
  k_s_r: 0.1                 # k_s^r, dimensionless
  delta_phi_s_rad: 0.0       # Δφ_s^r, rad
  # --- parasympathetic activity, eq. (3): ν_p = max(0, ν_p0 + k_p^b ν_b + k_p^r R_p(t))
  nu_p0: 0.0                 # ν_p^(0), dimensionless
  k_p_b: 0.3                 # k_p^b, dimensionless
  k_p_r: 0.1                 # k_p^r, dimensionless
  delta_phi_p_rad: 0.0       # Δφ_p^r, rad
  # --- respiration: R(t) = |sin(π f_r t + Δφ)|, or its mean 2/π when off (the paper's analyses)
  respiration: false         # true: respiratory sinus arrhythmia visible in every signal
  respiration_hz: 0.2        # f_r, Hz
  # --- noradrenaline, eqs. (4), (12): dc/dt = -c/τ + k ν_s(t - θ - ξ)
  tau_cna_s: 2.0             # τ_cNa, s
  tau_vna_s: 2.0             # τ_vNa, s
  k_cna: 1.2                 # k_cNa, s⁻¹
  k_vna: ~                   # k_vNa, s⁻¹: 1.2 (printed, original-cvna) or 2.2 (figure-fit)
  # --- sinus node, eqs. (5)-(8): dφ/dt = f_s f_p / T0
  t0_s: 1.1                  # T^(0), intrinsic period, s
  k_phi_cna: 1.6             # k_φ^cNa, dimensionless
  c_hat_cna: 2.0             # ĉ_cNa, dimensionless
  n_cna: 2.0                 # n_cNa, Hill exponent
  k_phi_p: 5.8               # k_φ^p, dimensionless
  nu_hat_p: 2.5              # ν̂_p, dimensionless
  n_p: 2.0                   # n_p, Hill exponent
  # --- contractility, eqs. (9)-(10): S' = S0 + k_S^c c_cNa + k_S^t T, saturating at Ŝ
  s0_mmhg: 25.0              # S^(0), mmHg
  k_s_c_mmhg: 40.0           # k_S^c, mmHg
  k_s_t_mmhg_per_s: 10.0     # k_S^t, mmHg·s⁻¹
  s_hat_mmhg: 70.0           # Ŝ, mmHg
  n_s: 2.5                   # n_S, Hill exponent
  # --- Windkessel, eq. (11): τ_v = τ_v0 - τ̄_v sat(c_vNa; ĉ_vNa, n_vNa); systolic pulse, eq. (13)
  tau_v0_s: 2.2              # τ_v^(0), s
  tau_v_bar_s: 1.2           # τ̄_v, s
  c_hat_vna: ~               # ĉ_vNa: 1.0 (printed, figure-fit) or 10.0 (original-cvna)
  n_vna: 1.5                 # n_vNa, Hill exponent
  tau_sys_s: 0.125           # τ_sys, duration of the systolic pulse, s
  # --- delays and their noise: θ → θ + ξ, ξ uniform on [-ξ̂, ξ̂]; ξ̂ ≤ θ is required
  theta_p_s: 0.5             # θ_p, vagal delay, s
  theta_cna_s: 1.65          # θ_cNa, sympathetic delay to the heart, s (0 ..= 30)
  theta_vna_s: 1.65          # θ_vNa, sympathetic delay to the vessels, s (0 ..= 30)
  xi_cna_s: 0.0              # ξ̂_cNa, s (0 = deterministic)
  xi_vna_s: 0.0              # ξ̂_vNa, s
  noise_mode: per-beat       # per-beat (ξ drawn at each beat, the paper's default) | per-step
  # --- numerics: classical RK4 with a fixed step
  step_s: 0.001              # h, s (≤ 0.01 and ≤ τ_sys/10)
  initial:                   # state at t = 0; history before t = 0 is held at what it produces
    c_cna: 0.5               # c_cNa(0)
    c_vna: 0.5               # c_vNa(0)
    phi: 0.0                 # φ(0), in [0, 1)
    p_mmhg: 80.0             # p(0), mmHg (diastole)

# The ROS 2 node (`sh_cardio node`); see docs/NODE.md.
node:
  name: sh_cardio            # node name
  namespace: /               # namespace; topics and services are relative names
  publish_rate_hz: 100.0     # blood_pressure and neural_activity rate, wall-clock Hz (1 ..= 1000)
  status_rate_hz: 1.0        # status rate, Hz
  time_scale: 1.0            # simulated s per wall s: 1 real time, >1 accelerated, 0 paused
  service_mapping: fastdds   # fastdds (ROS 2 default RMW) | cyclonedds (rmw_cyclonedds peers)
  sensor_reliability: reliable  # reliable | best-effort, for the sensor streams
  heartbeat_depth: 1000      # keep-last depth of heartbeat (reliable)
  network: localhost         # localhost (default: traffic stays on this machine) | subnet
  domain_id: ~               # DDS domain; ~ = ROS_DOMAIN_ID or 0
  clock: auto                # publish /clock: auto (when time_scale ≠ 1) | always | never
  rosout: true               # also log to /rosout
  spin_wait_us: 0            # busy-wait this long before each tick, µs (0 ..= 5000; costs CPU)
  realtime_priority: 0       # SCHED_FIFO priority 1 ..= 99 (like chrt -f; simulation threads one above); 0 = normal scheduler
  skip_unsubscribed: true    # write volatile topics only while a subscriber is matched (saves CPU)
  remap: {}                  # topic/service remapping, e.g. {blood_pressure: abp} (like -r from:=to)
  # The synthetic ECG on `ecg` (docs/ECG.md), each R peak a model beat; 0.5 s behind the model.
  ecg_enabled: true          # publish it (like every volatile topic, not written without a subscriber)
  ecg_rate_hz: 500.0         # sample rate, Hz of simulated time (125 ..= 1000)
  ecg_noise_mv: 0.0          # white measurement noise, SD, mV (0 ..= 5)
  ecg_wander_mv: 0.0         # baseline wander, RMS, mV (0 ..= 5)
  ecg_mains_mv: 0.0          # mains interference amplitude, mV (0 ..= 5)
  ecg_mains_hz: 50.0         # mains frequency, Hz: 50 | 60
  ecg_block_s: 0.05          # simulated time per ecg message, s (0 ..= 1; 0 = one per tick)
  # The live view (docs/LIVEVIEW.md): the topics over the Foxglove WebSocket protocol.
  foxglove_port: 0           # TCP port of the Foxglove WebSocket server (0 = off; e.g. 8765)
  foxglove_address: 127.0.0.1  # bind address; non-loopback only with network: subnet

# The built-in MCAP recorder; see docs/RECORDING.md.
record:
  path: ~                    # record from start-up to this file (~ = off; start_recording service)
  topics: []                 # subset of topics to record; [] = every topic the node publishes
  max_bag_size_bytes: 0      # rotate when a file reaches this size; 0 = never
  max_bag_duration_s: 0.0    # rotate after this much recorded time, s; 0 = never
  queue_depth: 8192          # writer-thread queue, messages; overflow is counted as drops
  flush_interval_s: 0.5      # flush at least this often, s (bounds loss on a crash)
  chunk_size_bytes: 262144   # MCAP chunk size before compression, bytes
  compression: zstd          # zstd | lz4 | none
  directory: .               # start_recording paths are resolved in (and kept inside) this directory
  confine_service_paths: true  # false: start_recording may write anywhere (trusted domains only)
  overwrite: false           # true: replace an existing file atomically; false: refuse it
