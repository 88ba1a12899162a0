use super::*;

/// Beats with a varying RR, as a model in its oscillating regime makes them.
fn beats(n: u64) -> Vec<EcgBeat> {
    let mut t = 0.0;
    (0..n)
        .map(|i| {
            let rr = 0.8 + 0.25 * (i as f64 * 0.7).sin();
            t += rr;
            EcgBeat {
                index: i,
                t_s: t,
                rr_interval_s: rr,
            }
        })
        .collect()
}

fn noisy() -> EcgConfig {
    EcgConfig {
        noise_mv: 0.05,
        wander_mv: 0.05,
        mains_mv: 0.02,
        ..EcgConfig::default()
    }
}

/// Runs a synthesiser over `beats` as a driver with a step of `step_s` would, returning every
/// sample up to `end_s − LATENCY_S`.
fn stream(config: EcgConfig, beats: &[EcgBeat], step_s: f64, end_s: f64) -> Vec<EcgSample> {
    let respiration = Respiration {
        on: true,
        hz: 0.2,
        phase_rad: 0.0,
    };
    let mut synth = EcgSynthesiser::new(config, 7, respiration).unwrap();
    let mut out = Vec::new();
    let mut next = beats.iter().peekable();
    let steps = (end_s / step_s).round() as u64;
    for k in 1..=steps {
        let now = k as f64 * step_s;
        while let Some(b) = next.next_if(|b| b.t_s <= now) {
            synth.push_beat(*b).unwrap();
        }
        out.extend(synth.ready(now));
    }
    out
}

#[test]
fn every_r_peak_is_the_local_maximum_within_one_sample_of_its_beat() {
    let config = EcgConfig {
        respiratory_baseline_mv: 0.0,
        ..EcgConfig::default()
    };
    let beats = beats(60);
    let samples = stream(config, &beats, 1e-3, 50.0);
    let fs = config.sample_rate_hz;
    let mut checked = 0;
    for beat in beats.iter().filter(|b| b.t_s < 49.0) {
        let centre = (beat.t_s * fs).round() as usize;
        let window = &samples[centre - 25..=centre + 25];
        let (argmax, _) = window
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.ecg_mv.total_cmp(&b.1.ecg_mv))
            .unwrap();
        let peak_s = window[argmax].t_s;
        assert!(
            (peak_s - beat.t_s).abs() <= 1.0 / fs,
            "beat {} at {} s, peak at {peak_s} s",
            beat.index,
            beat.t_s
        );
        assert_eq!(samples[centre].r_peak_beat, Some(beat.index));
        checked += 1;
    }
    assert!(checked > 50);
    let marked = samples.iter().filter(|s| s.r_peak_beat.is_some()).count();
    assert_eq!(marked, checked);
}

#[test]
fn the_samples_do_not_depend_on_how_the_stream_is_stepped() {
    let beats = beats(40);
    let fine = stream(noisy(), &beats, 1e-3, 30.0);
    let coarse = stream(noisy(), &beats, 0.1, 30.0);
    let odd = stream(noisy(), &beats, 0.0137, 30.0);
    // whole seconds: 500 samples a call, computed in several chunks
    let long = stream(noisy(), &beats, 1.0, 30.0);
    let n = fine.len().min(coarse.len()).min(odd.len()).min(long.len());
    assert!(n > 14_000, "{n}");
    assert_eq!(fine[..n], coarse[..n]);
    assert_eq!(fine[..n], odd[..n]);
    assert_eq!(fine[..n], long[..n]);
    assert!(fine.iter().enumerate().all(|(i, s)| s.index == i as u64));
}

#[test]
fn nothing_is_released_before_the_latency_has_passed() {
    let mut synth = EcgSynthesiser::new(EcgConfig::default(), 1, Respiration::off()).unwrap();
    assert_eq!(synth.ready(LATENCY_S - 1e-9).count(), 0);
    let released: Vec<_> = synth.ready(1.0).collect();
    let last = released.last().unwrap();
    assert!(last.t_s <= 1.0 - LATENCY_S && last.t_s + 1.0 / 500.0 > 1.0 - LATENCY_S);
    assert!(synth.morphology().lead_s() <= LATENCY_S);
}

#[test]
fn a_beat_behind_the_declared_time_or_out_of_order_is_refused_and_changes_nothing() {
    let mut synth = EcgSynthesiser::new(EcgConfig::default(), 1, Respiration::off()).unwrap();
    let beat = |index, t_s| EcgBeat {
        index,
        t_s,
        rr_interval_s: 0.9,
    };
    synth.push_beat(beat(0, 0.9)).unwrap();
    assert!(matches!(
        synth.push_beat(beat(1, 0.8)),
        Err(EcgStreamError::OutOfOrder { .. })
    ));
    let _ = synth.ready(2.0).count();
    let err = synth.push_beat(beat(1, 1.8)).unwrap_err();
    assert_eq!(
        err.to_string(),
        "beat at t = 1.8 s arrived after the stream was declared complete up to 2 s"
    );
    let nan = EcgBeat {
        rr_interval_s: f64::NAN,
        ..beat(1, 2.5)
    };
    assert!(matches!(
        synth.push_beat(nan),
        Err(EcgStreamError::BadBeat { .. })
    ));
    synth.push_beat(beat(1, 2.5)).unwrap();
}

#[test]
fn the_seed_changes_the_noise_and_only_the_noise() {
    let run = |seed| {
        let mut synth = EcgSynthesiser::new(noisy(), seed, Respiration::off()).unwrap();
        for b in beats(5) {
            synth.push_beat(b).unwrap();
        }
        synth.ready(5.0).map(|s| s.ecg_mv).collect::<Vec<_>>()
    };
    let (a, b) = (run(1), run(2));
    assert_eq!(a, run(1));
    assert_ne!(a, b);
    // both are the same ECG under different noise: the difference is noise-sized
    let rms = (a.iter().zip(&b).map(|(x, y)| (x - y).powi(2)).sum::<f64>() / a.len() as f64).sqrt();
    assert!(rms > 0.05 && rms < 0.2, "{rms}");
}

#[test]
fn breathing_moves_the_baseline_and_switching_it_off_takes_effect_at_its_time() {
    let on = Respiration {
        on: true,
        hz: 0.2,
        phase_rad: 0.0,
    };
    let mut synth = EcgSynthesiser::new(EcgConfig::default(), 1, on).unwrap();
    synth.set_respiration(10.0, Respiration::off()).unwrap();
    let samples: Vec<_> = synth.ready(20.0).collect();
    // no beats: the signal is the respiratory baseline alone, −B cos(2π f t), then 0
    for s in &samples {
        let expected = if s.t_s < 10.0 {
            -0.15 * (2.0 * std::f64::consts::PI * 0.2 * s.t_s).cos()
        } else {
            0.0
        };
        assert!((s.ecg_mv - expected).abs() < 1e-12, "{} s", s.t_s);
    }
    assert!(synth.set_respiration(5.0, on).is_err());
}

#[test]
fn a_release_dropped_early_leaves_the_rest_for_the_next_call() {
    let beats = beats(20);
    let whole = stream(noisy(), &beats, 0.1, 15.0);
    let mut synth = EcgSynthesiser::new(noisy(), 7, breathing_at_0()).unwrap();
    for b in beats.iter().filter(|b| b.t_s <= 15.0) {
        synth.push_beat(*b).unwrap();
    }
    // a few samples at a time, each call dropped after three (its chunk computed further)
    let mut parts = Vec::new();
    while parts.len() < whole.len() {
        let before = parts.len();
        parts.extend(synth.ready(15.0).take(3));
        assert!(parts.len() > before, "stuck at {before}");
    }
    assert_eq!(parts, whole);
    assert_eq!(synth.ready(15.0).count(), 0);
}

#[test]
fn a_respiration_change_inside_a_long_release_takes_effect_on_its_sample() {
    let beats = beats(30);
    let run = |step_s: f64| {
        let mut synth = EcgSynthesiser::new(noisy(), 3, breathing()).unwrap();
        // off from 7.3 s (inside a chunk at any step), on again from 12.1 s
        synth.set_respiration(7.3, Respiration::off()).unwrap();
        synth.set_respiration(12.1, breathing()).unwrap();
        let mut out = Vec::new();
        let mut next = beats.iter().peekable();
        for k in 1..=(25.0 / step_s).round() as u64 {
            let now = k as f64 * step_s;
            while let Some(b) = next.next_if(|b| b.t_s <= now) {
                synth.push_beat(*b).unwrap();
            }
            out.extend(synth.ready(now));
        }
        out
    };
    let fine = run(1e-3); // a sample at a time
    let chunked = run(5.0); // 2,500 samples a call
    assert_eq!(fine.len(), chunked.len());
    assert!(fine.len() > 12_000, "{}", fine.len());
    assert_eq!(fine, chunked);
    // and the change is in force from its sample: against a stream that never breathes, the
    // ECG is equal (bit for bit) from 7.3 s to 12.1 s only
    let mut never = EcgSynthesiser::new(noisy(), 3, Respiration::off()).unwrap();
    for b in beats.iter().filter(|b| b.t_s <= 25.0) {
        never.push_beat(*b).unwrap();
    }
    let never: Vec<_> = never.ready(25.0).collect();
    let same: Vec<bool> = fine
        .iter()
        .zip(&never)
        .map(|(a, b)| a.ecg_mv.to_bits() == b.ecg_mv.to_bits())
        .collect();
    let first = same.iter().position(|&s| s).unwrap();
    let last = same.iter().rposition(|&s| s).unwrap();
    assert_eq!(fine[first].index, 3650); // 7.3 s at 500 Hz
    assert!(
        (fine[last].t_s - 12.1).abs() < 1.5 / 500.0,
        "{}",
        fine[last].t_s
    );
    assert!(same[first..=last].iter().all(|&s| s));
}

fn breathing_at_0() -> Respiration {
    Respiration {
        on: true,
        hz: 0.2,
        phase_rad: 0.0,
    }
}

/// Steps a synthesiser over `beats` at 10 ms, running `switch` on it at `switch_s` and
/// skipping instead of releasing while `skipping(now)`; returns what it released.
fn stream_with(
    mut synth: EcgSynthesiser,
    beats: &[EcgBeat],
    end_s: f64,
    switch_s: f64,
    switch: impl Fn(&mut EcgSynthesiser),
    skipping: impl Fn(f64) -> bool,
) -> Vec<EcgSample> {
    let mut out = Vec::new();
    let mut next = beats.iter().peekable();
    let mut switched = false;
    for k in 1..=(end_s / 0.01).round() as u64 {
        let now = k as f64 * 0.01;
        while let Some(b) = next.next_if(|b| b.t_s <= now) {
            synth.push_beat(*b).unwrap();
        }
        if !switched && now >= switch_s {
            switch(&mut synth);
            switched = true;
        }
        if skipping(now) {
            synth.skip_to(now);
        } else {
            out.extend(synth.ready(now));
        }
    }
    out
}

fn breathing() -> Respiration {
    Respiration {
        on: true,
        hz: 0.2,
        phase_rad: 0.3,
    }
}

#[test]
fn a_skipped_stretch_leaves_the_clean_ecg_after_it_exactly_as_an_unbroken_stream() {
    let beats = beats(30);
    let fresh = || EcgSynthesiser::new(EcgConfig::default(), 3, breathing()).unwrap();
    let whole = stream_with(fresh(), &beats, 20.0, 0.0, |_| {}, |_| false);
    let broken = stream_with(
        fresh(),
        &beats,
        20.0,
        0.0,
        |_| {},
        |now| (5.0..9.0).contains(&now),
    );
    let resumed = broken.iter().position(|s| s.t_s > 4.6).unwrap();
    let first = broken[resumed].index;
    assert!(
        first > (8.4 * 500.0) as u64,
        "nothing of the skipped stretch: {first}"
    );
    // before the skip: identical; after it: identical from the first sample released
    assert_eq!(broken[..resumed], whole[..resumed]);
    assert_eq!(broken[resumed..], whole[first as usize..]);
    let marked = |s: &[EcgSample]| s.iter().filter(|x| x.r_peak_beat.is_some()).count();
    assert_eq!(
        marked(&broken),
        marked(&whole[..resumed]) + marked(&whole[first as usize..])
    );
}

#[test]
fn a_new_rate_continues_the_stream_without_a_gap_and_with_the_beats_it_holds() {
    let beats = beats(30);
    let quiet = EcgConfig::default();
    let fast = EcgConfig {
        sample_rate_hz: 1000.0,
        ..quiet
    };
    let switched = stream_with(
        EcgSynthesiser::new(quiet, 3, breathing()).unwrap(),
        &beats,
        20.0,
        7.005,
        |synth| synth.reconfigure(fast).unwrap(),
        |_| false,
    );
    let at_fast = stream_with(
        EcgSynthesiser::new(fast, 3, breathing()).unwrap(),
        &beats,
        20.0,
        0.0,
        |_| {},
        |_| false,
    );
    let at_slow = stream_with(
        EcgSynthesiser::new(quiet, 3, breathing()).unwrap(),
        &beats,
        20.0,
        0.0,
        |_| {},
        |_| false,
    );
    let cut = switched
        .windows(2)
        .position(|w| w[1].index != w[0].index + 1)
        .unwrap()
        + 1;
    let (before, after) = switched.split_at(cut);
    // up to the switch: the 500-Hz stream; after it: the 1000-Hz stream, from the next instant
    assert_eq!(before, &at_slow[..cut]);
    let last_s = before.last().unwrap().t_s;
    assert_eq!(after[0].index, (last_s * 1000.0).round() as u64 + 2);
    assert!(after[0].t_s > last_s && after[0].t_s - last_s <= 1.0 / 500.0);
    assert_eq!(after, &at_fast[after[0].index as usize..][..after.len()]);
    // every beat marked once
    let beats_marked: Vec<u64> = switched.iter().filter_map(|s| s.r_peak_beat).collect();
    assert!(
        beats_marked.windows(2).all(|w| w[1] == w[0] + 1),
        "{beats_marked:?}"
    );
}

#[test]
fn a_refused_setting_changes_nothing() {
    let mut synth = EcgSynthesiser::new(EcgConfig::default(), 1, Respiration::off()).unwrap();
    let _ = synth.ready(2.0).count();
    let next = synth.next_index();
    let bad = EcgConfig {
        sample_rate_hz: 2000.0,
        ..EcgConfig::default()
    };
    assert_eq!(
        synth.reconfigure(bad).unwrap_err().to_string(),
        "ecg_rate_hz = 2000 is out of range: allowed 125 ..= 1000"
    );
    assert_eq!(synth.next_index(), next);
    assert_eq!(synth.config(), &EcgConfig::default());
}

#[test]
fn the_recurrence_stays_on_the_closed_form_of_every_wave() {
    let morphology = Morphology::ecgsyn();
    let mut worst: f64 = 0.0;
    let mut compared = 0;
    for rate_hz in [125.0, 500.0, 1000.0] {
        for rr_s in [0.3, 1.0, 2.0] {
            for (k, wave) in morphology.beat(rr_s).iter().enumerate() {
                // an R peak off the grid, so no sample falls on a centre by construction
                let t_r_s = 3.000_37;
                let mut placed = PlacedWave::of(wave, t_r_s);
                let mut nonzero = 0;
                for index in 0..(6.0 * rate_hz) as u64 {
                    let t_s = index as f64 / rate_hz;
                    let closed = placed.closed_form(t_s);
                    let recurred = placed.at(index, rate_hz);
                    let error = (recurred - closed).abs() / wave.amplitude_mv.abs();
                    assert!(
                        error < 1e-10,
                        "wave {k} at {rate_hz} Hz, RR {rr_s} s, sample {index}: {recurred} \
                         against {closed}"
                    );
                    worst = worst.max(error);
                    nonzero += usize::from(closed != 0.0);
                }
                assert!(nonzero > 3, "wave {k} at {rate_hz} Hz: {nonzero} samples");
                compared += nonzero;
            }
        }
    }
    assert!(compared > 5_000, "{compared}");
    // measured: 1.0e-12 at worst over the three rates
    assert!(worst > 0.0, "the recurrence was never used");
}

#[test]
fn a_wave_walked_over_a_skip_or_anchored_on_a_new_grid_has_the_unbroken_values() {
    let wave = Morphology::ecgsyn().beat(1.0)[4]; // T: the longest support
    let placed = PlacedWave::of(&wave, 1.0);
    let grid = |rate_hz: f64, indices: &mut dyn Iterator<Item = u64>| -> Vec<(u64, u64)> {
        let mut w = placed;
        indices.map(|i| (i, w.at(i, rate_hz).to_bits())).collect()
    };
    let whole = grid(500.0, &mut (0..1500));
    let skipping = grid(500.0, &mut (0..1500).filter(|i| !(600..700).contains(i)));
    let lookup: std::collections::BTreeMap<u64, u64> = whole.iter().copied().collect();
    for (i, bits) in &skipping {
        assert_eq!(lookup[i], *bits, "sample {i} after the skip");
    }
    // 500 Hz up to sample 600, then the grid of 1000 Hz: the values of a 1000-Hz wave
    let mut switched = placed;
    for i in 0..600u64 {
        switched.at(i, 500.0);
    }
    switched.forget_rate();
    let fast = grid(1000.0, &mut (0..3000));
    for i in 1200..3000u64 {
        let v = switched.at(i, 1000.0);
        assert_eq!(
            v.to_bits(),
            fast[i as usize].1,
            "sample {i} at the new rate"
        );
    }
}
