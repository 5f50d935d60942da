//! Corners, pyramidal Lucas-Kanade and moving clusters on the real OpenCV sample frames of the data root (testdata/, or $HRI_DATA).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::PathBuf;

use hri_vision::*;

fn samples() -> PathBuf {
    hri_data::test_file("vision-data/opencv-samples")
}

#[test]
fn tracking_a_frame_onto_itself_stays_put_and_a_shifted_copy_moves_by_the_shift() {
    let a = Grey::read(&samples().join("basketball1.png")).unwrap();
    let pts = good_features(&a, &CornerParams::default());
    assert_eq!(pts.len(), 300);
    let same = track(&a, &a, &pts, &LkParams::default()).unwrap();
    assert!(same.iter().all(|t| t.found && (t.next[0] - 0.0).is_finite()));
    assert!(
        same.iter()
            .zip(&pts)
            .all(|(t, p)| (t.next[0] - p[0]).abs() < 1e-3 && (t.next[1] - p[1]).abs() < 1e-3)
    );
    // Shift by 3 columns and 2 rows (whole pixels: exact).
    let (w, h) = (a.width, a.height);
    let shifted = Grey {
        width: w,
        height: h,
        data: (0..w * h)
            .map(|i| a.data[(i / w).saturating_sub(2).min(h - 1) * w + (i % w).saturating_sub(3)])
            .collect(),
    };
    let moved = track(&a, &shifted, &pts, &LkParams::default()).unwrap();
    let inner: Vec<_> = moved
        .iter()
        .zip(&pts)
        .filter(|(t, p)| {
            t.found && p[0] > 30.0 && p[1] > 30.0 && p[0] < w as f32 - 30.0 && p[1] < h as f32 - 30.0
        })
        .collect();
    assert!(inner.len() > 200);
    let close = inner
        .iter()
        .filter(|(t, p)| (t.next[0] - p[0] - 3.0).abs() < 0.1 && (t.next[1] - p[1] - 2.0).abs() < 0.1);
    assert!(close.count() as f64 > 0.95 * inner.len() as f64);
}

#[test]
fn the_forward_backward_check_drops_points_that_cannot_be_followed() {
    let a = Grey::read(&samples().join("basketball1.png")).unwrap();
    let noise = Grey {
        width: a.width,
        height: a.height,
        data: (0..a.data.len()).map(|i| ((i.wrapping_mul(2_654_435_761) >> 7) % 256) as f32).collect(),
    };
    let pts = good_features(&a, &CornerParams::default());
    let t = track(&a, &noise, &pts, &LkParams::default()).unwrap();
    let kept = t.iter().filter(|t| t.found).count();
    assert!(kept < pts.len() / 5, "{kept} of {} kept onto noise", pts.len());
    let small = Grey { width: 10, height: 10, data: vec![0.0; 100] };
    assert!(track(&a, &small, &pts, &LkParams::default()).unwrap_err().to_string().contains("differs"));
    assert!(
        track(&a, &a, &pts, &LkParams { window: 20, ..LkParams::default() })
            .unwrap_err()
            .to_string()
            .contains("window")
    );
}

#[test]
fn the_people_walking_in_vtest_form_moving_clusters_and_the_background_does_not() {
    let frame = |i: u32| Grey::read(&samples().join(format!("vtest_frames/frame_{i:04}.jpg"))).unwrap();
    let first = frame(0);
    let params = LkParams::default();
    let start = good_features(&first, &CornerParams { max_corners: 600, ..CornerParams::default() });
    let mut pts = start.clone();
    let mut alive = vec![true; pts.len()];
    let mut prev = Pyramid::new(&first, &params);
    for i in 1..=10 {
        let next = Pyramid::new(&frame(i), &params);
        for (k, t) in track_pyramids(&prev, &next, &pts, &params).into_iter().enumerate() {
            alive[k] &= t.found;
            pts[k] = t.next;
        }
        prev = next;
    }
    let (s, e): (Vec<[f32; 2]>, Vec<[f32; 2]>) =
        (0..pts.len()).filter(|&k| alive[k]).map(|k| (start[k], pts[k])).unzip();
    let clusters = moving_clusters(&s, &e, 10, &ClusterParams::default());
    assert!(!clusters.is_empty(), "no moving cluster");
    let moving: usize = clusters.iter().map(|c| c.tracks.len()).sum();
    // Most tracked points are static background, and no cluster is in the sky band at the top.
    assert!(moving * 5 < s.len(), "{moving} of {}", s.len());
    assert!(clusters.iter().all(|c| c.region[3] > first.height as f32 * 0.1));
    assert!(clusters.iter().all(|c| (c.velocity[0].powi(2) + c.velocity[1].powi(2)).sqrt() > 0.5));
}
