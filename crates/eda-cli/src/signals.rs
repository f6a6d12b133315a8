//! SIGINT and SIGTERM (and SIGHUP): every command stops on them.
//!
//! The handlers are installed when `eda` starts, and the command runs on a worker thread while
//! the main thread watches for a signal. Commands that have something to keep (run, reproduce,
//! tune, calibrate, sim-robot) see the stop flag, stop within a tick or a candidate, write
//! what they finished and return [`crate::Failure::Interrupted`]. The others (check, learn,
//! sensitivity, model, plot, …) have nothing to keep and end at once. Either way the exit code
//! is 128 + the signal's number: 130 for SIGINT, 143 for SIGTERM. A second signal ends the
//! process at once.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, OnceLock};
use std::time::Duration;

/// The signals that stop a command.
#[cfg(unix)]
const SIGNALS: [i32; 3] = [
    signal_hook::consts::SIGINT,
    signal_hook::consts::SIGTERM,
    signal_hook::consts::SIGHUP,
];
#[cfg(not(unix))]
const SIGNALS: [i32; 2] = [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM];

struct Stop {
    flag: Arc<AtomicBool>,
    signal: Arc<AtomicUsize>,
}

fn stop() -> &'static Stop {
    static STOP: OnceLock<Stop> = OnceLock::new();
    STOP.get_or_init(|| Stop {
        flag: Arc::new(AtomicBool::new(false)),
        signal: Arc::new(AtomicUsize::new(0)),
    })
}

/// Install the handlers (once, before the command starts). A second signal, with the flag
/// already set, ends the process with 128 + its number.
pub fn install() {
    let s = stop();
    for sig in SIGNALS {
        // the order matters: the conditional exit sees the flag as the first signal left it
        let _ = signal_hook::flag::register_conditional_shutdown(sig, 128 + sig, s.flag.clone());
        let _ = signal_hook::flag::register_usize(sig, s.signal.clone(), sig as usize);
        let _ = signal_hook::flag::register(sig, s.flag.clone());
    }
}

/// The stop flag the signals set: a run that sees it stops before its next tick.
pub fn flag() -> Arc<AtomicBool> {
    stop().flag.clone()
}

/// Whether a signal arrived.
pub fn received() -> bool {
    stop().flag.load(Ordering::SeqCst)
}

/// The exit code of a command stopped by a signal: 128 + its number (130 when none arrived,
/// as for SIGINT).
pub fn exit_code() -> u8 {
    match stop().signal.load(Ordering::SeqCst) {
        0 => 130,
        sig => (128 + sig).min(255) as u8,
    }
}

/// The signal's name, for the message.
pub fn name() -> &'static str {
    match stop().signal.load(Ordering::SeqCst) as i32 {
        signal_hook::consts::SIGTERM => "SIGTERM",
        #[cfg(unix)]
        signal_hook::consts::SIGHUP => "SIGHUP",
        _ => "SIGINT",
    }
}

/// Run `work` on a worker thread; when a signal arrives and the command is not `cooperative`,
/// return `None` at once (within 20 ms), leaving the worker to end with the process.
pub fn watch<T: Send + 'static>(
    cooperative: bool,
    work: impl FnOnce() -> T + Send + 'static,
) -> Option<T> {
    let worker = std::thread::Builder::new()
        .name("eda".into())
        // as the main thread's: task files and URDFs are parsed on it
        .stack_size(16 << 20)
        .spawn(work)
        .expect("a thread for the command");
    loop {
        if worker.is_finished() {
            return Some(match worker.join() {
                Ok(v) => v,
                Err(panic) => std::panic::resume_unwind(panic),
            });
        }
        if received() && !cooperative {
            return None;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}
