use hri_sim::camera::{self, CEILING, Camera, FLOOR, OBJECT, WALL};
use hri_vision::{ColourSpace, Frame, LabelModels, LookupTable, ModelKind, Selection};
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
}

impl Default for VisionParams {
    fn default() -> Self {
        VisionParams { camera: Camera::default(), min_target_pixels: 8, lut_bits: 6, seconds_per_image: 0.5 }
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
/// publishes a `v_pack` per image: the target, when enough of its pixels are seen, along the image column
/// with most of them, at the distance its apparent size gives.
pub struct VisionNode {
    params: VisionParams,
    target: TargetShape,
    lut: LookupTable,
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
        Ok(VisionNode { params, target, lut })
    }

    /// The target's detection in one image, if any.
    fn detect(&self, img: &ImageMsg) -> (Option<Detection>, Vec<Roi>) {
        let cam = &self.params.camera;
        let (w, h) = (img.width as usize, img.height as usize);
        if w != cam.width || h != cam.height || img.rgb.len() != w * h * 3 {
            return (None, Vec::new());
        }
        let target: Vec<bool> =
            img.rgb.chunks_exact(3).map(|p| self.lut.label([p[0], p[1], p[2]]) == OBJECT).collect();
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
