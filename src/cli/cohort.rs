//! `sh_cardio cohort`: a ward of simulated patients in one process and one DDS participant
//! (docs/WARD.md).

use std::path::PathBuf;

use anyhow::Context as _;
use serde_yaml::Value;
use sh_cardio::cohort::{self, CohortFile, CohortInputs, PatientRange};
use sh_cardio::config::{labelled_sets, Origin, Override};
use sh_cardio::ports::MessageSink;
use sh_cardio::ros::ward::{run_ward, WardSetup};

use super::limits::{self, IntRange};

/// How long a ward listens to the graph before it starts, s.
const GRAPH_WAIT_S: limits::FloatRange = limits::FloatRange::closed(0.0, 600.0, "s");

/// Simulation threads a ward may ask for: more than the cores only adds switching.
const THREADS: IntRange<usize> = IntRange::new(1, 64, "");

/// Arguments of `sh_cardio cohort`. The base configuration (file, preset, `--set`) applies to
/// every patient; the cohort file varies them.
#[derive(Debug, clap::Args)]
pub struct CohortArgs {
    /// Patients to host: a count N (patients 0..N) or an index range A..B (a part of a cohort
    /// split over processes or hosts). Default: the cohort file's `patients`, else 10.
    /// Allowed: [1, 500] patients per process, indices below 1000000.
    #[arg(long, value_name = "N|A..B")]
    patients: Option<String>,
    /// The cohort file: each model parameter fixed or drawn from a distribution, per-patient
    /// overrides (see config/ward.yaml).
    #[arg(long = "cohort", value_name = "FILE")]
    cohort_file: Option<PathBuf>,
    #[arg(long, value_name = "N", value_parser = limits::SEED,
        help = limits::SEED.help("Cohort seed (over the file's `seed`): patient i's model seed and draws derive from it and i alone."))]
    cohort_seed: Option<u64>,
    /// Namespace prefix (over the file's): patient 7 is /<prefix>007. Default `patient_`.
    #[arg(long, value_name = "PREFIX")]
    prefix: Option<String>,
    #[arg(long, value_name = "K", value_parser = THREADS,
        help = THREADS.help("Simulation threads stepping all patients. Default: the number of cores."))]
    threads: Option<usize>,
    /// Base configuration file (default: the built-in copy of config/default.yaml).
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,
    /// Base parameter preset: printed, original-cvna, figure-fit.
    #[arg(long, value_name = "P")]
    preset: Option<String>,
    /// Override one base configuration value for every patient (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    sets: Vec<String>,
    // Checked with the configuration (as `node.time_scale` from any layer is), naming this
    // flag: exit status 1.
    #[arg(long, value_name = "X", allow_negative_numbers = true,
        help = limits::TIME_SCALE.help("Simulated seconds per wall second, one for the whole cohort."))]
    time_scale: Option<f64>,
    #[arg(long, value_name = "S", value_parser = limits::WALL_DURATION_S,
        help = limits::WALL_DURATION_S.help("Stop by itself after this many wall seconds."))]
    duration_s: Option<f64>,
    /// Record every patient's topics to this one MCAP file from the start.
    #[arg(long, value_name = "FILE")]
    record: Option<PathBuf>,
    #[arg(long, value_name = "PORT", value_parser = limits::FOXGLOVE_PORT,
        help = limits::FOXGLOVE_PORT.help("Serve every patient's topics over the Foxglove WebSocket protocol on this port, on 127.0.0.1 (sets node.foxglove_port; 0 = off, the default; see docs/LIVEVIEW.md)."))]
    foxglove_port: Option<u16>,
    /// Write the run's figures as JSON to this file at shutdown.
    #[arg(long, value_name = "FILE")]
    report: Option<PathBuf>,
    #[arg(long, value_name = "S", value_parser = GRAPH_WAIT_S,
        help = GRAPH_WAIT_S.help("Listen to the ROS graph this long before starting: a process already serving one of these patients (an overlapping --patients range) makes the ward refuse. 0: no check. Default 2 s."))]
    graph_wait_s: Option<f64>,
    /// Print the planned patients (namespace, seed, drawn values) and exit without starting.
    #[arg(long)]
    dry_run: bool,
}

fn inputs(args: &CohortArgs, file: Option<CohortFile>) -> anyhow::Result<CohortInputs> {
    let mut overrides = labelled_sets(&args.sets)?;
    if let Some(scale) = args.time_scale {
        overrides.push(Override {
            origin: Origin::Flag("time-scale"),
            key: "node.time_scale".into(),
            value: Value::from(scale),
        });
    }
    if let Some(port) = args.foxglove_port {
        overrides.push(Override {
            origin: Origin::Flag("foxglove-port"),
            key: "node.foxglove_port".into(),
            value: Value::from(port),
        });
    }
    if let Some(path) = &args.record {
        overrides.push(Override {
            origin: Origin::Flag("record"),
            key: "record.path".into(),
            value: Value::from(path.display().to_string()),
        });
    }
    Ok(CohortInputs {
        config: args.config.clone(),
        preset: args.preset.clone(),
        overrides,
        file,
        seed: args.cohort_seed,
        prefix: args.prefix.clone(),
    })
}

fn print_plan(plan: &cohort::CohortPlan) {
    println!("cohort seed {}, prefix {}", plan.seed, plan.prefix);
    for patient in &plan.patients {
        let values: Vec<String> = patient
            .values
            .iter()
            .map(|v| {
                let text = serde_yaml::to_string(&v.value).unwrap_or_default();
                format!("{} = {} ({})", v.name, text.trim(), v.source)
            })
            .collect();
        println!(
            "{} (patient {}): seed {}{}{}",
            patient.namespace,
            patient.index,
            patient.config.seed,
            if values.is_empty() { "" } else { "; " },
            values.join(", ")
        );
    }
}

pub fn run(args: CohortArgs) -> anyhow::Result<()> {
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("sh_cardio=info"))
        .init();
    let file = args
        .cohort_file
        .as_deref()
        .map(CohortFile::read)
        .transpose()?;
    let range = match (&args.patients, file.as_ref().and_then(|f| f.patients)) {
        (Some(text), _) => PatientRange::parse(text)?,
        (None, Some(n)) => PatientRange::new(0, n)?,
        (None, None) => PatientRange::new(0, 10)?,
    };
    let threads = args.threads.unwrap_or_else(|| {
        std::thread::available_parallelism()
            .map_or(1, |n| n.get())
            .min(64)
    });
    let plan = cohort::plan(&inputs(&args, file.clone())?, &range)?;
    if args.dry_run {
        print_plan(&plan);
        return Ok(());
    }
    let first = &plan.patients[0].config;
    first.record.check()?;
    if let Some(path) = &first.record.path {
        sh_cardio::record::output::check_free(path, first.record.overwrite)
            .context("--record / record.path")?;
    }
    let mut metadata = sh_cardio::config::run_metadata(first);
    metadata.extend(sh_cardio::cohort::metadata(&plan, file.as_ref()));
    let sink: Box<dyn MessageSink> = Box::new(sh_cardio::record::sink::McapSink::new(
        first.record.clone(),
        metadata,
    ));
    // One scheduler for the whole ward (the base configuration's), as for one node.
    super::node::apply_realtime_priority(first.node.realtime_priority);
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .context("cannot start the tokio runtime")?;
    let setup = WardSetup {
        plan,
        threads,
        sink: Some(sink),
        cohort_file: args
            .cohort_file
            .as_ref()
            .map(|p| p.display().to_string())
            .unwrap_or_default(),
        honour_environment: true,
        graph_wait_s: args.graph_wait_s.unwrap_or(2.0),
    };
    let report = runtime.block_on(run_ward(
        setup,
        super::node::shutdown_signal(&runtime, args.duration_s),
    ))?;
    eprintln!("sh_cardio cohort: {}", report.summary());
    if let Some(path) = args.report {
        let json = serde_json::to_string_pretty(&report)?;
        std::fs::write(&path, json + "\n")
            .with_context(|| format!("cannot write the report to {}", path.display()))?;
    }
    runtime.shutdown_timeout(std::time::Duration::from_secs(2));
    Ok(())
}
