# The plan of a ward (`sh_cardio cohort`): which patients one process hosts, where, with which
# seeds and which values the cohort file gave them, so a run can be reproduced. Published once
# on /cohort, transient-local with depth 1: a late joiner gets it at once. A cohort split over
# processes (or hosts) has one publisher per process, each describing its own patients.
# The patient_* arrays are parallel: entry k describes one patient.

std_msgs/Header header

# The cohort seed: patient i's model seed and draws derive from it and i alone.
uint64 cohort_seed
# Namespace prefix: patient 7 is /<prefix>007.
string namespace_prefix
# The cohort file's path, empty when the ward runs without one.
string cohort_file

# Index of each patient in the cohort.
uint32[] patient_index
# Its ROS namespace, e.g. /patient_007.
string[] patient_namespace
# Its model seed (the delay noise).
uint64[] patient_seed
# What the cohort file gave it, one YAML flow mapping per patient, e.g.
# {k_vna: 2.13, theta_cna_s: 1.71, t0_s: 1.09}; {} when nothing.
string[] patient_values
