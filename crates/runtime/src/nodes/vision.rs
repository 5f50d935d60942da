use hri_bus::msg::{
    Candidate, Capture, HumanQuery, ImageMsg, LightAdaptation, Message, ModelRevision, OperatorStatus,
    Teaching, Time, VPack, VisionStatus,
};
use hri_bus::{Context, HandlerResult, Interface, Node};
use hri_nav::Pose2;
use hri_sim::camera::{CEILING, FLOOR, OBJECT, WALL};
use hri_vision::{Blob, ColourMap, ColourSpace, Frame, Illumination, Judgement, LabelModels, Selection};

use super::WHAT_IS_AT;
use super::localiser::Localiser;
use crate::Result;
use crate::perception::appearance::{LIGHT_FREE_OPERATORS, MODEL_OPERATORS};
use crate::perception::novelty::{ClipLearning, learn_from_clip, signature};
use crate::perception::roi_analysis::model_crop;
use crate::perception::{
    ImageAnalyser, ImageAnalysis, LightAdaptationMethod, NovelRegion, SceneSensorCalibration, ThingSize,
    place_of,
};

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
/// And it notices what it does not know: when the robot stands still and an image shows a region that none
/// of its colour models explains ([`ImageAnalyser::unexplained`]) and that it has not watched before (by
/// its colours), it asks the camera for a short clip in that direction ([`WatchParams`]), holding the
/// image's `v_pack` (so the planner waits), and learns from the clip by motion as the teaching does
/// (corners tracked with LK, clustered by velocity, the moving region grown). Something that moved is a
/// candidate object: its size and place come from the image geometry, and the person is asked what it is
/// (`human/query` without choices, [`WHAT_IS_AT`]); their answer names it. Something that did not move is
/// remembered by its colours and not watched again.
///
/// [`WatchParams`]: crate::perception::WatchParams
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
    /// Revisions of the object models so far.
    object_revisions: usize,
    /// Revisions of the colour models undone so far ([`ImageAnalyser::revise_target`]).
    declined: u32,
    /// The capture whose undeclared ROI the object models last judged for region matching.
    judged_capture: Option<u64>,
    /// Where the robot is (`tf`, `odom`), and whether the base stands still.
    pose: Localiser,
    still: bool,
    /// The latest capture that turns on the spot (a scene analysis: the planner holds the robot still
    /// until it has every image's `v_pack`; a glance while driving does not).
    turning: Option<u64>,
    /// The watch in progress.
    watch: Option<Watching>,
    /// Watches given up because their clip did not come in time, and the last one's capture (its late images
    /// are dropped).
    abandoned: usize,
    abandoned_capture: Option<u64>,
    /// Its questions' ids start here: [`NAMING_IDS`], plus `(k + 1) << 32` for robot `k` of a team (teammates
    /// share the person and their images are numbered alike).
    question_ids: u64,
    /// What it watched, the colour signature of each (a thing watched is not watched again) and the id of
    /// the question that asked its name.
    candidates: Vec<(Candidate, [f64; 2], Option<u64>)>,
}

/// A watch: the clip asked for, the image it was asked from and the `v_pack` held for it.
#[derive(Clone, Debug)]
struct Watching {
    capture: u64,
    image: u64,
    yaw_offset: f64,
    region_pixels: usize,
    /// The size of the thing the region would be, standing on the floor.
    size: ThingSize,
    /// The region's middle column.
    column: f64,
    signature: [f64; 2],
    pose: Option<Pose2>,
    frames: Vec<Frame>,
    /// Past this (seconds), the clip is given up and the `v_pack` sent.
    deadline: f64,
    pack: VPack,
}

/// Regions no colour model explains that the object models judge at most, per image, for region matching.
const NOVEL_ROIS_JUDGED: usize = 2;

/// A clip that has not come in this many seconds after its last image was due is given up.
const CLIP_GRACE_S: f64 = 5.0;

/// Capture ids of the clips `vs_vision` asks for start here (the planner's captures count from 1, a
/// team's from `k << 32`; the person's calls from 1 << 60).
pub const WATCH_IDS: u64 = 1 << 58;

/// Ids of `vs_vision`'s questions ("what is this?") start here.
pub const NAMING_IDS: u64 = 1 << 57;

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
            object_revisions: 0,
            declined: 0,
            judged_capture: None,
            pose: Localiser::default(),
            still: false,
            turning: None,
            watch: None,
            abandoned: 0,
            abandoned_capture: None,
            question_ids: NAMING_IDS,
            candidates: Vec::new(),
        }
    }

    /// The node of robot `index` of a team of `size`: its questions' ids are its own.
    pub fn in_team(mut self, index: usize, size: usize) -> VisionNode {
        if size > 1 {
            self.question_ids = NAMING_IDS + ((index as u64 + 1) << 32);
        }
        self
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
            declined: self.declined,
            lights: self.lights.iter().map(|(_, l)| l.clone()).collect(),
            candidates: self.candidates.iter().map(|(c, _, _)| c.clone()).collect(),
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
    /// image shows the whole of it (once per capture): of the object models (at most
    /// [`RevisionParams::max_object_revisions`] a run), and of the colour models when they fit its pixels
    /// poorly. Says what it did.
    ///
    /// [`RevisionParams::enabled`]: crate::perception::RevisionParams::enabled
    /// [`RevisionParams::max_object_revisions`]: crate::perception::RevisionParams::max_object_revisions
    ///
    /// `regions`: the frame's regions no colour model explains, once computed (see
    /// [`VisionNode::judged_by_models`]); dropped when the colour models change.
    fn learn_from(
        &mut self,
        frame: &Frame,
        a: &ImageAnalysis,
        img: &ImageMsg,
        t: f64,
        regions: &mut Option<Vec<NovelRegion>>,
    ) -> Result<Option<String>> {
        let params = self.analyser.params();
        let r = &params.revision;
        let (revise, threshold, min_pixels, min_misfit, max_object_revisions) =
            (r.enabled, r.threshold, r.min_pixels, r.min_misfit, r.max_object_revisions);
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
            // One try per capture once a ROI could be the target (a match costs a new look-up table); until
            // then each of the capture's images is judged again (the object models' judgement costs the
            // features of each ROI's box).
            let judge = self.judged_capture != Some(img.capture_id);
            let candidate = declared
                .filter(|(b, _)| judge && b.pixels.len() >= min_pixels)
                .map(|(b, p)| (b.clone(), p))
                .or_else(|| judge.then(|| self.judged_by_models(frame, a, regions)).flatten());
            if let Some((blob, probability)) =
                candidate.filter(|(b, _)| self.analyser.colour_fit(frame, b) > min_misfit)
            {
                self.judged_capture = Some(img.capture_id);
                // The walls, floor and ceiling as the current models see them, off the target.
                let lut = self.analyser.lut();
                let mut on_target = vec![false; frame.pixels.len()];
                for y in blob.y0..=blob.y1 {
                    for x in blob.x0..=blob.x1 {
                        if let Some(p) = on_target.get_mut(y * frame.width + x) {
                            *p = true;
                        }
                    }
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
                if let Some(m) = self.analyser.match_target(frame, &known, &blob)? {
                    // What the refitted models do not explain may differ.
                    *regions = None;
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
        if !(probability >= threshold && whole(blob)) || self.revised_capture == Some(img.capture_id) {
            return Ok(None);
        }
        let mut said = Vec::new();
        if self.object_revisions < max_object_revisions
            && self.analyser.revise_appearance(frame, blob, img.id)?
        {
            self.object_revisions += 1;
            self.revised_capture = Some(img.capture_id);
            self.revisions.push(revision("object models", probability, blob.pixels.len()));
            let e = self.analyser.appearance().map_or((0, 0), |a| a.examples);
            said.push(format!(
                "revised the {class}'s object models from image {} (its box, recognised at {probability:.2}, threshold {threshold:.2}, against windows elsewhere in the image; now {} crops of it and {} of what it is not); revision {}",
                img.id,
                e.0,
                e.1,
                self.revisions.len()
            ));
        }
        if self.analyser.colour_fit(frame, blob) > min_misfit {
            let revised = self.analyser.revise_target(frame, blob)?;
            let pixels = revised.pixels;
            // Once per capture, accepted or not (each try costs a new look-up table).
            self.revised_capture = Some(img.capture_id);
            if revised.accepted {
                *regions = None;
                self.revisions.push(revision("recognition", probability, pixels));
                said.push(format!(
                    "revised the {class}'s colour models under {light} from image {} ({pixels} pixels recognised at {probability:.2}, threshold {threshold:.2}; colour fit {:.2} -> {:.2}); revision {}",
                    img.id,
                    revised.before,
                    revised.after,
                    self.revisions.len()
                ));
            } else {
                self.declined += 1;
                said.push(format!(
                    "undid a revision of the {class}'s colour models under {light} from image {} ({pixels} pixels recognised at {probability:.2}): the revised models fit them {:.2} (before {:.2}, 1 is the edge of near) and the pixels it knew the {class} by {:.2}",
                    img.id,
                    revised.after,
                    revised.before,
                    revised.known_fit
                ));
            }
        }
        Ok((!said.is_empty()).then(|| said.join("; ")))
    }
}

impl VisionNode {
    /// The ROI that the object models take for the target when the hierarchy declared none, under a light
    /// carried by gains, with their mean probability: the largest of the colour models' ROIs, judged by all
    /// the model operators and then by those that do not read colour ([`LIGHT_FREE_OPERATORS`]: under a
    /// light the gains do not carry, the colour components are what fails), or, as the carried colours
    /// may miss the target altogether, one of the largest regions that no colour model explains, of a
    /// thing's size on the floor ([`NOVEL_ROIS_JUDGED`] at most), judged by the light-free operators.
    ///
    /// `regions` holds the frame's regions no colour model explains once they are computed (the caller's,
    /// for [`VisionNode::maybe_watch`] on the same image).
    fn judged_by_models(
        &self,
        frame: &Frame,
        a: &ImageAnalysis,
        regions: &mut Option<Vec<NovelRegion>>,
    ) -> Option<(Blob, f64)> {
        let appearance = self.analyser.appearance()?;
        let params = self.analyser.params();
        let min_pixels = params.revision.min_pixels;
        let gains = self.analyser.light_gains(self.analyser.current_light()).unwrap_or([1.0; 3]);
        let like_at = appearance.params().like_at;
        let probabilities = |b: &Blob| appearance.probabilities(&model_crop(frame, b, gains)).ok();
        let mean = |p: &[f64], of: &[usize]| {
            of.iter().filter_map(|&k| p.get(k)).sum::<f64>() / of.len().max(1) as f64
        };
        const ALL: [usize; MODEL_OPERATORS.len()] = [0, 1, 2, 3];
        let light_free = &LIGHT_FREE_OPERATORS;
        let coloured = a.areas.iter().filter(|b| b.pixels.len() >= min_pixels).max_by_key(|b| b.pixels.len());
        let liked = coloured.and_then(|b| {
            let p = probabilities(b)?;
            [mean(&p, &ALL), mean(&p, light_free)].into_iter().find(|m| *m >= like_at).map(|m| (b.clone(), m))
        });
        if liked.is_some() {
            return liked;
        }
        let w = &params.watch;
        regions
            .get_or_insert_with(|| self.analyser.unexplained(frame))
            .iter()
            .filter(|r| w.thing_size(r, &params.camera).is_some())
            .map(|r| self.analyser.unexplained_blob(frame, r))
            .filter(|b| b.pixels.len() >= min_pixels)
            .take(NOVEL_ROIS_JUDGED)
            .find_map(|b| {
                let m = mean(&probabilities(&b)?, light_free);
                (m >= like_at).then_some((b, m))
            })
    }

    /// Watches what `frame` shows that no colour model explains, when the image is one of a scene
    /// analysis (the robot stands still for it), nothing is being watched, watches are left, and it has
    /// not watched the same colours before: asks for the clip and keeps `pack` until it is taken (`None`);
    /// otherwise gives `pack` back. `regions`: the frame's regions no colour model explains, when they were
    /// computed under the models in use.
    fn maybe_watch(
        &mut self,
        ctx: &mut Context,
        frame: &Frame,
        img: &ImageMsg,
        pack: VPack,
        regions: Option<Vec<NovelRegion>>,
    ) -> Result<Option<VPack>> {
        let w = &self.analyser.params().watch;
        let analysis = self.turning == Some(img.capture_id);
        if !w.enabled
            || !analysis
            || !self.still
            || self.watch.is_some()
            || self.candidates.len() + self.abandoned >= w.max_watches
        {
            return Ok(Some(pack));
        }
        let gains = self.analyser.light_gains(self.analyser.current_light()).unwrap_or([1.0; 3]);
        let (same, camera) = (w.same_colour, &self.analyser.params().camera);
        // A thing standing on the floor, of a thing's size.
        let thing = |r: crate::perception::NovelRegion| w.thing_size(&r, camera).map(|s| (r, s));
        let regions = regions.unwrap_or_else(|| self.analyser.unexplained(frame));
        let new = regions.into_iter().filter_map(thing).find_map(|(r, size)| {
            let sig = signature(r.tested.iter().map(|&i| frame.pixels[i]), gains);
            let known = self.candidates.iter().any(|(_, s, _)| (s[0] - sig[0]).hypot(s[1] - sig[1]) <= same);
            (!known).then_some((r, size, sig))
        });
        let Some((region, size, sig)) = new else { return Ok(Some(pack)) };
        let (frames, interval) = (w.frames, w.interval_s);
        let capture = WATCH_IDS + img.id;
        ctx.publish(
            "camera/capture",
            Message::Capture(Capture::clip(capture, img.yaw_offset, frames, interval)),
        )?;
        ctx.log(format!(
            "image {} shows something none of its colour models explains ({} pixels, columns {}-{}, rows {}-{}): watching it for {:.1} s to see whether it moves",
            img.id,
            region.pixels,
            region.x0,
            region.x1,
            region.y0,
            region.y1,
            interval * f64::from(frames - 1)
        ));
        self.watch = Some(Watching {
            capture,
            image: img.id,
            yaw_offset: img.yaw_offset,
            region_pixels: region.pixels,
            size,
            column: (region.x0 + region.x1) as f64 / 2.0,
            signature: sig,
            pose: self.pose.pose(),
            frames: Vec::new(),
            deadline: ctx.now().secs() + interval * f64::from(frames - 1) + CLIP_GRACE_S,
            pack,
        });
        Ok(None)
    }

    /// An image of the clip being taken; with the last, learns from its motion, says what it found, asks
    /// the person to name a new object, and sends the `v_pack` it held.
    fn clip_image(&mut self, ctx: &mut Context, img: &ImageMsg) -> Result<()> {
        let Some(watch) = self.watch.as_mut() else { return Ok(()) };
        if let Some(frame) = self.analyser.camera_frame(img) {
            watch.frames.push(frame);
        }
        let wanted = self.analyser.params().watch.frames as usize;
        if watch.frames.len() < wanted {
            return Ok(());
        }
        let Some(watch) = self.watch.take() else { return Ok(()) };
        let params = self.analyser.params();
        let (camera, w) = (&params.camera, &params.watch);
        // A quarter of the region watched or more.
        let min = (watch.region_pixels / 4).max(w.bootstrap.min_pixels);
        let learned = learn_from_clip(&watch.frames, camera, &w.bootstrap, min);
        let mut candidate = Candidate {
            t: ctx.now().secs(),
            image: watch.image,
            region_pixels: watch.region_pixels as u32,
            moved: false,
            mask_pixels: 0,
            mask_box: None,
            height_m: 0.0,
            radius_m: 0.0,
            distance_m: 0.0,
            bearing: 0.0,
            at: None,
            name: None,
        };
        // Where the thing's centre stands on the map.
        let place = |bearing: f64, distance: f64, radius: f64| {
            watch.pose.map(|p| <[f64; 2]>::from(place_of(p, bearing, distance + radius)))
        };
        let line = match &learned {
            Ok(ClipLearning { thing: Some(o), .. }) => {
                let bearing = self.analyser.bearing_of(o.blob.mean_column(camera.width), watch.yaw_offset);
                let b = &o.blob;
                candidate = Candidate {
                    moved: true,
                    mask_pixels: b.pixels.len() as u32,
                    mask_box: Some([b.x0, b.y0, b.x1, b.y1].map(|v| v as u32)),
                    height_m: o.height_m,
                    radius_m: o.radius_m,
                    distance_m: o.distance_m,
                    bearing,
                    at: place(bearing, o.distance_m, o.radius_m),
                    ..candidate
                };
                format!(
                    "it moves: learned it by its motion as candidate object {} ({} pixels of it over {} images, {:.2} m tall, radius {:.2} m, {:.1} m away at bearing {:.0}°)",
                    self.candidates.iter().filter(|(c, _, _)| c.moved).count() + 1,
                    b.pixels.len(),
                    watch.frames.len(),
                    o.height_m,
                    o.radius_m,
                    o.distance_m,
                    bearing.to_degrees()
                )
            }
            still => {
                // Where the still thing stands (its region meets the floor in view).
                let s = watch.size;
                let bearing = self.analyser.bearing_of(watch.column, watch.yaw_offset);
                candidate = Candidate {
                    height_m: s.height_m,
                    radius_m: s.radius_m,
                    distance_m: s.distance_m,
                    bearing,
                    at: place(bearing, s.distance_m, s.radius_m),
                    ..candidate
                };
                match still {
                    Ok(l) => format!(
                        "nothing there moved ({} corners tracked, {} moved): remembered as a still thing it does not know",
                        l.tracks, l.moving_tracks
                    ),
                    Err(e) => format!(
                        "nothing learned from the clip ({e}): remembered as a still thing it does not know"
                    ),
                }
            }
        };
        ctx.log(line);
        let mut asked = None;
        if let (true, Some([x, y])) = (candidate.moved, candidate.at) {
            let side = if candidate.bearing >= 0.0 { "left" } else { "right" };
            // Unique per question of this node (image ids are unique per camera).
            let id = self.question_ids + watch.image;
            asked = Some(id);
            let question = HumanQuery {
                id,
                text: format!(
                    "I saw something new moving, {:.1} m away to my {side} (about {:.2} m tall): what is it?",
                    candidate.distance_m, candidate.height_m
                ),
                subject: format!("{WHAT_IS_AT}{x:.2} {y:.2}"),
                choices: Vec::new(),
                timeout_s: 60.0,
            };
            ctx.publish("human/query", Message::HumanQuery(question))?;
        }
        self.candidates.push((candidate, watch.signature, asked));
        ctx.publish("vision/status", Message::Vision(self.status()))?;
        Ok(ctx.publish("v_pack", Message::VPack(watch.pack))?)
    }

    /// Gives up the watch in progress (its clip did not come in time): says so and sends the `v_pack` it held.
    fn give_up_watch(&mut self, ctx: &mut Context) -> Result<()> {
        let Some(watch) = self.watch.take() else { return Ok(()) };
        self.abandoned += 1;
        self.abandoned_capture = Some(watch.capture);
        ctx.log(format!(
            "gave up watching what image {} showed: {} of the clip's {} images came in time",
            watch.image,
            watch.frames.len(),
            self.analyser.params().watch.frames
        ));
        Ok(ctx.publish("v_pack", Message::VPack(watch.pack))?)
    }

    /// A person's answer to "what is this?": names that candidate.
    fn named(&mut self, ctx: &mut Context, a: &hri_bus::msg::HumanAnswer) -> Result<()> {
        let Some(k) = self.candidates.iter().position(|(c, _, q)| *q == Some(a.id) && c.name.is_none())
        else {
            return Ok(());
        };
        let number = self.candidates[..=k].iter().filter(|(c, _, _)| c.moved).count();
        let c = &mut self.candidates[k].0;
        match a.text.as_deref().map(str::trim).filter(|t| !t.is_empty()) {
            Some(name) => {
                c.name = Some(name.to_string());
                ctx.log(format!("the person says candidate object {number} is a {name}"));
                Ok(ctx.publish("vision/status", Message::Vision(self.status()))?)
            }
            None => {
                ctx.log(format!("no name for candidate object {number}"));
                Ok(())
            }
        }
    }
}

impl Node for VisionNode {
    fn name(&self) -> &str {
        "vs_vision"
    }

    fn interface(&self) -> Interface {
        Interface::new(
            &["camera/image", "camera/capture", "tf", "odom", "human/answer"],
            &["v_pack", "vision/status", "camera/capture", "human/query"],
            None,
        )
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
        if self.watch.as_ref().is_some_and(|w| ctx.now().secs() > w.deadline) {
            self.give_up_watch(ctx)?;
        }
        if self.pose.take(msg) {
            if let Message::Odometry(o) = msg {
                self.still = o.twist.linear.abs() < 1e-3 && o.twist.angular.abs() < 1e-3;
            }
            return Ok(());
        }
        match msg {
            Message::HumanAnswer(a) => return Ok(self.named(ctx, a)?),
            Message::Capture(c) if c.views > 1 => {
                self.turning = Some(c.id);
                return Ok(());
            }
            Message::Capture(_) => return Ok(()),
            _ => {}
        }
        let Message::Image(img) = msg else { return Ok(()) };
        if self.watch.as_ref().is_some_and(|w| w.capture == img.capture_id) {
            return Ok(self.clip_image(ctx, img)?);
        }
        if self.abandoned_capture == Some(img.capture_id) {
            // An image of a clip given up, come late: not one the planner waits for.
            return Ok(());
        }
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
        // The regions no colour model explains, computed at most once for the image's analysis and watch.
        let mut regions = None;
        if let Some(frame) = &frame
            && let Some(what) = self.learn_from(frame, &analysis, img, t, &mut regions)?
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
        // Held while the clip is taken: the planner waits for it.
        let pack = match &frame {
            Some(frame) => match self.maybe_watch(ctx, frame, img, pack, regions)? {
                Some(pack) => pack,
                None => return Ok(()),
            },
            None => pack,
        };
        Ok(ctx.publish_after(
            Time::from_secs(self.analyser.params().seconds_per_image),
            "v_pack",
            Message::VPack(pack),
        )?)
    }
}
