//! The IL and LL inside `vs_vision`: ROIs are connected target-coloured blobs grown by the target's learned
//! size; operator models measured on rendered views tell the target from a look-alike of its colour; the
//! measurement is deterministic.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::Path;

use hri_bus::msg::ImageMsg;
use hri_nav::Pose2;
use hri_runtime::perception::TargetShape;
use hri_runtime::perception::appearance::AppearanceParams;
use hri_runtime::perception::roi_analysis::{Blob, HierarchyParams, RoiSource, blobs, object_rois};
use hri_runtime::perception::{ImageAnalyser, TeachParams, VisionParams, teach};
use hri_sim::World;
use hri_sim::camera::{SceneObject, render};
use hri_vision::Frame;

fn office() -> World {
    World::read(Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../worlds/office.yaml")), 2).unwrap()
}

/// The analyser taught as `hri run` teaches it: the person moves the target through the view, and the
/// robot learns its colours, surface and object models from the frames.
fn taught(world: &World, params: VisionParams) -> ImageAnalyser {
    let shown = teach(world, &params.camera, &TeachParams::default(), 5).unwrap();
    ImageAnalyser::from_teaching(&shown, params, Some(&AppearanceParams::default())).unwrap()
}

fn image(world: &World, pose: Pose2, objects: &[SceneObject], cam: &hri_sim::camera::Camera) -> ImageMsg {
    let (frame, _) = render(&world.map, cam, pose, objects, [1.0; 3], 9);
    ImageMsg {
        id: 1,
        capture_id: 1,
        yaw_offset: 0.0,
        width: frame.width as u32,
        height: frame.height as u32,
        rgb: frame.pixels.iter().flatten().copied().collect(),
    }
}

/// An object `d` metres ahead of `pose`, `side` metres to its left.
fn ahead(o: &SceneObject, pose: Pose2, d: f64, side: f64) -> SceneObject {
    let (s, c) = pose.yaw.sin_cos();
    SceneObject { x: pose.x + d * c - side * s, y: pose.y + d * s + side * c, ..o.clone() }
}

#[test]
fn blobs_are_the_eight_connected_areas_largest_first() {
    // 6x4: a 2x2 square, a diagonal pair (connected), a lone pixel.
    let on = [(0, 0), (1, 0), (0, 1), (1, 1), (4, 1), (5, 2), (3, 3)];
    let mut mask = vec![false; 24];
    for (x, y) in on {
        mask[y * 6 + x] = true;
    }
    let b = blobs(&mask, 6, 4, 1);
    assert_eq!(b.len(), 3);
    assert_eq!(b[0].pixels, vec![0, 1, 6, 7]);
    assert_eq!((b[1].x0, b[1].x1, b[1].y0, b[1].y1), (4, 5, 1, 2));
    assert_eq!(b[2].pixels, vec![21]);
    assert_eq!(blobs(&mask, 6, 4, 2).len(), 2);
}

#[test]
fn a_target_broken_into_bands_is_one_roi_and_a_strip_of_wall_beside_it_is_not_joined() {
    let cam = VisionParams::default().camera;
    let (w, h) = (cam.width, cam.height);
    let box_ = TargetShape { class: "blue box".into(), radius: 0.2, height: 0.5 };
    // 2 m away the 0.4 m by 0.5 m box is about 55 by 69 pixels, its foot on row 175 (320x240, 60°, the eye
    // 0.4 m up): three bands of it with gaps of three rows, as a lamp or its yellow tape leaves it.
    let mut mask = vec![false; w * h];
    let mut fill = |x0: usize, x1: usize, y0: usize, y1: usize| {
        for y in y0..=y1 {
            for x in x0..=x1 {
                mask[y * w + x] = true;
            }
        }
    };
    for (y0, y1) in [(107, 130), (134, 155), (159, 175)] {
        fill(100, 150, y0, y1);
    }
    // A strip of wall at the horizon to its left, and another box-sized thing far to the right.
    fill(10, 90, 112, 118);
    fill(250, 300, 107, 175);
    let pieces = object_rois(&mask, &cam, &box_, 8, RoiSource::Blobs);
    assert_eq!((pieces.rois.len(), pieces.pieces), (5, 5));
    let grown = object_rois(&mask, &cam, &box_, 8, RoiSource::Objects);
    assert_eq!(
        (grown.rois.len(), grown.pieces),
        (3, 5),
        "{:?}",
        grown.rois.iter().map(|b| (b.x0, b.x1, b.y0, b.y1)).collect::<Vec<_>>()
    );
    // Largest first: the other thing (51 by 69), the box's three bands, the strip.
    let boxes: Vec<_> = grown.rois.iter().map(|b| (b.x0, b.x1, b.y0, b.y1, b.pixels.len())).collect();
    assert_eq!(
        boxes,
        [
            (250, 300, 107, 175, 51 * 69),
            (100, 150, 107, 175, 51 * (24 + 22 + 17)),
            (10, 90, 112, 118, 81 * 7)
        ]
    );
    assert!(grown.rois[1].pixels.windows(2).all(|p| p[0] < p[1]), "the joined pixels stay sorted");
    // The same bands 4 m away would make a thing twice the box's size there: left apart.
    let far = TargetShape { radius: 0.1, height: 0.25, ..box_ };
    assert_eq!(object_rois(&mask, &cam, &far, 8, RoiSource::Objects).rois.len(), 5);
}

#[test]
fn the_ll_tells_the_target_from_a_look_alike_of_its_colour_and_the_il_picks_the_target() {
    let world = office();
    let node = taught(&world, VisionParams::default()).calibrate(&world.map).unwrap();
    let c = node.calibration().unwrap();
    // Look-alikes share the target's colour family, and each hypothesis seen in the calibration views has
    // its own row; the LL has the six operators, four of them the object models'.
    assert!(c.rois[0] > 50 && c.rois[1] > 50, "{:?}", c.rois);
    assert_eq!(c.models.operators.len(), 6);
    let (tp, fp) = node.rates().unwrap();
    assert!(tp > 0.85 && fp < 0.1, "LL rates {tp} {fp}");
    // A pose in the corridor looking along it.
    let pose = Pose2 { x: world.start.x + 1.0, ..world.start };
    let cam = VisionParams::default().camera;
    let target = world.target_object().clone();
    let bin = world
        .objects
        .iter()
        .map(|o| &o.object)
        .find(|o| o.class == "blue bin")
        .expect("the office has a look-alike")
        .clone();
    let mut node = node;
    let a = node.analyse_image(&image(&world, pose, &[ahead(&target, pose, 2.5, 0.0)], &cam)).unwrap();
    let report = a.report.unwrap();
    assert_eq!(report.analysed[0].declared, "target", "{report:?}");
    let d = a.detection.expect("the target is seen");
    assert!((d.distance - 2.5).abs() < 0.3 && d.bearing.abs() < 0.1, "{d:?}");
    let a = node.analyse_image(&image(&world, pose, &[ahead(&bin, pose, 2.5, 0.0)], &cam)).unwrap();
    let report = a.report.unwrap();
    assert_eq!(report.analysed[0].declared, "other", "{report:?}");
    assert!(a.detection.is_none());
    // Both in view: two ROIs; the IL declares the target's (on the left: positive bearing).
    let both = [ahead(&target, pose, 3.0, 0.6), ahead(&bin, pose, 3.0, -0.6)];
    let a = node.analyse_image(&image(&world, pose, &both, &cam)).unwrap();
    assert_eq!(a.report.as_ref().map(|r| !r.analysed.is_empty()), Some(true));
    let d = a.detection.expect("the target is found among the two");
    assert!(d.bearing > 0.05, "{d:?} {:?}", a.report);
}

#[test]
fn the_operator_models_are_measured_the_same_way_every_time() {
    let world = office();
    let params = VisionParams {
        hierarchy: HierarchyParams { calibration_views: 60, ..HierarchyParams::default() },
        ..VisionParams::default()
    };
    let a = taught(&world, params.clone()).calibrate(&world.map).unwrap();
    let b = taught(&world, params.clone()).calibrate(&world.map).unwrap();
    assert_eq!(a.calibration().unwrap().models, b.calibration().unwrap().models);
    assert_eq!(a.rates(), b.rates());
    let bad = VisionParams {
        hierarchy: HierarchyParams { prior: Some([0.5, 0.6, 0.1]), ..HierarchyParams::default() },
        ..VisionParams::default()
    };
    let e = taught(&world, bad).calibrate(&world.map).unwrap_err().to_string();
    assert!(e.contains("hierarchy.prior"), "{e}");
}

#[test]
fn the_hl_sensor_measured_through_the_vision_node_is_deterministic_and_informative() {
    use hri_runtime::perception::{SceneSensorParams, measure_scene_sensor};
    use hri_search::{SceneMap, SensorModel};
    let world = office();
    let node = taught(&world, VisionParams::default()).calibrate(&world.map).unwrap();
    let prior = SensorModel { range: 3, detection: vec![0.9, 0.8, 0.6, 0.4], false_positive: 0.03 };
    let scene = SceneMap::from_map(&world.map, 12, prior).unwrap();
    let p = SceneSensorParams { samples: 80, ..SceneSensorParams::default() };
    let a = measure_scene_sensor(&node, &world.map, &scene, 12, 6, 0.2, &p).unwrap();
    let b = measure_scene_sensor(&node, &world.map, &scene, 12, 6, 0.2, &p).unwrap();
    assert_eq!(a, b, "same seed, same measurement");
    assert_eq!((a.captures, a.images, a.sensor.range), (80, 480, 3));
    // About three captures in four have the target in view (some placements fail), and no distance has
    // more hits than captures.
    let trials: usize = a.trials.iter().sum();
    assert!((45..=65).contains(&trials), "{a:?}");
    assert!(a.hits.iter().zip(&a.trials).all(|(h, n)| h <= n) && a.false_detections <= a.misses, "{a:?}");
    a.sensor.check().unwrap();
    // The pipeline carries information: near the viewpoint it finds the target far more often than it
    // reports something in a wrong cell.
    let near = (a.hits[1] + a.hits[2]) as f64 / (a.trials[1] + a.trials[2]).max(1) as f64;
    assert!(near > 0.6 && a.sensor.false_positive < 0.25, "{}", a.summary());
    assert!(a.summary().contains("80 rendered captures (480 images)"), "{}", a.summary());
    // Another seed draws other captures.
    let c = measure_scene_sensor(
        &node,
        &world.map,
        &scene,
        12,
        6,
        0.2,
        &SceneSensorParams { seed: 9, ..p.clone() },
    )
    .unwrap();
    assert_ne!(a.trials, c.trials);
    // Bad parameters are named.
    let e = measure_scene_sensor(
        &node,
        &world.map,
        &scene,
        12,
        6,
        0.2,
        &SceneSensorParams { target_share: 1.0, ..p },
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("scene_sensor.target_share"), "{e}");
}

#[test]
fn a_revision_takes_its_share_of_the_samples_and_fits_the_recognised_pixels_better() {
    let world = office();
    let params = VisionParams::default();
    let mut node = taught(&world, params.clone());
    let cam = params.camera.clone();
    let pose = Pose2 { x: world.start.x + 1.0, ..world.start };
    let target = ahead(world.target_object(), pose, 2.0, 0.0);
    // The target under a light warmer than the one it was shown in: its pixels as the robot recognised them.
    let (frame, _) = render(&world.map, &cam, pose, std::slice::from_ref(&target), [1.08, 1.0, 0.86], 9);
    let mask: Vec<bool> =
        frame.pixels.iter().map(|p| node.lut().label(*p) == hri_sim::camera::OBJECT).collect();
    let blob = blobs(&mask, cam.width, cam.height, 8).into_iter().next().expect("the target is seen");
    let before = node.colour_fit(&frame, &blob);
    let pixels: Vec<[u8; 3]> = blob.pixels.iter().map(|&i| frame.pixels[i]).collect();
    let revised = node.revise_target(&frame, &blob).unwrap();
    assert!(revised.accepted && revised.known_fit <= 1.0 && revised.pixels == pixels.len(), "{revised:?}");
    let after = node.colour_fit(&frame, &blob);
    assert!(
        after < before && (revised.before, revised.after) == (before, after),
        "{before:.3} -> {after:.3}"
    );
    // The target's samples: at most `max_samples`, the new pixels their share of them.
    let r = &params.revision;
    let object = &node.lights().lights[0].samples.iter().find(|s| s.0 == hri_sim::camera::OBJECT).unwrap().1;
    assert!(object.len() <= r.max_samples, "{}", object.len());
    let new = (r.share * r.max_samples as f64).round() as usize;
    assert!(pixels.len() > new, "{} pixels", pixels.len());
    let expected: Vec<[u8; 3]> = (0..new).map(|i| pixels[i * pixels.len() / new]).collect();
    assert_eq!(&object[object.len() - new..], &expected[..]);
    // Revised twice with the same pixels, the same models (deterministic).
    let mut again = taught(&world, params);
    again.revise_target(&frame, &blob).unwrap();
    assert_eq!(again.lights().lights[0], node.lights().lights[0]);
}

#[test]
fn a_revision_that_leaves_its_own_pixels_outside_near_is_undone() {
    let world = office();
    let params = VisionParams::default();
    let mut node = taught(&world, params.clone());
    let before = node.lights().lights[0].clone();
    let lut_before: Vec<u8> = (0..=255u8).step_by(5).map(|v| node.lut().label([v, 255 - v, v / 2])).collect();
    // A red thing taken for the target: its share of the samples would drag the reference away from the
    // target's own pixels, and still leave the red ones outside `near`.
    let red = Frame { width: 80, height: 60, pixels: vec![[200, 30, 30]; 80 * 60] };
    let all = Blob { pixels: (0..80 * 60).collect(), x0: 0, x1: 79, y0: 0, y1: 59 };
    let revised = node.revise_target(&red, &all).unwrap();
    assert!(!revised.accepted && revised.after > 1.0 && revised.known_fit > 1.0, "{revised:?}");
    assert_eq!(node.lights().lights[0], before, "the models are as before");
    let lut_after: Vec<u8> = (0..=255u8).step_by(5).map(|v| node.lut().label([v, 255 - v, v / 2])).collect();
    assert_eq!(lut_after, lut_before);
}
