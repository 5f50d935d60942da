//! The camera renders walls, floor, ceiling and objects with occlusion and light, and colour models learned
//! from one labelled view recognise the object's pixels in another view under another light.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use hri_sim::camera::{CEILING, Camera, FLOOR, Light, OBJECT, SceneObject, WALL, render};
use hri_vision::{ColourSpace, LabelModels, ModelKind, Selection};

#[test]
fn a_red_cup_in_front_is_drawn_recognised_and_hidden_behind_a_box() {
    let world = hri_sim::World::office(1).unwrap();
    let cam = Camera::default();
    let pose = world.start;
    let cup = SceneObject {
        class: "cup".into(),
        colour: [200, 40, 40],
        x: pose.x + 1.0,
        y: pose.y,
        radius: 0.12,
        height: 0.3,
        texture: None,
    };
    let (frame, labels) = render(&world.map, &cam, pose, std::slice::from_ref(&cup), [1.0; 3], 1);
    assert_eq!(frame.pixels.len(), cam.width * cam.height);
    for l in [FLOOR, WALL, CEILING, OBJECT] {
        assert!(labels.contains(&l), "label {l} missing");
    }
    // The cup is in the middle columns, below the horizon.
    let mid = cam.width / 2;
    assert_eq!(labels[(cam.height * 3 / 4) * cam.width + mid], OBJECT);
    // Colour models from this view label the cup's pixels in a view from elsewhere under a warmer light.
    let samples: Vec<(u8, Vec<[u8; 3]>)> = [OBJECT, WALL, FLOOR, CEILING]
        .iter()
        .map(|&l| (l, frame.pixels.iter().zip(&labels).filter(|(_, x)| **x == l).map(|(p, _)| *p).collect()))
        .collect();
    let models =
        LabelModels::fit(ColourSpace::Chromaticity, &samples, &Selection::Fixed(ModelKind::Gmm { k: 1 }))
            .unwrap();
    let side = hri_nav::Pose2 { x: pose.x + 1.0, y: pose.y - 0.6, yaw: std::f64::consts::FRAC_PI_2 };
    let (f2, l2) = render(&world.map, &cam, side, std::slice::from_ref(&cup), [1.1, 1.0, 0.9], 2);
    let cup_px: Vec<_> = f2.pixels.iter().zip(&l2).filter(|(_, l)| **l == OBJECT).map(|(p, _)| *p).collect();
    assert!(cup_px.len() > 20);
    let right = cup_px.iter().filter(|p| models.classify(**p).0 == OBJECT).count();
    assert!(right as f64 > 0.9 * cup_px.len() as f64, "{right} of {}", cup_px.len());
    let others = f2.pixels.iter().zip(&l2).filter(|(_, l)| **l != OBJECT);
    assert!(others.filter(|(p, _)| models.classify(**p).0 == OBJECT).count() < 5);
    // A box in front hides the cup.
    let boxed = SceneObject {
        class: "box".into(),
        colour: [40, 60, 190],
        x: pose.x + 0.6,
        y: pose.y,
        radius: 0.3,
        height: 0.6,
        texture: None,
    };
    let (_, l3) = render(&world.map, &cam, pose, &[cup, boxed], [1.0; 3], 3);
    assert!(!l3.contains(&OBJECT) && l3.contains(&(OBJECT + 1)));
}

#[test]
fn a_texture_wraps_round_its_cylinder_from_the_side_facing_x() {
    // Four colours round the turn: red from +x anticlockwise, then green (+y), blue (-x), yellow (-y).
    let colours = [[220, 30, 30], [30, 200, 30], [30, 30, 220], [220, 210, 30]];
    let texture = hri_vision::Frame {
        width: 64,
        height: 8,
        pixels: (0..64 * 8).map(|i| colours[(i % 64) / 16]).collect(),
    };
    let map = hri_nav::OccupancyGrid::free(200, 200, 0.05).unwrap();
    let cam = Camera::default();
    let drum = SceneObject {
        class: "drum".into(),
        colour: [0, 0, 0],
        x: 5.0,
        y: 5.0,
        radius: 0.3,
        height: 0.6,
        texture: Some(std::sync::Arc::new(texture)),
    };
    // Seen from +x (looking along -x): the side facing +x, red and yellow; +y is on the image's right.
    let pose = hri_nav::Pose2 { x: 7.0, y: 5.0, yaw: std::f64::consts::PI };
    let (frame, labels) = render(&map, &cam, pose, std::slice::from_ref(&drum), [1.0; 3], 1);
    let nearest = |p: [u8; 3]| {
        (0..4).min_by_key(|&k| (0..3).map(|c| u32::from(p[c].abs_diff(colours[k][c]))).sum::<u32>()).unwrap()
    };
    let (mut left, mut right) = ([0usize; 4], [0usize; 4]);
    for (i, _) in labels.iter().enumerate().filter(|(_, l)| **l == OBJECT) {
        let side = if i % cam.width < cam.width / 2 { &mut left } else { &mut right };
        side[nearest(frame.pixels[i])] += 1;
    }
    assert!(right[0] > 0 && left[3] > 0, "left {left:?}, right {right:?}");
    assert_eq!((left[0], left[1], left[2]), (0, 0, 0), "left {left:?}");
    assert_eq!((right[1], right[2], right[3]), (0, 0, 0), "right {right:?}");
    // From -y: blue on the left, yellow on the right; from the other side the same rows and columns.
    let pose = hri_nav::Pose2 { x: 5.0, y: 3.0, yaw: std::f64::consts::FRAC_PI_2 };
    let (frame, labels) = render(&map, &cam, pose, std::slice::from_ref(&drum), [1.0; 3], 2);
    let seen: Vec<usize> =
        (0..labels.len()).filter(|&i| labels[i] == OBJECT).map(|i| nearest(frame.pixels[i])).collect();
    assert!(seen.iter().all(|&k| k == 2 || k == 3), "{seen:?}");
    // A plain object keeps its colour.
    let plain = SceneObject { texture: None, colour: [30, 200, 30], ..drum };
    let (frame, labels) = render(&map, &cam, pose, std::slice::from_ref(&plain), [1.0; 3], 3);
    assert!((0..labels.len()).filter(|&i| labels[i] == OBJECT).all(|i| nearest(frame.pixels[i]) == 1));
}

#[test]
fn a_light_with_cross_talk_moves_saturated_colours_more_than_greys() {
    let mix = [[0.8, 0.1, 0.1], [0.1, 0.8, 0.1], [0.1, 0.15, 0.75]];
    let gains = [1.2, 1.0, 0.7];
    let (plain, mixed) = (Light::from(gains), Light::mixed(gains, mix));
    assert_eq!(Light::from([1.0; 3]), Light::REFERENCE);
    assert_eq!(plain.apply([10.0, 20.0, 30.0]), [12.0, 20.0, 21.0]);
    // A grey is carried by the gains alone, nearly (rows near 1); the blue box's blue is not.
    let chroma = |c: [f64; 3]| [c[0] / (c[0] + c[1] + c[2]), c[1] / (c[0] + c[1] + c[2])];
    let off = |c: [f64; 3]| {
        let (a, b) = (chroma(plain.apply(c)), chroma(mixed.apply(c)));
        (a[0] - b[0]).hypot(a[1] - b[1])
    };
    assert!(off([190.0, 190.0, 185.0]) < 0.01, "{}", off([190.0, 190.0, 185.0]));
    assert!(off([40.0, 60.0, 190.0]) > 0.05, "{}", off([40.0, 60.0, 190.0]));
    // The renderer draws with it: the same view, a different image.
    let world = hri_sim::World::office(1).unwrap();
    let cam = Camera::default();
    let (a, _) = render(&world.map, &cam, world.start, &[], plain, 4);
    let (b, _) = render(&world.map, &cam, world.start, &[], mixed, 4);
    assert_ne!(a.pixels, b.pixels);
}
