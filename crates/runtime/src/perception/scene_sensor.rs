//! The HL sensor model measured from the lower levels: how often a scene analysis (a capture of `views`
//! images turning on the spot, each analysed by the image analyser, the IL/LL hierarchy included) detects the
//! target in its scene cell at each Chebyshev distance from the viewpoint, and how often it reports a
//! detection in a wrong cell of the view. [`measure_scene_sensor`] renders captures from random viewpoints
//! of the map with the taught target (in view in `target_share` of them) and random other objects, runs the
//! robot's own analysis ([`ImageAnalyser`]) on every image and reads the result the way the planner does
//! (`Planner::analyse`: the most probable detection, of equal ones the nearest, mapped to its scene cell).
//! The counts update the planner's hand-set rates (a prior worth a few captures) into a [`SensorModel`],
//! which the mission gives the planner instead.

use std::f64::consts::{PI, TAU};

use hri_nav::{Cell, OccupancyGrid, Pose2, inflate};
use hri_search::{SceneMap, SensorModel};
use hri_sim::camera::{SceneObject, render};
use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use hri_vision::Frame;

use super::analyser::{ImageAnalyser, best_detection, seen_at};
use crate::decision::stand_cell;
use crate::{Result, param};

/// How the HL sensor model is measured.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SceneSensorParams {
    /// Captures rendered and analysed.
    pub samples: usize,
    /// The share of captures with the target in view (in a random cell of the view).
    pub target_share: f64,
    /// Other objects per capture, drawn from 0 to this many: one in four in the target's colour within ±45
    /// per channel (a look-alike), the rest in any colour; 0.08-0.35 m in radius, 0.2-1.2 m tall.
    pub max_others: usize,
    /// How many captures the prior rates (the planner's hand-set model) weigh: each measured rate is
    /// (successes + prior · p₀) / (trials + prior), so that a distance with few captures keeps near `p₀`.
    pub prior_weight: f64,
    /// Seed of the viewpoints, objects and lights.
    pub seed: u64,
}

impl Default for SceneSensorParams {
    fn default() -> Self {
        SceneSensorParams {
            samples: 300,
            target_share: 0.75,
            max_others: 2,
            prior_weight: 4.0,
            seed: 0x5ce4e,
        }
    }
}

impl SceneSensorParams {
    /// Checks the fields; the error names the bad one.
    pub fn check(&self) -> Result<()> {
        if self.samples == 0 {
            return Err(param("scene_sensor.samples", "measure on at least one capture"));
        }
        if !(self.target_share > 0.0 && self.target_share < 1.0) {
            return Err(param(
                "scene_sensor.target_share",
                format!("{} must be in (0, 1): both kinds of capture are needed", self.target_share),
            ));
        }
        if !(self.prior_weight > 0.0 && self.prior_weight.is_finite()) {
            return Err(param(
                "scene_sensor.prior_weight",
                format!("{} must be positive", self.prior_weight),
            ));
        }
        Ok(())
    }
}

/// What [`measure_scene_sensor`] counted, and the model made from it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SceneSensorCalibration {
    /// The measured model: `detection[d]` = (hits + w·p₀) / (trials + w) at distance `d`, `false_positive`
    /// = (false detections + w·p₀) / (captures without a right detection + w), with `w` the prior weight
    /// and `p₀` the prior (hand-set) rate.
    pub sensor: SensorModel,
    /// Captures with the target in view at each Chebyshev distance.
    pub trials: Vec<usize>,
    /// Of those, the ones that detected it in its cell.
    pub hits: Vec<usize>,
    /// Captures without a detection in the target's cell (the target elsewhere or missed).
    pub misses: usize,
    /// Of those, the ones with a detection in a cell of the view.
    pub false_detections: usize,
    /// Captures rendered and analysed.
    pub captures: usize,
    /// Images rendered and analysed.
    pub images: usize,
    /// Wall-clock seconds the measurement took (it varies by machine: reported, never logged in the
    /// recording).
    #[serde(default)]
    pub seconds: f64,
}

impl SceneSensorCalibration {
    /// One line for the event log.
    pub fn summary(&self) -> String {
        let det: Vec<String> = self
            .sensor
            .detection
            .iter()
            .zip(self.hits.iter().zip(&self.trials))
            .map(|(p, (h, n))| format!("{p:.2} ({h}/{n})"))
            .collect();
        format!(
            "HL sensor measured on {} rendered captures ({} images) through the vision node: detection by scene distance 0..{}: {}; false positives {:.3} ({}/{})",
            self.captures,
            self.images,
            self.sensor.range,
            det.join(", "),
            self.sensor.false_positive,
            self.false_detections,
            self.misses
        )
    }
}

/// A free cell of `grid` inside scene cell `c` (blocks of `block` cells), drawn at random, at least
/// `clear` metres from each of `away` (centre, radius) pairs; `None` after 30 tries.
fn place_in(
    grid: &OccupancyGrid,
    c: Cell,
    block: usize,
    clear: f64,
    away: &[(f64, f64, f64)],
    rng: &mut Xoshiro256PlusPlus,
) -> Option<(f64, f64)> {
    for _ in 0..30 {
        let (x, y) = (c.x * block + rng.random_range(0..block), c.y * block + rng.random_range(0..block));
        let Some(f) = grid.checked_cell(x as i64, y as i64) else { continue };
        if !grid.is_free(f) {
            continue;
        }
        let (wx, wy) = grid.cell_center(f);
        if away.iter().all(|(ax, ay, r)| (ax - wx).hypot(ay - wy) > r + clear) {
            return Some((wx, wy));
        }
    }
    None
}

/// Measures the HL sensor model of `vision` on `map` (see the module's documentation): `scene` is the
/// planner's scene map (its view per cell, and its sensor: the range and the prior rates), `block` its
/// scene cell size in map cells, `views` the images per capture and `robot_radius` where the robot can stand.
pub fn measure_scene_sensor(
    vision: &ImageAnalyser,
    map: &OccupancyGrid,
    scene: &SceneMap,
    block: usize,
    views: u32,
    robot_radius: f64,
    params: &SceneSensorParams,
) -> Result<SceneSensorCalibration> {
    params.check()?;
    let mut analyser = vision.clone();
    let cam = analyser.camera().clone();
    let target = analyser.target().clone();
    let colour = analyser.taught_colour();
    let taught = analyser.target_object();
    let range = scene.sensor().range;
    let grid = scene.grid();
    // Viewpoints as the planner makes them: each scene cell's free cell of the inflated map nearest its
    // centre.
    let inflated = inflate(map, robot_radius);
    let viewpoints: Vec<(Cell, Cell)> = (0..grid.len())
        .map(|i| grid.cell(i))
        .filter(|&c| !scene.view(c).is_empty())
        .filter_map(|c| stand_cell(&inflated, c, block, |f| inflated.is_free(f)).map(|f| (c, f)))
        .collect();
    if viewpoints.is_empty() {
        return Err(param("map", "no scene cell the robot can stand in to measure the HL sensor from"));
    }
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(params.seed);
    let (mut trials, mut hits) = (vec![0usize; range + 1], vec![0usize; range + 1]);
    let (mut misses, mut false_detections, mut images) = (0usize, 0usize, 0usize);
    for sample in 0..params.samples {
        let (v, stand) = viewpoints[rng.random_range(0..viewpoints.len())];
        let (x, y) = map.cell_center(stand);
        let pose = Pose2 { x, y, yaw: rng.random_range(-PI..PI) };
        let view = scene.view(v);
        let mut objects: Vec<SceneObject> = Vec::new();
        let mut taken = vec![(x, y, robot_radius)];
        let mut truth = None;
        if rng.random::<f64>() < params.target_share {
            let t = grid.cell(view[rng.random_range(0..view.len())] as usize);
            if let Some((ox, oy)) = place_in(map, t, block, target.radius + 0.05, &taken, &mut rng) {
                objects.push(SceneObject { x: ox, y: oy, ..taught.clone() });
                taken.push((ox, oy, target.radius));
                truth = Some(t);
            }
        }
        for k in 0..rng.random_range(0..=params.max_others) {
            let colour = if rng.random::<f64>() < 0.25 {
                colour.map(|c| (i32::from(c) + rng.random_range(-45..=45)).clamp(0, 255) as u8)
            } else {
                [0; 3].map(|_| rng.random_range(20..=235u8))
            };
            let (radius, height) = (rng.random_range(0.08..0.35), rng.random_range(0.2..1.2));
            let c = grid.cell(view[rng.random_range(0..view.len())] as usize);
            if let Some((ox, oy)) = place_in(map, c, block, radius + 0.05, &taken, &mut rng) {
                let texture = (rng.random::<f64>() < 0.75)
                    .then(|| std::sync::Arc::new(hri_sim::camera::random_surface(colour, &mut rng)));
                objects.push(SceneObject {
                    class: format!("other {k}"),
                    colour,
                    x: ox,
                    y: oy,
                    radius,
                    height,
                    texture,
                });
                taken.push((ox, oy, radius));
            }
        }
        let light = [0; 3].map(|_| rng.random_range(0.92..1.08));
        // The capture's views render in parallel (each from its own seed); the analysis runs in order.
        let frames: Vec<Frame> = (0..views.max(1))
            .into_par_iter()
            .map(|k| {
                let offset = TAU * f64::from(k) / f64::from(views.max(1));
                let pose = Pose2 { yaw: pose.yaw + offset, ..pose };
                render(map, &cam, pose, &objects, light, params.seed ^ ((sample as u64) << 12) ^ u64::from(k))
                    .0
            })
            .collect();
        let mut seen = Vec::new();
        for (k, frame) in frames.iter().enumerate() {
            let offset = TAU * k as f64 / f64::from(views.max(1));
            images += 1;
            seen.extend(analyser.analyse_frame(frame, images as u64, offset)?.detection);
        }
        // As the planner reads a capture: the most probable detection, of equal ones the nearest.
        let observed = best_detection(&seen, &target.class).and_then(|d| {
            let (x, y) = seen_at(pose, d);
            let c = map.world_to_cell(x, y)?;
            let s = grid.checked_cell((c.x / block) as i64, (c.y / block) as i64)?;
            view.contains(&(grid.index(s) as u32)).then_some(s)
        });
        if let Some(t) = truth {
            let d = v.chebyshev(t);
            trials[d] += 1;
            if observed == Some(t) {
                hits[d] += 1;
                continue;
            }
        }
        misses += 1;
        if observed.is_some() {
            false_detections += 1;
        }
    }
    let (prior, w) = (scene.sensor(), params.prior_weight);
    let rate = |k: usize, n: usize, p0: f64| (k as f64 + w * p0) / (n as f64 + w);
    let detection = (0..=range).map(|d| rate(hits[d], trials[d], prior.detection[d])).collect();
    let false_positive = rate(false_detections, misses, prior.false_positive);
    let sensor = SensorModel { range, detection, false_positive };
    sensor.check().map_err(|e| param("scene_sensor", e.to_string()))?;
    Ok(SceneSensorCalibration {
        sensor,
        trials,
        hits,
        misses,
        false_detections,
        captures: params.samples,
        images,
        seconds: 0.0,
    })
}
