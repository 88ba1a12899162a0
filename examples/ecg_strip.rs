//! The figure of docs/ECG.md: 10 s of the synthetic ECG (500 Hz, respiration on, 0.02 mV white
//! noise) after the 500-s transient, with the model's beats, the samples marked as their R
//! peaks, and P, Q, R, S, T labelled on one beat.
//!
//! `cargo run --release --example ecg_strip -- docs/ecg/ecg_strip.png`

use std::path::PathBuf;

use sh_cardio::batch::run::{run_observed, RunSpec};
use sh_cardio::ecg::morphology::WAVE_NAMES;
use sh_cardio::ecg::{EcgConfig, EcgSynthesiser, Morphology, Respiration};
use sh_cardio::model::Params;
use sh_cardio::plot::{ecg_strip_png, EcgStrip};

const FROM_S: f64 = 500.0;
const TO_S: f64 = 510.0;

fn main() -> anyhow::Result<()> {
    let path = PathBuf::from(
        std::env::args()
            .nth(1)
            .unwrap_or_else(|| "docs/ecg/ecg_strip.png".into()),
    );
    let params = Params {
        respiration: true,
        ..Params::default()
    };
    let config = EcgConfig {
        noise_mv: 0.02,
        ..EcgConfig::default()
    };
    let spec = RunSpec {
        params: params.clone(),
        seed: 1,
        duration_s: TO_S + 1.0,
        transient_s: FROM_S,
        sample_rate_hz: None,
    };
    let mut synth = EcgSynthesiser::new(config, 1, Respiration::of(&params))?;
    let (mut t, mut v, mut peaks) = (Vec::new(), Vec::new(), Vec::new());
    let out = run_observed(&spec, &mut |_| {}, &mut |sim, beat| {
        if let Some(beat) = beat {
            synth.push_beat(beat.into())?;
        }
        for s in synth
            .ready(sim.time_s())
            .filter(|s| (FROM_S..=TO_S).contains(&s.t_s))
        {
            t.push(s.t_s);
            v.push(s.ecg_mv);
            if s.r_peak_beat.is_some() {
                peaks.push((s.t_s, s.ecg_mv));
            }
        }
        Ok(())
    })?;
    let beats: Vec<f64> = out.beats.iter().map(|b| b.t_s).collect();
    // label the waves of the second beat in the strip at their centres
    let beat = out
        .beats
        .iter()
        .filter(|b| b.t_s > FROM_S + 0.5)
        .nth(1)
        .unwrap();
    let waves = Morphology::ecgsyn().beat(beat.rr_interval_s);
    let at = |time: f64| {
        let i = t.partition_point(|&x| x < time).min(t.len() - 1);
        v[i]
    };
    let labels: Vec<(f64, f64, &str)> = waves
        .iter()
        .zip(WAVE_NAMES)
        .map(|(w, name)| {
            let time = beat.t_s + w.centre_s;
            // Q and S are 25 ms either side of R: their labels go left and right of it, below
            let (dx, dy) = match name {
                "Q" => (-0.045, -0.12),
                "S" => (0.012, -0.12),
                _ => (-0.012, 0.0),
            };
            (time + dx, at(time) + dy, name)
        })
        .collect();
    ecg_strip_png(
        &path,
        &EcgStrip {
            title: "Synthetic ECG locked to the model's beats (500 Hz, respiration on, 0.02 mV noise): beats (lines), R-peak samples (dots)",
            t_s: &t,
            ecg_mv: &v,
            beat_times_s: &beats,
            r_peaks: &peaks,
            labels: &labels,
        },
    )?;
    println!("wrote {}", path.display());
    Ok(())
}
