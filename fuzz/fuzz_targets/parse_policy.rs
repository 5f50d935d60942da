//! `cargo fuzz run parse_policy`: the `.policy` XML reader must never panic.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    let _ = hri_pomdp::format::read_policy_xml(&text, None);
});
