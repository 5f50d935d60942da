//! `cargo fuzz run parse_world`: the world-file reader must never panic, whatever the text (its map paths
//! resolve beside the repository's `worlds/`, so inputs may load the real office).
#![no_main]
use std::path::Path;

use hri_sim::World;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    let path = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../worlds/fuzz.yaml"));
    let _ = World::parse(&text, path, 1);
});
