//! Synthetic-render checks of the vision engine on the simulated camera.
//!
//! [`motion_bootstrap_check`]: the camera stands in a room; an object the robot has never seen slides across
//! its view while another stands still; `hri-vision`'s [`learn_from_motion`] must learn the moving one (and
//! only it) from the frames, and [`recognise`] must find it in a later frame where it stands still somewhere
//! else. Ground truth is the renderer's label image.

use hri_nav::Pose2;
use hri_vision::bootstrap::{BootstrapParams, learn_from_motion, recognise};
use serde::{Deserialize, Serialize};

use crate::camera::{Camera, OBJECT, SceneObject, render};
use crate::world::World;
use crate::{Error, Result};

/// The scene of [`motion_bootstrap_check`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MotionCheckParams {
    /// The room the camera stands in (the first place in it with a clear view 4 m deep, 0.3 rad each side).
    pub room: String,
    /// The object that moves (its place is set by the check).
    pub moving: SceneObject,
    /// The object that stands still.
    pub still: SceneObject,
    /// Frames of the motion window.
    pub frames: usize,
    /// How far the moving object goes per frame, metres (across the view).
    pub step_m: f64,
    /// The light of the later frame (per-channel gains: a mild drift from the reference light).
    pub later_light: [f64; 3],
    /// The camera.
    pub camera: Camera,
    /// The learner.
    pub bootstrap: BootstrapParams,
    /// Seed of the sensor noise.
    pub seed: u64,
}

impl Default for MotionCheckParams {
    fn default() -> Self {
        MotionCheckParams {
            room: "room 1".into(),
            moving: SceneObject {
                class: "red cup".into(),
                colour: [200, 40, 40],
                x: 0.0,
                y: 0.0,
                radius: 0.12,
                height: 0.3,
                texture: None,
            },
            still: SceneObject {
                class: "green plant".into(),
                colour: [40, 150, 50],
                x: 0.0,
                y: 0.0,
                radius: 0.2,
                height: 0.5,
                texture: None,
            },
            frames: 12,
            step_m: 0.06,
            later_light: [0.95, 1.0, 1.05],
            camera: Camera::default(),
            bootstrap: BootstrapParams::default(),
            seed: 1,
        }
    }
}

/// What [`motion_bootstrap_check`] measured.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MotionCheck {
    /// Tracks followed through the window.
    pub tracks: usize,
    /// Of those, tracks that moved.
    pub moving_tracks: usize,
    /// Objects learned.
    pub learned: usize,
    /// Intersection over union of the first learned object's pixels with the moving object's true pixels
    /// in the last frame (0 when nothing was learned).
    pub learned_iou: f64,
    /// Whether any learned object is mostly the still object's pixels (it must not be).
    pub still_object_learned: bool,
    /// In the later frame (the moving object standing elsewhere): the share of the recognised pixels that
    /// are the object's (0 when not recognised).
    pub later_precision: f64,
    /// The share of the object's pixels recognised.
    pub later_recall: f64,
    /// Where the object's pixels are in the later frame, and where it was recognised (column centres).
    pub later_columns: (f64, f64),
}

impl MotionCheck {
    /// The check's verdict: the moving object learned (IoU at least 0.5), the still one not, and recognised
    /// later with precision and recall at least 0.8.
    pub fn passed(&self) -> bool {
        self.learned >= 1
            && self.learned_iou >= 0.5
            && !self.still_object_learned
            && self.later_precision >= 0.8
            && self.later_recall >= 0.8
    }
}

/// The first pose (free cells of the room in scan order, eight headings each) from which every ray within
/// 0.3 rad of the heading (where the check puts its objects) runs at least 4 m before a wall.
fn clear_view(world: &World, room: &hri_nav::CellRect) -> Option<Pose2> {
    let map = &world.map;
    let step = (0.25 / map.resolution()).max(1.0) as usize;
    for y in (room.y0..=room.y1).step_by(step) {
        for x in (room.x0..=room.x1).step_by(step) {
            let cell = hri_nav::Cell::new(x, y);
            if !map.is_free(cell) {
                continue;
            }
            let (px, py) = map.cell_center(cell);
            for k in 0..8 {
                let yaw = k as f64 * std::f64::consts::FRAC_PI_4;
                let clear = (-10..=10).all(|j| {
                    let a = yaw + 0.3 * f64::from(j) / 10.0;
                    hri_nav::raycast(map, px, py, a, 5.0) >= 4.0
                });
                if clear {
                    return Some(Pose2 { x: px, y: py, yaw });
                }
            }
        }
    }
    None
}

/// Runs the check in `world`'s map (see the module documentation).
pub fn motion_bootstrap_check(world: &World, params: &MotionCheckParams) -> Result<MotionCheck> {
    let room = world.layout.room(&params.room)?;
    if params.frames < 3 {
        return Err(Error::Param { field: "frames", message: format!("{}: need at least 3", params.frames) });
    }
    let map = &world.map;
    let pose = clear_view(world, &room.cells).ok_or_else(|| Error::Param {
        field: "room",
        message: format!("no place in {} looks 4 m into the open (within 0.3 rad of a heading)", params.room),
    })?;
    // Positions relative to the camera: `ahead` along its axis, `side` to its left.
    let (s, c) = pose.yaw.sin_cos();
    let place = |o: &SceneObject, ahead: f64, side: f64| SceneObject {
        x: pose.x + ahead * c - side * s,
        y: pose.y + ahead * s + side * c,
        ..o.clone()
    };
    let still = place(&params.still, 3.5, 0.7);
    let (mut frames, mut truth) = (Vec::new(), Vec::new());
    let half = params.step_m * (params.frames - 1) as f64 / 2.0;
    for k in 0..params.frames {
        let moving = place(&params.moving, 2.5, half - params.step_m * k as f64);
        let (f, labels) = render(
            map,
            &params.camera,
            pose,
            &[moving, still.clone()],
            [1.0; 3],
            params.seed ^ (k as u64) << 4,
        );
        frames.push(f);
        truth.push(labels);
    }
    let learned = learn_from_motion(&frames, &params.bootstrap)?;
    let last = truth.last().map(Vec::as_slice).unwrap_or(&[]);
    let is_moving = |l: u8| l == OBJECT;
    let is_still = |l: u8| l == OBJECT + 1;
    let iou = |pixels: &[usize], labels: &[u8]| {
        let inter = pixels.iter().filter(|&&i| is_moving(labels[i])).count();
        let truth = labels.iter().filter(|&&l| is_moving(l)).count();
        inter as f64 / (pixels.len() + truth - inter).max(1) as f64
    };
    let learned_iou = learned.objects.first().map_or(0.0, |o| iou(&o.blob.pixels, last));
    let still_object_learned = learned
        .objects
        .iter()
        .any(|o| 2 * o.blob.pixels.iter().filter(|&&i| is_still(last[i])).count() > o.blob.pixels.len());
    // Later: the object stands still, nearer and on the other side, the light slightly changed; the plant
    // where it was.
    let moving = place(&params.moving, 1.8, -0.5);
    let (later, labels) =
        render(map, &params.camera, pose, &[moving, still], params.later_light, params.seed ^ 0xfeed);
    let sightings = recognise(&learned, &later, params.bootstrap.min_pixels);
    let w = later.width;
    let column = |px: &mut dyn Iterator<Item = usize>| {
        let (s, n) = px.fold((0.0, 0usize), |(s, n), i| (s + (i % w) as f64, n + 1));
        if n == 0 { f64::NAN } else { s / n as f64 }
    };
    let true_pixels = labels.iter().filter(|&&l| is_moving(l)).count();
    let (later_precision, later_recall, seen_column) =
        match learned.objects.first().and_then(|o| sightings.iter().find(|s| s.label == o.label)) {
            Some(s) => {
                let hit = s.blob.pixels.iter().filter(|&&i| is_moving(labels[i])).count();
                (
                    hit as f64 / s.blob.pixels.len().max(1) as f64,
                    hit as f64 / true_pixels.max(1) as f64,
                    column(&mut s.blob.pixels.iter().copied()),
                )
            }
            None => (0.0, 0.0, f64::NAN),
        };
    let true_column = column(&mut (0..labels.len()).filter(|&i| is_moving(labels[i])));
    Ok(MotionCheck {
        tracks: learned.tracks,
        moving_tracks: learned.moving_tracks,
        learned: learned.objects.len(),
        learned_iou,
        still_object_learned,
        later_precision,
        later_recall,
        later_columns: (true_column, seen_column),
    })
}
