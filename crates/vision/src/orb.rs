//! Gradient keypoints with binary descriptors: ORB ([`Orb::detect`]) — FAST-9 corners on a scale pyramid,
//! ranked by the Harris measure, oriented by the intensity centroid, and described by 256 rotated intensity
//! comparisons on the smoothed image — brute-force Hamming matching with a cross check
//! ([`match_descriptors`]), and the homography test of VISION.md's T3 ([`Homography`], [`repeatability`],
//! [`match_precision`]).
//!
//! This file is long because it follows `cv2.ORB_create` step for step (pyramid, FAST, Harris ranking,
//! orientation, descriptors) so that each step can be read beside OpenCV's and compared keypoint by
//! keypoint; matching and the homography tests that score it follow, then the tests.
//!
//! Detection follows `cv2.ORB_create` step for step so that keypoint positions can be compared with
//! OpenCV's: each level is resized from the one above with OpenCV's bit-exact bilinear filter (8-bit
//! fixed-point weights), FAST keeps corners whose 3x3 neighbours all score lower, points within
//! `edge_threshold` of a level's border are dropped, twice the level's quota is kept by FAST score and then
//! the quota by Harris response (7x7 Sobel sums, k = 0.04), and the quotas fall geometrically with the
//! level. The comparison pattern is our own (a fixed-seed draw of 256 point pairs from an isotropic Gaussian
//! inside the patch, as in BRIEF), so descriptors do not equal OpenCV's bit for bit; what T3 compares is
//! where the keypoints are and how well they match. No maintained Rust crate offers ORB with OpenCV's
//! detection conventions, which is why it is written here.
//!
//! ```
//! use hri_vision::orb::{Orb, OrbParams, match_descriptors};
//! use hri_vision::Grey;
//!
//! // A textured image: bright squares on a dark background.
//! let (w, h) = (160, 120);
//! let data = (0..w * h)
//!     .map(|i| if ((i % w) / 12 + (i / w) / 12) % 3 == 0 { 220.0 } else { 30.0 })
//!     .collect();
//! let img = Grey { width: w, height: h, data };
//! let orb = Orb::detect(&img, &OrbParams { features: 100, ..OrbParams::default() })?;
//! assert!(!orb.keypoints.is_empty());
//! // An image matches itself: every keypoint finds its own descriptor.
//! let matches = match_descriptors(&orb.descriptors, &orb.descriptors, true);
//! assert_eq!(matches.len(), orb.keypoints.len());
//! # Ok::<(), hri_vision::Error>(())
//! ```

use std::path::Path;
use std::sync::OnceLock;

use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};
use wide::{u8x16, u8x32};

use crate::error::{Error, Result, param};
use crate::grey::{Grey, reflect};

/// Parameters of [`Orb::detect`] (the defaults are `cv2.ORB_create()`'s).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct OrbParams {
    /// Keypoints wanted over all levels.
    pub features: usize,
    /// Size ratio between consecutive pyramid levels (> 1).
    pub scale_factor: f32,
    /// Pyramid levels.
    pub levels: usize,
    /// Keypoints closer than this to a level's border are dropped (at least `patch_size / 2 + 4`, so that
    /// the rotated pattern and the smoothing stay inside the image).
    pub edge_threshold: usize,
    /// FAST threshold: a corner needs 9 contiguous circle pixels this much brighter or darker.
    pub fast_threshold: u8,
    /// Side of the oriented patch (odd, at least 7).
    pub patch_size: usize,
}

impl Default for OrbParams {
    fn default() -> Self {
        OrbParams {
            features: 500,
            scale_factor: 1.2,
            levels: 8,
            edge_threshold: 31,
            fast_threshold: 20,
            patch_size: 31,
        }
    }
}

impl OrbParams {
    /// Checks the fields; the error names the bad one.
    pub fn check(&self) -> Result<()> {
        if self.features == 0 {
            return Err(param("features", "must be at least 1"));
        }
        if !(self.scale_factor > 1.0 && self.scale_factor <= 4.0) {
            return Err(param("scale_factor", format!("{} must be in (1, 4]", self.scale_factor)));
        }
        if !(1..=32).contains(&self.levels) {
            return Err(param("levels", format!("{} must be in 1..=32", self.levels)));
        }
        if self.patch_size < 7 || self.patch_size.is_multiple_of(2) || self.patch_size > 63 {
            return Err(param("patch_size", format!("{} must be odd and in 7..=63", self.patch_size)));
        }
        if self.edge_threshold < self.patch_size / 2 + 4 {
            return Err(param(
                "edge_threshold",
                format!(
                    "{} must be at least patch_size / 2 + 4 = {} (the rotated pattern must stay inside the image)",
                    self.edge_threshold,
                    self.patch_size / 2 + 4
                ),
            ));
        }
        Ok(())
    }

    /// Keypoints wanted per level: a geometric series with ratio `1 / scale_factor`, the last level taking
    /// what is left (OpenCV's split).
    pub fn per_level(&self) -> Vec<usize> {
        let factor = 1.0 / self.scale_factor;
        let mut desired =
            self.features as f32 * (1.0 - factor) / (1.0 - f64::from(factor).powi(self.levels as i32) as f32);
        let mut out = Vec::with_capacity(self.levels);
        let mut sum = 0usize;
        for _ in 0..self.levels.saturating_sub(1) {
            let n = desired.round_ties_even().max(0.0) as usize;
            out.push(n);
            sum += n;
            desired *= factor;
        }
        out.push(self.features.saturating_sub(sum));
        out
    }
}

/// One keypoint, in the coordinates of the full-size image.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Keypoint {
    /// Column.
    pub x: f32,
    /// Row.
    pub y: f32,
    /// Pyramid level it was found on (OpenCV's `octave`).
    pub level: usize,
    /// Patch diameter in full-size pixels.
    pub size: f32,
    /// Orientation in degrees, [0, 360), from the patch's intensity centroid.
    pub angle: f32,
    /// Harris response.
    pub response: f32,
}

/// A 256-bit binary descriptor.
pub type Descriptor = [u8; 32];

/// Keypoints and their descriptors (same order).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Orb {
    /// The keypoints.
    pub keypoints: Vec<Keypoint>,
    /// Their descriptors.
    pub descriptors: Vec<Descriptor>,
}

/// An 8-bit grey image (the detector's working type).
#[derive(Clone, Debug, PartialEq)]
struct Grey8 {
    width: usize,
    height: usize,
    data: Vec<u8>,
}

impl Grey8 {
    fn from_grey(g: &Grey) -> Grey8 {
        // Round half up and clamp to 0..=255 (NaN becomes 0); through i32, whose conversion vectorises.
        let data = g.data.iter().map(|v| (v + 0.5).clamp(0.0, 255.0) as i32 as u8).collect();
        Grey8 { width: g.width, height: g.height, data }
    }
}

/// Per output position: the first source index and its 8-bit fixed-point weights (summing to 256).
fn linear_taps(src: usize, dst: usize) -> Vec<(usize, u32, u32)> {
    let scale = 1.0 / (dst as f64 / src as f64);
    (0..dst)
        .map(|d| {
            let f = (d as f64 + 0.5) * scale - 0.5;
            let i = f.floor();
            if i < 0.0 || src < 2 {
                (0, 256, 0)
            } else if (i as usize) >= src - 1 {
                (src - 1, 256, 0)
            } else {
                let w1 = ((f - i) * 256.0).round_ties_even() as u32;
                (i as usize, 256 - w1, w1)
            }
        })
        .collect()
}

/// Bilinear resize with OpenCV's bit-exact arithmetic (`INTER_LINEAR_EXACT` on 8-bit images): weights
/// rounded to 1/256, products summed exactly, the result rounded half up. The vertical pass runs first,
/// over whole source rows in 16-bit lanes (a blend of two bytes with weights summing to 256 fits), then
/// the horizontal pass gathers its two taps; the order does not change the exact sums.
fn resize_linear_exact(src: &Grey8, width: usize, height: usize) -> Grey8 {
    let xs = linear_taps(src.width, width);
    let ys = linear_taps(src.height, height);
    let mut data = vec![0u8; width * height];
    // One spare sample at the end, so that the right tap can be read even where its weight is 0.
    let mut vert = vec![0u16; src.width + 1];
    for (y, &(i, w0, w1)) in ys.iter().enumerate() {
        let r0 = &src.data[i * src.width..(i + 1) * src.width];
        let j = if w1 > 0 { i + 1 } else { i };
        let r1 = &src.data[j * src.width..(j + 1) * src.width];
        let (w0, w1) = (w0 as u16, w1 as u16);
        for ((v, &a), &b) in vert.iter_mut().zip(r0).zip(r1) {
            *v = u16::from(a) * w0 + u16::from(b) * w1;
        }
        let out = &mut data[y * width..(y + 1) * width];
        for (o, &(x, c0, c1)) in out.iter_mut().zip(&xs) {
            let (a, b) = (u32::from(vert[x]), u32::from(vert[x + 1]));
            *o = ((a * c0 + b * c1 + (1 << 15)) >> 16).min(255) as u8;
        }
    }
    Grey8 { width, height, data }
}

/// The 16 pixels of FAST's radius-3 circle, as (dx, dy), in order around it.
const CIRCLE: [(isize, isize); 16] = [
    (0, 3),
    (1, 3),
    (2, 2),
    (3, 1),
    (3, 0),
    (3, -1),
    (2, -2),
    (1, -3),
    (0, -3),
    (-1, -3),
    (-2, -2),
    (-3, -1),
    (-3, 0),
    (-3, 1),
    (-2, 2),
    (-1, 3),
];

/// A set bit for every start of 9 contiguous set bits in the circular 16-bit `mask`.
#[inline]
fn nine_in_a_row(mask: u32) -> bool {
    let m = mask | (mask << 16);
    let a = m & (m >> 1);
    let b = a & (a >> 2);
    let c = b & (b >> 4);
    (c & (m >> 8)) != 0
}

/// Largest `m` such that 9 contiguous entries of the circular `d` are all at least `m` (sliding minima of
/// widths 2, 4, 8 and 9 over the circle unrolled to 24 entries).
#[inline]
fn best_arc_min(d: &[i16; 16]) -> i16 {
    fold_arcs(d, |a: i16, b| a.min(b), |a, b| a.max(b), i16::MIN)
}

/// Folds each of the 16 arcs of 9 contiguous entries of the circle `d` with `within`, and the 16 results
/// with `join` from `start`. The arcs share work: sliding windows of widths 2, 4, 8 and 9 over the circle
/// unrolled to 24 entries. Used with min / max on differences (a corner's score) and with OR / AND on
/// bit planes (the corner test for many pixels at once).
#[inline(always)]
fn fold_arcs<T: Copy + Default>(
    d: &[T; 16],
    within: impl Fn(T, T) -> T,
    join: impl Fn(T, T) -> T,
    start: T,
) -> T {
    let mut e = [T::default(); 24];
    for k in 0..24 {
        e[k] = d[k & 15];
    }
    let mut w2 = [T::default(); 23];
    for k in 0..23 {
        w2[k] = within(e[k], e[k + 1]);
    }
    let mut w4 = [T::default(); 21];
    for k in 0..21 {
        w4[k] = within(w2[k], w2[k + 2]);
    }
    let mut out = start;
    for k in 0..16 {
        out = join(out, within(within(w4[k], w4[k + 4]), e[k + 8]));
    }
    out
}

/// FAST-9 corners with non-maximum suppression over 3x3 neighbours: (x, y, score), the score being the
/// largest threshold at which the point is still a corner, minus one (OpenCV's).
///
/// Each row is first screened sixteen pixels at a time with the `wide` crate's portable SIMD (a necessary
/// condition on four rotated sets of four circle pixels, below); survivors get the full test, one pixel at
/// a time.
fn fast9(img: &Grey8, threshold: u8) -> Vec<(usize, usize, f32)> {
    let (w, h) = (img.width, img.height);
    if w < 7 || h < 7 {
        return vec![];
    }
    let n = w - 6;
    let offsets: Vec<isize> = CIRCLE.iter().map(|&(dx, dy)| dy * w as isize + dx).collect();
    // Scores of the last three rows (row y in `scores[y % 3]`) and the corners found in each: a row's
    // non-maximum suppression runs as soon as the row below it is scored, while all three are in cache.
    let mut scores = [vec![0u8; w], vec![0u8; w], vec![0u8; w]];
    let mut found: [Vec<usize>; 3] = [vec![], vec![], vec![]];
    let mut corners = Vec::new();
    let suppress =
        |y: usize, scores: &[Vec<u8>; 3], found: &[Vec<usize>; 3], out: &mut Vec<(usize, usize, f32)>| {
            let (above, row, below) = (&scores[(y + 2) % 3], &scores[y % 3], &scores[(y + 1) % 3]);
            for &x in &found[y % 3] {
                let s = row[x];
                if s > row[x - 1]
                    && s > row[x + 1]
                    && above[x - 1..=x + 1].iter().all(|&a| s > a)
                    && below[x - 1..=x + 1].iter().all(|&b| s > b)
                {
                    out.push((x, y, f32::from(s) - 1.0));
                }
            }
        };
    let mut survivors = Vec::with_capacity(n);
    for y in 3..h - 3 {
        let cur = y % 3;
        scores[cur].fill(0);
        found[cur].clear();
        let c0 = y * w + 3;
        let centre = &img.data[c0..c0 + n];
        let rings: [&[u8]; 16] = std::array::from_fn(|k| {
            let s = (c0 as isize + offsets[k]) as usize;
            &img.data[s..s + n]
        });
        // Many pixels at a time, bit-sliced: for circle pixel k, bit j of `planes[k]` says that lane j's
        // pixel k is not darker (low half) or not brighter (high half) than the threshold. An arc fails
        // when any of its 9 pixels is "not", so a lane is a corner of a polarity unless all 16 arcs fail:
        // sliding ORs over the circle, ANDed over the arcs ([`fold_arcs`]), decide every (lane,
        // polarity) pair at once. Blocks of 32 lanes, then one of 16, then single pixels.
        survivors.clear();
        macro_rules! blocks {
            ($simd:ty, $bits:ty, $lanes:expr, $from:expr, $to:expr) => {{
                let tv = <$simd>::splat(threshold);
                let zero = <$simd>::splat(0);
                let load = |s: &[u8], i: usize| {
                    <$simd>::from_array(s[i..i + $lanes].try_into().unwrap_or([0; $lanes]))
                };
                let mut i = $from;
                while i + $lanes <= $to {
                    let c = load(centre, i);
                    let (lo, hi) = (c.saturating_sub(tv), c.saturating_add(tv));
                    let plane = |k: usize| {
                        let p = load(rings[k], i);
                        <$bits>::from(lo.saturating_sub(p).simd_eq(zero).to_bitmask())
                            | (<$bits>::from(p.saturating_sub(hi).simd_eq(zero).to_bitmask()) << $lanes)
                    };
                    // Most blocks of a flat image end here: an arc of 9 holds two neighbours of the
                    // compass pixels 0, 4, 8, 12, so some neighbouring two must both be beyond.
                    let mut planes = [0; 16];
                    for k in [0, 4, 8, 12] {
                        planes[k] = plane(k);
                    }
                    let (p0, p4, p8, p12) = (planes[0], planes[4], planes[8], planes[12]);
                    if (p0 | p4) & (p4 | p8) & (p8 | p12) & (p12 | p0) != <$bits>::MAX {
                        for k in [1, 2, 3, 5, 6, 7, 9, 10, 11, 13, 14, 15] {
                            planes[k] = plane(k);
                        }
                        let mut hit = !fold_arcs(&planes, |a, b| a | b, |a, b| a & b, <$bits>::MAX);
                        while hit != 0 {
                            let bit = hit.trailing_zeros() as usize;
                            hit &= hit - 1;
                            // Low half: the circle is darker (d = pixel − centre < 0 on the arc).
                            survivors.push((i + bit % $lanes, if bit < $lanes { -1i16 } else { 1 }));
                        }
                    }
                    i += $lanes;
                }
                i
            }};
        }
        let done = blocks!(u8x32, u64, 32, 0, n);
        let done = blocks!(u8x16, u32, 16, done, n);
        // The last few pixels of the row, one at a time.
        for i in done..n {
            let c = c0 + i;
            let (l, u) = (centre[i].saturating_sub(threshold), centre[i].saturating_add(threshold));
            let (mut bright, mut dark) = (0u32, 0u32);
            for (k, &o) in offsets.iter().enumerate() {
                let p = img.data[(c as isize + o) as usize];
                bright |= u32::from(p > u) << k;
                dark |= u32::from(p < l) << k;
            }
            if nine_in_a_row(bright) {
                survivors.push((i, 1));
            } else if nine_in_a_row(dark) {
                survivors.push((i, -1));
            }
        }
        for &(i, sign) in &survivors {
            let c = c0 + i;
            let v = i16::from(img.data[c]);
            let d: [i16; 16] =
                std::array::from_fn(|k| sign * (i16::from(img.data[(c as isize + offsets[k]) as usize]) - v));
            // The arc minimum itself (at least threshold + 1, so 0 stays "no corner"); OpenCV's score is one less.
            scores[cur][i + 3] = best_arc_min(&d).clamp(1, 255) as u8;
            found[cur].push(i + 3);
        }
        if y > 3 {
            suppress(y - 1, &scores, &found, &mut corners);
        }
    }
    // The last scored row has only unscored (zero) pixels below it.
    let last = h - 4;
    scores[(last + 1) % 3].fill(0);
    suppress(last, &scores, &found, &mut corners);
    corners
}

/// Keeps the `n` with the largest `key` and every one tied with the n-th (OpenCV's `retainBest`).
fn retain_best<T>(items: &mut Vec<T>, n: usize, key: impl Fn(&T) -> f32) {
    if items.len() <= n {
        return;
    }
    if n == 0 {
        items.clear();
        return;
    }
    let mut keys: Vec<f32> = items.iter().map(&key).collect();
    keys.sort_by(|a, b| b.total_cmp(a));
    let cut = keys[n - 1];
    items.retain(|it| key(it) >= cut);
}

/// Harris response over a `block` x `block` window of 3x3 Sobel derivatives (OpenCV's ORB scoring).
fn harris(img: &Grey8, x: usize, y: usize, block: usize, k: f32) -> f32 {
    let w = img.width;
    let r = block / 2;
    let px = |xx: usize, yy: usize| i32::from(img.data[yy * w + xx]);
    let (mut a, mut b, mut c) = (0i32, 0i32, 0i32);
    for yy in y - r..=y + r {
        for xx in x - r..=x + r {
            let ix = (px(xx + 1, yy) - px(xx - 1, yy)) * 2
                + (px(xx + 1, yy - 1) - px(xx - 1, yy - 1))
                + (px(xx + 1, yy + 1) - px(xx - 1, yy + 1));
            let iy = (px(xx, yy + 1) - px(xx, yy - 1)) * 2
                + (px(xx - 1, yy + 1) - px(xx - 1, yy - 1))
                + (px(xx + 1, yy + 1) - px(xx + 1, yy - 1));
            a += ix * ix;
            b += iy * iy;
            c += ix * iy;
        }
    }
    let scale = 1.0 / ((1 << 2) as f32 * block as f32 * 255.0);
    let s4 = scale * scale * scale * scale;
    let (a, b, c) = (a as f32, b as f32, c as f32);
    (a * b - c * c - k * (a + b) * (a + b)) * s4
}

/// Half-widths of the circular patch per row offset (OpenCV's `umax`, made symmetric).
fn patch_rows(half: usize) -> Vec<usize> {
    let mut umax = vec![0usize; half + 2];
    let vmax = (half as f32 * std::f32::consts::SQRT_2 / 2.0 + 1.0).floor() as usize;
    let vmin = (half as f32 * std::f32::consts::SQRT_2 / 2.0).ceil() as usize;
    for (v, u) in umax.iter_mut().enumerate().take(vmax + 1) {
        *u = (((half * half) as f64 - (v * v) as f64).max(0.0).sqrt()).round_ties_even() as usize;
    }
    let mut v0 = 0;
    let mut v = half;
    while v >= vmin && v > 0 {
        while umax[v0] == umax[v0 + 1] {
            v0 += 1;
        }
        umax[v] = v0;
        v0 += 1;
        v -= 1;
    }
    umax
}

/// Orientation in degrees of the patch's intensity centroid around (x, y).
fn centroid_angle(img: &Grey8, x: usize, y: usize, umax: &[usize]) -> f32 {
    let w = img.width;
    let half = umax.len() - 2;
    let at = |xx: isize, yy: isize| {
        i64::from(img.data[(y as isize + yy) as usize * w + (x as isize + xx) as usize])
    };
    let (mut m01, mut m10) = (0i64, 0i64);
    for u in -(half as isize)..=half as isize {
        m10 += u as i64 * at(u, 0);
    }
    for v in 1..=half as isize {
        let d = umax[v as usize] as isize;
        let mut vsum = 0i64;
        for u in -d..=d {
            let (plus, minus) = (at(u, v), at(u, -v));
            vsum += plus - minus;
            m10 += u as i64 * (plus + minus);
        }
        m01 += v as i64 * vsum;
    }
    let a = (m01 as f32).atan2(m10 as f32).to_degrees();
    if a < 0.0 { a + 360.0 } else { a }
}

/// 7x7 Gaussian smoothing (sigma 2, reflect-101 borders) in 8-bit fixed point, before the comparisons
/// (each pass rounds to whole grey levels).
fn smooth7(img: &Grey8) -> Grey8 {
    const W: [u16; 7] = {
        // exp(-i² / 8) for i = -3..=3 (0.3247, 0.6065, 0.8825, 1; sum 4.6274) scaled to sum to 256.
        [18, 34, 49, 54, 49, 34, 18]
    };
    let (w, h) = (img.width, img.height);
    // Vertical pass in u16 (units of 1/256, at most 255 · 256), rounded back to bytes into a row padded by
    // 3 on each side with reflected samples, then the horizontal pass over the padded row, again in u16:
    // each pass is one loop over a row with its seven taps, which the compiler vectorises.
    let mut data = vec![0u8; w * h];
    let mut padded = vec![0u8; w + 6];
    for y in 0..h {
        let r: [&[u8]; 7] = std::array::from_fn(|k| {
            let row = reflect(y as isize + k as isize - 3, h) * w;
            &img.data[row..row + w]
        });
        let mid = &mut padded[3..3 + w];
        for x in 0..w {
            // The kernel is symmetric: four products instead of seven.
            let tap = |k: usize| u16::from(r[k][x]) + u16::from(r[6 - k][x]);
            let v = 128 + W[0] * tap(0) + W[1] * tap(1) + W[2] * tap(2) + W[3] * u16::from(r[3][x]);
            mid[x] = (v >> 8) as u8;
        }
        for i in 0..3 {
            padded[2 - i] = padded[3 + reflect(i as isize + 1, w)];
            padded[w + 3 + i] = padded[3 + reflect(w as isize + i as isize, w)];
        }
        let p: [&[u8]; 7] = std::array::from_fn(|k| &padded[k..k + w]);
        let out = &mut data[y * w..(y + 1) * w];
        for x in 0..w {
            // The kernel is symmetric: four products instead of seven.
            let tap = |k: usize| u16::from(p[k][x]) + u16::from(p[6 - k][x]);
            let v = 128 + W[0] * tap(0) + W[1] * tap(1) + W[2] * tap(2) + W[3] * u16::from(p[3][x]);
            out[x] = (v >> 8) as u8;
        }
    }
    Grey8 { width: w, height: h, data }
}

/// 256 comparison pairs for a 31-pixel patch, scaled to others: a fixed-seed draw from an isotropic
/// Gaussian (sigma = patch / 5, BRIEF's choice) kept within the patch's inscribed circle, so that any
/// rotation stays inside it.
fn pattern(patch: usize) -> Vec<[(f32, f32); 2]> {
    static BASE: OnceLock<Vec<[(f32, f32); 2]>> = OnceLock::new();
    let base = BASE.get_or_init(|| {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(0x005e_ed0b);
        let radius = 15.0f32;
        let sigma = 31.0f32 / 5.0;
        let mut point = || loop {
            // Box-Muller.
            let (u1, u2) = (rng.random::<f32>().max(1e-12), rng.random::<f32>());
            let r = sigma * (-2.0 * u1.ln()).sqrt();
            let (x, y) = (r * (std::f32::consts::TAU * u2).cos(), r * (std::f32::consts::TAU * u2).sin());
            if x * x + y * y <= radius * radius {
                return (x, y);
            }
        };
        (0..256)
            .map(|_| {
                loop {
                    let (a, b) = (point(), point());
                    if (a.0.round(), a.1.round()) != (b.0.round(), b.1.round()) {
                        break [a, b];
                    }
                }
            })
            .collect()
    });
    let s = (patch / 2) as f32 / 15.0;
    base.iter().map(|[a, b]| [(a.0 * s, a.1 * s), (b.0 * s, b.1 * s)]).collect()
}

/// Round half to even (as OpenCV's `cvRound`) for |x| < 2²²: adding and removing 1.5 · 2²³ leaves the
/// nearest integer under the default rounding mode, without the library call `round_ties_even` becomes
/// on the baseline x86-64 target.
#[inline]
fn round_even(x: f32) -> isize {
    const MAGIC: f32 = 12_582_912.0;
    ((x + MAGIC) - MAGIC) as isize
}

fn describe(img: &Grey8, x: usize, y: usize, angle_deg: f32, pairs: &[[(f32, f32); 2]]) -> Descriptor {
    let (b, a) = angle_deg.to_radians().sin_cos();
    let w = img.width as isize;
    let c = (y * img.width + x) as isize;
    let value = |(px, py): (f32, f32)| {
        let dy = round_even(px * b + py * a);
        let dx = round_even(px * a - py * b);
        img.data[(c + dy * w + dx) as usize]
    };
    let mut d = [0u8; 32];
    for (i, [p, q]) in pairs.iter().enumerate() {
        d[i / 8] |= u8::from(value(*p) < value(*q)) << (i % 8);
    }
    d
}

impl Orb {
    /// Detects up to `params.features` keypoints (more when responses tie) and describes them.
    pub fn detect(img: &Grey, params: &OrbParams) -> Result<Orb> {
        Self::detect_grey8(Grey8::from_grey(img), params)
    }

    /// [`Orb::detect`] on 8-bit samples (row-major, `width` x `height`), as images are usually stored.
    pub fn detect_bytes(width: usize, height: usize, data: &[u8], params: &OrbParams) -> Result<Orb> {
        if data.len() != width * height {
            return Err(param(
                "data",
                format!("{} samples for a {width}x{height} image, expected {}", data.len(), width * height),
            ));
        }
        Self::detect_grey8(Grey8 { width, height, data: data.to_vec() }, params)
    }

    fn detect_grey8(base: Grey8, params: &OrbParams) -> Result<Orb> {
        params.check()?;
        let (width, height) = (base.width, base.height);
        let quotas = params.per_level();
        let umax = patch_rows(params.patch_size / 2);
        let pairs = pattern(params.patch_size);
        let edge = params.edge_threshold;
        let mut out = Orb::default();
        let mut level_img = base;
        for (level, &quota) in quotas.iter().enumerate() {
            let scale = f64::from(params.scale_factor).powi(level as i32) as f32;
            let (w, h) = if level == 0 {
                (width, height)
            } else {
                let inv = 1.0 / scale;
                (
                    (width as f32 * inv).round_ties_even() as usize,
                    (height as f32 * inv).round_ties_even() as usize,
                )
            };
            // Levels only shrink: once one has no room inside its border, none below has.
            if w <= 2 * edge || h <= 2 * edge {
                break;
            }
            if level > 0 {
                level_img = resize_linear_exact(&level_img, w, h);
            }
            let mut found: Vec<(usize, usize, f32)> = fast9(&level_img, params.fast_threshold)
                .into_iter()
                .filter(|&(x, y, _)| x >= edge && x < w - edge && y >= edge && y < h - edge)
                .collect();
            retain_best(&mut found, 2 * quota, |c| c.2);
            let mut scored: Vec<(usize, usize, f32)> =
                found.into_iter().map(|(x, y, _)| (x, y, harris(&level_img, x, y, 7, 0.04))).collect();
            retain_best(&mut scored, quota, |c| c.2);
            if scored.is_empty() {
                continue;
            }
            let smooth = smooth7(&level_img);
            for (x, y, response) in scored {
                let angle = centroid_angle(&level_img, x, y, &umax);
                out.keypoints.push(Keypoint {
                    x: x as f32 * scale,
                    y: y as f32 * scale,
                    level,
                    size: params.patch_size as f32 * scale,
                    angle,
                    response,
                });
                out.descriptors.push(describe(&smooth, x, y, angle, &pairs));
            }
        }
        Ok(out)
    }
}

/// A descriptor as 64 lowercase hexadecimal digits, byte 0 first (as the reference script writes them).
pub fn descriptor_to_hex(d: &Descriptor) -> String {
    d.iter().map(|b| format!("{b:02x}")).collect()
}

/// Reads [`descriptor_to_hex`]'s form; `None` unless it is exactly 64 hexadecimal digits.
pub fn descriptor_from_hex(hex: &str) -> Option<Descriptor> {
    let bytes = hex.as_bytes();
    if bytes.len() != 64 {
        return None;
    }
    let mut d = [0u8; 32];
    for (k, pair) in bytes.chunks_exact(2).enumerate() {
        let digit = |c: u8| (c as char).to_digit(16);
        d[k] = (digit(pair[0])? * 16 + digit(pair[1])?) as u8;
    }
    Some(d)
}

/// Number of differing bits.
pub fn hamming(a: &Descriptor, b: &Descriptor) -> u32 {
    let mut d = 0;
    for (x, y) in a.chunks_exact(8).zip(b.chunks_exact(8)) {
        let (x, y) = (
            u64::from_le_bytes(x.try_into().unwrap_or_default()),
            u64::from_le_bytes(y.try_into().unwrap_or_default()),
        );
        d += (x ^ y).count_ones();
    }
    d
}

/// A match between descriptor `query` of the first set and `train` of the second.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Match {
    /// Index in the first set.
    pub query: usize,
    /// Index in the second set.
    pub train: usize,
    /// Hamming distance.
    pub distance: u32,
}

fn nearest(d: &Descriptor, set: &[Descriptor]) -> Option<(usize, u32)> {
    let mut best: Option<(usize, u32)> = None;
    for (j, e) in set.iter().enumerate() {
        let h = hamming(d, e);
        if best.is_none_or(|(_, b)| h < b) {
            best = Some((j, h));
        }
    }
    best
}

/// Each descriptor of `a` matched to its nearest in `b` (first on ties); with `cross_check`, only pairs that
/// are each other's nearest (OpenCV's `BFMatcher(NORM_HAMMING, crossCheck=True)`).
pub fn match_descriptors(a: &[Descriptor], b: &[Descriptor], cross_check: bool) -> Vec<Match> {
    use rayon::prelude::*;
    let back: Vec<Option<(usize, u32)>> =
        if cross_check { b.par_iter().map(|d| nearest(d, a)).collect() } else { vec![] };
    a.par_iter()
        .enumerate()
        .filter_map(|(i, d)| {
            let (j, distance) = nearest(d, b)?;
            (!cross_check || back[j].is_some_and(|(k, _)| k == i)).then_some(Match {
                query: i,
                train: j,
                distance,
            })
        })
        .collect()
}

/// A plane homography (3x3, row-major), mapping points of one image to another.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Homography(pub [[f64; 3]; 3]);

impl Homography {
    /// Maps a point; `None` where it goes to infinity.
    pub fn apply(&self, x: f64, y: f64) -> Option<[f64; 2]> {
        let m = &self.0;
        let w = m[2][0] * x + m[2][1] * y + m[2][2];
        if w.abs() < 1e-12 {
            return None;
        }
        Some([(m[0][0] * x + m[0][1] * y + m[0][2]) / w, (m[1][0] * x + m[1][1] * y + m[1][2]) / w])
    }

    /// Parses an OpenCV `FileStorage` XML file holding one 3x3 `opencv-matrix` of doubles (as the Oxford
    /// affine data's `H1to3p.xml`). Errors give the line and column and say what was expected.
    pub fn parse_opencv_xml(text: &str, path: &Path) -> Result<Homography> {
        let err = |offset: usize, message: String| {
            let before = &text[..offset.min(text.len())];
            let line = before.matches('\n').count() + 1;
            let column = before.len() - before.rfind('\n').map_or(0, |i| i + 1) + 1;
            Error::Data { path: path.to_path_buf(), line, message: format!("column {column}: {message}") }
        };
        let tag = |name: &str, from: usize| -> Result<(usize, usize)> {
            let open = format!("<{name}>");
            let close = format!("</{name}>");
            let start = text[from..]
                .find(&open)
                .map(|i| from + i + open.len())
                .ok_or_else(|| err(from, format!("expected a <{name}> element")))?;
            let end = text[start..]
                .find(&close)
                .map(|i| start + i)
                .ok_or_else(|| err(start, format!("expected </{name}> to close <{name}>")))?;
            Ok((start, end))
        };
        let matrix = text
            .find("type_id=\"opencv-matrix\"")
            .ok_or_else(|| err(0, "expected an element with type_id=\"opencv-matrix\"".into()))?;
        let int_field = |name: &str| -> Result<usize> {
            let (s, e) = tag(name, matrix)?;
            text[s..e].trim().parse::<usize>().map_err(|_| {
                err(s, format!("expected a whole number in <{name}>, found {:?}", text[s..e].trim()))
            })
        };
        let (rows, cols) = (int_field("rows")?, int_field("cols")?);
        if (rows, cols) != (3, 3) {
            return Err(err(matrix, format!("expected a 3x3 matrix, found {rows}x{cols}")));
        }
        let (ds, de) = tag("dt", matrix)?;
        if text[ds..de].trim() != "d" {
            return Err(err(ds, format!("expected <dt>d</dt> (doubles), found {:?}", text[ds..de].trim())));
        }
        let (s, e) = tag("data", matrix)?;
        let mut values = Vec::with_capacity(9);
        let mut pos = s;
        for token in text[s..e].split_whitespace() {
            let at = pos + text[pos..e].find(token).unwrap_or(0);
            pos = at + token.len();
            let v: f64 = token
                .parse()
                .map_err(|_| err(at, format!("expected a number in <data>, found {token:?}")))?;
            if !v.is_finite() {
                return Err(err(at, format!("expected a finite number, found {token:?}")));
            }
            values.push(v);
        }
        if values.len() != 9 {
            return Err(err(s, format!("expected 9 numbers in <data>, found {}", values.len())));
        }
        let mut m = [[0.0; 3]; 3];
        for (i, v) in values.into_iter().enumerate() {
            m[i / 3][i % 3] = v;
        }
        Ok(Homography(m))
    }

    /// Reads [`Homography::parse_opencv_xml`]'s format from a file.
    pub fn read_opencv_xml(path: &Path) -> Result<Homography> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::Data {
            path: path.to_path_buf(),
            line: 0,
            message: format!("{e}; expected an OpenCV FileStorage XML file with a 3x3 matrix"),
        })?;
        Self::parse_opencv_xml(&text, path)
    }

    /// Writes the matrix as OpenCV's `FileStorage` would (element name `name`), readable by
    /// [`Homography::parse_opencv_xml`] and by `cv2.FileStorage`.
    pub fn to_opencv_xml(&self, name: &str) -> String {
        let m = &self.0;
        let mut data = String::new();
        for row in m {
            data.push_str(&format!("\n    {:e} {:e} {:e}", row[0], row[1], row[2]));
        }
        format!(
            "<?xml version=\"1.0\"?>\n<opencv_storage>\n<{name} type_id=\"opencv-matrix\">\n  <rows>3</rows>\n  <cols>3</cols>\n  <dt>d</dt>\n  <data>{data}</data></{name}>\n</opencv_storage>\n"
        )
    }
}

/// Repeatability at `tolerance` pixels: of the first image's keypoints that `h` maps inside the second
/// image (`width` x `height`), the fraction with a keypoint of the second image within `tolerance`.
pub fn repeatability(
    first: &[Keypoint],
    second: &[Keypoint],
    h: &Homography,
    width: usize,
    height: usize,
    tolerance: f64,
) -> f64 {
    let mapped: Vec<[f64; 2]> = first
        .iter()
        .filter_map(|k| h.apply(f64::from(k.x), f64::from(k.y)))
        .filter(|p| p[0] >= 0.0 && p[1] >= 0.0 && p[0] < width as f64 && p[1] < height as f64)
        .collect();
    let hits = mapped
        .iter()
        .filter(|p| {
            second.iter().any(|k| {
                (f64::from(k.x) - p[0]).powi(2) + (f64::from(k.y) - p[1]).powi(2) <= tolerance * tolerance
            })
        })
        .count();
    hits as f64 / mapped.len().max(1) as f64
}

/// Whether `h` maps the first point of match `m` (first → second) within `tolerance` pixels of its matched
/// point (false for indices out of range).
pub fn match_is_right(
    first: &[Keypoint],
    second: &[Keypoint],
    m: &Match,
    h: &Homography,
    tolerance: f64,
) -> bool {
    let (Some(a), Some(b)) = (first.get(m.query), second.get(m.train)) else { return false };
    h.apply(f64::from(a.x), f64::from(a.y)).is_some_and(|p| {
        (f64::from(b.x) - p[0]).powi(2) + (f64::from(b.y) - p[1]).powi(2) <= tolerance * tolerance
    })
}

/// Matching precision at `tolerance` pixels: the fraction of `matches` (first → second) that
/// [`match_is_right`].
pub fn match_precision(
    first: &[Keypoint],
    second: &[Keypoint],
    matches: &[Match],
    h: &Homography,
    tolerance: f64,
) -> f64 {
    let right = matches.iter().filter(|m| match_is_right(first, second, m, h, tolerance)).count();
    right as f64 / matches.len().max(1) as f64
}

/// Fraction of `reference` keypoints with one of `ours` on the same level within `tolerance` pixels (of
/// the full-size image).
pub fn position_agreement(reference: &[Keypoint], ours: &[Keypoint], tolerance: f32) -> f64 {
    let hits = reference
        .iter()
        .filter(|r| {
            ours.iter().any(|o| {
                o.level == r.level && (o.x - r.x).powi(2) + (o.y - r.y).powi(2) <= tolerance * tolerance
            })
        })
        .count();
    hits as f64 / reference.len().max(1) as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grey8(w: usize, h: usize, f: impl Fn(usize, usize) -> u8) -> Grey8 {
        Grey8 { width: w, height: h, data: (0..w * h).map(|i| f(i % w, i / w)).collect() }
    }

    #[test]
    fn per_level_quotas_are_opencvs() {
        // cv2.ORB_create(500): 8 levels of 1.2.
        let q = OrbParams::default().per_level();
        // 500 (1 - 1/1.2) / (1 - 1.2^-8) = 108.6, then each level 1/1.2 of the one before.
        assert_eq!(&q[..3], &[109, 90, 75]);
        assert_eq!(q.len(), 8);
        assert_eq!(q.iter().sum::<usize>(), 500);
    }

    #[test]
    fn nine_contiguous_bits_wrap_around() {
        assert!(nine_in_a_row(0b1_1111_1111));
        assert!(!nine_in_a_row(0b1111_1111));
        // Bits 12..16 and 0..4 (wrapping): 9 in a row.
        assert!(nine_in_a_row(0b1111_0000_0000_0000 | 0b1_1111));
        assert!(!nine_in_a_row(0b1010_1010_1010_1010));
    }

    #[test]
    fn fast_finds_the_corner_of_a_bright_square_once() {
        // Brightest at its top-left corner, so that FAST's score has a strict maximum there (a flat square's
        // corner ties with its neighbours and strict non-maximum suppression drops it, as OpenCV's does).
        let img = grey8(40, 40, |x, y| {
            if (20..35).contains(&x) && (20..35).contains(&y) { (240 - x - y) as u8 } else { 20 }
        });
        let c = fast9(&img, 20);
        assert!(c.iter().any(|&(x, y, _)| x.abs_diff(20) <= 1 && y.abs_diff(20) <= 1), "{c:?}");
        // Non-maximum suppression: no two corners are neighbours.
        for (i, a) in c.iter().enumerate() {
            for b in &c[i + 1..] {
                assert!(a.0.abs_diff(b.0) > 1 || a.1.abs_diff(b.1) > 1);
            }
        }
        // A flat image has none.
        assert!(fast9(&grey8(40, 40, |_, _| 90), 20).is_empty());
    }

    /// FAST-9 by its definition: every arc of 9, every pixel, the score as the largest passing threshold
    /// minus one, and strict 3x3 non-maximum suppression.
    fn fast9_by_definition(img: &Grey8, t: u8) -> Vec<(usize, usize, f32)> {
        let (w, h) = (img.width, img.height);
        let at = |x: usize, y: usize| i32::from(img.data[y * w + x]);
        let mut score = vec![0i32; w * h];
        for y in 3..h - 3 {
            for x in 3..w - 3 {
                let v = at(x, y);
                let d: Vec<i32> = CIRCLE
                    .iter()
                    .map(|&(dx, dy)| at((x as isize + dx) as usize, (y as isize + dy) as usize) - v)
                    .collect();
                let best = (0..16)
                    .flat_map(|s| {
                        let arc: Vec<i32> = (0..9).map(|k| d[(s + k) % 16]).collect();
                        [*arc.iter().min().unwrap(), -*arc.iter().max().unwrap()]
                    })
                    .max()
                    .unwrap();
                if best > i32::from(t) {
                    score[y * w + x] = best - 1;
                }
            }
        }
        let mut out = vec![];
        for y in 3..h - 3 {
            for x in 3..w - 3 {
                let s = score[y * w + x];
                let neighbours = [(-1, -1), (0, -1), (1, -1), (-1, 0), (1, 0), (-1, 1), (0, 1), (1, 1)];
                if s > 0
                    && neighbours.iter().all(|&(dx, dy): &(isize, isize)| {
                        s > score[(y as isize + dy) as usize * w + (x as isize + dx) as usize]
                    })
                {
                    out.push((x, y, s as f32));
                }
            }
        }
        out
    }

    #[test]
    fn fast_equals_its_definition_on_random_textures() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(11);
        // Rows of 32, 32 + 7, 64, 16 and 32 + 16 + 6 pixels (blocks of 32 and 16 lanes and single pixels).
        for (w, h, t) in [(38, 30, 20u8), (45, 41, 10), (70, 23, 40), (22, 22, 0), (60, 25, 15)] {
            let coarse: Vec<u8> = (0..w * h).map(|_| rng.random::<u8>()).collect();
            // Blocks of 2x2 so that corners are neither everywhere nor nowhere.
            let img = grey8(w, h, |x, y| coarse[(y / 2) * w + x / 2]);
            let mut ours = fast9(&img, t);
            let mut reference = fast9_by_definition(&img, t);
            ours.sort_by_key(|c| (c.1, c.0));
            reference.sort_by_key(|c| (c.1, c.0));
            assert!(!reference.is_empty());
            assert_eq!(ours, reference, "{w}x{h}, threshold {t}");
        }
    }

    #[test]
    fn resize_keeps_a_constant_image_and_halves_exactly() {
        let flat = grey8(50, 40, |_, _| 77);
        let r = resize_linear_exact(&flat, 42, 33);
        assert!(r.data.iter().all(|&v| v == 77));
        // Halving averages each 2x2 block (weights 1/2, 1/2); .5 rounds up.
        let img = grey8(4, 2, |x, y| (x * 10 + y * 3) as u8);
        let r = resize_linear_exact(&img, 2, 1);
        // (0 + 10 + 3 + 13) / 4 = 6.5 -> 7; (20 + 30 + 23 + 33) / 4 = 26.5 -> 27.
        assert_eq!(r.data, vec![7, 27]);
    }

    #[test]
    fn the_circular_patch_is_opencvs() {
        // OpenCV's umax for a 31-pixel patch.
        assert_eq!(patch_rows(15), vec![15, 15, 15, 15, 14, 14, 14, 13, 13, 12, 11, 10, 9, 8, 6, 3, 0]);
    }

    #[test]
    fn the_centroid_points_to_the_bright_side() {
        let img = grey8(41, 41, |x, _| if x > 20 { 200 } else { 10 });
        let a = centroid_angle(&img, 20, 20, &patch_rows(15));
        assert!(!(1.0..359.0).contains(&a), "{a}");
        let img = grey8(41, 41, |_, y| if y > 20 { 200 } else { 10 });
        let a = centroid_angle(&img, 20, 20, &patch_rows(15));
        assert!((a - 90.0).abs() < 1.0, "{a}");
    }

    #[test]
    fn descriptors_survive_a_rotation_by_a_quarter_turn() {
        // A random texture and the same texture turned 90 degrees: matches must land where the turn sends
        // the keypoints.
        let n = 200;
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
        let coarse: Vec<f32> = (0..(n / 4) * (n / 4)).map(|_| rng.random::<f32>() * 255.0).collect();
        let a = Grey {
            width: n,
            height: n,
            data: (0..n * n).map(|i| coarse[(i / n / 4) * (n / 4) + (i % n) / 4]).collect(),
        };
        // rotated(x, y) = a(y, n - 1 - x): the point (x, y) of `a` goes to (n - 1 - y, x).
        let b = Grey {
            width: n,
            height: n,
            data: (0..n * n).map(|i| a.data[(n - 1 - i % n) * n + i / n]).collect(),
        };
        let p = OrbParams { features: 300, ..OrbParams::default() };
        let (oa, ob) = (Orb::detect(&a, &p).unwrap(), Orb::detect(&b, &p).unwrap());
        let m = match_descriptors(&oa.descriptors, &ob.descriptors, true);
        let h = Homography([[0.0, -1.0, (n - 1) as f64], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]);
        let precision = match_precision(&oa.keypoints, &ob.keypoints, &m, &h, 3.0);
        assert!(m.len() > 50 && precision > 0.8, "{} matches, precision {precision}", m.len());
    }

    #[test]
    fn same_image_same_keypoints() {
        let a =
            Grey { width: 120, height: 100, data: (0..12000).map(|i| ((i * 7919) % 251) as f32).collect() };
        let p = OrbParams::default();
        assert_eq!(Orb::detect(&a, &p).unwrap(), Orb::detect(&a, &p).unwrap());
    }

    #[test]
    fn bad_params_name_the_field() {
        let e = OrbParams { edge_threshold: 10, ..OrbParams::default() }.check().unwrap_err();
        assert!(e.to_string().contains("edge_threshold"), "{e}");
        let e = OrbParams { scale_factor: 1.0, ..OrbParams::default() }.check().unwrap_err();
        assert!(e.to_string().contains("scale_factor"), "{e}");
    }

    #[test]
    fn homography_xml_reads_the_oxford_file_and_round_trips() {
        let path = hri_data::test_file("vision-data/opencv-samples/H1to3p.xml");
        let h = Homography::read_opencv_xml(&path).unwrap();
        assert!((h.0[0][2] - 225.67123).abs() < 1e-4 && (h.0[2][2] - 1.0).abs() < 1e-12);
        let back = Homography::parse_opencv_xml(&h.to_opencv_xml("H13"), Path::new("x.xml")).unwrap();
        assert_eq!(back, h);
    }

    #[test]
    fn homography_xml_errors_say_where_and_what() {
        let bad = "<?xml version=\"1.0\"?>\n<opencv_storage>\n<H type_id=\"opencv-matrix\">\n<rows>3</rows><cols>3</cols><dt>d</dt>\n<data>1 0 0\n0 x 0 0 0 1</data></H></opencv_storage>";
        let e = Homography::parse_opencv_xml(bad, Path::new("h.xml")).unwrap_err().to_string();
        assert!(e.contains("h.xml:6") && e.contains("column 3") && e.contains("\"x\""), "{e}");
        let e = Homography::parse_opencv_xml("<a/>", Path::new("h.xml")).unwrap_err().to_string();
        assert!(e.contains("opencv-matrix"), "{e}");
        let short = bad.replace(" x", "");
        let e = Homography::parse_opencv_xml(&short, Path::new("h.xml")).unwrap_err().to_string();
        assert!(e.contains("9 numbers"), "{e}");
    }

    proptest::proptest! {
        #[test]
        fn descriptors_round_trip_through_hex(v in proptest::collection::vec(proptest::prelude::any::<u8>(), 32)) {
            let d: Descriptor = v.try_into().unwrap();
            proptest::prop_assert_eq!(descriptor_from_hex(&descriptor_to_hex(&d)), Some(d));
            proptest::prop_assert_eq!(descriptor_from_hex("0g"), None);
        }

        #[test]
        fn homography_xml_round_trips(v in proptest::collection::vec(-1e6f64..1e6, 9)) {
            let mut m = [[0.0; 3]; 3];
            for (i, x) in v.iter().enumerate() { m[i / 3][i % 3] = *x; }
            let h = Homography(m);
            let back = Homography::parse_opencv_xml(&h.to_opencv_xml("M"), Path::new("m.xml")).unwrap();
            proptest::prop_assert_eq!(back, h);
        }

        #[test]
        fn homography_xml_never_panics(s in "\\PC{0,300}") {
            let _ = Homography::parse_opencv_xml(&s, Path::new("f.xml"));
        }
    }
}
