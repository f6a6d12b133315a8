//! A calibration log (eda's own or another controller's CSV) of a short task: read, checked
//! against the task, replayed (`fuzz/bodies.rs`). Errors are fine; a panic or an abort is a bug.
#![no_main]

#[path = "../bodies.rs"]
mod bodies;

use libfuzzer_sys::fuzz_target;

fuzz_target!(|bytes: &[u8]| {
    static TASK: std::sync::OnceLock<eda_sim::TaskSpec> = std::sync::OnceLock::new();
    let Ok(text) = std::str::from_utf8(bytes) else {
        return;
    };
    bodies::calibration_log(TASK.get_or_init(bodies::task), text);
});
