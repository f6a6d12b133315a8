//! Real-time scheduling for the thread that runs the control loop (Linux): the SCHED_FIFO
//! policy at a priority, so that other work cannot preempt the tick, and memory locked, so that
//! no page fault stalls it. Both need privileges (root, or CAP_SYS_NICE and CAP_IPC_LOCK); a
//! refusal is reported, never fatal to the caller's choice.

/// Why real-time scheduling was refused.
#[derive(Debug, thiserror::Error)]
#[error("{call} failed: {source} (needs root, or CAP_SYS_NICE / CAP_IPC_LOCK and an rtprio limit)")]
pub struct RealtimeError {
    /// The system call.
    pub call: &'static str,
    /// The OS error.
    pub source: std::io::Error,
}

/// Put the calling thread under SCHED_FIFO at `priority` (1–99) and lock the process's memory
/// (current and future pages).
#[cfg(target_os = "linux")]
pub fn make_current_thread_realtime(priority: i32) -> Result<(), RealtimeError> {
    let param = libc::sched_param {
        sched_priority: priority.clamp(1, 99),
    };
    // SAFETY: plain system calls on the calling thread with a valid, initialised argument.
    #[allow(unsafe_code)]
    let rc = unsafe { libc::sched_setscheduler(0, libc::SCHED_FIFO, &param) };
    if rc != 0 {
        return Err(RealtimeError {
            call: "sched_setscheduler(SCHED_FIFO)",
            source: std::io::Error::last_os_error(),
        });
    }
    // SAFETY: as above; mlockall takes flags only.
    #[allow(unsafe_code)]
    let rc = unsafe { libc::mlockall(libc::MCL_CURRENT | libc::MCL_FUTURE) };
    if rc != 0 {
        return Err(RealtimeError {
            call: "mlockall",
            source: std::io::Error::last_os_error(),
        });
    }
    Ok(())
}

/// Real-time scheduling is implemented for Linux only.
#[cfg(not(target_os = "linux"))]
pub fn make_current_thread_realtime(_priority: i32) -> Result<(), RealtimeError> {
    Err(RealtimeError {
        call: "sched_setscheduler",
        source: std::io::Error::new(std::io::ErrorKind::Unsupported, "not Linux"),
    })
}
