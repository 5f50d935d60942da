//! Felzenszwalb segmentation on a real colour still (OpenCV's smarties.png): scikit-image 0.26's segment counts (recorded by
//! scripts/vision-reference on the same PNG) as regression anchors, and error handling.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use hri_vision::*;

#[test]
fn smarties_segments_as_scikit_image_does() {
    let path = hri_data::test_file("vision-data/opencv-samples/smarties.png");
    let frame = Frame::read(&path).unwrap();
    // skimage.segmentation.felzenszwalb(rgb, scale, sigma=0.8, min_size): 126 and 50 segments.
    for (scale, min_size, expected) in [(100.0, 50, 126), (300.0, 100, 50)] {
        let s = felzenszwalb(&frame, &SegmentParams { scale, sigma: 0.8, min_size }).unwrap();
        assert_eq!(s.count, expected, "scale {scale}");
        assert!(s.labels.iter().all(|&l| (l as usize) < s.count));
        // Every segment but possibly a few stragglers at the min-size pass has min_size pixels.
        let mut sizes = vec![0usize; s.count];
        s.labels.iter().for_each(|&l| sizes[l as usize] += 1);
        assert!(sizes.iter().all(|&n| n >= min_size), "{:?}", sizes.iter().min());
    }
    assert!(adjusted_rand_index(&[0, 1], &[0]).is_err());
}
