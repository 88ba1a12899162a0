//! `simulate` streams its rows: a long run killed mid-way (SIGKILL, nothing flushed on the way
//! out) leaves a beats.csv that parses completely; one stopped by SIGINT finishes its rows,
//! prints its summary of exactly the rows written and exits 1; and a run whose samples would
//! take hundreds of megabytes in memory runs in a few. Runs go under an address-space limit
//! in which the old behaviour (every beat reserved up front) could not even start.

use std::io::BufRead;
use std::os::unix::process::CommandExt;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// Columns of beats.csv.
const BEAT_COLUMNS: usize = 12;

/// Address space of the long runs, bytes. Reserving every beat of a 10^7 s run (2.5·10^7
/// beats of 96 bytes) would need 2.4 GB.
const MEMORY_LIMIT_BYTES: u64 = 512 << 20;

/// Rows to wait for before the kill: proof that rows reach the file while the run goes on.
const ROWS_BEFORE_KILL: usize = 2000;

/// Generous bound on the wait for those rows (only a genuine hang reaches it).
const PATIENCE: Duration = Duration::from_secs(120);

/// Starts `sh_cardio simulate ARGS` under [`MEMORY_LIMIT_BYTES`].
fn spawn_simulate(args: &[&str]) -> Child {
    let mut command = Command::new(env!("CARGO_BIN_EXE_sh_cardio"));
    command
        .arg("simulate")
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    // SAFETY: setrlimit is async-signal-safe and touches only the child about to exec.
    unsafe {
        command.pre_exec(|| {
            let limit = libc::rlimit {
                rlim_cur: MEMORY_LIMIT_BYTES,
                rlim_max: MEMORY_LIMIT_BYTES,
            };
            if libc::setrlimit(libc::RLIMIT_AS, &limit) != 0 {
                return Err(std::io::Error::last_os_error());
            }
            Ok(())
        });
    }
    command.spawn().expect("start sh_cardio simulate")
}

fn line_count(path: &Path) -> usize {
    std::fs::File::open(path)
        .map(|f| std::io::BufReader::new(f).lines().count())
        .unwrap_or(0)
}

/// Waits until `path` has at least `rows` lines after its header, while `child` runs.
fn wait_for_rows(child: &mut Child, path: &Path, rows: usize) {
    let deadline = Instant::now() + PATIENCE;
    while line_count(path) < rows + 1 {
        if let Some(status) = child.try_wait().unwrap() {
            let mut err = String::new();
            std::io::Read::read_to_string(child.stderr.as_mut().unwrap(), &mut err).unwrap();
            panic!("simulate ended ({status}) before writing {rows} rows: {err}");
        }
        assert!(
            Instant::now() < deadline,
            "no {rows} rows after {PATIENCE:?}"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Every row of a beats.csv: the header first, then complete rows of numbers with
/// consecutive beat indices.
fn parse_beats(path: &Path) -> Vec<Vec<f64>> {
    let text = std::fs::read_to_string(path).unwrap();
    assert!(text.ends_with('\n'), "the file ends with a whole line");
    let mut lines = text.lines();
    assert!(lines
        .next()
        .unwrap()
        .starts_with("index,t_s,rr_interval_s,"));
    let rows: Vec<Vec<f64>> = lines
        .enumerate()
        .map(|(i, line)| {
            let fields: Vec<f64> = line
                .split(',')
                .map(|f| {
                    f.parse()
                        .unwrap_or_else(|_| panic!("line {}: {line}", i + 2))
                })
                .collect();
            assert_eq!(fields.len(), BEAT_COLUMNS, "line {}: {line}", i + 2);
            fields
        })
        .collect();
    assert!(
        rows.windows(2).all(|w| w[1][0] == w[0][0] + 1.0),
        "consecutive beats"
    );
    rows
}

fn signal(child: &Child, signal: libc::c_int) {
    // SAFETY: kill on our own child, not yet reaped (its pid cannot have been reused).
    let rc = unsafe { libc::kill(child.id() as libc::pid_t, signal) };
    assert_eq!(rc, 0);
}

#[test]
fn a_long_run_killed_mid_way_leaves_a_complete_csv_of_the_beats_so_far() {
    let dir = tempfile::tempdir().unwrap();
    let beats = dir.path().join("beats.csv");
    let mut child = spawn_simulate(&[
        "--duration-s=1e7",
        "--transient-s=0",
        "--beats",
        beats.to_str().unwrap(),
    ]);
    wait_for_rows(&mut child, &beats, ROWS_BEFORE_KILL);
    signal(&child, libc::SIGKILL);
    child.wait().unwrap();
    let rows = parse_beats(&beats);
    assert!(rows.len() >= ROWS_BEFORE_KILL, "{} rows", rows.len());
}

#[test]
fn sigint_finishes_the_rows_prints_their_summary_and_exits_1() {
    let dir = tempfile::tempdir().unwrap();
    let beats = dir.path().join("beats.csv");
    let samples = dir.path().join("samples.csv");
    let mut child = spawn_simulate(&[
        "--duration-s=1e7",
        "--transient-s=0",
        "--beats",
        beats.to_str().unwrap(),
        "--samples",
        samples.to_str().unwrap(),
        "--sample-rate-hz=1",
    ]);
    wait_for_rows(&mut child, &beats, ROWS_BEFORE_KILL);
    signal(&child, libc::SIGINT);
    let out = child.wait_with_output().unwrap();
    let (stdout, stderr) = (
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr),
    );
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("interrupted by SIGINT at t = "), "{stderr}");
    let rows = parse_beats(&beats);
    assert!(
        stdout.contains(&format!("{} beats after the 0 s transient", rows.len())),
        "the summary counts exactly the rows in the file ({}): {stdout}",
        rows.len()
    );
    // One sample per simulated second, up to where the beats stopped.
    let sample_lines = line_count(&samples) - 1;
    let last_beat_s = rows.last().unwrap()[1];
    assert!(
        (sample_lines as f64 - last_beat_s).abs() < 20.0,
        "{sample_lines} samples for beats up to {last_beat_s} s"
    );
}

/// Samples of a run that would take this many bytes in memory if it kept them (16 numbers
/// and a flag, 136 bytes each): 2·10^6 samples.
const SAMPLES_HELD_BYTES: u64 = 2_000_000 * 136;

/// Peak resident memory allowed for that run, KiB: the binary and its buffers.
const MAX_RSS_KIB: i64 = 64 * 1024;

#[test]
fn a_run_whose_samples_would_fill_hundreds_of_megabytes_runs_in_a_few() {
    let dir = tempfile::tempdir().unwrap();
    let beats = dir.path().join("beats.csv");
    let child = spawn_simulate(&[
        "--duration-s=20000",
        "--transient-s=0",
        "--beats",
        beats.to_str().unwrap(),
        "--samples=/dev/null",
        "--sample-rate-hz=100",
    ]);
    let pid = child.id() as libc::pid_t;
    let mut status = 0;
    // SAFETY: wait4 on our own child, not yet reaped, with valid out-pointers. The Child is
    // forgotten so that it does not reap it again.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    std::mem::forget(child);
    let rc = unsafe { libc::wait4(pid, &mut status, 0, &mut usage) };
    assert_eq!(rc, pid);
    assert!(libc::WIFEXITED(status) && libc::WEXITSTATUS(status) == 0);
    assert!(
        usage.ru_maxrss < MAX_RSS_KIB,
        "peak memory {} KiB for samples that would take {} MiB held",
        usage.ru_maxrss,
        SAMPLES_HELD_BYTES >> 20
    );
    let rows = parse_beats(&beats);
    assert!(rows.len() > 20_000, "{} beats", rows.len());
}
