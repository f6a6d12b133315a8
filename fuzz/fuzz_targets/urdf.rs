//! A URDF through the loader (XML, links, joints, the tree, the chain). Errors are fine; a
//! panic, a stack overflow or an abort is a bug.
#![no_main]

use eda::model::UrdfOptions;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|bytes: &[u8]| {
    let Ok(text) = std::str::from_utf8(bytes) else {
        return;
    };
    let _ = eda::Model::from_urdf_str(text, "fuzz.urdf", &UrdfOptions::default());
});
