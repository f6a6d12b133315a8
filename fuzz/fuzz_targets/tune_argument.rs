//! A tune argument (a varied key and its range, an objective, a constraint), the key set on a
//! task that is then parsed and validated (`fuzz/bodies.rs`). Errors are fine; a panic or an
//! abort is a bug.
#![no_main]

#[path = "../bodies.rs"]
mod bodies;

use libfuzzer_sys::fuzz_target;

fuzz_target!(|bytes: &[u8]| {
    static TASK: std::sync::OnceLock<toml::Value> = std::sync::OnceLock::new();
    let Ok(arg) = std::str::from_utf8(bytes) else {
        return;
    };
    let task = TASK.get_or_init(|| toml::Value::try_from(bodies::task()).expect("as TOML"));
    bodies::tune_argument(task, arg);
});
