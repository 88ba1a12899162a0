//! `sh_cardio bench`: prints the speed figures the README and the issue report.

use sh_cardio::batch::bench;

use super::model_args::progress_bar;

/// Arguments of `sh_cardio bench`.
#[derive(Debug, clap::Args)]
pub struct BenchArgs {
    /// Simulated time per single-instance case, s.
    #[arg(long, value_name = "S", default_value_t = 2000.0)]
    duration_s: f64,
    /// θ_cNa increment of the full sweep (0 to 4 s, 1000 s per value).
    #[arg(long, value_name = "S", default_value_t = 0.01)]
    sweep_step_s: f64,
    /// Skip the full sweep (about a minute on 2 cores).
    #[arg(long)]
    skip_sweep: bool,
    /// Sweep worker threads (default: all cores).
    #[arg(long, value_name = "N")]
    threads: Option<usize>,
}

pub fn run(args: BenchArgs) -> anyhow::Result<()> {
    println!(
        "single model instance, one thread, {:.0} simulated s per case:",
        args.duration_s
    );
    for (label, params) in bench::instance_cases() {
        let fig = bench::measure_instance(&label, &params, 1, args.duration_s)?;
        println!(
            "  {:<36} {:>8.0} simulated s per CPU s  ({:.3} s CPU, {:.3} s wall, {} beats)",
            fig.label,
            fig.speed(),
            fig.cpu_s,
            fig.wall_s,
            fig.beats
        );
    }
    if !args.skip_sweep {
        let spec = bench::full_sweep_spec(args.sweep_step_s);
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(args.threads.unwrap_or(0))
            .build()?;
        let n = spec.values()?.len();
        let bar = progress_bar(n as u64, "values");
        let (wall_s, simulated_s) =
            pool.install(|| bench::measure_sweep(&spec, &|done, _| bar.set_position(done as u64)))?;
        bar.finish_and_clear();
        println!(
            "full θ_cNa sweep 0..4 s step {} s ({} values × 1000 s, 500 s transient) on {} threads: {:.1} s wall ({:.0} simulated s per wall s)",
            args.sweep_step_s,
            n,
            pool.current_num_threads(),
            wall_s,
            simulated_s / wall_s
        );
    }
    Ok(())
}
