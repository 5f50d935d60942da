//! `cargo fuzz run parse_pomdp`: the `.pomdp` reader must never panic or allocate beyond its limits.
#![no_main]
use hri_pomdp::format::{ParseOptions, read_pomdp_str};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    if let Ok(model) = read_pomdp_str(&text, None, &ParseOptions::small()) {
        // A model that reads must write and read back.
        let again = read_pomdp_str(&model.to_pomdp_string(), None, &ParseOptions::default());
        assert!(again.is_ok());
    }
});
