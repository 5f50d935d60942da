use hri_sim::camera::{self, CEILING, Camera, FLOOR, OBJECT, WALL};
use hri_vision::{
    ColourMap, ColourSpace, DetectorParams, Frame, Illumination, IlluminationSet, Judgement, LabelModels,
    LookupTable, ModelKind, Selection,
};
use serde::{Deserialize, Serialize};

use crate::msg::{Detection, ImageMsg, Message, Roi, Time, VPack};
use crate::{Context, Interface, Node, Result, param};

/// Parameters of the vision node.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct VisionParams {
    /// The camera the images come from (its geometry turns pixels into bearings and distances).
    pub camera: Camera,
    /// Target pixels an image needs for a detection.
    pub min_target_pixels: usize,
    /// Bits per channel of the pixel → label look-up table.
    pub lut_bits: u32,
    /// Seconds one image takes to analyse.
    pub seconds_per_image: f64,
    /// Judge each image's light against the lights known and adapt the colour models to a new one.
    pub adapt_to_light: bool,
    /// The light-change detector.
    pub detector: DetectorParams,
    /// The least distance (symmetric KL of chromaticity histograms) taken as a change of light: the
    /// detector's own threshold, from the spread of sub-views of one image, is far tighter on bare walls
    /// than the differences between views of them under one light (0.01–0.1 measured in the office; real
    /// changes measured 6–19).
    pub light_threshold_floor: f64,
}

impl Default for VisionParams {
    fn default() -> Self {
        VisionParams {
            camera: Camera::default(),
            min_target_pixels: 8,
            lut_bits: 6,
            seconds_per_image: 0.5,
            adapt_to_light: true,
            detector: DetectorParams::default(),
            light_threshold_floor: 0.25,
        }
    }
}

/// What the node knows of the target: its class and size (from the view it was shown).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TargetShape {
    /// Its class.
    pub class: String,
    /// Its radius, metres.
    pub radius: f64,
    /// Its height, metres.
    pub height: f64,
}

/// `vs_vision`: labels each `camera/image` with colour models learned from a view of the target the
/// person showed (target, wall, floor, ceiling; Gaussians in chromaticity, through a look-up table), and
/// publishes a `v_pack` per image: the target, when enough of its pixels are seen, in the direction of its
/// pixels, at the distance its apparent size gives.
///
/// It also watches the light (`hri-vision`'s illumination detector on the upper half of each image, where
/// the walls and ceiling are): a light it knows switches to that light's models; a new one is adapted to
/// from the known surfaces (walls and ceiling above, the floor in front: per-channel gains fitted to their
/// stored pixels, applied to every label's samples, models refitted) and added to the lights it knows.
pub struct VisionNode {
    params: VisionParams,
    target: TargetShape,
    lights: IlluminationSet,
    luts: Vec<LookupTable>,
    current: usize,
}

/// The upper half of an image: walls and ceiling, whatever the robot faces.
fn upper_half(frame: &Frame) -> Frame {
    Frame {
        width: frame.width,
        height: frame.height / 2,
        pixels: frame.pixels[..frame.width * (frame.height / 2)].to_vec(),
    }
}

/// The bottom rows of an image: the floor in front of the robot.
fn floor_rows(frame: &Frame) -> Vec<[u8; 3]> {
    let rows = (frame.height / 12).max(1);
    frame.pixels[frame.width * (frame.height - rows)..].to_vec()
}

impl VisionNode {
    /// Learns the colour models from a labelled view (`labels` per pixel: [`OBJECT`] for the target,
    /// [`WALL`], [`FLOOR`], [`CEILING`]).
    pub fn learn(
        view: &Frame,
        labels: &[u8],
        target: TargetShape,
        params: VisionParams,
    ) -> Result<VisionNode> {
        if labels.len() != view.pixels.len() {
            return Err(param("labels", format!("{} labels for {} pixels", labels.len(), view.pixels.len())));
        }
        let mut samples: Vec<(u8, Vec<[u8; 3]>)> = [OBJECT, WALL, FLOOR, CEILING]
            .iter()
            .map(|&l| {
                (l, view.pixels.iter().zip(labels).filter(|(_, x)| **x == l).map(|(p, _)| *p).collect())
            })
            .collect();
        samples.retain(|(_, px)| px.len() >= hri_vision::model::MIN_PIXELS);
        if !samples.iter().any(|(l, _)| *l == OBJECT) {
            return Err(param("view", "the view shows too little of the target to learn its colour"));
        }
        let models = LabelModels::fit(
            ColourSpace::Chromaticity,
            &samples,
            &Selection::Fixed(ModelKind::Gmm { k: 1 }),
        )?;
        let lut = LookupTable::build(&models, params.lut_bits)?;
        let mut lights = IlluminationSet::new(params.detector.clone())?;
        let surfaces: Vec<[u8; 3]> = view
            .pixels
            .iter()
            .zip(labels)
            .filter(|(_, l)| matches!(**l, WALL | CEILING))
            .map(|(p, _)| *p)
            .collect();
        let surfaces = Frame { width: surfaces.len(), height: 1, pixels: surfaces };
        let mut first =
            Illumination::learn("the light shown in", &surfaces, Some(models), samples, &params.detector)?;
        first.threshold = first.threshold.max(params.light_threshold_floor);
        lights.lights.push(first);
        Ok(VisionNode { params, target, lights, luts: vec![lut], current: 0 })
    }

    /// Judges the image's light and switches or adapts the models; says what it did.
    fn watch_light(&mut self, frame: &Frame) -> Result<Option<String>> {
        // The light is judged on the walls and ceiling the current models recognise in the upper half (the
        // known surfaces; objects in view would change the colours seen without any change of light); when
        // they recognise too few (a strong change), on the whole upper half.
        let half = upper_half(frame);
        let lut = &self.luts[self.current];
        let surfaces: Vec<[u8; 3]> =
            half.pixels.iter().filter(|p| matches!(lut.label(**p), WALL | CEILING)).copied().collect();
        let objects = half.pixels.iter().filter(|p| lut.label(**p) == OBJECT).count();
        let up = if surfaces.len() * 4 >= half.pixels.len() {
            Frame { width: surfaces.len(), height: 1, pixels: surfaces }
        } else if objects * 10 < half.pixels.len() {
            half
        } else {
            // Mostly the target in view: no judgement of the light from this image.
            return Ok(None);
        };
        // The light in use stays while it explains the image (no flipping between lights that both do).
        let d = self.lights.distances(&up)?;
        if d[self.current] <= self.lights.lights[self.current].threshold {
            return Ok(None);
        }
        match self.lights.judge(&up)? {
            Judgement::Known { index, .. } if index == self.current => Ok(None),
            Judgement::Known { index, distance } => {
                self.current = index;
                let name = &self.lights.lights[index].name;
                Ok(Some(format!(
                    "light change: {name} again (distance {distance:.3}); switched to its models"
                )))
            }
            Judgement::New { nearest, distance } => {
                let threshold = self.lights.lights[nearest].threshold;
                let stored = &self.lights.lights[self.current];
                // The known surfaces in the new image; the target's pixels (by the current models) left out.
                let lut = &self.luts[self.current];
                let not_target = |p: &&[u8; 3]| lut.label(**p) != OBJECT;
                let known = [
                    (WALL, up.pixels.iter().filter(not_target).copied().collect::<Vec<_>>()),
                    (FLOOR, floor_rows(frame).iter().filter(not_target).copied().collect()),
                ];
                // Von Kries gains from the known surfaces' stored pixels to their pixels now, applied to every
                // label's samples; the models refitted on them (what `hri_vision::adapt` does with channel
                // gains, kept here because the mapped samples are stored with the new light).
                type Pixels = Vec<Vec<[u8; 3]>>;
                let (old, new): (Pixels, Pixels) = known
                    .iter()
                    .filter(|(_, px)| !px.is_empty())
                    .filter_map(|(l, px)| {
                        stored.samples.iter().find(|s| s.0 == *l).map(|s| (s.1.clone(), px.clone()))
                    })
                    .unzip();
                let gains = ColourMap::fit_gain(&old, &new);
                let samples: Vec<(u8, Vec<[u8; 3]>)> = stored
                    .samples
                    .iter()
                    .map(|(l, px)| (*l, px.iter().map(|p| gains.apply(*p)).collect()))
                    .collect();
                let models = LabelModels::fit(
                    ColourSpace::Chromaticity,
                    &samples,
                    &Selection::Fixed(ModelKind::Gmm { k: 1 }),
                )?;
                let name = format!("light {}", self.lights.lights.len() + 1);
                let mut light =
                    Illumination::learn(&name, &up, Some(models.clone()), samples, &self.params.detector)?;
                // One image's sub-views understate how much views differ under one light (a bare wall varies
                // little); the teaching view's spread is the floor.
                light.threshold = light.threshold.max(self.params.light_threshold_floor);
                self.lights.lights.push(light);
                self.luts.push(LookupTable::build(&models, self.params.lut_bits)?);
                self.current = self.lights.lights.len() - 1;
                Ok(Some(format!(
                    "light change detected (distance {distance:.3} to the nearest known light, expected below {threshold:.3}); learned models for {name} from the walls and floor"
                )))
            }
        }
    }

    /// The target's detection in one image, if any.
    fn detect(&self, img: &ImageMsg) -> (Option<Detection>, Vec<Roi>) {
        let cam = &self.params.camera;
        let (w, h) = (img.width as usize, img.height as usize);
        if w != cam.width || h != cam.height || img.rgb.len() != w * h * 3 {
            return (None, Vec::new());
        }
        let target: Vec<bool> = img
            .rgb
            .chunks_exact(3)
            .map(|p| self.luts[self.current].label([p[0], p[1], p[2]]) == OBJECT)
            .collect();
        let total = target.iter().filter(|t| **t).count();
        if total < self.params.min_target_pixels {
            return (None, Vec::new());
        }
        // The blob: its bounding box and the mean column of its pixels (the bearing).
        let (mut x0, mut x1, mut y0, mut y1, mut col_sum) = (w, 0, h, 0, 0usize);
        for (i, _) in target.iter().enumerate().filter(|(_, t)| **t) {
            let (col, row) = (i % w, i / w);
            (x0, x1, y0, y1) = (x0.min(col), x1.max(col), y0.min(row), y1.max(row));
            col_sum += col;
        }
        let roi = Roi { x: x0 as u32, y: y0 as u32, w: (x1 + 1 - x0) as u32, h: (y1 + 1 - y0) as u32 };
        let (f, mid) = (camera::focal(cam), h as f64 / 2.0);
        let centre = col_sum as f64 / total as f64;
        let rel = ((w as f64 / 2.0 - (centre + 0.5)) / f).atan();
        // The distance from what the image's edges did not cut: the bottom row (the floor line at d is
        // eye_height·f/d below the middle), else the top row (the object's known height above or below the
        // eye), else the width (2·radius·f/d). The image shows the near side; the centre is a radius further.
        let t = &self.target;
        let depth = if y1 + 1 < h {
            cam.eye_height * f / (y1 as f64 + 0.5 - mid).max(0.5)
        } else if y0 > 0 && (t.height - cam.eye_height).abs() > 0.02 {
            f * (t.height - cam.eye_height) / (mid - (y0 as f64 + 0.5))
        } else {
            2.0 * t.radius * f / roi.w.max(1) as f64
        };
        if !(depth.is_finite() && depth > 0.0) {
            return (None, vec![roi]);
        }
        let d = depth / rel.cos() + t.radius;
        let n = total as f64;
        let probability = n / (n + self.params.min_target_pixels as f64);
        let det = Detection {
            class: self.target.class.clone(),
            distance: d,
            bearing: hri_nav::wrap_angle(img.yaw_offset + rel),
            probability,
        };
        (Some(det), vec![roi])
    }
}

impl Node for VisionNode {
    fn name(&self) -> &str {
        "vs_vision"
    }

    fn interface(&self) -> Interface {
        Interface::new(&["camera/image"], &["v_pack"], None)
    }

    fn on_message(&mut self, ctx: &mut Context, _topic: &str, msg: &Message) -> Result<()> {
        let Message::Image(img) = msg else { return Ok(()) };
        let cam = &self.params.camera;
        if self.params.adapt_to_light
            && img.width as usize == cam.width
            && img.height as usize == cam.height
            && img.rgb.len() == cam.width * cam.height * 3
        {
            let frame = Frame {
                width: cam.width,
                height: cam.height,
                pixels: img.rgb.chunks_exact(3).map(|p| [p[0], p[1], p[2]]).collect(),
            };
            if let Some(what) = self.watch_light(&frame)? {
                ctx.log(what);
            }
        }
        let (det, rois) = self.detect(img);
        let pack = VPack {
            image_id: img.id,
            capture_id: img.capture_id,
            detections: det.into_iter().collect(),
            rois,
        };
        ctx.publish_after(Time::from_secs(self.params.seconds_per_image), "v_pack", Message::VPack(pack))
    }
}
