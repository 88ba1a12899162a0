//! `sh_cardio bench`: prints the speed figures the README reports.

use sh_cardio::batch::bench;

use std::time::Duration;

use sh_cardio::ros::realtime::{measure_wakeups, WaitPolicy};
use sh_cardio::ros::stats::cpu_seconds;

use super::limits;
use super::model_args::progress_bar;

/// Arguments of `sh_cardio bench`.
#[derive(Debug, clap::Args)]
pub struct BenchArgs {
    #[arg(long, value_name = "S", default_value_t = 2000.0, value_parser = limits::BENCH_DURATION_S,
        help = limits::BENCH_DURATION_S.help("Simulated time per single-instance case, s."))]
    duration_s: f64,
    #[arg(long, value_name = "S", default_value_t = 0.01, value_parser = limits::THETA_SWEEP_STEP_S,
        help = limits::THETA_SWEEP_STEP_S.help(&format!(
            "θ_cNa increment of the full sweep (0 to 4 s, 1000 s per value): at most {:e} simulated s.",
            sh_cardio::batch::sweep::MAX_SIMULATED_S)))]
    sweep_step_s: f64,
    /// Skip the full sweep (about a minute on 2 cores).
    #[arg(long)]
    skip_sweep: bool,
    #[arg(long, value_name = "N", value_parser = limits::THREADS,
        help = limits::THREADS.help("Sweep worker threads (default: all cores)."))]
    threads: Option<usize>,
    /// Skip the single-instance model cases.
    #[arg(long)]
    skip_model: bool,
    /// Skip the ECG synthesiser's cost against the model's.
    #[arg(long)]
    skip_ecg: bool,
    #[arg(long, value_name = "S", default_value_t = 0.0, value_parser = limits::WAKEUP_S,
        help = limits::WAKEUP_S.help("Also measure, for this many wall seconds, how late this machine wakes a thread that waits the way the node's simulation thread does: the floor under the node's jitter (0: not measured)."))]
    wakeup_s: f64,
    #[arg(long, value_name = "HZ", default_value_t = 100.0, value_parser = limits::WAKEUP_RATE_HZ,
        help = limits::WAKEUP_RATE_HZ.help("Tick rate of the wake-up measurement, Hz (the node's publish_rate_hz)."))]
    wakeup_rate_hz: f64,
    #[arg(long, value_name = "US", default_value_t = 0, value_parser = limits::SPIN_WAIT_US,
        help = limits::SPIN_WAIT_US.help("Busy-wait before each deadline in the wake-up measurement, µs (the node's spin_wait_us)."))]
    spin_wait_us: u32,
}

pub fn run(args: BenchArgs) -> anyhow::Result<()> {
    // The sweep's size is checked before the model cases run, not after minutes of them
    // (and with --skip-sweep too: a bad number is refused wherever it stands).
    bench::full_sweep_spec(args.sweep_step_s)
        .check()
        .map_err(|e| limits::blame_sweep(e, "--sweep-step-s", None))?;
    if !args.skip_model {
        run_model_cases(&args)?;
    }
    if !args.skip_ecg {
        run_ecg_cases(&args)?;
    }
    if !args.skip_sweep {
        run_sweep(&args)?;
    }
    if args.wakeup_s > 0.0 {
        let policy = WaitPolicy {
            spin: Duration::from_micros(u64::from(args.spin_wait_us)),
        };
        let cpu_before = cpu_seconds();
        let fig = measure_wakeups(
            args.wakeup_rate_hz,
            Duration::from_secs_f64(args.wakeup_s),
            policy,
        );
        let cpu = cpu_before.zip(cpu_seconds()).map(|(a, b)| b - a);
        println!(
            "wake-up lateness of a bare timed wait at {} Hz, spin {} µs, {} waits: p50 {} µs, p90 {} µs, p99 {} µs, max {} µs; CPU {}",
            args.wakeup_rate_hz,
            args.spin_wait_us,
            fig.samples,
            fig.p50_us,
            fig.p90_us,
            fig.p99_us,
            fig.max_us,
            cpu.map(|c| format!("{:.2} % of one core", 100.0 * c / args.wakeup_s))
                .unwrap_or_else(|| "unknown".into())
        );
    }
    Ok(())
}

fn run_model_cases(args: &BenchArgs) -> anyhow::Result<()> {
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
    Ok(())
}

fn run_ecg_cases(args: &BenchArgs) -> anyhow::Result<()> {
    use sh_cardio::ecg::EcgConfig;
    use sh_cardio::model::Params;
    println!(
        "ECG synthesiser at 500 Hz against the model's step, {:.0} simulated s per case:",
        args.duration_s
    );
    let params = Params {
        respiration: true,
        ..Params::default()
    };
    let noisy = EcgConfig {
        noise_mv: 0.05,
        wander_mv: 0.05,
        mains_mv: 0.02,
        ..EcgConfig::default()
    };
    // taken every step, every 10 steps (`simulate`) and every 50 (the node's 25-sample
    // blocks: `ecg_block_s` 0.05)
    for (label, config) in [
        ("noise off, respiration on", EcgConfig::default()),
        ("white + wander + mains, respiration on", noisy),
    ] {
        for steps_per_call in [1, 10, 50] {
            let fig = bench::measure_ecg(label, &params, config, args.duration_s, steps_per_call)?;
            println!(
                "  {:<40} every {:>2} steps {:>6.2} % of the model's CPU  (ECG {:.3} s, model \
                 {:.3} s CPU, {:.1} ns a sample, {} samples)",
                fig.label,
                fig.steps_per_call,
                fig.percent_of_model(),
                fig.ecg_cpu_s,
                fig.model_cpu_s,
                1e9 * fig.ecg_cpu_s / fig.samples as f64,
                fig.samples
            );
        }
    }
    Ok(())
}

fn run_sweep(args: &BenchArgs) -> anyhow::Result<()> {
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
    Ok(())
}
