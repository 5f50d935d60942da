//! Teaching by motion: the person pushes the target across the camera's view and the robot learns it from
//! the motion alone (its mask scored against the renderer's label, its size from the image geometry), on
//! the office and on a real SLAM map where the robot starts half a metre from a table; there the old
//! labelled view fails and the robot taught by motion finds the target.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::Path;

use hri_runtime::mission::{MissionParams, run_mission};
use hri_runtime::perception::{TeachMethod, TeachParams, teach};
use hri_sim::camera::Camera;
use hri_sim::{World, WorldFile};

/// The small house over its SLAM map (the map through the data root, as every test finds its data).
fn small_house(seed: u64) -> World {
    let path = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../worlds/small-house.yaml"));
    let mut file: WorldFile = serde_saphyr::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    file.map = hri_data::test_file("maps/small-house/map.yaml");
    World::build(&file, path, seed).unwrap()
}

#[test]
fn the_target_is_learned_from_its_motion_with_its_size_from_the_image_on_the_office_and_a_slam_map() {
    let cam = Camera::default();
    let params = TeachParams::default();
    for (name, world) in [
        ("office 1", World::office(1).unwrap()),
        ("office 4", World::office(4).unwrap()),
        ("small house", small_house(1)),
    ] {
        let t = teach(&world, &cam, &params, 3).unwrap();
        let r = &t.report;
        let truth = world.target_object();
        assert_eq!(r.method, "motion");
        assert_eq!(r.frames, 10);
        let iou = r.mask_iou.unwrap();
        assert!(iou > 0.9, "{name}: mask IoU {iou}");
        assert!((r.radius_m - truth.radius).abs() < 0.15 * truth.radius, "{name}: radius {}", r.radius_m);
        assert!((r.height_m - truth.height).abs() < 0.1 * truth.height, "{name}: height {}", r.height_m);
        assert_eq!(
            (t.target.radius, t.target.height),
            (r.radius_m, r.height_m),
            "the size used is the measured one"
        );
        // The same seed teaches the same.
        let again = teach(&world, &cam, &params, 3).unwrap();
        assert_eq!(again.report, t.report);
        assert_eq!(again.view, t.view);
    }
    // Half a metre from the table, the old labelled view 1 m ahead shows the table, not the box.
    let labelled = TeachParams { method: TeachMethod::LabelledView, ..TeachParams::default() };
    let w = small_house(1);
    let shown = teach(&w, &cam, &labelled, 3).unwrap();
    assert!(shown.report.mask_pixels < 20, "{} pixels of the box behind the table", shown.report.mask_pixels);
}

#[test]
fn taught_by_motion_at_the_table_the_robot_finds_the_target_in_the_small_house() {
    let world = small_house(1);
    let params = MissionParams { vision: true, ..MissionParams::default() };
    let out = run_mission(&world, &params, 1, &mut |_| {}).unwrap();
    let r = &out.report;
    let t = r.teaching.as_ref().expect("the vision node says how it was taught");
    assert_eq!(t.method, "motion");
    assert!(t.mask_iou.unwrap() > 0.9);
    assert!(r.found, "{} after {:.0} s", r.reason, r.seconds);
    assert!(
        r.events
            .iter()
            .any(|e| e.node == "vs_vision" && e.what.starts_with("learned the blue box from 10 frames"))
    );
    // Four of the LL's six operators are components of the object models learned from the teaching
    // frames; measured on rendered views, each says `like` for most views of the target, and the keypoint
    // layout says `unlike` for most look-alikes (the target's colour, another texture).
    let names: Vec<&str> = r.operators.iter().map(|o| o.name.as_str()).collect();
    assert_eq!(names, ["colour", "size", "keypoints", "keypoint_layout", "colour_covariance", "segments"]);
    for o in &r.operators[2..] {
        assert_eq!(o.outcomes, ["like", "unsure", "unlike"]);
        assert!(o.confusion[0][0] > 0.8, "{}: {:?}", o.name, o.confusion);
    }
    assert!(r.operators[3].confusion[1][2] > 0.5, "{:?}", r.operators[3].confusion);
}
