//! A task file through the parser and every static check (`eda_task::check`: validation, the
//! model and tools, every phase's controller and trajectories). Errors are fine; a panic, an
//! abort or unbounded memory is a bug.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|bytes: &[u8]| {
    let Ok(text) = std::str::from_utf8(bytes) else {
        return;
    };
    if let Ok(spec) = eda_task::TaskSpec::from_toml(text, "fuzz.toml") {
        let _ = eda_task::check(&spec);
    }
});
