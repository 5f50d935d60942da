//! Teaching: how the robot learns what the target looks like before it searches ([`teach`]).
//!
//! - [`TeachMethod::Motion`] (the default): the person pushes the object across the floor through the
//!   camera's view ([`hri_sim::teaching`]); `hri-vision`'s bootstrap learning
//!   ([`hri_vision::bootstrap::learn_from_motion`]: corners tracked with pyramidal LK, clustered by velocity,
//!   the moving region grown against what is behind it) gives the object's pixels in the last frame, and
//!   only those pixels teach its colour. Its size comes from the image geometry: the row where its base
//!   meets the floor gives its distance through the camera model, its rows and columns its height and
//!   radius. The walls, floor and ceiling in the same view are labelled from the robot's own map and pose
//!   (which rows each column's wall covers), not from the renderer. The renderer's label of the object
//!   scores the learned mask ([`Teaching::mask_iou`]) and nothing else.
//! - [`TeachMethod::LabelledView`]: the renderer's labelled view of the object 1 m ahead, its size from the
//!   world file (the way the robot was taught before; kept for comparison).

use hri_bus::msg::Teaching;
use hri_nav::Pose2;
use hri_sim::World;
use hri_sim::camera::{Camera, OBJECT, SceneObject, focal, render};
use hri_sim::teaching::{TeachingParams, teaching_frames};
use hri_vision::Frame;
use hri_vision::bootstrap::{BootstrapParams, learn_from_motion};
use serde::{Deserialize, Serialize};

use super::TargetShape;
use super::appearance::PixelBox;
use crate::{Result, param};

/// How the person shows the robot the target.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TeachMethod {
    /// By moving it through the camera's view; the robot finds it by its motion.
    #[default]
    Motion,
    /// A view of it labelled by the renderer (its size from the world file).
    LabelledView,
}

impl TeachMethod {
    /// Its name in reports.
    pub fn name(self) -> &'static str {
        match self {
            TeachMethod::Motion => "motion",
            TeachMethod::LabelledView => "labelled_view",
        }
    }
}

/// Parameters of the teaching.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TeachParams {
    /// How.
    pub method: TeachMethod,
    /// Where and how the person moves the object.
    pub pass: TeachingParams,
    /// The bootstrap learning from motion.
    pub bootstrap: BootstrapParams,
}

impl TeachParams {
    /// Checks the fields; the error names the bad one.
    pub fn check(&self) -> Result<()> {
        self.pass.check()?;
        self.bootstrap.check()?;
        Ok(())
    }
}

/// What the teaching gives the vision node: a view with each pixel's label (the target [`OBJECT`], the
/// walls, floor and ceiling), what it knows of the target's shape, and the report.
#[derive(Clone, Debug)]
pub struct Taught {
    /// The view.
    pub view: Frame,
    /// Its labels.
    pub labels: Vec<u8>,
    /// The target's class and size.
    pub target: TargetShape,
    /// Its surface as the robot saw it ([`unwrap_surface`]): what its calibration renders it with.
    pub surface: Frame,
    /// The frames it was shown in, and its box in each (what its object models learn from:
    /// [`crate::perception::appearance::TargetAppearance::learn`]).
    pub examples: (Vec<Frame>, Vec<Option<PixelBox>>),
    /// How it went.
    pub report: Teaching,
}

/// The surface of an upright cylinder as one image shows it, unwrapped into a 128x64 texture (the
/// renderer's convention: columns round the object, the top row at its top): the visible half comes from
/// the object's `pixels` (indices into `frame`; their bounding box is the silhouette, each column at the
/// sine of its angle round the axis), the hidden half repeats it, and texels whose pixel is not the
/// object's take the mean colour of those that are.
pub fn unwrap_surface(frame: &Frame, pixels: &[usize]) -> Frame {
    let (tw, th) = (128usize, 64usize);
    let w = frame.width.max(1);
    let mut mine = vec![false; frame.pixels.len()];
    let (mut x0, mut x1, mut y0, mut y1) = (usize::MAX, 0, usize::MAX, 0);
    let mut sum = [0.0f64; 3];
    for &i in pixels.iter().filter(|&&i| i < frame.pixels.len()) {
        mine[i] = true;
        let (x, y) = (i % w, i / w);
        (x0, x1, y0, y1) = (x0.min(x), x1.max(x), y0.min(y), y1.max(y));
        (0..3).for_each(|c| sum[c] += f64::from(frame.pixels[i][c]));
    }
    let n = pixels.len().max(1) as f64;
    let mean = sum.map(|v| (v / n).round() as u8);
    if x0 > x1 {
        return Frame { width: tw, height: th, pixels: vec![mean; tw * th] };
    }
    let (cx, half) = ((x0 + x1 + 1) as f64 / 2.0, (x1 + 1 - x0) as f64 / 2.0);
    let rows = (y1 + 1 - y0) as f64;
    let mut out = Vec::with_capacity(tw * th);
    for ty in 0..th {
        let row = (y0 as f64 + (ty as f64 + 0.5) / th as f64 * rows) as usize;
        for tx in 0..tw {
            // Both halves of the turn map onto the visible one, its middle facing the camera.
            let u = ((tx as f64 + 0.5) / tw as f64 * 2.0).fract();
            let col = cx + (std::f64::consts::PI * (u - 0.5)).sin() * half;
            let i = row.min(y1) * w + (col.max(0.0) as usize).clamp(x0, x1);
            out.push(if mine[i] { frame.pixels[i] } else { mean });
        }
    }
    Frame { width: tw, height: th, pixels: out }
}

/// The labels of walls, floor and ceiling that the robot predicts for a view from its map and pose (the
/// wall each column's ray meets on the map, its top and base rows by the camera model); objects are not on
/// the map, so none is labelled.
fn surfaces_from_map(map: &hri_nav::OccupancyGrid, camera: &Camera, pose: Pose2) -> Vec<u8> {
    render(map, camera, pose, &[], [1.0; 3], 0).1
}

/// How far away and how big a thing standing on the floor is: [`size_from_geometry`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ThingSize {
    /// From the camera to the thing's front, metres.
    pub distance_m: f64,
    /// Its radius (an upright cylinder), metres.
    pub radius_m: f64,
    /// Its height above the floor, metres.
    pub height_m: f64,
}

/// The object's size from its pixels' extent (`x0..=x1`, `y0..=y1`) in an image from `camera`: its base row
/// on the floor gives the distance to its front, the top row its height, the columns its radius (an
/// upright cylinder: the silhouette's half-width is `r / sqrt(D^2 - r^2)` of the focal length at centre
/// distance `D`). `None` when the base is not below the horizon (it does not stand on the floor in view).
pub fn size_from_geometry(camera: &Camera, x: (usize, usize), y: (usize, usize)) -> Option<ThingSize> {
    let f = focal(camera);
    let mid = camera.height as f64 / 2.0;
    // Pixel `row` shows the object when `row + 0.5` lies between its top and base rows.
    let base = y.1 as f64 + 1.0;
    if base - mid < 1.0 || y.1 + 1 >= camera.height {
        return None;
    }
    let d = f * camera.eye_height / (base - mid);
    let height = camera.eye_height + (mid - y.0 as f64) * d / f;
    let k = (x.1 - x.0 + 1) as f64 / (2.0 * f);
    let radius = k * d * (k + (k * k + 1.0).sqrt());
    Some(ThingSize { distance_m: d, radius_m: radius, height_m: height })
}

/// The person shows the robot `world`'s target (`class`) as `params` say, seen through `camera`; `seed`
/// draws the sensor noise.
pub fn teach(world: &World, camera: &Camera, params: &TeachParams, seed: u64) -> Result<Taught> {
    params.check()?;
    let object = world.target_object();
    match params.method {
        TeachMethod::LabelledView => Ok(labelled_view(world, camera, object, seed)),
        TeachMethod::Motion => by_motion(world, camera, object, params, seed),
    }
}

fn labelled_view(world: &World, camera: &Camera, object: &SceneObject, seed: u64) -> Taught {
    let p = world.start;
    let shown = SceneObject { x: p.x + p.yaw.cos(), y: p.y + p.yaw.sin(), ..object.clone() };
    let (view, labels) = render(&world.map, camera, p, std::slice::from_ref(&shown), [1.0; 3], seed ^ 0x7eac);
    let target = TargetShape { class: object.class.clone(), radius: object.radius, height: object.height };
    let mine: Vec<usize> = (0..labels.len()).filter(|&i| labels[i] == OBJECT).collect();
    let surface = unwrap_surface(&view, &mine);
    let mask_pixels = mine.len() as u32;
    let report = Teaching {
        method: TeachMethod::LabelledView.name().into(),
        frames: 1,
        mask_pixels,
        mask_iou: None,
        radius_m: object.radius,
        height_m: object.height,
        distance_m: 1.0 - object.radius,
        turn_deg: 0.0,
        place: 0,
    };
    let examples = (vec![view.clone()], vec![box_of(&mine, view.width)]);
    Taught { view, labels, target, surface, examples, report }
}

/// The bounding box of some pixel indices in an image `width` wide.
fn box_of(pixels: &[usize], width: usize) -> Option<PixelBox> {
    let w = width.max(1);
    let xs = pixels.iter().map(|i| i % w);
    let ys = pixels.iter().map(|i| i / w);
    Some(PixelBox { x0: xs.clone().min()?, y0: ys.clone().min()?, x1: xs.max()?, y1: ys.max()? })
}

fn by_motion(
    world: &World,
    camera: &Camera,
    object: &SceneObject,
    params: &TeachParams,
    seed: u64,
) -> Result<Taught> {
    let shown = teaching_frames(world, object, camera, &params.pass, seed ^ 0x7eac)?;
    let learned = learn_from_motion(&shown.frames, &params.bootstrap)?;
    let Some(found) = learned.objects.iter().max_by_key(|o| o.blob.pixels.len()) else {
        return Err(param(
            "teaching",
            format!(
                "the person moved the {} through the view but nothing moving was found ({} corners tracked, {} of them moved); teach it with a labelled view",
                object.class, learned.tracks, learned.moving_tracks
            ),
        ));
    };
    let blob = &found.blob;
    let Some(last) = shown.frames.last() else {
        return Err(param("teaching", "no frames"));
    };
    let Some(ThingSize { distance_m: distance, radius_m: radius, height_m: height }) =
        size_from_geometry(camera, (blob.x0, blob.x1), (blob.y0, blob.y1))
    else {
        return Err(param(
            "teaching",
            format!(
                "the moving region (rows {}-{}) does not stand on the floor in view: its size cannot be measured; teach it with a labelled view",
                blob.y0, blob.y1
            ),
        ));
    };
    let mut labels = surfaces_from_map(&world.map, camera, shown.pass.pose);
    for &i in &blob.pixels {
        labels[i] = OBJECT;
    }
    // The score: the learned mask against the renderer's label of the object in the same frame.
    let truth = shown.labels.last().map(|l| l.as_slice()).unwrap_or(&[]);
    let inter = blob.pixels.iter().filter(|&&i| truth.get(i) == Some(&OBJECT)).count();
    let union = blob.pixels.len() + truth.iter().filter(|&&l| l == OBJECT).count() - inter;
    let report = Teaching {
        method: TeachMethod::Motion.name().into(),
        frames: shown.frames.len() as u32,
        mask_pixels: blob.pixels.len() as u32,
        mask_iou: Some(inter as f64 / union.max(1) as f64),
        radius_m: radius,
        height_m: height,
        distance_m: distance,
        turn_deg: hri_nav::wrap_angle(shown.pass.pose.yaw - world.start.yaw).to_degrees(),
        place: params.pass.place as u32,
    };
    let target = TargetShape { class: object.class.clone(), radius, height };
    let surface = unwrap_surface(last, &blob.pixels);
    // Where it was in the earlier frames: its last box moved back along its velocity.
    let window = shown.frames.len() - 1;
    let (w, h) = (camera.width as f64, camera.height as f64);
    let boxes = (0..shown.frames.len())
        .map(|k| {
            let back = (window - k) as f64;
            let (dx, dy) = (f64::from(found.velocity[0]) * back, f64::from(found.velocity[1]) * back);
            let (x0, x1) = (blob.x0 as f64 - dx, blob.x1 as f64 - dx);
            let (y0, y1) = (blob.y0 as f64 - dy, blob.y1 as f64 - dy);
            // Only where it is wholly in view.
            (x0 >= 0.0 && y0 >= 0.0 && x1 < w && y1 < h).then(|| PixelBox {
                x0: x0.round() as usize,
                y0: y0.round() as usize,
                x1: (x1.round() as usize).min(camera.width - 1),
                y1: (y1.round() as usize).min(camera.height - 1),
            })
        })
        .collect();
    let examples = (shown.frames.clone(), boxes);
    Ok(Taught { view: last.clone(), labels, target, surface, examples, report })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_size_of_a_rendered_cylinder_comes_back_from_its_pixels() {
        let cam = Camera::default();
        let map = hri_nav::OccupancyGrid::free(200, 200, 0.05).unwrap();
        for (d, r, h) in [(1.6, 0.2, 0.5), (2.2, 0.12, 0.3), (1.4, 0.15, 0.9)] {
            let o = SceneObject {
                class: "x".into(),
                colour: [200, 0, 0],
                x: 2.0 + d,
                y: 5.0,
                radius: r,
                height: h,
                texture: None,
            };
            let (_, labels) = render(&map, &cam, Pose2 { x: 2.0, y: 5.0, yaw: 0.0 }, &[o], [1.0; 3], 1);
            let px: Vec<usize> = (0..labels.len()).filter(|&i| labels[i] == OBJECT).collect();
            let (xs, ys): (Vec<usize>, Vec<usize>) =
                px.iter().map(|&i| (i % cam.width, i / cam.width)).unzip();
            let x = (*xs.iter().min().unwrap(), *xs.iter().max().unwrap());
            let y = (*ys.iter().min().unwrap(), *ys.iter().max().unwrap());
            let ThingSize { distance_m: dist, radius_m: radius, height_m: height } =
                size_from_geometry(&cam, x, y).unwrap();
            assert!((dist - (d - r)).abs() < 0.1 * d, "distance {dist} for {d}");
            assert!((radius - r).abs() < 0.25 * r + 0.02, "radius {radius} for {r}");
            assert!((height - h).abs() < 0.15 * h + 0.02, "height {height} for {h}");
        }
        assert_eq!(size_from_geometry(&cam, (10, 20), (10, 50)), None, "above the horizon");
    }

    #[test]
    fn the_surface_unwrapped_from_a_view_is_the_side_it_showed() {
        // The top half red, the bottom half of the facing side yellow, the far side blue.
        let (tw, th) = (64usize, 16usize);
        let texture = Frame {
            width: tw,
            height: th,
            pixels: (0..tw * th)
                .map(|i| {
                    let (u, v) = (i % tw, i / tw);
                    if (16..48).contains(&u) {
                        [30, 30, 220]
                    } else if v < th / 2 {
                        [220, 30, 30]
                    } else {
                        [220, 210, 30]
                    }
                })
                .collect(),
        };
        let cam = Camera::default();
        let map = hri_nav::OccupancyGrid::free(200, 200, 0.05).unwrap();
        let o = SceneObject {
            class: "drum".into(),
            colour: [0; 3],
            x: 5.0,
            y: 5.0,
            radius: 0.25,
            height: 0.6,
            texture: Some(std::sync::Arc::new(texture)),
        };
        // From +x, the side facing +x (u near 0) is in view.
        let (frame, labels) =
            render(&map, &cam, Pose2 { x: 6.6, y: 5.0, yaw: std::f64::consts::PI }, &[o], [1.0; 3], 1);
        let mine: Vec<usize> = (0..labels.len()).filter(|&i| labels[i] == OBJECT).collect();
        let surface = unwrap_surface(&frame, &mine);
        assert_eq!((surface.width, surface.height), (128, 64));
        let reddish = |p: &[u8; 3]| p[0] > 150 && p[1] < 100 && p[2] < 100;
        let yellowish = |p: &[u8; 3]| p[0] > 150 && p[1] > 150 && p[2] < 100;
        let top = &surface.pixels[..128 * 28];
        let bottom = &surface.pixels[128 * 36..];
        assert!(top.iter().filter(|p| reddish(p)).count() > top.len() * 9 / 10);
        assert!(bottom.iter().filter(|p| yellowish(p)).count() > bottom.len() * 9 / 10);
        // Nothing of the hidden blue side.
        assert!(surface.pixels.iter().all(|p| p[2] < 150));
        // No pixels: the mean colour everywhere.
        let empty = unwrap_surface(&frame, &[]);
        assert!(empty.pixels.iter().all(|p| *p == empty.pixels[0]));
    }
}
