//! The open-file budget of a process that hosts many ROS nodes (a ward, a ward monitor).
//!
//! Why this exists: RustDDS gives every DataReader and DataWriter status channel a socket pair,
//! so each node costs tens of file descriptors, and a process runs out of them long before it
//! runs out of CPU or memory. Measured on RustDDS 0.15.1 (`ls /proc/PID/fd | wc -l`, after
//! start-up, 1 and 40 patients): a `cohort` patient costs 88 descriptors, an `hrv` monitor's
//! patient 60, and the process itself about 195 and 165 (the participant's sockets and polls).
//! The common default soft limit of 1024 (`ulimit -n`) would stop a ward at about ten patients,
//! with `Too many open files` in the middle of start-up. So before creating anything a ward
//! raises its soft limit as far as it needs (never past the hard limit, which only root or the
//! service manager can raise) and refuses to start, naming the figures, if even the hard limit
//! is too low.

/// Descriptors one `cohort` patient holds (measured 88; rounded up for the recorder's and the
/// live streams' few extra files).
pub const PER_WARD_PATIENT: u64 = 96;

/// Descriptors one patient of the `hrv` ward monitor holds (measured 60).
pub const PER_MONITOR_PATIENT: u64 = 64;

/// Descriptors of the process apart from its patients (measured 165-195: the participant's
/// sockets, polls, the log and a recording), with room to spare.
pub const BASE: u64 = 256;

/// The soft limit could not be raised far enough. Nothing was started.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum OpenFilesError {
    /// Even the hard limit is below what the patients need.
    #[error(
        "{patients} patients need about {needed} open files ({per_patient} per patient: RustDDS \
         holds a socket pair for every reader's and writer's status channel, plus {BASE} for \
         the process), but this process may open at most {hard} (the hard RLIMIT_NOFILE, \
         `ulimit -Hn`). Raise it (as root: `ulimit -Hn {needed}`; under systemd: \
         LimitNOFILE={needed}) or split the cohort over processes of at most {fit} patients \
         each (--patients A..B)",
        fit = hard.saturating_sub(BASE) / per_patient
    )]
    HardLimit {
        /// The patients asked for.
        patients: u64,
        /// Descriptors they need, by the figures above.
        needed: u64,
        /// Descriptors per patient used for `needed`.
        per_patient: u64,
        /// The process's hard limit.
        hard: u64,
    },
    /// `getrlimit`/`setrlimit` failed.
    #[error("cannot {what} the open-file limit (RLIMIT_NOFILE): {reason}")]
    System {
        /// `read` or `raise`.
        what: &'static str,
        /// The OS's error.
        reason: String,
    },
}

/// The open-file limits after [`reserve`]: what they were and what they are.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct OpenFiles {
    /// Descriptors the patients need.
    pub needed: u64,
    /// The soft limit before.
    pub soft_before: u64,
    /// The soft limit now (equal to `soft_before` when it was already enough).
    pub soft: u64,
    /// The hard limit.
    pub hard: u64,
}

/// Descriptors `patients` patients at `per_patient` each need, with the process's own.
pub fn needed(patients: u64, per_patient: u64) -> u64 {
    BASE.saturating_add(patients.saturating_mul(per_patient))
}

/// The soft limit to set for `needed` descriptors, given the current `soft` and `hard` limits:
/// unchanged when enough, else `needed`; an error when `hard` is below `needed`.
pub fn plan(
    patients: u64,
    per_patient: u64,
    soft: u64,
    hard: u64,
) -> Result<OpenFiles, OpenFilesError> {
    let needed = needed(patients, per_patient);
    if needed > hard {
        return Err(OpenFilesError::HardLimit {
            patients,
            needed,
            per_patient,
            hard,
        });
    }
    Ok(OpenFiles {
        needed,
        soft_before: soft,
        soft: soft.max(needed),
        hard,
    })
}

/// Makes room for `patients` patients at `per_patient` descriptors each: raises this process's
/// soft `RLIMIT_NOFILE` to what they need if it is lower, or refuses if the hard limit is.
pub fn reserve(patients: usize, per_patient: u64) -> Result<OpenFiles, OpenFilesError> {
    let mut limit = libc::rlimit {
        rlim_cur: 0,
        rlim_max: 0,
    };
    // SAFETY: getrlimit writes the struct it is given; the pointer is to a live local.
    if unsafe { libc::getrlimit(libc::RLIMIT_NOFILE, &mut limit) } != 0 {
        return Err(OpenFilesError::System {
            what: "read",
            reason: std::io::Error::last_os_error().to_string(),
        });
    }
    let planned = plan(patients as u64, per_patient, limit.rlim_cur, limit.rlim_max)?;
    if planned.soft != planned.soft_before {
        let raised = libc::rlimit {
            rlim_cur: planned.soft,
            rlim_max: limit.rlim_max,
        };
        // SAFETY: setrlimit reads the struct it is given; the pointer is to a live local.
        if unsafe { libc::setrlimit(libc::RLIMIT_NOFILE, &raised) } != 0 {
            return Err(OpenFilesError::System {
                what: "raise",
                reason: std::io::Error::last_os_error().to_string(),
            });
        }
        log::info!(
            "open-file limit raised from {} to {} for {patients} patients (hard limit {})",
            planned.soft_before,
            planned.soft,
            planned.hard
        );
    }
    Ok(planned)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn enough_leaves_the_soft_limit_alone() {
        let p = plan(10, PER_WARD_PATIENT, 20_000, 20_000).unwrap();
        assert_eq!(p.needed, BASE + 10 * PER_WARD_PATIENT);
        assert_eq!(p.soft, 20_000);
    }

    #[test]
    fn a_low_soft_limit_is_raised_to_the_need_only() {
        let p = plan(100, PER_WARD_PATIENT, 1024, 1_048_576).unwrap();
        assert_eq!(p.soft, BASE + 100 * PER_WARD_PATIENT);
        assert_eq!(p.soft_before, 1024);
    }

    #[test]
    fn a_hard_limit_below_the_need_is_refused_with_the_figures() {
        let e = plan(500, PER_WARD_PATIENT, 1024, 20_000).unwrap_err();
        let text = e.to_string();
        assert!(text.starts_with("500 patients need about 48256 open files (96 per patient"));
        assert!(text.contains("at most 20000"));
        assert!(text.contains("processes of at most 205 patients each"));
    }
}
