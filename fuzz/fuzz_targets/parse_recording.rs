//! `cargo fuzz run parse_recording`: the recording reader must never panic, and what it reads writes back to
//! text that reads to the same recording.
#![no_main]
use std::path::Path;

use hri_bus::Recording;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    if let Ok(rec) = Recording::parse(&text, Path::new("fuzz.jsonl")) {
        let mut out = Vec::new();
        if rec.write_to(&mut out).is_ok() {
            let again = Recording::parse(&String::from_utf8_lossy(&out), Path::new("fuzz.jsonl"));
            assert!(again.is_ok_and(|r| r == rec));
        }
    }
});
