//! The intermediate and low levels of the hierarchy (IL and LL), run inside `vs_vision` where the pixels are.
//!
//! An image's regions of interest come from the target's learned models ([`object_rois`]): the connected
//! blobs of pixels its colour look-up table labels as the target ([`blobs`]), grown into the window its
//! learned size would fill where each stands, so that a target broken into pieces (by a lamp, by its own
//! bands of colour) is one ROI. Up to six visual operators examine one ROI:
//!
//! - `colour`: how the blob's colours differ from the target's under the light in use (from the pixels it was
//!   taught from, carried to the light): the distance of its mean `(r, g)` chromaticity and how differently
//!   its pixels share out among the parts of the target's colour mixture (a textured target has several
//!   colours: the blue box's blue, yellow tape and navy print), both within bounds: `close` (0.02 and 0.06),
//!   `near` (0.05 and 0.12), `far`;
//! - `size`: the blob's width and height in metres (its distance from where its bottom meets the floor) against
//!   the target's known size: `match`, `near`, `off`, or `cut` when the image's edge cuts the blob;
//! - with the target's object models ([`super::appearance`], learned from the teaching frames):
//!   `keypoints`, `keypoint_layout`, `colour_covariance` and `segments`, each a component's classifier on the
//!   ROI's box: `like`, `unsure`, `unlike` (the first of them on a ROI computes the features of all four).
//!
//! Their confusion matrices over the ROI hypotheses (`target`, `other` object, `nothing`: a blob on a wall or
//! floor) are measured by [`calibrate`] on rendered views of the target (with its surface as the robot saw
//! it) and of look-alike objects (similar colour, other sizes, random patterned surfaces) in the world's
//! map, ground truth from the renderer's label image. Their costs are fixed seconds
//! ([`HierarchyParams::operator_costs_s`], [`HierarchyParams::model_operator_costs_s`]: about what each
//! takes here) so that the policies, and so the runs, do not depend on the machine's load;
//! [`Calibration::measured_s`] reports what they took. The LL policy
//! (`hri-search`'s [`RoiPolicy`], SARSOP on the measured models) chooses which operator to run on a ROI and
//! when to declare what it holds; the IL policy ([`ImagePolicy`], generated at run time for the image's ROI
//! count from what the LL policy achieves) chooses which ROI to analyse and when to declare where the target
//! is, or that it is absent. An operator gives the same answer twice on the same pixels, so within one image
//! an operator runs at most once on a ROI (the LL-POMDP is built `once_per_roi` and knows it) and a ROI is
//! analysed at most once (the IL-POMDP too: `ImagePomdp::build_once_per_roi`, whose states remember which
//! ROIs were analysed).

use std::time::Instant;

use hri_nav::{OccupancyGrid, Pose2, raycast};
use hri_search::{
    DecisionRewards, ImageAction, ImagePolicy, ImagePomdp, Operator, OperatorModels, RoiPolicy,
};
use hri_sim::camera::{self, Camera, OBJECT, SceneObject, render};
pub use hri_vision::segment::{Blob, blobs};
use hri_vision::{ColourModel, ColourSpace, Frame, Gaussian, LookupTable};
use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};

use super::appearance::{MODEL_OPERATORS, MODEL_OUTCOMES, PixelBox, TargetAppearance};
use crate::{Result, param};

fn default_model_costs() -> [f64; 4] {
    MODEL_OPERATOR_COSTS_S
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

/// The operators, in model order.
pub const OPERATORS: [&str; 2] = ["colour", "size"];
/// Outcomes of the `colour` operator.
pub const COLOUR_OUTCOMES: [&str; 3] = ["close", "near", "far"];
/// The `colour` operator's bounds for `close`: mean chromaticity distance and share distance.
const CLOSE: [f64; 2] = [0.02, 0.06];
/// Its bounds for `near`.
const NEAR: [f64; 2] = [0.05, 0.12];
/// Outcomes of the `size` operator.
pub const SIZE_OUTCOMES: [&str; 4] = ["match", "near", "off", "cut"];
/// Each operator's outcomes, in [`OPERATORS`] order.
const OUTCOMES: [&[&str]; 2] = [&COLOUR_OUTCOMES, &SIZE_OUTCOMES];
/// The default costs of the model operators ([`MODEL_OPERATORS`]), seconds: about what each takes on a
/// ROI on this project's 2-core machine (the first one to run on a ROI computes the features of all of them).
const MODEL_OPERATOR_COSTS_S: [f64; 4] = [0.003, 0.003, 0.002, 0.003];
/// ROIs of each hypothesis the model operators are measured on at most.
const MODEL_CALIBRATION_ROIS: usize = 150;
/// The ROI hypotheses.
pub const HYPOTHESES: [&str; 3] = ["target", "other", "nothing"];

/// Parameters of the IL/LL analysis.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct HierarchyParams {
    /// Analyse ROIs with the IL/LL policies (`false`: every target-coloured pixel is the target's).
    pub enabled: bool,
    /// Run time charged for the `colour` and the `size` operator, seconds (the POMDPs' costs; fixed so that
    /// the policies do not depend on the machine: [`Calibration::measured_s`] reports what they took).
    pub operator_costs_s: [f64; 2],
    /// The same for the object models' operators ([`MODEL_OPERATORS`]), when the target has them.
    #[serde(default = "default_model_costs")]
    pub model_operator_costs_s: [f64; 4],
    /// Prior over a ROI's content (`target`, `other`, `nothing`); `None`: how often each was seen in the
    /// calibration views (one pseudo-count each).
    pub prior: Option<[f64; 3]>,
    /// Prior probability that the target is in one of an image's ROIs.
    pub p_present: f64,
    /// Rewards of the LL and IL declarations.
    pub rewards: DecisionRewards,
    /// SARSOP precision for the LL and IL policies.
    pub precision: f64,
    /// The most ROIs analysed per image (the largest blobs). The IL policy of an image with n ROIs is
    /// solved when first needed (measured with the office's calibration: 6 ROIs 157 ms; before the IL
    /// knew that a ROI is analysed once, 6.9 s).
    pub max_rois: usize,
    /// Pixels a blob needs to be a ROI.
    pub min_pixels: usize,
    /// How the ROIs are made from the colour models' pixels ([`object_rois`]).
    #[serde(default)]
    pub rois: RoiSource,
    /// Rendered views the operator models are measured on.
    pub calibration_views: usize,
    /// Seed of the calibration views.
    pub seed: u64,
}

impl Default for HierarchyParams {
    fn default() -> Self {
        HierarchyParams {
            enabled: true,
            operator_costs_s: [0.002, 0.001],
            model_operator_costs_s: MODEL_OPERATOR_COSTS_S,
            prior: None,
            p_present: 0.5,
            rewards: DecisionRewards::default(),
            precision: 0.01,
            max_rois: 6,
            min_pixels: 8,
            rois: RoiSource::Objects,
            calibration_views: 400,
            seed: 7,
        }
    }
}

impl HierarchyParams {
    /// Checks the fields; the error names the bad one.
    pub fn check(&self) -> Result<()> {
        if self.operator_costs_s.iter().any(|c| !(c.is_finite() && *c >= 0.0)) {
            return Err(param("hierarchy.operator_costs_s", "costs must be non-negative seconds"));
        }
        if self.model_operator_costs_s.iter().any(|c| !(c.is_finite() && *c >= 0.0)) {
            return Err(param("hierarchy.model_operator_costs_s", "costs must be non-negative seconds"));
        }
        if let Some(prior) = self.prior {
            let sum: f64 = prior.iter().sum();
            if prior.iter().any(|p| !(0.0..=1.0).contains(p)) || (sum - 1.0).abs() > 1e-6 {
                return Err(param("hierarchy.prior", format!("{prior:?} is not a distribution")));
            }
        }
        if !(self.p_present > 0.0 && self.p_present < 1.0) {
            return Err(param("hierarchy.p_present", format!("{} must be in (0, 1)", self.p_present)));
        }
        if !(self.precision > 0.0 && self.precision.is_finite()) {
            return Err(param("hierarchy.precision", format!("{} must be positive", self.precision)));
        }
        if !(1..=hri_search::MAX_ONCE_ROIS).contains(&self.max_rois) {
            return Err(param(
                "hierarchy.max_rois",
                format!("{}: use 1 to {}", self.max_rois, hri_search::MAX_ONCE_ROIS),
            ));
        }
        if self.min_pixels == 0 {
            return Err(param("hierarchy.min_pixels", "must be at least 1"));
        }
        if !(10..=100_000).contains(&self.calibration_views) {
            return Err(param(
                "hierarchy.calibration_views",
                format!("{}: use 10 to 100000 views", self.calibration_views),
            ));
        }
        self.rewards.check()?;
        Ok(())
    }
}

/// The distance (metres, along the optical axis) to where a blob's bottom meets the floor, when the image
/// shows that line (the blob does not reach the bottom row).
pub fn floor_depth(cam: &Camera, blob: &Blob) -> Option<f64> {
    let mid = cam.height as f64 / 2.0;
    (blob.y1 + 1 < cam.height && blob.y1 as f64 + 0.5 > mid)
        .then(|| cam.eye_height * camera::focal(cam) / (blob.y1 as f64 + 0.5 - mid))
}

/// How an image's ROIs are made from the colour models' pixels.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RoiSource {
    /// Each connected blob of target-coloured pixels is a ROI.
    Blobs,
    /// The blobs grown into the window the target would fill where each stands ([`object_rois`]).
    #[default]
    Objects,
}

/// How much larger than the target's learned size (seen at the depth where it meets the floor) a grown
/// ROI may be: the size from teaching is within a few per cent, the floor line within a row or two.
const GROWN_SLACK: f64 = 1.25;
/// The widest gap between a piece and the group it joins, as a share of the target's height (width) there.
const MAX_GAP: f64 = 0.2;

/// An image's ROIs ([`object_rois`]).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Rois {
    /// The ROIs, largest first.
    pub rois: Vec<Blob>,
    /// The connected blobs they were made of.
    pub pieces: usize,
}

/// An image's ROIs under `source`, largest first: the connected blobs of `mask` of at least `min_pixels`
/// pixels ([`blobs`]), or ([`RoiSource::Objects`]) those blobs grown into objects by the target's learned
/// shape. Starting from the lowest blob not yet taken, the window the target would fill if it stood
/// where the group meets the floor (its radius and height at that depth, [`floor_depth`]) takes in every
/// other blob inside it, so long as the group still fits 1.25 times the target's size at the
/// group's foot. A target that a lamp or its own bands
/// of colour break into pieces is then one ROI, as its operators (its box, its size, its texture) need it
/// whole; a blob of no thing's size (a strip of wall, one at the horizon) stays as it is.
pub fn object_rois(
    mask: &[bool],
    cam: &Camera,
    target: &TargetShape,
    min_pixels: usize,
    source: RoiSource,
) -> Rois {
    let mut pieces = blobs(mask, cam.width, cam.height, min_pixels);
    if source == RoiSource::Blobs || pieces.len() < 2 {
        return Rois { pieces: pieces.len(), rois: pieces };
    }
    // A group grows from its lowest piece, whose foot fixes the depth, upwards (of equal feet, the
    // largest first).
    pieces.sort_by_key(|b| (std::cmp::Reverse(b.y1), std::cmp::Reverse(b.pixels.len())));
    let f = camera::focal(cam);
    // The target's extent in pixels (width, height) if its foot were on row `bottom`.
    let extent = |bottom: usize| {
        let probe = Blob { pixels: Vec::new(), x0: 0, x1: 0, y0: bottom, y1: bottom };
        floor_depth(cam, &probe).map(|d| (2.0 * target.radius * f / d, target.height * f / d))
    };
    let mut taken = vec![false; pieces.len()];
    let mut out: Vec<Blob> = Vec::with_capacity(pieces.len());
    for i in 0..pieces.len() {
        if taken[i] {
            continue;
        }
        taken[i] = true;
        let mut group = vec![i];
        let (mut x0, mut x1, mut y0, mut y1) = (pieces[i].x0, pieces[i].x1, pieces[i].y0, pieces[i].y1);
        loop {
            let mut grew = false;
            for j in 0..pieces.len() {
                if taken[j] {
                    continue;
                }
                let b = &pieces[j];
                let (nx0, nx1, ny0, ny1) = (x0.min(b.x0), x1.max(b.x1), y0.min(b.y0), y1.max(b.y1));
                let Some((w, h)) = extent(ny1) else { continue };
                let fits = ((nx1 + 1 - nx0) as f64) <= GROWN_SLACK * w.max(1.0)
                    && ((ny1 + 1 - ny0) as f64) <= GROWN_SLACK * h.max(1.0);
                // A piece of the same thing lies mostly above or below the lowest piece (a band), or
                // beside the group and narrow (a side in shadow): not a strip of wall that the window
                // only crosses.
                let shared = |a0: usize, a1: usize, b0: usize, b1: usize| {
                    (a1.min(b1) + 1).saturating_sub(a0.max(b0)) as f64 / (b1 + 1 - b0) as f64
                };
                // The rows (columns) between the piece and the group: a band's gap is thin.
                let gap = |a0: usize, a1: usize, b0: usize, b1: usize| {
                    b0.saturating_sub(a1).max(a0.saturating_sub(b1)) as f64
                };
                let (c0, c1) = (pieces[i].x0, pieces[i].x1);
                let stacked = shared(c0, c1, b.x0, b.x1) >= 0.5 && gap(y0, y1, b.y0, b.y1) <= MAX_GAP * h;
                let beside = shared(y0, y1, b.y0, b.y1) >= 0.5
                    && ((b.x1 + 1 - b.x0) as f64) <= 0.5 * w
                    && gap(x0, x1, b.x0, b.x1) <= MAX_GAP * w;
                if fits && (stacked || beside) {
                    taken[j] = true;
                    group.push(j);
                    (x0, x1, y0, y1) = (nx0, nx1, ny0, ny1);
                    grew = true;
                }
            }
            if !grew {
                break;
            }
        }
        if group.len() == 1 {
            out.push(pieces[i].clone());
            continue;
        }
        let mut pixels: Vec<usize> = group.iter().flat_map(|&k| pieces[k].pixels.iter().copied()).collect();
        pixels.sort_unstable();
        out.push(Blob { pixels, x0, x1, y0, y1 });
    }
    out.sort_by_key(|b| std::cmp::Reverse(b.pixels.len()));
    Rois { rois: out, pieces: pieces.len() }
}

/// The `colour` operator's reference under one light: the target's mean `(r, g)` chromaticity, the parts of
/// its colour mixture (in [`ColourSpace::Chromaticity`]) and the share of its pixels each part explains best.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ColourReference {
    /// The mean `(r, g)` chromaticity.
    pub chromaticity: [f64; 2],
    /// The mixture's parts: log weight and Gaussian.
    pub parts: Vec<(f64, Gaussian)>,
    /// The share of the target's pixels each part explains best.
    pub shares: Vec<f64>,
}

impl ColourReference {
    /// The reference from the target's pixels and its colour model (a mixture: its parts; another model:
    /// the mean alone).
    pub fn new(pixels: &[[u8; 3]], model: Option<&ColourModel>) -> Self {
        let parts: Vec<(f64, Gaussian)> = match model {
            Some(ColourModel::Gmm(g)) => {
                g.weights.iter().map(|w| w.max(1e-12).ln()).zip(g.components.iter().cloned()).collect()
            }
            _ => Vec::new(),
        };
        let mut r = ColourReference {
            chromaticity: mean_chromaticity(pixels.iter().copied()),
            parts,
            shares: Vec::new(),
        };
        r.shares = r.shares_of(pixels.iter().copied());
        r
    }

    /// The part that explains a pixel best (0 without parts).
    pub fn part_of(&self, p: [u8; 3]) -> usize {
        let x = ColourSpace::Chromaticity.convert(p);
        (0..self.parts.len())
            .max_by(|&a, &b| {
                let la = self.parts[a].0 + self.parts[a].1.log_pdf(&x);
                let lb = self.parts[b].0 + self.parts[b].1.log_pdf(&x);
                la.total_cmp(&lb)
            })
            .unwrap_or(0)
    }

    /// How `pixels` share out among the parts (empty without parts).
    pub fn shares_of(&self, pixels: impl Iterator<Item = [u8; 3]>) -> Vec<f64> {
        let mut counts = vec![0.0f64; self.parts.len()];
        if self.parts.is_empty() {
            return counts;
        }
        let mut n = 0.0;
        for p in pixels {
            counts[self.part_of(p)] += 1.0;
            n += 1.0;
        }
        counts.iter_mut().for_each(|c| *c /= f64::max(n, 1.0));
        counts
    }

    /// How far some pixels are from the reference: the larger of their mean chromaticity's distance and
    /// their share distance, each over its bound for the `colour` operator's `near` (0.05 and 0.12), so 1 is
    /// the edge of `near`; infinite for no pixels.
    pub fn fit(&self, pixels: &[[u8; 3]]) -> f64 {
        if pixels.is_empty() {
            return f64::INFINITY;
        }
        let m = mean_chromaticity(pixels.iter().copied());
        let d = (m[0] - self.chromaticity[0]).hypot(m[1] - self.chromaticity[1]);
        (d / NEAR[0]).max(self.share_distance(pixels.iter().copied()) / NEAR[1])
    }

    /// The total variation distance (0 to 1) between some pixels' shares and the target's.
    pub fn share_distance(&self, pixels: impl Iterator<Item = [u8; 3]>) -> f64 {
        let shares = self.shares_of(pixels);
        0.5 * shares.iter().zip(&self.shares).map(|(a, b)| (a - b).abs()).sum::<f64>()
    }
}

/// What the operators compare against: the current colour models and the target's shape.
#[derive(Clone, Copy, Debug)]
pub struct OperatorContext<'a> {
    /// The camera.
    pub camera: &'a Camera,
    /// The target's class and size.
    pub target: &'a TargetShape,
    /// The target's colours under the light in use (the `colour` operator's reference).
    pub reference: &'a ColourReference,
    /// The target's object models, when it has them: their operators follow `colour` and `size`.
    pub appearance: Option<&'a TargetAppearance>,
    /// The per-channel gains from the light the object models were learned under to the light in use: a
    /// ROI's crop is divided by them before the models see it (von Kries; `[1.0; 3]`: the same light).
    pub light_gains: [f64; 3],
}

/// What the operators have computed on one ROI (the object models' probabilities, computed once for all
/// of their operators).
#[derive(Clone, Debug, Default)]
pub struct RoiCache {
    models: Option<Vec<f64>>,
}

/// A blob's bounding box cut from `frame` as the object models see it: each channel divided by the light's
/// `gains` from the light they were learned under (von Kries).
pub fn model_crop(frame: &Frame, blob: &Blob, gains: [f64; 3]) -> Frame {
    as_models_see(PixelBox { x0: blob.x0, y0: blob.y0, x1: blob.x1, y1: blob.y1 }.cut(frame), gains)
}

/// `frame` as the object models see it: each channel divided by the light's `gains`.
pub fn as_models_see(mut frame: Frame, gains: [f64; 3]) -> Frame {
    if gains != [1.0; 3] {
        for p in &mut frame.pixels {
            *p = [0, 1, 2].map(|c| (f64::from(p[c]) / gains[c].max(1e-3)).round().clamp(0.0, 255.0) as u8);
        }
    }
    frame
}

/// The mean `(r, g)` chromaticity (`R/(R+G+B)`, `G/(R+G+B)`, `hri-vision`'s [`ColourSpace::Chromaticity`]
/// without its brightness, which falls with distance) of some pixels.
pub fn mean_chromaticity(pixels: impl Iterator<Item = [u8; 3]>) -> [f64; 2] {
    let (mut sum, mut n) = ([0.0; 2], 0usize);
    for p in pixels {
        let [r, g, _] = ColourSpace::Chromaticity.convert(p);
        sum[0] += r;
        sum[1] += g;
        n += 1;
    }
    sum.map(|v| v / n.max(1) as f64)
}

impl OperatorContext<'_> {
    /// How many operators there are: `colour`, `size` and, with object models, [`MODEL_OPERATORS`].
    pub fn operators(&self) -> usize {
        OPERATORS.len() + if self.appearance.is_some() { MODEL_OPERATORS.len() } else { 0 }
    }

    /// Operator `k`'s name.
    pub fn name(&self, k: usize) -> &'static str {
        OPERATORS.get(k).or_else(|| MODEL_OPERATORS.get(k - OPERATORS.len())).copied().unwrap_or("?")
    }

    /// Operator `k`'s outcomes.
    pub fn outcomes(&self, k: usize) -> &'static [&'static str] {
        OUTCOMES.get(k).copied().unwrap_or(&MODEL_OUTCOMES)
    }

    /// Runs operator `k` (0: `colour`, 1: `size`, then the model operators) on a blob of `frame`; the
    /// outcome index. `cache` holds what earlier operators computed on the same blob.
    pub fn run(&self, k: usize, frame: &Frame, blob: &Blob, cache: &mut RoiCache) -> usize {
        if k >= OPERATORS.len() {
            let Some(appearance) = self.appearance else { return 1 };
            let probabilities = cache.models.get_or_insert_with(|| {
                // A ROI too small to describe: no evidence either way.
                appearance
                    .probabilities(&model_crop(frame, blob, self.light_gains))
                    .unwrap_or_else(|_| vec![0.5; MODEL_OPERATORS.len()])
            });
            return appearance.outcome(probabilities.get(k - OPERATORS.len()).copied().unwrap_or(0.5));
        }
        match k {
            0 => {
                let px = || blob.pixels.iter().map(|&i| frame.pixels[i]);
                let m = mean_chromaticity(px());
                let r = self.reference;
                let d = (m[0] - r.chromaticity[0]).hypot(m[1] - r.chromaticity[1]);
                let shares = r.share_distance(px());
                if d <= CLOSE[0] && shares <= CLOSE[1] {
                    0
                } else if d <= NEAR[0] && shares <= NEAR[1] {
                    1
                } else {
                    2
                }
            }
            _ => {
                let cam = self.camera;
                let touches = blob.x0 == 0 || blob.y0 == 0 || blob.x1 + 1 >= cam.width;
                let Some(depth) = floor_depth(cam, blob).filter(|_| !touches) else { return 3 };
                let f = camera::focal(cam);
                let width_m = (blob.x1 + 1 - blob.x0) as f64 * depth / f;
                let height_m = (blob.y1 + 1 - blob.y0) as f64 * depth / f;
                let t = self.target;
                let err = (width_m / (2.0 * t.radius) - 1.0).abs().max((height_m / t.height - 1.0).abs());
                if err <= 0.2 {
                    0
                } else if err <= 0.45 {
                    1
                } else {
                    2
                }
            }
        }
    }
}

/// Operator models measured on rendered views, with what the measurement saw.
#[derive(Clone, Debug)]
pub struct Calibration {
    /// The models (confusions measured, costs from [`HierarchyParams::operator_costs_s`] and
    /// [`HierarchyParams::model_operator_costs_s`]).
    pub models: OperatorModels,
    /// ROIs seen per hypothesis (`target`, `other`, `nothing`).
    pub rois: [usize; 3],
    /// Mean wall-clock time each operator took on one ROI, seconds (a diagnostic for the caller: it varies by
    /// machine, so it is not logged, because a recording must replay exactly).
    pub measured_s: Vec<f64>,
}

/// Measures the operator models: `calibration_views` renders from random free poses of `map`, each with
/// the target (`target`: as the robot saw it, its colour and surface; 3 views in 5) and up to two
/// look-alikes (three in views without the target: the target's colour within ±45 per channel, or 1 in 4
/// any colour; 3 in 4 with a random patterned surface, [`camera::random_surface`]; radius 0.08-0.35 m,
/// height 0.2-1.2 m) in the field of view, under a light jittered by ±8% per channel. Each ROI's hypothesis
/// is the renderer's label of most of its pixels; counts get one pseudo-count per cell.
pub fn calibrate(
    map: &OccupancyGrid,
    ctx: &OperatorContext<'_>,
    lut: &LookupTable,
    target: &SceneObject,
    params: &HierarchyParams,
) -> Result<Calibration> {
    let colour = target.colour;
    params.check()?;
    let cam = ctx.camera;
    let free: Vec<_> = map.free_cells().collect();
    if free.is_empty() {
        return Err(param("map", "no free cell to calibrate the operators from"));
    }
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(params.seed);
    let ops = ctx.operators();
    let mut counts: Vec<Vec<Vec<f64>>> =
        (0..ops).map(|k| vec![vec![1.0; ctx.outcomes(k).len()]; 3]).collect();
    let mut rois = [0usize; 3];
    let (mut spent, mut runs) = (vec![0.0f64; ops], 0usize);
    let mut model_runs = [0usize; 3];
    let t = ctx.target;
    for view in 0..params.calibration_views {
        let (x, y) = map.cell_center(free[rng.random_range(0..free.len())]);
        let pose = Pose2 { x, y, yaw: rng.random_range(-std::f64::consts::PI..std::f64::consts::PI) };
        let mut objects: Vec<SceneObject> = Vec::new();
        let with_target = rng.random::<f64>() < 0.6;
        let distractors = rng.random_range(0..=2usize) + usize::from(!with_target);
        for k in 0..usize::from(with_target) + distractors {
            let (colour, radius, height) = if k == 0 && with_target {
                (colour, t.radius, t.height)
            } else if rng.random::<f64>() < 0.25 {
                ([0; 3].map(|_| rng.random_range(20..=235u8)), 0.0, 0.0)
            } else {
                (colour.map(|c| (i32::from(c) + rng.random_range(-45..=45)).clamp(0, 255) as u8), 0.0, 0.0)
            };
            let (radius, height) = if radius > 0.0 {
                (radius, height)
            } else {
                (rng.random_range(0.08..0.35), rng.random_range(0.2..1.2))
            };
            // A place in view, in the open, clear of the others.
            for _ in 0..20 {
                let d = rng.random_range(0.7..5.0);
                let a = pose.yaw + rng.random_range(-0.45..0.45) * cam.fov;
                let (ox, oy) = (pose.x + d * a.cos(), pose.y + d * a.sin());
                let clear = map.world_to_cell(ox, oy).is_some_and(|c| map.is_free(c))
                    && raycast(map, pose.x, pose.y, a, d + radius + 0.1) >= d + radius
                    && objects.iter().all(|o| (o.x - ox).hypot(o.y - oy) > o.radius + radius + 0.05);
                if clear {
                    let class =
                        if k == 0 && with_target { t.class.clone() } else { format!("look-alike {k}") };
                    let texture = if k == 0 && with_target {
                        target.texture.clone()
                    } else {
                        (rng.random::<f64>() < 0.75)
                            .then(|| std::sync::Arc::new(camera::random_surface(colour, &mut rng)))
                    };
                    objects.push(SceneObject { class, colour, x: ox, y: oy, radius, height, texture });
                    break;
                }
            }
        }
        let light = [0; 3].map(|_| rng.random_range(0.92..1.08));
        let (frame, truth) = render(map, cam, pose, &objects, light, params.seed ^ ((view as u64) << 8));
        let mask: Vec<bool> = frame.pixels.iter().map(|p| lut.label(*p) == OBJECT).collect();
        // The target's label, when it found a place in view.
        let target_label = objects.iter().position(|o| o.class == t.class).map(|k| OBJECT + k as u8);
        // The largest `max_rois` blobs, as an image's analysis takes them.
        for blob in
            object_rois(&mask, cam, t, params.min_pixels, params.rois).rois.into_iter().take(params.max_rois)
        {
            let mut votes = [0usize; 3];
            for &i in &blob.pixels {
                let l = truth[i];
                votes[if Some(l) == target_label {
                    0
                } else if l >= OBJECT {
                    1
                } else {
                    2
                }] += 1;
            }
            let h = (0..3).max_by_key(|&h| (votes[h], 3 - h)).unwrap_or(2);
            rois[h] += 1;
            let mut cache = RoiCache::default();
            for (k, table) in counts.iter_mut().enumerate() {
                // The model operators are slower: enough ROIs of each hypothesis measure them.
                if k >= OPERATORS.len() && model_runs[h] >= MODEL_CALIBRATION_ROIS {
                    continue;
                }
                let start = Instant::now();
                let o = ctx.run(k, &frame, &blob, &mut cache);
                spent[k] += start.elapsed().as_secs_f64();
                table[h][o] += 1.0;
            }
            runs += 1;
            if ops > OPERATORS.len() && model_runs[h] < MODEL_CALIBRATION_ROIS {
                model_runs[h] += 1;
            }
        }
    }
    let models = OperatorModels {
        hypotheses: HYPOTHESES.map(String::from).to_vec(),
        target: 0,
        // The counts already hold one pseudo-count per cell.
        operators: (0..ops)
            .map(|k| {
                let names = ctx.outcomes(k).iter().map(|s| s.to_string()).collect();
                let cost = params
                    .operator_costs_s
                    .get(k)
                    .or_else(|| params.model_operator_costs_s.get(k - OPERATORS.len()))
                    .copied()
                    .unwrap_or(0.0);
                Operator::from_counts(ctx.name(k), cost, names, &counts[k], 0.0)
            })
            .collect::<Result<_, _>>()?,
        once_per_roi: true,
    };
    models.check()?;
    let measured_s = spent
        .iter()
        .enumerate()
        .map(|(k, s)| {
            let n = if k < OPERATORS.len() { runs } else { model_runs.iter().sum() };
            s / n.max(1) as f64
        })
        .collect();
    Ok(Calibration { models, rois, measured_s })
}

/// The LL policy and the IL policies by ROI count.
#[derive(Clone, Debug)]
pub struct Hierarchy {
    /// The LL policy.
    pub ll: RoiPolicy,
    /// IL policies for 1..=max_rois ROIs, solved when first needed.
    il: Vec<Option<ImagePolicy>>,
    params: HierarchyParams,
    /// The calibration the LL was solved on.
    pub calibration: Calibration,
}

/// What the LL did on one ROI.
#[derive(Clone, Debug, PartialEq)]
pub struct RoiReport {
    /// The ROI (index into the image's blobs).
    pub roi: usize,
    /// Operators run and their outcome names.
    pub ran: Vec<(&'static str, &'static str)>,
    /// The LL's declaration (a hypothesis name).
    pub declared: &'static str,
}

/// What the IL did on one image.
#[derive(Clone, Debug, PartialEq)]
pub struct ImageReport {
    /// The ROIs analysed, in order.
    pub analysed: Vec<RoiReport>,
    /// The ROI declared to hold the target and the IL's probability of it; `None`: absent.
    pub declared: Option<(usize, f64)>,
}

impl Hierarchy {
    /// Solves the LL policy on calibrated operator models.
    pub fn new(calibration: Calibration, params: HierarchyParams) -> Result<Self> {
        params.check()?;
        let prior = params.prior.unwrap_or_else(|| {
            let n = calibration.rois.iter().sum::<usize>() as f64 + 3.0;
            calibration.rois.map(|c| (c as f64 + 1.0) / n)
        });
        let ll = RoiPolicy::solve(&calibration.models, &params.rewards, &prior, params.precision)?;
        Ok(Self { ll, il: vec![None; params.max_rois], params, calibration })
    }

    /// The LL policy's `(true positive, false positive)` rates for the target.
    pub fn rates(&self) -> (f64, f64) {
        self.ll.detection_rates()
    }

    /// Solves the IL policy for `rois` ROIs if not done yet; returns its slot in `il`.
    fn solve_image_policy(&mut self, rois: usize) -> Result<usize> {
        let slot = rois.clamp(1, self.params.max_rois) - 1;
        if self.il[slot].is_none() {
            // The LL runs on fixed pixels: a ROI analysed again would say the same, so each is analysed
            // once and the IL's states remember which were.
            let pomdp = ImagePomdp::build_once_per_roi(
                slot + 1,
                &self.ll,
                &self.params.rewards,
                self.params.p_present,
            )?;
            let policy =
                ImagePolicy::solve(pomdp, self.params.precision, std::time::Duration::from_secs(30))?;
            self.il[slot] = Some(policy);
        }
        Ok(slot)
    }

    /// Runs the IL policy over the blobs of `frame` (the largest `max_rois`), each analysis the LL policy.
    pub fn analyse(
        &mut self,
        ctx: &OperatorContext<'_>,
        frame: &Frame,
        blobs: &[Blob],
    ) -> Result<ImageReport> {
        let n = blobs.len().min(self.params.max_rois);
        if n == 0 {
            return Ok(ImageReport { analysed: Vec::new(), declared: None });
        }
        let slot = self.solve_image_policy(n)?;
        let (ll, Some(il)) = (&self.ll, &self.il[slot]) else {
            return Err(param("rois", "no image policy"));
        };
        let mut belief = il.initial_belief();
        let mut analysed: Vec<RoiReport> = Vec::new();
        let most_probable = |b: &[f64]| -> Option<usize> {
            let best = (0..b.len()).max_by(|&i, &j| b[i].total_cmp(&b[j])).unwrap_or(n);
            (best < n).then_some(best)
        };
        let declared = loop {
            let done: u32 = analysed.iter().map(|r| 1u32 << r.roi).sum();
            let choice = match il.decide_after(&belief, done)? {
                ImageAction::Analyse(i) if i < n && analysed.iter().all(|r| r.roi != i) => Some(i),
                ImageAction::Analyse(_) => None,
                ImageAction::Declare(d) => break d,
            };
            let Some(roi) = choice else { break most_probable(&belief) };
            let report = run_ll(ll, ctx, frame, &blobs[roi], roi)?;
            il.update(&mut belief, roi, report.declared == HYPOTHESES[0])?;
            analysed.push(report);
        };
        Ok(ImageReport { analysed, declared: declared.filter(|&i| i < n).map(|i| (i, belief[i])) })
    }
}

/// The LL policy on one ROI: operators until it declares (each operator once).
fn run_ll(
    ll: &RoiPolicy,
    ctx: &OperatorContext<'_>,
    frame: &Frame,
    blob: &Blob,
    roi: usize,
) -> Result<RoiReport> {
    let mut belief = ll.prior().to_vec();
    let mut ran: Vec<(&'static str, &'static str)> = Vec::new();
    let mut used = 0u32;
    let mut cache = RoiCache::default();
    let declared = loop {
        match ll.decide_after(&belief, used)? {
            Err(k) if k < ctx.operators() && used & (1 << k) == 0 => {
                used |= 1 << k;
                let o = ctx.run(k, frame, blob, &mut cache);
                ll.update(&mut belief, k, o)?;
                ran.push((ctx.name(k), ctx.outcomes(k).get(o).copied().unwrap_or("?")));
            }
            Err(_) => break (0..belief.len()).max_by(|&i, &j| belief[i].total_cmp(&belief[j])).unwrap_or(2),
            Ok(d) => break d,
        }
    };
    Ok(RoiReport { roi, ran, declared: HYPOTHESES[declared.min(2)] })
}
