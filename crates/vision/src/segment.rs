//! Graph-based segmentation (Felzenszwalb and Huttenlocher 2004) with scikit-image's conventions
//! ([`felzenszwalb`]), and the adjusted Rand index for comparing two segmentations ([`adjusted_rand_index`]).
//!
//! As `skimage.segmentation.felzenszwalb`: the image in [0, 1], each channel smoothed by a Gaussian of `sigma`
//! (radius `round(4 sigma)`, symmetric edges), 8-connected edges weighted by the Euclidean colour distance,
//! edges taken in increasing weight, two components merged when the edge is lighter than both their internal
//! differences plus `scale / 255 / size`, then components under `min_size` merged along the remaining edges in
//! the same order. No maintained Rust crate implements it without system OpenCV (VISION.md), so it is here.

use serde::{Deserialize, Serialize};

use crate::data::Frame;
use crate::error::{Result, param};

/// Parameters of [`felzenszwalb`] (scikit-image's names and defaults).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SegmentParams {
    /// Higher means fewer, larger segments.
    pub scale: f64,
    /// Gaussian smoothing before segmenting (pixels).
    pub sigma: f64,
    /// Segments smaller than this are merged into a neighbour.
    pub min_size: usize,
}

impl Default for SegmentParams {
    fn default() -> Self {
        SegmentParams { scale: 1.0, sigma: 0.8, min_size: 20 }
    }
}

/// A segmentation: one label per pixel, labels `0..count` numbered in order of each segment's smallest
/// pixel index.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Segmentation {
    /// Width.
    pub width: usize,
    /// Height.
    pub height: usize,
    /// Labels, row-major.
    pub labels: Vec<u32>,
    /// Number of segments.
    pub count: usize,
}

fn smooth(frame: &Frame, sigma: f64) -> Vec<[f64; 3]> {
    let (w, h) = (frame.width, frame.height);
    let src: Vec<[f64; 3]> = frame.pixels.iter().map(|p| p.map(|c| f64::from(c) / 255.0)).collect();
    if sigma <= 0.0 {
        return src;
    }
    let radius = (4.0 * sigma + 0.5) as isize;
    let mut k: Vec<f64> =
        (-radius..=radius).map(|x| (-(x * x) as f64 / (2.0 * sigma * sigma)).exp()).collect();
    let z: f64 = k.iter().sum();
    k.iter_mut().for_each(|v| *v /= z);
    // scipy's "reflect": half-sample symmetric (dcba|abcd|dcba).
    let sym = |i: isize, n: usize| -> usize {
        let n = n as isize;
        let period = 2 * n;
        let m = i.rem_euclid(period);
        (if m < n { m } else { period - 1 - m }) as usize
    };
    let mut tmp = vec![[0.0; 3]; w * h];
    for y in 0..h {
        for x in 0..w {
            let mut acc = [0.0; 3];
            for (t, kv) in k.iter().enumerate() {
                let p = src[y * w + sym(x as isize + t as isize - radius, w)];
                for c in 0..3 {
                    acc[c] += kv * p[c];
                }
            }
            tmp[y * w + x] = acc;
        }
    }
    let mut out = vec![[0.0; 3]; w * h];
    for y in 0..h {
        for x in 0..w {
            let mut acc = [0.0; 3];
            for (t, kv) in k.iter().enumerate() {
                let p = tmp[sym(y as isize + t as isize - radius, h) * w + x];
                for c in 0..3 {
                    acc[c] += kv * p[c];
                }
            }
            out[y * w + x] = acc;
        }
    }
    out
}

fn find(parent: &mut [usize], mut i: usize) -> usize {
    let mut root = i;
    while parent[root] != root {
        root = parent[root];
    }
    while parent[i] != root {
        let next = parent[i];
        parent[i] = root;
        i = next;
    }
    root
}

/// Segments a frame (see the module documentation).
pub fn felzenszwalb(frame: &Frame, params: &SegmentParams) -> Result<Segmentation> {
    if !(params.scale > 0.0 && params.scale.is_finite()) {
        return Err(param("scale", format!("{} must be positive", params.scale)));
    }
    if !(params.sigma >= 0.0 && params.sigma.is_finite() && params.sigma <= 50.0) {
        return Err(param("sigma", format!("{} must be in [0, 50]", params.sigma)));
    }
    let (w, h) = (frame.width, frame.height);
    if w == 0 || h == 0 || frame.pixels.len() != w * h {
        return Err(param("frame", format!("{w}x{h} with {} pixels is not an image", frame.pixels.len())));
    }
    let img = smooth(frame, params.sigma);
    let dist =
        |a: usize, b: usize| -> f64 { (0..3).map(|c| (img[a][c] - img[b][c]).powi(2)).sum::<f64>().sqrt() };
    // Edges in scikit-image's order: right, down, down-right, up-right.
    let mut edges: Vec<(f64, u32, u32)> = Vec::with_capacity(4 * w * h);
    for y in 0..h {
        for x in 0..w.saturating_sub(1) {
            let (a, b) = (y * w + x + 1, y * w + x);
            edges.push((dist(a, b), a as u32, b as u32));
        }
    }
    for y in 0..h.saturating_sub(1) {
        for x in 0..w {
            let (a, b) = ((y + 1) * w + x, y * w + x);
            edges.push((dist(a, b), a as u32, b as u32));
        }
    }
    for y in 0..h.saturating_sub(1) {
        for x in 0..w.saturating_sub(1) {
            let (a, b) = ((y + 1) * w + x + 1, y * w + x);
            edges.push((dist(a, b), a as u32, b as u32));
        }
    }
    for y in 0..h.saturating_sub(1) {
        for x in 0..w.saturating_sub(1) {
            let (a, b) = (y * w + x + 1, (y + 1) * w + x);
            edges.push((dist(a, b), a as u32, b as u32));
        }
    }
    edges.sort_by(|p, q| p.0.total_cmp(&q.0));
    let n = w * h;
    let scale = params.scale / 255.0;
    let mut parent: Vec<usize> = (0..n).collect();
    let mut size = vec![1usize; n];
    let mut internal = vec![0.0f64; n];
    let join = |parent: &mut [usize], a: usize, b: usize| -> usize {
        // The smaller root index becomes the root, as scikit-image's union-find.
        let (r, child) = if a < b { (a, b) } else { (b, a) };
        parent[child] = r;
        r
    };
    for &(cost, a, b) in &edges {
        let (ra, rb) = (find(&mut parent, a as usize), find(&mut parent, b as usize));
        if ra == rb {
            continue;
        }
        let ta = internal[ra] + scale / size[ra] as f64;
        let tb = internal[rb] + scale / size[rb] as f64;
        if cost < ta.min(tb) {
            let r = join(&mut parent, ra, rb);
            size[r] = size[ra] + size[rb];
            internal[r] = cost;
        }
    }
    for &(_, a, b) in &edges {
        let (ra, rb) = (find(&mut parent, a as usize), find(&mut parent, b as usize));
        if ra != rb && (size[ra] < params.min_size || size[rb] < params.min_size) {
            let r = join(&mut parent, ra, rb);
            size[r] = size[ra] + size[rb];
        }
    }
    let mut relabel = vec![u32::MAX; n];
    let mut count = 0u32;
    let mut labels = vec![0u32; n];
    for (i, l) in labels.iter_mut().enumerate() {
        let r = find(&mut parent, i);
        if relabel[r] == u32::MAX {
            relabel[r] = count;
            count += 1;
        }
        *l = relabel[r];
    }
    Ok(Segmentation { width: w, height: h, labels, count: count as usize })
}

/// The adjusted Rand index of two labellings of the same pixels (1: identical up to renaming; about 0:
/// chance agreement).
pub fn adjusted_rand_index(a: &[u32], b: &[u32]) -> Result<f64> {
    if a.len() != b.len() || a.is_empty() {
        return Err(param(
            "b",
            format!("labellings of {} and {} pixels cannot be compared", a.len(), b.len()),
        ));
    }
    let mut pairs: std::collections::HashMap<(u32, u32), u64> = std::collections::HashMap::new();
    let mut ra: std::collections::HashMap<u32, u64> = std::collections::HashMap::new();
    let mut rb: std::collections::HashMap<u32, u64> = std::collections::HashMap::new();
    for (x, y) in a.iter().zip(b) {
        *pairs.entry((*x, *y)).or_default() += 1;
        *ra.entry(*x).or_default() += 1;
        *rb.entry(*y).or_default() += 1;
    }
    let c2 = |n: u64| (n as f64) * (n as f64 - 1.0) / 2.0;
    let index: f64 = pairs.values().map(|&n| c2(n)).sum();
    let sa: f64 = ra.values().map(|&n| c2(n)).sum();
    let sb: f64 = rb.values().map(|&n| c2(n)).sum();
    let total = c2(a.len() as u64);
    let expected = sa * sb / total.max(1.0);
    let max = 0.5 * (sa + sb);
    if (max - expected).abs() < 1e-12 {
        return Ok(1.0);
    }
    Ok((index - expected) / (max - expected))
}

/// A connected area of pixels (for example those a colour model labels as one object).
#[derive(Clone, Debug, PartialEq)]
pub struct Blob {
    /// Its pixels (row-major indices), in scan order.
    pub pixels: Vec<usize>,
    /// Left column.
    pub x0: usize,
    /// Right column (inclusive).
    pub x1: usize,
    /// Top row.
    pub y0: usize,
    /// Bottom row (inclusive).
    pub y1: usize,
}

impl Blob {
    /// The mean column of its pixels.
    pub fn mean_column(&self, width: usize) -> f64 {
        self.pixels.iter().map(|&i| (i % width) as f64).sum::<f64>() / self.pixels.len().max(1) as f64
    }
}

/// The 8-connected blobs of `mask` (a `width` x `height` image) with at least `min_pixels` pixels, largest
/// first (ties: the first in scan order). A mask of another size than `width` x `height` has none.
pub fn blobs(mask: &[bool], width: usize, height: usize, min_pixels: usize) -> Vec<Blob> {
    if mask.len() != width * height {
        return Vec::new();
    }
    let mut seen = vec![false; mask.len()];
    let mut out = Vec::new();
    let mut stack = Vec::new();
    for start in 0..mask.len().min(width * height) {
        if !mask[start] || seen[start] {
            continue;
        }
        seen[start] = true;
        stack.push(start);
        let mut blob = Blob { pixels: Vec::new(), x0: width, x1: 0, y0: height, y1: 0 };
        while let Some(i) = stack.pop() {
            let (x, y) = (i % width, i / width);
            blob.pixels.push(i);
            (blob.x0, blob.x1, blob.y0, blob.y1) =
                (blob.x0.min(x), blob.x1.max(x), blob.y0.min(y), blob.y1.max(y));
            for dy in -1i64..=1 {
                for dx in -1i64..=1 {
                    let (nx, ny) = (x as i64 + dx, y as i64 + dy);
                    if nx < 0 || ny < 0 || nx >= width as i64 || ny >= height as i64 {
                        continue;
                    }
                    let j = ny as usize * width + nx as usize;
                    if mask[j] && !seen[j] {
                        seen[j] = true;
                        stack.push(j);
                    }
                }
            }
        }
        if blob.pixels.len() >= min_pixels {
            blob.pixels.sort_unstable();
            out.push(blob);
        }
    }
    // Stable: equal sizes keep scan order.
    out.sort_by_key(|b| std::cmp::Reverse(b.pixels.len()));
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_flat_halves_are_two_segments_and_ari_behaves() {
        let (w, h) = (40, 20);
        let pixels = (0..w * h).map(|i| if i % w < 20 { [200, 30, 30] } else { [30, 30, 200] }).collect();
        let f = Frame { width: w, height: h, pixels };
        let s = felzenszwalb(&f, &SegmentParams { scale: 100.0, sigma: 0.0, min_size: 10 }).unwrap();
        assert_eq!(s.count, 2);
        let truth: Vec<u32> = (0..w * h).map(|i| u32::from(i % w >= 20)).collect();
        assert!((adjusted_rand_index(&s.labels, &truth).unwrap() - 1.0).abs() < 1e-12);
        let renamed: Vec<u32> = truth.iter().map(|l| 7 - l).collect();
        assert!((adjusted_rand_index(&truth, &renamed).unwrap() - 1.0).abs() < 1e-12);
        let stripes: Vec<u32> = (0..w * h).map(|i| (i % 2) as u32).collect();
        assert!(adjusted_rand_index(&truth, &stripes).unwrap().abs() < 0.05);
        assert!(felzenszwalb(&f, &SegmentParams { scale: -1.0, ..SegmentParams::default() }).is_err());
    }
}
