//! `sh_cardio sweep`: a bifurcation diagram — RR intervals against one swept parameter.

use std::path::PathBuf;

use sh_cardio::batch::{csv, sweep};
use sh_cardio::plot::{scatter_png, Scatter};

use super::limits;
use super::model_args::{progress_bar, ModelArgs, ModelFlags, RunLength};

/// Arguments of `sh_cardio sweep`.
#[derive(Debug, clap::Args)]
pub struct SweepArgs {
    /// Model parameter to sweep, as named in config/default.yaml (e.g. theta_cna_s).
    #[arg(long, value_name = "NAME")]
    param: String,
    #[arg(long, value_name = "A", allow_negative_numbers = true, value_parser = limits::SWEEP_END,
        help = limits::SWEEP_END.help("First value."))]
    from: f64,
    #[arg(long, value_name = "B", allow_negative_numbers = true, value_parser = limits::SWEEP_END,
        help = limits::SWEEP_END.help("Last value."))]
    to: f64,
    #[arg(long, value_name = "D", allow_negative_numbers = true, value_parser = limits::SWEEP_STEP,
        help = limits::SWEEP_STEP.help(&format!(
            "Increment; at most {} values in all, and at most {:e} simulated s (values × --duration-s).",
            sweep::MAX_VALUES, sweep::MAX_SIMULATED_S)))]
    step: f64,
    #[command(flatten)]
    model: ModelArgs,
    #[command(flatten)]
    flags: ModelFlags,
    #[command(flatten)]
    length: RunLength,
    /// Which RR intervals to keep: all (every interval after the transient) or extrema (local
    /// maxima and minima of the RR series; the mean for a regular one).
    #[arg(long, value_enum, default_value_t = sweep::Points::All)]
    points: sweep::Points,
    #[arg(long, value_name = "N", value_parser = limits::THREADS,
        help = limits::THREADS.help("Worker threads (default: all cores)."))]
    threads: Option<usize>,
    /// CSV output with param_value,rr_interval_s rows.
    #[arg(long, value_name = "FILE")]
    out: PathBuf,
    /// PNG scatter plot of the diagram.
    #[arg(long, value_name = "FILE")]
    plot: Option<PathBuf>,
}

pub fn run(args: SweepArgs) -> anyhow::Result<()> {
    let config = args.model.load(&args.flags.overrides()?)?;
    let spec = sweep::SweepSpec {
        base: config.model.clone(),
        seed: config.seed,
        param: args.param.clone(),
        from: args.from,
        to: args.to,
        step: args.step,
        duration_s: args.length.duration_s,
        transient_s: args.length.transient_s,
        points: args.points,
    };
    spec.check()
        .map_err(|e| limits::blame_sweep(e, "--step", Some("--duration-s")))?;
    let values = spec.values()?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(args.threads.unwrap_or(0))
        .build()?;
    let bar = progress_bar(values.len() as u64, "values");
    let started = std::time::Instant::now();
    let points = pool.install(|| sweep::sweep(&spec, &|done, _| bar.set_position(done as u64)))?;
    bar.finish_and_clear();
    let wall_s = started.elapsed().as_secs_f64();

    let rows: Vec<(f64, f64)> = points
        .iter()
        .flat_map(|p| p.rr_s.iter().map(move |&rr| (p.value, rr)))
        .collect();
    csv::write_sweep(&args.out, &rows)?;
    let failures: Vec<_> = points.iter().filter(|p| p.failure.is_some()).collect();
    if failures.len() == points.len() {
        anyhow::bail!(
            "no value of the sweep ran: {} = {}: {}",
            args.param,
            failures[0].value,
            failures[0].failure.as_deref().unwrap_or("")
        );
    }
    println!(
        "swept {} = {} ..= {} in steps of {} ({} values × {:.0} s, preset {}) in {:.1} s wall on {} threads",
        args.param,
        args.from,
        args.to,
        args.step,
        values.len(),
        args.length.duration_s,
        config.preset,
        wall_s,
        pool.current_num_threads()
    );
    println!(
        "{} points ({:?} RR intervals after the {:.0} s transient) → {}",
        rows.len(),
        args.points,
        args.length.transient_s,
        args.out.display()
    );
    for p in &failures {
        println!(
            "  {} = {}: no data: {}",
            args.param,
            p.value,
            p.failure.as_deref().unwrap_or("")
        );
    }
    if let Some(path) = &args.plot {
        let title = format!(
            "RR intervals vs {} ({}, θ_vNa = {} s, {:?} after {:.0} s)",
            axis_label(&args.param),
            config.preset,
            config.model.theta_vna_s,
            args.points,
            args.length.transient_s
        );
        scatter_png(
            path,
            &Scatter {
                title: &title,
                x_label: &axis_label(&args.param),
                y_label: "RR interval T (s)",
                points: &rows,
            },
        )?;
        println!("plot → {}", path.display());
    }
    Ok(())
}

/// An axis label for a parameter name: `theta_cna_s` → `θ_cNa (s)`, `k_vna` → `k_vna`.
pub fn axis_label(param: &str) -> String {
    let symbols = [
        ("theta_cna_s", "θ_cNa (s)"),
        ("theta_vna_s", "θ_vNa (s)"),
        ("theta_p_s", "θ_p (s)"),
        ("xi_cna_s", "ξ̂_cNa (s)"),
        ("xi_vna_s", "ξ̂_vNa (s)"),
    ];
    if let Some((_, label)) = symbols.iter().find(|(name, _)| *name == param) {
        return (*label).to_owned();
    }
    for (suffix, unit) in [("_s", "s"), ("_mmhg", "mmHg"), ("_hz", "Hz")] {
        if let Some(stem) = param.strip_suffix(suffix) {
            return format!("{stem} ({unit})");
        }
    }
    param.to_owned()
}
