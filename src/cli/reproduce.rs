//! `sh_cardio reproduce`: every figure of the paper the model can produce, for each preset, and
//! `DIR/REPRODUCTION.md` with the paper's claims and whether they hold.

use std::path::PathBuf;

use sh_cardio::batch::reproduce::{reproduce, ReproduceSpec};
use sh_cardio::batch::sweep;
use sh_cardio::model::Preset;

use super::limits;
use super::model_args::spinner;

/// Arguments of `sh_cardio reproduce`.
#[derive(Debug, clap::Args)]
pub struct ReproduceArgs {
    /// Output folder (created); one subfolder per preset, REPRODUCTION.md at the top.
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// Presets to run (repeatable; default: all three).
    #[arg(long = "preset", value_name = "P")]
    presets: Vec<String>,
    /// Real RR files for the healthy-subject figure (one value per line, first line an offset;
    /// e.g. data/nsr2db/*.txt). Repeatable.
    #[arg(long, value_name = "FILE")]
    real_rr: Vec<PathBuf>,
    #[arg(long, value_name = "S", default_value_t = 0.02, value_parser = limits::THETA_SWEEP_STEP_S,
        help = limits::THETA_SWEEP_STEP_S.help(&format!(
            "θ_cNa increment of the bifurcation diagrams (0 to 4 s), s; each diagram at most {} values and {:e} simulated s (values × --duration-s).",
            sweep::MAX_VALUES, sweep::MAX_SIMULATED_S)))]
    sweep_step_s: f64,
    #[arg(long, value_name = "S", default_value_t = 1000.0, value_parser = limits::REPRODUCE_DURATION_S,
        help = limits::REPRODUCE_DURATION_S.help("Simulated time of each bifurcation and time-series run, s."))]
    duration_s: f64,
    #[arg(long, value_name = "S", default_value_t = 500.0, value_parser = limits::REPRODUCE_TRANSIENT_S,
        help = limits::REPRODUCE_TRANSIENT_S.help("Discarded start of every run, s."))]
    transient_s: f64,
    #[arg(long, value_name = "S", default_value_t = 5000.0, value_parser = limits::REPRODUCE_DURATION_S,
        help = limits::REPRODUCE_DURATION_S.help("Simulated time of each histogram run, s."))]
    histogram_duration_s: f64,
    #[arg(long, value_name = "N", default_value_t = 1, value_parser = limits::SEED,
        help = limits::SEED.help("Delay-noise seed."))]
    seed: u64,
}

pub fn run(args: ReproduceArgs) -> anyhow::Result<()> {
    let presets = if args.presets.is_empty() {
        Preset::ALL.to_vec()
    } else {
        args.presets
            .iter()
            .map(|p| p.parse())
            .collect::<Result<Vec<Preset>, _>>()?
    };
    let spec = ReproduceSpec {
        out_dir: args.out.clone(),
        presets,
        sweep_step_s: args.sweep_step_s,
        duration_s: args.duration_s,
        transient_s: args.transient_s,
        histogram_duration_s: args.histogram_duration_s,
        seed: args.seed,
        real_rr: args.real_rr.clone(),
    };
    spec.check()
        .map_err(|e| limits::blame_sweep(e, "--sweep-step-s", Some("--duration-s")))?;
    let started = std::time::Instant::now();
    let bar = spinner();
    let rows = reproduce(&spec, &|what| {
        bar.println(format!(
            "[{:6.1} s] {what}",
            started.elapsed().as_secs_f64()
        ));
        bar.set_message(what.to_owned());
    });
    bar.finish_and_clear();
    let rows = rows?;
    for (i, preset) in spec.presets.iter().enumerate() {
        let held = rows.iter().filter(|r| r.verdicts[i].holds).count();
        println!("{preset}: {held} of {} claims hold", rows.len());
    }
    println!(
        "report → {} ({:.0} s)",
        args.out.join("REPRODUCTION.md").display(),
        started.elapsed().as_secs_f64()
    );
    Ok(())
}
