//! [`ImageAnalyser`]: the robot's perception of one camera image, as `vs_vision` and the HL sensor
//! measurement run it.

use hri_bus::msg::{Detection, ImageMsg, Roi};
use hri_nav::Pose2;
use std::sync::Arc;

use hri_sim::camera::{self, CEILING, Camera, FLOOR, OBJECT, SceneObject, WALL};
use hri_vision::{
    ColourMap, ColourSpace, DetectorParams, Frame, Illumination, IlluminationSet, LabelModels, LookupTable,
    MatchParams, ModelKind, Selection, adapt_by_matching,
};
use serde::{Deserialize, Serialize};

use super::appearance::{AppearanceParams, PixelBox, TargetAppearance};
use super::novelty::{self, NovelRegion, WatchParams};
use super::roi_analysis::{
    self, Blob, Calibration, ColourReference, Hierarchy, HierarchyParams, ImageReport, OperatorContext,
    TargetShape,
};
use super::teach::Taught;
use crate::{Result, param};

/// Parameters of the vision node.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct VisionParams {
    /// The camera the images come from (its geometry turns pixels into bearings and distances).
    pub camera: Camera,
    /// Target pixels an image needs for a detection.
    pub min_target_pixels: usize,
    /// Bits per channel of the pixel → label look-up table.
    pub lut_bits: u32,
    /// The colour density of each label (target, wall, floor, ceiling), in chromaticity: a textured target
    /// has several colours, so a mixture.
    #[serde(default = "default_colour_model")]
    pub colour_model: ModelKind,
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
    /// How confident recognitions revise the target's colour models during the run.
    #[serde(default)]
    pub revision: RevisionParams,
    /// How the models are carried to a new light.
    #[serde(default)]
    pub light_adaptation: LightAdaptationMethod,
    /// Region matching under a new light ([`LightAdaptationMethod::Matching`]).
    #[serde(default = "robot_matching")]
    pub matching: MatchParams,
    /// Watching what no colour model explains, to learn it when it moves.
    #[serde(default)]
    pub watch: WatchParams,
}

/// How `vs_vision` carries its colour models to a light it has not seen.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LightAdaptationMethod {
    /// Per-channel gains fitted to the walls and floor carry every model at once; then, as soon as an image
    /// shows the target, region matching (`hri_vision`'s [`adapt_by_matching`], T2's method: 0.708 against
    /// 0.507 for the gains) finds it again as a region of the image, recognition confirms that region, and
    /// the target's model is refitted on its pixels.
    #[default]
    Matching,
    /// The per-channel gains alone.
    Gains,
}

impl LightAdaptationMethod {
    /// The name used on the command line and in reports.
    pub fn name(self) -> &'static str {
        match self {
            LightAdaptationMethod::Matching => "matching",
            LightAdaptationMethod::Gains => "gains",
        }
    }
}

/// Revisions of the target's colour and object models from the robot's own recognitions (the bootstrap
/// step).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RevisionParams {
    /// Revise at all.
    pub enabled: bool,
    /// A recognition revises the models when the hierarchy declares the target at this probability or
    /// more...
    pub threshold: f64,
    /// ... with at least this many pixels, its region not cut by the image's edges (the whole object seen)...
    pub min_pixels: usize,
    /// ... and when the models fit its pixels no better than this ([`ImageAnalyser::colour_fit`]; 1 is
    /// the edge of `near`): a revision costs a new look-up table (about 0.2 s here), so it is made when
    /// the colours seen have drifted from the models, not on every recognition. Region matching under a
    /// new light is tried on the same condition.
    pub min_misfit: f64,
    /// The share of the target's stored samples the new pixels take at each revision.
    pub share: f64,
    /// The target's samples kept per light.
    pub max_samples: usize,
    /// A recognition at the threshold of the whole target (once per capture) also revises its object
    /// models, this many times a run at most (each refits their classifiers; 0, the default: never;
    /// `hri run --object-revisions N`).
    #[serde(default)]
    pub max_object_revisions: usize,
}

impl Default for RevisionParams {
    fn default() -> Self {
        RevisionParams {
            enabled: true,
            threshold: 0.95,
            min_pixels: 400,
            min_misfit: 0.5,
            share: 0.25,
            max_samples: 6000,
            max_object_revisions: 0,
        }
    }
}

/// Region matching for a robot's camera: segments of any size from a twentieth of the taught target's
/// pixel count to many times it (the target is seen near and far, where T2's tiles show each object at
/// one size), each fitted with the robot's colour mixture.
fn robot_matching() -> MatchParams {
    MatchParams { min_area: 0.05, max_area: 12.0, kind: default_colour_model(), ..MatchParams::default() }
}

impl VisionParams {
    /// Checks the fields; the error names the bad one.
    pub fn check(&self) -> Result<()> {
        if !(self.light_threshold_floor > 0.0 && self.light_threshold_floor.is_finite()) {
            return Err(param(
                "vision.light_threshold_floor",
                format!("{} must be a positive distance", self.light_threshold_floor),
            ));
        }
        let r = &self.revision;
        if !(r.threshold > 0.5 && r.threshold <= 1.0) {
            return Err(param(
                "vision.revision.threshold",
                format!("{} must be in (0.5, 1]: a revision needs a confident recognition", r.threshold),
            ));
        }
        if !(r.min_misfit >= 0.0 && r.min_misfit.is_finite()) {
            return Err(param("vision.revision.min_misfit", format!("{} must be 0 or more", r.min_misfit)));
        }
        if !(r.share > 0.0 && r.share < 1.0) {
            return Err(param("vision.revision.share", format!("{} must be in (0, 1)", r.share)));
        }
        if r.max_samples < 2 * hri_vision::model::MIN_PIXELS {
            return Err(param(
                "vision.revision.max_samples",
                format!(
                    "{} is too few to fit a colour model: keep at least {}",
                    r.max_samples,
                    2 * hri_vision::model::MIN_PIXELS
                ),
            ));
        }
        self.matching.check().map_err(|e| param("vision.matching", e.to_string()))?;
        self.watch.check()?;
        self.hierarchy.check()
    }
}

impl Default for VisionParams {
    fn default() -> Self {
        VisionParams {
            camera: Camera::default(),
            min_target_pixels: 8,
            lut_bits: 6,
            colour_model: default_colour_model(),
            seconds_per_image: 0.5,
            adapt_to_light: true,
            detector: DetectorParams::default(),
            light_threshold_floor: 0.25,
            hierarchy: HierarchyParams::default(),
            revision: RevisionParams::default(),
            light_adaptation: LightAdaptationMethod::default(),
            matching: robot_matching(),
            watch: WatchParams::default(),
        }
    }
}

fn default_colour_model() -> ModelKind {
    ModelKind::Gmm { k: 3 }
}

/// The robot's image analysis: colour models learned from a labelled view of the target (target, wall,
/// floor, ceiling; Gaussians in chromaticity, through a look-up table), one set per light it knows, and,
/// once [calibrated](ImageAnalyser::calibrate), the IL/LL hierarchy: an image's target-coloured blobs are its
/// ROIs, the IL policy chooses which to analyse, the LL policy which operators (`colour`, `size`) to run on
/// it, and the detection is the ROI the IL declares, with its probability, in the direction of its pixels at
/// the distance its apparent size gives (see [`roi_analysis`]). Uncalibrated, the target-coloured pixels,
/// when there are enough, are the target.
///
/// Which light's models are in use is the caller's choice ([`ImageAnalyser::use_light`],
/// [`ImageAnalyser::add_light`]): `vs_vision` watches the light and switches or adapts.
#[derive(Clone, Debug)]
pub struct ImageAnalyser {
    params: VisionParams,
    target: TargetShape,
    lights: IlluminationSet,
    luts: Vec<LookupTable>,
    /// Per light: the target's colours (the `colour` operator's reference).
    references: Vec<ColourReference>,
    /// Per light, per label model: the log-density below which no model explains a pixel
    /// ([`novelty::floors`]).
    floors: Vec<Vec<f64>>,
    /// Per light: the per-channel gains from the light the target was shown in to it (how the object
    /// models, learned under that light, see an image under this one: divided by them).
    gains: Vec<[f64; 3]>,
    current: usize,
    /// The mean colour of the target in the view it was shown in.
    taught_colour: [u8; 3],
    /// The target's surface as the robot saw it (what calibration renders it with).
    surface: Option<Arc<Frame>>,
    /// The target's object models (their components are LL operators).
    appearance: Option<Arc<TargetAppearance>>,
    hierarchy: Option<Hierarchy>,
}

/// The `colour` operator's reference for a light: its target samples under its target model.
fn reference_of(light: &Illumination) -> ColourReference {
    let px = light.samples.iter().find(|s| s.0 == OBJECT).map(|s| s.1.as_slice()).unwrap_or(&[]);
    let model = light
        .models
        .as_ref()
        .and_then(|m| m.labels.iter().position(|&l| l == OBJECT).and_then(|k| m.models.get(k)));
    ColourReference::new(px, model)
}

/// The floors of novelty for a light ([`novelty::floors`] of its models and samples).
fn floors_of(light: &Illumination, watch: &WatchParams) -> Vec<f64> {
    light
        .models
        .as_ref()
        .map_or_else(Vec::new, |m| novelty::floors(m, &light.samples, watch.quantile, watch.margin))
}

/// What [`ImageAnalyser::analyse_image`] found in one image.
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
    /// The image's ROIs (target-coloured blobs), when the hierarchy looked.
    pub areas: Vec<Blob>,
    /// The declared one, an index into `areas`.
    pub target: Option<usize>,
}

impl ImageAnalysis {
    /// Nothing found, nothing examined.
    pub(crate) fn nothing() -> Self {
        ImageAnalysis {
            detection: None,
            rois: Vec::new(),
            report: None,
            summary: None,
            areas: Vec::new(),
            target: None,
        }
    }
}

impl ImageAnalyser {
    /// Learns the colour models from a labelled view (`labels` per pixel: [`OBJECT`] for the target,
    /// [`WALL`], [`FLOOR`], [`CEILING`]).
    pub fn learn(
        view: &Frame,
        labels: &[u8],
        target: TargetShape,
        params: VisionParams,
    ) -> Result<ImageAnalyser> {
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
        let models =
            LabelModels::fit(ColourSpace::Chromaticity, &samples, &Selection::Fixed(params.colour_model))?;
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
        let floors = vec![floors_of(&first, &params.watch)];
        let target_px: Vec<&[u8; 3]> =
            view.pixels.iter().zip(labels).filter(|(_, l)| **l == OBJECT).map(|(p, _)| p).collect();
        let taught_colour = [0, 1, 2].map(|c| {
            (target_px.iter().map(|p| f64::from(p[c])).sum::<f64>() / target_px.len().max(1) as f64).round()
                as u8
        });
        lights.lights.push(first);
        Ok(ImageAnalyser {
            params,
            target,
            lights,
            luts: vec![lut],
            references,
            floors,
            gains: vec![[1.0; 3]],
            current: 0,
            taught_colour,
            surface: None,
            appearance: None,
            hierarchy: None,
        })
    }

    /// The analyser the person's teaching gives ([`teach`](mod@crate::perception::teach)): colour models from the
    /// taught view's labels (target, walls, floor, ceiling), the target's surface as the robot saw it and,
    /// with `appearance`, its object models learned from the teaching frames. Not calibrated yet.
    pub fn from_teaching(
        taught: &Taught,
        params: VisionParams,
        appearance: Option<&AppearanceParams>,
    ) -> Result<ImageAnalyser> {
        let labels: Vec<u8> = taught
            .labels
            .iter()
            .map(|&l| if [OBJECT, WALL, FLOOR, CEILING].contains(&l) { l } else { 0 })
            .collect();
        let mut analyser = ImageAnalyser::learn(&taught.view, &labels, taught.target.clone(), params)?
            .with_surface(taught.surface.clone());
        if let Some(p) = appearance {
            let (frames, boxes) = &taught.examples;
            analyser = analyser.with_appearance(TargetAppearance::learn(frames, boxes, p)?);
        }
        Ok(analyser)
    }

    /// Knows the target's surface as it saw it ([`crate::perception::teach::unwrap_surface`]): calibration
    /// renders the target with it (without it, in the mean colour it was taught).
    pub fn with_surface(mut self, surface: Frame) -> Self {
        self.surface = Some(Arc::new(surface));
        self
    }

    /// Knows the target's object models: their operators join `colour` and `size` in the LL (at the next
    /// [`ImageAnalyser::calibrate`]).
    pub fn with_appearance(mut self, appearance: TargetAppearance) -> Self {
        self.appearance = Some(Arc::new(appearance));
        self
    }

    /// The target's object models, when it has them.
    pub fn appearance(&self) -> Option<&TargetAppearance> {
        self.appearance.as_deref()
    }

    /// The target as calibration renders it: its class, size, taught colour and surface, at the origin.
    pub fn target_object(&self) -> SceneObject {
        SceneObject {
            class: self.target.class.clone(),
            colour: self.taught_colour,
            x: 0.0,
            y: 0.0,
            radius: self.target.radius,
            height: self.target.height,
            texture: self.surface.clone(),
        }
    }

    /// Measures the operator models on rendered views of `map` (see [`roi_analysis::calibrate`]) and solves
    /// the LL policy on them, when `params.hierarchy.enabled`.
    pub fn calibrate(mut self, map: &hri_nav::OccupancyGrid) -> Result<ImageAnalyser> {
        let h = &self.params.hierarchy;
        if !h.enabled {
            return Ok(self);
        }
        let ctx = OperatorContext {
            camera: &self.params.camera,
            target: &self.target,
            reference: &self.references[0],
            appearance: self.appearance.as_deref(),
            light_gains: [1.0; 3],
        };
        let calibration = roi_analysis::calibrate(map, &ctx, &self.luts[0], &self.target_object(), h)?;
        self.hierarchy = Some(Hierarchy::new(calibration, h.clone())?);
        Ok(self)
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

    /// The IL/LL hierarchy, when calibrated.
    pub fn hierarchy(&self) -> Option<&Hierarchy> {
        self.hierarchy.as_ref()
    }

    /// The LL policy's true- and false-positive rates for the target, when calibrated.
    pub fn rates(&self) -> Option<(f64, f64)> {
        self.hierarchy.as_ref().map(Hierarchy::rates)
    }

    /// Its parameters.
    pub fn params(&self) -> &VisionParams {
        &self.params
    }

    /// The lights it knows, each with its colour models and samples.
    pub fn lights(&self) -> &IlluminationSet {
        &self.lights
    }

    /// The light whose models are in use (an index into [`ImageAnalyser::lights`]).
    pub fn current_light(&self) -> usize {
        self.current
    }

    /// The per-channel gains from the light the target was shown in to light `index` (`None` out of range).
    pub fn light_gains(&self, index: usize) -> Option<[f64; 3]> {
        self.gains.get(index).copied()
    }

    /// The look-up table of the light in use.
    pub fn lut(&self) -> &LookupTable {
        &self.luts[self.current]
    }

    /// Uses the models of light `index` from now on (an index out of range is ignored).
    pub fn use_light(&mut self, index: usize) {
        if index < self.luts.len() {
            self.current = index;
        }
    }

    /// Revises the target's colour models under the light in use with the pixels of `recognised`, where
    /// `frame` shows the target (the bootstrap step): they take [`RevisionParams::share`] of the target's
    /// stored samples, the rest are kept (evenly thinned, at most [`RevisionParams::max_samples`] in all);
    /// the light's models are refitted, its look-up table rebuilt and the `colour` operator's reference
    /// recomputed. The revision is undone, and the result says so, when the revised models fit the
    /// recognised target worse than before or outside `near` ([`ImageAnalyser::colour_fit`] above 1: a
    /// refit whose mixture gave a part to colours the target does not show here, such as stored pixels
    /// carried by gains to a lamp they do not carry to), or when the target's stored pixels are no longer
    /// `near` ([`ColourReference::fit`] above 1: pixels that were not all the target's).
    pub fn revise_target(&mut self, frame: &Frame, recognised: &Blob) -> Result<Revised> {
        let pixels: Vec<[u8; 3]> =
            recognised.pixels.iter().filter_map(|&i| frame.pixels.get(i).copied()).collect();
        let before = self.colour_fit(frame, recognised);
        let k = self.current;
        let r = &self.params.revision;
        let mut samples = self.lights.lights[k].samples.clone();
        let Some(slot) = samples.iter_mut().find(|s| s.0 == OBJECT) else {
            return Err(param(
                "light",
                format!("{} has no samples of the target", self.lights.lights[k].name),
            ));
        };
        let known = std::mem::take(&mut slot.1);
        let new = ((r.share * r.max_samples as f64).round() as usize).min(pixels.len());
        let old = (r.max_samples - new).min(known.len());
        let mut pooled = thin(&known, old);
        pooled.extend(thin(&pixels, new));
        slot.1 = pooled;
        let kept = self.kept_light(k);
        self.refit_light(k, samples)?;
        let after = self.colour_fit(frame, recognised);
        let known_fit = self.references[k].fit(&known);
        let accepted = after <= before && after <= 1.0 && known_fit <= 1.0;
        if !accepted {
            self.restore_light(k, kept);
        }
        Ok(Revised { accepted, pixels: pixels.len(), before, after, known_fit })
    }

    /// Light `k`'s models, look-up table, `colour` reference and novelty floors, to restore.
    fn kept_light(&self, k: usize) -> KeptLight {
        KeptLight {
            light: self.lights.lights[k].clone(),
            lut: self.luts[k].clone(),
            reference: self.references[k].clone(),
            floors: self.floors[k].clone(),
        }
    }

    fn restore_light(&mut self, k: usize, kept: KeptLight) {
        (self.lights.lights[k], self.luts[k], self.references[k], self.floors[k]) =
            (kept.light, kept.lut, kept.reference, kept.floors);
    }

    /// Revises the target's object models with `area` of `frame` (a recognition; the frame as the models
    /// see it under the light in use), its background windows drawn from `seed`. `Ok(false)`, nothing
    /// changed, without object models or when the frame has no room for background windows beside it.
    pub fn revise_appearance(&mut self, frame: &Frame, area: &Blob, seed: u64) -> Result<bool> {
        let gains = self.gains[self.current];
        let Some(appearance) = self.appearance.as_mut() else { return Ok(false) };
        let seen = roi_analysis::as_models_see(frame.clone(), gains);
        let b = PixelBox { x0: area.x0, y0: area.y0, x1: area.x1, y1: area.y1 };
        Arc::make_mut(appearance).revise(&seen, b, seed)
    }

    /// Carries the light in use to a new one by region matching ([`adapt_by_matching`]: T2's method) on
    /// `frame`, where the hierarchy recognised the target as `recognised`. T2's objects are of one colour;
    /// a textured target is several, so each part of its colour mixture is matched as an object of its
    /// own (its stored pixels are those the part explains best): the walls, floor and ceiling `known`
    /// (`(label, pixel indices)`) fix the gains, and Kuhn-Munkres gives each part a distinct segment of the
    /// image. A part's segment counts only when half of it or more lies on the recognised pixels; the
    /// target's model is then refitted with those segments' pixels (which may be ones the current models
    /// missed) taking half its samples, and the other labels are carried by the matched gains. Returns
    /// the matched pixels and parts, or `None` (nothing changed) when no part's segment lay on the target,
    /// when too little of the walls and floor was seen to fix the gains, or when the refitted models fit the
    /// recognised pixels worse than the carried ones or outside `near` ([`ImageAnalyser::colour_fit`] above
    /// 1).
    pub fn match_target(
        &mut self,
        frame: &Frame,
        known: &[(u8, Vec<usize>)],
        recognised: &Blob,
    ) -> Result<Option<MatchedTarget>> {
        let k = self.current;
        let stored = &self.lights.lights[k];
        let reference = &self.references[k];
        // Each colour part as an object of its own, labelled past every real label.
        const PART: u8 = 128;
        let target_px = stored.samples.iter().find(|s| s.0 == OBJECT).map(|s| s.1.as_slice()).unwrap_or(&[]);
        let parts = reference.parts.len().clamp(1, 8);
        let mut by_part: Vec<Vec<[u8; 3]>> = vec![Vec::new(); parts];
        for p in target_px {
            by_part[reference.part_of(*p).min(parts - 1)].push(*p);
        }
        let mut split = stored.clone();
        split.samples.retain(|s| s.0 != OBJECT);
        let mut targets = Vec::new();
        for (j, px) in by_part.into_iter().enumerate() {
            if px.len() >= hri_vision::model::MIN_PIXELS {
                split.samples.push((PART + j as u8, px));
                targets.push(PART + j as u8);
            }
        }
        let regions = hri_vision::KnownRegions { objects: known, usable: None };
        let m = match adapt_by_matching(
            &split,
            frame,
            &regions,
            &targets,
            ColourSpace::Chromaticity,
            &self.params.matching,
        ) {
            Ok(m) => m,
            // Too little of the walls and floor seen to fix the gains: not this image.
            Err(hri_vision::Error::Param { .. }) => return Ok(None),
            Err(e) => return Err(e.into()),
        };
        let mut on = vec![false; frame.pixels.len()];
        for &i in &recognised.pixels {
            on[i] = true;
        }
        let gains = ColourMap::Gain(m.diagnostics.gains);
        let carry = |px: &[[u8; 3]]| -> Vec<[u8; 3]> { px.iter().map(|p| gains.apply(*p)).collect() };
        // Each part keeps its share of the target's samples (the segments' sizes say nothing of it): half
        // its stored pixels carried by the gains, half its segment's, or all carried when it has none.
        let max = self.params.revision.max_samples;
        let total: usize =
            targets.iter().filter_map(|t| split.samples.iter().find(|s| s.0 == *t)).map(|s| s.1.len()).sum();
        let (mut object, mut matched, mut parts_matched) = (Vec::new(), 0, 0);
        for (t, a) in &m.assignment {
            let Some(stored_part) = split.samples.iter().find(|s| s.0 == *t) else { continue };
            let n = (max * stored_part.1.len()).div_ceil(total.max(1));
            let carried = carry(&stored_part.1);
            let region = a.map(|c| &m.diagnostics.candidates[c]).filter(|r| {
                let inside = r.indices.iter().filter(|&&i| on.get(i).copied().unwrap_or(false)).count();
                !r.pixels.is_empty() && 2 * inside >= r.indices.len()
            });
            match region {
                Some(r) => {
                    object.extend(thin(&carried, n / 2));
                    object.extend(thin(&r.pixels, n - n / 2));
                    matched += r.pixels.len();
                    parts_matched += 1;
                }
                None => object.extend(thin(&carried, n)),
            }
        }
        if parts_matched == 0 {
            return Ok(None);
        }
        let samples: Vec<(u8, Vec<[u8; 3]>)> = stored
            .samples
            .iter()
            .map(|(l, px)| if *l == OBJECT { (*l, object.clone()) } else { (*l, carry(px)) })
            .collect();
        // The refitted models must explain the recognised target at least as well as the carried ones, and
        // within `near` (the matched segments can be parts of the scene the assignment had to give some
        // part; a refit that leaves the target's colours outside `near` has not found them).
        let before = self.colour_fit(frame, recognised);
        let kept = self.kept_light(k);
        self.refit_light(k, samples)?;
        let after = self.colour_fit(frame, recognised);
        if after > before || after > 1.0 {
            self.restore_light(k, kept);
            return Ok(None);
        }
        let g = m.diagnostics.gains;
        self.gains[k] = [0, 1, 2].map(|c| self.gains[k][c] * g[c]);
        Ok(Some(MatchedTarget { pixels: matched, parts: parts_matched, of: targets.len(), before, after }))
    }

    /// How far the target-labelled pixels in `area`'s box are from the `colour` operator's reference under
    /// the light in use: the larger of the chromaticity distance and the share distance, each over its
    /// bound for `near` (so 1 is the edge of `near`).
    pub fn colour_fit(&self, frame: &Frame, area: &Blob) -> f64 {
        let lut = &self.luts[self.current];
        let w = frame.width;
        let px: Vec<[u8; 3]> = (area.y0..=area.y1)
            .flat_map(|y| (area.x0..=area.x1).map(move |x| y * w + x))
            .filter_map(|i| frame.pixels.get(i).copied())
            .filter(|p| lut.label(*p) == OBJECT)
            .collect();
        self.references[self.current].fit(&px)
    }

    /// Refits light `k`'s models on `samples` (its look-up table and `colour` reference with them).
    fn refit_light(&mut self, k: usize, samples: Vec<(u8, Vec<[u8; 3]>)>) -> Result<()> {
        let models = LabelModels::fit(
            ColourSpace::Chromaticity,
            &samples,
            &Selection::Fixed(self.params.colour_model),
        )?;
        let lut = LookupTable::build(&models, self.params.lut_bits)?;
        let light = &mut self.lights.lights[k];
        light.models = Some(models);
        light.samples = samples;
        self.references[k] = reference_of(light);
        self.floors[k] = floors_of(light, &self.params.watch);
        self.luts[k] = lut;
        Ok(())
    }

    /// Adds a light with its colour `models` (fitted to its samples) and `gains` (per channel, from the
    /// light the target was shown in to it) and uses it from now on; returns its index.
    pub fn add_light(&mut self, light: Illumination, models: &LabelModels, gains: [f64; 3]) -> Result<usize> {
        let lut = LookupTable::build(models, self.params.lut_bits)?;
        self.references.push(reference_of(&light));
        self.floors.push(floors_of(&light, &self.params.watch));
        self.gains.push(gains);
        self.lights.lights.push(light);
        self.luts.push(lut);
        self.current = self.lights.lights.len() - 1;
        Ok(self.current)
    }

    /// The regions of `frame` that none of the current light's colour models explains, largest first
    /// ([`novelty::unexplained`] with [`VisionParams::watch`]).
    pub fn unexplained(&self, frame: &Frame) -> Vec<NovelRegion> {
        let Some(models) = self.lights.lights[self.current].models.as_ref() else { return Vec::new() };
        let w = &self.params.watch;
        novelty::unexplained(models, &self.floors[self.current], frame, w.step, w.min_pixels)
    }

    /// The pixels of `region`'s box that none of the current light's colour models explains, as a blob
    /// (every pixel tested, not only the region's sample grid): a ROI where the colour models fail.
    pub fn unexplained_blob(&self, frame: &Frame, region: &NovelRegion) -> Blob {
        let mut blob =
            Blob { pixels: Vec::new(), x0: region.x0, x1: region.x1, y0: region.y0, y1: region.y1 };
        let Some(models) = self.lights.lights[self.current].models.as_ref() else { return blob };
        if frame.pixels.len() != frame.width * frame.height {
            return blob;
        }
        let floors = &self.floors[self.current];
        let w = frame.width;
        for y in region.y0..=region.y1.min(frame.height.saturating_sub(1)) {
            for x in region.x0..=region.x1.min(w.saturating_sub(1)) {
                if !novelty::explained(models, floors, frame.pixels[y * w + x]) {
                    blob.pixels.push(y * w + x);
                }
            }
        }
        blob
    }

    /// The bearing of an image column from the robot's heading, for an image taken at `yaw_offset`.
    pub fn bearing_of(&self, column: f64, yaw_offset: f64) -> f64 {
        let cam = &self.params.camera;
        let rel = ((cam.width as f64 / 2.0 - (column + 0.5)) / camera::focal(cam)).atan();
        hri_nav::wrap_angle(yaw_offset + rel)
    }

    /// Where a target-coloured area is: bearing from the mean column of its pixels; distance from the floor
    /// line when the image shows it (at d it is eye_height·f/d below the middle), else from the object's
    /// known height (its top is (height - eye_height)·f/d above the middle), else from its width
    /// (2·radius·f/d). An edge that cuts the area bounds the distance instead (the floor line is below the
    /// image: d < eye_height·f/(rows/2); the top above it: d < (height - eye_height)·f/(rows/2); a cut width
    /// is a lower bound on the width), and the nearest bound wins. The image shows the near side; the centre
    /// is a radius further.
    pub fn locate(&self, area: &Blob, yaw_offset: f64, probability: f64) -> Option<Detection> {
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
    pub fn camera_frame(&self, img: &ImageMsg) -> Option<Frame> {
        let cam = &self.params.camera;
        let (w, h) = (img.width as usize, img.height as usize);
        (w == cam.width && h == cam.height && img.rgb.len() == w * h * 3).then(|| Frame {
            width: w,
            height: h,
            pixels: img.rgb.chunks_exact(3).map(|p| [p[0], p[1], p[2]]).collect(),
        })
    }

    /// [`ImageAnalyser::analyse_image`] on a camera frame (image `id`, taken at `yaw_offset` from the heading).
    pub fn analyse_frame(&mut self, frame: &Frame, id: u64, yaw_offset: f64) -> Result<ImageAnalysis> {
        let none = ImageAnalysis::nothing();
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
        let hp = &self.params.hierarchy;
        let grown =
            roi_analysis::object_rois(&mask, &self.params.camera, &self.target, hp.min_pixels, hp.rois);
        let (areas, pieces) = (grown.rois, grown.pieces);
        if areas.is_empty() {
            return Ok(none);
        }
        // The operators read the models while the hierarchy's policies move on: borrowed field by field.
        let ImageAnalyser { params, target, references, gains, current, appearance, hierarchy, .. } = self;
        let ctx = OperatorContext {
            camera: &params.camera,
            target,
            reference: &references[*current],
            appearance: appearance.as_deref(),
            light_gains: gains[*current],
        };
        let Some(hierarchy) = hierarchy.as_mut() else { return Ok(none) };
        let report = hierarchy.analyse(&ctx, frame, &areas)?;
        let rois: Vec<Roi> = report.analysed.iter().map(|r| roi_of(&areas[r.roi])).collect();
        let mut line = format!("image {id}: {} ROI(s)", areas.len());
        if pieces > areas.len() {
            line += &format!(" (grown from {pieces} blobs by the {}'s size)", self.target.class);
        }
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
        let target = report.declared.map(|(i, _)| i);
        Ok(ImageAnalysis { detection, rois, report: Some(report), summary: Some(line), areas, target })
    }
}

/// A light's models as they were, to put back.
#[derive(Clone, Debug)]
struct KeptLight {
    light: Illumination,
    lut: LookupTable,
    reference: ColourReference,
    floors: Vec<f64>,
}

/// What [`ImageAnalyser::revise_target`] did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Revised {
    /// The revision stands (otherwise it was undone).
    pub accepted: bool,
    /// The recognised pixels it was made from.
    pub pixels: usize,
    /// [`ImageAnalyser::colour_fit`] of the recognised target before...
    pub before: f64,
    /// ... and under the revised models.
    pub after: f64,
    /// [`ColourReference::fit`] of the target's pixels stored before it, under the revised models.
    pub known_fit: f64,
}

/// What [`ImageAnalyser::match_target`] matched.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MatchedTarget {
    /// The matched segments' pixels.
    pub pixels: usize,
    /// The colour parts whose segment lay on the target...
    pub parts: usize,
    /// ... of this many.
    pub of: usize,
    /// [`ImageAnalyser::colour_fit`] of the recognised target before...
    pub before: f64,
    /// ... and after.
    pub after: f64,
}

/// `n` of `pixels`, evenly spaced (repeated when there are fewer; none when there are none).
fn thin(pixels: &[[u8; 3]], n: usize) -> Vec<[u8; 3]> {
    if pixels.is_empty() {
        return Vec::new();
    }
    (0..n).map(|i| pixels[i * pixels.len() / n]).collect()
}

/// Of the detections of `class`, the most probable; of equally probable ones the nearest (its distance is
/// measured best). This is how the planner reads a capture.
pub fn best_detection<'a>(
    detections: impl IntoIterator<Item = &'a Detection>,
    class: &str,
) -> Option<&'a Detection> {
    detections
        .into_iter()
        .filter(|d| d.class == class)
        .max_by(|a, b| a.probability.total_cmp(&b.probability).then(b.distance.total_cmp(&a.distance)))
}

/// Where a detection puts the object, seen from `pose`.
pub fn seen_at(pose: Pose2, d: &Detection) -> (f64, f64) {
    place_of(pose, d.bearing, d.distance)
}

/// The map point `distance` metres from `pose` at `bearing` (radians, left of its heading).
pub fn place_of(pose: Pose2, bearing: f64, distance: f64) -> (f64, f64) {
    let a = pose.yaw + bearing;
    (pose.x + distance * a.cos(), pose.y + distance * a.sin())
}
