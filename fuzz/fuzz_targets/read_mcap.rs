//! `cargo fuzz run read_mcap`: reading any bytes as a run's MCAP file must not panic, and a recording
//! read from them must write again.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(rec) = hri_ros2::mcap_file::read_mcap_from(data, std::path::Path::new("fuzz.mcap")) {
        let mut out = Vec::new();
        assert!(rec.write_to(&mut out).is_ok());
    }
});
