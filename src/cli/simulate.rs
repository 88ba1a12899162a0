//! `sh_cardio simulate`: one run faster than real time, beats (and samples) to CSV.

use std::path::PathBuf;

use anyhow::Context as _;
use sh_cardio::batch::ecg::EcgRecorder;
use sh_cardio::batch::{csv, run, stats::Summary};

use super::ecg_args::EcgArgs;
use super::model_args::{progress_bar, ModelArgs, ModelFlags, RunLength};

/// Arguments of `sh_cardio simulate`.
#[derive(Debug, clap::Args)]
pub struct SimulateArgs {
    #[command(flatten)]
    model: ModelArgs,
    #[command(flatten)]
    flags: ModelFlags,
    #[command(flatten)]
    length: RunLength,
    /// Per-beat CSV: index,t_s,rr_interval_s,systolic_mmhg,diastolic_mmhg,contractility_mmhg,
    /// theta_cna_s,theta_vna_s,xi_cna_s,xi_vna_s,theta_cna_nominal_s,theta_vna_nominal_s (beats
    /// after the transient; each row's delays are those of the RR interval it ends).
    #[arg(long, value_name = "FILE")]
    beats: PathBuf,
    /// Per-sample CSV of every signal (after the transient).
    #[arg(long, value_name = "FILE")]
    samples: Option<PathBuf>,
    /// Rate of --samples, Hz of simulated time.
    #[arg(long, value_name = "R", default_value_t = 100.0)]
    sample_rate_hz: f64,
    #[command(flatten)]
    ecg: EcgArgs,
}

pub fn run(args: SimulateArgs) -> anyhow::Result<()> {
    let sets = args.flags.sets()?;
    let config = args.model.load(&sets)?;
    let spec = run::RunSpec {
        params: config.model.clone(),
        seed: config.seed,
        duration_s: args.length.duration_s,
        transient_s: args.length.transient_s,
        sample_rate_hz: args.samples.as_ref().map(|_| args.sample_rate_hz),
    };
    spec.check()?;
    let bar = progress_bar(args.length.duration_s.round() as u64, "simulated s");
    let started = std::time::Instant::now();
    let comments = vec![format!(
        "sh_cardio {} simulate: preset {}, seed {}",
        env!("CARGO_PKG_VERSION"),
        config.preset,
        config.seed
    )];
    let mut progress = |t_s: f64| bar.set_position(t_s.round() as u64);
    let (out, ecg_report) = match args.ecg.spec(config.seed, comments) {
        None => (run::run(&spec, &mut progress), None),
        Some(ecg_spec) => {
            let mut recorder = EcgRecorder::new(&ecg_spec, &spec)?;
            let out = run::run_observed(&spec, &mut progress, &mut |sim, beat| {
                recorder.observe(sim, beat)
            });
            match out {
                Ok(out) => (Ok(out), Some(recorder.finish()?)),
                Err(err) => (Err(err), None),
            }
        }
    };
    let out = out.context("simulation stopped")?;
    bar.finish_and_clear();
    let wall_s = started.elapsed().as_secs_f64();

    csv::write_beats(&args.beats, &out.beats)?;
    if let Some(path) = &args.samples {
        csv::write_samples(path, &out.samples)?;
    }

    let p = &config.model;
    println!(
        "simulated {:.0} s (preset {}, seed {}, θ_cNa {} s ± {}, θ_vNa {} s ± {}, {}, respiration {}) in {:.2} s wall ({:.0}× real time)",
        args.length.duration_s,
        config.preset,
        config.seed,
        p.theta_cna_s,
        p.xi_cna_s,
        p.theta_vna_s,
        p.xi_vna_s,
        p.noise_mode,
        if p.respiration { "on" } else { "off" },
        wall_s,
        args.length.duration_s / wall_s.max(1e-9)
    );
    let rr: Vec<f64> = out.beats.iter().map(|b| b.rr_interval_s).collect();
    match Summary::of(&rr) {
        Some(s) => {
            let sys: Vec<f64> = out.beats.iter().map(|b| b.systolic_mmhg).collect();
            let dia: Vec<f64> = out.beats.iter().map(|b| b.diastolic_mmhg).collect();
            let (sys, dia) = (
                Summary::of(&sys).unwrap_or(s),
                Summary::of(&dia).unwrap_or(s),
            );
            println!(
                "{} beats after the {:.0} s transient: RR {:.4} ± {:.4} s (min {:.4}, max {:.4}, {}); \
                 systolic {:.1} mmHg (range {:.1}-{:.1}), diastolic {:.1} mmHg (range {:.1}-{:.1})",
                s.count,
                args.length.transient_s,
                s.mean,
                s.sd,
                s.min,
                s.max,
                if s.is_regular() { "regular" } else { "varying" },
                sys.mean,
                sys.min,
                sys.max,
                dia.mean,
                dia.min,
                dia.max
            );
        }
        None => println!("no beats after the transient"),
    }
    println!("wrote {}", args.beats.display());
    if let Some(path) = &args.samples {
        println!("wrote {} ({} samples)", path.display(), out.samples.len());
    }
    if let Some(report) = &ecg_report {
        println!(
            "ECG: {} samples to t = {} s, {} R peaks",
            report.samples, report.last_sample_s, report.r_peaks
        );
        if let Some(record) = &report.record {
            let files: Vec<String> = record
                .files
                .iter()
                .map(|p| p.display().to_string())
                .collect();
            println!(
                "wrote WFDB record {} ({} frames, {} annotations)",
                files.join(", "),
                record.frames,
                record.annotations
            );
        }
    }
    Ok(())
}
