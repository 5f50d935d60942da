use hri_bus::msg::{
    ImageMsg, LightAdaptation, Message, ModelRevision, OperatorStatus, Teaching, Time, VPack, VisionStatus,
};
use hri_bus::{Context, HandlerResult, Interface, Node};
use hri_sim::camera::{CEILING, FLOOR, OBJECT, WALL};
use hri_vision::{Blob, ColourMap, ColourSpace, Frame, Illumination, Judgement, LabelModels, Selection};

use crate::Result;
use crate::perception::roi_analysis::model_crop;
use crate::perception::{ImageAnalyser, ImageAnalysis, LightAdaptationMethod, SceneSensorCalibration};

/// `vs_vision`: analyses each `camera/image` with the robot's [`ImageAnalyser`] (colour models learned from
/// a view of the target the person showed; with the hierarchy, the IL and LL policies on the image's
/// ROIs) and publishes a `v_pack` per image.
///
/// It also watches the light (`hri-vision`'s illumination detector on the top quarter of each image, where
/// the walls and ceiling are): a light it knows switches to that light's models; a new one is adapted to
/// from the known surfaces (walls and ceiling above, the floor in front: per-channel gains fitted to their
/// stored pixels, applied to every label's samples, models refitted) and added to the lights it knows;
/// then, the first time an image under it shows the target, region matching finds the target again as a
/// segment of that image and its model is refitted there (T2's method; the gains stay when no segment
/// matches).
///
/// And it learns as it goes (the bootstrap step): a recognition at [`RevisionParams::threshold`] or more
/// of a target seen whole revises the target's colour models under the light in use (once per capture).
/// Each revision and new light is logged and said again on `vision/status`.
///
/// [`RevisionParams::threshold`]: crate::perception::RevisionParams::threshold
#[derive(Clone, Debug)]
pub struct VisionNode {
    analyser: ImageAnalyser,
    /// The HL sensor model measured through this node's analyser, said at the start.
    scene_sensor: Option<SceneSensorCalibration>,
    /// How its analyser was taught, said at the start (`vision/status`).
    teaching: Option<Teaching>,
    /// The revisions of the target's models so far.
    revisions: Vec<ModelRevision>,
    /// The new lights so far, how each was adapted to, and its index among the analyser's lights.
    lights: Vec<(usize, LightAdaptation)>,
    /// The capture the last revision by recognition came from.
    revised_capture: Option<u64>,
    /// The capture whose undeclared ROI the object models last judged for region matching.
    judged_capture: Option<u64>,
}

/// The top quarter of an image: walls and ceiling, whatever the robot faces.
fn top_quarter(frame: &Frame) -> Frame {
    Frame {
        width: frame.width,
        height: frame.height / 4,
        pixels: frame.pixels[..frame.width * (frame.height / 4)].to_vec(),
    }
}

/// The bottom rows of an image: the floor in front of the robot.
fn floor_rows(frame: &Frame) -> Vec<[u8; 3]> {
    let rows = (frame.height / 12).max(1);
    frame.pixels[frame.width * (frame.height - rows)..].to_vec()
}

impl VisionNode {
    /// The node around a taught (and maybe calibrated) analyser.
    pub fn new(analyser: ImageAnalyser) -> VisionNode {
        VisionNode {
            analyser,
            scene_sensor: None,
            teaching: None,
            revisions: Vec::new(),
            lights: Vec::new(),
            revised_capture: None,
            judged_capture: None,
        }
    }

    /// Remembers how its analyser was taught, to say at the start.
    pub fn taught_by(mut self, teaching: Teaching) -> VisionNode {
        self.teaching = Some(teaching);
        self
    }

    /// What it publishes on `vision/status`: the teaching and the LL's operators.
    pub fn status(&self) -> VisionStatus {
        let operators = self
            .analyser
            .hierarchy()
            .map(|h| {
                h.calibration
                    .models
                    .operators
                    .iter()
                    .map(|o| OperatorStatus {
                        name: o.name.clone(),
                        cost_s: o.cost_s,
                        outcomes: o.outcomes.clone(),
                        confusion: o.confusion.clone(),
                    })
                    .collect()
            })
            .unwrap_or_default();
        let revision = &self.analyser.params().revision;
        VisionStatus {
            teaching: self.teaching.clone(),
            operators,
            revise_at: (revision.enabled && self.analyser.hierarchy().is_some())
                .then_some(revision.threshold),
            revisions: self.revisions.clone(),
            lights: self.lights.iter().map(|(_, l)| l.clone()).collect(),
        }
    }

    /// Remembers the HL sensor model measured through its analyser ([`crate::perception::scene_sensor`]),
    /// to say at the start.
    pub fn with_scene_sensor(mut self, calibration: SceneSensorCalibration) -> VisionNode {
        self.scene_sensor = Some(calibration);
        self
    }

    /// Its image analysis.
    pub fn analyser(&self) -> &ImageAnalyser {
        &self.analyser
    }

    /// Analyses one camera image as the node does, without the light watch (see
    /// [`ImageAnalyser::analyse_image`]).
    pub fn analyse_image(&mut self, img: &ImageMsg) -> Result<ImageAnalysis> {
        self.analyser.analyse_image(img)
    }

    /// Judges the image's light (at `t` virtual seconds) and switches or adapts the models; says what it
    /// did.
    fn watch_light(&mut self, frame: &Frame, t: f64) -> Result<Option<String>> {
        // The light is judged on the walls and ceiling the current models recognise in the top quarter (the
        // known surfaces; objects in view would change the colours seen without any change of light); when
        // they recognise too few (a strong change), on the whole top quarter, even where it looks like the
        // target: the objects stand on the floor and reach the top quarter only from close by, while a
        // strong light can make every wall look like one of a textured target's colours (the tests' orange
        // light, like the box's yellow tape).
        let half = top_quarter(frame);
        let a = &self.analyser;
        let lut = a.lut();
        let surfaces: Vec<[u8; 3]> =
            half.pixels.iter().filter(|p| matches!(lut.label(**p), WALL | CEILING)).copied().collect();
        let up = if surfaces.len() * 4 >= half.pixels.len() {
            Frame { width: surfaces.len(), height: 1, pixels: surfaces }
        } else {
            half
        };
        // The light in use stays while it explains the image (no flipping between lights that both do).
        let (lights, current) = (a.lights(), a.current_light());
        let d = lights.distances(&up)?;
        if d[current] <= lights.lights[current].threshold {
            return Ok(None);
        }
        match lights.judge(&up)? {
            Judgement::Known { index, .. } if index == current => Ok(None),
            Judgement::Known { index, distance } => {
                let name = lights.lights[index].name.clone();
                self.analyser.use_light(index);
                Ok(Some(format!(
                    "light change: {name} again (distance {distance:.3}); switched to its models"
                )))
            }
            Judgement::New { nearest, distance } => {
                let threshold = lights.lights[nearest].threshold;
                // Carried from the nearest light whose samples are pixels the robot saw (the one it was
                // taught in, or one matched on the target): carrying a carried light compounds its errors.
                let seen =
                    |k: usize| k == 0 || self.lights.iter().any(|(i, l)| *i == k && l.method == "matching");
                let source = (0..lights.lights.len())
                    .filter(|&k| seen(k))
                    .min_by(|&a, &b| d[a].total_cmp(&d[b]))
                    .unwrap_or(0);
                let stored = &lights.lights[source];
                // The known surfaces in the new image, the target's pixels (by the current models) left out;
                // unless the current models take most of them for the target: they fail under this light.
                let not_target = |px: Vec<[u8; 3]>| -> Vec<[u8; 3]> {
                    let off: Vec<[u8; 3]> = px.iter().filter(|p| lut.label(**p) != OBJECT).copied().collect();
                    if off.len() * 4 >= px.len() { off } else { px }
                };
                let known = [(WALL, not_target(up.pixels.clone())), (FLOOR, not_target(floor_rows(frame)))];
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
                let g = ColourMap::fit_gains(&old, &new);
                let gains = ColourMap::Gain(g);
                let samples: Vec<(u8, Vec<[u8; 3]>)> = stored
                    .samples
                    .iter()
                    .map(|(l, px)| (*l, px.iter().map(|p| gains.apply(*p)).collect()))
                    .collect();
                let models = LabelModels::fit(
                    ColourSpace::Chromaticity,
                    &samples,
                    &Selection::Fixed(a.params().colour_model),
                )?;
                let name = format!("light {}", lights.lights.len() + 1);
                let params = a.params();
                let mut light =
                    Illumination::learn(&name, &up, Some(models.clone()), samples, &params.detector)?;
                // One image's sub-views understate how much views differ under one light (a bare wall varies
                // little); the teaching view's spread is the floor.
                light.threshold = light.threshold.max(params.light_threshold_floor);
                let method = params.light_adaptation;
                let to_source = self.analyser.light_gains(source).unwrap_or([1.0; 3]);
                let index =
                    self.analyser.add_light(light, &models, [0, 1, 2].map(|c| to_source[c] * g[c]))?;
                self.lights.push((index, LightAdaptation { t, light: name.clone(), method: "gains".into() }));
                let then = match method {
                    LightAdaptationMethod::Matching => {
                        "; region matching refits the target's model when an image shows it"
                    }
                    LightAdaptationMethod::Gains => "",
                };
                Ok(Some(format!(
                    "light change detected (distance {distance:.3} to the nearest known light, expected below {threshold:.3}); learned models for {name} from the walls and floor by per-channel gains{then}"
                )))
            }
        }
    }
}

impl VisionNode {
    /// The bootstrap step on an analysed image. Under a light still carried by gains (with
    /// [`LightAdaptationMethod::Matching`]), region matching on the ROI the hierarchy declared, or, when it
    /// declared none (the carried colours may be what fails), on the largest ROI that the object models
    /// take for the target. Otherwise, or when nothing matched, a revision by recognition (when
    /// [`RevisionParams::enabled`]) if the hierarchy declared the target at the threshold or more and the
    /// image shows the whole of it (once per capture). Says what it did.
    ///
    /// [`RevisionParams::enabled`]: crate::perception::RevisionParams::enabled
    fn learn_from(
        &mut self,
        frame: &Frame,
        a: &ImageAnalysis,
        img: &ImageMsg,
        t: f64,
    ) -> Result<Option<String>> {
        let params = self.analyser.params();
        let r = &params.revision;
        let (revise, threshold, min_pixels, min_misfit) =
            (r.enabled, r.threshold, r.min_pixels, r.min_misfit);
        let (width, method) = (params.camera.width, params.light_adaptation);
        // Cut at the bottom is still whole enough: close by, the floor line is below the image.
        let whole = |b: &Blob| b.x0 > 0 && b.y0 > 0 && b.x1 + 1 < width && b.pixels.len() >= min_pixels;
        let declared = a.target.and_then(|i| Some((a.areas.get(i)?, a.detection.as_ref()?.probability)));
        let current = self.analyser.current_light();
        let light = self.analyser.lights().lights[current].name.clone();
        let class = self.analyser.target().class.clone();
        let revision = |how: &str, probability: f64, pixels: usize| ModelRevision {
            t,
            image: img.id,
            light: light.clone(),
            how: how.into(),
            probability,
            pixels: pixels as u32,
        };
        let carried = self.lights.iter().position(|(k, l)| *k == current && l.method == "gains");
        if let (Some(i), LightAdaptationMethod::Matching) = (carried, method) {
            // One try per capture (the object models' judgement costs the features of the whole box, up to
            // the whole image; a match, a new look-up table).
            let judge = self.judged_capture != Some(img.capture_id);
            let by_models = || -> Option<(&Blob, f64)> {
                let appearance = self.analyser.appearance().filter(|_| judge)?;
                let b =
                    a.areas.iter().filter(|b| b.pixels.len() >= min_pixels).max_by_key(|b| b.pixels.len())?;
                let gains = self.analyser.light_gains(current).unwrap_or([1.0; 3]);
                let crop = model_crop(frame, b, gains);
                let p = appearance.probabilities(&crop).ok()?;
                let mean = p.iter().sum::<f64>() / p.len().max(1) as f64;
                (mean >= appearance.params().like_at).then_some((b, mean))
            };
            let candidate =
                declared.filter(|(b, _)| judge && b.pixels.len() >= min_pixels).or_else(by_models);
            if let Some((blob, probability)) =
                candidate.filter(|(b, _)| self.analyser.colour_fit(frame, b) > min_misfit)
            {
                self.judged_capture = Some(img.capture_id);
                // The walls, floor and ceiling as the current models see them, off the target.
                let lut = self.analyser.lut();
                let mut on_target = vec![false; frame.pixels.len()];
                for &p in &blob.pixels {
                    on_target[p] = true;
                }
                let known: Vec<(u8, Vec<usize>)> = [WALL, FLOOR, CEILING]
                    .iter()
                    .map(|&l| {
                        let idx = (0..frame.pixels.len())
                            .filter(|&p| !on_target[p] && lut.label(frame.pixels[p]) == l)
                            .collect();
                        (l, idx)
                    })
                    .filter(|(_, idx): &(u8, Vec<usize>)| !idx.is_empty())
                    .collect();
                let blob = blob.clone();
                if let Some(m) = self.analyser.match_target(frame, &known, &blob)? {
                    self.lights[i].1.method = "matching".into();
                    self.revisions.push(revision("matching", probability, m.pixels));
                    return Ok(Some(format!(
                        "region matching under {light}: {} of the {class}'s {} colour parts found again as segments of image {} ({} pixels, on a ROI recognised at {probability:.2}); its model refitted there (colour fit {:.2} -> {:.2})",
                        m.parts, m.of, img.id, m.pixels, m.before, m.after
                    )));
                }
            }
        }
        let Some((blob, probability)) = declared.filter(|_| revise) else { return Ok(None) };
        if !(probability >= threshold && whole(blob))
            || self.revised_capture == Some(img.capture_id)
            || self.analyser.colour_fit(frame, blob) <= min_misfit
        {
            return Ok(None);
        }
        let pixels: Vec<[u8; 3]> = blob.pixels.iter().map(|&p| frame.pixels[p]).collect();
        self.analyser.revise_target(&pixels)?;
        self.revised_capture = Some(img.capture_id);
        self.revisions.push(revision("recognition", probability, pixels.len()));
        Ok(Some(format!(
            "revised the {class}'s colour models under {light} from image {} ({} pixels recognised at {probability:.2}, threshold {threshold:.2}); revision {}",
            img.id,
            pixels.len(),
            self.revisions.len()
        )))
    }
}

impl Node for VisionNode {
    fn name(&self) -> &str {
        "vs_vision"
    }

    fn interface(&self) -> Interface {
        Interface::new(&["camera/image"], &["v_pack", "vision/status"], None)
    }

    fn on_start(&mut self, ctx: &mut Context) -> HandlerResult {
        if let Some(t) = &self.teaching {
            let how = match t.mask_iou {
                Some(iou) => format!(
                    "from {} frames of it moving through the view, turned {:.0}° from its heading ({} pixels of it found by motion, IoU {:.2} with the renderer's label; {:.2} m tall, radius {:.2} m, {:.1} m away by the image geometry)",
                    t.frames, t.turn_deg, t.mask_pixels, iou, t.height_m, t.radius_m, t.distance_m
                ),
                None => format!("from a labelled view ({} pixels of it)", t.mask_pixels),
            };
            ctx.log(format!("learned the {} {how}", self.analyser.target().class));
        }
        ctx.publish("vision/status", Message::Vision(self.status()))?;
        if let Some(s) = &self.scene_sensor {
            ctx.log(s.summary());
        }
        let Some(h) = self.analyser.hierarchy() else { return Ok(()) };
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
        let ops: Vec<String> = (0..c.models.operators.len()).map(op).collect();
        ctx.log(format!(
            "operator models measured on {} rendered views ({} target, {} look-alike, {} background ROIs): {}; \
             the LL policy says target for {:.0}% of targets and {:.0}% of the rest",
            self.analyser.params().hierarchy.calibration_views,
            c.rois[0],
            c.rois[1],
            c.rois[2],
            ops.join("; "),
            100.0 * tp,
            100.0 * fp
        ));
        Ok(())
    }

    fn on_message(&mut self, ctx: &mut Context, _topic: &str, msg: &Message) -> HandlerResult {
        let Message::Image(img) = msg else { return Ok(()) };
        // One conversion of the pixels for the light watch and the analysis.
        let frame = self.analyser.camera_frame(img);
        let t = ctx.now().secs();
        if let (true, Some(frame)) = (self.analyser.params().adapt_to_light, &frame) {
            let known = self.lights.len();
            if let Some(what) = self.watch_light(frame, t)? {
                ctx.log(what);
            }
            if self.lights.len() > known {
                ctx.publish("vision/status", Message::Vision(self.status()))?;
            }
        }
        let mut analysis = match &frame {
            Some(frame) => self.analyser.analyse_frame(frame, img.id, img.yaw_offset)?,
            None => ImageAnalysis::nothing(),
        };
        if let Some(line) = analysis.summary.take() {
            ctx.log(line);
        }
        if let Some(frame) = &frame
            && let Some(what) = self.learn_from(frame, &analysis, img, t)?
        {
            ctx.log(what);
            ctx.publish("vision/status", Message::Vision(self.status()))?;
        }
        let ImageAnalysis { detection, rois, .. } = analysis;
        let pack = VPack {
            image_id: img.id,
            capture_id: img.capture_id,
            detections: detection.into_iter().collect(),
            rois,
        };
        Ok(ctx.publish_after(
            Time::from_secs(self.analyser.params().seconds_per_image),
            "v_pack",
            Message::VPack(pack),
        )?)
    }
}
