//! The robot's camera: renders an RGB image of what is in view ([`render`]) — walls from ray casting on the
//! map, floor and ceiling, and the world's objects as upright cylinders in their colours or with their
//! surface texture wrapped around them, nearer surfaces hiding farther ones, lit by the room's light — with
//! a per-pixel label image of what each pixel shows, so that the vision engine works on pixels and a test
//! can check it.

use std::sync::Arc;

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
    /// Its colour under the reference light (its main colour when it has a texture).
    pub colour: [u8; 3],
    /// Its surface under the reference light, wrapped once around the cylinder: the image's columns go
    /// round it anticlockwise seen from above, starting on the side that faces +x; its top row is the
    /// object's top, its bottom row the floor. `None`: plain `colour`. (Not serialised: a texture is an
    /// image file the world file names.)
    #[serde(skip)]
    pub texture: Option<Arc<Frame>>,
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
            width: 320,
            height: 240,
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

/// A random patterned surface around a base colour, for objects a calibration invents (the look-alikes
/// of a target): plain, horizontal bands, vertical ribs, checks, dots or blotches, in the base colour and a
/// second colour drawn from `rng` (darker or lighter, or any), 128x64 texels.
pub fn random_surface(base: [u8; 3], rng: &mut impl RngExt) -> Frame {
    let (w, h) = (128usize, 64usize);
    let second: [u8; 3] = match rng.random_range(0..3) {
        0 => base.map(|c| (f64::from(c) * 0.55) as u8),
        1 => base.map(|c| (f64::from(c) * 1.3 + 30.0).min(255.0) as u8),
        _ => [0; 3].map(|_| rng.random_range(20..=235u8)),
    };
    let kind = rng.random_range(0..6);
    let period = rng.random_range(6..20usize);
    let width = rng.random_range(2..=period / 2);
    let blotches: Vec<(usize, usize, usize, usize)> = (0..if kind == 5 { 40 } else { 0 })
        .map(|_| {
            (rng.random_range(0..w), rng.random_range(0..h), rng.random_range(3..14), rng.random_range(2..8))
        })
        .collect();
    let mut pixels = vec![base; w * h];
    for y in 0..h {
        for x in 0..w {
            let on = match kind {
                1 => y % period < width,
                2 => x % period < width,
                3 => (x / period + y / period) % 2 == 1,
                4 => {
                    let (dx, dy) = (
                        (x % period) as f64 - period as f64 / 2.0,
                        (y % period) as f64 - period as f64 / 2.0,
                    );
                    dx.hypot(dy) < width as f64 / 1.5
                }
                5 => blotches.iter().any(|&(bx, by, bw, bh)| (x + w - bx) % w < bw && y >= by && y < by + bh),
                _ => false,
            };
            if on {
                pixels[y * w + x] = second;
            }
        }
    }
    Frame { width: w, height: h, pixels }
}

/// The texel at `(u, v)` (fractions of width, wrapping, and of height, clamped), nearest.
fn texel(tex: &Frame, u: f64, v: f64) -> [u8; 3] {
    if tex.width == 0 || tex.height == 0 {
        return [0; 3];
    }
    let col = ((u.rem_euclid(1.0) * tex.width as f64) as usize).min(tex.width - 1);
    let row = ((v.clamp(0.0, 1.0) * tex.height as f64) as usize).min(tex.height - 1);
    tex.pixels.get(row * tex.width + col).copied().unwrap_or([0; 3])
}

/// A room's light as the camera sees it: the matrix each colour under the reference light goes through (a
/// row per channel seen). Per-channel gains (von Kries: a diagonal matrix, `From<[f64; 3]>`) are what a
/// change of the light's colour does with narrow camera filters; a light of a narrow spectrum seen through
/// overlapping filters bleeds channels into each other ([`Light::mixed`]), which no gains can undo.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Light {
    /// `seen[ch] = sum over k of matrix[ch][k] * reference[k]`.
    pub matrix: [[f64; 3]; 3],
}

impl Light {
    /// The reference light.
    pub const REFERENCE: Light = Light { matrix: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]] };

    /// Per-channel `gains` after the cross-talk `mix` (rows: the channel seen; each row's share of the
    /// reference channels).
    pub fn mixed(gains: [f64; 3], mix: [[f64; 3]; 3]) -> Light {
        Light { matrix: [0, 1, 2].map(|ch| mix[ch].map(|m| gains[ch] * m)) }
    }

    /// A colour under the reference light as seen under this one.
    pub fn apply(&self, rgb: [f64; 3]) -> [f64; 3] {
        self.matrix.map(|row| row[0] * rgb[0] + row[1] * rgb[1] + row[2] * rgb[2])
    }
}

impl From<[f64; 3]> for Light {
    fn from(gains: [f64; 3]) -> Light {
        Light::mixed(gains, Light::REFERENCE.matrix)
    }
}

/// Renders the view from `pose`: the image and its labels. `light` is the room's illumination (per-channel
/// gains `[f64; 3]`, 1 = the reference light, or any [`Light`]); `seed` draws the sensor noise (±3 grey
/// levels).
pub fn render(
    map: &OccupancyGrid,
    camera: &Camera,
    pose: Pose2,
    objects: &[SceneObject],
    light: impl Into<Light>,
    seed: u64,
) -> (Frame, Vec<u8>) {
    let light: Light = light.into();
    let (w, h) = (camera.width, camera.height);
    let f = focal(camera);
    let mid = h as f64 / 2.0;
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let mut pixels = vec![[0u8; 3]; w * h];
    let mut labels = vec![0u8; w * h];
    // Rows a surface at perpendicular distance d of height top covers: from the floor line up.
    let rows = |d: f64, top: f64| {
        let d = d.max(0.05);
        (mid - f * (top - camera.eye_height) / d, mid + f * camera.eye_height / d)
    };
    let shade = |dist: f64| 0.85 + 0.15 / (1.0 + 0.03 * dist);
    // What each column shows: the wall's rows and shade, and the nearest object in front of it.
    struct Column {
        wall_top: f64,
        wall_bottom: f64,
        wall_shade: f64,
        // Object index, its rows, shade and texture column (or colour).
        object: Option<(usize, f64, f64, f64, f64)>,
    }
    let columns: Vec<Column> = (0..w)
        .map(|col| {
            let rel = column_angle(camera, col);
            let a = pose.yaw + rel;
            // Perpendicular distances (no fish-eye): along-ray distance times cos of the column's angle.
            let wall = raycast(map, pose.x, pose.y, a, camera.range) * rel.cos();
            let (wall_top, wall_bottom) = rows(wall, camera.wall_height);
            // The nearest object hit by this column's ray: its perpendicular distance, index and the hit's
            // place round it (a fraction of the turn from +x, anticlockwise).
            let (s, c) = a.sin_cos();
            let mut hit: Option<(f64, usize, f64)> = None;
            for (k, o) in objects.iter().enumerate() {
                let (dx, dy) = (o.x - pose.x, o.y - pose.y);
                let along = dx * c + dy * s;
                let across2 = dx * dx + dy * dy - along * along;
                if along <= 0.0 || across2 > o.radius * o.radius {
                    continue;
                }
                let t = along - (o.radius * o.radius - across2).sqrt();
                let d = t * rel.cos();
                if d < wall && hit.is_none_or(|(hd, _, _)| d < hd) {
                    let (hx, hy) = (pose.x + t * c - o.x, pose.y + t * s - o.y);
                    hit =
                        Some((d, k, hy.atan2(hx).rem_euclid(std::f64::consts::TAU) / std::f64::consts::TAU));
                }
            }
            let object = hit.map(|(d, k, u)| {
                let (top, bottom) = rows(d, objects[k].height);
                (k, top, bottom, shade(d), u)
            });
            Column { wall_top, wall_bottom, wall_shade: shade(wall), object }
        })
        .collect();
    // Colours in 1/256 grey levels, plus a half for rounding.
    let lit = |rgb: [f64; 3], shade: f64| light.apply(rgb).map(|v| (v * shade * 256.0 + 128.0) as i32);
    let walls: Vec<([i32; 3], [i32; 3])> =
        columns.iter().map(|c| (lit(CEILING_RGB, c.wall_shade), lit(WALL_RGB, c.wall_shade))).collect();
    for row in 0..h {
        let y = row as f64 + 0.5;
        let floor = lit(FLOOR_RGB, shade(camera.eye_height * f / (y - mid).max(0.5)));
        for (col, column) in columns.iter().enumerate() {
            let (base, label) = match column.object {
                Some((k, top, bottom, shade, u)) if y >= top && y <= bottom => {
                    let o = &objects[k];
                    let rgb = match &o.texture {
                        Some(tex) => texel(tex, u, (y - top) / (bottom - top).max(1e-9)),
                        None => o.colour,
                    };
                    (lit(rgb.map(f64::from), shade), OBJECT + k as u8)
                }
                _ if y < column.wall_top => (walls[col].0, CEILING),
                _ if y <= column.wall_bottom => (walls[col].1, WALL),
                _ => (floor, FLOOR),
            };
            // The noise: one draw per pixel, a byte per channel, uniform in ±3 grey levels.
            let noise = rng.random::<u64>();
            let px = [0, 1, 2].map(|ch| {
                let n = ((noise >> (8 * ch)) & 0xff) as i32 * 6 - 768;
                ((base[ch] + n) >> 8).clamp(0, 255) as u8
            });
            pixels[row * w + col] = px;
            labels[row * w + col] = label;
        }
    }
    (Frame { width: w, height: h, pixels }, labels)
}
