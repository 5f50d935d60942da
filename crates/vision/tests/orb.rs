//! ORB on the real graf1 / graf3 pair of the data root (the Oxford affine data's 40-degree viewpoint change),
//! scored through the homography shipped with it.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::PathBuf;

use hri_vision::orb::{match_precision, repeatability};
use hri_vision::*;

fn samples() -> PathBuf {
    hri_data::test_file("vision-data/opencv-samples")
}

#[test]
fn graf1_to_graf3_matches_land_where_the_homography_says() {
    let (g1, g3) = (
        Grey::read(&samples().join("graf1.png")).unwrap(),
        Grey::read(&samples().join("graf3.png")).unwrap(),
    );
    let h = Homography::read_opencv_xml(&samples().join("H1to3p.xml")).unwrap();
    let p = OrbParams::default();
    let (o1, o3) = (Orb::detect(&g1, &p).unwrap(), Orb::detect(&g3, &p).unwrap());
    // 500 wanted; more only when responses tie at the cut.
    assert!((500..520).contains(&o1.keypoints.len()), "{}", o1.keypoints.len());
    assert_eq!(o1.keypoints.len(), o1.descriptors.len());
    assert!(o1.keypoints.iter().all(|k| (0.0..360.0).contains(&k.angle) && k.level < 8));
    let rep = repeatability(&o1.keypoints, &o3.keypoints, &h, g3.width, g3.height, 3.0);
    let m = match_descriptors(&o1.descriptors, &o3.descriptors, true);
    let precision = match_precision(&o1.keypoints, &o3.keypoints, &m, &h, 3.0);
    // OpenCV 5.1's ORB on the same pair: repeatability 0.72, 172 cross-checked matches at precision 0.57.
    assert!(rep > 0.6, "repeatability {rep}");
    assert!(m.len() > 120 && precision > 0.45, "{} matches at precision {precision}", m.len());
    // A wrong homography (graf1 onto itself) must score far worse: the test can fail.
    let identity = Homography([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]);
    assert!(match_precision(&o1.keypoints, &o3.keypoints, &m, &identity, 3.0) < 0.1);
}
