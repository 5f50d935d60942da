//! Layered object models for recognition ([`ObjectModels`]) and VISION.md's protocol T1 on caltech101-10
//! ([`crate::experiments::recognition::T1::run`]).
//!
//! Layer 1 components describe an image on their own: `keypoints` (dense RootSIFT-like gradient descriptors
//! quantised against a learned vocabulary), `colour` (an HSV histogram), `segments` (Felzenszwalb
//! segments described by their mean colour, quantised into a vocabulary of segment types) and
//! `keypoint_connections` (connection potentials: how often two coarse keypoint words are neighbours on the
//! sampling grid). Layer 2 adds the relative spatial arrangement of the keypoints (`keypoint_layout`, a 2x2
//! spatial pyramid over the keypoint words), neighbourhood relations between segments (`segment_neighbours`:
//! the pairwise statistics of an MRF over segment types, adjacent types weighted by their shared boundary),
//! part-based models of segments (`segment_parts`: each segment type at its place on a 3x3 grid) and
//! second-order colour statistics (`colour_covariance`). Each component is a kernel classifier (kernel
//! ridge regression with the χ² kernel, one-vs-rest, the ridge chosen by exact leave-one-out on the training
//! images) whose scores are turned into class probabilities by a softmax with a temperature fitted on the
//! leave-one-out scores; the components' evidence is merged by summing their log-probabilities (a naive-Bayes
//! merge), and the result keeps each component's probabilities so that they can be shown side by side.
//!
//! Images are resized to a fixed long side first: size, aspect and greyness are never features.

use hri_report::softmax;
use std::path::{Path, PathBuf};

use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::colour::ColourSpace;
use crate::data::Frame;
use crate::error::{Error, Result, param};
use crate::segment::{SegmentParams, felzenszwalb};

/// One labelled image of a `labels.csv` dataset (`path,label,split,...`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LabelledImage {
    /// The file.
    pub path: PathBuf,
    /// Its class.
    pub label: String,
    /// Its split (`train`, `val`, ...).
    pub split: String,
}

/// Reads `labels.csv` in `dir`; errors name the line.
pub fn read_labels(dir: &Path) -> Result<Vec<LabelledImage>> {
    let csv = dir.join("labels.csv");
    let text = std::fs::read_to_string(&csv).map_err(|e| Error::Io { path: csv.clone(), source: e })?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or_default().split(',').map(str::trim).collect();
    let col = |n: &str| {
        header.iter().position(|c| *c == n).ok_or_else(|| Error::Data {
            path: csv.clone(),
            line: 1,
            message: format!("no `{n}` column; expected path,label,split"),
        })
    };
    let (cp, cl, cs) = (col("path")?, col("label")?, col("split")?);
    let mut out = Vec::new();
    for (i, line) in lines.enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let f: Vec<&str> = line.split(',').collect();
        if f.len() <= cp.max(cl).max(cs) {
            return Err(Error::Data {
                path: csv.clone(),
                line: i + 2,
                message: format!("{} fields, expected {}", f.len(), header.len()),
            });
        }
        out.push(LabelledImage {
            path: dir.join(f[cp].trim()),
            label: f[cl].trim().into(),
            split: f[cs].trim().into(),
        });
    }
    Ok(out)
}

/// Parameters of the object models.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ObjectParams {
    /// Images are resized to this long side.
    pub long_side: u32,
    /// Grid step of the dense descriptors (pixels).
    pub step: usize,
    /// Side of a descriptor's patch (4x4 cells).
    pub patch: usize,
    /// Keypoint vocabulary size.
    pub words: usize,
    /// Segment-type vocabulary size.
    pub segment_words: usize,
    /// k-means iterations.
    pub kmeans_iterations: usize,
    /// Descriptors sampled per training image for the vocabulary.
    pub samples_per_image: usize,
    /// Ridges tried by the leave-one-out choice.
    pub ridges: Vec<f64>,
    /// Seed of the sampling and k-means.
    pub seed: u64,
    /// Sub-category models per category at most (1: one model per category).
    #[serde(default = "default_max_subcategories")]
    pub max_subcategories: usize,
    /// A sub-category holds at least this many training images.
    #[serde(default = "default_min_subcategory_images")]
    pub min_subcategory_images: usize,
    /// A category is split only when that raises the keypoint-layout classifier's leave-one-out
    /// log-likelihood of the training labels by more than this many nats (a large negative value: whenever the clusters
    /// are large enough).
    #[serde(default = "default_min_subcategory_gain")]
    pub min_subcategory_gain: f64,
}

fn default_min_subcategory_gain() -> f64 {
    1.0
}

impl ObjectParams {
    /// Checks the fields; the error names the bad one.
    pub fn check(&self) -> Result<()> {
        let positive = |field: &'static str, v: usize| {
            if v == 0 { Err(param(field, "must be at least 1")) } else { Ok(()) }
        };
        positive("long_side", self.long_side as usize)?;
        positive("step", self.step)?;
        positive("patch", self.patch)?;
        positive("words", self.words)?;
        positive("segment_words", self.segment_words)?;
        positive("max_subcategories", self.max_subcategories)?;
        positive("min_subcategory_images", self.min_subcategory_images)?;
        if self.ridges.is_empty() || self.ridges.iter().any(|r| !(*r > 0.0 && r.is_finite())) {
            return Err(param("ridges", format!("{:?}: give one or more positive ridges", self.ridges)));
        }
        if self.min_subcategory_gain.is_nan() {
            return Err(param("min_subcategory_gain", "NaN; give a number of nats"));
        }
        Ok(())
    }
}

fn default_max_subcategories() -> usize {
    3
}

fn default_min_subcategory_images() -> usize {
    8
}

impl Default for ObjectParams {
    fn default() -> Self {
        ObjectParams {
            long_side: 200,
            step: 6,
            patch: 16,
            words: 300,
            segment_words: 48,
            kmeans_iterations: 12,
            samples_per_image: 150,
            ridges: vec![0.01, 0.03, 0.1, 0.3, 1.0, 3.0],
            seed: 1,
            max_subcategories: default_max_subcategories(),
            min_subcategory_images: default_min_subcategory_images(),
            min_subcategory_gain: default_min_subcategory_gain(),
        }
    }
}

const OBJECT_MODELS_FORMAT: &str = "hri-vision object models";

/// The components, in the order of [`Features::components`].
pub const COMPONENTS: [&str; 8] = [
    "keypoints",
    "keypoint_layout",
    "colour",
    "colour_covariance",
    "segments",
    "keypoint_connections",
    "segment_neighbours",
    "segment_parts",
];

/// Coarse keypoint words for the connection statistics (pairs of coarse words: 24·25/2 bins).
const COARSE_WORDS: usize = 24;

/// What an image gives the components (before the vocabularies).
#[derive(Clone, Debug)]
pub struct RawFeatures {
    /// RootSIFT descriptors with their positions (fractions of width and height).
    pub descriptors: Vec<(Vec<f32>, [f32; 2])>,
    /// Each descriptor's place on the sampling grid (column, row): neighbours differ by one.
    pub grid: Vec<[u32; 2]>,
    /// The HSV histogram (8 x 4 x 4), normalised.
    pub hsv: Vec<f64>,
    /// Colour covariance: the 6 distinct entries of the Lab covariance and the 3 means, as a non-negative
    /// histogram-like vector.
    pub colour_stats: Vec<f64>,
    /// Segments: mean Lab colour and relative size.
    pub segments: Vec<([f64; 3], f64)>,
    /// Each segment's centre (fractions of width and height), in the order of `segments`.
    pub segment_centres: Vec<[f64; 2]>,
    /// Adjacent segments `(a, b, shared boundary / all boundary pixels)`, `a < b`, indices into `segments`.
    pub segment_adjacency: Vec<(usize, usize, f64)>,
}

fn resize(frame: &Frame, long: u32) -> Frame {
    let (w, h) = (frame.width as u32, frame.height as u32);
    let s = f64::from(long) / f64::from(w.max(h));
    let (nw, nh) = (((f64::from(w) * s).round() as u32).max(8), ((f64::from(h) * s).round() as u32).max(8));
    let raw: Vec<u8> = frame.pixels.iter().flatten().copied().collect();
    let Some(img) = image::RgbImage::from_raw(w, h, raw) else { return frame.clone() };
    let r = image::imageops::resize(&img, nw, nh, image::imageops::FilterType::Triangle);
    Frame { width: nw as usize, height: nh as usize, pixels: r.pixels().map(|p| p.0).collect() }
}

/// Dense gradient descriptors: 4x4 cells of 8 orientation bins over a `patch`-pixel square every `step`
/// pixels, Gaussian-weighted, L1-normalised and square-rooted (RootSIFT).
fn dense_descriptors(frame: &Frame, step: usize, patch: usize) -> Vec<(Vec<f32>, [f32; 2], [u32; 2])> {
    let (w, h) = (frame.width, frame.height);
    let g: Vec<f32> = frame
        .pixels
        .iter()
        .map(|p| 0.299 * f32::from(p[0]) + 0.587 * f32::from(p[1]) + 0.114 * f32::from(p[2]))
        .collect();
    let at = |x: usize, y: usize| g[y.min(h - 1) * w + x.min(w - 1)];
    let mut mag = vec![0.0f32; w * h];
    let mut ori = vec![0.0f32; w * h];
    for y in 0..h {
        for x in 0..w {
            let dx = at(x + 1, y) - at(x.saturating_sub(1), y);
            let dy = at(x, y + 1) - at(x, y.saturating_sub(1));
            mag[y * w + x] = (dx * dx + dy * dy).sqrt();
            ori[y * w + x] = dy.atan2(dx);
        }
    }
    let cell = patch / 4;
    let mut out = Vec::new();
    let sigma = patch as f32 / 2.0;
    let mut y0 = 0;
    while y0 + patch <= h {
        let mut x0 = 0;
        while x0 + patch <= w {
            let mut d = vec![0.0f32; 128];
            let c = (patch as f32 - 1.0) / 2.0;
            for j in 0..patch {
                for i in 0..patch {
                    let k = (y0 + j) * w + x0 + i;
                    let wgt =
                        (-((i as f32 - c).powi(2) + (j as f32 - c).powi(2)) / (2.0 * sigma * sigma)).exp();
                    let b = ((ori[k] + std::f32::consts::PI) / (2.0 * std::f32::consts::PI) * 8.0).floor()
                        as usize
                        % 8;
                    d[((j / cell) * 4 + i / cell) * 8 + b] += wgt * mag[k];
                }
            }
            let s: f32 = d.iter().sum();
            if s > 1e-3 {
                d.iter_mut().for_each(|v| *v = (*v / s).sqrt());
                let place = [(x0 / step) as u32, (y0 / step) as u32];
                out.push((d, [(x0 as f32 + c) / w as f32, (y0 as f32 + c) / h as f32], place));
            }
            x0 += step;
        }
        y0 += step;
    }
    out
}

fn hsv_histogram(frame: &Frame) -> Vec<f64> {
    let mut hsv = vec![0.0f64; 128];
    for p in &frame.pixels {
        let [hh, s, v] = ColourSpace::Hsv.convert(*p);
        let bin =
            ((hh * 8.0) as usize).min(7) * 16 + ((s * 4.0) as usize).min(3) * 4 + ((v * 4.0) as usize).min(3);
        hsv[bin] += 1.0;
    }
    let n = frame.pixels.len().max(1) as f64;
    hsv.iter_mut().for_each(|v| *v /= n);
    hsv
}

fn lab_of(frame: &Frame) -> Vec<[f64; 3]> {
    frame.pixels.iter().map(|p| ColourSpace::Lab.convert(*p)).collect()
}

fn colour_statistics(lab: &[[f64; 3]]) -> Vec<f64> {
    let n = lab.len().max(1) as f64;
    let mean: [f64; 3] = [0, 1, 2].map(|c| lab.iter().map(|p| p[c]).sum::<f64>() / n);
    let mut cov = [0.0f64; 6];
    for p in lab {
        let d = [p[0] - mean[0], p[1] - mean[1], p[2] - mean[2]];
        for (k, (i, j)) in [(0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2)].into_iter().enumerate() {
            cov[k] += d[i] * d[j] / n;
        }
    }
    // A non-negative vector for the χ² kernel: means shifted into [0, 2], covariances split by sign.
    let mut stats = vec![mean[0], mean[1] + 1.0, mean[2] + 1.0];
    for c in cov {
        stats.push(10.0 * c.max(0.0));
        stats.push(10.0 * (-c).max(0.0));
    }
    stats
}

/// An image's Felzenszwalb segments: per segment its mean Lab colour, relative size and centre, and the
/// adjacent pairs with their share of the boundary.
struct SegmentDescription {
    parts: Vec<([f64; 3], f64)>,
    centres: Vec<[f64; 2]>,
    adjacency: Vec<(usize, usize, f64)>,
}

fn describe_segments(frame: &Frame, lab: &[[f64; 3]]) -> Result<SegmentDescription> {
    let seg = felzenszwalb(frame, &SegmentParams { scale: 200.0, sigma: 0.8, min_size: 30 })?;
    let (w, h) = (frame.width, frame.height);
    let n = lab.len().max(1) as f64;
    let mut sums = vec![([0.0f64; 3], [0.0f64; 2], 0usize); seg.count];
    for (i, (l, p)) in seg.labels.iter().zip(lab).enumerate() {
        let s = &mut sums[*l as usize];
        for c in 0..3 {
            s.0[c] += p[c];
        }
        s.1[0] += (i % w) as f64 + 0.5;
        s.1[1] += (i / w) as f64 + 0.5;
        s.2 += 1;
    }
    // Boundary pixels between 4-neighbours of different segments, per unordered pair.
    let mut shared: std::collections::BTreeMap<(u32, u32), usize> = std::collections::BTreeMap::new();
    let mut boundary = 0usize;
    for y in 0..h {
        for x in 0..w {
            let a = seg.labels[y * w + x];
            for (nx, ny) in [(x + 1, y), (x, y + 1)] {
                if nx < w && ny < h {
                    let b = seg.labels[ny * w + nx];
                    if a != b {
                        *shared.entry((a.min(b), a.max(b))).or_insert(0) += 1;
                        boundary += 1;
                    }
                }
            }
        }
    }
    // Segments are numbered densely (0..count), so indices into the kept list are the segment numbers
    // of the non-empty ones, renumbered.
    let mut index = vec![usize::MAX; seg.count];
    let mut parts = Vec::new();
    let mut centres = Vec::new();
    for (s, (m, c, k)) in sums.into_iter().enumerate() {
        if k > 0 {
            index[s] = parts.len();
            parts.push((m.map(|v| v / k as f64), k as f64 / n));
            centres.push([c[0] / k as f64 / w as f64, c[1] / k as f64 / h as f64]);
        }
    }
    let adjacency = shared
        .into_iter()
        .filter_map(|((a, b), len)| {
            let (ia, ib) = (index[a as usize], index[b as usize]);
            (ia != usize::MAX && ib != usize::MAX).then(|| (ia, ib, len as f64 / boundary.max(1) as f64))
        })
        .collect();
    Ok(SegmentDescription { parts, centres, adjacency })
}

/// Reads an image and brings it to the models' fixed long side.
pub fn prepare(path: &Path, params: &ObjectParams) -> Result<Frame> {
    Ok(resize(&Frame::read(path)?, params.long_side))
}

/// Computes what every component needs from one image.
pub fn raw_features(path: &Path, params: &ObjectParams) -> Result<RawFeatures> {
    let frame = prepare(path, params)?;
    let lab = lab_of(&frame);
    let (descriptors, grid) =
        dense_descriptors(&frame, params.step, params.patch).into_iter().map(|(d, p, g)| ((d, p), g)).unzip();
    let segments = describe_segments(&frame, &lab)?;
    Ok(RawFeatures {
        descriptors,
        grid,
        hsv: hsv_histogram(&frame),
        colour_stats: colour_statistics(&lab),
        segments: segments.parts,
        segment_centres: segments.centres,
        segment_adjacency: segments.adjacency,
    })
}

/// Seconds to compute component `c`'s own input from a prepared frame (what running that operator alone
/// costs before its classifier; the keypoint components share their descriptors, the segment components
/// their segmentation).
pub fn component_extraction_seconds(frame: &Frame, c: usize, params: &ObjectParams) -> Result<f64> {
    let t = std::time::Instant::now();
    match COMPONENTS.get(c).copied() {
        Some("keypoints" | "keypoint_layout" | "keypoint_connections") => {
            std::hint::black_box(dense_descriptors(frame, params.step, params.patch));
        }
        Some("colour") => {
            std::hint::black_box(hsv_histogram(frame));
        }
        Some("colour_covariance") => {
            std::hint::black_box(colour_statistics(&lab_of(frame)));
        }
        Some("segments" | "segment_neighbours" | "segment_parts") => {
            std::hint::black_box(describe_segments(frame, &lab_of(frame))?);
        }
        _ => {
            return Err(param("component", format!("{c} is not one of the {} components", COMPONENTS.len())));
        }
    }
    Ok(t.elapsed().as_secs_f64())
}

fn kmeans(points: &[Vec<f32>], k: usize, iterations: usize, seed: u64) -> Vec<Vec<f32>> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let dim = points.first().map_or(0, Vec::len);
    let mut centres: Vec<Vec<f32>> =
        (0..k).map(|_| points[rng.random_range(0..points.len())].clone()).collect();
    for _ in 0..iterations {
        let assign: Vec<usize> = points.par_iter().map(|p| nearest(&centres, p)).collect();
        let mut sums = vec![vec![0.0f32; dim]; k];
        let mut counts = vec![0usize; k];
        for (p, &a) in points.iter().zip(&assign) {
            counts[a] += 1;
            for (s, v) in sums[a].iter_mut().zip(p) {
                *s += v;
            }
        }
        for c in 0..k {
            if counts[c] > 0 {
                centres[c] = sums[c].iter().map(|s| s / counts[c] as f32).collect();
            } else {
                centres[c] = points[rng.random_range(0..points.len())].clone();
            }
        }
    }
    centres
}

fn nearest(centres: &[Vec<f32>], p: &[f32]) -> usize {
    let mut best = (0, f32::INFINITY);
    for (i, c) in centres.iter().enumerate() {
        let d: f32 = c.iter().zip(p).map(|(a, b)| (a - b) * (a - b)).sum();
        if d < best.1 {
            best = (i, d);
        }
    }
    best.0
}

/// An image's vector for each component.
#[derive(Clone, Debug)]
pub struct Features {
    /// One non-negative vector per component, in [`COMPONENTS`] order.
    pub components: Vec<Vec<f64>>,
}

/// The vocabularies learned from the training images.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Vocabulary {
    keypoints: Vec<Vec<f32>>,
    segments: Vec<Vec<f32>>,
    /// Each keypoint word's coarse word (k-means of the word centres), for the connection statistics.
    #[serde(default)]
    coarse: Vec<usize>,
}

impl Vocabulary {
    /// Learns both vocabularies by k-means on descriptors and segment colours sampled from `raw`.
    pub fn learn(raw: &[RawFeatures], params: &ObjectParams) -> Vocabulary {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(params.seed);
        let mut sample = Vec::new();
        let mut segs = Vec::new();
        for r in raw {
            for _ in 0..params.samples_per_image.min(r.descriptors.len()) {
                sample.push(r.descriptors[rng.random_range(0..r.descriptors.len())].0.clone());
            }
            segs.extend(r.segments.iter().map(|(m, _)| m.iter().map(|v| *v as f32).collect::<Vec<f32>>()));
        }
        let keypoints = kmeans(&sample, params.words, params.kmeans_iterations, params.seed);
        let coarse_centres = kmeans(
            &keypoints,
            COARSE_WORDS.min(keypoints.len().max(1)),
            params.kmeans_iterations,
            params.seed + 2,
        );
        let coarse = keypoints.iter().map(|w| nearest(&coarse_centres, w)).collect();
        Vocabulary {
            keypoints,
            segments: kmeans(&segs, params.segment_words, params.kmeans_iterations, params.seed + 1),
            coarse,
        }
    }

    /// The component vectors of one image.
    pub fn encode(&self, r: &RawFeatures) -> Features {
        let k = self.keypoints.len();
        let mut bow = vec![0.0f64; k];
        let mut layout = vec![0.0f64; 4 * k];
        let mut words = Vec::with_capacity(r.descriptors.len());
        for (d, pos) in &r.descriptors {
            let word = nearest(&self.keypoints, d);
            words.push(word);
            bow[word] += 1.0;
            let quad = usize::from(pos[0] >= 0.5) + 2 * usize::from(pos[1] >= 0.5);
            layout[quad * k + word] += 1.0;
        }
        // Connection potentials: how often two coarse words sit side by side on the sampling grid.
        let pair = |a: usize, b: usize| {
            let (lo, hi) = (a.min(b), a.max(b));
            hi * (hi + 1) / 2 + lo
        };
        let mut connections = vec![0.0f64; COARSE_WORDS * (COARSE_WORDS + 1) / 2];
        let at: std::collections::HashMap<[u32; 2], usize> =
            r.grid.iter().zip(&words).map(|(g, w)| (*g, *w)).collect();
        let coarse = |w: usize| self.coarse.get(w).copied().unwrap_or(0).min(COARSE_WORDS - 1);
        for (g, &w) in r.grid.iter().zip(&words) {
            for n in [[g[0] + 1, g[1]], [g[0], g[1] + 1]] {
                if let Some(&v) = at.get(&n) {
                    connections[pair(coarse(w), coarse(v))] += 1.0;
                }
            }
        }
        let norm = |v: &mut Vec<f64>| {
            let s: f64 = v.iter().sum();
            if s > 0.0 {
                v.iter_mut().for_each(|x| *x /= s);
            }
        };
        norm(&mut bow);
        norm(&mut layout);
        let t = self.segments.len();
        let mut segs = vec![0.0f64; t];
        // Part-based: each segment's type at its place (3x3 grid of its centre), weighted by √size.
        let mut parts = vec![0.0f64; 9 * t];
        let types: Vec<usize> = r
            .segments
            .iter()
            .map(|(m, _)| nearest(&self.segments, &m.iter().map(|v| *v as f32).collect::<Vec<f32>>()))
            .collect();
        for (i, ((_, size), &ty)) in r.segments.iter().zip(&types).enumerate() {
            segs[ty] += size.sqrt();
            if let Some(c) = r.segment_centres.get(i) {
                let cell = ((c[0] * 3.0) as usize).min(2) + 3 * ((c[1] * 3.0) as usize).min(2);
                parts[cell * t + ty] += size.sqrt();
            }
        }
        // Neighbourhood relations: the pairwise statistics of an MRF over segment types (adjacent types,
        // weighted by their shared boundary).
        let mut neighbours = vec![0.0f64; t * (t + 1) / 2];
        for &(a, b, share) in &r.segment_adjacency {
            if let (Some(&ta), Some(&tb)) = (types.get(a), types.get(b)) {
                let (lo, hi) = (ta.min(tb), ta.max(tb));
                neighbours[hi * (hi + 1) / 2 + lo] += share;
            }
        }
        norm(&mut segs);
        norm(&mut connections);
        norm(&mut neighbours);
        norm(&mut parts);
        Features {
            components: vec![
                bow,
                layout,
                r.hsv.clone(),
                r.colour_stats.clone(),
                segs,
                connections,
                neighbours,
                parts,
            ],
        }
    }
}

/// χ² distances `Σ (p − q)² / (p + q)` between every row of `a` and every row of `b`.
fn chi2_distances(a: &[Vec<f64>], b: &[Vec<f64>]) -> Vec<Vec<f64>> {
    a.par_iter()
        .map(|x| {
            b.iter()
                .map(|y| {
                    x.iter()
                        .zip(y)
                        .map(|(p, q)| if p + q > 0.0 { (p - q).powi(2) / (p + q) } else { 0.0 })
                        .sum()
                })
                .collect()
        })
        .collect()
}

/// Inverse of a symmetric positive-definite matrix by Cholesky (n is the number of training images; the
/// classifier needs the whole inverse for the exact leave-one-out residuals).
fn spd_inverse(m: &[Vec<f64>]) -> Option<Vec<Vec<f64>>> {
    let n = m.len();
    let mut l = vec![vec![0.0; n]; n];
    for i in 0..n {
        for j in 0..=i {
            let s: f64 = (0..j).map(|k| l[i][k] * l[j][k]).sum();
            if i == j {
                let d = m[i][i] - s;
                if d <= 0.0 {
                    return None;
                }
                l[i][i] = d.sqrt();
            } else {
                l[i][j] = (m[i][j] - s) / l[j][j];
            }
        }
    }
    // L⁻¹ column by column, then A⁻¹ = L⁻ᵀ L⁻¹.
    let mut li = vec![vec![0.0; n]; n];
    for c in 0..n {
        for i in c..n {
            let s: f64 = (c..i).map(|k| l[i][k] * li[k][c]).sum();
            li[i][c] = if i == c { 1.0 / l[i][i] } else { -s / l[i][i] };
        }
    }
    let inv: Vec<Vec<f64>> = (0..n)
        .into_par_iter()
        .map(|i| (0..n).map(|j| (i.max(j)..n).map(|k| li[k][i] * li[k][j]).sum()).collect())
        .collect();
    Some(inv)
}

/// One component's classifier: kernel ridge regression onto ±1 per sub-category (one-vs-rest), each
/// category's probability the sum of its sub-categories'.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ComponentClassifier {
    train: Vec<Vec<f64>>,
    /// The training images' sub-categories (kept so that [`ObjectModels::revise`] can refit with new
    /// images; empty in models written before it existed).
    #[serde(default)]
    labels: Vec<usize>,
    /// The category of each sub-category (each column of `alpha`); empty: one sub-category per category,
    /// as in models written before sub-categories existed.
    #[serde(default)]
    groups: Vec<usize>,
    gamma: f64,
    alpha: Vec<Vec<f64>>,
    /// The chosen ridge.
    pub ridge: f64,
    /// The softmax temperature fitted on the leave-one-out scores.
    pub temperature: f64,
    /// Leave-one-out accuracy on the training images (categories).
    pub loo_accuracy: f64,
    /// Leave-one-out category probabilities of the training images (for learning the merge's weights).
    pub loo_probabilities: Vec<Vec<f64>>,
}

/// Sub-category probabilities summed into category probabilities.
fn grouped(p: Vec<f64>, groups: &[usize], classes: usize) -> Vec<f64> {
    if groups.is_empty() {
        return p;
    }
    let mut out = vec![0.0; classes];
    for (v, &g) in p.into_iter().zip(groups) {
        out[g] += v;
    }
    out
}

/// The kernel system of one component's training images, inverted once per ridge, so that different
/// targets (sub-category splits) are cheap to try: the leave-one-out residual of image i is α_i / inv_ii.
struct Gram {
    gamma: f64,
    inverses: Vec<(f64, Vec<Vec<f64>>)>,
}

/// A kernel ridge solution for one set of targets.
struct Solved {
    loo_accuracy: f64,
    ridge: f64,
    alpha: Vec<Vec<f64>>,
    temperature: f64,
    /// Leave-one-out category probabilities.
    loo: Vec<Vec<f64>>,
    /// Their log-likelihood of the true categories.
    log_likelihood: f64,
}

impl Gram {
    fn new(x: &[Vec<f64>], ridges: &[f64]) -> Self {
        let n = x.len();
        // The kernel exp(−γ χ²) with γ = 1 / the mean χ² distance between training images.
        let dist = chi2_distances(x, x);
        let mean = dist.iter().flatten().sum::<f64>() / (n * n).max(1) as f64;
        let gamma = 1.0 / mean.max(1e-12);
        let d: Vec<Vec<f64>> =
            dist.into_iter().map(|r| r.into_iter().map(|v| (-gamma * v).exp()).collect()).collect();
        let inverses = ridges
            .iter()
            .filter_map(|&ridge| {
                let mut m = d.clone();
                for (i, row) in m.iter_mut().enumerate() {
                    row[i] += ridge;
                }
                spd_inverse(&m).map(|inv| (ridge, inv))
            })
            .collect();
        Gram { gamma, inverses }
    }

    /// Solves for sub-category targets `y` (column indices), `groups` mapping columns to categories (empty:
    /// columns are categories): the ridge with the best leave-one-out category accuracy, then the
    /// temperature with the best leave-one-out log-likelihood.
    fn solve(&self, y: &[usize], groups: &[usize], classes: usize) -> Option<Solved> {
        let n = y.len();
        let columns = if groups.is_empty() { classes } else { groups.len() };
        let class_of = |col: usize| if groups.is_empty() { col } else { groups[col] };
        let targets: Vec<Vec<f64>> =
            (0..n).map(|i| (0..columns).map(|c| if y[i] == c { 1.0 } else { -1.0 }).collect()).collect();
        // (leave-one-out accuracy, ridge, α, leave-one-out scores) of the best ridge so far.
        type Fit = (f64, f64, Vec<Vec<f64>>, Vec<Vec<f64>>);
        let mut best: Option<Fit> = None;
        for (ridge, inv) in &self.inverses {
            let alpha: Vec<Vec<f64>> = (0..n)
                .into_par_iter()
                .map(|i| (0..columns).map(|c| (0..n).map(|k| inv[i][k] * targets[k][c]).sum()).collect())
                .collect();
            let loo: Vec<Vec<f64>> = (0..n)
                .map(|i| (0..columns).map(|c| targets[i][c] - alpha[i][c] / inv[i][i]).collect())
                .collect();
            let acc = (0..n)
                .filter(|&i| {
                    (0..columns).max_by(|&a, &b| loo[i][a].total_cmp(&loo[i][b])).map(class_of)
                        == Some(class_of(y[i]))
                })
                .count() as f64
                / n as f64;
            if best.as_ref().is_none_or(|b| acc > b.0) {
                best = Some((acc, *ridge, alpha, loo));
            }
        }
        let (loo_accuracy, ridge, alpha, scores) = best?;
        let probs = |t: f64| -> Vec<Vec<f64>> {
            scores.iter().map(|s| grouped(softmax(s, t), groups, classes)).collect()
        };
        let ll = |p: &[Vec<f64>]| (0..n).map(|i| p[i][class_of(y[i])].max(1e-12).ln()).sum::<f64>();
        // Temperature: maximise the leave-one-out log-likelihood over a grid.
        let (temperature, loo, log_likelihood) = [0.05, 0.1, 0.2, 0.3, 0.5, 0.8, 1.2, 2.0]
            .into_iter()
            .map(|t| {
                let p = probs(t);
                let l = ll(&p);
                (t, p, l)
            })
            .max_by(|a, b| a.2.total_cmp(&b.2))?;
        Some(Solved { loo_accuracy, ridge, alpha, temperature, loo, log_likelihood })
    }
}

impl ComponentClassifier {
    /// Fits on `x` with class indices `y` of `classes` classes (one sub-category per class).
    pub fn fit(x: &[Vec<f64>], y: &[usize], classes: usize, ridges: &[f64]) -> Result<Self> {
        Self::fit_grouped(x, y, &[], classes, ridges)
    }

    /// Fits on `x` with sub-category indices `y`; `groups[s]` is sub-category s's class (empty: the
    /// sub-categories are the classes).
    pub fn fit_grouped(
        x: &[Vec<f64>],
        y: &[usize],
        groups: &[usize],
        classes: usize,
        ridges: &[f64],
    ) -> Result<Self> {
        Self::fit_with(x, Gram::new(x, ridges), y, groups, classes)
    }

    /// [`ComponentClassifier::fit_grouped`] with the kernel system of `x` already inverted.
    fn fit_with(x: &[Vec<f64>], gram: Gram, y: &[usize], groups: &[usize], classes: usize) -> Result<Self> {
        let columns = if groups.is_empty() { classes } else { groups.len() };
        if x.len() != y.len() || y.iter().any(|&s| s >= columns) || groups.iter().any(|&g| g >= classes) {
            return Err(param(
                "y",
                format!("{} labels for {} images, {columns} sub-categories", y.len(), x.len()),
            ));
        }
        let s = gram
            .solve(y, groups, classes)
            .ok_or_else(|| param("ridges", "no ridge gave a positive-definite system"))?;
        Ok(ComponentClassifier {
            train: x.to_vec(),
            labels: y.to_vec(),
            groups: groups.to_vec(),
            gamma: gram.gamma,
            alpha: s.alpha,
            ridge: s.ridge,
            temperature: s.temperature,
            loo_accuracy: s.loo_accuracy,
            loo_probabilities: s.loo,
        })
    }

    /// Its number of categories.
    fn classes(&self) -> usize {
        if self.groups.is_empty() {
            self.alpha.first().map_or(0, Vec::len)
        } else {
            self.groups.iter().max().map_or(0, |g| g + 1)
        }
    }

    /// Category probabilities for each of `x`.
    pub fn probabilities(&self, x: &[Vec<f64>]) -> Vec<Vec<f64>> {
        let k: Vec<Vec<f64>> = chi2_distances(x, &self.train)
            .into_iter()
            .map(|r| r.into_iter().map(|v| (-self.gamma * v).exp()).collect())
            .collect();
        let columns = self.alpha.first().map_or(0, Vec::len);
        let classes = self.classes();
        k.iter()
            .map(|row| {
                let s: Vec<f64> = (0..columns)
                    .map(|c| row.iter().zip(&self.alpha).map(|(kv, a)| kv * a[c]).sum())
                    .collect();
                grouped(softmax(&s, self.temperature), &self.groups, classes)
            })
            .collect()
    }
}

/// The sub-categories of the object models: several per category where splitting a category's training
/// images (k-means on their keypoint layouts) makes its images better told apart from the others
/// (leave-one-out log-likelihood of the keypoint-layout classifier), one elsewhere.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Subcategories {
    /// Per sub-category, its category.
    pub classes: Vec<usize>,
    /// Per sub-category, the centre of its images in the clustering space (square-rooted layout vectors);
    /// new images of a category join its nearest sub-category.
    pub centres: Vec<Vec<f32>>,
    /// Per sub-category, its training images.
    pub images: Vec<usize>,
}

impl Subcategories {
    /// Sub-categories per category.
    pub fn per_class(&self, classes: usize) -> Vec<usize> {
        let mut n = vec![0; classes];
        for &c in &self.classes {
            if c < classes {
                n[c] += 1;
            }
        }
        n
    }

    /// The sub-category of an image of class `class` with features `f` (its category's nearest centre).
    fn of(&self, class: usize, f: &Features) -> Option<usize> {
        let p = cluster_point(f);
        self.classes
            .iter()
            .enumerate()
            .filter(|(_, c)| **c == class)
            .min_by(|a, b| sq_dist(&self.centres[a.0], &p).total_cmp(&sq_dist(&self.centres[b.0], &p)))
            .map(|(s, _)| s)
    }
}

/// The component whose vectors sub-categories are found from: the keypoint layout (what is where).
const SUBCATEGORY_COMPONENT: usize = 1;

fn cluster_point(f: &Features) -> Vec<f32> {
    f.components[SUBCATEGORY_COMPONENT].iter().map(|v| v.max(0.0).sqrt() as f32).collect()
}

fn sq_dist(a: &[f32], b: &[f32]) -> f32 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum()
}

/// Per sub-category: its category and its training images.
type Members = Vec<(usize, Vec<usize>)>;

/// Chooses each category's sub-categories greedily, category by category: k = 2..=max clusters of its
/// images, kept when every cluster has `min_subcategory_images` images and the keypoint-layout
/// classifier's leave-one-out log-likelihood rises. Returns them with every image's sub-category, and the
/// keypoint-layout kernel system when it was built (its classifier reuses it).
fn choose_subcategories(
    features: &[Features],
    y: &[usize],
    classes: usize,
    params: &ObjectParams,
) -> (Subcategories, Vec<usize>, Option<Gram>) {
    let points: Vec<Vec<f32>> = features.iter().map(cluster_point).collect();
    let mean_of = |idx: &[usize]| -> Vec<f32> {
        let dim = points.first().map_or(0, Vec::len);
        let mut m = vec![0.0f32; dim];
        for &i in idx {
            for (a, b) in m.iter_mut().zip(&points[i]) {
                *a += b;
            }
        }
        m.iter().map(|v| v / idx.len().max(1) as f32).collect()
    };
    // Start: one sub-category per category.
    let mut members: Members =
        (0..classes).map(|c| (c, (0..y.len()).filter(|&i| y[i] == c).collect())).collect();
    let labels_of = |members: &[(usize, Vec<usize>)]| -> (Vec<usize>, Vec<usize>) {
        let mut sub = vec![0; y.len()];
        for (s, (_, idx)) in members.iter().enumerate() {
            for &i in idx {
                sub[i] = s;
            }
        }
        (sub, members.iter().map(|m| m.0).collect())
    };
    let mut layout_gram = None;
    if params.max_subcategories > 1 {
        let x: Vec<Vec<f64>> = features.iter().map(|f| f.components[SUBCATEGORY_COMPONENT].clone()).collect();
        let gram = Gram::new(&x, &params.ridges);
        let score = |members: &[(usize, Vec<usize>)]| {
            let (sub, groups) = labels_of(members);
            gram.solve(&sub, &groups, classes).map_or(f64::NEG_INFINITY, |s| s.log_likelihood)
        };
        let mut current = score(&members);
        for c in 0..classes {
            let Some(at) = members.iter().position(|m| m.0 == c) else { continue };
            let idx = members[at].1.clone();
            let mut best: Option<(f64, Members)> = None;
            for k in 2..=params.max_subcategories {
                if idx.len() < k * params.min_subcategory_images {
                    break;
                }
                let pts: Vec<Vec<f32>> = idx.iter().map(|&i| points[i].clone()).collect();
                let centres = kmeans(&pts, k, params.kmeans_iterations, params.seed + 100 + c as u64);
                let mut split: Vec<Vec<usize>> = vec![Vec::new(); k];
                for (&i, p) in idx.iter().zip(&pts) {
                    split[nearest(&centres, p)].push(i);
                }
                if split.iter().any(|s| s.len() < params.min_subcategory_images) {
                    continue;
                }
                let mut trial = members.clone();
                trial[at].1 = split[0].clone();
                trial.extend(split.into_iter().skip(1).map(|s| (c, s)));
                let sc = score(&trial);
                if sc > current + params.min_subcategory_gain && best.as_ref().is_none_or(|b| sc > b.0) {
                    best = Some((sc, trial));
                }
            }
            if let Some((sc, trial)) = best {
                current = sc;
                members = trial;
            }
        }
        // Sub-categories of one category side by side.
        members.sort_by_key(|m| m.0);
        layout_gram = Some(gram);
    }
    let (sub, _) = labels_of(&members);
    let subs = Subcategories {
        classes: members.iter().map(|m| m.0).collect(),
        centres: members.iter().map(|m| mean_of(&m.1)).collect(),
        images: members.iter().map(|m| m.1.len()).collect(),
    };
    (subs, sub, layout_gram)
}

/// The learned object models: vocabularies and one classifier per component.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ObjectModels {
    /// Class names.
    pub classes: Vec<String>,
    /// The vocabularies.
    pub vocabulary: Vocabulary,
    /// One classifier per component of [`COMPONENTS`].
    pub components: Vec<ComponentClassifier>,
    /// The parameters the models were learned with (images must be prepared the same way).
    pub params: ObjectParams,
    /// Weight of each component's log-probability in the merge, learned from the leave-one-out
    /// probabilities of the training images (the components are not independent: equal weights would count
    /// shared evidence several times).
    pub weights: Vec<f64>,
    /// The sub-categories every component's classifier is trained on (empty in models written before
    /// they existed: one per category).
    #[serde(default)]
    pub subcategories: Subcategories,
}

/// The merge's weights: coordinate ascent over a grid, maximising the leave-one-out log-likelihood of the
/// training labels under the weighted product of the components' leave-one-out probabilities.
fn merge_weights(components: &[ComponentClassifier], y: &[usize]) -> Vec<f64> {
    let n = y.len();
    let k = components.first().and_then(|c| c.loo_probabilities.first()).map_or(0, Vec::len);
    let score = |w: &[f64]| -> f64 {
        (0..n)
            .map(|i| {
                let log: Vec<f64> = (0..k)
                    .map(|c| {
                        components
                            .iter()
                            .zip(w)
                            .map(|(m, wc)| wc * m.loo_probabilities[i][c].max(1e-12).ln())
                            .sum()
                    })
                    .collect();
                softmax(&log, 1.0)[y[i]].max(1e-12).ln()
            })
            .sum()
    };
    let mut w = vec![1.0; components.len()];
    let grid = [0.0, 0.25, 0.5, 1.0, 1.5, 2.0];
    for _ in 0..3 {
        for c in 0..w.len() {
            let mut best = (w[c], score(&w));
            for &g in &grid {
                w[c] = g;
                let s = score(&w);
                if s > best.1 + 1e-9 {
                    best = (g, s);
                }
            }
            w[c] = best.0;
        }
    }
    w
}

/// One image's recognition: per-component and merged class probabilities.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Recognition {
    /// Per component (in [`COMPONENTS`] order), the class probabilities.
    pub components: Vec<Vec<f64>>,
    /// The merged probabilities (product of the components', renormalised).
    pub merged: Vec<f64>,
    /// The majority vote of the components' best classes (ties: the merged order).
    pub vote: usize,
}

impl ObjectModels {
    /// Learns from encoded training images.
    pub fn learn(
        classes: Vec<String>,
        vocabulary: Vocabulary,
        features: &[Features],
        y: &[usize],
        params: &ObjectParams,
    ) -> Result<Self> {
        params.check()?;
        let k = classes.len();
        if features.len() != y.len() || y.iter().any(|&c| c >= k) {
            return Err(param(
                "y",
                format!("{} labels for {} images of {k} classes", y.len(), features.len()),
            ));
        }
        if features.iter().any(|f| f.components.len() != COMPONENTS.len()) {
            return Err(param(
                "features",
                format!("each image needs {} component vectors", COMPONENTS.len()),
            ));
        }
        let (subcategories, sub, mut layout_gram) = choose_subcategories(features, y, k, params);
        let components = (0..COMPONENTS.len())
            .map(|c| {
                let x: Vec<Vec<f64>> = features.iter().map(|f| f.components[c].clone()).collect();
                let gram = if c == SUBCATEGORY_COMPONENT { layout_gram.take() } else { None }
                    .unwrap_or_else(|| Gram::new(&x, &params.ridges));
                ComponentClassifier::fit_with(&x, gram, &sub, &subcategories.classes, k)
            })
            .collect::<Result<Vec<ComponentClassifier>>>()?;
        let weights = merge_weights(&components, y);
        Ok(ObjectModels { classes, vocabulary, components, params: params.clone(), weights, subcategories })
    }

    /// Revises the models with new labelled images (encoded with these models' vocabulary, which stays):
    /// each component's classifier is refitted on its training images and the new ones (the ridge and the
    /// temperature chosen again by leave-one-out), and the merge weights are learned again. The old images'
    /// pixels are not needed: their encoded features are part of the models.
    pub fn revise(&mut self, features: &[Features], y: &[usize]) -> Result<()> {
        let k = self.classes.len();
        if features.len() != y.len() {
            return Err(param("y", format!("{} labels for {} images", y.len(), features.len())));
        }
        if let Some(bad) = y.iter().find(|&&c| c >= k) {
            return Err(param("y", format!("class {bad}; the models have {k} classes")));
        }
        if features.iter().any(|f| f.components.len() != COMPONENTS.len())
            || self.components.len() != COMPONENTS.len()
        {
            return Err(param(
                "features",
                format!("each image needs {} component vectors", COMPONENTS.len()),
            ));
        }
        if self.components.iter().any(|c| c.labels.len() != c.train.len()) {
            return Err(param(
                "models",
                "these models were written without their training labels; learn them again to revise them",
            ));
        }
        // New images join their category's nearest sub-category (models without sub-categories: the
        // category itself).
        let subs = &self.subcategories;
        let new_sub: Vec<usize> = if subs.classes.is_empty() {
            y.to_vec()
        } else {
            features.iter().zip(y).map(|(f, &c)| subs.of(c, f).unwrap_or(c)).collect()
        };
        let groups = subs.classes.clone();
        let components = (0..COMPONENTS.len())
            .map(|c| {
                let old = &self.components[c];
                let mut x = old.train.clone();
                x.extend(features.iter().map(|f| f.components[c].clone()));
                let mut labels = old.labels.clone();
                labels.extend_from_slice(&new_sub);
                ComponentClassifier::fit_grouped(&x, &labels, &groups, k, &self.params.ridges)
            })
            .collect::<Result<Vec<ComponentClassifier>>>()?;
        let class_labels: Vec<usize> = components
            .first()
            .map(|c| c.labels.iter().map(|&s| if groups.is_empty() { s } else { groups[s] }).collect())
            .unwrap_or_default();
        self.weights = merge_weights(&components, &class_labels);
        // Each sub-category's centre becomes the mean of its old and new images.
        let subs = &mut self.subcategories;
        for s in 0..subs.classes.len() {
            let joined: Vec<Vec<f32>> = features
                .iter()
                .zip(&new_sub)
                .filter(|(_, x)| **x == s)
                .map(|(f, _)| cluster_point(f))
                .collect();
            if joined.is_empty() {
                continue;
            }
            let (old, total) = (subs.images[s] as f32, (subs.images[s] + joined.len()) as f32);
            for (d, c) in subs.centres[s].iter_mut().enumerate() {
                *c = (*c * old + joined.iter().map(|p| p[d]).sum::<f32>()) / total;
            }
            subs.images[s] += joined.len();
        }
        self.components = components;
        Ok(())
    }

    /// Recognises one image file with every component.
    pub fn recognise_file(&self, path: &Path) -> Result<Recognition> {
        let raw = raw_features(path, &self.params)?;
        let all: Vec<usize> = (0..COMPONENTS.len()).collect();
        self.recognise(&[self.vocabulary.encode(&raw)], &all)
            .pop()
            .ok_or_else(|| param("image", "nothing was recognised"))
    }

    /// Writes the models as JSON (format tag and version first).
    pub fn write(&self, path: &Path) -> Result<()> {
        let file = serde_json::json!({ "format": OBJECT_MODELS_FORMAT, "version": 1, "models": self });
        std::fs::write(path, file.to_string()).map_err(|e| Error::Io { path: path.to_path_buf(), source: e })
    }

    /// Reads models written by [`ObjectModels::write`]; errors give the line and column of what is wrong.
    pub fn read(path: &Path) -> Result<Self> {
        let text = crate::data::read_text(path, "object models written by `hri vision learn`")?;
        #[derive(Deserialize)]
        struct File {
            format: String,
            version: u32,
            models: ObjectModels,
        }
        let file: File = serde_json::from_str(&text).map_err(|e| Error::Data {
            path: path.to_path_buf(),
            line: e.line(),
            message: format!(
                "column {}: {e}; expected object models written by `hri vision learn`",
                e.column()
            ),
        })?;
        if file.format != OBJECT_MODELS_FORMAT || file.version != 1 {
            return Err(Error::Data {
                path: path.to_path_buf(),
                line: 1,
                message: format!(
                    "format `{}` version {}; expected `{OBJECT_MODELS_FORMAT}` version 1",
                    file.format, file.version
                ),
            });
        }
        let m = file.models;
        let k = m.classes.len();
        if m.components.len() != COMPONENTS.len() {
            return Err(Error::Data {
                path: path.to_path_buf(),
                line: 0,
                message: format!(
                    "{} components, this version has {} ({}): learn the models again with `hri vision learn`",
                    m.components.len(),
                    COMPONENTS.len(),
                    COMPONENTS.join(", ")
                ),
            });
        }
        let subs = &m.subcategories;
        let columns = if subs.classes.is_empty() { k } else { subs.classes.len() };
        let consistent = m.components.len() == COMPONENTS.len()
            && m.weights.len() == COMPONENTS.len()
            && k >= 2
            && subs.classes.iter().all(|&c| c < k)
            && subs.centres.len() == subs.classes.len()
            && subs.images.len() == subs.classes.len()
            && m.components.iter().all(|c| {
                c.alpha.len() == c.train.len()
                    && c.alpha.iter().all(|a| a.len() == columns)
                    && c.groups == subs.classes
                    && c.labels.iter().all(|&l| l < columns)
            });
        if !consistent {
            return Err(Error::Data {
                path: path.to_path_buf(),
                line: 0,
                message: format!(
                    "{} classes, {} components: the sizes inside do not agree",
                    k,
                    m.components.len()
                ),
            });
        }
        Ok(m)
    }

    /// Recognises encoded images, keeping only the components in `use_components` in the merge.
    pub fn recognise(&self, features: &[Features], use_components: &[usize]) -> Vec<Recognition> {
        let per: Vec<Vec<Vec<f64>>> = (0..COMPONENTS.len())
            .map(|c| {
                let x: Vec<Vec<f64>> = features.iter().map(|f| f.components[c].clone()).collect();
                self.components[c].probabilities(&x)
            })
            .collect();
        let k = self.classes.len();
        (0..features.len())
            .map(|i| {
                let comps: Vec<Vec<f64>> = per.iter().map(|p| p[i].clone()).collect();
                let mut log = vec![0.0f64; k];
                // With every component, the learned weights; with a subset (an ablation), equal ones.
                let all = use_components.len() == COMPONENTS.len();
                for &c in use_components {
                    let w = if all { self.weights[c] } else { 1.0 };
                    for (l, p) in log.iter_mut().zip(&comps[c]) {
                        *l += w * p.max(1e-12).ln();
                    }
                }
                let merged = softmax(&log, 1.0);
                let mut votes = vec![0usize; k];
                for &c in use_components {
                    let best = (0..k).max_by(|&a, &b| comps[c][a].total_cmp(&comps[c][b])).unwrap_or(0);
                    votes[best] += 1;
                }
                let top = votes.iter().copied().max().unwrap_or(0);
                let vote = (0..k)
                    .filter(|&c| votes[c] == top)
                    .max_by(|&a, &b| merged[a].total_cmp(&merged[b]))
                    .unwrap_or(0);
                Recognition { components: comps, merged, vote }
            })
            .collect()
    }
}

#[cfg(test)]
mod revision_tests {
    use super::*;
    use rand::{RngExt, SeedableRng};

    /// Two classes of random histograms, class 1 heavier in the first half of each vector.
    fn images(n: usize, seed: u64) -> (Vec<Features>, Vec<usize>) {
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(seed);
        let y: Vec<usize> = (0..n).map(|i| i % 2).collect();
        let f = y
            .iter()
            .map(|&c| Features {
                components: (0..COMPONENTS.len())
                    .map(|_| {
                        (0..8)
                            .map(|j| rng.random::<f64>() + if c == 1 && j < 4 { 0.8 } else { 0.0 })
                            .collect()
                    })
                    .collect(),
            })
            .collect();
        (f, y)
    }

    #[test]
    fn revising_with_new_images_gives_the_models_learned_from_all_of_them() {
        // With the sub-categories fixed (one per class): learning again re-chooses them, revising keeps them.
        let params = ObjectParams { max_subcategories: 1, ..ObjectParams::default() };
        let vocab = Vocabulary { keypoints: Vec::new(), segments: Vec::new(), coarse: Vec::new() };
        let classes = vec!["a".to_string(), "b".to_string()];
        let (f1, y1) = images(20, 1);
        let (f2, y2) = images(16, 2);
        let mut revised = ObjectModels::learn(classes.clone(), vocab.clone(), &f1, &y1, &params).unwrap();
        revised.revise(&f2, &y2).unwrap();
        let all_f: Vec<Features> = f1.iter().chain(&f2).cloned().collect();
        let all_y: Vec<usize> = y1.iter().chain(&y2).copied().collect();
        let at_once = ObjectModels::learn(classes, vocab, &all_f, &all_y, &params).unwrap();
        assert_eq!(revised.components, at_once.components);
        assert_eq!(revised.weights, at_once.weights);
        assert_eq!(revised.subcategories.classes, at_once.subcategories.classes);
        assert_eq!(revised.subcategories.images, at_once.subcategories.images);
        for (a, b) in revised.subcategories.centres.iter().zip(&at_once.subcategories.centres) {
            assert!(a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-5), "{a:?} vs {b:?}");
        }
        let e = revised.revise(&f2, &[0]).unwrap_err().to_string();
        assert!(e.contains("1 labels for 16 images"), "{e}");
        let e = revised.revise(&f2[..1], &[2]).unwrap_err().to_string();
        assert!(e.contains("class 2"), "{e}");
        let mut old = at_once.clone();
        old.components.iter_mut().for_each(|c| c.labels.clear());
        let e = old.revise(&f2, &y2).unwrap_err().to_string();
        assert!(e.contains("learn them again"), "{e}");
        let bad = ObjectParams { max_subcategories: 0, ..ObjectParams::default() };
        let vocab = Vocabulary { keypoints: Vec::new(), segments: Vec::new(), coarse: Vec::new() };
        let e = ObjectModels::learn(vec!["a".into(), "b".into()], vocab.clone(), &f1, &y1, &bad).unwrap_err();
        assert!(e.to_string().contains("max_subcategories"), "{e}");
        let short = vec![Features { components: vec![vec![1.0]] }; 2];
        let e =
            ObjectModels::learn(vec!["a".into(), "b".into()], vocab, &short, &[0, 1], &params).unwrap_err();
        assert!(e.to_string().contains("component vectors"), "{e}");
    }

    /// Class 1 in two kinds at either end of an axis, class 0 between them, with noise that makes them
    /// overlap: one smooth score for class 1 has to rise at both ends, two sub-categories each rise at one.
    fn two_kinds(n: usize, seed: u64) -> (Vec<Features>, Vec<usize>) {
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(seed);
        let y: Vec<usize> = (0..n).map(|i| i % 2).collect();
        let f = (0..n)
            .map(|i| {
                let centre = match (y[i], (i / 2) % 2) {
                    (0, _) => 0.5,
                    (_, 0) => 0.15,
                    _ => 0.85,
                };
                Features {
                    components: (0..COMPONENTS.len())
                        .map(|_| {
                            let a: f64 = (centre + 0.8 * (rng.random::<f64>() - 0.5)).clamp(0.0, 1.0);
                            vec![a, 1.0 - a]
                        })
                        .collect(),
                }
            })
            .collect();
        (f, y)
    }

    #[test]
    fn segments_know_their_neighbours_and_places_and_keypoints_their_connections() {
        // Left half red, right half blue: two segments side by side, sharing the whole boundary.
        let (w, h) = (60, 40);
        let pixels = (0..w * h).map(|i| if i % w < w / 2 { [200, 30, 30] } else { [30, 30, 200] }).collect();
        let frame = Frame { width: w, height: h, pixels };
        let d = describe_segments(&frame, &lab_of(&frame)).unwrap();
        // Smoothing leaves thin strips of blended colour along the edge; the two halves are the big ones.
        let mut by_size: Vec<usize> = (0..d.parts.len()).collect();
        by_size.sort_by(|a, b| d.parts[*b].1.total_cmp(&d.parts[*a].1));
        let mut xs: Vec<f64> = by_size[..2].iter().map(|&i| d.centres[i][0]).collect();
        xs.sort_by(f64::total_cmp);
        assert!((xs[0] - 0.25).abs() < 0.05 && (xs[1] - 0.75).abs() < 0.05, "{:?}", d.centres);
        assert!(d.centres.iter().all(|c| (c[1] - 0.5).abs() < 1e-9));
        assert!(d.adjacency.iter().all(|&(a, b, _)| a < b && b < d.parts.len()));
        assert!((d.adjacency.iter().map(|p| p.2).sum::<f64>() - 1.0).abs() < 1e-9);
        // Encoding: the pair of types is one neighbourhood bin; each type sits in its own column of places.
        let vocab = Vocabulary {
            keypoints: vec![vec![0.0; 128], vec![1.0; 128]],
            segments: vec![vec![50.0, 60.0, 40.0], vec![30.0, 60.0, -90.0]],
            coarse: vec![0, 1],
        };
        let raw = RawFeatures {
            // Three descriptors in a row on the grid, of words 0, 1, 1.
            descriptors: vec![
                (vec![0.0; 128], [0.1, 0.5]),
                (vec![1.0; 128], [0.5, 0.5]),
                (vec![1.0; 128], [0.9, 0.5]),
            ],
            grid: vec![[0, 0], [1, 0], [2, 0]],
            hsv: vec![1.0],
            colour_stats: vec![1.0],
            segments: d.parts.clone(),
            segment_centres: d.centres.clone(),
            segment_adjacency: d.adjacency.clone(),
        };
        let f = vocab.encode(&raw);
        assert_eq!(f.components.len(), COMPONENTS.len());
        let nonzero = |v: &[f64]| v.iter().filter(|x| **x > 0.0).count();
        // Connections: (0,1) once and (1,1) once.
        assert_eq!(nonzero(&f.components[5]), 2);
        assert!((f.components[5].iter().sum::<f64>() - 1.0).abs() < 1e-9);
        // Neighbouring pairs of segment types, and parts in the left and right columns of places only.
        assert!(nonzero(&f.components[6]) >= 1);
        let t = vocab.segments.len();
        let placed: Vec<usize> =
            (0..9 * t).filter(|&i| f.components[7][i] > 0.0).map(|i| (i / t) % 3).collect();
        assert!(placed.contains(&0) && placed.contains(&2), "{placed:?}");
    }

    #[test]
    fn a_category_is_split_only_on_evidence_and_its_sub_categories_follow_its_kinds() {
        let vocab = Vocabulary { keypoints: Vec::new(), segments: Vec::new(), coarse: Vec::new() };
        let classes = vec!["between".to_string(), "two kinds".to_string()];
        // Classes already told apart leave nothing for a split to gain: one model each.
        let (e, z) = images(40, 1);
        let params = ObjectParams { min_subcategory_images: 6, ..ObjectParams::default() };
        let models = ObjectModels::learn(classes.clone(), vocab.clone(), &e, &z, &params).unwrap();
        assert_eq!(models.subcategories.per_class(2), vec![1, 1]);
        let (f, y) = two_kinds(120, 3);
        // Split whenever the clusters are large enough: class 1's sub-categories are its two kinds.
        let params = ObjectParams {
            max_subcategories: 2,
            min_subcategory_images: 6,
            min_subcategory_gain: -1e9,
            ..ObjectParams::default()
        };
        let mut models = ObjectModels::learn(classes, vocab, &f, &y, &params).unwrap();
        let subs = models.subcategories.clone();
        assert_eq!(subs.per_class(2), vec![2, 2], "{subs:?}");
        let of = |i: usize| subs.of(1, &f[i]).unwrap();
        for kind in 0..2 {
            let members: Vec<usize> = (0..120).filter(|&i| y[i] == 1 && (i / 2) % 2 == kind).collect();
            let first = of(members[0]);
            let same = members.iter().filter(|&&i| of(i) == first).count();
            // The kinds overlap (noise of width 0.8 around 0.15 and 0.85): most, not all, go together.
            assert!(same * 10 >= members.len() * 8, "kind {kind}: {same} of {}", members.len());
        }
        assert_ne!(of(1), of(3));
        // Probabilities are over the categories, summing to one.
        let p = models.recognise(&f[..4], &[0, 1, 2, 3, 4]);
        assert!(p.iter().all(|r| r.merged.len() == 2 && (r.merged.iter().sum::<f64>() - 1.0).abs() < 1e-9));
        // Revising keeps the sub-categories and counts the new images in their own.
        let (g, z) = two_kinds(8, 4);
        models.revise(&g, &z).unwrap();
        assert_eq!(models.subcategories.classes, subs.classes);
        assert_eq!(models.subcategories.images.iter().sum::<usize>(), 128);
        // A models file with sub-categories round-trips; one whose sizes disagree is refused.
        let dir = std::env::temp_dir().join(format!("hri-subcat-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("models.json");
        models.write(&path).unwrap();
        assert_eq!(ObjectModels::read(&path).unwrap(), models);
        let mut bad = models.clone();
        bad.subcategories.classes.pop();
        bad.write(&path).unwrap();
        assert!(ObjectModels::read(&path).unwrap_err().to_string().contains("do not agree"));
    }
}
