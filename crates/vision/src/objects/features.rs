//! Per-image features before quantisation ([`RawFeatures`]): dense gradient descriptors with their grid
//! places, the HSV histogram, Lab colour statistics and Felzenszwalb segments with colour, size, centre and
//! adjacency.

use std::path::Path;

use crate::colour::ColourSpace;
use crate::data::Frame;
use crate::error::{Result, param};
use crate::segment::{SegmentParams, felzenszwalb};

use super::{COMPONENTS, ObjectParams};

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

pub(super) fn resize(frame: &Frame, long: u32) -> Frame {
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
pub(super) fn dense_descriptors(
    frame: &Frame,
    step: usize,
    patch: usize,
) -> Vec<(Vec<f32>, [f32; 2], [u32; 2])> {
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

pub(super) fn hsv_histogram(frame: &Frame) -> Vec<f64> {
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

pub(super) fn lab_of(frame: &Frame) -> Vec<[f64; 3]> {
    frame.pixels.iter().map(|p| ColourSpace::Lab.convert(*p)).collect()
}

pub(super) fn colour_statistics(lab: &[[f64; 3]]) -> Vec<f64> {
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
pub(super) struct SegmentDescription {
    pub(super) parts: Vec<([f64; 3], f64)>,
    pub(super) centres: Vec<[f64; 2]>,
    pub(super) adjacency: Vec<(usize, usize, f64)>,
}

pub(super) fn describe_segments(frame: &Frame, lab: &[[f64; 3]]) -> Result<SegmentDescription> {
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
    features_of_prepared(&prepare(path, params)?, params)
}

/// [`raw_features`] of an image already in memory (a region cut from a camera frame, say): brought to the
/// models' long side first.
pub fn frame_features(frame: &Frame, params: &ObjectParams) -> Result<RawFeatures> {
    if frame.width == 0 || frame.height == 0 || frame.pixels.len() != frame.width * frame.height {
        return Err(param(
            "frame",
            format!("{}x{} with {} pixels", frame.width, frame.height, frame.pixels.len()),
        ));
    }
    features_of_prepared(&resize(frame, params.long_side), params)
}

fn features_of_prepared(frame: &Frame, params: &ObjectParams) -> Result<RawFeatures> {
    let lab = lab_of(frame);
    let (descriptors, grid) =
        dense_descriptors(frame, params.step, params.patch).into_iter().map(|(d, p, g)| ((d, p), g)).unzip();
    let segments = describe_segments(frame, &lab)?;
    Ok(RawFeatures {
        descriptors,
        grid,
        hsv: hsv_histogram(frame),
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
