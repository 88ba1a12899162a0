//! The model against what the paper and MODEL.md report, run through the public core API.
//! Reference values and their tolerances are named constants next to where they come from.

use sh_cardio::batch::stats::{dominant_period_s, Summary};
use sh_cardio::model::{Beat, ModelError, NoiseMode, ParamError, Params, Preset, Simulation};

/// MODEL.md: independent implementations of the printed equations find a regular period near
/// 0.95 s at about 139/89 mmHg.
const PRINTED_PERIOD_S: f64 = 0.95;
const PRINTED_SYSTOLIC_MMHG: f64 = 139.0;
const PRINTED_DIASTOLIC_MMHG: f64 = 89.0;
/// MODEL.md: `figure-fit` gives a regular period of about 0.76 s at 135/82 mmHg.
const FIGURE_FIT_PERIOD_S: f64 = 0.76;
/// How close "near" is for a period, s, and for a pressure, mmHg.
const PERIOD_TOL_S: f64 = 0.02;
const PRESSURE_TOL_MMHG: f64 = 2.0;
/// "Roughly 10 s (Mayer waves)": the printed equations give ≈ 13.6 s at θ_cNa = 3 s, longer than
/// the paper's 10 s but inside the Mayer-wave band; a period outside this range would mean a
/// different kind of oscillation.
const MAYER_PERIOD_RANGE_S: std::ops::RangeInclusive<f64> = 8.0..=15.0;
/// The paper's transient.
const TRANSIENT_S: f64 = 500.0;

fn beats_after_transient(params: Params, seed: u64, duration_s: f64) -> Vec<Beat> {
    let mut sim = Simulation::new(params, seed).expect("valid parameters");
    let mut beats = Vec::new();
    while sim.time_s() < duration_s {
        if let Some(beat) = sim.step().expect("model stays physiological") {
            if beat.t_s >= TRANSIENT_S {
                beats.push(beat);
            }
        }
    }
    beats
}

fn rr_summary(beats: &[Beat]) -> Summary {
    Summary::of(&beats.iter().map(|b| b.rr_interval_s).collect::<Vec<_>>()).unwrap()
}

fn mean(values: impl Iterator<Item = f64>) -> f64 {
    let v: Vec<f64> = values.collect();
    v.iter().sum::<f64>() / v.len() as f64
}

#[test]
fn rr_interval_is_constant_in_the_regular_regime() {
    let beats = beats_after_transient(Params::preset(Preset::Printed), 1, 800.0);
    let rr = rr_summary(&beats);
    assert!(rr.is_regular(), "RR spread {} s", rr.spread());
    assert!(
        (rr.mean - PRINTED_PERIOD_S).abs() < PERIOD_TOL_S,
        "mean RR {}",
        rr.mean
    );
    let sys = mean(beats.iter().map(|b| b.systolic_mmhg));
    let dia = mean(beats.iter().map(|b| b.diastolic_mmhg));
    assert!(
        (sys - PRINTED_SYSTOLIC_MMHG).abs() < PRESSURE_TOL_MMHG,
        "systolic {sys}"
    );
    assert!(
        (dia - PRINTED_DIASTOLIC_MMHG).abs() < PRESSURE_TOL_MMHG,
        "diastolic {dia}"
    );
}

#[test]
fn figure_fit_gives_a_period_near_0_76_s() {
    let beats = beats_after_transient(Params::preset(Preset::FigureFit), 1, 800.0);
    let rr = rr_summary(&beats);
    assert!(rr.is_regular(), "RR spread {} s", rr.spread());
    assert!(
        (rr.mean - FIGURE_FIT_PERIOD_S).abs() < PERIOD_TOL_S,
        "mean RR {}",
        rr.mean
    );
}

#[test]
fn theta_cna_3_s_oscillates_with_mayer_like_waves_of_about_10_s() {
    let params = Params {
        theta_cna_s: 3.0,
        ..Params::default()
    };
    let beats = beats_after_transient(params, 1, 1000.0);
    let rr = rr_summary(&beats);
    assert!(
        rr.spread() > 0.2,
        "RR spread {} s: not oscillating",
        rr.spread()
    );
    let t: Vec<f64> = beats.iter().map(|b| b.t_s).collect();
    let r: Vec<f64> = beats.iter().map(|b| b.rr_interval_s).collect();
    let period = dominant_period_s(&t, &r, 40.0).expect("a periodic oscillation");
    assert!(MAYER_PERIOD_RANGE_S.contains(&period), "period {period} s");
}

#[test]
fn the_onset_of_oscillation_at_theta_vna_1_65_s_lies_between_2_0_and_2_6_s() {
    let at = |theta_cna_s: f64| {
        let params = Params {
            theta_cna_s,
            ..Params::default()
        };
        rr_summary(&beats_after_transient(params, 1, 900.0))
    };
    let below = at(2.0);
    let above = at(2.6);
    assert!(
        below.is_regular(),
        "θ_cNa = 2.0 s: spread {}",
        below.spread()
    );
    assert!(
        !above.is_regular(),
        "θ_cNa = 2.6 s: spread {}",
        above.spread()
    );
}

#[test]
fn identical_seeds_give_bit_identical_beats_and_different_seeds_differ() {
    let noisy = Params {
        xi_cna_s: 1.0,
        xi_vna_s: 1.0,
        ..Params::default()
    };
    let run = |seed| {
        let mut sim = Simulation::new(noisy.clone(), seed).unwrap();
        let mut beats = Vec::new();
        while sim.time_s() < 120.0 {
            if let Some(b) = sim.step().unwrap() {
                beats.push(b);
            }
        }
        beats
    };
    let (a, b, c) = (run(7), run(7), run(8));
    assert!(a.len() > 100);
    let bits = |beats: &[Beat]| -> Vec<u64> {
        beats
            .iter()
            .flat_map(|b| [b.t_s, b.rr_interval_s, b.systolic_mmhg, b.theta_cna_s])
            .map(f64::to_bits)
            .collect()
    };
    assert_eq!(bits(&a), bits(&b));
    assert_ne!(bits(&a), bits(&c));
}

#[test]
fn per_beat_noise_holds_one_delay_per_cycle_and_widens_the_rr_distribution() {
    let params = Params {
        xi_cna_s: 1.0,
        xi_vna_s: 1.0,
        noise_mode: NoiseMode::PerBeat,
        ..Params::default()
    };
    let beats = beats_after_transient(params, 3, 900.0);
    // each cycle's effective delay is θ + the one ξ of that cycle
    for b in &beats {
        assert!((0.65..=2.65).contains(&b.theta_cna_s), "{b:?}");
        assert!((0.65..=2.65).contains(&b.theta_vna_s), "{b:?}");
    }
    let distinct: std::collections::BTreeSet<u64> =
        beats.iter().map(|b| b.xi_cna_s.to_bits()).collect();
    assert!(distinct.len() > beats.len() / 2, "a fresh ξ per cycle");
    let deterministic = rr_summary(&beats_after_transient(Params::default(), 3, 900.0));
    let rr = rr_summary(&beats);
    assert!(
        rr.sd > 10.0 * deterministic.sd && rr.sd > 0.005,
        "sd {} vs {}",
        rr.sd,
        deterministic.sd
    );
}

/// A beat describes one RR interval completely: its effective delays are its nominal delays
/// plus its own noise, bit for bit, and they are the delays the model stepped with over that
/// interval (what `sample()` reported during it), not the next interval's.
#[test]
fn every_beat_reports_the_nominal_delay_and_noise_of_its_own_interval() {
    for mode in [NoiseMode::PerBeat, NoiseMode::PerStep] {
        let params = Params {
            theta_cna_s: 3.0,
            xi_cna_s: 1.0,
            xi_vna_s: 0.5,
            noise_mode: mode,
            ..Params::default()
        };
        let mut sim = Simulation::new(params.clone(), 7).expect("valid parameters");
        let mut beats = 0;
        // Per-beat mode: the effective delays every step of the current interval ran with.
        let mut in_force = sim.sample();
        let mut interval_constant = true;
        while sim.time_s() < 120.0 {
            let before = sim.sample();
            interval_constant &= before.theta_cna_s == in_force.theta_cna_s
                && before.theta_vna_s == in_force.theta_vna_s;
            let Some(beat) = sim.step().expect("model stays physiological") else {
                continue;
            };
            beats += 1;
            assert_eq!(beat.theta_cna_nominal_s, params.theta_cna_s, "{beat:?}");
            assert_eq!(beat.theta_vna_nominal_s, params.theta_vna_s, "{beat:?}");
            assert_eq!(
                beat.theta_cna_s,
                beat.theta_cna_nominal_s + beat.xi_cna_s,
                "{mode}: {beat:?}"
            );
            assert_eq!(
                beat.theta_vna_s,
                beat.theta_vna_nominal_s + beat.xi_vna_s,
                "{mode}: {beat:?}"
            );
            if mode == NoiseMode::PerBeat {
                assert!(interval_constant, "per-beat noise held over the interval");
                assert_eq!(beat.theta_cna_s, in_force.theta_cna_s, "{beat:?}");
                assert_eq!(beat.theta_vna_s, in_force.theta_vna_s, "{beat:?}");
                in_force = sim.sample();
            }
        }
        assert!(beats > 100, "{mode}: {beats} beats");
    }
}

#[test]
fn per_step_noise_averages_out_within_a_cycle_and_still_perturbs_the_rhythm() {
    let params = Params {
        xi_cna_s: 1.0,
        xi_vna_s: 1.0,
        noise_mode: NoiseMode::PerStep,
        ..Params::default()
    };
    let beats = beats_after_transient(params, 3, 800.0);
    // ~900 independent draws per cycle: the cycle mean is within a few sd/√n of θ
    for b in &beats {
        assert!((b.theta_cna_s - 1.65).abs() < 0.1, "{b:?}");
    }
    let distinct: std::collections::BTreeSet<u64> =
        beats.iter().map(|b| b.theta_cna_s.to_bits()).collect();
    assert!(distinct.len() > beats.len() / 2, "the cycle means vary");
    let deterministic = rr_summary(&beats_after_transient(Params::default(), 3, 800.0));
    assert!(rr_summary(&beats).sd > deterministic.sd);
}

#[test]
fn invalid_parameters_are_rejected_with_the_parameter_named() {
    let cases: Vec<(Params, &str)> = vec![
        (
            Params {
                theta_cna_s: -1.0,
                ..Params::default()
            },
            "theta_cna_s",
        ),
        (
            Params {
                xi_vna_s: 2.0,
                ..Params::default()
            },
            "xi_vna_s",
        ),
        (
            Params {
                tau_v0_s: f64::NAN,
                ..Params::default()
            },
            "tau_v0_s",
        ),
        (
            Params {
                step_s: 0.5,
                ..Params::default()
            },
            "step_s",
        ),
    ];
    for (params, name) in cases {
        let err = Simulation::new(params, 1).unwrap_err();
        let named = match &err {
            ParamError::NotFinite { name, .. } | ParamError::OutOfRange { name, .. } => *name,
            ParamError::NoiseExceedsDelay { xi_name, .. } => *xi_name,
            other => panic!("unexpected {other:?}"),
        };
        assert_eq!(named, name, "{err}");
    }
}

#[test]
fn a_rejected_command_leaves_the_running_model_untouched() {
    let mut sim = Simulation::new(Params::default(), 1).unwrap();
    for _ in 0..5000 {
        sim.step().unwrap();
    }
    let before = sim.params().clone();
    assert!(sim.set_delays(-1.0, 1.65).is_err());
    assert!(sim
        .set_noise(5.0, 0.0, NoiseMode::PerBeat, Some(9))
        .is_err());
    assert_eq!(sim.params(), &before);
    assert_eq!(sim.seed(), 1);
    // and the run continues exactly like an untouched twin
    let mut twin = Simulation::new(Params::default(), 1).unwrap();
    for _ in 0..5000 {
        twin.step().unwrap();
    }
    for _ in 0..3000 {
        assert_eq!(sim.step().unwrap(), twin.step().unwrap());
    }
    assert_eq!(sim.sample(), twin.sample());
}

#[test]
fn delays_longer_than_the_initial_history_are_served_after_a_command() {
    let mut sim = Simulation::new(Params::default(), 1).unwrap();
    for _ in 0..20_000 {
        sim.step().unwrap();
    }
    sim.set_delays(3.5, 3.0).unwrap();
    sim.set_noise(1.5, 1.5, NoiseMode::PerStep, None).unwrap();
    for _ in 0..20_000 {
        sim.step().unwrap();
    }
    let s = sim.sample();
    assert!(s.nu_s_delayed_cna.is_finite() && (2.0..=5.0).contains(&s.theta_cna_s));
}

#[test]
fn original_cvna_with_figure_fit_gain_is_reported_as_diverging_not_as_nan() {
    let params = Params {
        k_vna: 2.2,
        ..Params::preset(Preset::OriginalCvna)
    };
    let mut sim = Simulation::new(params, 1).unwrap();
    let err = loop {
        match sim.step() {
            Ok(_) => {
                let s = sim.sample();
                assert!(s.pressure_mmhg.is_finite() && s.tau_v_s > 0.0);
                assert!(sim.time_s() < 2000.0, "expected divergence");
            }
            Err(e) => break e,
        }
    };
    match &err {
        ModelError::NonPhysiological {
            quantity, value, ..
        } => {
            assert!(
                (*quantity == "tau_v_s" && *value <= 0.0) || *quantity == "pressure_mmhg",
                "{err}"
            );
        }
        other => panic!("unexpected {other:?}"),
    }
    // the failure is sticky: no further steps, same error
    assert_eq!(sim.step().unwrap_err(), err);
    sim.reset(None);
    assert!(sim.step().is_ok() && sim.time_s() > 0.0);
}

#[test]
fn beats_fall_on_multiples_of_t0_when_autonomic_effects_are_off() {
    // With k_φ^cNa = k_φ^p = 0, dφ/dt = 1/T0 exactly: beats at t = k·T0.
    let params = Params {
        k_phi_cna: 0.0,
        k_phi_p: 0.0,
        ..Params::default()
    };
    let mut sim = Simulation::new(params, 1).unwrap();
    let mut beats = Vec::new();
    while beats.len() < 20 {
        if let Some(b) = sim.step().unwrap() {
            beats.push(b);
        }
    }
    for (k, b) in beats.iter().enumerate() {
        let expected = (k + 1) as f64 * 1.1;
        assert!(
            (b.t_s - expected).abs() < 1e-9,
            "beat {k} at {} s, expected {expected}",
            b.t_s
        );
        assert!((b.rr_interval_s - 1.1).abs() < 1e-9);
        assert_eq!(b.index, k as u64);
    }
}
