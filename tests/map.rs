//! `sh_cardio map` end to end: its column along θ_vNa = 1.65 s equals `sweep`'s rows bit for
//! bit (same seeds), shards merge into the whole map bit for bit and resume, the paper's known
//! points get their regimes, and bad input is refused naming the cause with nothing
//! overwritten.

use std::collections::BTreeMap;
use std::path::Path;
use std::process::{Command, Output};

use sh_cardio::batch::map::{point, table, Axis, Grid, MapSpec, PointResult};
use sh_cardio::batch::stats::Summary;
use sh_cardio::model::Params;

fn sh_cardio(args: &[&str], env: &[(&str, &str)]) -> Output {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_sh_cardio"));
    cmd.args(args)
        .env_remove("SLURM_ARRAY_TASK_ID")
        .env_remove("JOB_COMPLETION_INDEX");
    for (k, v) in env {
        cmd.env(k, v);
    }
    cmd.output().expect("the binary runs")
}

fn ok(args: &[&str]) -> String {
    let out = sh_cardio(args, &[]);
    assert!(
        out.status.success(),
        "sh_cardio {args:?} failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// Runs a command that must be refused cleanly (status 1 or 2, no panic); returns stderr.
fn refused_with(args: &[&str], env: &[(&str, &str)]) -> String {
    let out = sh_cardio(args, env);
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(
        matches!(out.status.code(), Some(1) | Some(2)) && !stderr.contains("panicked"),
        "sh_cardio {args:?}: {} {stderr}",
        out.status
    );
    stderr
}

fn refused(args: &[&str]) -> String {
    refused_with(args, &[])
}

fn p(path: &Path) -> &str {
    path.to_str().unwrap()
}

fn rows(path: &Path) -> Vec<PointResult> {
    table::read(path).unwrap_or_else(|e| panic!("{e}")).rows
}

/// Every field, floats in shortest round-trip form: equal strings are equal bits.
fn bits(rows: &[PointResult]) -> Vec<String> {
    rows.iter().map(|r| format!("{r:?}")).collect()
}

/// `sweep.csv` rows grouped by value (in file order).
fn sweep_rr(csv: &Path) -> BTreeMap<String, Vec<f64>> {
    let mut by_value: BTreeMap<String, Vec<f64>> = BTreeMap::new();
    for line in std::fs::read_to_string(csv).unwrap().lines().skip(1) {
        let (value, rr) = line.split_once(',').unwrap();
        by_value
            .entry(value.to_owned())
            .or_default()
            .push(rr.parse().unwrap());
    }
    by_value
}

fn assert_row_is_the_sweep(row: &PointResult, rr: &[f64]) {
    let s = Summary::of(rr).unwrap();
    let row_stats = [row.rr_mean_s, row.rr_sd_s, row.rr_min_s, row.rr_max_s].map(f64::to_bits);
    assert_eq!(
        row_stats,
        [s.mean, s.sd, s.min, s.max].map(f64::to_bits),
        "{row:?}"
    );
    assert_eq!(row.beats, rr.len() as u64);
}

const SHORT: [&str; 4] = ["--duration-s", "400", "--transient-s", "100"];

#[test]
fn the_column_at_the_papers_theta_vna_equals_sweeps_rows_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    let (map_dir, csv) = (dir.path().join("m"), dir.path().join("sweep.csv"));
    let mut args = vec![
        "map",
        "--x",
        "theta_cna_s=1:3:1",
        "--y",
        "theta_vna_s=1.65,3",
        "--out",
        p(&map_dir),
    ];
    args.extend(SHORT);
    ok(&args);
    let mut sweep = vec![
        "sweep",
        "--param",
        "theta_cna_s",
        "--from",
        "1",
        "--to",
        "3",
        "--step",
        "1",
        "--out",
        p(&csv),
    ];
    sweep.extend(SHORT);
    ok(&sweep);
    let by_value = sweep_rr(&csv);
    let rows = rows(&map_dir.join("map.parquet"));
    let line: Vec<&PointResult> = rows.iter().filter(|r| r.axis_values[1] == 1.65).collect();
    assert_eq!(line.len(), 3);
    for row in line {
        // without noise the seed (the map's is derived per point, sweep's is 1) draws nothing
        assert_ne!(row.seed, 1);
        assert_row_is_the_sweep(row, &by_value[&row.axis_values[0].to_string()]);
    }

    // with delay noise: each point equals a sweep of that one value run with the point's seed
    let noisy = dir.path().join("noisy");
    let mut args = vec![
        "map",
        "--x",
        "theta_cna_s=1:3:1",
        "--y",
        "theta_vna_s=1.65",
        "--xi-cna",
        "0.5",
        "--seed",
        "9",
        "--out",
        p(&noisy),
    ];
    args.extend(SHORT);
    ok(&args);
    for row in rows_of_dir(&noisy) {
        let (value, seed) = (row.axis_values[0].to_string(), row.seed.to_string());
        let mut sweep = vec![
            "sweep",
            "--param",
            "theta_cna_s",
            "--from",
            &value,
            "--to",
            &value,
            "--step",
            "1",
            "--xi-cna",
            "0.5",
            "--seed",
            &seed,
            "--out",
            p(&csv),
        ];
        sweep.extend(SHORT);
        ok(&sweep);
        assert_row_is_the_sweep(&row, &sweep_rr(&csv)[&value]);
    }
}

fn rows_of_dir(dir: &Path) -> Vec<PointResult> {
    rows(&dir.join("map.parquet"))
}

#[test]
fn shards_in_any_order_merge_into_the_whole_map_and_complete_shards_are_skipped() {
    let dir = tempfile::tempdir().unwrap();
    let (whole, sharded) = (dir.path().join("whole"), dir.path().join("sharded"));
    let map: Vec<&str> = [
        "map",
        "--x",
        "theta_cna_s=1.5,2.5,3",
        "--y",
        "theta_vna_s=1.65,3",
        "--z",
        "xi_cna_s+xi_vna_s=0,0.5",
        "--seeds",
        "2",
        "--seed",
        "3",
    ]
    .into_iter()
    .chain(SHORT)
    .collect();
    let with = |extra: &[&str]| -> Vec<String> {
        map.iter().chain(extra).map(|s| s.to_string()).collect()
    };
    let run = |args: Vec<String>| ok(&args.iter().map(String::as_str).collect::<Vec<_>>());
    run(with(&["--out", p(&whole)]));
    for k in ["2/3", "0/3", "1/3"] {
        let out = run(with(&[
            "--out",
            p(&sharded),
            "--shard",
            k,
            "--threads",
            "1",
        ]));
        assert!(out.contains("points in"), "{out}");
    }
    let incomplete_merge_is_absent = !sharded.join("map.parquet").exists();
    assert!(
        incomplete_merge_is_absent,
        "a sharded map is merged by `map merge`"
    );
    ok(&["map", "merge", p(&sharded)]);
    let expected = bits(&rows_of_dir(&whole));
    assert_eq!(expected.len(), 12);
    assert_eq!(bits(&rows_of_dir(&sharded)), expected);
    for name in [
        "regime_xi_cna_s+xi_vna_s_0.5.png",
        "rr_spread_xi_cna_s+xi_vna_s_0.png",
    ] {
        let png = std::fs::read(sharded.join(name)).unwrap();
        assert!(png.starts_with(b"\x89PNG"), "{name}");
    }

    // resume: a complete shard is skipped; a killed writer's temporary file is cleared and the
    // shard computed again, to the same bits
    let again = run(with(&["--out", p(&sharded), "--shard", "1/3"]));
    assert!(
        again.contains("already holds its 4 points: skipped"),
        "{again}"
    );
    let shard_1 = sharded.join("shard-0001-of-0003.parquet");
    let before = std::fs::read(&shard_1).unwrap();
    std::fs::remove_file(&shard_1).unwrap();
    let partial = sharded.join(".shard-0001-of-0003.parquet.4242.0.partial");
    std::fs::write(&partial, b"PAR1 half a file").unwrap();
    run(with(&["--out", p(&sharded), "--shard", "1/3"]));
    assert!(!partial.exists());
    assert_eq!(std::fs::read(&shard_1).unwrap(), before);
}

#[test]
fn the_papers_regular_and_oscillating_points_get_their_regimes() {
    let base = Params::default();
    let axes = vec![
        Axis::parse("theta_cna_s=1.65,3").unwrap(),
        Axis::parse("theta_vna_s=1.65").unwrap(),
    ];
    let grid = Grid::new(axes, &base, 1).unwrap();
    // the paper's settings: 1000 s, the first 500 s discarded
    let spec = MapSpec::new(grid, base, "printed".into(), 1, 1, (1000.0, 500.0)).unwrap();
    let regular = point::compute(&spec, 0);
    assert_eq!(
        (regular.regime.as_str(), regular.period, regular.rr_distinct),
        ("regular", 1, 1)
    );
    assert!(regular.rr_max_s - regular.rr_min_s < 0.005);
    let oscillating = point::compute(&spec, 1);
    assert!(
        oscillating.period == 0 || oscillating.period > 1,
        "θ_cNa = 3 s, θ_vNa = 1.65 s oscillates in the paper: {oscillating:?}"
    );
    assert!(
        oscillating.rr_max_s - oscillating.rr_min_s > 0.1,
        "{oscillating:?}"
    );
}

/// `--x` value, further arguments, and what the refusal must say.
const REFUSALS: [(&str, &[&str], &str); 15] = [
    ("theta=0,1", &[], "unknown model parameter `theta`"),
    (
        "respiration=0,1",
        &[],
        "unknown model parameter `respiration`",
    ),
    (
        "theta_cna_s=0,31",
        &[],
        "theta_cna_s = 31 is out of range: allowed 0 ..= 30",
    ),
    ("theta_cna_s=", &[], "`` is not a number"),
    ("theta_cna_s=2:1:0.1", &[], "to = 1 is below from = 2"),
    ("theta_cna_s=0:4:0", &[], "step = 0 must be > 0"),
    ("theta_cna_s=0:4:1e-300", &[], "at most 10000 per axis"),
    (
        "theta_vna_s=1,2",
        &[],
        "parameter `theta_vna_s` is on two axes",
    ),
    (
        "theta_cna_s=1,2",
        &["--seeds", "0"],
        "'--seeds <K>': 0 is outside the allowed range [1, 1000]",
    ),
    (
        "theta_cna_s=1,2",
        &["--duration-s", "1e300"],
        "'--duration-s <S>': 1e300 s is outside the allowed range",
    ),
    (
        "theta_cna_s=1,2",
        &["--transient-s", "2000"],
        "leaves nothing of duration_s = 1000 s",
    ),
    (
        "theta_cna_s=1,2",
        &["--shard", "4/4"],
        "K = 4 must be below N = 4",
    ),
    (
        "theta_cna_s=1,2",
        &["--shard", "0/0"],
        "N = 0: allowed 1 ..= 1000000",
    ),
    (
        "theta_cna_s=1,2",
        &["--threads", "0"],
        "'--threads <N>': 0 is outside the allowed range [1, 1024]",
    ),
    (
        "theta_cna_s=1,2",
        &["--threads", "100000000"],
        "'--threads <N>': 100000000 is outside the allowed range [1, 1024]",
    ),
];

#[test]
fn bad_input_is_refused_naming_the_cause() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("m");
    let map = |x: &str, extra: &[&str]| -> String {
        let mut args = vec!["map", "--x", x, "--y", "theta_vna_s=1.65", "--out", p(&out)];
        args.extend(extra);
        refused(&args)
    };
    for (x, extra, cause) in REFUSALS {
        let stderr = map(x, extra);
        assert!(stderr.contains(cause), "--x {x} {extra:?}: {stderr}");
    }
    let stderr = refused(&[
        "map",
        "--x",
        "theta_cna_s=0:9.999:0.001",
        "--y",
        "theta_vna_s=0:0.2:0.001",
        "--out",
        p(&out),
    ]);
    assert!(
        stderr.contains("the grid has 2010000 points: at most 1000000"),
        "{stderr}"
    );
    let slurm = [
        ("SLURM_ARRAY_TASK_ID", "4"),
        ("SLURM_ARRAY_TASK_COUNT", "4"),
    ];
    let stderr = refused_with(
        &[
            "map",
            "--x",
            "theta_cna_s=1",
            "--y",
            "theta_vna_s=1",
            "--out",
            p(&out),
        ],
        &slurm,
    );
    assert!(stderr.contains("K = 4 must be below N = 4"), "{stderr}");
    assert!(!out.exists(), "nothing was written");
}

/// `map` over θ_cNa = 1, 2 at θ_vNa = 1.65 s, one shard of it, runs of `duration` s.
fn small_map(shard: &str, duration: &str, out: &Path) -> Vec<String> {
    let args = [
        "map",
        "--x",
        "theta_cna_s=1,2",
        "--y",
        "theta_vna_s=1.65",
        "--duration-s",
        duration,
        "--transient-s",
        "100",
        "--shard",
        shard,
        "--out",
        p(out),
    ];
    args.map(String::from).to_vec()
}

fn strs(args: &[String]) -> Vec<&str> {
    args.iter().map(String::as_str).collect()
}

#[test]
fn shards_of_another_map_or_split_are_refused_before_computing_and_in_a_merge() {
    let dir = tempfile::tempdir().unwrap();
    let shards = dir.path().join("shards");
    ok(&strs(&small_map("0/2", "300", &shards)));
    let shard_0 = shards.join("shard-0000-of-0002.parquet");
    let original = std::fs::read(&shard_0).unwrap();
    let stderr = refused(&strs(&small_map("1/2", "400", &shards)));
    assert!(
        stderr.contains("belongs to another map: duration_s differs (expected 400.0, found 300.0)"),
        "{stderr}"
    );
    let stderr = refused(&strs(&small_map("1/3", "300", &shards)));
    assert!(
        stderr.contains("shard count differs (expected 3, found 2)"),
        "{stderr}"
    );
    assert_eq!(std::fs::read(&shard_0).unwrap(), original);

    // shard 1/2 of another map, computed elsewhere and copied in
    let elsewhere = dir.path().join("elsewhere");
    ok(&strs(&small_map("1/2", "400", &elsewhere)));
    let name = "shard-0001-of-0002.parquet";
    std::fs::copy(elsewhere.join(name), shards.join(name)).unwrap();
    let stderr = refused(&["map", "merge", p(&shards)]);
    assert!(
        stderr.contains("shard-0001-of-0002.parquet: belongs to another map: duration_s differs"),
        "{stderr}"
    );
    std::fs::remove_file(shards.join(name)).unwrap();
    let stderr = refused(&["map", "merge", p(&shards)]);
    assert!(
        stderr.contains("1 of 2 points are missing: shards 1 of 2 have not been written"),
        "{stderr}"
    );
    assert!(!shards.join("map.parquet").exists());
}

#[test]
fn damaged_shard_files_are_named_and_left_as_they_are() {
    let dir = tempfile::tempdir().unwrap();
    let shards = dir.path().join("shards");
    ok(&strs(&small_map("0/2", "300", &shards)));
    let shard_0 = shards.join("shard-0000-of-0002.parquet");
    let original = std::fs::read(&shard_0).unwrap();
    // truncated: the merge and the shard's own rerun name it and leave it alone
    std::fs::write(&shard_0, &original[..original.len() - 100]).unwrap();
    let damaged = std::fs::read(&shard_0).unwrap();
    let stderr = refused(&["map", "merge", p(&shards)]);
    assert!(
        stderr.contains("shard-0000-of-0002.parquet: damaged or not a map shard"),
        "{stderr}"
    );
    let stderr = refused(&strs(&small_map("0/2", "300", &shards)));
    assert!(stderr.contains("damaged or not a map shard"), "{stderr}");
    assert_eq!(std::fs::read(&shard_0).unwrap(), damaged);
    // not Parquet at all
    std::fs::write(&shard_0, b"not parquet at all").unwrap();
    assert!(refused(&["map", "merge", p(&shards)]).contains("damaged or not a map shard"));
    assert!(!shards.join("map.parquet").exists());
    let empty = dir.path().join("empty");
    std::fs::create_dir(&empty).unwrap();
    assert!(refused(&["map", "merge", p(&empty)]).contains("no shard files"));
}
