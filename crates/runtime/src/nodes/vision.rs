use hri_sim::camera::{self, CEILING, Camera, FLOOR, OBJECT, WALL};
use hri_vision::{
    ColourMap, ColourSpace, DetectorParams, Frame, Illumination, IlluminationSet, Judgement, LabelModels,
    LookupTable, ModelKind, Selection,
};
use serde::{Deserialize, Serialize};

use super::roi_analysis::{
    self, Blob, Calibration, Hierarchy, HierarchyParams, ImageReport, OperatorContext,
};
use super::scene_sensor::SceneSensorCalibration;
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
    /// The IL/LL analysis of the image's regions of interest.
    #[serde(default)]
    pub hierarchy: HierarchyParams,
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
            hierarchy: HierarchyParams::default(),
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
/// publishes a `v_pack` per image. With the hierarchy ([`VisionNode::calibrate`]), the image's target-coloured
/// blobs are its ROIs: the IL policy chooses which to analyse, the LL policy which operators (`colour`,
/// `size`) to run on it, and the v_pack carries the ROI the IL declares, with its probability, in the
/// direction of its pixels at the distance its apparent size gives (see [`roi_analysis`]). Without it, the
/// target-coloured pixels, when there are enough, are the target.
///
/// It also watches the light (`hri-vision`'s illumination detector on the upper half of each image, where
/// the walls and ceiling are): a light it knows switches to that light's models; a new one is adapted to
/// from the known surfaces (walls and ceiling above, the floor in front: per-channel gains fitted to their
/// stored pixels, applied to every label's samples, models refitted) and added to the lights it knows.
#[derive(Clone, Debug)]
pub struct VisionNode {
    params: VisionParams,
    target: TargetShape,
    lights: IlluminationSet,
    luts: Vec<LookupTable>,
    /// Per light: the mean `(r, g)` chromaticity of the target's samples (the `colour` operator's reference).
    references: Vec<[f64; 2]>,
    current: usize,
    /// The mean colour of the target in the view it was shown in.
    taught_colour: [u8; 3],
    hierarchy: Option<Hierarchy>,
    /// The HL sensor model measured through this node, said at the start.
    scene_sensor: Option<SceneSensorCalibration>,
}

/// The `colour` operator's reference for a light: the mean chromaticity of its target samples.
fn reference_of(light: &Illumination) -> [f64; 2] {
    let px = light.samples.iter().find(|s| s.0 == OBJECT).map(|s| s.1.as_slice()).unwrap_or(&[]);
    roi_analysis::mean_chromaticity(px.iter().copied())
}

/// What [`VisionNode::analyse_image`] found in one image.
#[derive(Clone, Debug, PartialEq)]
pub struct ImageAnalysis {
    /// The target, when the image shows it.
    pub detection: Option<Detection>,
    /// The ROIs examined (bounding boxes).
    pub rois: Vec<Roi>,
    /// What the IL and LL policies did (`None` without the hierarchy or without ROIs).
    pub report: Option<ImageReport>,
    /// The same in one line, for the event log.
    pub summary: Option<String>,
}

impl ImageAnalysis {
    /// Nothing found, nothing examined.
    fn nothing() -> Self {
        ImageAnalysis { detection: None, rois: Vec::new(), report: None, summary: None }
    }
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
        let references = vec![reference_of(&first)];
        let target_px: Vec<&[u8; 3]> =
            view.pixels.iter().zip(labels).filter(|(_, l)| **l == OBJECT).map(|(p, _)| p).collect();
        let taught_colour = [0, 1, 2].map(|c| {
            (target_px.iter().map(|p| f64::from(p[c])).sum::<f64>() / target_px.len().max(1) as f64).round()
                as u8
        });
        lights.lights.push(first);
        Ok(VisionNode {
            params,
            target,
            lights,
            luts: vec![lut],
            references,
            current: 0,
            taught_colour,
            hierarchy: None,
            scene_sensor: None,
        })
    }

    /// Measures the operator models on rendered views of `map` (see [`roi_analysis::calibrate`]) and solves
    /// the LL policy on them, when `params.hierarchy.enabled`.
    pub fn calibrate(mut self, map: &hri_nav::OccupancyGrid) -> Result<VisionNode> {
        let h = &self.params.hierarchy;
        if !h.enabled {
            return Ok(self);
        }
        let ctx = OperatorContext {
            camera: &self.params.camera,
            target: &self.target,
            reference: self.references[0],
        };
        let calibration = roi_analysis::calibrate(map, &ctx, &self.luts[0], self.taught_colour, h)?;
        self.hierarchy = Some(Hierarchy::new(calibration, h.clone())?);
        Ok(self)
    }

    /// Remembers the HL sensor model measured through this node ([`super::scene_sensor`]), to say at the
    /// start.
    pub fn with_scene_sensor(mut self, calibration: SceneSensorCalibration) -> VisionNode {
        self.scene_sensor = Some(calibration);
        self
    }

    /// The camera its images come from.
    pub fn camera(&self) -> &Camera {
        &self.params.camera
    }

    /// What it looks for.
    pub fn target(&self) -> &TargetShape {
        &self.target
    }

    /// The target's mean colour in the view it was shown in.
    pub fn taught_colour(&self) -> [u8; 3] {
        self.taught_colour
    }

    /// The measured operator models, when calibrated.
    pub fn calibration(&self) -> Option<&Calibration> {
        self.hierarchy.as_ref().map(|h| &h.calibration)
    }

    /// The LL policy's true- and false-positive rates for the target, when calibrated.
    pub fn rates(&self) -> Option<(f64, f64)> {
        self.hierarchy.as_ref().map(Hierarchy::rates)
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
                self.references.push(reference_of(&light));
                self.lights.lights.push(light);
                self.luts.push(LookupTable::build(&models, self.params.lut_bits)?);
                self.current = self.lights.lights.len() - 1;
                Ok(Some(format!(
                    "light change detected (distance {distance:.3} to the nearest known light, expected below {threshold:.3}); learned models for {name} from the walls and floor"
                )))
            }
        }
    }

    /// Where a target-coloured area is: bearing from the mean column of its pixels; distance from the floor
    /// line when the image shows it (at d it is eye_height·f/d below the middle), else from the object's
    /// known height (its top is (height - eye_height)·f/d above the middle), else from its width
    /// (2·radius·f/d). An edge that cuts the area bounds the distance instead (the floor line is below the
    /// image: d < eye_height·f/(rows/2); the top above it: d < (height - eye_height)·f/(rows/2); a cut width
    /// is a lower bound on the width), and the nearest bound wins. The image shows the near side; the centre
    /// is a radius further.
    fn locate(&self, area: &Blob, yaw_offset: f64, probability: f64) -> Option<Detection> {
        let cam = &self.params.camera;
        let (w, h) = (cam.width, cam.height);
        let (f, mid) = (camera::focal(cam), h as f64 / 2.0);
        let centre = area.mean_column(w);
        let rel = ((w as f64 / 2.0 - (centre + 0.5)) / f).atan();
        let t = &self.target;
        let above = t.height - cam.eye_height;
        // From the top row only where that puts the object in front (the top on the side of the middle
        // that the object's height says); otherwise on to the width.
        let from_top = (area.y0 > 0 && above.abs() > 0.02)
            .then(|| f * above / (mid - (area.y0 as f64 + 0.5)))
            .filter(|d| d.is_finite() && *d > 0.0);
        let depth = if let Some(d) = roi_analysis::floor_depth(cam, area) {
            d
        } else if let Some(d) = from_top {
            d
        } else {
            let mut d = 2.0 * t.radius * f / (area.x1 + 1 - area.x0).max(1) as f64;
            if area.y1 + 1 >= h {
                d = d.min(cam.eye_height * f / mid);
            }
            if area.y0 == 0 && above > 0.02 {
                d = d.min(above * f / mid);
            }
            d
        };
        if !(depth.is_finite() && depth > 0.0) {
            return None;
        }
        Some(Detection {
            class: self.target.class.clone(),
            distance: depth / rel.cos() + t.radius,
            bearing: hri_nav::wrap_angle(yaw_offset + rel),
            probability,
        })
    }

    /// Analyses one camera image: the target's detection in it, if any, the ROIs examined, and what the
    /// IL and LL policies did. An image of another size than the camera's is ignored (no detection).
    pub fn analyse_image(&mut self, img: &ImageMsg) -> Result<ImageAnalysis> {
        match self.camera_frame(img) {
            Some(frame) => self.analyse_frame(&frame, img.id, img.yaw_offset),
            None => Ok(ImageAnalysis::nothing()),
        }
    }

    /// The image's pixels, when it is one of the camera's (its size).
    fn camera_frame(&self, img: &ImageMsg) -> Option<Frame> {
        let cam = &self.params.camera;
        let (w, h) = (img.width as usize, img.height as usize);
        (w == cam.width && h == cam.height && img.rgb.len() == w * h * 3).then(|| Frame {
            width: w,
            height: h,
            pixels: img.rgb.chunks_exact(3).map(|p| [p[0], p[1], p[2]]).collect(),
        })
    }

    /// [`VisionNode::analyse_image`] on a camera frame (image `id`, taken at `yaw_offset` from the heading).
    fn analyse_frame(&mut self, frame: &Frame, id: u64, yaw_offset: f64) -> Result<ImageAnalysis> {
        let none = ImageAnalysis::nothing();
        let cam = &self.params.camera;
        let (w, h) = (frame.width, frame.height);
        let lut = &self.luts[self.current];
        let mask: Vec<bool> = frame.pixels.iter().map(|p| lut.label(*p) == OBJECT).collect();
        let roi_of = |b: &Blob| Roi {
            x: b.x0 as u32,
            y: b.y0 as u32,
            w: (b.x1 + 1 - b.x0) as u32,
            h: (b.y1 + 1 - b.y0) as u32,
        };
        if self.hierarchy.is_none() {
            // Every target-coloured pixel is the target's.
            let total = mask.iter().filter(|t| **t).count();
            if total == 0 || total < self.params.min_target_pixels {
                return Ok(none);
            }
            let mut all = Blob { pixels: Vec::with_capacity(total), x0: w, x1: 0, y0: h, y1: 0 };
            for i in (0..mask.len()).filter(|&i| mask[i]) {
                let (x, y) = (i % w, i / w);
                (all.x0, all.x1, all.y0, all.y1) =
                    (all.x0.min(x), all.x1.max(x), all.y0.min(y), all.y1.max(y));
                all.pixels.push(i);
            }
            let n = total as f64;
            let detection = self.locate(&all, yaw_offset, n / (n + self.params.min_target_pixels as f64));
            return Ok(ImageAnalysis { detection, rois: vec![roi_of(&all)], ..none });
        }
        let areas = roi_analysis::blobs(&mask, w, h, self.params.hierarchy.min_pixels);
        if areas.is_empty() {
            return Ok(none);
        }
        let (camera, target, reference) = (cam.clone(), self.target.clone(), self.references[self.current]);
        let ctx = OperatorContext { camera: &camera, target: &target, reference };
        let Some(hierarchy) = self.hierarchy.as_mut() else { return Ok(none) };
        let report = hierarchy.analyse(&ctx, frame, &areas)?;
        let rois: Vec<Roi> = report.analysed.iter().map(|r| roi_of(&areas[r.roi])).collect();
        let mut line = format!("image {id}: {} ROI(s)", areas.len());
        for r in &report.analysed {
            let ran: Vec<String> = r.ran.iter().map(|(op, o)| format!("{op} {o}")).collect();
            line += &format!("; ROI {}: {} -> {}", r.roi + 1, ran.join(", "), r.declared);
        }
        let detection = match report.declared {
            Some((i, p)) => {
                line += &format!("; the {} is ROI {} ({p:.2})", self.target.class, i + 1);
                self.locate(&areas[i], yaw_offset, p)
            }
            None => {
                line += &format!("; no {} here", self.target.class);
                None
            }
        };
        Ok(ImageAnalysis { detection, rois, report: Some(report), summary: Some(line) })
    }
}

impl Node for VisionNode {
    fn name(&self) -> &str {
        "vs_vision"
    }

    fn interface(&self) -> Interface {
        Interface::new(&["camera/image"], &["v_pack"], None)
    }

    fn on_start(&mut self, ctx: &mut Context) -> Result<()> {
        if let Some(s) = &self.scene_sensor {
            ctx.log(s.summary());
        }
        let Some(h) = &self.hierarchy else { return Ok(()) };
        let c = &h.calibration;
        let (tp, fp) = h.rates();
        let op = |k: usize| -> String {
            let o = &c.models.operators[k];
            let rows: Vec<String> = [0, 1]
                .iter()
                .map(|&h| o.confusion[h].iter().map(|p| format!("{p:.2}")).collect::<Vec<_>>().join("/"))
                .collect();
            format!(
                "{} ({}) {} for the target, {} for look-alikes",
                o.name,
                o.outcomes.join("/"),
                rows[0],
                rows[1]
            )
        };
        ctx.log(format!(
            "operator models measured on {} rendered views ({} target, {} look-alike, {} background ROIs): {}; {}; \
             the LL policy says target for {:.0}% of targets and {:.0}% of the rest",
            self.params.hierarchy.calibration_views,
            c.rois[0],
            c.rois[1],
            c.rois[2],
            op(0),
            op(1),
            100.0 * tp,
            100.0 * fp
        ));
        Ok(())
    }

    fn on_message(&mut self, ctx: &mut Context, _topic: &str, msg: &Message) -> Result<()> {
        let Message::Image(img) = msg else { return Ok(()) };
        // One conversion of the pixels for the light watch and the analysis.
        let frame = self.camera_frame(img);
        if let (true, Some(frame)) = (self.params.adapt_to_light, &frame)
            && let Some(what) = self.watch_light(frame)?
        {
            ctx.log(what);
        }
        let ImageAnalysis { detection, rois, summary, .. } = match &frame {
            Some(frame) => self.analyse_frame(frame, img.id, img.yaw_offset)?,
            None => ImageAnalysis::nothing(),
        };
        if let Some(line) = summary {
            ctx.log(line);
        }
        let pack = VPack {
            image_id: img.id,
            capture_id: img.capture_id,
            detections: detection.into_iter().collect(),
            rois,
        };
        ctx.publish_after(Time::from_secs(self.params.seconds_per_image), "v_pack", Message::VPack(pack))
    }
}
