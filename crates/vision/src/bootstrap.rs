//! Bootstrap learning from motion: a region that moves against a still background is a new object; its
//! colour is learned from its own pixels, and it is recognised later when it stands still.
//!
//! [`learn_from_motion`] follows corners through a window of frames ([`track_window`]), groups the tracks
//! that move together ([`moving_clusters`]), and takes as each object's pixels, in the last frame and within
//! its cluster's region (grown by a margin, and grown again while the area found reaches the region's
//! border), the largest connected area that differs from the background behind it: each pixel's median
//! over the frames in which, moving back along its velocity, the object did not cover it, or over the whole
//! window where it always did (then the object must cover the pixel for less than half of it). One
//! Gaussian per object and a mixture for the background (fitted on the median image) make a
//! [`LabelModels`]; [`recognise`] labels a later frame with them and returns each object's largest area.
//!
//! ```
//! use hri_vision::bootstrap::{BootstrapParams, learn_from_motion, recognise};
//! use hri_vision::Frame;
//!
//! // A red square sliding right over a grey, lightly textured background, then standing elsewhere.
//! let frame = |x0: usize, y0: usize| {
//!     let mut f = Frame { width: 64, height: 48, pixels: vec![[0; 3]; 64 * 48] };
//!     for (i, p) in f.pixels.iter_mut().enumerate() {
//!         let v = 120 + ((i * 7919) % 13) as u8;
//!         *p = [v, v, v];
//!     }
//!     for y in y0..y0 + 10 {
//!         for x in x0..x0 + 10 {
//!             f.pixels[y * 64 + x] = [200, 40, 40];
//!         }
//!     }
//!     f
//! };
//! let frames: Vec<Frame> = (0..8).map(|k| frame(5 + 3 * k, 10)).collect();
//! let learned = learn_from_motion(&frames, &BootstrapParams::default())?;
//! assert_eq!(learned.objects.len(), 1);
//! let seen = recognise(&learned, &frame(40, 30), 20);
//! assert_eq!((seen[0].blob.x0, seen[0].blob.y0), (40, 30));
//! # Ok::<(), hri_vision::Error>(())
//! ```

use serde::{Deserialize, Serialize};

use crate::colour::ColourSpace;
use crate::data::Frame;
use crate::error::{Result, param};
use crate::gmm::GmmParams;
use crate::grey::Grey;
use crate::model::{ColourModel, LabelModels, LookupTable};
use crate::motion::{ClusterParams, CornerParams, LkParams, moving_clusters, track_window};
use crate::segment::{Blob, blobs};

/// The label of the background in [`LearnedObjects::models`]; object `k` is `FIRST_OBJECT + k`.
pub const BACKGROUND: u8 = 0;
/// The label of the first learned object.
pub const FIRST_OBJECT: u8 = 1;

/// Parameters of [`learn_from_motion`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BootstrapParams {
    /// Corners to track.
    pub corners: CornerParams,
    /// The tracker.
    pub lk: LkParams,
    /// Which tracks make a moving object.
    pub clusters: ClusterParams,
    /// Pixels added around a cluster's region (its tracks sit on the object's corners and edges).
    pub margin: usize,
    /// A pixel is not background when its channels differ from the median by this much in total.
    pub change: u32,
    /// An object needs this many pixels.
    pub min_pixels: usize,
    /// The colour space of the models.
    pub space: ColourSpace,
    /// Gaussians of the background mixture.
    pub background_components: usize,
    /// Bits per channel of the labelling look-up table.
    pub lut_bits: u32,
}

impl Default for BootstrapParams {
    fn default() -> Self {
        BootstrapParams {
            corners: CornerParams { max_corners: 200, quality: 0.01, min_distance: 3.0 },
            // Windows for the simulated camera's 320x240 images.
            lk: LkParams { window: 9, max_level: 2, ..LkParams::default() },
            clusters: ClusterParams {
                min_speed: 0.5,
                max_gap: 120.0,
                max_velocity_difference: 1.0,
                min_tracks: 2,
            },
            margin: 16,
            change: 40,
            min_pixels: 20,
            space: ColourSpace::Chromaticity,
            background_components: 3,
            lut_bits: 6,
        }
    }
}

impl BootstrapParams {
    /// Checks the fields; the error names the bad one.
    pub fn check(&self) -> Result<()> {
        self.lk.check()?;
        if self.min_pixels < crate::model::MIN_PIXELS {
            return Err(param(
                "min_pixels",
                format!("{}: a colour model needs at least {}", self.min_pixels, crate::model::MIN_PIXELS),
            ));
        }
        if !(1..=8).contains(&self.background_components) {
            return Err(param(
                "background_components",
                format!("{}: use 1 to 8", self.background_components),
            ));
        }
        if !(3..=8).contains(&self.lut_bits) {
            return Err(param("lut_bits", format!("{}: use 3 to 8", self.lut_bits)));
        }
        Ok(())
    }
}

/// One object learned from motion.
#[derive(Clone, Debug, PartialEq)]
pub struct NewObject {
    /// Its label in the models.
    pub label: u8,
    /// Its pixels in the last frame of the window.
    pub blob: Blob,
    /// Its mean image velocity, pixels per frame.
    pub velocity: [f32; 2],
    /// Tracks that moved with it.
    pub tracks: usize,
}

/// What [`learn_from_motion`] learned.
#[derive(Clone, Debug)]
pub struct LearnedObjects {
    /// The objects.
    pub objects: Vec<NewObject>,
    /// Background and object colour models.
    pub models: LabelModels,
    /// Their look-up table.
    pub lut: LookupTable,
    /// Diagnostics: tracks followed through the window, and how many of them moved.
    pub tracks: usize,
    /// Tracks that moved faster than the clusters' minimum speed.
    pub moving_tracks: usize,
}

/// The per-pixel, per-channel median of frames of one size.
fn median_image(frames: &[&Frame]) -> Frame {
    let (w, h) = (frames[0].width, frames[0].height);
    let mut out = Frame { width: w, height: h, pixels: vec![[0; 3]; w * h] };
    let mut column = Vec::with_capacity(frames.len());
    for i in 0..w * h {
        for c in 0..3 {
            column.clear();
            column.extend(frames.iter().map(|f| f.pixels[i][c]));
            column.sort_unstable();
            out.pixels[i][c] = column[column.len() / 2];
        }
    }
    out
}

/// Learns the objects that move through `frames` (at least 3, one size); none when nothing moves.
pub fn learn_from_motion(frames: &[Frame], params: &BootstrapParams) -> Result<LearnedObjects> {
    params.check()?;
    if frames.len() < 3 {
        return Err(param("frames", format!("{} frames; need at least 3 to tell motion", frames.len())));
    }
    let (w, h) = (frames[0].width, frames[0].height);
    if let Some(f) = frames.iter().find(|f| (f.width, f.height) != (w, h) || f.pixels.len() != w * h) {
        return Err(param("frames", format!("a {}x{} frame among {w}x{h} ones", f.width, f.height)));
    }
    let tracks = track_window(frames.iter().map(|f| Ok(Grey::from_frame(f))), &params.corners, &params.lk)?;
    let window = frames.len() - 1;
    let clusters = moving_clusters(&tracks.start, &tracks.end, window, &params.clusters);
    let moving_tracks = tracks.moving(params.clusters.min_speed);
    let background = median_image(&frames.iter().collect::<Vec<_>>());
    let last = &frames[window];
    let differs = |p: &[u8; 3], b: &[u8; 3]| {
        (0..3).map(|c| u32::from(p[c].abs_diff(b[c]))).sum::<u32>() >= params.change
    };
    let mut objects: Vec<NewObject> = Vec::new();
    let mut taken = vec![false; w * h];
    // The object where it ends, within `region` (`[x0, y0, x1, y1]`, inclusive): the largest connected area
    // of the last frame that differs from what is behind it there. Behind a pixel: its median over the
    // earlier frames in which the object, moving back along its velocity from `bbox` (where it is believed
    // to end, inclusive), did not cover it; the window's median where every frame did.
    let area = |region: [usize; 4], bbox: [f32; 4], velocity: [f32; 2], taken: &[bool]| {
        let [x0, y0, x1, y1] = region;
        let mut column: Vec<u8> = Vec::with_capacity(window);
        let mut clear: Vec<usize> = Vec::with_capacity(window);
        let mut mask = vec![false; w * h];
        for y in y0..=y1 {
            for x in x0..=x1 {
                let i = y * w + x;
                if taken[i] {
                    continue;
                }
                let (fx, fy) = (x as f32, y as f32);
                clear.clear();
                clear.extend((0..window).filter(|&k| {
                    let back = (window - k) as f32;
                    let (dx, dy) = (velocity[0] * back, velocity[1] * back);
                    // A pixel of slack around the object's box.
                    !(fx >= bbox[0] - dx - 1.0
                        && fx <= bbox[2] - dx + 1.0
                        && fy >= bbox[1] - dy - 1.0
                        && fy <= bbox[3] - dy + 1.0)
                }));
                let behind = if clear.is_empty() {
                    background.pixels[i]
                } else {
                    [0, 1, 2].map(|c| {
                        column.clear();
                        column.extend(clear.iter().map(|&k| frames[k].pixels[i][c]));
                        column.sort_unstable();
                        column[column.len() / 2]
                    })
                };
                mask[i] = differs(&last.pixels[i], &behind);
            }
        }
        blobs(&mask, w, h, params.min_pixels).into_iter().next()
    };
    let m = params.margin;
    let grow = |b: &Blob| {
        [b.x0.saturating_sub(m), b.y0.saturating_sub(m), (b.x1 + m).min(w - 1), (b.y1 + m).min(h - 1)]
    };
    for cluster in &clusters {
        let mut region = [
            (cluster.region[0] - m as f32).max(0.0) as usize,
            (cluster.region[1] - m as f32).max(0.0) as usize,
            ((cluster.region[2] + m as f32) as usize).min(w - 1),
            ((cluster.region[3] + m as f32) as usize).min(h - 1),
        ];
        // The tracks sit on some of the object's corners and edges only: the region grows (by the margin
        // around the area found) while the area reaches its border, at most a few times.
        // First the object is believed to fill the region (the tracks' spread and the margin: what is
        // behind it then comes from the frames where it was far enough away); then it is the area found.
        let mut bbox = region.map(|v| v as f32);
        let mut found: Option<Blob> = None;
        for _ in 0..6 {
            let Some(blob) = area(region, bbox, cluster.velocity, &taken) else { break };
            if found.as_ref().is_some_and(|f| f.pixels.len() >= blob.pixels.len()) {
                break;
            }
            let g = grow(&blob);
            let wider = [g[0].min(region[0]), g[1].min(region[1]), g[2].max(region[2]), g[3].max(region[3])];
            let touches = (blob.x0 == region[0] && region[0] > 0)
                || (blob.y0 == region[1] && region[1] > 0)
                || (blob.x1 == region[2] && region[2] < w - 1)
                || (blob.y1 == region[3] && region[3] < h - 1);
            bbox = [blob.x0, blob.y0, blob.x1, blob.y1].map(|v| v as f32);
            found = Some(blob);
            if !touches || wider == region {
                break;
            }
            region = wider;
        }
        let Some(blob) = found else { continue };
        blob.pixels.iter().for_each(|&i| taken[i] = true);
        let label = FIRST_OBJECT + objects.len() as u8;
        objects.push(NewObject { label, blob, velocity: cluster.velocity, tracks: cluster.tracks.len() });
        if objects.len() >= usize::from(u8::MAX - FIRST_OBJECT) {
            break;
        }
    }
    // The background's mixture from the median image (every other pixel in both directions is plenty).
    let bg: Vec<[f64; 3]> = (0..w * h)
        .filter(|i| (i % w) % 2 == 0 && (i / w) % 2 == 0)
        .map(|i| params.space.convert(background.pixels[i]))
        .collect();
    let gmm = |pts: &[[f64; 3]], k: usize, seed: u64| {
        crate::gmm::Gmm::fit(pts, &GmmParams { k, seed, ..GmmParams::default() }).map(ColourModel::Gmm)
    };
    let mut labels = vec![BACKGROUND];
    let mut models = vec![gmm(&bg, params.background_components, 1)?];
    for o in &objects {
        let pts: Vec<[f64; 3]> =
            o.blob.pixels.iter().map(|&i| params.space.convert(last.pixels[i])).collect();
        labels.push(o.label);
        models.push(gmm(&pts, 1, u64::from(o.label))?);
    }
    let models = LabelModels { space: params.space, labels, models, choices: Vec::new() };
    let lut = LookupTable::build(&models, params.lut_bits)?;
    Ok(LearnedObjects { objects, models, lut, tracks: tracks.start.len(), moving_tracks })
}

/// A learned object seen in a frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Sighting {
    /// Its label.
    pub label: u8,
    /// Its largest area of pixels.
    pub blob: Blob,
}

/// Each learned object's largest area in `frame` (at least `min_pixels` pixels), by label.
pub fn recognise(learned: &LearnedObjects, frame: &Frame, min_pixels: usize) -> Vec<Sighting> {
    let labels: Vec<u8> = frame.pixels.iter().map(|p| learned.lut.label(*p)).collect();
    learned
        .objects
        .iter()
        .filter_map(|o| {
            let mask: Vec<bool> = labels.iter().map(|&l| l == o.label).collect();
            blobs(&mask, frame.width, frame.height, min_pixels.max(1))
                .into_iter()
                .next()
                .map(|blob| Sighting { label: o.label, blob })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grey(w: usize, h: usize) -> Frame {
        Frame { width: w, height: h, pixels: vec![[128; 3]; w * h] }
    }

    #[test]
    fn the_region_grows_past_the_tracks_to_the_whole_object() {
        // A 40x12 object sliding right over a textured grey background: its right half bright red (its
        // corners are what LK tracks), its left half a colour of the background's brightness (no corners in
        // grey, but a different colour). The tracks' region covers the right half only; grown, the whole.
        let (w, h) = (96, 48);
        let frame = |x0: usize| {
            let mut f = Frame { width: w, height: h, pixels: vec![[0; 3]; w * h] };
            for (i, p) in f.pixels.iter_mut().enumerate() {
                let v = 117 + ((i * 7919) % 7) as u8;
                *p = [v, v, v];
            }
            for y in 18..30 {
                for x in x0..x0 + 40 {
                    f.pixels[y * w + x] = if x < x0 + 20 { [160, 100, 124] } else { [200, 40, 40] };
                }
            }
            f
        };
        let frames: Vec<Frame> = (0..10).map(|k| frame(4 + 5 * k)).collect();
        let learned = learn_from_motion(&frames, &BootstrapParams::default()).unwrap();
        assert_eq!(learned.objects.len(), 1, "{:?}", learned.objects);
        let b = &learned.objects[0].blob;
        assert_eq!((b.x0, b.x1, b.y0, b.y1), (49, 88, 18, 29), "the whole object where it ends");
        assert_eq!(b.pixels.len(), 40 * 12);
    }

    #[test]
    fn bad_input_is_named_and_a_still_scene_teaches_nothing() {
        let p = BootstrapParams::default();
        let e = learn_from_motion(&[grey(8, 8), grey(8, 8)], &p).unwrap_err().to_string();
        assert!(e.contains("frames") && e.contains("at least 3"), "{e}");
        let e = learn_from_motion(&[grey(8, 8), grey(8, 8), grey(9, 8)], &p).unwrap_err().to_string();
        assert!(e.contains("9x8"), "{e}");
        let e = BootstrapParams { min_pixels: 2, ..p.clone() }.check().unwrap_err().to_string();
        assert!(e.contains("min_pixels"), "{e}");
        let e = BootstrapParams { background_components: 0, ..p.clone() }.check().unwrap_err().to_string();
        assert!(e.contains("background_components"), "{e}");
        let still: Vec<Frame> = (0..4).map(|_| grey(32, 24)).collect();
        let learned = learn_from_motion(&still, &p).unwrap();
        assert!(learned.objects.is_empty() && recognise(&learned, &still[0], 20).is_empty());
    }
}
