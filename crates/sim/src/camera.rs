//! The robot's camera: renders an RGB image of what is in view ([`render`]) — walls from ray casting on the
//! map, floor and ceiling, and the world's objects as upright cylinders in their colours, nearer surfaces
//! hiding farther ones, lit by the room's light — with a per-pixel label image of what each pixel shows, so
//! that the vision engine works on pixels and a test can check it.

use hri_nav::{OccupancyGrid, Pose2, raycast};
use hri_vision::Frame;
use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};

/// An object in the world: an upright cylinder.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SceneObject {
    /// Its class (`cup`, `box`, ...).
    pub class: String,
    /// Its colour under the reference light.
    pub colour: [u8; 3],
    /// Centre, metres.
    pub x: f64,
    /// Centre, metres.
    pub y: f64,
    /// Radius, metres.
    pub radius: f64,
    /// Height, metres.
    pub height: f64,
}

/// Camera geometry.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Camera {
    /// Image width, pixels.
    pub width: usize,
    /// Image height, pixels.
    pub height: usize,
    /// Horizontal field of view, radians.
    pub fov: f64,
    /// Height of the lens above the floor, metres.
    pub eye_height: f64,
    /// Walls' height, metres.
    pub wall_height: f64,
    /// Farthest distance drawn, metres.
    pub range: f64,
}

impl Default for Camera {
    fn default() -> Self {
        Camera {
            width: 160,
            height: 120,
            fov: 60f64.to_radians(),
            eye_height: 0.4,
            wall_height: 2.0,
            range: 8.0,
        }
    }
}

/// What a pixel shows, in the label image.
pub const FLOOR: u8 = 1;
/// Wall.
pub const WALL: u8 = 2;
/// Ceiling.
pub const CEILING: u8 = 3;
/// Object `k` of the list is labelled `OBJECT + k`.
pub const OBJECT: u8 = 10;

const FLOOR_RGB: [f64; 3] = [120.0, 100.0, 80.0];
const WALL_RGB: [f64; 3] = [190.0, 190.0, 185.0];
const CEILING_RGB: [f64; 3] = [230.0, 230.0, 230.0];

/// The camera's focal length in pixels.
pub fn focal(camera: &Camera) -> f64 {
    camera.width as f64 / 2.0 / (camera.fov / 2.0).tan()
}

/// The angle (relative to the heading) that image column `col` looks along.
pub fn column_angle(camera: &Camera, col: usize) -> f64 {
    ((camera.width as f64 / 2.0 - (col as f64 + 0.5)) / focal(camera)).atan()
}

/// Renders the view from `pose`: the image and its labels. `light` multiplies each channel (the room's
/// illumination; 1 = the reference light); `seed` draws the sensor noise (±3 grey levels).
pub fn render(
    map: &OccupancyGrid,
    camera: &Camera,
    pose: Pose2,
    objects: &[SceneObject],
    light: [f64; 3],
    seed: u64,
) -> (Frame, Vec<u8>) {
    let (w, h) = (camera.width, camera.height);
    let f = focal(camera);
    let mid = h as f64 / 2.0;
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let mut pixels = vec![[0u8; 3]; w * h];
    let mut labels = vec![0u8; w * h];
    for col in 0..w {
        let rel = column_angle(camera, col);
        let a = pose.yaw + rel;
        // Perpendicular distances (no fish-eye): along-ray distance times cos of the column's angle.
        let wall = raycast(map, pose.x, pose.y, a, camera.range) * rel.cos();
        // Rows a surface at perpendicular distance d of height top covers: from the floor line up.
        let rows = |d: f64, top: f64| {
            let d = d.max(0.05);
            (mid - f * (top - camera.eye_height) / d, mid + f * camera.eye_height / d)
        };
        let (wall_top, wall_bottom) = rows(wall, camera.wall_height);
        // The nearest object hit by this column's ray.
        let (s, c) = a.sin_cos();
        let mut hit: Option<(f64, usize)> = None;
        for (k, o) in objects.iter().enumerate() {
            let (dx, dy) = (o.x - pose.x, o.y - pose.y);
            let along = dx * c + dy * s;
            let across2 = dx * dx + dy * dy - along * along;
            if along <= 0.0 || across2 > o.radius * o.radius {
                continue;
            }
            let d = (along - (o.radius * o.radius - across2).sqrt()) * rel.cos();
            if d < wall && hit.is_none_or(|(hd, _)| d < hd) {
                hit = Some((d, k));
            }
        }
        for row in 0..h {
            let y = row as f64 + 0.5;
            let (mut rgb, mut label, mut dist) = if y < wall_top {
                (CEILING_RGB, CEILING, wall)
            } else if y <= wall_bottom {
                (WALL_RGB, WALL, wall)
            } else {
                (FLOOR_RGB, FLOOR, camera.eye_height * f / (y - mid).max(0.5))
            };
            if let Some((d, k)) = hit {
                let (top, bottom) = rows(d, objects[k].height);
                if y >= top && y <= bottom {
                    rgb = objects[k].colour.map(f64::from);
                    label = OBJECT + k as u8;
                    dist = d;
                }
            }
            let fall = 1.0 / (1.0 + 0.03 * dist);
            let px = [0, 1, 2].map(|ch| {
                let v = rgb[ch] * light[ch] * (0.85 + 0.15 * fall) + (rng.random::<f64>() - 0.5) * 6.0;
                v.round().clamp(0.0, 255.0) as u8
            });
            pixels[row * w + col] = px;
            labels[row * w + col] = label;
        }
    }
    (Frame { width: w, height: h, pixels }, labels)
}
