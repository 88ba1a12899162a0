//! `sh_cardio simulate`: one run faster than real time, beats (and samples) streamed to CSV as
//! they are made, so memory stays bounded however long the run and an interrupted run leaves
//! valid files of everything up to the interrupt.

use std::ops::ControlFlow;
use std::path::{Path, PathBuf};

use indicatif::ProgressBar;
use sh_cardio::batch::csv::{self, CsvStream};
use sh_cardio::batch::ecg::{EcgRecorder, EcgReport};
use sh_cardio::batch::run::{self, RunSink};
use sh_cardio::batch::stats::RunningSummary;
use sh_cardio::batch::BatchError;
use sh_cardio::config::Config;
use sh_cardio::model::{Beat, Sample, Simulation};

use super::ecg_args::EcgArgs;
use super::interrupt;
use super::limits;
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
    /// after the transient; each row's delays are those of the RR interval it ends). Written
    /// as the run goes: after Ctrl-C or a kill it holds the beats up to then.
    #[arg(long, value_name = "FILE")]
    beats: PathBuf,
    /// Per-sample CSV of every signal (after the transient), written as the run goes.
    #[arg(long, value_name = "FILE")]
    samples: Option<PathBuf>,
    #[arg(long, value_name = "R", default_value_t = 100.0, value_parser = limits::SAMPLE_RATE_HZ,
        help = limits::SAMPLE_RATE_HZ.help("Rate of --samples, Hz of simulated time (at most one sample per integration step)."))]
    sample_rate_hz: f64,
    #[command(flatten)]
    ecg: EcgArgs,
}

/// Simulated time between two flushes of the CSV files, s: a kill loses at most this much of
/// the run (or [`csv::STREAM_BUFFER_BYTES`] of rows, whichever is less). At full speed it is a
/// few hundredths of a second of wall time.
const FLUSH_EVERY_S: f64 = 60.0;

pub fn run(args: SimulateArgs) -> anyhow::Result<()> {
    let config = args.model.load(&args.flags.overrides()?)?;
    let spec = run::RunSpec {
        params: config.model.clone(),
        seed: config.seed,
        duration_s: args.length.duration_s,
        transient_s: args.length.transient_s,
        sample_rate_hz: args.samples.as_ref().map(|_| args.sample_rate_hz),
    };
    spec.check()?;
    spec.params.validate()?;
    interrupt::install()?;
    let comments = vec![format!(
        "sh_cardio {} simulate: preset {}, seed {}",
        env!("CARGO_PKG_VERSION"),
        config.preset,
        config.seed
    )];
    // The ECG's files first: a WFDB record or EDF+ file that exists is refused before
    // beats.csv is made.
    let ecg = args
        .ecg
        .spec(config.seed, comments)
        .map(|ecg_spec| EcgRecorder::new(&ecg_spec, &spec))
        .transpose()?;
    let mut sink = StreamingSink::create(&args.beats, args.samples.as_deref(), &spec)?;
    sink.ecg = ecg;
    let started = std::time::Instant::now();
    let end = run::run_into(&spec, &mut sink);
    sink.bar.finish_and_clear();
    let wall_s = started.elapsed().as_secs_f64();
    // Whatever stopped the run, the rows made so far go to the files.
    let flushed = sink.flush();
    let end = end.map_err(|e| anyhow::Error::new(e).context("simulation stopped"))?;
    flushed?;
    let ecg_report = sink.ecg.take().map(EcgRecorder::finish).transpose()?;
    print_summary(&args, &config, &sink, end.t_s, wall_s);
    if let Some(report) = &ecg_report {
        print_ecg(report);
    }
    if end.stopped_early {
        anyhow::bail!(
            "interrupted by {} at t = {:.0} s of {} s: {} holds the {} beats up to then",
            interrupt::received().unwrap_or("a signal"),
            end.t_s,
            args.length.duration_s,
            args.beats.display(),
            sink.beats.rows()
        );
    }
    Ok(())
}

/// The run's sink: each beat and sample as a CSV row, the running statistics of the summary,
/// the progress bar, and the stop on a signal.
struct StreamingSink {
    beats: CsvStream,
    samples: Option<CsvStream>,
    rr_s: RunningSummary,
    systolic_mmhg: RunningSummary,
    diastolic_mmhg: RunningSummary,
    bar: ProgressBar,
    /// Simulated time of the last flush, s.
    flushed_at_s: f64,
    /// The ECG (CSV, WFDB record) when asked for: it sees the model after every step.
    ecg: Option<EcgRecorder>,
}

impl StreamingSink {
    fn create(
        beats: &Path,
        samples: Option<&Path>,
        spec: &run::RunSpec,
    ) -> Result<Self, BatchError> {
        Ok(StreamingSink {
            beats: CsvStream::create(beats, csv::BEAT_COLUMNS)?,
            samples: samples
                .map(|path| CsvStream::create(path, csv::SAMPLE_COLUMNS))
                .transpose()?,
            rr_s: RunningSummary::default(),
            systolic_mmhg: RunningSummary::default(),
            diastolic_mmhg: RunningSummary::default(),
            bar: progress_bar(spec.duration_s.round() as u64, "simulated s"),
            flushed_at_s: 0.0,
            ecg: None,
        })
    }

    fn flush(&mut self) -> Result<(), BatchError> {
        self.beats.flush()?;
        self.samples.as_mut().map_or(Ok(()), CsvStream::flush)
    }
}

impl RunSink for StreamingSink {
    fn step(&mut self, sim: &Simulation, beat: Option<&Beat>) -> Result<(), BatchError> {
        match &mut self.ecg {
            Some(ecg) => ecg.observe(sim, beat),
            None => Ok(()),
        }
    }

    fn beat(&mut self, beat: &Beat) -> Result<(), BatchError> {
        self.beats.row(|w| csv::beat_row(w, beat))?;
        self.rr_s.push(beat.rr_interval_s);
        self.systolic_mmhg.push(beat.systolic_mmhg);
        self.diastolic_mmhg.push(beat.diastolic_mmhg);
        Ok(())
    }

    fn sample(&mut self, sample: &Sample) -> Result<(), BatchError> {
        match &mut self.samples {
            Some(samples) => samples.row(|w| csv::sample_row(w, sample)),
            None => Ok(()),
        }
    }

    fn progress(&mut self, t_s: f64) -> Result<ControlFlow<()>, BatchError> {
        self.bar.set_position(t_s.round() as u64);
        if t_s - self.flushed_at_s >= FLUSH_EVERY_S {
            self.flush()?;
            self.flushed_at_s = t_s;
        }
        Ok(match interrupt::received() {
            Some(_) => ControlFlow::Break(()),
            None => ControlFlow::Continue(()),
        })
    }
}

fn print_summary(
    args: &SimulateArgs,
    config: &Config,
    sink: &StreamingSink,
    t_s: f64,
    wall_s: f64,
) {
    let p = &config.model;
    println!(
        "simulated {:.0} s (preset {}, seed {}, θ_cNa {} s ± {}, θ_vNa {} s ± {}, {}, respiration {}) in {:.2} s wall ({:.0}× real time)",
        t_s,
        config.preset,
        config.seed,
        p.theta_cna_s,
        p.xi_cna_s,
        p.theta_vna_s,
        p.xi_vna_s,
        p.noise_mode,
        if p.respiration { "on" } else { "off" },
        wall_s,
        t_s / wall_s.max(1e-9)
    );
    match (
        sink.rr_s.summary(),
        sink.systolic_mmhg.summary(),
        sink.diastolic_mmhg.summary(),
    ) {
        (Some(s), Some(sys), Some(dia)) => println!(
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
        ),
        _ => println!("no beats after the transient"),
    }
    println!("wrote {}", args.beats.display());
    if let (Some(path), Some(samples)) = (&args.samples, &sink.samples) {
        println!("wrote {} ({} samples)", path.display(), samples.rows());
    }
}

fn print_ecg(report: &EcgReport) {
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
    if let Some(edf) = &report.edf {
        println!("wrote EDF+ file {}", edf_summary(edf));
    }
}

/// What an EDF+ file holds, for the line that names it.
pub fn edf_summary(edf: &sh_cardio::edf::WrittenEdf) -> String {
    let mut text = format!(
        "{} ({} data records of {} s, {} beat annotations",
        edf.path.display(),
        edf.records,
        edf.record_duration_s,
        edf.annotations
    );
    if edf.left_out_s > 0.0 || edf.annotations_left_out > 0 {
        text += &format!(
            "; left out: the last {:.3} s, less than a record, with {} beat annotations",
            edf.left_out_s, edf.annotations_left_out
        );
    }
    text + ")"
}
