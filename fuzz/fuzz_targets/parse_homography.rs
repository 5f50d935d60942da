//! The OpenCV FileStorage homography reader never panics, and what it reads writes back to the same matrix.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        let path = std::path::Path::new("fuzz.xml");
        if let Ok(h) = hri_vision::Homography::parse_opencv_xml(text, path) {
            let back = hri_vision::Homography::parse_opencv_xml(&h.to_opencv_xml("H"), path);
            assert_eq!(back.ok(), Some(h));
        }
    }
});
