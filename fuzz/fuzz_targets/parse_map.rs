//! `cargo fuzz run parse_map`: the map YAML, layout and image readers must never panic.
#![no_main]
use std::path::Path;

use hri_nav::{MapLayout, OccupancyGrid, map_file};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    let _ = map_file::parse_metadata(&text, Path::new("fuzz.yaml"));
    let _ = MapLayout::parse(&text, Path::new("fuzz.yaml"));
    if let Ok(grid) = OccupancyGrid::free(1, 1, 1.0) {
        let meta = map_file::saver_metadata(&grid, "fuzz.pgm");
        if let Ok(grid) = map_file::grid_from_image(&meta, data, Path::new("fuzz.pgm")) {
            // A decoded map must encode and decode to itself.
            let again = map_file::grid_from_image(&meta, &map_file::encode_pgm(&grid), Path::new("fuzz.pgm"));
            assert!(again.is_ok_and(|g| g.data() == grid.data()));
        }
    }
});
