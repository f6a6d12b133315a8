//! A task file through the parser and every check a back end makes before it runs
//! (`eda_sim::PreparedTask::new` for a network robot: validation, the model and tools, every
//! DMP term, every phase's controller and trajectories, every phase's loop). Errors are fine; a
//! panic, an abort or unbounded memory is a bug.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|bytes: &[u8]| {
    let Ok(text) = std::str::from_utf8(bytes) else {
        return;
    };
    if let Ok(spec) = eda_sim::TaskSpec::from_toml(text, "fuzz.toml") {
        let _ = eda_sim::PreparedTask::new(spec, eda_task::Backend::NETWORK);
    }
});
