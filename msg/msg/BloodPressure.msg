# Arterial blood pressure of the Seidel-Herzel model, published at publish_rate_hz.
# header.stamp is the simulated instant of the sample mapped onto ROS time
# (ROS time = node start time + simulated time; with time_scale != 1 the node also publishes /clock).

std_msgs/Header header

# Arterial pressure p(t) [mmHg]: systolic curve d + S*x*exp(1-x) during systole, Windkessel decay dp/dt = -p/tau_v in diastole.
float64 pressure_mmhg
# Time derivative of the pressure dp/dt [mmHg/s].
float64 dp_dt_mmhg_per_s
# Windkessel time constant tau_v = tau_v0 - tau_v_bar*sat(c_vna) [s].
float64 tau_v_s
# True during systole (the first tau_sys seconds after a beat onset).
bool in_systole
# Simulated time of the sample since the model was started or reset [s].
float64 sim_time_s
