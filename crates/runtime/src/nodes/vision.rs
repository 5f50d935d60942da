use hri_bus::msg::{ImageMsg, Message, OperatorStatus, Teaching, Time, VPack, VisionStatus};
use hri_bus::{Context, HandlerResult, Interface, Node};
use hri_sim::camera::{CEILING, FLOOR, OBJECT, WALL};
use hri_vision::{ColourMap, ColourSpace, Frame, Illumination, Judgement, LabelModels, Selection};

use crate::Result;
use crate::perception::{ImageAnalyser, ImageAnalysis, SceneSensorCalibration};

/// `vs_vision`: analyses each `camera/image` with the robot's [`ImageAnalyser`] (colour models learned from
/// a view of the target the person showed; with the hierarchy, the IL and LL policies on the image's
/// ROIs) and publishes a `v_pack` per image.
///
/// It also watches the light (`hri-vision`'s illumination detector on the upper half of each image, where
/// the walls and ceiling are): a light it knows switches to that light's models; a new one is adapted to
/// from the known surfaces (walls and ceiling above, the floor in front: per-channel gains fitted to their
/// stored pixels, applied to every label's samples, models refitted) and added to the lights it knows.
#[derive(Clone, Debug)]
pub struct VisionNode {
    analyser: ImageAnalyser,
    /// The HL sensor model measured through this node's analyser, said at the start.
    scene_sensor: Option<SceneSensorCalibration>,
    /// How its analyser was taught, said at the start (`vision/status`).
    teaching: Option<Teaching>,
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
        VisionNode { analyser, scene_sensor: None, teaching: None }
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
        VisionStatus { teaching: self.teaching.clone(), operators }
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

    /// Judges the image's light and switches or adapts the models; says what it did.
    fn watch_light(&mut self, frame: &Frame) -> Result<Option<String>> {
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
                let stored = &lights.lights[current];
                // The known surfaces in the new image; the target's pixels (by the current models) left out.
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
                    &Selection::Fixed(a.params().colour_model),
                )?;
                let name = format!("light {}", lights.lights.len() + 1);
                let params = a.params();
                let mut light =
                    Illumination::learn(&name, &up, Some(models.clone()), samples, &params.detector)?;
                // One image's sub-views understate how much views differ under one light (a bare wall varies
                // little); the teaching view's spread is the floor.
                light.threshold = light.threshold.max(params.light_threshold_floor);
                self.analyser.add_light(light, &models)?;
                Ok(Some(format!(
                    "light change detected (distance {distance:.3} to the nearest known light, expected below {threshold:.3}); learned models for {name} from the walls and floor"
                )))
            }
        }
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
        if let (true, Some(frame)) = (self.analyser.params().adapt_to_light, &frame)
            && let Some(what) = self.watch_light(frame)?
        {
            ctx.log(what);
        }
        let ImageAnalysis { detection, rois, summary, .. } = match &frame {
            Some(frame) => self.analyser.analyse_frame(frame, img.id, img.yaw_offset)?,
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
        Ok(ctx.publish_after(
            Time::from_secs(self.analyser.params().seconds_per_image),
            "v_pack",
            Message::VPack(pack),
        )?)
    }
}
