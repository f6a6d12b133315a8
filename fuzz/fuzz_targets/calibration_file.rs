//! A calibration file: parsed, applied and validated (`fuzz/bodies.rs`). Errors are fine; a
//! panic or an abort is a bug.
#![no_main]

#[path = "../bodies.rs"]
mod bodies;

use libfuzzer_sys::fuzz_target;

fuzz_target!(|bytes: &[u8]| {
    if let Ok(text) = std::str::from_utf8(bytes) {
        bodies::calibration_file(text);
    }
});
