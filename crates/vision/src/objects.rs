//! Layered object models for recognition ([`ObjectModels`]) and VISION.md's protocol T1 on caltech101-10
//! ([`crate::t1::T1::run`]).
//!
//! Layer 1 components describe an image on their own: `keypoints` (dense RootSIFT-like gradient descriptors
//! quantised against a learned vocabulary), `colour` (an HSV histogram) and `segments` (Felzenszwalb
//! segments described by their mean colour, quantised into a vocabulary of segment types). Layer 2 adds the
//! relative spatial arrangement of the keypoints (a 2x2 spatial pyramid over the keypoint words) and
//! second-order colour statistics (the colour covariance). Each component is a kernel classifier (kernel
//! ridge regression with the χ² kernel, one-vs-rest, the ridge chosen by exact leave-one-out on the training
//! images) whose scores are turned into class probabilities by a softmax with a temperature fitted on the
//! leave-one-out scores; the components' evidence is merged by summing their log-probabilities (a naive-Bayes
//! merge), and the result keeps each component's probabilities so that they can be shown side by side.
//!
//! Images are resized to a fixed long side first: size, aspect and greyness are never features.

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
        }
    }
}

const OBJECT_MODELS_FORMAT: &str = "hri-vision object models";

/// The components, in the order of [`Features::components`].
pub const COMPONENTS: [&str; 5] = ["keypoints", "keypoint_layout", "colour", "colour_covariance", "segments"];

/// What an image gives the components (before the vocabularies).
#[derive(Clone, Debug)]
pub struct RawFeatures {
    /// RootSIFT descriptors with their positions (fractions of width and height).
    pub descriptors: Vec<(Vec<f32>, [f32; 2])>,
    /// The HSV histogram (8 x 4 x 4), normalised.
    pub hsv: Vec<f64>,
    /// Colour covariance: the 6 distinct entries of the Lab covariance and the 3 means, as a non-negative
    /// histogram-like vector.
    pub colour_stats: Vec<f64>,
    /// Segments: mean Lab colour and relative size.
    pub segments: Vec<([f64; 3], f64)>,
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
fn dense_descriptors(frame: &Frame, step: usize, patch: usize) -> Vec<(Vec<f32>, [f32; 2])> {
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
                out.push((d, [(x0 as f32 + c) / w as f32, (y0 as f32 + c) / h as f32]));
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

fn segment_colours(frame: &Frame, lab: &[[f64; 3]]) -> Result<Vec<([f64; 3], f64)>> {
    let seg = felzenszwalb(frame, &SegmentParams { scale: 200.0, sigma: 0.8, min_size: 30 })?;
    let n = lab.len().max(1) as f64;
    let mut sums = vec![([0.0f64; 3], 0usize); seg.count];
    for (l, p) in seg.labels.iter().zip(lab) {
        let s = &mut sums[*l as usize];
        for c in 0..3 {
            s.0[c] += p[c];
        }
        s.1 += 1;
    }
    Ok(sums.into_iter().filter(|s| s.1 > 0).map(|(m, k)| (m.map(|v| v / k as f64), k as f64 / n)).collect())
}

/// Reads an image and brings it to the models' fixed long side.
pub fn prepare(path: &Path, params: &ObjectParams) -> Result<Frame> {
    Ok(resize(&Frame::read(path)?, params.long_side))
}

/// Computes what every component needs from one image.
pub fn raw_features(path: &Path, params: &ObjectParams) -> Result<RawFeatures> {
    let frame = prepare(path, params)?;
    let lab = lab_of(&frame);
    Ok(RawFeatures {
        descriptors: dense_descriptors(&frame, params.step, params.patch),
        hsv: hsv_histogram(&frame),
        colour_stats: colour_statistics(&lab),
        segments: segment_colours(&frame, &lab)?,
    })
}

/// Seconds to compute component `c`'s own input from a prepared frame (what running that operator alone
/// costs before its classifier; the two keypoint components share their descriptors).
pub fn component_extraction_seconds(frame: &Frame, c: usize, params: &ObjectParams) -> Result<f64> {
    let t = std::time::Instant::now();
    match COMPONENTS.get(c).copied() {
        Some("keypoints" | "keypoint_layout") => {
            std::hint::black_box(dense_descriptors(frame, params.step, params.patch));
        }
        Some("colour") => {
            std::hint::black_box(hsv_histogram(frame));
        }
        Some("colour_covariance") => {
            std::hint::black_box(colour_statistics(&lab_of(frame)));
        }
        Some("segments") => {
            std::hint::black_box(segment_colours(frame, &lab_of(frame))?);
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
        Vocabulary {
            keypoints: kmeans(&sample, params.words, params.kmeans_iterations, params.seed),
            segments: kmeans(&segs, params.segment_words, params.kmeans_iterations, params.seed + 1),
        }
    }

    /// The component vectors of one image.
    pub fn encode(&self, r: &RawFeatures) -> Features {
        let k = self.keypoints.len();
        let mut bow = vec![0.0f64; k];
        let mut layout = vec![0.0f64; 4 * k];
        for (d, pos) in &r.descriptors {
            let word = nearest(&self.keypoints, d);
            bow[word] += 1.0;
            let quad = usize::from(pos[0] >= 0.5) + 2 * usize::from(pos[1] >= 0.5);
            layout[quad * k + word] += 1.0;
        }
        let norm = |v: &mut Vec<f64>| {
            let s: f64 = v.iter().sum();
            if s > 0.0 {
                v.iter_mut().for_each(|x| *x /= s);
            }
        };
        norm(&mut bow);
        norm(&mut layout);
        let mut segs = vec![0.0f64; self.segments.len()];
        for (m, size) in &r.segments {
            let p: Vec<f32> = m.iter().map(|v| *v as f32).collect();
            segs[nearest(&self.segments, &p)] += size.sqrt();
        }
        norm(&mut segs);
        Features { components: vec![bow, layout, r.hsv.clone(), r.colour_stats.clone(), segs] }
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

/// One component's classifier: kernel ridge regression onto ±1 per class.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ComponentClassifier {
    train: Vec<Vec<f64>>,
    /// The training images' classes (kept so that [`ObjectModels::revise`] can refit with new images;
    /// empty in models written before it existed).
    #[serde(default)]
    labels: Vec<usize>,
    gamma: f64,
    alpha: Vec<Vec<f64>>,
    /// The chosen ridge.
    pub ridge: f64,
    /// The softmax temperature fitted on the leave-one-out scores.
    pub temperature: f64,
    /// Leave-one-out accuracy on the training images.
    pub loo_accuracy: f64,
    /// Leave-one-out class probabilities of the training images (for learning the merge's weights).
    pub loo_probabilities: Vec<Vec<f64>>,
}

fn softmax(v: &[f64], t: f64) -> Vec<f64> {
    let top = v.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let e: Vec<f64> = v.iter().map(|x| ((x - top) / t).exp()).collect();
    let z: f64 = e.iter().sum();
    e.into_iter().map(|x| x / z).collect()
}

impl ComponentClassifier {
    /// Fits on `x` with class indices `y` of `classes` classes.
    pub fn fit(x: &[Vec<f64>], y: &[usize], classes: usize, ridges: &[f64]) -> Result<Self> {
        let n = x.len();
        // The kernel exp(−γ χ²) with γ = 1 / the mean χ² distance between training images.
        let dist = chi2_distances(x, x);
        let mean = dist.iter().flatten().sum::<f64>() / (n * n).max(1) as f64;
        let gamma = 1.0 / mean.max(1e-12);
        let d: Vec<Vec<f64>> =
            dist.into_iter().map(|r| r.into_iter().map(|v| (-gamma * v).exp()).collect()).collect();
        let targets: Vec<Vec<f64>> =
            (0..n).map(|i| (0..classes).map(|c| if y[i] == c { 1.0 } else { -1.0 }).collect()).collect();
        // (leave-one-out accuracy, ridge, α, leave-one-out scores) of the best ridge so far.
        type Fit = (f64, f64, Vec<Vec<f64>>, Vec<Vec<f64>>);
        let mut best: Option<Fit> = None;
        for &ridge in ridges {
            let mut m = d.clone();
            for (i, row) in m.iter_mut().enumerate() {
                row[i] += ridge;
            }
            let Some(inv) = spd_inverse(&m) else { continue };
            // α = (K + λI)⁻¹ Y; leave-one-out residual of i: α_i / inv_ii.
            let alpha: Vec<Vec<f64>> = (0..n)
                .map(|i| (0..classes).map(|c| (0..n).map(|k| inv[i][k] * targets[k][c]).sum()).collect())
                .collect();
            let loo: Vec<Vec<f64>> = (0..n)
                .map(|i| (0..classes).map(|c| targets[i][c] - alpha[i][c] / inv[i][i]).collect())
                .collect();
            let acc = (0..n)
                .filter(|&i| (0..classes).max_by(|&a, &b| loo[i][a].total_cmp(&loo[i][b])) == Some(y[i]))
                .count() as f64
                / n as f64;
            if best.as_ref().is_none_or(|b| acc > b.0) {
                best = Some((acc, ridge, alpha, loo));
            }
        }
        let (loo_accuracy, ridge, alpha, loo) =
            best.ok_or_else(|| param("ridges", "no ridge gave a positive-definite system"))?;
        // Temperature: maximise the leave-one-out log-likelihood over a grid.
        let temperature = [0.05, 0.1, 0.2, 0.3, 0.5, 0.8, 1.2, 2.0]
            .into_iter()
            .max_by(|&a, &b| {
                let ll = |t: f64| (0..n).map(|i| softmax(&loo[i], t)[y[i]].max(1e-12).ln()).sum::<f64>();
                ll(a).total_cmp(&ll(b))
            })
            .unwrap_or(0.3);
        let loo_probabilities = (0..n).map(|i| softmax(&loo[i], temperature)).collect();
        Ok(ComponentClassifier {
            train: x.to_vec(),
            labels: y.to_vec(),
            gamma,
            alpha,
            ridge,
            temperature,
            loo_accuracy,
            loo_probabilities,
        })
    }

    /// Class probabilities for each of `x`.
    pub fn probabilities(&self, x: &[Vec<f64>]) -> Vec<Vec<f64>> {
        let k: Vec<Vec<f64>> = chi2_distances(x, &self.train)
            .into_iter()
            .map(|r| r.into_iter().map(|v| (-self.gamma * v).exp()).collect())
            .collect();
        let classes = self.alpha.first().map_or(0, Vec::len);
        k.iter()
            .map(|row| {
                let s: Vec<f64> = (0..classes)
                    .map(|c| row.iter().zip(&self.alpha).map(|(kv, a)| kv * a[c]).sum())
                    .collect();
                softmax(&s, self.temperature)
            })
            .collect()
    }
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
        let components = (0..COMPONENTS.len())
            .map(|c| {
                let x: Vec<Vec<f64>> = features.iter().map(|f| f.components[c].clone()).collect();
                ComponentClassifier::fit(&x, y, classes.len(), &params.ridges)
            })
            .collect::<Result<Vec<ComponentClassifier>>>()?;
        let weights = merge_weights(&components, y);
        Ok(ObjectModels { classes, vocabulary, components, params: params.clone(), weights })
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
        let components = (0..COMPONENTS.len())
            .map(|c| {
                let old = &self.components[c];
                let mut x = old.train.clone();
                x.extend(features.iter().map(|f| f.components[c].clone()));
                let mut labels = old.labels.clone();
                labels.extend_from_slice(y);
                ComponentClassifier::fit(&x, &labels, k, &self.params.ridges)
            })
            .collect::<Result<Vec<ComponentClassifier>>>()?;
        let labels = components.first().map(|c| c.labels.clone()).unwrap_or_default();
        self.weights = merge_weights(&components, &labels);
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
        let consistent = m.components.len() == COMPONENTS.len()
            && m.weights.len() == COMPONENTS.len()
            && k >= 2
            && m.components
                .iter()
                .all(|c| c.alpha.len() == c.train.len() && c.alpha.iter().all(|a| a.len() == k));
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
        let params = ObjectParams::default();
        let vocab = Vocabulary { keypoints: Vec::new(), segments: Vec::new() };
        let classes = vec!["a".to_string(), "b".to_string()];
        let (f1, y1) = images(20, 1);
        let (f2, y2) = images(16, 2);
        let mut revised = ObjectModels::learn(classes.clone(), vocab.clone(), &f1, &y1, &params).unwrap();
        revised.revise(&f2, &y2).unwrap();
        let all_f: Vec<Features> = f1.iter().chain(&f2).cloned().collect();
        let all_y: Vec<usize> = y1.iter().chain(&y2).copied().collect();
        let at_once = ObjectModels::learn(classes, vocab, &all_f, &all_y, &params).unwrap();
        assert_eq!(revised, at_once);
        let e = revised.revise(&f2, &[0]).unwrap_err().to_string();
        assert!(e.contains("1 labels for 16 images"), "{e}");
        let e = revised.revise(&f2[..1], &[2]).unwrap_err().to_string();
        assert!(e.contains("class 2"), "{e}");
        let mut old = at_once.clone();
        old.components.iter_mut().for_each(|c| c.labels.clear());
        let e = old.revise(&f2, &y2).unwrap_err().to_string();
        assert!(e.contains("learn them again"), "{e}");
    }
}
