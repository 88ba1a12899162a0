//! The simulation threads: a small fixed pool that steps any number of [`Driver`]s (patients)
//! on one shared deadline order, and applies each patient's commands between two of its steps.
//!
//! Why a pool and not a thread per patient: a ward of a hundred patients would be a hundred
//! threads each waking a hundred times a second. Here every idle patient sits in one heap keyed
//! by its next deadline; a pool thread takes the earliest one that is due, runs its tick with
//! no lock held, and puts it back with its new deadline. A command (a service request, a
//! parameter change) for a patient is queued and wakes one thread, which applies it as soon as
//! that patient is not being stepped. So nothing one patient does (a slow subscriber, a burst
//! of service calls, a long catch-up) holds the others while another pool thread is free, and
//! no patient is ever stepped by two threads at once.
//!
//! The single-patient node is a pool of one thread and one patient: the same loop.

use std::cmp::Reverse;
use std::collections::{BinaryHeap, VecDeque};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::time::Instant;

use crate::ports::Outputs;

use super::driver::{Command, Driver};
use super::host::{CreateError, Part};
use super::realtime::{self, WaitPolicy};

/// One patient: its driver and where its messages go.
pub struct Patient {
    /// The patient's simulation and timing.
    pub driver: Driver,
    /// Its publishers and recorder.
    pub outputs: Box<dyn Outputs + Send>,
}

/// A patient in its slot: `None` while a pool thread works on it.
struct Slot {
    patient: Option<Patient>,
    /// The deadline its current heap entry was pushed with (older entries are stale).
    deadline: Instant,
}

struct State {
    slots: Vec<Slot>,
    /// (deadline, patient) of idle patients; stale entries are skipped.
    due: BinaryHeap<Reverse<(Instant, usize)>>,
    commands: VecDeque<(usize, Command)>,
    stopping: bool,
}

struct Shared {
    state: Mutex<State>,
    wake: Condvar,
    /// Commands queued: read without the lock by a thread busy-waiting for a deadline.
    queued: AtomicUsize,
}

impl Shared {
    fn lock(&self) -> MutexGuard<'_, State> {
        self.state
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner())
    }
}

/// The pool's simulation loop has stopped; the command was not delivered.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("the simulation has stopped")]
pub struct PoolStopped;

/// Sends commands to one patient of a pool.
#[derive(Clone)]
pub struct CommandSender {
    patient: usize,
    shared: Arc<Shared>,
}

impl CommandSender {
    /// Queues `command` for the patient; a pool thread applies it between two steps.
    pub fn send(&self, command: Command) -> Result<(), PoolStopped> {
        let mut state = self.shared.lock();
        if state.stopping {
            return Err(PoolStopped);
        }
        state.commands.push_back((self.patient, command));
        self.shared.queued.fetch_add(1, Ordering::Release);
        drop(state);
        self.shared.wake.notify_one();
        Ok(())
    }
}

/// Patients waiting to be stepped, and the senders of their commands.
pub struct SimPool {
    shared: Arc<Shared>,
}

/// What a pool thread does next.
enum Next {
    Stop,
    Command(usize, Command, Patient),
    Tick(usize, Patient),
    /// Sleep until this instant (or a command).
    WaitUntil(Instant),
    WaitForever,
}

impl SimPool {
    /// A pool with room for `patients` patients, numbered from 0. Senders can be handed out at
    /// once (a patient's ROS side needs its sender before the patient exists); a command for a
    /// patient not yet [inserted](SimPool::insert) waits for it.
    pub fn new(patients: usize) -> SimPool {
        let now = Instant::now();
        let slots = (0..patients)
            .map(|_| Slot {
                patient: None,
                deadline: now,
            })
            .collect();
        SimPool {
            shared: Arc::new(Shared {
                state: Mutex::new(State {
                    slots,
                    due: BinaryHeap::with_capacity(patients * 2),
                    commands: VecDeque::new(),
                    stopping: false,
                }),
                wake: Condvar::new(),
                queued: AtomicUsize::new(0),
            }),
        }
    }

    /// Places patient `index` in the pool, due at its driver's first deadline.
    ///
    /// # Panics
    /// If `index` is not below the capacity given to [`SimPool::new`].
    pub fn insert(&self, index: usize, patient: Patient) {
        put_back(&mut self.shared.lock(), index, patient);
        self.shared.wake.notify_one();
    }

    /// Sends commands to patient `index`.
    pub fn sender(&self, index: usize) -> CommandSender {
        CommandSender {
            patient: index,
            shared: Arc::clone(&self.shared),
        }
    }

    /// Starts `threads` simulation threads (at least one) waiting with `policy`; the part's
    /// report is every patient, handed back once all threads have stopped.
    pub fn start(
        self,
        threads: usize,
        policy: WaitPolicy,
    ) -> Result<Part<Vec<Patient>>, CreateError> {
        let threads = threads.max(1);
        let stopper = Arc::clone(&self.shared);
        let mut helpers = Vec::with_capacity(threads - 1);
        for k in 1..threads {
            let shared = Arc::clone(&self.shared);
            let handle = std::thread::Builder::new()
                .name(format!("sh_cardio-sim{k}"))
                .spawn(move || work(&shared, policy))
                .map_err(super::host::create_err("a simulation thread"))?;
            helpers.push(handle);
        }
        let shared = self.shared;
        Part::thread(
            "sh_cardio-sim",
            move || {
                stopper.lock().stopping = true;
                stopper.wake.notify_all();
            },
            move || {
                work(&shared, policy);
                for helper in helpers {
                    let _ = helper.join();
                }
                let mut state = shared.lock();
                state
                    .slots
                    .iter_mut()
                    .filter_map(|slot| slot.patient.take())
                    .collect()
            },
        )
    }
}

/// One pool thread's loop, until the pool stops.
fn work(shared: &Shared, policy: WaitPolicy) {
    if let Err(e) = realtime::tighten_timer_slack() {
        log::debug!("timer slack left at the default: {e}");
    }
    match realtime::raise_fifo_above_inherited() {
        Ok(Some(priority)) => log::debug!("simulation thread at SCHED_FIFO priority {priority}"),
        Ok(None) => {}
        Err(e) => log::warn!("simulation thread left at the process's priority: {e}"),
    }
    let mut state = shared.lock();
    loop {
        match next(&mut state, Instant::now()) {
            Next::Stop => break,
            Next::Command(index, command, mut patient) => {
                shared.queued.fetch_sub(1, Ordering::Release);
                drop(state);
                let out: &mut dyn Outputs = patient.outputs.as_mut();
                patient.driver.apply(command, Instant::now(), out);
                state = shared.lock();
                put_back(&mut state, index, patient);
            }
            Next::Tick(index, mut patient) => {
                drop(state);
                let out: &mut dyn Outputs = patient.outputs.as_mut();
                patient.driver.on_wake(Instant::now(), out);
                state = shared.lock();
                put_back(&mut state, index, patient);
            }
            Next::WaitUntil(deadline) => {
                let now = Instant::now();
                let sleep_until = deadline.checked_sub(policy.spin).unwrap_or(deadline);
                if sleep_until > now {
                    state = shared
                        .wake
                        .wait_timeout(state, sleep_until - now)
                        .unwrap_or_else(|poisoned| poisoned.into_inner())
                        .0;
                } else {
                    // The last stretch: busy-wait without the lock, watching for commands.
                    drop(state);
                    while Instant::now() < deadline && shared.queued.load(Ordering::Acquire) == 0 {
                        std::hint::spin_loop();
                    }
                    state = shared.lock();
                }
            }
            Next::WaitForever => {
                state = shared
                    .wake
                    .wait(state)
                    .unwrap_or_else(|poisoned| poisoned.into_inner());
            }
        }
    }
}

/// Returns a patient to its slot with a heap entry for its next deadline.
fn put_back(state: &mut State, index: usize, patient: Patient) {
    let deadline = patient.driver.next_deadline();
    state.slots[index] = Slot {
        patient: Some(patient),
        deadline,
    };
    state.due.push(Reverse((deadline, index)));
}

/// The pool's decision at `now`: a command for an idle patient first (commands are rare and
/// a service caller waits for them), then the earliest due tick, else how long to wait.
fn next(state: &mut State, now: Instant) -> Next {
    if state.stopping {
        return Next::Stop;
    }
    let idle = |state: &State, index: usize| state.slots[index].patient.is_some();
    if let Some(position) = state.commands.iter().position(|(i, _)| idle(state, *i)) {
        let (index, command) = state.commands.remove(position).expect("position found");
        let patient = state.slots[index].patient.take().expect("idle");
        return Next::Command(index, command, patient);
    }
    while let Some(&Reverse((deadline, index))) = state.due.peek() {
        let slot = &state.slots[index];
        if slot.patient.is_none() || slot.deadline != deadline {
            state.due.pop(); // stale: the patient is busy, or was put back with a new deadline
            continue;
        }
        if deadline > now {
            return Next::WaitUntil(deadline);
        }
        state.due.pop();
        let patient = state.slots[index].patient.take().expect("idle");
        return Next::Tick(index, patient);
    }
    Next::WaitForever
}
