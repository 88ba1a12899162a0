//! The operating-system side of real-time pacing: the simulation runs on its own thread (not a
//! tokio worker), which waits for each tick with one precise timed wait and, on request,
//! busy-waits the last stretch and runs under `SCHED_FIFO`.
//!
//! Why a dedicated thread: a tokio timer has millisecond granularity and wakes a worker that
//! is shared with the service tasks and the ROS spinner, so each tick cost two wake-ups (the
//! timer, then a precise sleep) and could queue behind other tasks. One timed wait on a thread
//! of its own is one wake-up per tick, and commands still arrive immediately because the wait
//! is a channel receive with a deadline.
//!
//! Why the options exist: on a virtual machine the wake-up of an idle vCPU is late by
//! 0.1-1 ms (measured with a bare `thread::sleep` loop; `sh_cardio node` prints the figure of
//! its own run). Busy-waiting the last `spin_wait_us` before a deadline keeps the CPU awake and
//! removes that lateness at the cost of CPU time (about `spin_wait_us × publish_rate_hz`), and
//! `SCHED_FIFO` keeps other processes from delaying the tick. Both are off by default.

use std::sync::mpsc::{Receiver, RecvTimeoutError};
use std::time::{Duration, Instant};

/// How the simulation thread waits for its deadlines.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct WaitPolicy {
    /// Busy-wait this long before each deadline instead of sleeping through it.
    pub spin: Duration,
}

/// What a wait ended with.
#[derive(Debug)]
pub enum Wake<T> {
    /// The deadline passed.
    Deadline,
    /// A message arrived before the deadline.
    Message(T),
    /// Every sender is gone.
    Disconnected,
}

impl WaitPolicy {
    /// Waits for a message on `rx` until `deadline`. A message is returned as soon as it
    /// arrives; otherwise the call returns at (not before) `deadline`.
    pub fn wait<T>(&self, rx: &Receiver<T>, deadline: Instant) -> Wake<T> {
        let sleep_until = deadline.checked_sub(self.spin).unwrap_or(deadline);
        let now = Instant::now();
        let result = if sleep_until > now {
            rx.recv_timeout(sleep_until - now)
        } else {
            rx.try_recv().map_err(|e| match e {
                std::sync::mpsc::TryRecvError::Empty => RecvTimeoutError::Timeout,
                std::sync::mpsc::TryRecvError::Disconnected => RecvTimeoutError::Disconnected,
            })
        };
        match result {
            Ok(message) => return Wake::Message(message),
            Err(RecvTimeoutError::Disconnected) => return Wake::Disconnected,
            Err(RecvTimeoutError::Timeout) => {}
        }
        // The spin phase (empty when `spin` is zero, or when the timed wait overslept).
        while Instant::now() < deadline {
            if let Ok(message) = rx.try_recv() {
                return Wake::Message(message);
            }
            std::hint::spin_loop();
        }
        Wake::Deadline
    }
}

/// The next instant on the grid `start + k × period` (k ≥ 1) that is after `now`: a tick that
/// was missed is skipped rather than run late in a burst (tokio's `MissedTickBehavior::Skip`).
pub fn next_on_grid(start: Instant, period: Duration, now: Instant) -> Instant {
    let elapsed = now.saturating_duration_since(start).as_nanos();
    let period_ns = period.as_nanos().max(1);
    let k = elapsed / period_ns + 1;
    start + Duration::from_nanos((k * period_ns) as u64)
}

/// The grid ticks that passed without running when a tick runs `lateness` after its grid
/// point: a tick a period or more late counts every period it overran (a 5 s SIGSTOP at
/// 100 Hz is 500 ticks, not one late catch-up).
pub fn missed_ticks(lateness: Duration, period: Duration) -> u64 {
    (lateness.as_nanos() / period.as_nanos().max(1)) as u64
}

/// Why a thread setting could not be applied.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ThreadSettingError {
    /// The kernel refused (usually `EPERM`: needs root, `CAP_SYS_NICE` or an `rtprio` limit).
    #[error("{what} refused by the kernel: {reason}")]
    Refused {
        /// The setting.
        what: String,
        /// errno as text.
        reason: String,
    },
    /// Not available on this platform.
    #[error("{0} is only available on Linux")]
    Unsupported(&'static str),
}

/// Makes the calling thread's timed waits expire within 1 µs of their deadline instead of the
/// default 50 µs "timer slack" the kernel may add to merge wake-ups.
pub fn tighten_timer_slack() -> Result<(), ThreadSettingError> {
    #[cfg(target_os = "linux")]
    {
        // SAFETY: prctl(PR_SET_TIMERSLACK) takes an integer argument and touches no memory.
        let rc = unsafe { libc::prctl(libc::PR_SET_TIMERSLACK, 1000 as libc::c_ulong, 0, 0, 0) };
        if rc != 0 {
            return Err(ThreadSettingError::Refused {
                what: "PR_SET_TIMERSLACK".into(),
                reason: std::io::Error::last_os_error().to_string(),
            });
        }
        Ok(())
    }
    #[cfg(not(target_os = "linux"))]
    Err(ThreadSettingError::Unsupported("PR_SET_TIMERSLACK"))
}

/// Puts the calling thread under `SCHED_FIFO` at `priority` (1-99). Threads it creates
/// afterwards inherit the policy, which is why the node calls it before it starts DDS.
pub fn set_fifo_priority(priority: u8) -> Result<(), ThreadSettingError> {
    #[cfg(target_os = "linux")]
    {
        let param = libc::sched_param {
            sched_priority: libc::c_int::from(priority),
        };
        // SAFETY: `param` is a valid sched_param that lives across the call; 0 = this thread.
        let rc = unsafe { libc::sched_setscheduler(0, libc::SCHED_FIFO, &param) };
        if rc != 0 {
            return Err(ThreadSettingError::Refused {
                what: format!("SCHED_FIFO priority {priority}"),
                reason: std::io::Error::last_os_error().to_string(),
            });
        }
        Ok(())
    }
    #[cfg(not(target_os = "linux"))]
    {
        let _ = priority;
        Err(ThreadSettingError::Unsupported("SCHED_FIFO"))
    }
}

/// Raises the calling thread one `SCHED_FIFO` priority above the one it inherited, when it
/// inherited `SCHED_FIFO` (from [`set_fifo_priority`] at start-up); returns the new priority,
/// or `None` when the thread runs under another policy or is at the top already (99).
///
/// Why: threads of one FIFO priority never preempt each other, so a simulation thread whose
/// tick is due would wait for RustDDS's event loop to end its pass (measured: a 100-patient ward
/// under one FIFO priority ran 20 and 100 ticks late in two 40-s runs where the normal scheduler
/// ran none). One level above, a due tick preempts the rest of the process, and everything
/// still preempts the machine's other work.
pub fn raise_fifo_above_inherited() -> Result<Option<u8>, ThreadSettingError> {
    #[cfg(target_os = "linux")]
    {
        // SAFETY: 0 = this thread; sched_getscheduler touches no memory.
        if unsafe { libc::sched_getscheduler(0) } != libc::SCHED_FIFO {
            return Ok(None);
        }
        let mut param = libc::sched_param { sched_priority: 0 };
        // SAFETY: `param` is a valid, writable sched_param; 0 = this thread.
        if unsafe { libc::sched_getparam(0, &mut param) } != 0 {
            return Err(ThreadSettingError::Refused {
                what: "sched_getparam".into(),
                reason: std::io::Error::last_os_error().to_string(),
            });
        }
        let Ok(inherited) = u8::try_from(param.sched_priority) else {
            return Ok(None);
        };
        if inherited >= 99 {
            return Ok(None);
        }
        set_fifo_priority(inherited + 1)?;
        Ok(Some(inherited + 1))
    }
    #[cfg(not(target_os = "linux"))]
    Ok(None)
}

/// Quantiles of how late a bare timed-wait loop wakes, µs: the floor under the node's
/// publication lateness on this machine, since the node's tick waits the same way.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct WakeupFigures {
    /// Waits measured.
    pub samples: usize,
    /// Median lateness, µs.
    pub p50_us: u32,
    /// 90th percentile, µs.
    pub p90_us: u32,
    /// 99th percentile, µs.
    pub p99_us: u32,
    /// Largest, µs.
    pub max_us: u32,
}

/// Runs `policy`'s wait on a `rate_hz` grid for `duration` on a fresh thread with the node's
/// timer slack, and reports how late each wake-up was. Nothing else runs in that loop, so the
/// figures are the operating system's (and hypervisor's) share of the node's jitter.
pub fn measure_wakeups(rate_hz: f64, duration: Duration, policy: WaitPolicy) -> WakeupFigures {
    let period = Duration::from_secs_f64(1.0 / rate_hz);
    let lateness_us = std::thread::spawn(move || {
        let _ = tighten_timer_slack();
        let (_keep, rx) = std::sync::mpsc::channel::<()>();
        let start = Instant::now();
        let mut late = Vec::new();
        let mut deadline = start + period;
        while deadline <= start + duration {
            let _ = policy.wait(&rx, deadline);
            let woke = Instant::now();
            late.push(
                woke.saturating_duration_since(deadline)
                    .as_micros()
                    .min(u32::MAX as u128) as u32,
            );
            deadline = next_on_grid(start, period, woke);
        }
        late
    })
    .join()
    .unwrap_or_default();
    let q = |p| super::stats::quantile_us(&lateness_us, p);
    WakeupFigures {
        samples: lateness_us.len(),
        p50_us: q(0.5),
        p90_us: q(0.9),
        p99_us: q(0.99),
        max_us: lateness_us.iter().copied().max().unwrap_or(0),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_stop_of_five_seconds_counts_five_hundred_missed_ticks_at_100_hz() {
        let period = Duration::from_millis(10);
        assert_eq!(missed_ticks(Duration::from_secs(5), period), 500);
        assert_eq!(
            missed_ticks(Duration::from_micros(9_999), period),
            0,
            "on time"
        );
        assert_eq!(missed_ticks(period, period), 1);
    }
    use std::sync::mpsc::channel;

    #[test]
    fn the_grid_skips_missed_ticks_and_never_returns_the_past() {
        let t0 = Instant::now();
        let p = Duration::from_millis(10);
        assert_eq!(next_on_grid(t0, p, t0), t0 + p);
        assert_eq!(
            next_on_grid(t0, p, t0 + Duration::from_micros(9_999)),
            t0 + p
        );
        assert_eq!(next_on_grid(t0, p, t0 + p), t0 + 2 * p);
        // 35 ms late: the next tick is at 40 ms, not 20 ms and 30 ms in a burst.
        assert_eq!(
            next_on_grid(t0, p, t0 + Duration::from_millis(35)),
            t0 + 4 * p
        );
    }

    #[test]
    fn a_wait_returns_at_the_deadline_or_with_the_message() {
        let (tx, rx) = channel::<u32>();
        for policy in [
            WaitPolicy::default(),
            WaitPolicy {
                spin: Duration::from_micros(500),
            },
        ] {
            let deadline = Instant::now() + Duration::from_millis(3);
            assert!(matches!(policy.wait(&rx, deadline), Wake::Deadline));
            assert!(Instant::now() >= deadline, "returned before its deadline");
            tx.send(7).unwrap();
            let far = Instant::now() + Duration::from_secs(3600);
            assert!(matches!(policy.wait(&rx, far), Wake::Message(7)));
        }
        drop(tx);
        assert!(matches!(
            WaitPolicy::default().wait(&rx, Instant::now() + Duration::from_secs(3600)),
            Wake::Disconnected
        ));
    }

    #[test]
    fn timer_slack_can_be_tightened_on_linux() {
        if cfg!(target_os = "linux") {
            std::thread::spawn(|| {
                // SAFETY: PR_GET_TIMERSLACK reads this thread's slack; no memory is touched.
                let get = || unsafe { libc::prctl(libc::PR_GET_TIMERSLACK, 0, 0, 0, 0) };
                tighten_timer_slack().unwrap();
                assert_eq!(get(), 1000);
            })
            .join()
            .unwrap();
        }
    }
}
