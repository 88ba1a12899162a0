# A default ward for `sh_cardio cohort --cohort config/ward.yaml`: 20 patients that differ.
#
# Where the spreads come from, honestly: no population distribution of Seidel-Herzel parameters
# has been published (neither Seidel & Herzel 1998 nor Dudkowska & Makowiec fit the model to a
# population), so these spreads are not estimates of anything. They were chosen to produce
# patients whose mean heart rates span the healthy resting range of the five NSR subjects
# shipped in data/nsr2db/ (mean RR 0.64-0.78 s, 77-94 bpm, over their first 20,000 beats) and a
# little below it, while staying in the regular regime:
#   k_vna (vascular noradrenaline gain) moves the mean RR the most: with everything else
#   printed, k_vna 1.6 → 0.89 s, 2.0 → 0.83 s, 2.2 → 0.75 s, 2.5 → 0.68 s, 2.6 → 0.66 s
#   (regular); at 2.8 the rhythm starts to vary. Uniform on [1.8, 2.6]: mean RR ≈ 0.66-0.86 s,
#   70-91 bpm (`sh_cardio simulate --set k_vna=K --duration-s 300 --transient-s 100`).
#   theta_cna_s: the paper's 1.65 s with a small normal spread, kept well below the onset of the
#   Mayer-like oscillation (2.2-2.3 s at theta_vna_s = 1.65 s).
#   t0_s (intrinsic sinus period) barely moves the rate (the reflex compensates), so it is
#   spread for variety only.
# Two patients are set apart by index to show the paper's other regimes on the ward: patient 3
# oscillates (theta_cna_s = 3 s), patient 7 has stochastic delays (xi = 1 s per beat).
patients: 20
namespace_prefix: patient_
seed: 2026
parameters:
  k_vna: {uniform: [1.8, 2.6]}
  theta_cna_s: {normal: {mean: 1.65, sd: 0.1}}
  t0_s: {log_normal: {median: 1.1, sigma: 0.05}}
overrides:
  3: {theta_cna_s: 3.0}
  7: {xi_cna_s: 1.0, xi_vna_s: 1.0}
