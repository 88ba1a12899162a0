//! Each verdict of [`CLAIMS`] on constructed results: one where its criterion holds, one where it
//! fails. Every fake starts from [`PresetResults::nothing`] and fills in only the runs the claim
//! names, so a verdict that read the wrong run would see no data and fail its "holds" test.

use std::f64::consts::PI;

use super::*;
use crate::model::Beat;

/// Simulated length of the constructed tachograms, s: long enough for a 10 s period estimate.
const TACHOGRAM_S: f64 = 300.0;

/// Beats whose RR intervals follow `rr_at(t)` for [`TACHOGRAM_S`], at 140/80 mmHg.
fn tachogram(rr_at: impl Fn(f64) -> f64) -> Measured {
    let mut t_s = 0.0;
    let mut rr = Vec::new();
    while t_s < TACHOGRAM_S {
        let rr_s = rr_at(t_s);
        t_s += rr_s;
        rr.push(rr_s);
    }
    beats(&rr)
}

/// One beat per RR interval of `rr_s`, back to back from t = 0, at 140/80 mmHg.
fn beats(rr_s: &[f64]) -> Measured {
    with_pressures(rr_s, 140.0, 80.0)
}

fn with_pressures(rr_s: &[f64], systolic_mmhg: f64, diastolic_mmhg: f64) -> Measured {
    let mut t_s = 0.0;
    let beats = rr_s
        .iter()
        .enumerate()
        .map(|(index, &rr_interval_s)| {
            t_s += rr_interval_s;
            Beat {
                index: index as u64,
                t_s,
                rr_interval_s,
                systolic_mmhg,
                diastolic_mmhg,
                contractility_mmhg: 60.0,
                theta_cna_s: 1.65,
                theta_vna_s: 1.65,
                xi_cna_s: 0.0,
                xi_vna_s: 0.0,
                theta_cna_nominal_s: 1.65,
                theta_vna_nominal_s: 1.65,
            }
        })
        .collect();
    Measured {
        beats,
        ..Measured::default()
    }
}

/// RR oscillating around `mean_s` by ±`amplitude_s` with period `period_s`.
fn sinusoid(mean_s: f64, amplitude_s: f64, period_s: f64) -> Measured {
    tachogram(|t| mean_s + amplitude_s * (2.0 * PI * t / period_s).sin())
}

fn constant(rr_s: f64) -> Measured {
    tachogram(|_| rr_s)
}

/// A binomial sample (8 fair coin flips, 256 values) centred on `mean_s`, `step_s` per head:
/// skewness 0 and kurtosis 2.75, i.e. near normal; sd = √2 · `step_s`.
fn near_normal_sample(mean_s: f64, step_s: f64) -> Vec<f64> {
    (0u32..256)
        .map(|flips| mean_s + step_s * (f64::from(flips.count_ones()) - 4.0))
        .collect()
}

/// Half the values at `low_s`, half at `high_s`: skewness 0, kurtosis 1, bimodality 1.
fn two_peaks(low_s: f64, high_s: f64) -> Vec<f64> {
    (0..256)
        .map(|i| if i % 2 == 0 { low_s } else { high_s })
        .collect()
}

fn failed(why: &str) -> Measured {
    Measured {
        failure: Some(why.into()),
        ..Measured::default()
    }
}

/// θ_cNa from 0 to 4 s in 0.1 s steps: regular (0.8 s) below `onset_s`, RR spanning
/// `oscillating_rr_s` from it on (`None`: regular everywhere).
fn sweep_with_onset(onset_s: Option<f64>, oscillating_rr_s: [f64; 2]) -> Vec<SweepPoint> {
    (0..=40)
        .map(|i| {
            let value = f64::from(i) / 10.0;
            let oscillating = onset_s.is_some_and(|onset| value >= onset - 1e-9);
            SweepPoint {
                value,
                rr_s: if oscillating {
                    oscillating_rr_s.to_vec()
                } else {
                    vec![0.8; 2]
                },
                failure: None,
            }
        })
        .collect()
}

fn run(name: RunName, measured: Measured) -> PresetResults {
    PresetResults::nothing().with_run(name, measured)
}

fn swept(which: Sweep, points: Vec<SweepPoint>) -> PresetResults {
    PresetResults::nothing().with_sweep(which, points)
}

fn holds(verdict: fn(&PresetResults) -> Verdict, results: &PresetResults) -> bool {
    let v = verdict(results);
    assert!(!v.value.is_empty(), "a verdict always shows a value");
    v.holds
}

#[test]
fn the_table_has_one_row_per_verdict_function_in_report_order() {
    assert_eq!(CLAIMS.len(), 17);
    assert!(CLAIMS[0].claim.starts_with("Respiration on"));
    assert!(CLAIMS[16]
        .claim
        .starts_with("The solution stays physiological"));
    let rows = judge(&[PresetResults::nothing(), PresetResults::nothing()]);
    assert_eq!(rows.len(), CLAIMS.len());
    assert!(rows.iter().all(|r| r.verdicts.len() == 2));
}

#[test]
fn no_claim_holds_when_every_run_and_every_swept_point_failed() {
    let mut results = PresetResults::nothing();
    for name in RunName::ALL {
        results = results.with_run(name, failed("p left its domain"));
    }
    for which in Sweep::ALL {
        let mut points = sweep_with_onset(None, [0.6, 1.0]);
        for p in &mut points {
            p.failure = Some("p left its domain".into());
            p.rr_s.clear();
        }
        results = results.with_sweep(which, points);
    }
    for claim in &CLAIMS {
        let v = (claim.verdict)(&results);
        assert!(!v.holds, "{}: {}", claim.claim, v.value);
    }
    let v = heart_rate_is_regular(&results);
    assert_eq!(v.value, "no data (p left its domain)");
}

#[test]
fn rsa_holds_when_rr_oscillates_at_the_breathing_period() {
    let r = run(RunName::Respiration, sinusoid(0.8, 0.05, 5.0));
    assert!(holds(rsa_is_visible, &r), "{}", rsa_is_visible(&r).value);
}

#[test]
fn rsa_fails_when_rr_is_regular_or_oscillates_at_another_period() {
    assert!(!holds(
        rsa_is_visible,
        &run(RunName::Respiration, constant(0.8))
    ));
    assert!(!holds(
        rsa_is_visible,
        &run(RunName::Respiration, sinusoid(0.8, 0.05, 10.0))
    ));
}

#[test]
fn regular_heart_rate_holds_below_a_5_ms_spread_and_fails_above() {
    let steady = run(RunName::Regular, beats(&[0.800, 0.801, 0.804]));
    assert!(holds(heart_rate_is_regular, &steady));
    let wobbly = run(RunName::Regular, beats(&[0.800, 0.806]));
    assert!(!holds(heart_rate_is_regular, &wobbly));
}

#[test]
fn the_period_is_about_0_8_s_between_0_75_and_0_85_s() {
    assert!(holds(
        period_is_about_0_8_s,
        &run(RunName::Regular, constant(0.84))
    ));
    assert!(!holds(
        period_is_about_0_8_s,
        &run(RunName::Regular, constant(0.95))
    ));
    assert!(!holds(
        period_is_about_0_8_s,
        &run(RunName::Regular, constant(0.7))
    ));
}

#[test]
fn pressures_hold_within_5_mmhg_of_140_over_80() {
    let near = run(RunName::Regular, with_pressures(&[0.8; 10], 136.0, 84.0));
    assert!(holds(pressures_are_80_over_140, &near));
    assert_eq!(pressures_are_80_over_140(&near).value, "136.0/84.0 mmHg");
}

#[test]
fn pressures_fail_when_either_is_off_by_more_than_5_mmhg() {
    let high_diastolic = run(RunName::Regular, with_pressures(&[0.8; 10], 139.0, 89.0));
    assert!(!holds(pressures_are_80_over_140, &high_diastolic));
    let low_systolic = run(RunName::Regular, with_pressures(&[0.8; 10], 134.0, 80.0));
    assert!(!holds(pressures_are_80_over_140, &low_systolic));
}

#[test]
fn the_papers_onset_at_vna_1_65_holds_at_2_s_and_fails_at_2_4_s() {
    let at = |onset| swept(Sweep::ThetaVna1_65s, sweep_with_onset(onset, [0.6, 1.0]));
    let paper = at(Some(2.0));
    assert!(holds(onset_at_vna_1_65_is_the_papers, &paper));
    assert_eq!(
        onset_at_vna_1_65_is_the_papers(&paper).value,
        "non-regular from 2.00 s to 4.00 s"
    );
    assert!(!holds(onset_at_vna_1_65_is_the_papers, &at(Some(2.4))));
    assert!(!holds(onset_at_vna_1_65_is_the_papers, &at(None)));
}

#[test]
fn model_mds_onset_at_vna_1_65_holds_at_2_4_s_and_fails_at_1_8_s() {
    let at = |onset| swept(Sweep::ThetaVna1_65s, sweep_with_onset(onset, [0.6, 1.0]));
    assert!(holds(onset_at_vna_1_65_is_model_mds, &at(Some(2.4))));
    assert!(!holds(onset_at_vna_1_65_is_model_mds, &at(Some(1.8))));
    assert!(!holds(onset_at_vna_1_65_is_model_mds, &at(None)));
}

#[test]
fn the_onset_at_vna_3_holds_at_0_6_s_and_fails_at_1_5_s() {
    let at = |onset| swept(Sweep::ThetaVna3s, sweep_with_onset(onset, [0.6, 0.9]));
    assert!(holds(onset_at_vna_3_is_the_papers, &at(Some(0.6))));
    assert!(!holds(onset_at_vna_3_is_the_papers, &at(Some(1.5))));
    // the other sweep's onset does not count
    let wrong_sweep = swept(
        Sweep::ThetaVna1_65s,
        sweep_with_onset(Some(0.6), [0.6, 0.9]),
    );
    assert!(!holds(onset_at_vna_3_is_the_papers, &wrong_sweep));
}

#[test]
fn the_rr_range_at_cna_3_vna_1_65_holds_within_50_ms_of_0_45_to_1_1_s() {
    let at = |range| swept(Sweep::ThetaVna1_65s, sweep_with_onset(Some(2.0), range));
    let paper = at([0.47, 1.08]);
    assert!(holds(rr_range_at_cna_3_vna_1_65, &paper));
    assert_eq!(rr_range_at_cna_3_vna_1_65(&paper).value, "0.470–1.080 s");
    assert!(!holds(rr_range_at_cna_3_vna_1_65, &at([0.6, 1.08])));
    assert!(!holds(rr_range_at_cna_3_vna_1_65, &at([0.47, 0.95])));
}

#[test]
fn the_rr_range_at_cna_1_65_vna_3_holds_within_50_ms_of_0_55_to_0_9_s() {
    let at = |range| swept(Sweep::ThetaVna3s, sweep_with_onset(Some(0.6), range));
    assert!(holds(rr_range_at_cna_1_65_vna_3, &at([0.55, 0.9])));
    assert!(!holds(rr_range_at_cna_1_65_vna_3, &at([0.45, 1.1])));
    assert!(!holds(
        rr_range_at_cna_1_65_vna_3,
        &PresetResults::nothing()
    ));
}

#[test]
fn mayer_waves_hold_for_a_10_s_rr_period_at_cna_3_vna_1_65() {
    let r = run(RunName::Mayer, sinusoid(0.8, 0.2, 10.0));
    assert!(holds(mayer_waves_last_about_10_s, &r));
    assert!(mayer_waves_last_about_10_s(&r)
        .value
        .ends_with("none (3/3)"));
}

#[test]
fn mayer_waves_fail_for_a_20_s_period_or_a_regular_rhythm() {
    let slow = run(RunName::Mayer, sinusoid(0.8, 0.2, 20.0));
    assert!(!holds(mayer_waves_last_about_10_s, &slow));
    // a 10 s wave in the 3/3 s run is shown but does not decide
    let only_symmetric = PresetResults::nothing()
        .with_run(RunName::Mayer, constant(0.8))
        .with_run(RunName::OscillatingXi0s, sinusoid(0.8, 0.2, 10.0));
    assert!(!holds(mayer_waves_last_about_10_s, &only_symmetric));
}

fn regular_ladder(unperturbed: Vec<f64>, noisy: Vec<f64>) -> PresetResults {
    PresetResults::nothing()
        .with_run(RunName::RegularXi0s, beats(&unperturbed))
        .with_run(RunName::RegularXi1s, beats(&noisy))
}

#[test]
fn regular_noise_holds_when_a_single_value_broadens_to_a_near_normal_shape() {
    let r = regular_ladder(vec![0.8; 256], near_normal_sample(0.8, 0.02));
    assert!(
        holds(regular_noise_broadens_to_normal, &r),
        "{}",
        regular_noise_broadens_to_normal(&r).value
    );
}

#[test]
fn regular_noise_fails_when_too_narrow_or_not_normal() {
    let narrow = regular_ladder(vec![0.8; 256], near_normal_sample(0.8, 0.002));
    assert!(!holds(regular_noise_broadens_to_normal, &narrow));
    let hardly_wider = regular_ladder(
        near_normal_sample(0.8, 0.002),
        near_normal_sample(0.8, 0.01),
    );
    assert!(!holds(regular_noise_broadens_to_normal, &hardly_wider));
    let double_peaked = regular_ladder(vec![0.8; 256], two_peaks(0.7, 0.9));
    assert!(!holds(regular_noise_broadens_to_normal, &double_peaked));
}

#[test]
fn the_unperturbed_oscillating_histogram_holds_as_double_peaked_when_it_is() {
    let r = run(RunName::OscillatingXi0s, beats(&two_peaks(0.6, 1.0)));
    assert!(holds(oscillating_histogram_is_double_peaked, &r));
    assert_eq!(oscillating_histogram_is_double_peaked(&r).value, "BC 1.00");
}

#[test]
fn the_unperturbed_oscillating_histogram_fails_when_single_peaked_or_regular() {
    let single = run(
        RunName::OscillatingXi0s,
        beats(&near_normal_sample(0.8, 0.05)),
    );
    assert!(!holds(oscillating_histogram_is_double_peaked, &single));
    // two values 1 ms apart are double-peaked by shape but a regular rhythm
    let regular = run(RunName::OscillatingXi0s, beats(&two_peaks(0.800, 0.801)));
    assert!(!holds(oscillating_histogram_is_double_peaked, &regular));
}

fn oscillating_ladder(unperturbed: Vec<f64>, noisy: Vec<f64>) -> PresetResults {
    PresetResults::nothing()
        .with_run(RunName::OscillatingXi0s, beats(&unperturbed))
        .with_run(RunName::OscillatingXi1s, beats(&noisy))
}

#[test]
fn oscillating_noise_holds_when_it_lowers_the_bimodality() {
    let r = oscillating_ladder(two_peaks(0.6, 1.0), near_normal_sample(0.8, 0.1));
    assert!(holds(oscillating_noise_flattens_the_peaks, &r));
}

#[test]
fn oscillating_noise_fails_when_the_peaks_stay_or_sharpen() {
    let same = oscillating_ladder(two_peaks(0.6, 1.0), two_peaks(0.6, 1.0));
    assert!(!holds(oscillating_noise_flattens_the_peaks, &same));
    let sharper = oscillating_ladder(near_normal_sample(0.8, 0.1), two_peaks(0.6, 1.0));
    assert!(!holds(oscillating_noise_flattens_the_peaks, &sharper));
}

#[test]
fn large_oscillating_noise_holds_near_normal_and_fails_double_peaked() {
    let normal = run(
        RunName::OscillatingXi1_5s,
        beats(&near_normal_sample(0.8, 0.1)),
    );
    assert!(holds(large_oscillating_noise_is_normal, &normal));
    assert!(large_oscillating_noise_is_normal(&normal)
        .value
        .starts_with("kurtosis 2.75, skewness "));
    let peaked = run(RunName::OscillatingXi1_5s, beats(&two_peaks(0.6, 1.0)));
    assert!(!holds(large_oscillating_noise_is_normal, &peaked));
}

fn noise_modes(per_beat: Vec<f64>, per_step: Vec<f64>) -> PresetResults {
    PresetResults::nothing()
        .with_run(RunName::RegularXi0s, beats(&[0.8; 8]))
        .with_run(RunName::RegularXi1s, beats(&per_beat))
        .with_run(RunName::PerStep, beats(&per_step))
}

#[test]
fn per_step_noise_holds_when_mean_and_sd_match_per_beat_noise() {
    let r = noise_modes(
        near_normal_sample(0.8, 0.02),
        near_normal_sample(0.81, 0.03),
    );
    assert!(holds(per_step_noise_is_like_per_beat, &r));
}

#[test]
fn per_step_noise_fails_when_the_mean_or_the_sd_differs() {
    let shifted = noise_modes(
        near_normal_sample(0.8, 0.02),
        near_normal_sample(0.84, 0.02),
    );
    assert!(!holds(per_step_noise_is_like_per_beat, &shifted));
    let narrower = noise_modes(
        near_normal_sample(0.8, 0.02),
        near_normal_sample(0.8, 0.005),
    );
    assert!(!holds(per_step_noise_is_like_per_beat, &narrower));
    let wider = noise_modes(
        near_normal_sample(0.8, 0.005),
        near_normal_sample(0.8, 0.02),
    );
    assert!(!holds(per_step_noise_is_like_per_beat, &wider));
}

#[test]
fn c_hat_vna_holds_when_the_variant_stays_regular_at_the_same_period() {
    let r = PresetResults::nothing()
        .with_run(RunName::Regular, constant(0.80))
        .with_run(RunName::OriginalCvna, constant(0.81));
    assert!(holds(c_hat_vna_does_not_matter, &r));
}

#[test]
fn c_hat_vna_fails_when_the_variant_shifts_oscillates_or_diverges() {
    let shifted = PresetResults::nothing()
        .with_run(RunName::Regular, constant(0.80))
        .with_run(RunName::OriginalCvna, constant(0.95));
    assert!(!holds(c_hat_vna_does_not_matter, &shifted));
    let oscillating = PresetResults::nothing()
        .with_run(RunName::Regular, constant(0.80))
        .with_run(RunName::OriginalCvna, sinusoid(0.80, 0.1, 10.0));
    assert!(!holds(c_hat_vna_does_not_matter, &oscillating));
    let diverged = PresetResults::nothing()
        .with_run(RunName::Regular, constant(0.80))
        .with_run(RunName::OriginalCvna, failed("ν_s out of range"));
    let v = c_hat_vna_does_not_matter(&diverged);
    assert!(!v.holds);
    assert_eq!(
        v.value,
        "with ĉ_vNa = 10 the model diverges: ν_s out of range"
    );
}

#[test]
fn sweeps_hold_when_no_point_failed() {
    let r = swept(
        Sweep::ThetaVna1_65s,
        sweep_with_onset(Some(2.0), [0.6, 1.0]),
    )
    .with_sweep(Sweep::ThetaVna3s, sweep_with_onset(Some(0.6), [0.6, 0.9]));
    assert!(holds(sweeps_do_not_diverge, &r));
}

#[test]
fn sweeps_fail_when_a_point_of_either_sweep_diverged() {
    let mut points = sweep_with_onset(Some(0.6), [0.6, 0.9]);
    for p in points.iter_mut().filter(|p| p.value >= 3.45) {
        p.failure = Some("diverged".into());
        p.rr_s.clear();
    }
    let r = swept(
        Sweep::ThetaVna1_65s,
        sweep_with_onset(Some(2.0), [0.6, 1.0]),
    )
    .with_sweep(Sweep::ThetaVna3s, points);
    let v = sweeps_do_not_diverge(&r);
    assert!(!v.holds);
    assert_eq!(v.value, "6 runs diverged (θ_cNa from 3.50 s)");
}
