//! `node.realtime_priority` puts every thread of `sh_cardio node` and of `sh_cardio cohort`
//! (RustDDS's event loop and discovery, the runtime) under `SCHED_FIFO` at that priority, as
//! `chrt -f P` would, and the simulation threads one above it; where the operating system
//! refuses it (no root, no `CAP_SYS_NICE`, no `rtprio` limit) the process warns and runs under
//! the normal scheduler. Which of the two applies is found out by this test itself, on a thread
//! of its own, before it looks at the processes. The waits are for the threads to exist (a
//! generous deadline); the assertions are on the kernel's own record of each thread's policy.
//! Domains 104 and 105.

#[path = "node_support/process.rs"]
mod process;
#[path = "sandbox/mod.rs"]
mod sandbox;

use std::time::{Duration, Instant};

/// Longest wait for a process's threads to exist, or for it to exit.
const TIMEOUT: Duration = Duration::from_secs(60);

/// The priority the tests ask for: low, so nothing of the machine's own is starved.
const PRIORITY: i32 = 3;

/// `SCHED_FIFO` in `/proc/PID/task/TID/stat`'s `policy` field.
const SCHED_FIFO: i32 = 1;

/// The simulation threads' names (`comm`) begin so: `sh_cardio-sim`, `sh_cardio-sim1`, ...
const SIM_THREAD: &str = "sh_cardio-sim";

/// Whether this process may put a thread under `SCHED_FIFO` at [`PRIORITY`]: asked on a thread
/// that exists only for the question, so the test's own threads keep their scheduler.
fn fifo_is_permitted() -> bool {
    std::thread::spawn(|| {
        let param = libc::sched_param {
            sched_priority: PRIORITY,
        };
        // SAFETY: `param` is a valid sched_param that outlives the call; 0 = this thread.
        unsafe { libc::sched_setscheduler(0, libc::SCHED_FIFO, &param) == 0 }
    })
    .join()
    .unwrap()
}

/// Each thread of `pid`: its name (`comm`), scheduling policy and real-time priority.
fn threads(pid: u32) -> Vec<(String, i32, i32)> {
    let Ok(tasks) = std::fs::read_dir(format!("/proc/{pid}/task")) else {
        return Vec::new();
    };
    let mut out = Vec::new();
    for task in tasks.flatten() {
        let path = task.path();
        let (Ok(comm), Ok(stat)) = (
            std::fs::read_to_string(path.join("comm")),
            std::fs::read_to_string(path.join("stat")),
        ) else {
            continue; // the thread ended between the listing and the read
        };
        // The fields after the command's closing parenthesis start at field 3 (`state`):
        // field 40 is `rt_priority`, field 41 `policy` (proc(5)).
        let rest: Vec<&str> = stat[stat.rfind(')').unwrap() + 2..].split(' ').collect();
        out.push((
            comm.trim().to_string(),
            rest[40 - 3].parse().unwrap(),
            rest[41 - 3].parse().unwrap(),
        ));
    }
    out
}

/// Starts `sh_cardio SUBCOMMAND ARGS` with `node.realtime_priority` set, waits until its
/// simulation and RustDDS threads exist, checks every thread's policy, and stops it.
fn check(domain_id: u16, subcommand: &str, args: &[&str]) {
    let permitted = fifo_is_permitted();
    let setting = format!("node.realtime_priority={PRIORITY}");
    let mut all: Vec<&str> = args.to_vec();
    all.extend(["--set", &setting, "--duration-s", "120"]);
    let mut child = process::spawn_sh_cardio(domain_id, subcommand, &all);
    let pid = child.id();
    let wanted = [SIM_THREAD, "RustDDS Partici", "RustDDS discove"];
    let deadline = Instant::now() + TIMEOUT;
    let seen = loop {
        let seen = threads(pid);
        let started = wanted
            .iter()
            .all(|name| seen.iter().any(|(comm, _, _)| comm == name));
        // a simulation thread raises itself as its first act: wait for that too, or for the
        // deadline (then the assertions below say which thread did not)
        let raised = !permitted
            || seen
                .iter()
                .filter(|(comm, _, _)| comm.starts_with(SIM_THREAD))
                .all(|(_, rt_priority, _)| *rt_priority != PRIORITY);
        if started && raised {
            break seen;
        }
        if Instant::now() > deadline {
            if started {
                break seen;
            }
            let _ = child.kill();
            let err = process::stderr_of(&mut child);
            panic!("sh_cardio {subcommand}: threads {wanted:?} not all seen: {seen:?}\n{err}");
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    process::signal(&child, "INT");
    let status = process::wait_with_timeout(&mut child, TIMEOUT, subcommand);
    let err = process::stderr_of(&mut child);
    assert!(status.success(), "sh_cardio {subcommand}: {status}\n{err}");
    if permitted {
        for (comm, rt_priority, policy) in &seen {
            // the simulation threads one above the rest, so a due tick preempts the event loop
            let expected = if comm.starts_with(SIM_THREAD) {
                PRIORITY + 1
            } else {
                PRIORITY
            };
            assert_eq!(
                (*policy, *rt_priority),
                (SCHED_FIFO, expected),
                "sh_cardio {subcommand}: thread `{comm}` is not under SCHED_FIFO {expected}: {seen:?}"
            );
        }
        assert!(
            err.contains(&format!("running under SCHED_FIFO priority {PRIORITY}")),
            "{err}"
        );
    } else {
        for (comm, rt_priority, policy) in &seen {
            assert_eq!(
                (*policy, *rt_priority),
                (0, 0),
                "sh_cardio {subcommand}: thread `{comm}` left the normal scheduler: {seen:?}"
            );
        }
        assert!(err.contains("node.realtime_priority not applied"), "{err}");
    }
}

#[test]
fn the_node_runs_every_thread_under_its_realtime_priority() {
    check(104, "node", &[]);
}

#[test]
fn a_cohort_runs_every_thread_under_the_base_configurations_realtime_priority() {
    check(105, "cohort", &["--patients", "2", "--graph-wait-s", "0"]);
}
