//! Something new in an image: the regions that none of the robot's colour models explains
//! ([`unexplained`]), which `vs_vision` watches for a moment to see whether they move ([`WatchParams`]).
//!
//! A pixel is explained by a label when its log-density under that label's colour model is at least the
//! label's floor: the [`WatchParams::quantile`] of the log-densities of the label's own samples, less
//! [`WatchParams::margin`] ([`floors`]). Every [`WatchParams::step`]-th pixel of every
//! [`WatchParams::step`]-th row is tested (a sixteenth of the pixels at the default 4), and the unexplained
//! ones are grouped into 4-connected regions on that grid. [`learn_from_clip`] learns what moved through
//! the clip the node then takes.

use hri_sim::camera::Camera;
use hri_vision::bootstrap::{BootstrapParams, learn_from_motion};
use hri_vision::{ColourSpace, Frame, LabelModels};
use serde::{Deserialize, Serialize};

use super::roi_analysis::{Blob, blobs};
use super::teach::{ThingSize, size_from_geometry};
use crate::{Result, param};

/// When and how `vs_vision` watches something new.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WatchParams {
    /// Watch at all.
    pub enabled: bool,
    /// The grid of pixels tested: every `step`-th pixel of every `step`-th row.
    pub step: usize,
    /// A label's floor is this quantile of its own samples' log-densities...
    pub quantile: f64,
    /// ... less this many nats.
    pub margin: f64,
    /// A region needs this many pixels (tested pixels times `step`²) to be watched...
    pub min_pixels: usize,
    /// ... and to be the size of a thing standing on the floor in view (by the image geometry of its box:
    /// [`size_from_geometry`]) at most this tall...
    pub max_height_m: f64,
    /// ... and this wide (radius): a wall or a whole image the models fail on is not a thing to watch.
    pub max_radius_m: f64,
    /// Images in the clip taken of it (at least 3: motion is tracked through them).
    pub frames: u32,
    /// Seconds between them.
    pub interval_s: f64,
    /// Watches in a run at most.
    pub max_watches: usize,
    /// Two regions whose mean chromaticities (r, g), seen in the light the target was shown in, are this
    /// close are the same thing: a thing watched before is not watched again.
    pub same_colour: f64,
    /// How the clip's motion is found and learned (corners tracked with LK, clustered by velocity, the
    /// moving region grown: the teaching's method).
    #[serde(default = "watch_bootstrap")]
    pub bootstrap: BootstrapParams,
}

impl Default for WatchParams {
    fn default() -> Self {
        WatchParams {
            enabled: true,
            step: 4,
            quantile: 0.01,
            margin: 3.0,
            min_pixels: 400,
            max_height_m: 2.0,
            max_radius_m: 1.0,
            frames: 6,
            interval_s: 0.2,
            max_watches: 6,
            same_colour: 0.04,
            bootstrap: watch_bootstrap(),
        }
    }
}

/// The teaching's bootstrap with one pyramid level more: a thing that walks past close by moves tens of
/// pixels between a clip's images.
fn watch_bootstrap() -> BootstrapParams {
    let mut b = BootstrapParams::default();
    b.lk.max_level += 1;
    b
}

impl WatchParams {
    /// Checks the fields; the error names the bad one (`vision.watch.*`).
    pub fn check(&self) -> Result<()> {
        if !(1..=16).contains(&self.step) {
            return Err(param("vision.watch.step", format!("{}: use 1 to 16", self.step)));
        }
        if !(self.quantile > 0.0 && self.quantile < 0.5) {
            return Err(param("vision.watch.quantile", format!("{} must be in (0, 0.5)", self.quantile)));
        }
        for (name, v) in [
            ("vision.watch.max_height_m", self.max_height_m),
            ("vision.watch.max_radius_m", self.max_radius_m),
        ] {
            if !(v > 0.0 && v.is_finite()) {
                return Err(param(name, format!("{v}: the largest thing watched must have a size above 0")));
            }
        }
        if self.min_pixels == 0 {
            return Err(param(
                "vision.watch.min_pixels",
                "0: a region must have at least 1 pixel (400 by default)",
            ));
        }
        if !(self.margin >= 0.0 && self.margin.is_finite()) {
            return Err(param("vision.watch.margin", format!("{} must be 0 or more", self.margin)));
        }
        if !(3..=32).contains(&self.frames) {
            return Err(param(
                "vision.watch.frames",
                format!("{}: use 3 to 32 (motion is tracked through at least 3 images)", self.frames),
            ));
        }
        if !(self.interval_s > 0.0 && self.interval_s <= 2.0) {
            return Err(param("vision.watch.interval_s", format!("{} must be in (0, 2]", self.interval_s)));
        }
        if !(self.same_colour > 0.0 && self.same_colour < 1.0) {
            return Err(param("vision.watch.same_colour", format!("{} must be in (0, 1)", self.same_colour)));
        }
        self.bootstrap.check().map_err(|e| param("vision.watch.bootstrap", e.to_string()))
    }
}

/// Per model of `models` (in its order), the floor of log-density that explains a pixel: the `quantile`
/// of the log-densities of its label's `samples`, less `margin`. A label without samples explains
/// nothing (its floor is infinite).
pub fn floors(models: &LabelModels, samples: &[(u8, Vec<[u8; 3]>)], quantile: f64, margin: f64) -> Vec<f64> {
    models
        .labels
        .iter()
        .zip(&models.models)
        .map(|(label, model)| {
            let Some((_, px)) = samples.iter().find(|s| s.0 == *label) else { return f64::INFINITY };
            // At most 2000 of them, evenly spaced: the quantile does not need more.
            let every = px.len().div_ceil(2000).max(1);
            let mut lp: Vec<f64> =
                px.iter().step_by(every).map(|p| model.log_pdf(&models.space.convert(*p))).collect();
            if lp.is_empty() {
                return f64::INFINITY;
            }
            lp.sort_by(f64::total_cmp);
            let k = ((lp.len() as f64 * quantile) as usize).min(lp.len() - 1);
            lp[k] - margin
        })
        .collect()
}

impl WatchParams {
    /// The size of the thing `region` would be, when it is one worth watching: standing on the floor in
    /// view of `camera`, at most [`WatchParams::max_height_m`] tall and [`WatchParams::max_radius_m`] in
    /// radius.
    pub fn thing_size(&self, region: &NovelRegion, camera: &Camera) -> Option<ThingSize> {
        region.size(camera).filter(|s| s.radius_m <= self.max_radius_m && s.height_m <= self.max_height_m)
    }
}

impl NovelRegion {
    /// The size of the thing it would be, standing on the floor in view of `camera` ([`size_from_geometry`]
    /// of its box); `None` when its base is not on the floor in view.
    pub fn size(&self, camera: &Camera) -> Option<ThingSize> {
        size_from_geometry(camera, (self.x0, self.x1), (self.y0, self.y1))
    }
}

/// A region of an image that no colour model explains.
#[derive(Clone, Debug, PartialEq)]
pub struct NovelRegion {
    /// Its bounding box in the image's pixels (inclusive).
    pub x0: usize,
    /// Right column.
    pub x1: usize,
    /// Top row.
    pub y0: usize,
    /// Bottom row.
    pub y1: usize,
    /// Its area in image pixels (tested pixels times `step`²).
    pub pixels: usize,
    /// The image pixels tested in it (row-major indices).
    pub tested: Vec<usize>,
}

/// Whether some model of `models` explains `pixel`: its log-density there reaches that model's floor.
pub fn explained(models: &LabelModels, floors: &[f64], pixel: [u8; 3]) -> bool {
    let x = models.space.convert(pixel);
    models.models.iter().zip(floors).any(|(m, f)| m.log_pdf(&x) >= *f)
}

/// The regions of `frame` that none of `models` explains (see the [module](self)), largest first, each of
/// at least `min_pixels` image pixels.
pub fn unexplained(
    models: &LabelModels,
    floors: &[f64],
    frame: &Frame,
    step: usize,
    min_pixels: usize,
) -> Vec<NovelRegion> {
    let step = step.max(1);
    let (w, h) = (frame.width, frame.height);
    let (gw, gh) = (w / step, h / step);
    if gw == 0 || gh == 0 || floors.len() != models.models.len() {
        return Vec::new();
    }
    let at = |gx: usize, gy: usize| (gy * step + step / 2).min(h - 1) * w + (gx * step + step / 2).min(w - 1);
    let mask: Vec<bool> =
        (0..gw * gh).map(|g| !explained(models, floors, frame.pixels[at(g % gw, g / gw)])).collect();
    let min_cells = min_pixels.div_ceil(step * step).max(1);
    let mut regions: Vec<NovelRegion> = blobs(&mask, gw, gh, min_cells)
        .into_iter()
        .map(|b| NovelRegion {
            x0: b.x0 * step,
            x1: ((b.x1 + 1) * step).min(w) - 1,
            y0: b.y0 * step,
            y1: ((b.y1 + 1) * step).min(h) - 1,
            pixels: b.pixels.len() * step * step,
            tested: b.pixels.iter().map(|&g| at(g % gw, g / gw)).collect(),
        })
        .collect();
    regions.sort_by_key(|r| std::cmp::Reverse(r.pixels));
    regions
}

/// A thing learned from a clip by its motion ([`learn_from_clip`]).
#[derive(Clone, Debug, PartialEq)]
pub struct MovingThing {
    /// Its pixels in the clip's last image.
    pub blob: Blob,
    /// Its image velocity, pixels per image.
    pub velocity: [f32; 2],
    /// Distance from the camera to its front, metres (the image geometry: where it meets the floor).
    pub distance_m: f64,
    /// Radius, metres.
    pub radius_m: f64,
    /// Height, metres.
    pub height_m: f64,
}

/// What [`learn_from_clip`] saw in a clip.
#[derive(Clone, Debug, PartialEq)]
pub struct ClipLearning {
    /// The thing that moved, if one did.
    pub thing: Option<MovingThing>,
    /// Corners tracked through the clip...
    pub tracks: usize,
    /// ... and how many of them moved.
    pub moving_tracks: usize,
}

/// Learns what moved through `frames` (a clip of one direction, `camera`'s images) as the teaching does
/// ([`learn_from_motion`]: corners tracked with LK, clustered by velocity, the moving region grown against
/// what is behind it): the largest moving region of at least `min_pixels` that stands on the floor in
/// view, its size and distance from the image geometry. A thing that moves less than its own width
/// through the clip leaves its inside covered in every image, so only its edges differ from what is behind
/// it; its mask is filled row by row between its outermost pixels (the things the robot meets stand
/// upright).
pub fn learn_from_clip(
    frames: &[Frame],
    camera: &Camera,
    params: &BootstrapParams,
    min_pixels: usize,
) -> Result<ClipLearning> {
    let learned = learn_from_motion(frames, params)?;
    let thing = learned
        .objects
        .iter()
        .filter(|o| o.blob.pixels.len() >= min_pixels)
        .filter_map(|o| {
            let b = &o.blob;
            let ThingSize { distance_m, radius_m, height_m } =
                size_from_geometry(camera, (b.x0, b.x1), (b.y0, b.y1))?;
            Some(MovingThing {
                blob: fill_rows(b, camera.width),
                velocity: o.velocity,
                distance_m,
                radius_m,
                height_m,
            })
        })
        .max_by_key(|t| t.blob.pixels.len());
    Ok(ClipLearning { thing, tracks: learned.tracks, moving_tracks: learned.moving_tracks })
}

/// `blob` with every row filled between its leftmost and rightmost pixel (images `width` wide).
fn fill_rows(blob: &Blob, width: usize) -> Blob {
    let w = width.max(1);
    let mut spans: std::collections::BTreeMap<usize, (usize, usize)> = std::collections::BTreeMap::new();
    for &i in &blob.pixels {
        let (x, y) = (i % w, i / w);
        let s = spans.entry(y).or_insert((x, x));
        *s = (s.0.min(x), s.1.max(x));
    }
    let pixels = spans.iter().flat_map(|(&y, &(x0, x1))| (x0..=x1).map(move |x| y * w + x)).collect();
    Blob { pixels, ..blob.clone() }
}

/// The mean chromaticity (r, g) of `pixels`, each divided by `gains` first (seen in the light the gains
/// lead from).
pub fn signature(pixels: impl Iterator<Item = [u8; 3]>, gains: [f64; 3]) -> [f64; 2] {
    let (mut sum, mut n) = ([0.0; 2], 0usize);
    for p in pixels {
        let q = [0, 1, 2].map(|c| f64::from(p[c]) / gains[c].max(1e-6));
        let x = ColourSpace::Chromaticity.convert([0, 1, 2].map(|c| q[c].round().clamp(0.0, 255.0) as u8));
        sum[0] += x[0];
        sum[1] += x[1];
        n += 1;
    }
    let n = n.max(1) as f64;
    [sum[0] / n, sum[1] / n]
}

#[cfg(test)]
mod tests {
    use super::*;
    use hri_vision::{ModelKind, Selection};

    fn noisy(colour: [u8; 3], n: usize) -> Vec<[u8; 3]> {
        (0..n).map(|i| colour.map(|c| c.saturating_add((i % 7) as u8 * 3).saturating_sub(9))).collect()
    }

    #[test]
    fn a_patch_of_a_colour_no_model_knows_is_the_one_region_found() {
        let samples = vec![(1u8, noisy([120, 120, 120], 500)), (2u8, noisy([40, 60, 190], 500))];
        let models =
            LabelModels::fit(ColourSpace::Chromaticity, &samples, &Selection::Fixed(ModelKind::Gmm { k: 1 }))
                .unwrap();
        let f = floors(&models, &samples, 0.01, 3.0);
        assert!(f.iter().all(|x| x.is_finite()));
        // A grey image with a blue patch (known) and a purple patch (unknown).
        let (w, h) = (64, 48);
        let mut frame = Frame { width: w, height: h, pixels: noisy([120, 120, 120], w * h) };
        for y in 8..24 {
            for x in 4..20 {
                frame.pixels[y * w + x] = [40, 60, 190];
            }
            for x in 36..56 {
                frame.pixels[y * w + x] = [135, 45, 150];
            }
        }
        let found = unexplained(&models, &f, &frame, 4, 64);
        assert_eq!(found.len(), 1, "{found:?}");
        let r = &found[0];
        assert!(r.x0 >= 32 && r.x1 <= 59 && r.y0 >= 4 && r.y1 <= 27, "{r:?}");
        assert!(r.pixels >= 200, "{r:?}");
        let sig = signature(r.tested.iter().map(|&i| frame.pixels[i]), [1.0; 3]);
        let purple = signature(std::iter::once([135, 45, 150]), [1.0; 3]);
        assert!((sig[0] - purple[0]).abs() < 1e-9 && (sig[1] - purple[1]).abs() < 1e-9);
        // Too small a region is not one.
        assert!(unexplained(&models, &f, &frame, 4, 2000).is_empty());
    }

    #[test]
    fn a_mask_is_filled_between_its_outermost_pixels_in_each_row() {
        // Two rows of a 10-wide image: the edges of an outline only.
        let blob = Blob { pixels: vec![12, 17, 22, 23, 27], x0: 2, x1: 7, y0: 1, y1: 2 };
        let filled = fill_rows(&blob, 10);
        assert_eq!(filled.pixels, (12..=17).chain(22..=27).collect::<Vec<_>>());
        assert_eq!((filled.x0, filled.x1, filled.y0, filled.y1), (2, 7, 1, 2));
    }

    #[test]
    fn bad_watch_parameters_are_named() {
        let bad = WatchParams { frames: 2, ..WatchParams::default() };
        assert!(bad.check().unwrap_err().to_string().contains("vision.watch.frames"));
        let bad = WatchParams { max_radius_m: -1.0, ..WatchParams::default() };
        assert!(bad.check().unwrap_err().to_string().contains("vision.watch.max_radius_m"));
        let bad = WatchParams { min_pixels: 0, ..WatchParams::default() };
        assert!(bad.check().unwrap_err().to_string().contains("vision.watch.min_pixels"));
        let bad = WatchParams { interval_s: 0.0, ..WatchParams::default() };
        assert!(bad.check().unwrap_err().to_string().contains("vision.watch.interval_s"));
        WatchParams::default().check().unwrap();
    }
}
