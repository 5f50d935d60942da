//! The colour-models reader never panics, whatever the bytes.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        let _ = hri_vision::LabelModels::from_json(text, std::path::Path::new("fuzz.json"));
    }
});
