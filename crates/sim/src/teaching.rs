//! The person shows the robot a new object by pushing it across the floor through the camera's view.
//!
//! [`plan_pass`] finds where: a heading from the robot's position and a distance at which the object can
//! slide sideways across the view on free floor (the object's footprint, with a clearance, free all along
//! the way; nothing between the camera and it; its base and top inside the image). [`teaching_frames`]
//! renders the camera's frames of that pass, the object first in the scene so that the renderer labels it
//! [`OBJECT`]: the labels are for scoring what the robot learned, never for learning it. The person's own
//! body is not drawn.
//!
//! ```
//! use hri_sim::World;
//! use hri_sim::camera::Camera;
//! use hri_sim::teaching::{TeachingParams, teaching_frames};
//!
//! let world = World::office(1)?;
//! let shown = teaching_frames(&world, world.target_object(), &Camera::default(), &TeachingParams::default(), 7)?;
//! assert_eq!(shown.frames.len(), 10);
//! assert!(shown.pass.distance >= 1.0);
//! # Ok::<(), hri_sim::Error>(())
//! ```

use hri_nav::{OccupancyGrid, Pose2, raycast};
use hri_vision::Frame;
use serde::{Deserialize, Serialize};

use crate::camera::{Camera, OBJECT, SceneObject, focal, render};
use crate::world::World;
use crate::{Result, param};

/// Parameters of the teaching pass.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TeachingParams {
    /// Frames the camera takes while the object moves.
    pub frames: usize,
    /// How far the object's centre travels across the view, metres.
    pub sweep_m: f64,
    /// Distances from the camera to try, metres, in order of preference.
    pub distances_m: Vec<f64>,
    /// Headings to try around the robot's own (evenly spaced over the full turn, nearest first).
    pub headings: usize,
    /// Free floor kept around the object's footprint, metres (room for the person's hands).
    pub clearance_m: f64,
    /// Which of the places where it can be shown (in [`plan_pass`]'s order, from 0; past the last, round
    /// again): a person told that the robot learned the wrong thing shows it again at the next one.
    #[serde(default)]
    pub place: usize,
}

impl Default for TeachingParams {
    fn default() -> Self {
        TeachingParams {
            frames: 10,
            sweep_m: 0.8,
            distances_m: vec![1.6, 1.4, 1.9, 1.2, 2.3],
            headings: 24,
            clearance_m: 0.1,
            place: 0,
        }
    }
}

impl TeachingParams {
    /// Checks the fields; the error names the bad one.
    pub fn check(&self) -> Result<()> {
        if !(3..=60).contains(&self.frames) {
            return Err(param("frames", format!("{}: use 3 to 60 frames", self.frames)));
        }
        if !(self.sweep_m > 0.0 && self.sweep_m <= 3.0) {
            return Err(param("sweep_m", format!("{} must be in (0, 3] m", self.sweep_m)));
        }
        if self.distances_m.is_empty() || self.distances_m.iter().any(|d| !(*d > 0.3 && *d <= 6.0)) {
            return Err(param(
                "distances_m",
                format!("{:?}: give distances in (0.3, 6] m", self.distances_m),
            ));
        }
        if !(1..=360).contains(&self.headings) {
            return Err(param("headings", format!("{}: use 1 to 360", self.headings)));
        }
        if !(self.clearance_m >= 0.0 && self.clearance_m < 1.0) {
            return Err(param("clearance_m", format!("{} must be in [0, 1) m", self.clearance_m)));
        }
        Ok(())
    }
}

/// Where the person pushes the object across the view.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TeachingPass {
    /// The camera's pose: the robot at its position, turned to face the person.
    pub pose: Pose2,
    /// The distance from the camera to the middle of the path, metres.
    pub distance: f64,
    /// The object's centre in each frame (map metres).
    pub points: Vec<(f64, f64)>,
}

/// Whether a disc of `radius` around `(x, y)` lies on free cells of `map`.
fn disc_free(map: &OccupancyGrid, x: f64, y: f64, radius: f64) -> bool {
    let res = map.resolution();
    let n = (radius / res).ceil() as i64;
    for dy in -n..=n {
        for dx in -n..=n {
            let (px, py) = (x + dx as f64 * res, y + dy as f64 * res);
            if (px - x).hypot(py - y) > radius + 1e-9 {
                continue;
            }
            match map.world_to_cell(px, py) {
                Some(c) if map.is_free(c) => {}
                _ => return false,
            }
        }
    }
    true
}

/// Finds a pass for `object` in view of `camera` from the robot at `from`: the headings (the robot's own,
/// then alternately left and right) and distances (in `params.distances_m`'s order) where the whole sweep
/// is on free floor, in sight and in the image, the first of them, or the one `params.place` names.
pub fn plan_pass(
    map: &OccupancyGrid,
    from: Pose2,
    object: &SceneObject,
    camera: &Camera,
    params: &TeachingParams,
) -> Result<TeachingPass> {
    params.check()?;
    let mut found = 0;
    if let Some(p) = nth_pass(map, from, object, camera, params, params.place, &mut found) {
        return Ok(p);
    }
    if found > 0 {
        // Round again: the places repeat.
        if let Some(p) = nth_pass(map, from, object, camera, params, params.place % found, &mut 0) {
            return Ok(p);
        }
    }
    Err(param(
        "teaching",
        format!(
            "no free floor within {:.1} m of the robot to push the {} ({:.2} m across) {:.1} m sideways through the camera's view; start the robot in more open space or teach it with a labelled view",
            params.distances_m.iter().cloned().fold(0.0, f64::max),
            object.class,
            2.0 * object.radius,
            params.sweep_m
        ),
    ))
}

/// The `n`-th place a pass fits (from 0), counting in `found` the places seen.
fn nth_pass(
    map: &OccupancyGrid,
    from: Pose2,
    object: &SceneObject,
    camera: &Camera,
    params: &TeachingParams,
    n: usize,
    found: &mut usize,
) -> Option<TeachingPass> {
    let f = focal(camera);
    let half_fov = camera.fov / 2.0;
    // The base is in the image when the front surface is farther than this.
    let nearest = f * camera.eye_height / (camera.height as f64 / 2.0 - 1.0);
    let half = params.sweep_m / 2.0;
    let step = std::f64::consts::TAU / params.headings as f64;
    let offsets = (0..params.headings).map(|k| {
        let m = k.div_ceil(2) as f64;
        if k % 2 == 1 { m * step } else { -m * step }
    });
    for off in offsets {
        let yaw = hri_nav::wrap_angle(from.yaw + off);
        let (s, c) = yaw.sin_cos();
        for &d in &params.distances_m {
            // The whole object, at both ends of the sweep, inside the field of view and its base in the
            // image; its top under the image's top edge.
            if d - object.radius < nearest * 1.05
                || (half + object.radius) / (d - object.radius) > half_fov.tan() * 0.9
                || f * (object.height - camera.eye_height) / (d - object.radius) > camera.height as f64 / 2.0
            {
                continue;
            }
            let points: Vec<(f64, f64)> = (0..params.frames)
                .map(|i| {
                    let lateral = -half + params.sweep_m * i as f64 / (params.frames - 1) as f64;
                    (from.x + d * c - lateral * s, from.y + d * s + lateral * c)
                })
                .collect();
            // In sight: the rays to its centre and to both edges of its silhouette reach past it.
            let clear = points.iter().all(|&(x, y)| {
                let (dx, dy) = (x - from.x, y - from.y);
                let dist = dx.hypot(dy);
                let edge = (object.radius / dist).clamp(-1.0, 1.0).asin();
                disc_free(map, x, y, object.radius + params.clearance_m)
                    && [-edge, 0.0, edge].iter().all(|e| {
                        raycast(map, from.x, from.y, dy.atan2(dx) + e, dist + object.radius + 0.05)
                            >= dist + object.radius
                    })
            });
            if clear {
                if *found == n {
                    return Some(TeachingPass { pose: Pose2 { yaw, ..from }, distance: d, points });
                }
                *found += 1;
            }
        }
    }
    None
}

/// The camera's frames of a teaching pass.
#[derive(Clone, Debug)]
pub struct TeachingFrames {
    /// Where it happened.
    pub pass: TeachingPass,
    /// The frames, in order.
    pub frames: Vec<Frame>,
    /// The renderer's labels of each frame (the shown object is [`OBJECT`]): for scoring only.
    pub labels: Vec<Vec<u8>>,
}

/// The person pushes `object` across the robot's view at the robot's start in `world` (the other objects
/// where they stand at the start, the light of the robot's room); `seed` draws the sensor noise.
pub fn teaching_frames(
    world: &World,
    object: &SceneObject,
    camera: &Camera,
    params: &TeachingParams,
    seed: u64,
) -> Result<TeachingFrames> {
    let pass = plan_pass(&world.map, world.start, object, camera, params)?;
    let light = world.light_at(world.start.x, world.start.y, 0.0);
    // The others as they stand, without the shown object itself (it is in the person's hands).
    let others: Vec<SceneObject> =
        world.objects_at(0.0).into_iter().filter(|o| o.class != object.class).collect();
    let mut frames = Vec::with_capacity(pass.points.len());
    let mut labels = Vec::with_capacity(pass.points.len());
    for (i, &(x, y)) in pass.points.iter().enumerate() {
        let mut scene = vec![SceneObject { x, y, ..object.clone() }];
        scene.extend(others.iter().cloned());
        let (frame, l) = render(&world.map, camera, pass.pose, &scene, light, seed ^ ((i as u64 + 1) << 24));
        frames.push(frame);
        labels.push(l);
    }
    debug_assert!(labels.iter().all(|l| l.contains(&OBJECT)));
    Ok(TeachingFrames { pass, frames, labels })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_pass_is_on_free_floor_in_view_and_bad_params_are_named() {
        let world = World::office(2).unwrap();
        let cam = Camera::default();
        let obj = world.target_object().clone();
        let shown = teaching_frames(&world, &obj, &cam, &TeachingParams::default(), 1).unwrap();
        assert_eq!(shown.frames.len(), 10);
        for (l, &(x, y)) in shown.labels.iter().zip(&shown.pass.points) {
            assert!(l.iter().filter(|&&v| v == OBJECT).count() > 100, "the box is in view");
            assert!(disc_free(&world.map, x, y, obj.radius));
        }
        // It moves across the image: its mean column changes by more than a quarter of the width.
        let col = |l: &[u8]| {
            let px: Vec<usize> = (0..l.len()).filter(|&i| l[i] == OBJECT).map(|i| i % cam.width).collect();
            px.iter().sum::<usize>() as f64 / px.len() as f64
        };
        let moved = (col(&shown.labels[0]) - col(&shown.labels[9])).abs();
        assert!(moved > cam.width as f64 / 4.0, "{moved}");
        let e = TeachingParams { frames: 2, ..TeachingParams::default() }.check().unwrap_err().to_string();
        assert!(e.contains("frames"), "{e}");
        let e = TeachingParams { distances_m: vec![], ..TeachingParams::default() }.check().unwrap_err();
        assert!(e.to_string().contains("distances_m"), "{e}");
    }

    #[test]
    fn shown_again_the_object_is_at_the_next_place_and_the_places_repeat() {
        let world = World::office(2).unwrap();
        let (cam, obj) = (Camera::default(), world.target_object().clone());
        let at = |place| {
            let params = TeachingParams { place, ..TeachingParams::default() };
            plan_pass(&world.map, world.start, &obj, &cam, &params).unwrap()
        };
        let (first, second) = (at(0), at(1));
        assert_ne!((first.pose.yaw, first.distance), (second.pose.yaw, second.distance));
        for (&(x, y), &(u, v)) in second.points.iter().zip(&first.points) {
            assert!(disc_free(&world.map, x, y, obj.radius) && (x - u).hypot(y - v) > 1e-6);
        }
        // Past the last place, round again.
        let mut count = 0;
        assert!(
            nth_pass(&world.map, world.start, &obj, &cam, &TeachingParams::default(), usize::MAX, &mut count)
                .is_none()
        );
        assert!(count > 2, "{count} places");
        assert_eq!(at(count + 1), second);
    }

    #[test]
    fn a_closed_in_robot_says_what_to_do() {
        // A 1.5 m square room: no distance fits.
        let mut map = OccupancyGrid::free(30, 30, 0.05).unwrap();
        for i in 0..30 {
            for c in [
                hri_nav::Cell::new(i, 0),
                hri_nav::Cell::new(i, 29),
                hri_nav::Cell::new(0, i),
                hri_nav::Cell::new(29, i),
            ] {
                map.set(c, 100);
            }
        }
        let obj = SceneObject {
            class: "cup".into(),
            colour: [200, 0, 0],
            x: 0.0,
            y: 0.0,
            radius: 0.1,
            height: 0.3,
            texture: None,
        };
        let e = plan_pass(
            &map,
            Pose2 { x: 0.75, y: 0.75, yaw: 0.0 },
            &obj,
            &Camera::default(),
            &TeachingParams::default(),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("no free floor") && e.contains("labelled view"), "{e}");
    }
}
