# ROS 2 parameters of the sh_cardio node (the same names `ros2 param set /sh_cardio ...` uses).
# Read by the node itself: `sh_cardio node --ros-args --params-file sh_cardio_params.yaml`
# (sh_cardio.launch.py passes it so).
/**:
  ros__parameters:
    preset: printed          # printed | original-cvna | figure-fit
    theta_cna_s: 1.65        # cardiac sympathetic delay θ_cNa [s]
    theta_vna_s: 1.65        # vascular sympathetic delay θ_vNa [s]
    xi_cna_s: 0.0            # noise half-width on θ_cNa [s] (0 = deterministic)
    xi_vna_s: 0.0            # noise half-width on θ_vNa [s]
    noise_mode: per-beat     # per-beat | per-step
    respiration: false       # respiratory modulation on/off
    time_scale: 1.0          # simulated s per wall s (1 = real time)
    publish_rate_hz: 100.0   # blood_pressure / neural_activity rate [Hz]
    ecg_enabled: true        # publish the synthetic ECG on ecg
    ecg_rate_hz: 500.0       # ECG sample rate [Hz] (125 ..= 1000)
    ecg_noise_mv: 0.0        # ECG white measurement noise, SD [mV]
