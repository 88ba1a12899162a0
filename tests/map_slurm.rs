//! `sh_cardio map` on a real Slurm cluster: a single-node cluster on this machine
//! (`scripts/slurm-local.sh`: munged, slurmctld and slurmd in a loopback-only network
//! namespace), a map submitted as a job array of 4 tasks with `launch_scripts/map.sbatch`,
//! merged, and compared with the same map computed in one process: the same rows, bit for bit.
//! Then a task killed mid-way with `scancel`: the merge names the missing shard, the array is
//! resubmitted, the complete shards are skipped, and the rows are again the same.
//!
//! Needs root (the daemons run as root). CI runs as root, so there it always runs; elsewhere
//! it says it is skipped.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

use sh_cardio::batch::map::table;

/// Generous: the machine may be busy; nothing is timed, only waited for.
const DEADLINE: Duration = Duration::from_secs(600);

const SHARDS: u32 = 4;

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A 4 × 3 map with delay noise (so the seeds matter), short runs.
fn map_args() -> Vec<String> {
    [
        "--x",
        "theta_cna_s=1.5,2.5,3,3.5",
        "--y",
        "theta_vna_s=1.65,2.5,3",
        "--xi-cna",
        "0.25",
        "--seed",
        "5",
        "--duration-s",
        "2000",
        "--transient-s",
        "500",
    ]
    .map(String::from)
    .to_vec()
}

fn checked(out: Output, what: &str) -> String {
    assert!(
        out.status.success(),
        "{what} failed ({}):\n{}\n{}",
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// A Slurm client command run against the local cluster.
fn slurm(args: &[&str]) -> Output {
    Command::new("bash")
        .arg(repo().join("scripts/slurm-local.sh"))
        .arg("exec")
        .args(args)
        .output()
        .expect("bash runs")
}

fn sh_cardio(args: &[String]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_sh_cardio"))
        .args(args)
        .env_remove("SLURM_ARRAY_TASK_ID")
        .env_remove("JOB_COMPLETION_INDEX")
        .output()
        .expect("the binary runs")
}

/// Submits the map as an array job (`tasks`, e.g. `0-3`) into `dir`; returns the job id.
fn submit(dir: &Path, tasks: &str) -> String {
    // Slurm opens the tasks' output files but does not make their directory
    std::fs::create_dir_all(dir).unwrap();
    let mut args: Vec<String> = vec![
        "sbatch".into(),
        "--parsable".into(),
        format!("--array={tasks}"),
        format!("--output={}/slurm-%A_%a.out", dir.display()),
        format!("--export=ALL,SH_CARDIO={}", env!("CARGO_BIN_EXE_sh_cardio")),
        repo()
            .join("launch_scripts/map.sbatch")
            .display()
            .to_string(),
        dir.join("shards").display().to_string(),
    ];
    args.extend(map_args());
    let refs: Vec<&str> = args.iter().map(String::as_str).collect();
    let out = checked(slurm(&refs), "sbatch");
    out.trim().split(';').next().unwrap().to_owned()
}

/// Polls until `done()` holds; panics after [`DEADLINE`] with `what`.
fn wait_for(what: &str, mut done: impl FnMut() -> bool) {
    let started = Instant::now();
    while !done() {
        assert!(started.elapsed() < DEADLINE, "gave up waiting for {what}");
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// The states of the tasks of `job` still in the queue.
fn queued(job: &str) -> Vec<String> {
    let out = checked(
        slurm(&["squeue", "-h", "-r", "-j", job, "-o", "%i %T"]),
        "squeue",
    );
    out.lines().map(str::to_owned).collect()
}

/// `JobState=...` of every task of `job`, from the controller's memory (no accounting needed).
fn final_states(job: &str) -> Vec<String> {
    let out = checked(slurm(&["scontrol", "show", "job", "-o", job]), "scontrol");
    out.lines()
        .filter_map(|l| l.split_whitespace().find(|w| w.starts_with("JobState=")))
        .map(str::to_owned)
        .collect()
}

fn rows_of(path: &Path) -> (String, Vec<String>) {
    let map = table::read(path).unwrap_or_else(|e| panic!("{e}"));
    (
        map.spec.to_json(),
        map.rows.iter().map(|r| format!("{r:?}")).collect(),
    )
}

/// The tasks' output files, for failure messages.
fn logs(dir: &Path) -> String {
    let mut text = String::new();
    for entry in std::fs::read_dir(dir).into_iter().flatten().flatten() {
        let name = entry.file_name().to_string_lossy().into_owned();
        if name.starts_with("slurm-") {
            text += &format!(
                "--- {name}\n{}",
                std::fs::read_to_string(entry.path()).unwrap_or_default()
            );
        }
    }
    text
}

fn merge(dir: &Path) -> Output {
    sh_cardio(&[
        "map".into(),
        "merge".into(),
        dir.join("shards").display().to_string(),
    ])
}

/// The local cluster, stopped again when dropped if this test started it.
struct Cluster {
    started_here: bool,
}

impl Cluster {
    fn start() -> Cluster {
        let out = Command::new("bash")
            .arg(repo().join("scripts/slurm-local.sh"))
            .arg("start")
            .output()
            .expect("bash runs");
        let stdout = checked(out, "scripts/slurm-local.sh start");
        Cluster {
            started_here: !stdout.contains("already running"),
        }
    }
}

impl Drop for Cluster {
    fn drop(&mut self) {
        if self.started_here {
            let _ = Command::new("bash")
                .arg(repo().join("scripts/slurm-local.sh"))
                .arg("stop")
                .output();
        }
    }
}

#[test]
fn a_map_sharded_over_a_slurm_array_equals_the_map_computed_in_one_process() {
    // SAFETY: geteuid has no preconditions.
    if unsafe { libc::geteuid() } != 0 {
        // straight to fd 2, past libtest's capture, so that `cargo test` shows it
        let note = "map_slurm: SKIPPED: not root (the local Slurm cluster's daemons run as root; \
                    CI runs this as root)\n";
        // SAFETY: writing a valid buffer to fd 2.
        unsafe { libc::write(2, note.as_ptr().cast(), note.len()) };
        return;
    }
    let _cluster = Cluster::start();
    let dir = tempfile::tempdir().unwrap();
    let single = dir.path().join("single");
    let mut args = vec![
        "map".to_string(),
        "--out".into(),
        single.display().to_string(),
    ];
    args.extend(map_args());
    checked(sh_cardio(&args), "the map in one process");
    let expected = rows_of(&single.join("map.parquet"));
    assert_eq!(expected.1.len(), 12);
    whole_array(&dir.path().join("clean"), &expected);
    killed_task_and_resubmission(&dir.path().join("killed"), &expected);
}

/// The whole array, merged: the rows of the single process.
fn whole_array(dir: &Path, expected: &(String, Vec<String>)) {
    let job = submit(dir, &format!("0-{}", SHARDS - 1));
    wait_for("the array job to leave the queue", || {
        queued(&job).is_empty()
    });
    assert_eq!(
        final_states(&job),
        vec!["JobState=COMPLETED"; SHARDS as usize],
        "{}",
        logs(dir)
    );
    checked(merge(dir), "map merge");
    assert_eq!(&rows_of(&dir.join("shards/map.parquet")), expected);
}

/// Task 1 cancelled while it runs: the merge names its shard; the array resubmitted: the
/// complete shards are skipped and the merge gives the rows of the single process.
fn killed_task_and_resubmission(dir: &Path, expected: &(String, Vec<String>)) {
    let job = submit(dir, &format!("0-{}", SHARDS - 1));
    let task = format!("{job}_1");
    wait_for("task 1 to run", || {
        let states = queued(&job);
        states.iter().any(|s| s == &format!("{task} RUNNING"))
            || !states.iter().any(|s| s.starts_with(&format!("{task} ")))
    });
    // (fails if the task has just ended; the assertion below then says so)
    let _ = slurm(&["scancel", &task]);
    wait_for("the array job to leave the queue", || {
        queued(&job).is_empty()
    });
    assert!(
        !dir.join("shards/shard-0001-of-0004.parquet").exists(),
        "task 1 finished before scancel reached it; the kill did not happen mid-way"
    );
    let states = final_states(&job);
    assert!(
        states.iter().any(|s| s == "JobState=CANCELLED"),
        "{states:?}"
    );
    let incomplete = merge(dir);
    let stderr = String::from_utf8_lossy(&incomplete.stderr);
    assert!(!incomplete.status.success());
    assert!(
        stderr.contains("3 of 12 points are missing: shards 1 of 4"),
        "{stderr}"
    );
    assert!(!dir.join("shards/map.parquet").exists());

    let job = submit(dir, &format!("0-{}", SHARDS - 1));
    wait_for("the resubmitted array to leave the queue", || {
        queued(&job).is_empty()
    });
    assert_eq!(
        final_states(&job),
        vec!["JobState=COMPLETED"; SHARDS as usize],
        "{}",
        logs(dir)
    );
    let skipped = (0..SHARDS)
        .filter(|k| {
            let log = dir.join(format!("slurm-{job}_{k}.out"));
            std::fs::read_to_string(log)
                .unwrap_or_default()
                .contains("skipped")
        })
        .count();
    assert_eq!(
        skipped,
        SHARDS as usize - 1,
        "the complete shards are skipped"
    );
    checked(merge(dir), "map merge after the resubmission");
    assert_eq!(&rows_of(&dir.join("shards/map.parquet")), expected);
}
