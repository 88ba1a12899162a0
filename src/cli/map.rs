//! `sh_cardio map`: a regime map over two or three model parameters, whole or one shard of it;
//! `sh_cardio map merge DIR`: the shards of a map into one Parquet file and its figures.

use std::path::{Path, PathBuf};

use sh_cardio::batch::map::{
    figures, merge, run, table, Axis, Grid, MapError, MapSpec, Shard, ShardSource,
};

use sh_cardio::batch::map::spec::{MAX_DURATION_S, MAX_SEEDS_PER_POINT, MIN_DURATION_S};

use super::limits::{self, FloatRange, IntRange};
use super::model_args::{progress_bar, ModelArgs, ModelFlags};

/// Most worker threads `--threads` accepts.
const MAX_THREADS: usize = 1024;
/// Runs per point.
const MAP_SEEDS: IntRange<u32> = IntRange::new(1, MAX_SEEDS_PER_POINT as u64, "");
/// Simulated time of each run, s.
const MAP_DURATION_S: FloatRange = FloatRange::closed(MIN_DURATION_S, MAX_DURATION_S, "s");
/// Discarded start of each run, s.
const MAP_TRANSIENT_S: FloatRange = FloatRange::closed(0.0, MAX_DURATION_S, "s");

/// Arguments of `sh_cardio map`.
#[derive(Debug, clap::Args)]
#[command(subcommand_negates_reqs = true, args_conflicts_with_subcommands = true)]
pub struct MapArgs {
    #[command(subcommand)]
    merge: Option<MapCommand>,
    /// First axis (fastest in the point numbering): NAME=FROM:TO:STEP (both ends included) or
    /// NAME=V1,V2,... (increasing), NAME a model parameter of config/default.yaml; A+B=...
    /// sets several to each value. At most 10000 values per axis, 1000000 points in all, and
    /// 10000000 runs (points × seeds).
    #[arg(long, value_name = "SPEC", required = true, allow_hyphen_values = true)]
    x: Option<String>,
    /// Second axis, as --x.
    #[arg(long, value_name = "SPEC", required = true, allow_hyphen_values = true)]
    y: Option<String>,
    /// Optional third axis, as --x (one set of figures per value), e.g. xi_cna_s+xi_vna_s=0,1.
    #[arg(long, value_name = "SPEC", allow_hyphen_values = true)]
    z: Option<String>,
    #[arg(long, value_name = "K", default_value_t = 1, value_parser = MAP_SEEDS,
        help = MAP_SEEDS.help("Runs per point, each with its own seed derived from --seed and the run's number; the row pools their beats and gives the spread across seeds."))]
    seeds: u32,
    #[command(flatten)]
    model: ModelArgs,
    #[command(flatten)]
    flags: ModelFlags,
    #[arg(long, value_name = "S", default_value_t = 1000.0, value_parser = MAP_DURATION_S,
        help = MAP_DURATION_S.help("Simulated time of each run, s, transient included (as `sweep`)."))]
    duration_s: f64,
    #[arg(long, value_name = "S", default_value_t = 500.0, value_parser = MAP_TRANSIENT_S,
        help = MAP_TRANSIENT_S.help("Discarded start of each run, s (as `sweep`; also below --duration-s)."))]
    transient_s: f64,
    /// Compute only shard K of N: the points whose number is ≡ K (mod N), 0 ≤ K < N ≤ 1000000.
    /// Default: from SLURM_ARRAY_TASK_ID/SLURM_ARRAY_TASK_COUNT, or JOB_COMPLETION_INDEX with
    /// SH_CARDIO_SHARD_COUNT (Kubernetes), else the whole map (0/1).
    #[arg(long, value_name = "K/N")]
    shard: Option<String>,
    #[arg(long, value_name = "N", value_parser = limits::THREADS,
        help = limits::THREADS.help("Worker threads (default: all cores)."))]
    threads: Option<usize>,
    /// Directory of the shard files (shard-K-of-N.parquet); the whole map (0/1) is also merged
    /// there into map.parquet with its figures.
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
}

#[derive(Debug, clap::Subcommand)]
enum MapCommand {
    /// Check that the shards in DIR belong to one map, list the missing ones, and write
    /// DIR/map.parquet and the figures (regime*.png, rr_spread*.png).
    Merge(MergeArgs),
}

/// Arguments of `sh_cardio map merge`.
#[derive(Debug, clap::Args)]
struct MergeArgs {
    /// Directory holding the shard files.
    dir: PathBuf,
}

pub fn run(args: MapArgs) -> anyhow::Result<()> {
    if let Some(MapCommand::Merge(m)) = &args.merge {
        return merge_and_report(&m.dir);
    }
    let out = args
        .out
        .clone()
        .ok_or_else(|| anyhow::anyhow!("--out DIR is required"))?;
    let spec = map_spec(&args)?;
    let (shard, source) = Shard::select(args.shard.as_deref(), |name| std::env::var(name).ok())?;
    let threads = args.threads.unwrap_or(0);
    if threads > MAX_THREADS || args.threads == Some(0) {
        return Err(MapError::BadSetting {
            name: "threads",
            value: threads as f64,
            min: 1.0,
            max: MAX_THREADS as f64,
        }
        .into());
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()?;
    let points = shard.len(spec.grid.len());
    println!(
        "map of {} points × {} seed(s) ({}), shard {shard} ({}): {points} points → {}",
        spec.grid.len(),
        spec.seeds_per_point,
        spec.grid
            .axes
            .iter()
            .map(|a| format!("{} × {}", a.name(), a.len()))
            .collect::<Vec<_>>()
            .join(", "),
        source_text(source),
        out.display()
    );
    let bar = progress_bar(points, "points");
    let started = std::time::Instant::now();
    let outcome =
        pool.install(|| run::run_shard(&spec, shard, &out, &|done, _| bar.set_position(done)));
    bar.finish_and_clear();
    match outcome? {
        run::ShardOutcome::Written { path, points } => println!(
            "shard {shard}: {points} points in {:.1} s wall on {} threads → {}",
            started.elapsed().as_secs_f64(),
            pool.current_num_threads(),
            path.display()
        ),
        run::ShardOutcome::AlreadyComplete { path, points } => {
            println!(
                "shard {shard}: {} already holds its {points} points: skipped",
                path.display()
            )
        }
    }
    if shard.count == 1 {
        merge_and_report(&out)?;
    }
    Ok(())
}

/// The map the arguments describe, checked before anything runs.
fn map_spec(args: &MapArgs) -> anyhow::Result<MapSpec> {
    let config = args.model.load(&args.flags.overrides()?)?;
    let specs = [args.x.as_deref(), args.y.as_deref(), args.z.as_deref()];
    let axes = specs
        .into_iter()
        .flatten()
        .map(Axis::parse)
        .collect::<Result<Vec<_>, _>>()?;
    let grid = Grid::new(axes, &config.model, args.seeds)?;
    Ok(MapSpec::new(
        grid,
        config.model.clone(),
        config.preset.to_string(),
        config.seed,
        args.seeds,
        (args.duration_s, args.transient_s),
    )?)
}

fn source_text(source: ShardSource) -> &'static str {
    match source {
        ShardSource::Flag => "--shard",
        ShardSource::Slurm => "from SLURM_ARRAY_TASK_ID",
        ShardSource::Kubernetes => "from JOB_COMPLETION_INDEX",
        ShardSource::Whole => "the whole map",
    }
}

/// Merges the shards in `dir` into `dir/map.parquet` and the figures, and says what it wrote.
fn merge_and_report(dir: &Path) -> anyhow::Result<()> {
    let map = merge::merge(dir)?;
    let path = dir.join("map.parquet");
    table::write(&path, &map.spec, None, &map.rows)?;
    let written = figures::write_figures(&map, dir)?;
    let mut counts: Vec<(String, usize)> = Vec::new();
    for row in &map.rows {
        match counts.iter_mut().find(|(r, _)| *r == row.regime) {
            Some((_, n)) => *n += 1,
            None => counts.push((row.regime.clone(), 1)),
        }
    }
    counts.sort();
    println!("merged {} points → {}", map.rows.len(), path.display());
    println!(
        "regimes: {}",
        counts
            .iter()
            .map(|(r, n)| format!("{r} {n}"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    for p in written {
        println!("figure → {}", p.display());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use sh_cardio::batch::map::{grid, shard, spec};

    #[test]
    fn the_help_states_the_limits_the_library_enforces() {
        // the numbers in the --help texts above
        assert_eq!(grid::MAX_AXIS_VALUES, 10_000);
        assert_eq!(grid::MAX_POINTS, 1_000_000);
        assert_eq!(grid::MAX_RUNS, 10_000_000);
        assert_eq!(spec::MAX_SEEDS_PER_POINT, 1_000);
        assert_eq!(spec::MAX_DURATION_S, 100_000.0);
        assert_eq!(spec::MIN_DURATION_S, 0.001);
        assert_eq!(shard::MAX_SHARDS, 1_000_000);
        assert_eq!(super::MAX_THREADS, 1024);
    }
}
