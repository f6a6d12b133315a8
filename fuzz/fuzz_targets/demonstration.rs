//! A demonstration CSV through the loader, preprocessing (resampling, differences, smoothing)
//! and learning a DMP. Errors are fine; a panic or an abort is a bug.
#![no_main]

use eda::dmp::{Demonstration, Dmp, DmpConfig, Preprocess};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|bytes: &[u8]| {
    let Ok(text) = std::str::from_utf8(bytes) else {
        return;
    };
    let Ok(demo) = Demonstration::from_csv_str(text, "fuzz.csv") else {
        return;
    };
    let options = Preprocess {
        smooth_window_s: Some(0.05),
        ..Default::default()
    };
    if let Ok(pre) = demo.preprocess(&options) {
        let config = DmpConfig {
            n_basis: 10.min(pre.len()).max(2),
            ..Default::default()
        };
        let _ = Dmp::learn(&pre, &config);
    }
});
