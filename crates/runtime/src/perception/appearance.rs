//! The target's layered object models ([`TargetAppearance`]): `hri-vision`'s [`ObjectModels`] learned at
//! teaching from what the robot itself saw, and four of their components as the LL's visual operators.
//!
//! The person's teaching gives the examples: the target's region in each frame it was shown in (by motion:
//! the learned mask's box in the last frame, moved back along the region's velocity for the earlier ones),
//! with a box a tenth smaller and one a tenth larger around each, against windows of the same size
//! elsewhere in the same frames (walls, floor, furniture: what the target is not). No label from the
//! renderer enters. The vocabularies (keypoint words, segment types) come from those crops; each component
//! is a kernel classifier, target against background.
//!
//! On a ROI (its bounding box cut from the image) the operator of component `c` ([`MODEL_OPERATORS`]) says
//! how likely that component finds the target: `like` (probability at least [`AppearanceParams::like_at`]),
//! `unsure`, or `unlike` (below [`AppearanceParams::unlike_below`]). A look-alike of the target's colour but
//! another texture is far from both classes for the keypoint components, so they are unsure of it where
//! they are sure of the target; how often each outcome comes for the target, for look-alikes and for blobs
//! on walls is measured at start-up ([`super::roi_analysis::calibrate`]).

use hri_vision::Frame;
use hri_vision::objects::{COMPONENTS, ObjectModels, ObjectParams, Vocabulary, frame_features};
use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};

use crate::{Result, param};

/// The components that are LL operators: their names (as in [`COMPONENTS`]).
pub const MODEL_OPERATORS: [&str; 4] = ["keypoints", "keypoint_layout", "colour_covariance", "segments"];
/// The model operators that do not read colour (grey-level structure only), as indices into
/// [`MODEL_OPERATORS`] (`keypoints`, `keypoint_layout`): what can judge a region under a light the colour
/// models were not carried to.
pub const LIGHT_FREE_OPERATORS: [usize; 2] = [0, 1];
/// Outcomes of a model operator.
pub const MODEL_OUTCOMES: [&str; 3] = ["like", "unsure", "unlike"];

/// How the target's object models are learned and read.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct AppearanceParams {
    /// The object models' parameters (crops are small: a short long side, a fine grid, small vocabularies).
    pub objects: ObjectParams,
    /// Background windows drawn per teaching frame.
    pub background_per_frame: usize,
    /// A component's probability of the target from which it says `like`.
    pub like_at: f64,
    /// ... below which it says `unlike`.
    pub unlike_below: f64,
    /// Seed of the background windows.
    pub seed: u64,
}

impl Default for AppearanceParams {
    fn default() -> Self {
        AppearanceParams {
            objects: ObjectParams {
                long_side: 64,
                step: 4,
                patch: 8,
                words: 48,
                segment_words: 12,
                kmeans_iterations: 10,
                samples_per_image: 60,
                max_subcategories: 1,
                ..ObjectParams::default()
            },
            background_per_frame: 3,
            like_at: 0.6,
            unlike_below: 0.4,
            seed: 11,
        }
    }
}

impl AppearanceParams {
    /// Checks the fields; the error names the bad one.
    pub fn check(&self) -> Result<()> {
        self.objects.check().map_err(|e| param("appearance.objects", e.to_string()))?;
        if self.background_per_frame == 0 {
            return Err(param("appearance.background_per_frame", "draw at least one window per frame"));
        }
        if !(0.0 < self.unlike_below && self.unlike_below <= self.like_at && self.like_at < 1.0) {
            return Err(param(
                "appearance.like_at",
                format!("need 0 < unlike_below ({}) <= like_at ({}) < 1", self.unlike_below, self.like_at),
            ));
        }
        Ok(())
    }
}

/// A box in an image, inclusive pixel bounds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct PixelBox {
    /// First column.
    pub x0: usize,
    /// First row.
    pub y0: usize,
    /// Last column.
    pub x1: usize,
    /// Last row.
    pub y1: usize,
}

impl PixelBox {
    /// This box scaled about its centre by `s`, clipped to a `w`x`h` image (`None` when nothing is left).
    pub fn scaled(self, s: f64, w: usize, h: usize) -> Option<PixelBox> {
        let (cx, cy) = ((self.x0 + self.x1) as f64 / 2.0, (self.y0 + self.y1) as f64 / 2.0);
        let (hw, hh) = ((self.x1 - self.x0) as f64 / 2.0 * s, (self.y1 - self.y0) as f64 / 2.0 * s);
        let clip = |v: f64, max: usize| v.round().clamp(0.0, max.saturating_sub(1) as f64) as usize;
        let b = PixelBox {
            x0: clip(cx - hw, w),
            y0: clip(cy - hh, h),
            x1: clip(cx + hw, w),
            y1: clip(cy + hh, h),
        };
        (b.x1 > b.x0 && b.y1 > b.y0).then_some(b)
    }

    /// How much of this box's area `other` covers.
    fn covered_by(self, other: PixelBox) -> f64 {
        let w = (self.x1.min(other.x1) + 1).saturating_sub(self.x0.max(other.x0));
        let h = (self.y1.min(other.y1) + 1).saturating_sub(self.y0.max(other.y0));
        (w * h) as f64 / ((self.x1 + 1 - self.x0) * (self.y1 + 1 - self.y0)).max(1) as f64
    }

    /// The box's pixels cut from `frame` (clipped to it; empty when it lies outside).
    pub fn cut(self, frame: &Frame) -> Frame {
        if self.x0 >= frame.width
            || self.y0 >= frame.height
            || frame.pixels.len() != frame.width * frame.height
        {
            return Frame { width: 0, height: 0, pixels: Vec::new() };
        }
        let (x1, y1) =
            (self.x1.min(frame.width.saturating_sub(1)), self.y1.min(frame.height.saturating_sub(1)));
        let (w, h) = ((x1 + 1).saturating_sub(self.x0), (y1 + 1).saturating_sub(self.y0));
        let mut pixels = Vec::with_capacity(w * h);
        for y in self.y0..self.y0 + h {
            pixels.extend_from_slice(&frame.pixels[y * frame.width + self.x0..y * frame.width + self.x0 + w]);
        }
        Frame { width: w, height: h, pixels }
    }
}

/// The target's object models, learned from the teaching.
#[derive(Clone, Debug)]
pub struct TargetAppearance {
    models: ObjectModels,
    /// Where each of [`MODEL_OPERATORS`] is in [`COMPONENTS`].
    components: Vec<usize>,
    params: AppearanceParams,
    /// Training crops: target, background.
    pub examples: (usize, usize),
}

impl TargetAppearance {
    /// Learns from the target's box in each of `frames` (`boxes[k]` in `frames[k]`; `None`: not in view).
    pub fn learn(frames: &[Frame], boxes: &[Option<PixelBox>], params: &AppearanceParams) -> Result<Self> {
        params.check()?;
        if frames.len() != boxes.len() {
            return Err(param("boxes", format!("{} boxes for {} frames", boxes.len(), frames.len())));
        }
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(params.seed);
        let (mut crops, mut y) = (Vec::new(), Vec::new());
        for (frame, b) in frames.iter().zip(boxes) {
            let Some(b) = *b else { continue };
            examples_in(frame, b, params.background_per_frame, &mut rng, &mut crops, &mut y);
        }
        let examples = count_examples(&y);
        if examples.0 < 2 || examples.1 < 2 {
            return Err(param(
                "teaching",
                format!(
                    "{} views of the target and {} of the background to learn its object models from; need 2 of each",
                    examples.0, examples.1
                ),
            ));
        }
        let o = &params.objects;
        let raw = crops.iter().map(|c| frame_features(c, o)).collect::<std::result::Result<Vec<_>, _>>()?;
        let vocabulary = Vocabulary::learn(&raw, o);
        let features: Vec<_> = raw.iter().map(|r| vocabulary.encode(r)).collect();
        let models =
            ObjectModels::learn(vec!["target".into(), "background".into()], vocabulary, &features, &y, o)?;
        let components =
            MODEL_OPERATORS.iter().map(|n| COMPONENTS.iter().position(|c| c == n).unwrap_or(0)).collect();
        Ok(TargetAppearance { models, components, params: params.clone(), examples })
    }

    /// Revises the models with the target's box `b` in `frame` (a recognition), as the teaching's frames
    /// were used: the box at three scales against windows elsewhere in the frame; `seed` draws the windows.
    /// The vocabularies stay ([`ObjectModels::revise`]). `Ok(false)`, nothing changed, when the frame has
    /// no room for a window beside the box (the target close by fills it).
    pub fn revise(&mut self, frame: &Frame, b: PixelBox, seed: u64) -> Result<bool> {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let (mut crops, mut y) = (Vec::new(), Vec::new());
        examples_in(frame, b, self.params.background_per_frame, &mut rng, &mut crops, &mut y);
        let added = count_examples(&y);
        if added.0 == 0 || added.1 == 0 {
            return Ok(false);
        }
        let o = &self.params.objects;
        let features = crops
            .iter()
            .map(|c| frame_features(c, o).map(|r| self.models.vocabulary.encode(&r)))
            .collect::<std::result::Result<Vec<_>, _>>()?;
        self.models.revise(&features, &y)?;
        self.examples = (self.examples.0 + added.0, self.examples.1 + added.1);
        Ok(true)
    }

    /// Each model operator's probability that `crop` shows the target.
    pub fn probabilities(&self, crop: &Frame) -> Result<Vec<f64>> {
        let raw = frame_features(crop, &self.params.objects)?;
        let f = self.models.vocabulary.encode(&raw);
        let all: Vec<usize> = (0..COMPONENTS.len()).collect();
        let r = self.models.recognise(&[f], &all).pop().ok_or_else(|| param("crop", "not recognised"))?;
        Ok(self.components.iter().map(|&c| r.components[c].first().copied().unwrap_or(0.5)).collect())
    }

    /// The parameters it was learned with.
    pub fn params(&self) -> &AppearanceParams {
        &self.params
    }

    /// The outcome (an index into [`MODEL_OUTCOMES`]) of a probability.
    pub fn outcome(&self, p: f64) -> usize {
        if p >= self.params.like_at {
            0
        } else if p >= self.params.unlike_below {
            1
        } else {
            2
        }
    }
}

/// The examples one frame gives, pushed onto `crops` and `y`: the target's box `b` at three scales (class
/// 0), and `background` windows of the box's size that the box covers at most a fifth of (class 1).
fn examples_in(
    frame: &Frame,
    b: PixelBox,
    background: usize,
    rng: &mut Xoshiro256PlusPlus,
    crops: &mut Vec<Frame>,
    y: &mut Vec<usize>,
) {
    let (w, h) = (frame.width, frame.height);
    for s in [1.0, 0.9, 1.1] {
        if let Some(sb) = b.scaled(s, w, h) {
            crops.push(sb.cut(frame));
            y.push(0);
        }
    }
    let (bw, bh) = (b.x1.saturating_sub(b.x0), b.y1.saturating_sub(b.y0));
    let mut drawn = 0;
    for _ in 0..50 * background {
        if drawn == background || bw + 1 >= w || bh + 1 >= h {
            break;
        }
        let (x0, y0) = (rng.random_range(0..w - bw), rng.random_range(0..h - bh));
        let window = PixelBox { x0, y0, x1: x0 + bw, y1: y0 + bh };
        if window.covered_by(b) <= 0.2 {
            crops.push(window.cut(frame));
            y.push(1);
            drawn += 1;
        }
    }
}

/// How many examples of the target and of the background `y` labels.
fn count_examples(y: &[usize]) -> (usize, usize) {
    (y.iter().filter(|&&c| c == 0).count(), y.iter().filter(|&&c| c == 1).count())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(w: usize, h: usize) -> Frame {
        Frame { width: w, height: h, pixels: (0..w * h).map(|i| [(i % w) as u8, (i / w) as u8, 0]).collect() }
    }

    #[test]
    fn the_light_free_operators_are_the_keypoint_components() {
        assert_eq!(LIGHT_FREE_OPERATORS.map(|k| MODEL_OPERATORS[k]), ["keypoints", "keypoint_layout"]);
    }

    #[test]
    fn boxes_scale_about_their_centre_cut_their_pixels_and_stay_in_the_image() {
        let f = frame(20, 10);
        let b = PixelBox { x0: 4, y0: 2, x1: 13, y1: 7 };
        let c = b.cut(&f);
        assert_eq!((c.width, c.height), (10, 6));
        assert_eq!((c.pixels[0], c.pixels[c.pixels.len() - 1]), ([4, 2, 0], [13, 7, 0]));
        let big = b.scaled(3.0, 20, 10).unwrap();
        assert_eq!((big.x0, big.y0, big.x1, big.y1), (0, 0, 19, 9), "clipped to the image");
        assert!(b.scaled(0.0, 20, 10).is_none(), "nothing left");
        assert!((b.covered_by(b) - 1.0).abs() < 1e-12);
        assert_eq!(b.covered_by(PixelBox { x0: 15, y0: 0, x1: 19, y1: 9 }), 0.0);
        // A box outside the frame cuts nothing, and describing nothing is an error, not a panic.
        let outside = PixelBox { x0: 30, y0: 2, x1: 40, y1: 7 }.cut(&f);
        assert_eq!(outside.pixels.len(), 0);
        assert!(frame_features(&outside, &AppearanceParams::default().objects).is_err());
    }

    /// A grey 80x60 frame with a blue-and-white checked patch at `x0, y0` (24x24) and its box.
    fn checked_patch(x0: usize, y0: usize) -> (Frame, PixelBox) {
        let (w, h) = (80, 60);
        let pixels = (0..w * h)
            .map(|i| {
                let (x, y) = (i % w, i / w);
                if (x0..x0 + 24).contains(&x) && (y0..y0 + 24).contains(&y) {
                    if ((x - x0) / 4 + (y - y0) / 4).is_multiple_of(2) {
                        [30, 40, 200]
                    } else {
                        [230, 230, 230]
                    }
                } else {
                    [110 + (x % 7) as u8, 110 + (y % 5) as u8, 100]
                }
            })
            .collect();
        (Frame { width: w, height: h, pixels }, PixelBox { x0, y0, x1: x0 + 23, y1: y0 + 23 })
    }

    #[test]
    fn a_recognition_adds_its_views_to_the_object_models() {
        let views: Vec<(Frame, PixelBox)> =
            [(5, 5), (40, 20), (20, 30)].map(|(x, y)| checked_patch(x, y)).into();
        let frames: Vec<Frame> = views.iter().map(|v| v.0.clone()).collect();
        let boxes: Vec<Option<PixelBox>> = views.iter().map(|v| Some(v.1)).collect();
        let params = AppearanceParams::default();
        let mut a = TargetAppearance::learn(&frames, &boxes, &params).unwrap();
        let before = a.examples;
        let (seen, b) = checked_patch(50, 10);
        assert!(a.revise(&seen, b, 1).unwrap());
        assert_eq!(a.examples.0, before.0 + 3, "the box at three scales");
        assert_eq!(a.examples.1, before.1 + params.background_per_frame);
        // The revised models still take the patch for the target, and the grey for what it is not.
        let p = a.probabilities(&b.cut(&seen)).unwrap();
        let q = a.probabilities(&PixelBox { x0: 2, y0: 34, x1: 25, y1: 57 }.cut(&seen)).unwrap();
        assert!(p.iter().sum::<f64>() > q.iter().sum::<f64>(), "{p:?} against {q:?}");
        // A box filling the frame leaves no room for what it is not: nothing is revised.
        let all = PixelBox { x0: 0, y0: 0, x1: 79, y1: 59 };
        assert!(!a.revise(&seen, all, 1).unwrap());
        assert_eq!(a.examples.0, before.0 + 3);
    }

    #[test]
    fn too_few_views_of_the_target_are_refused_with_the_reason() {
        let f = frame(40, 30);
        let e = TargetAppearance::learn(std::slice::from_ref(&f), &[None], &AppearanceParams::default())
            .unwrap_err();
        assert!(e.to_string().contains("0 views of the target"), "{e}");
        let e = TargetAppearance::learn(&[f], &[], &AppearanceParams::default()).unwrap_err();
        assert!(e.to_string().contains("0 boxes for 1 frames"), "{e}");
        let bad = AppearanceParams { like_at: 0.2, ..AppearanceParams::default() };
        assert!(bad.check().unwrap_err().to_string().contains("like_at"));
    }
}
