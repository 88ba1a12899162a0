//! The DDS participant's own threads, and a watch on them.
//!
//! RustDDS runs discovery and the participant's event loop on two threads of its own. If either
//! ends (RustDDS 0.15.1 ended both on the `EINTR` that a SIGSTOP/SIGCONT leaves behind, fixed in
//! `patches/rustdds`), the participant is deaf: subscribers get nothing more and new peers never
//! discover it, while the simulation and the recorder go on and nothing says so. The node would
//! then run deaf for hours. So the node notes which threads its participant started and checks
//! once a second that they are still there; when one is gone it logs an error and stops with
//! [`DdsThreadsDied`], exiting non-zero after finishing any recording.
//!
//! RustDDS has no API for this, so the threads are found in `/proc/self/task` by name
//! (`RustDDS …`, cut to 15 bytes by the kernel). Participants built at the same time in one
//! process (a test with a node and peers) could take each other's threads, so every build goes
//! through [`spawned_by`], which serializes them and keeps the threads that appeared during the
//! build. Elsewhere than Linux the set is empty and the watch never fires.

use std::collections::BTreeSet;
use std::sync::Mutex;
use std::time::Duration;

/// The prefix of every RustDDS thread name (`RustDDS discovery thread`,
/// `RustDDS Participant N event loop`).
const THREAD_PREFIX: &str = "RustDDS";

/// How often [`watch`] looks.
pub const WATCH_PERIOD: Duration = Duration::from_secs(1);

/// Serializes participant builds so that the threads that appear belong to the one built.
static BUILD_LOCK: Mutex<()> = Mutex::new(());

/// Threads of one DDS participant, by Linux thread id.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct DdsThreads {
    tids: BTreeSet<u32>,
}

/// One or more of the participant's threads ended: DDS is no longer served.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error(
    "{ended} of the DDS participant's {started} RustDDS threads ended: the node can no longer \
     publish or be discovered (stopping rather than run deaf)"
)]
pub struct DdsThreadsDied {
    /// Threads the participant started with.
    pub started: usize,
    /// Of those, how many are gone.
    pub ended: usize,
}

/// The RustDDS threads of this process now (empty where `/proc/self/task` does not exist).
fn rustdds_threads() -> BTreeSet<u32> {
    let Ok(tasks) = std::fs::read_dir("/proc/self/task") else {
        return BTreeSet::new();
    };
    tasks
        .flatten()
        .filter_map(|task| {
            let tid = task.file_name().to_str()?.parse::<u32>().ok()?;
            is_rustdds(tid).then_some(tid)
        })
        .collect()
}

/// Whether thread `tid` of this process exists and is a RustDDS thread.
fn is_rustdds(tid: u32) -> bool {
    std::fs::read_to_string(format!("/proc/self/task/{tid}/comm"))
        .is_ok_and(|name| name.starts_with(THREAD_PREFIX))
}

/// Threads a RustDDS participant starts: discovery and the event loop.
const THREADS_PER_PARTICIPANT: usize = 2;

/// How long [`spawned_by`] waits for the new threads to carry their names (a thread names
/// itself once it runs, so a build can return before the names are set).
const NAMING_WAIT: Duration = Duration::from_secs(2);

/// Runs `build` (which creates one DDS participant) and returns what it built with the RustDDS
/// threads that appeared meanwhile.
pub fn spawned_by<T>(build: impl FnOnce() -> T) -> (T, DdsThreads) {
    spawned_by_within(THREADS_PER_PARTICIPANT, NAMING_WAIT, build)
}

/// [`spawned_by`], waiting at most `wait` for `expected` new threads.
fn spawned_by_within<T>(
    expected: usize,
    wait: Duration,
    build: impl FnOnce() -> T,
) -> (T, DdsThreads) {
    let _guard = BUILD_LOCK
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner());
    let before = rustdds_threads();
    let built = build();
    let deadline = std::time::Instant::now() + wait;
    loop {
        let tids: BTreeSet<u32> = rustdds_threads().difference(&before).copied().collect();
        if tids.len() >= expected || std::time::Instant::now() >= deadline {
            return (built, DdsThreads { tids });
        }
        std::thread::sleep(Duration::from_millis(1));
    }
}

impl DdsThreads {
    /// How many threads the participant started.
    pub fn started(&self) -> usize {
        self.tids.len()
    }

    /// Fails when any of the threads has ended.
    pub fn check(&self) -> Result<(), DdsThreadsDied> {
        let ended = self.tids.iter().filter(|tid| !is_rustdds(**tid)).count();
        if ended == 0 {
            Ok(())
        } else {
            Err(DdsThreadsDied {
                started: self.tids.len(),
                ended,
            })
        }
    }
}

/// Resolves when one of `threads` has ended (checked every `period`); never when all live.
pub async fn watch(threads: DdsThreads, period: Duration) -> DdsThreadsDied {
    let mut interval = tokio::time::interval(period);
    interval.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
    loop {
        interval.tick().await;
        if let Err(died) = threads.check() {
            return died;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A thread named like RustDDS's, ended on request.
    fn named_thread(name: &str) -> (std::sync::mpsc::Sender<()>, std::thread::JoinHandle<()>) {
        let (stop, stopped) = std::sync::mpsc::channel::<()>();
        let handle = std::thread::Builder::new()
            .name(name.into())
            .spawn(move || {
                let _ = stopped.recv();
            })
            .unwrap();
        (stop, handle)
    }

    #[test]
    fn the_threads_started_during_a_build_are_watched_until_one_ends() {
        let ((discovery, event_loop), threads) = spawned_by(|| {
            (
                named_thread("RustDDS discovery thread"),
                named_thread("RustDDS Participant 0 event loop"),
            )
        });
        if !std::path::Path::new("/proc/self/task").exists() {
            assert_eq!(threads.started(), 0);
            return;
        }
        assert_eq!(threads.started(), 2, "found {threads:?}");
        assert_eq!(threads.check(), Ok(()));

        let _ = discovery.0.send(());
        discovery.1.join().unwrap();
        // `join` returns when the thread has finished, which can be a moment before the kernel
        // removes it from /proc/self/task: wait for that (the watch polls, too), then assert.
        let deadline = std::time::Instant::now() + Duration::from_secs(30);
        while threads.check().is_ok() && std::time::Instant::now() < deadline {
            std::thread::sleep(Duration::from_millis(1));
        }
        assert_eq!(
            threads.check(),
            Err(DdsThreadsDied {
                started: 2,
                ended: 1
            })
        );
        let _ = event_loop.0.send(());
        event_loop.1.join().unwrap();
    }

    #[test]
    fn threads_of_other_names_are_not_taken() {
        let (other, threads) = spawned_by_within(1, Duration::from_millis(50), || {
            named_thread("sh_cardio-sim")
        });
        assert_eq!(threads.started(), 0);
        assert_eq!(threads.check(), Ok(()));
        let _ = other.0.send(());
        other.1.join().unwrap();
    }
}
