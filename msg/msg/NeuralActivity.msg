# Neural activities and noradrenaline concentrations of the Seidel-Herzel model, published at publish_rate_hz.
# All activities are dimensionless firing rates in the model's normalised units; c_cna / c_vna are
# dimensionless concentrations. header.stamp is the simulated instant mapped onto ROS time.

std_msgs/Header header

# Baroreceptor activity nu_b = k1*(p - p0) + k2*dp/dt [dimensionless].
float64 baroreceptor_activity
# Sympathetic activity nu_s(t) [dimensionless].
float64 sympathetic_activity
# Parasympathetic (vagal) activity nu_p(t) [dimensionless].
float64 parasympathetic_activity
# Sympathetic activity reaching the heart, nu_s(t - theta_cna(t)) [dimensionless].
float64 sympathetic_activity_delayed_cardiac
# Sympathetic activity reaching the vessels, nu_s(t - theta_vna(t)) [dimensionless].
float64 sympathetic_activity_delayed_vascular
# Parasympathetic activity reaching the sinus node, nu_p(t - theta_p) [dimensionless].
float64 parasympathetic_activity_delayed
# Cardiac noradrenaline concentration c_cNa [dimensionless].
float64 c_cna
# Vascular noradrenaline concentration c_vNa [dimensionless].
float64 c_vna
# Sinus-node phase phi, 0..1; a beat happens when it reaches 1 [dimensionless].
float64 sinus_phase
# Simulated time of the sample since the model was started or reset [s].
float64 sim_time_s
