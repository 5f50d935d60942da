//! Protocol T3 of VISION.md ([`T3::run`]): tracking parity with OpenCV's pyramidal Lucas-Kanade on the same
//! points and pixels, corner agreement with `goodFeaturesToTrack`, speed side by side, and moving clusters on
//! the vtest frames.
//!
//! OpenCV's side comes from `scripts/vision-reference` (a JSON file and the grey images OpenCV decoded), so
//! that both trackers see identical pixels.

use std::path::{Path, PathBuf};
use std::time::Instant;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::grey::Grey;
use crate::motion::{
    ClusterParams, CornerParams, LkParams, Pyramid, good_features, moving_clusters, track_pyramids,
    track_window,
};
use crate::orb::{
    Descriptor, Homography, Keypoint, Match, Orb, OrbParams, descriptor_from_hex, match_descriptors,
    match_is_right, position_agreement, repeatability,
};
use hri_report::{ExperimentOutput, Row};

/// OpenCV's outputs for one image pair.
#[derive(Clone, Debug, Deserialize)]
pub struct ReferencePair {
    /// The first grey image (file in the reference folder).
    pub a: String,
    /// The second.
    pub b: String,
    /// `goodFeaturesToTrack(a, 300, 0.01, 5)`.
    pub corners: Vec<[f32; 2]>,
    /// `calcOpticalFlowPyrLK` of those corners into `b` (window 21, 3 levels).
    pub next: Vec<[f32; 2]>,
    /// Its status per point.
    pub status: Vec<u8>,
    /// Best-of-7 seconds of `goodFeaturesToTrack`, one thread.
    pub seconds_good_features: f64,
    /// Best-of-7 seconds of the tracking, one thread.
    pub seconds_lk: f64,
}

/// scikit-image's Felzenszwalb on one image and parameter set.
#[derive(Clone, Debug, Deserialize)]
pub struct ReferenceSegmentation {
    /// The RGB image (file in the reference folder).
    pub image: String,
    /// Its labels, a 16-bit PNG.
    pub labels: String,
    /// Parameters.
    pub scale: f64,
    /// Parameters.
    pub sigma: f64,
    /// Parameters.
    pub min_size: usize,
    /// Segments found.
    pub segments: usize,
    /// Best-of-3 seconds.
    pub seconds: f64,
}

/// scikit-learn's GaussianMixture on the first `pixels` pixels of an image, even ones fitted, odd ones scored.
#[derive(Clone, Debug, Deserialize)]
pub struct ReferenceGmm {
    /// The RGB image.
    pub image: String,
    /// Pixels used.
    pub pixels: usize,
    /// Components.
    pub k: usize,
    /// Mean log-likelihood of the odd pixels (RGB in [0, 1]).
    pub test_mean_log_likelihood: f64,
    /// Best-of-3 seconds of the fit.
    pub seconds: f64,
}

/// `cv2.ORB_create(500).detectAndCompute` on one grey image.
#[derive(Clone, Debug, Deserialize)]
pub struct ReferenceOrb {
    /// The grey image (file in the reference folder).
    pub image: String,
    /// Per keypoint: x, y (full-size pixels), octave, size, angle (degrees), response.
    pub keypoints: Vec<[f64; 6]>,
    /// Descriptors, 32 bytes in hexadecimal.
    pub descriptors: Vec<String>,
    /// Best-of-7 seconds, one thread.
    pub seconds: f64,
}

impl ReferenceOrb {
    /// The keypoints in our type.
    pub fn keypoints(&self) -> Vec<Keypoint> {
        self.keypoints
            .iter()
            .map(|k| Keypoint {
                x: k[0] as f32,
                y: k[1] as f32,
                level: k[2].max(0.0) as usize,
                size: k[3] as f32,
                angle: k[4] as f32,
                response: k[5] as f32,
            })
            .collect()
    }

    /// The descriptors decoded (malformed ones are an error naming the index).
    pub fn descriptors(&self) -> Result<Vec<Descriptor>> {
        self.descriptors
            .iter()
            .enumerate()
            .map(|(i, hex)| {
                descriptor_from_hex(hex).ok_or_else(|| {
                    crate::error::param(
                        "orb.descriptors",
                        format!("descriptor {i} is {hex:?}, expected 64 hexadecimal digits"),
                    )
                })
            })
            .collect()
    }
}

/// OpenCV's graf1 -> graf3 matching.
#[derive(Clone, Debug, Deserialize)]
pub struct ReferenceGraf {
    /// Name of the first image in `orb`.
    pub first: String,
    /// Name of the second.
    pub second: String,
    /// `H1to3p.xml`.
    pub homography: [[f64; 3]; 3],
    /// Cross-checked Hamming matches OpenCV found.
    pub matches: usize,
    /// Their precision at 3 px.
    pub precision_3px: f64,
}

/// The reference file.
#[derive(Clone, Debug, Deserialize)]
pub struct Reference {
    /// OpenCV's version.
    pub opencv_version: String,
    /// Pairs by name.
    pub pairs: std::collections::BTreeMap<String, ReferencePair>,
    /// Segmentations by name.
    #[serde(default)]
    pub felzenszwalb: std::collections::BTreeMap<String, ReferenceSegmentation>,
    /// The mixture fit.
    #[serde(default)]
    pub gmm: Option<ReferenceGmm>,
    /// ORB by image name.
    #[serde(default)]
    pub orb: std::collections::BTreeMap<String, ReferenceOrb>,
    /// graf1 -> graf3.
    #[serde(default)]
    pub graf: Option<ReferenceGraf>,
    /// Look-up labelling.
    #[serde(default)]
    pub lut: Option<ReferenceLut>,
}

/// The look-up labelling reference: numpy indexing of a pixel -> label table over a 640x480 frame.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ReferenceLut {
    /// The frame (RGB PNG in the reference folder).
    pub image: String,
    /// The table, raw bytes in [`crate::LookupTable`]'s order.
    pub table: String,
    /// numpy's labels (8-bit PNG).
    pub labels: String,
    /// Bits per channel.
    pub bits: u32,
    /// Best-of-7 seconds, one thread.
    pub seconds: f64,
}

/// Reads `opencv.json` of a reference folder, saying how to make it when it is missing.
pub fn read_reference(dir: &Path) -> Result<Reference> {
    let path = dir.join("opencv.json");
    let text = std::fs::read_to_string(&path).map_err(|e| Error::Data {
        path: path.clone(),
        line: 0,
        message: format!(
            "{e}; run scripts/vision-reference first (it makes the Python venv and writes this file)"
        ),
    })?;
    serde_json::from_str(&text).map_err(|e| Error::Data { path, line: e.line(), message: e.to_string() })
}

/// Our corners and tracks on one reference pair against OpenCV's (timings on the calling thread's pool).
pub fn pair_parity(dir: &Path, name: &str, pair: &ReferencePair, lk: &LkParams) -> Result<PairParity> {
    let parity_lk = LkParams { fb_max_error: None, ..lk.clone() };
    let a = Grey::read(&dir.join(&pair.a))?;
    let b = Grey::read(&dir.join(&pair.b))?;
    let (ours, t_lk) = best_of(7, || {
        let (pa, pb) = (Pyramid::new(&a, &parity_lk), Pyramid::new(&b, &parity_lk));
        track_pyramids(&pa, &pb, &pair.corners, &parity_lk)
    });
    let (corners, t_gf) = best_of(7, || good_features(&a, &CornerParams::default()));
    let epe: Vec<f64> = ours
        .iter()
        .zip(&pair.next)
        .zip(&pair.status)
        .filter(|((o, _), s)| o.found && **s == 1)
        .map(|((o, c), _)| f64::from(((o.next[0] - c[0]).powi(2) + (o.next[1] - c[1]).powi(2)).sqrt()))
        .collect();
    let within = epe.iter().filter(|e| **e <= 0.5).count() as f64 / epe.len().max(1) as f64;
    let agree = pair
        .corners
        .iter()
        .filter(|c| corners.iter().any(|o| (o[0] - c[0]).powi(2) + (o[1] - c[1]).powi(2) <= 1.0))
        .count() as f64
        / pair.corners.len().max(1) as f64;
    let mut sorted = epe.clone();
    Ok(PairParity {
        name: name.to_string(),
        points: epe.len(),
        median_epe_px: median(&mut sorted),
        within_half_px: within,
        corner_agreement: agree,
        lk_time_ratio: t_lk / pair.seconds_lk,
        corner_time_ratio: t_gf / pair.seconds_good_features,
        seconds_lk: t_lk,
        opencv_seconds_lk: pair.seconds_lk,
        epe,
    })
}

/// Our ORB on one reference image against OpenCV's.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct OrbParity {
    /// Image name.
    pub name: String,
    /// Its width and height.
    #[serde(default)]
    pub size: (usize, usize),
    /// Our keypoints.
    pub keypoints: usize,
    /// OpenCV's keypoints with one of ours on the same level within 1 px.
    pub opencv_found: f64,
    /// Our keypoints with one of OpenCV's on the same level within 1 px.
    pub ours_found: f64,
    /// Our detection and description time / OpenCV's (one thread each).
    pub time_ratio: f64,
    /// Our seconds.
    pub seconds: f64,
    /// OpenCV's.
    pub opencv_seconds: f64,
}

/// Our ORB on `name` of the reference against OpenCV's (timing on the calling thread's pool), with our
/// keypoints and descriptors.
pub fn orb_parity(dir: &Path, name: &str, r: &ReferenceOrb, params: &OrbParams) -> Result<(OrbParity, Orb)> {
    let img = Grey::read(&dir.join(&r.image))?;
    // Timed on 8-bit samples, as OpenCV is given them.
    let bytes: Vec<u8> = img.data.iter().map(|v| v.clamp(0.0, 255.0) as u8).collect();
    let (ours, seconds) = best_of(15, || Orb::detect_bytes(img.width, img.height, &bytes, params));
    let ours = ours?;
    let theirs = r.keypoints();
    Ok((
        OrbParity {
            name: name.to_string(),
            size: (img.width, img.height),
            keypoints: ours.keypoints.len(),
            opencv_found: position_agreement(&theirs, &ours.keypoints, 1.0),
            ours_found: position_agreement(&ours.keypoints, &theirs, 1.0),
            time_ratio: seconds / r.seconds,
            seconds,
            opencv_seconds: r.seconds,
        },
        ours,
    ))
}

/// graf1 -> graf3 under the known homography: ours and OpenCV's side by side, both scored by the same code.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GrafMatching {
    /// Repeatability at 3 px of our keypoints.
    pub repeatability_3px: f64,
    /// Of OpenCV's.
    pub opencv_repeatability_3px: f64,
    /// Our cross-checked matches.
    pub matches: usize,
    /// OpenCV's (its descriptors through our matcher).
    pub opencv_matches: usize,
    /// Precision at 3 px of our matches.
    pub precision_3px: f64,
    /// Of OpenCV's.
    pub opencv_precision_3px: f64,
    /// Our correct matches (within 3 px).
    pub correct: usize,
    /// OpenCV's.
    pub opencv_correct: usize,
    /// OpenCV's own matcher's count and precision, which ours must reproduce on its descriptors.
    pub opencv_own: (usize, f64),
}

fn graf_matching(
    reference: &Reference,
    ours: &std::collections::BTreeMap<String, Orb>,
    parities: &[OrbParity],
) -> Result<Option<GrafMatching>> {
    let Some(g) = &reference.graf else { return Ok(None) };
    let (Some(r1), Some(r3), Some(o1), Some(o3), Some(size)) = (
        reference.orb.get(&g.first),
        reference.orb.get(&g.second),
        ours.get(&g.first),
        ours.get(&g.second),
        parities.iter().find(|p| p.name == g.second).map(|p| p.size),
    ) else {
        return Ok(None);
    };
    let h = Homography(g.homography);
    let (width, height) = size;
    let (t1, t3) = (r1.keypoints(), r3.keypoints());
    let theirs = match_descriptors(&r1.descriptors()?, &r3.descriptors()?, true);
    let mine = match_descriptors(&o1.descriptors, &o3.descriptors, true);
    let right = |a: &[Keypoint], b: &[Keypoint], m: &[Match]| {
        m.iter().filter(|x| match_is_right(a, b, x, &h, 3.0)).count()
    };
    let (correct, opencv_correct) = (right(&o1.keypoints, &o3.keypoints, &mine), right(&t1, &t3, &theirs));
    Ok(Some(GrafMatching {
        repeatability_3px: repeatability(&o1.keypoints, &o3.keypoints, &h, width, height, 3.0),
        opencv_repeatability_3px: repeatability(&t1, &t3, &h, width, height, 3.0),
        matches: mine.len(),
        opencv_matches: theirs.len(),
        precision_3px: correct as f64 / mine.len().max(1) as f64,
        opencv_precision_3px: opencv_correct as f64 / theirs.len().max(1) as f64,
        correct,
        opencv_correct,
        opencv_own: (g.matches, g.precision_3px),
    }))
}

/// Configuration of T3.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct T3 {
    /// The folder `scripts/vision-reference` wrote.
    pub reference: PathBuf,
    /// The vtest frames (`frame_0000.jpg` ...).
    pub frames: PathBuf,
    /// Frames per clustering window.
    pub window: usize,
    /// Frames used (from 0).
    pub frame_count: usize,
    /// Tracker.
    pub lk: LkParams,
    /// Corners for the clustering.
    pub corners: CornerParams,
    /// Clustering.
    pub clusters: ClusterParams,
    /// ORB (OpenCV's defaults).
    #[serde(default)]
    pub orb: OrbParams,
}

impl T3 {
    /// The protocol on the shared data folder, with the reference in `reference`.
    pub fn standard(shared: &Path, reference: &Path) -> Self {
        T3 {
            reference: reference.to_path_buf(),
            frames: shared.join("vision-data/opencv-samples/vtest_frames"),
            window: 10,
            frame_count: 100,
            lk: LkParams::default(),
            corners: CornerParams { max_corners: 1000, quality: 0.01, min_distance: 5.0 },
            clusters: ClusterParams::default(),
            orb: OrbParams::default(),
        }
    }
}

/// Per-pair parity figures.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PairParity {
    /// Pair name.
    pub name: String,
    /// Points both trackers found.
    pub points: usize,
    /// Median end-point difference to OpenCV, pixels.
    pub median_epe_px: f64,
    /// Fraction within 0.5 px of OpenCV.
    pub within_half_px: f64,
    /// OpenCV corners with one of ours within 1 px.
    pub corner_agreement: f64,
    /// Our tracking time / OpenCV's (one thread each).
    pub lk_time_ratio: f64,
    /// Our corner time / OpenCV's.
    pub corner_time_ratio: f64,
    /// Our seconds for the tracking.
    pub seconds_lk: f64,
    /// OpenCV's.
    pub opencv_seconds_lk: f64,
    /// Every point's end-point difference, pixels.
    #[serde(skip)]
    pub epe: Vec<f64>,
}

/// What T3 measured (`summary.json`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct T3Summary {
    /// Median end-point difference over all pairs' points (target < 0.1 px).
    pub lk_median_epe_px: f64,
    /// Fraction within 0.5 px over all points (target >= 0.95).
    pub lk_within_half_px: f64,
    /// Per pair.
    pub pairs: Vec<PairParity>,
    /// OpenCV's version.
    pub opencv_version: String,
    /// Per vtest window: (first frame, tracks kept, fraction moving, clusters).
    pub windows: Vec<(usize, usize, f64, usize)>,
    /// Mean fraction of tracked points that move (VISION.md: about 11%).
    pub moving_fraction: f64,
    /// Mean clusters per window.
    pub clusters_per_window: f64,
    /// Moving clusters whose region is mostly in the frame's top tenth (sky and building tops, where nobody
    /// walks: a sign of static background taken for motion).
    pub clusters_in_top_tenth: usize,
    /// ORB keypoints against OpenCV's, per image (empty when the reference has none: rerun
    /// scripts/vision-reference).
    #[serde(default)]
    pub orb: Vec<OrbParity>,
    /// graf1 -> graf3 repeatability and matching precision, ours and OpenCV's.
    #[serde(default)]
    pub graf: Option<GrafMatching>,
}

pub(crate) fn best_of<T>(repeats: usize, mut f: impl FnMut() -> T) -> (T, f64) {
    let mut best = f64::INFINITY;
    let mut out = None;
    for _ in 0..repeats {
        let t = Instant::now();
        out = Some(f());
        best = best.min(t.elapsed().as_secs_f64());
    }
    (out.unwrap_or_else(f), best)
}

fn median(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 { v[n / 2] } else { 0.5 * (v[n / 2 - 1] + v[n / 2]) }
}

impl T3 {
    /// Runs the protocol (timings on one thread, as OpenCV's).
    pub fn run(&self) -> Result<(T3Summary, ExperimentOutput)> {
        let reference = read_reference(&self.reference)?;
        let single = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .map_err(|e| crate::error::param("threads", e.to_string()))?;
        let mut pairs = Vec::new();
        let mut all_epe = Vec::new();
        for (name, pair) in &reference.pairs {
            let p = single.install(|| pair_parity(&self.reference, name, pair, &self.lk))?;
            all_epe.extend(p.epe.iter().copied());
            pairs.push(p);
        }
        let within = all_epe.iter().filter(|e| **e <= 0.5).count() as f64 / all_epe.len().max(1) as f64;
        let lk_median_epe_px = median(&mut all_epe);

        // Moving clusters on the vtest frames, 10-frame windows.
        let mut windows = Vec::new();
        let mut rows = Vec::new();
        let mut in_top = 0;
        let mut start = 0;
        while start + self.window < self.frame_count {
            let frames = (start..=start + self.window)
                .map(|i| Grey::read(&self.frames.join(format!("frame_{i:04}.jpg"))));
            let tracks = track_window(frames, &self.corners, &self.lk)?;
            let (s, first_height) = (&tracks.start, tracks.size.1);
            let clusters = moving_clusters(s, &tracks.end, self.window, &self.clusters);
            let moving = tracks.moving(self.clusters.min_speed) as f64 / s.len().max(1) as f64;
            in_top += clusters.iter().filter(|c| c.region[3] < first_height as f32 * 0.1).count();
            rows.push(Row::point("moving_fraction", start as f64, moving));
            rows.push(Row::point("clusters", start as f64, clusters.len() as f64));
            windows.push((start, s.len(), moving, clusters.len()));
            start += self.window;
        }
        let mut orb = Vec::new();
        let mut described = std::collections::BTreeMap::new();
        for (name, r) in &reference.orb {
            let (p, ours) = single.install(|| orb_parity(&self.reference, name, r, &self.orb))?;
            orb.push(p);
            described.insert(name.clone(), ours);
        }
        let graf = single.install(|| graf_matching(&reference, &described, &orb))?;
        for (i, p) in orb.iter().enumerate() {
            rows.push(Row::point("orb_opencv_found", i as f64, p.opencv_found));
            rows.push(Row::point("orb_time_ratio", i as f64, p.time_ratio));
        }
        for (i, p) in pairs.iter().enumerate() {
            rows.push(Row::point("median_epe_px", i as f64, p.median_epe_px));
            rows.push(Row::point("within_half_px", i as f64, p.within_half_px));
            rows.push(Row::point("lk_time_ratio", i as f64, p.lk_time_ratio));
        }
        let nw = windows.len().max(1) as f64;
        let summary = T3Summary {
            lk_median_epe_px,
            lk_within_half_px: within,
            opencv_version: reference.opencv_version.clone(),
            moving_fraction: windows.iter().map(|w| w.2).sum::<f64>() / nw,
            clusters_per_window: windows.iter().map(|w| w.3 as f64).sum::<f64>() / nw,
            clusters_in_top_tenth: in_top,
            orb,
            graf,
            windows,
            pairs,
        };
        let mut notes = vec![
            format!(
                "LK parity with OpenCV {} on the same points and pixels: median end-point difference {:.4} px (target < 0.1), {:.1}% within 0.5 px (target >= 95%)",
                summary.opencv_version,
                summary.lk_median_epe_px,
                100.0 * summary.lk_within_half_px
            ),
            format!(
                "speed, ours / OpenCV's, one thread: tracking {}; corners {}",
                summary
                    .pairs
                    .iter()
                    .map(|p| format!("{} {:.2}", p.name, p.lk_time_ratio))
                    .collect::<Vec<_>>()
                    .join(", "),
                summary
                    .pairs
                    .iter()
                    .map(|p| format!("{} {:.2}", p.name, p.corner_time_ratio))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
            format!(
                "vtest: {:.1}% of tracked points move > {} px/frame (VISION.md: about 11%), {:.1} moving clusters per {}-frame window, {} in the frame's top tenth",
                100.0 * summary.moving_fraction,
                self.clusters.min_speed,
                summary.clusters_per_window,
                self.window,
                summary.clusters_in_top_tenth
            ),
        ];
        if !summary.orb.is_empty() {
            notes.push(format!(
                "ORB (500 keypoints, 8 levels of 1.2): OpenCV's keypoints with one of ours on the same level within 1 px: {}; time ours / OpenCV's: {}",
                summary
                    .orb
                    .iter()
                    .map(|p| format!("{} {:.1}% ({:.1}% of ours in theirs)", p.name, 100.0 * p.opencv_found, 100.0 * p.ours_found))
                    .collect::<Vec<_>>()
                    .join(", "),
                summary.orb.iter().map(|p| format!("{} {:.2}", p.name, p.time_ratio)).collect::<Vec<_>>().join(", ")
            ));
        }
        if let Some(g) = &summary.graf {
            notes.push(format!(
                "graf1 -> graf3 (H1to3p.xml, 3 px): repeatability ours {:.3} vs OpenCV {:.3}; cross-checked matches ours {} at precision {:.3} ({} right) vs OpenCV {} at {:.3} ({} right; OpenCV's own matcher: {} at {:.3})",
                g.repeatability_3px,
                g.opencv_repeatability_3px,
                g.matches,
                g.precision_3px,
                g.correct,
                g.opencv_matches,
                g.opencv_precision_3px,
                g.opencv_correct,
                g.opencv_own.0,
                g.opencv_own.1
            ));
        }
        let output = ExperimentOutput {
            name: "t3".into(),
            rows,
            config: serde_json::to_value(self).unwrap_or_default(),
            notes,
            group_column: None,
        };
        Ok((summary, output))
    }
}
