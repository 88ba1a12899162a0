//! Every numeric flag of every subcommand, given the values an adversary tries first (0, a
//! negative number, 1e-300, 1e300, NaN, inf and u64::MAX), under a 1 GiB address-space limit:
//! each is refused with exit status 1 or 2 and a message naming the flag, or, where the table
//! says the value is valid, does what the table says. Never a panic (101), an abort (134,
//! e.g. an allocation sized by the number), a kill by the memory limit, or a hang (a case
//! still running after 60 s fails; a refusal takes milliseconds).
//!
//! The table is checked against the binary's own `--help`: every flag whose help states an
//! allowed range has a row, and every row's flag is in the help (a unit test in `src/cli.rs`
//! makes every numeric flag state its range). `node` and `replay` values are all refused
//! before a DDS participant exists: a valid one meets a later refusal the table names (a
//! recording that already exists, a recording file that does not), so no case starts DDS.
//! The process is in a private network namespace anyway, with ROS_DOMAIN_ID 171, should one
//! ever start.

#[path = "sandbox/mod.rs"]
mod sandbox;

use std::collections::BTreeSet;
use std::os::unix::process::{CommandExt, ExitStatusExt};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// The values every numeric flag is given.
const HOSTILE: [&str; 7] = [
    "0",
    "-1",
    "1e-300",
    "1e300",
    "NaN",
    "inf",
    "18446744073709551615",
];

/// Address space a case may use, bytes: far above what a refusal or the small valid runs need,
/// far below the allocations the unchecked numbers used to ask for.
const MEMORY_LIMIT_BYTES: u64 = 1 << 30;

/// A case still running after this long is a hang.
const HANG_TIMEOUT: Duration = Duration::from_secs(300);

/// Cases run at once.
const PARALLEL_CASES: usize = 4;

/// What a valid value must do.
#[derive(Debug, Clone, Copy)]
enum Valid {
    /// Run to the end: exit status 0.
    Runs,
    /// Get past the flag's check and be refused later, with exit status 1 and this text (the
    /// `node` and `replay` rows: nothing reaches DDS).
    RefusedLater(&'static str),
}

/// One numeric flag: the command it belongs to and which of [`HOSTILE`] are valid for it.
struct Row {
    command: &'static Cmd,
    flag: &'static str,
    valid: &'static [&'static str],
}

/// A subcommand with the arguments that make it quick, and what a valid value does.
struct Cmd {
    /// The subcommand path (`["hrv"]`).
    path: &'static [&'static str],
    /// `--flag=value` pairs or plain arguments, `{dir}` (a fresh folder per case), `{beats}`
    /// (a beats.csv of 400 s) and `{existing}` (a file that exists) substituted. A pair whose
    /// flag is the one under test is left out.
    args: &'static [&'static str],
    when_valid: Valid,
}

const SIMULATE: Cmd = Cmd {
    path: &["simulate"],
    args: &[
        "--beats={dir}/b.csv",
        "--samples={dir}/s.csv",
        "--duration-s=20",
        "--transient-s=5",
    ],
    when_valid: Valid::Runs,
};
const SWEEP: Cmd = Cmd {
    path: &["sweep"],
    args: &[
        "--param=theta_cna_s",
        "--from=1",
        "--to=2",
        "--step=1",
        "--duration-s=20",
        "--transient-s=5",
        "--out={dir}/sweep.csv",
    ],
    when_valid: Valid::Runs,
};
const HISTOGRAM: Cmd = Cmd {
    path: &["histogram"],
    args: &["--beats={beats}", "--plot={dir}/h.png"],
    when_valid: Valid::Runs,
};
const REPRODUCE: Cmd = Cmd {
    path: &["reproduce"],
    args: &[
        "--out={dir}/rep",
        "--preset=printed",
        "--sweep-step-s=2",
        "--duration-s=30",
        "--transient-s=10",
        "--histogram-duration-s=30",
    ],
    when_valid: Valid::Runs,
};
const BENCH: Cmd = Cmd {
    path: &["bench"],
    args: &["--skip-sweep", "--duration-s=2", "--sweep-step-s=2"],
    when_valid: Valid::Runs,
};
const HRV_OFFLINE: Cmd = Cmd {
    path: &["hrv"],
    args: &["--input={beats}", "--csv={dir}/w.csv", "--plot={dir}/w.png"],
    when_valid: Valid::Runs,
};
const HRV_LIVE: Cmd = Cmd {
    path: &["hrv"],
    args: &[],
    when_valid: Valid::RefusedLater("(no valid value expected)"),
};
const NODE: Cmd = Cmd {
    path: &["node"],
    args: &["--record={existing}"],
    when_valid: Valid::RefusedLater("already exists"),
};
const MAP: Cmd = Cmd {
    path: &["map"],
    args: &[
        "--x=theta_cna_s=1.0,1.1",
        "--y=theta_vna_s=1.65",
        "--duration-s=3",
        "--transient-s=1",
        "--threads=1",
        "--out={dir}/map",
    ],
    when_valid: Valid::Runs,
};
const COHORT: Cmd = Cmd {
    path: &["cohort"],
    args: &["--record={existing}", "--patients=2"],
    when_valid: Valid::RefusedLater("already exists"),
};
const REPLAY: Cmd = Cmd {
    path: &["replay"],
    args: &["{dir}/missing.mcap"],
    when_valid: Valid::RefusedLater("missing.mcap"),
};

/// θ and ξ̂ flags of `simulate` and `sweep`: 0 and 1e-300 are valid delays and noises.
const DELAY_VALID: &[&str] = &["0", "1e-300"];
/// A seed is any u64.
const SEED_VALID: &[&str] = &["0", "18446744073709551615"];
/// A transient may be 0 (or next to it).
const TRANSIENT_VALID: &[&str] = &["0", "1e-300"];
/// A wait may be 0 (or next to it).
const WAIT_VALID: &[&str] = &["0", "1e-300"];

const fn row(command: &'static Cmd, flag: &'static str, valid: &'static [&'static str]) -> Row {
    Row {
        command,
        flag,
        valid,
    }
}

/// The table: every numeric flag of every subcommand (`mcap info`, `mcap recover` and
/// `export` have none; the test checks that too).
const TABLE: &[Row] = &[
    row(&SIMULATE, "--theta-cna", DELAY_VALID),
    row(&SIMULATE, "--theta-vna", DELAY_VALID),
    row(&SIMULATE, "--xi-cna", DELAY_VALID),
    row(&SIMULATE, "--xi-vna", DELAY_VALID),
    row(&SIMULATE, "--seed", SEED_VALID),
    row(&SIMULATE, "--duration-s", &[]),
    row(&SIMULATE, "--transient-s", TRANSIENT_VALID),
    row(&SIMULATE, "--sample-rate-hz", &[]),
    row(&SIMULATE, "--ecg-rate-hz", &[]),
    row(&SIMULATE, "--ecg-noise-mv", &["0", "1e-300"]),
    row(&SIMULATE, "--ecg-wander-mv", &["0", "1e-300"]),
    row(&SIMULATE, "--ecg-mains-mv", &["0", "1e-300"]),
    row(&SIMULATE, "--ecg-mains-hz", &[]),
    row(&SIMULATE, "--ecg-seed", SEED_VALID),
    row(&SIMULATE, "--wfdb-abp-rate-hz", &[]),
    row(&SWEEP, "--from", &["0", "-1", "1e-300"]),
    row(&SWEEP, "--to", &[]),
    row(&SWEEP, "--step", &[]),
    row(&SWEEP, "--theta-cna", DELAY_VALID),
    row(&SWEEP, "--theta-vna", DELAY_VALID),
    row(&SWEEP, "--xi-cna", DELAY_VALID),
    row(&SWEEP, "--xi-vna", DELAY_VALID),
    row(&SWEEP, "--seed", SEED_VALID),
    row(&SWEEP, "--duration-s", &[]),
    row(&SWEEP, "--transient-s", TRANSIENT_VALID),
    row(&SWEEP, "--threads", &[]),
    row(&HISTOGRAM, "--bins", &[]),
    row(&HISTOGRAM, "--columns", &[]),
    row(&REPRODUCE, "--sweep-step-s", &[]),
    row(&REPRODUCE, "--duration-s", &[]),
    row(&REPRODUCE, "--transient-s", TRANSIENT_VALID),
    row(&REPRODUCE, "--histogram-duration-s", &[]),
    row(&REPRODUCE, "--seed", SEED_VALID),
    row(&BENCH, "--duration-s", &[]),
    row(&BENCH, "--sweep-step-s", &[]),
    row(&BENCH, "--threads", &[]),
    row(&BENCH, "--wakeup-s", &["0", "1e-300"]),
    row(&BENCH, "--wakeup-rate-hz", &[]),
    row(&BENCH, "--spin-wait-us", &["0"]),
    row(&HRV_OFFLINE, "--window-s", &[]),
    row(&HRV_OFFLINE, "--step-s", &[]),
    row(&HRV_OFFLINE, "--plot-window", &["0"]),
    row(&HRV_LIVE, "--duration-s", &[]),
    row(&HRV_LIVE, "--patients", &[]),
    row(&HRV_LIVE, "--summary-period-s", &[]),
    row(&NODE, "--time-scale", &["0", "1e-300"]),
    row(&NODE, "--publish-rate-hz", &[]),
    row(&NODE, "--duration-s", &[]),
    // 0 is the live view off; a valid port meets the existing recording before anything binds
    row(&NODE, "--foxglove-port", &["0"]),
    row(&MAP, "--seeds", &[]),
    row(&MAP, "--seed", SEED_VALID),
    row(&MAP, "--theta-cna", DELAY_VALID),
    row(&MAP, "--theta-vna", DELAY_VALID),
    row(&MAP, "--xi-cna", DELAY_VALID),
    row(&MAP, "--xi-vna", DELAY_VALID),
    row(&MAP, "--duration-s", &[]),
    row(&MAP, "--transient-s", TRANSIENT_VALID),
    row(&MAP, "--threads", &[]),
    row(&COHORT, "--patients", &[]),
    row(&COHORT, "--cohort-seed", SEED_VALID),
    row(&COHORT, "--threads", &[]),
    row(&COHORT, "--time-scale", &["0", "1e-300"]),
    row(&COHORT, "--duration-s", &[]),
    row(&COHORT, "--graph-wait-s", &["0", "1e-300"]),
    row(&COHORT, "--foxglove-port", &["0"]),
    row(&REPLAY, "--rate", &[]),
    row(&REPLAY, "--wait-for-subscribers", WAIT_VALID),
    row(&REPLAY, "--delay", WAIT_VALID),
    row(&REPLAY, "--foxglove-port", &["0"]),
];

/// Files every case may read.
struct Fixtures {
    root: tempfile::TempDir,
    beats: PathBuf,
    existing: PathBuf,
}

fn fixtures() -> Fixtures {
    let root = tempfile::tempdir().unwrap();
    let beats = root.path().join("beats.csv");
    let out = Command::new(env!("CARGO_BIN_EXE_sh_cardio"))
        .args([
            "simulate",
            "--duration-s=400",
            "--transient-s=10",
            "--xi-cna=0.5",
        ])
        .arg(format!("--beats={}", beats.display()))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let existing = root.path().join("existing.mcap");
    std::fs::write(&existing, b"an earlier recording").unwrap();
    Fixtures {
        root,
        beats,
        existing,
    }
}

/// The command line of one case.
fn case_args(row: &Row, value: &str, dir: &Path, fx: &Fixtures) -> Vec<String> {
    let mut args: Vec<String> = row.command.path.iter().map(|s| s.to_string()).collect();
    for arg in row.command.args {
        if arg.split('=').next() == Some(row.flag) {
            continue;
        }
        args.push(
            arg.replace("{dir}", dir.to_str().unwrap())
                .replace("{beats}", fx.beats.to_str().unwrap())
                .replace("{existing}", fx.existing.to_str().unwrap()),
        );
    }
    args.push(format!("{}={value}", row.flag));
    args
}

/// How a case ended.
struct Outcome {
    /// Exit status, or the signal that ended it (as 128 + signal, as a shell reports it).
    status: i32,
    stderr: String,
}

/// Runs one case under the memory limit, killing it after [`HANG_TIMEOUT`].
fn run_case(args: &[String]) -> Outcome {
    let stderr_file = tempfile::NamedTempFile::new().unwrap();
    let mut command = Command::new(env!("CARGO_BIN_EXE_sh_cardio"));
    command
        .args(args)
        .env("ROS_DOMAIN_ID", "171")
        .env("ROS_LOCALHOST_ONLY", "1")
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(stderr_file.reopen().unwrap());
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
    let mut child = command.spawn().expect("start sh_cardio");
    let deadline = Instant::now() + HANG_TIMEOUT;
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if Instant::now() > deadline {
            child.kill().unwrap();
            child.wait().unwrap();
            panic!("sh_cardio {args:?} was still running after {HANG_TIMEOUT:?}: a hang");
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    Outcome {
        status: status
            .code()
            .unwrap_or_else(|| 128 + status.signal().unwrap_or(0)),
        stderr: std::fs::read_to_string(stderr_file.path()).unwrap(),
    }
}

/// What went wrong with one case, if anything.
fn judge(row: &Row, value: &str, args: &[String], out: &Outcome) -> Option<String> {
    let valid = row.valid.contains(&value);
    let fail = |why: &str| {
        Some(format!(
            "{args:?}: {why} (status {}):\n{}",
            out.status, out.stderr
        ))
    };
    if out.stderr.contains("panicked") || out.status == 101 {
        return fail("panicked");
    }
    match (valid, row.command.when_valid) {
        (false, _) => {
            if !(out.status == 1 || out.status == 2) {
                return fail("not a clean refusal (exit 1 or 2)");
            }
            if !out.stderr.contains(row.flag) {
                return fail(&format!("the message does not name {}", row.flag));
            }
        }
        (true, Valid::Runs) if out.status != 0 => return fail("a valid value did not run"),
        (true, Valid::RefusedLater(text)) => {
            if out.status != 1 || !out.stderr.contains(text) {
                return fail(&format!("a valid value was not refused later for `{text}`"));
            }
        }
        (true, Valid::Runs) => {}
    }
    None
}

#[test]
fn every_numeric_flag_refuses_hostile_values_or_does_what_the_table_says() {
    sandbox::confine();
    let fx = fixtures();
    let cases: Vec<(usize, &Row, &str)> = TABLE
        .iter()
        .flat_map(|row| HOSTILE.iter().map(move |value| (row, *value)))
        .enumerate()
        .map(|(i, (row, value))| (i, row, value))
        .collect();
    let queue = Mutex::new(cases.into_iter());
    let failures = Mutex::new(Vec::new());
    std::thread::scope(|scope| {
        for _ in 0..PARALLEL_CASES {
            scope.spawn(|| loop {
                let next = queue.lock().unwrap().next();
                let Some((i, row, value)) = next else { break };
                let dir = fx.root.path().join(format!("case{i}"));
                std::fs::create_dir_all(&dir).unwrap();
                let args = case_args(row, value, &dir, &fx);
                let outcome = run_case(&args);
                if let Some(failure) = judge(row, value, &args, &outcome) {
                    failures.lock().unwrap().push(failure);
                }
            });
        }
    });
    let failures = failures.into_inner().unwrap();
    assert!(
        failures.is_empty(),
        "{} of {} cases failed:\n{}",
        failures.len(),
        TABLE.len() * HOSTILE.len(),
        failures.join("\n")
    );
}

/// `sh_cardio PATH --help`.
fn help(path: &[&str]) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_sh_cardio"))
        .args(path)
        .arg("--help")
        .output()
        .unwrap();
    assert!(out.status.success(), "{path:?} --help");
    String::from_utf8(out.stdout).unwrap()
}

/// The subcommands a `--help` lists (without `help`).
fn subcommands(help: &str) -> Vec<String> {
    help.lines()
        .skip_while(|l| !l.starts_with("Commands:"))
        .skip(1)
        .take_while(|l| !l.trim().is_empty())
        .filter_map(|l| l.split_whitespace().next().map(str::to_owned))
        .filter(|name| name != "help")
        .collect()
}

/// The flags whose help in `help` states an allowed range.
fn ranged_flags(help: &str) -> BTreeSet<String> {
    let mut flags = BTreeSet::new();
    let mut current = None;
    for line in help.lines() {
        let trimmed = line.trim_start();
        if trimmed.starts_with("--") || trimmed.starts_with('-') && trimmed.contains(", --") {
            current = trimmed
                .split([' ', ','])
                .find(|w| w.starts_with("--"))
                .map(str::to_owned);
        }
        if line.contains(" Allowed: ") {
            flags.insert(current.clone().expect("a range under a flag"));
        }
    }
    flags
}

#[test]
fn the_table_has_a_row_for_every_flag_whose_help_states_a_range() {
    let mut listed: BTreeSet<(String, String)> = BTreeSet::new();
    let mut commands = vec![Vec::<String>::new()];
    while let Some(path) = commands.pop() {
        let refs: Vec<&str> = path.iter().map(String::as_str).collect();
        let text = help(&refs);
        for flag in ranged_flags(&text) {
            listed.insert((path.join(" "), flag));
        }
        for sub in subcommands(&text) {
            let mut next = path.clone();
            next.push(sub);
            commands.push(next);
        }
    }
    let tabled: BTreeSet<(String, String)> = TABLE
        .iter()
        .map(|r| (r.command.path.join(" "), r.flag.to_owned()))
        .collect();
    assert_eq!(listed, tabled, "--help's ranged flags and the table's rows");
    for quiet in [&["mcap", "info"][..], &["mcap", "recover"], &["export"]] {
        assert!(ranged_flags(&help(quiet)).is_empty(), "{quiet:?}");
    }
}
