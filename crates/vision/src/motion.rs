//! Candidates from motion: Shi-Tomasi corners ([`good_features`]), pyramidal Lucas-Kanade tracking with a
//! forward-backward check ([`LkParams`], [`track`]), and clustering of tracks by relative velocity into
//! candidate moving objects with their image regions ([`moving_clusters`]).
//!
//! This file is long because it follows OpenCV's `goodFeaturesToTrack` and `calcOpticalFlowPyrLK` step
//! by step (the parity tests compare point by point), with the window sampling both share; the clusters
//! built on the tracks follow, then the tests.
//!
//! The tracker follows Bouguet's pyramidal formulation as OpenCV implements it (Gaussian 5-tap pyramid,
//! Scharr derivatives of the previous image, a fixed window, Newton steps on the bilinearly interpolated
//! next image until the step is below `epsilon`, and a minimum-eigenvalue test), so that its output can be
//! compared point by point with `cv2.calcOpticalFlowPyrLK`. Two things differ in how, not what, it computes:
//! the derivatives are taken of each sampled window rather than stored as images (the two commute), and
//! windows are read and summed eight samples at a time with the `wide` crate's portable SIMD. It is written here because no maintained crate
//! offers it with the forward-backward check and OpenCV's conventions.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use wide::f32x8;

use crate::error::{Result, param};
use crate::grey::Grey;
use crate::grey::reflect;

impl Grey {
    /// Samples the `n` x `n` window whose top-left sample is at `(x0, y0)` into `out`, row-major with rows
    /// `stride` samples apart (`stride` a multiple of 8, at least `n`); the samples past `n` in each row are 0.
    /// Every sample of the window has the same sub-pixel offset, so the four bilinear weights are computed
    /// once and, away from the border, rows are read eight samples at a time without bounds arithmetic
    /// (OpenCV does the same).
    pub fn window_into(&self, x0: f32, y0: f32, n: usize, stride: usize, out: &mut Vec<f32>) {
        let stride = stride.max(n).div_ceil(8) * 8;
        out.clear();
        out.resize(n * stride, 0.0);
        match self.bilinear(x0, y0, n, stride) {
            Some(window) => {
                for (j, dst) in out.chunks_exact_mut(stride).enumerate() {
                    let chunks = dst.as_chunks_mut::<8>().0;
                    window.for_row(j, |k, v| chunks[k] = v.to_array());
                    dst[n..].iter_mut().for_each(|v| *v = 0.0);
                }
            }
            None => {
                for (j, dst) in out.chunks_exact_mut(stride).enumerate() {
                    for (i, o) in dst[..n].iter_mut().enumerate() {
                        *o = self.sample(x0 + i as f32, y0 + j as f32);
                    }
                }
            }
        }
    }

    /// The window at `(x0, y0)` for reading eight samples at a time, when it lies inside the image with room
    /// for rows of `stride + 1` samples; `None` near the border.
    fn bilinear(&self, x0: f32, y0: f32, n: usize, stride: usize) -> Option<Bilinear<'_>> {
        let (fx, fy) = (x0.floor(), y0.floor());
        let (ax, ay) = (x0 - fx, y0 - fy);
        let (ix, iy) = (fx as isize, fy as isize);
        let inside =
            ix >= 0 && iy >= 0 && (ix as usize) + stride < self.width && (iy as usize) + n < self.height;
        inside.then(|| Bilinear {
            img: self,
            origin: iy as usize * self.width + ix as usize,
            stride,
            weights: [(1.0 - ax) * (1.0 - ay), ax * (1.0 - ay), (1.0 - ax) * ay, ax * ay].map(f32x8::splat),
        })
    }

    /// Scharr derivatives of an image that already carries a border (from [`Grey::padded`]): computed for every
    /// sample but the outermost ring (left 0), row by row over slices so that the compiler vectorises it.
    fn scharr_of_padded(&self) -> (Grey, Grey) {
        let (w, h) = (self.width, self.height);
        let mut dx = vec![0.0f32; w * h];
        let mut dy = vec![0.0f32; w * h];
        if w >= 3 && h >= 3 {
            for y in 1..h - 1 {
                let u = &self.data[(y - 1) * w..y * w];
                let c = &self.data[y * w..(y + 1) * w];
                let d = &self.data[(y + 1) * w..(y + 2) * w];
                // Zipped offset slices rather than indices: no bounds checks, so the loops vectorise.
                let ox = &mut dx[y * w + 1..(y + 1) * w - 1];
                let cols = u.iter().zip(&u[2..]).zip(c.iter().zip(&c[2..])).zip(d.iter().zip(&d[2..]));
                for (o, (((u0, u2), (c0, c2)), (d0, d2))) in ox.iter_mut().zip(cols) {
                    *o = (3.0 * (u2 - u0) + 10.0 * (c2 - c0) + 3.0 * (d2 - d0)) * (1.0 / 32.0);
                }
                let oy = &mut dy[y * w + 1..(y + 1) * w - 1];
                let rows = (u.iter().zip(&u[1..]).zip(&u[2..])).zip(d.iter().zip(&d[1..]).zip(&d[2..]));
                for (o, (((u0, u1), u2), ((d0, d1), d2))) in oy.iter_mut().zip(rows) {
                    *o = (3.0 * (d0 - u0) + 10.0 * (d1 - u1) + 3.0 * (d2 - u2)) * (1.0 / 32.0);
                }
            }
        }
        (Grey { width: w, height: h, data: dx }, Grey { width: w, height: h, data: dy })
    }

    /// The image with a reflect-101 border of `pad` samples on every side.
    pub fn padded(&self, pad: usize) -> Grey {
        let (w, h) = (self.width + 2 * pad, self.height + 2 * pad);
        let p = pad as isize;
        let left: Vec<usize> = (0..pad as isize).map(|x| reflect(x - p, self.width)).collect();
        let right: Vec<usize> =
            (0..pad as isize).map(|x| reflect(self.width as isize + x, self.width)).collect();
        let mut data = Vec::with_capacity(w * h);
        for y in 0..h as isize {
            let row = &self.data[reflect(y - p, self.height) * self.width..][..self.width];
            data.extend(left.iter().map(|&x| row[x]));
            data.extend_from_slice(row);
            data.extend(right.iter().map(|&x| row[x]));
        }
        Grey { width: w, height: h, data }
    }

    /// One pyramid level down: 5-tap Gaussian `[1 4 6 4 1] / 16` each way, every second sample (OpenCV's
    /// `pyrDown`, size `(w + 1) / 2`).
    pub fn pyr_down(&self) -> Grey {
        let (sw, sh) = (self.width, self.height);
        let (w, h) = (sw.div_ceil(2), sh.div_ceil(2));
        // Vertical pass at the kept rows over whole rows (contiguous, so it vectorises), then horizontal at the
        // kept columns. The sums are whole numbers below 2^24, so the order of the passes changes nothing.
        let (mut vert, mut horiz) = (vec![0.0f32; sw], Vec::with_capacity(sw));
        let mut out = Vec::with_capacity(w * h);
        for y in 0..h {
            let cy = 2 * y as isize;
            let [r0, r1, r2, r3, r4]: [&[f32]; 5] =
                std::array::from_fn(|i| &self.data[reflect(cy + i as isize - 2, sh) * sw..][..sw]);
            let taps = r0.iter().zip(r1).zip(r2).zip(r3.iter().zip(r4));
            for (v, (((a, b), c), (d, e))) in vert.iter_mut().zip(taps) {
                *v = a + 4.0 * b + 6.0 * c + 4.0 * d + e;
            }
            // Horizontally at every column (contiguous, so it vectorises; twice the sums but no gathers), then
            // every second one is kept; the two columns at each edge reflect.
            let tap = |x: isize| vert[reflect(x, sw)];
            let edge = |x: usize| {
                let x = x as isize;
                tap(x - 2) + 4.0 * tap(x - 1) + 6.0 * tap(x) + 4.0 * tap(x + 1) + tap(x + 2)
            };
            horiz.clear();
            horiz.extend((0..2.min(sw)).map(edge));
            if sw > 4 {
                let taps = vert.iter().zip(&vert[1..]).zip(&vert[2..]).zip(vert[3..].iter().zip(&vert[4..]));
                horiz.extend(taps.map(|(((a, b), c), (d, e))| a + 4.0 * b + 6.0 * c + 4.0 * d + e));
            }
            horiz.extend((horiz.len()..sw).map(edge));
            // The sums are whole numbers: round half up by integer shift, as OpenCV's fixed point does.
            out.extend(horiz.iter().step_by(2).map(|&s| (((s as i32) + 128) >> 8) as f32));
        }
        Grey { width: w, height: h, data: out }
    }

    /// Scharr derivatives `(d/dx, d/dy)` in intensity per pixel (the kernel divided by 32; reflect-101 edges).
    pub fn scharr(&self) -> (Grey, Grey) {
        let (dx, dy) = self.padded(1).scharr_of_padded();
        let crop = |g: Grey| {
            let data = (1..=self.height)
                .flat_map(|y| g.data[y * g.width + 1..y * g.width + 1 + self.width].iter().copied())
                .collect();
            Grey { width: self.width, height: self.height, data }
        };
        (crop(dx), crop(dy))
    }
}

/// A window inside an image whose samples share one sub-pixel offset, read row by row in chunks of eight.
struct Bilinear<'a> {
    img: &'a Grey,
    origin: usize,
    stride: usize,
    weights: [f32x8; 4],
}

impl Bilinear<'_> {
    /// Calls `f(k, samples)` for the `k`-th chunk of eight interpolated samples of row `j`, `k` in
    /// `0..stride / 8` (samples past the window's width are real image samples, not zeros: callers mask them).
    #[inline(always)]
    fn for_row(&self, j: usize, mut f: impl FnMut(usize, f32x8)) {
        let w = self.img.width;
        let r0 = &self.img.data[self.origin + j * w..][..self.stride + 1];
        let r1 = &self.img.data[self.origin + (j + 1) * w..][..self.stride + 1];
        let [w00, w01, w10, w11] = self.weights;
        let (a, b) = (r0[..self.stride].as_chunks::<8>().0, r0[1..].as_chunks::<8>().0);
        let (c, d) = (r1[..self.stride].as_chunks::<8>().0, r1[1..].as_chunks::<8>().0);
        for k in 0..a.len().min(b.len()).min(c.len()).min(d.len()) {
            f(
                k,
                w00 * f32x8::from(a[k])
                    + w01 * f32x8::from(b[k])
                    + w10 * f32x8::from(c[k])
                    + w11 * f32x8::from(d[k]),
            );
        }
    }
}

/// Parameters of Shi-Tomasi corner detection (OpenCV's `goodFeaturesToTrack` with `blockSize` 3).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CornerParams {
    /// At most this many corners, strongest first.
    pub max_corners: usize,
    /// Corners weaker than this fraction of the strongest are dropped.
    pub quality: f64,
    /// Corners closer than this to a stronger one are dropped (pixels).
    pub min_distance: f64,
}

impl Default for CornerParams {
    fn default() -> Self {
        CornerParams { max_corners: 300, quality: 0.01, min_distance: 5.0 }
    }
}

/// Each sample of a row with its two right neighbours, for loops that the compiler vectorises.
fn taps3(r: &[f32]) -> impl Iterator<Item = ((&f32, &f32), &f32)> {
    r.iter().zip(&r[1..]).zip(&r[2..])
}

/// Shi-Tomasi corners: the smaller eigenvalue of the 3x3-summed structure tensor of Sobel derivatives,
/// local maxima above `quality` times the strongest, strongest first, at least `min_distance` apart.
pub fn good_features(img: &Grey, params: &CornerParams) -> Vec<[f32; 2]> {
    let (w, h) = (img.width, img.height);
    // Sobel products on a copy with a 2-sample reflect-101 border, so that the loops are plain slices; the ring
    // just outside the image is then set to the products reflected at the edge, as OpenCV's box filter sees them.
    let pad = 2;
    let p = img.padded(pad);
    let pw = p.width;
    let n = pw * p.height;
    let (mut gxx, mut gxy, mut gyy) = (vec![0.0f32; n], vec![0.0f32; n], vec![0.0f32; n]);
    for y in 1..p.height - 1 {
        let (u, c, d) = (
            &p.data[(y - 1) * pw..y * pw],
            &p.data[y * pw..(y + 1) * pw],
            &p.data[(y + 1) * pw..(y + 2) * pw],
        );
        // Zipped offset slices rather than indices: no bounds checks, so the loop vectorises.
        let row = y * pw + 1..(y + 1) * pw - 1;
        let (oxx, oxy, oyy) = (&mut gxx[row.clone()], &mut gxy[row.clone()], &mut gyy[row]);
        let outs = oxx.iter_mut().zip(oxy.iter_mut()).zip(oyy.iter_mut());
        for (((xx, xy), yy), ((((u0, u1), u2), ((c0, _), c2)), ((d0, d1), d2))) in
            outs.zip(taps3(u).zip(taps3(c)).zip(taps3(d)))
        {
            let sx = (u2 + 2.0 * c2 + d2) - (u0 + 2.0 * c0 + d0);
            let sy = (d0 + 2.0 * d1 + d2) - (u0 + 2.0 * u1 + u2);
            *xx = sx * sx;
            *xy = sx * sy;
            *yy = sy * sy;
        }
    }
    for g in [&mut gxx, &mut gxy, &mut gyy] {
        for y in pad..pad + h {
            g[y * pw + pad - 1] = g[y * pw + pad + 1.min(w - 1)];
            g[y * pw + pad + w] = g[y * pw + pad + w - 1 - 1.min(w - 1)];
        }
        let (above, below) = (pad + 1.min(h - 1), pad + h - 1 - 1.min(h - 1));
        g.copy_within(above * pw..(above + 1) * pw, (pad - 1) * pw);
        g.copy_within(below * pw..(below + 1) * pw, (pad + h) * pw);
    }
    // 3x3 box sums, separably, and the smaller eigenvalue, row by row: each padded row's horizontal sums are
    // computed once into a ring of three rows, so no full-size intermediate image is made.
    let hsum = |g: &[f32], yy: usize, out: &mut [f32]| {
        let r = &g[yy * pw + pad - 1..yy * pw + pad + w + 1];
        for (o, ((l, m), r)) in out.iter_mut().zip(taps3(r)) {
            *o = l + m + r;
        }
    };
    let mut ring = vec![0.0f32; 9 * w];
    let fill = |ring: &mut [f32], yy: usize| {
        let slot = yy % 3;
        for (k, g) in [&gxx, &gxy, &gyy].into_iter().enumerate() {
            hsum(g, yy, &mut ring[(3 * k + slot) * w..][..w]);
        }
    };
    fill(&mut ring, pad - 1);
    fill(&mut ring, pad);
    let mut eig: Vec<f32> = Vec::with_capacity(w * h);
    for y in 0..h {
        let yy = y + pad;
        fill(&mut ring, yy + 1);
        let boxed = |k: usize| {
            let r = |slot: usize| &ring[(3 * k + slot) * w..][..w];
            r(0).iter().zip(r(1)).zip(r(2)).map(|((a, b), c)| a + b + c)
        };
        eig.extend(
            boxed(0)
                .zip(boxed(1))
                .zip(boxed(2))
                .map(|((a, b), c)| 0.5 * ((a + c) - ((a - c) * (a - c) + 4.0 * b * b).sqrt())),
        );
    }
    let top = eig.iter().cloned().fold(0.0f32, f32::max);
    let thresh = top * params.quality as f32;
    let mut cands: Vec<(f32, usize, usize)> = Vec::new();
    for y in 1..h.saturating_sub(1) {
        for x in 1..w.saturating_sub(1) {
            let v = eig[y * w + x];
            if v <= thresh || v <= 0.0 {
                continue;
            }
            let is_max = (-1..=1isize).all(|j| {
                (-1..=1isize).all(|i| eig[(y as isize + j) as usize * w + (x as isize + i) as usize] <= v)
            });
            if is_max {
                cands.push((v, x, y));
            }
        }
    }
    cands.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.2.cmp(&b.2)).then(a.1.cmp(&b.1)));
    let d2 = params.min_distance * params.min_distance;
    // Accepted corners binned in square cells of side `min_distance`: a candidate is checked against the
    // corners of its own and the eight neighbouring cells only (OpenCV bins them the same way).
    let cell = params.min_distance.max(1.0);
    let (gw, gh) = ((w as f64 / cell).ceil() as usize + 1, (h as f64 / cell).ceil() as usize + 1);
    let mut grid: Vec<Vec<[f32; 2]>> = vec![Vec::new(); gw * gh];
    let mut out: Vec<[f32; 2]> = Vec::new();
    for (_, x, y) in cands {
        let p = [x as f32, y as f32];
        let (cx, cy) = ((x as f64 / cell) as usize, (y as f64 / cell) as usize);
        let near = (cy.saturating_sub(1)..=(cy + 1).min(gh - 1))
            .flat_map(|gy| (cx.saturating_sub(1)..=(cx + 1).min(gw - 1)).map(move |gx| gy * gw + gx));
        let mut cells = near;
        if cells
            .all(|g| grid[g].iter().all(|q| f64::from((q[0] - p[0]).powi(2) + (q[1] - p[1]).powi(2)) >= d2))
        {
            grid[cy * gw + cx].push(p);
            out.push(p);
            if out.len() == params.max_corners {
                break;
            }
        }
    }
    out
}

/// Parameters of the pyramidal Lucas-Kanade tracker (defaults as VISION.md's OpenCV reference call).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LkParams {
    /// Window side (odd), pixels.
    pub window: usize,
    /// Pyramid levels above the image (0: no pyramid).
    pub max_level: usize,
    /// Newton steps per level at most.
    pub iterations: usize,
    /// Stop when a step is shorter than this (pixels).
    pub epsilon: f32,
    /// A point is lost when the window's smaller structure-tensor eigenvalue per pixel (OpenCV's units) is
    /// below this.
    pub min_eigen: f32,
    /// Forward-backward check: a track whose backward track misses its start by more than this (pixels) is
    /// dropped. `None` skips the check.
    pub fb_max_error: Option<f32>,
}

impl Default for LkParams {
    fn default() -> Self {
        LkParams {
            window: 21,
            max_level: 3,
            iterations: 30,
            epsilon: 0.01,
            min_eigen: 1e-4,
            fb_max_error: Some(1.0),
        }
    }
}

impl LkParams {
    /// Checks the fields; the error names the bad one.
    pub fn check(&self) -> Result<()> {
        if self.window < 3 || self.window.is_multiple_of(2) || self.window > 101 {
            return Err(param("window", format!("{}: use an odd size from 3 to 101", self.window)));
        }
        if self.max_level > 8 {
            return Err(param("max_level", format!("{}: use 0 to 8 levels", self.max_level)));
        }
        if self.iterations == 0 {
            return Err(param("iterations", "must be at least 1"));
        }
        if !(self.epsilon > 0.0 && self.epsilon.is_finite()) {
            return Err(param("epsilon", format!("{} must be positive", self.epsilon)));
        }
        Ok(())
    }
}

/// A pyramid of an image, each level stored with a reflect-101 border one window wide (as OpenCV's), so
/// that windows near the edge are read without bounds arithmetic.
///
/// Unlike OpenCV's it holds no derivative images: the tracker differentiates each sampled window instead
/// (Scharr's kernel and bilinear interpolation are both convolutions, so they commute), which spares every
/// frame two full-size images to fill.
pub struct Pyramid {
    levels: Vec<Grey>,
    pad: usize,
    sizes: Vec<(usize, usize)>,
}

impl Pyramid {
    /// Builds `max_level + 1` levels (stopping early when a level would be smaller than the window).
    pub fn new(img: &Grey, params: &LkParams) -> Pyramid {
        let pad = params.window + 2;
        let mut levels = vec![img.padded(pad)];
        let mut sizes = vec![(img.width, img.height)];
        let mut current = std::borrow::Cow::Borrowed(img);
        while levels.len() <= params.max_level {
            let next = current.pyr_down();
            if next.width < params.window || next.height < params.window {
                break;
            }
            levels.push(next.padded(pad));
            sizes.push((next.width, next.height));
            current = std::borrow::Cow::Owned(next);
        }
        Pyramid { levels, pad, sizes }
    }
}

/// The previous image's `n` x `n` window at `(x0, y0)` and its Scharr derivatives (intensity per pixel),
/// each in rows of `stride` samples whose entries past `n` are 0. The window is sampled with a one-sample
/// margin and differentiated; inside the image this equals interpolating derivative images.
/// `big` and `out` are buffers kept between calls.
fn window_and_derivatives(
    img: &Grey,
    (x0, y0): (f32, f32),
    n: usize,
    stride: usize,
    big: &mut Vec<f32>,
    out: &mut [Vec<f32>; 3],
) {
    // Rows of the margin window leave room to read eight samples at column offsets 0, 1 and 2.
    let wide_stride = stride + 8;
    img.window_into(x0 - 1.0, y0 - 1.0, n + 2, wide_stride, big);
    for o in out.iter_mut() {
        o.clear();
        o.resize(n * stride, 0.0);
    }
    let [wi, wx, wy] = out;
    let (three, ten, scale) = (f32x8::splat(3.0), f32x8::splat(10.0), f32x8::splat(1.0 / 32.0));
    for j in 0..n {
        // Each of the three rows as chunks of eight from column offsets 0, 1 and 2.
        let rows = |r: usize| {
            let row = &big[(j + r) * wide_stride..][..wide_stride];
            [row, &row[1..], &row[2..]].map(|r| r.as_chunks::<8>().0)
        };
        let ([u0, u1, u2], [c0, c1, c2], [d0, d1, d2]) = (rows(0), rows(1), rows(2));
        let dst = j * stride..(j + 1) * stride;
        let (oi, ox, oy) = (
            wi[dst.clone()].as_chunks_mut::<8>().0,
            wx[dst.clone()].as_chunks_mut::<8>().0,
            wy[dst].as_chunks_mut::<8>().0,
        );
        for (k, ((oi, ox), oy)) in oi.iter_mut().zip(ox.iter_mut()).zip(oy.iter_mut()).enumerate() {
            let v = |r: &[[f32; 8]]| r.get(k).map_or(f32x8::ZERO, |c| f32x8::from(*c));
            let (u0, u1, u2) = (v(u0), v(u1), v(u2));
            let (c0, c1, c2) = (v(c0), v(c1), v(c2));
            let (d0, d1, d2) = (v(d0), v(d1), v(d2));
            *oi = c1.to_array();
            *ox = ((three * (u2 - u0) + ten * (c2 - c0) + three * (d2 - d0)) * scale).to_array();
            *oy = ((three * (d0 - u0) + ten * (d1 - u1) + three * (d2 - u2)) * scale).to_array();
        }
        for w in [&mut *wi, &mut *wx, &mut *wy] {
            w[j * stride + n..(j + 1) * stride].iter_mut().for_each(|v| *v = 0.0);
        }
    }
}

/// One tracked point.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Tracked {
    /// Where it is in the next image.
    pub next: [f32; 2],
    /// Whether it was tracked (not lost, and it passed the forward-backward check when asked).
    pub found: bool,
    /// Forward-backward error (pixels; NaN when not checked or lost).
    pub fb_error: f32,
}

fn track_one(prev: &Pyramid, next: &Pyramid, p: [f32; 2], params: &LkParams) -> Option<[f32; 2]> {
    let half = (params.window / 2) as isize;
    let levels = prev.levels.len().min(next.levels.len());
    // Window corners in padded coordinates.
    let pad = prev.pad as f32;
    let mut guess = [0.0f32; 2];
    let area = (params.window * params.window) as f32;
    // Window buffers, reused from level to level.
    let (mut big, mut windows, mut wj) = (Vec::new(), [Vec::new(), Vec::new(), Vec::new()], Vec::new());
    for level in (0..levels).rev() {
        let scale = 1.0 / (1u32 << level) as f32;
        let (px, py) = (p[0] * scale, p[1] * scale);
        let (img_i, img_j) = (&prev.levels[level], &next.levels[level]);
        let n = params.window;
        // Rows padded to whole 8-sample chunks; the padding's derivatives are 0, so it adds nothing below.
        let stride = n.div_ceil(8) * 8;
        let (x0, y0) = (px - half as f32 + pad, py - half as f32 + pad);
        window_and_derivatives(img_i, (x0, y0), n, stride, &mut big, &mut windows);
        let [wi, wx, wy] = &windows;
        // Eight partial sums per entry, so that the loop vectorises (OpenCV sums in single precision too).
        let (mut s11, mut s12, mut s22) = (f32x8::ZERO, f32x8::ZERO, f32x8::ZERO);
        let ((x8, xr), (y8, yr)) = (wx.as_chunks::<8>(), wy.as_chunks::<8>());
        for (x, y) in x8.iter().zip(y8) {
            let (x, y) = (f32x8::from(*x), f32x8::from(*y));
            s11 += x * x;
            s12 += x * y;
            s22 += y * y;
        }
        let total = |s: f32x8| s.to_array().iter().map(|&v| f64::from(v)).sum::<f64>();
        let (mut a11, mut a12, mut a22) = (total(s11), total(s12), total(s22));
        for (gx, gy) in xr.iter().zip(yr) {
            a11 += f64::from(gx * gx);
            a12 += f64::from(gx * gy);
            a22 += f64::from(gy * gy);
        }
        let det = a11 * a22 - a12 * a12;
        // OpenCV's test is on derivatives 32 times ours, scaled by 2^-20, per window pixel.
        let min_eig =
            (a22 + a11 - ((a11 - a22).powi(2) + 4.0 * a12 * a12).sqrt()) / 2.0 * 1024.0 / 1_048_576.0;
        if min_eig / f64::from(area) < f64::from(params.min_eigen) || det < 1e-9 {
            // OpenCV loses the point only at the finest level; a coarser level is skipped.
            if level == 0 {
                return None;
            }
            guess = [guess[0] * 2.0, guess[1] * 2.0];
            continue;
        }
        let mut q = [px + guess[0], py + guess[1]];
        let mut last = [0.0f32; 2];
        for it in 0..params.iterations {
            let (jx, jy) = (q[0] - half as f32 + pad, q[1] - half as f32 + pad);
            let (mut s1, mut s2) = (f32x8::ZERO, f32x8::ZERO);
            let ((i8, _), (x8, _), (y8, _)) = (wi.as_chunks::<8>(), wx.as_chunks::<8>(), wy.as_chunks::<8>());
            let per_row = stride / 8;
            match img_j.bilinear(jx, jy, n, stride) {
                // The next image's window is interpolated and compared on the fly, eight samples at a time.
                Some(window) => {
                    for r in 0..n {
                        let row = r * per_row..(r + 1) * per_row;
                        let (ii, xx, yy) = (&i8[row.clone()], &x8[row.clone()], &y8[row]);
                        window.for_row(r, |k, j| {
                            let diff = j - f32x8::from(ii[k]);
                            s1 += diff * f32x8::from(xx[k]);
                            s2 += diff * f32x8::from(yy[k]);
                        });
                    }
                }
                None => {
                    img_j.window_into(jx, jy, n, stride, &mut wj);
                    for (k, j) in wj.as_chunks::<8>().0.iter().enumerate() {
                        let diff = f32x8::from(*j) - f32x8::from(i8[k]);
                        s1 += diff * f32x8::from(x8[k]);
                        s2 += diff * f32x8::from(y8[k]);
                    }
                }
            }
            let (b1, b2) = (s1.reduce_add(), s2.reduce_add());
            let (b1, b2) = (f64::from(b1), f64::from(b2));
            let dxs = ((a12 * b2 - a22 * b1) / det) as f32;
            let dys = ((a12 * b1 - a11 * b2) / det) as f32;
            q = [q[0] + dxs, q[1] + dys];
            if !(q[0].is_finite() && q[1].is_finite()) {
                return None;
            }
            if dxs * dxs + dys * dys <= params.epsilon * params.epsilon {
                break;
            }
            // An oscillating step: settle half way, as OpenCV does.
            if it > 0 && (dxs + last[0]).abs() < 0.01 && (dys + last[1]).abs() < 0.01 {
                q = [q[0] - 0.5 * dxs, q[1] - 0.5 * dys];
                break;
            }
            last = [dxs, dys];
        }
        let out_of_image = |v: f32, n: usize| v < -(half as f32) || v > (n as f32) + half as f32;
        let (lw, lh) = next.sizes[level];
        if out_of_image(q[0], lw) || out_of_image(q[1], lh) {
            return None;
        }
        guess = [q[0] - px, q[1] - py];
        if level > 0 {
            guess = [guess[0] * 2.0, guess[1] * 2.0];
        }
    }
    Some([p[0] + guess[0], p[1] + guess[1]])
}

/// Tracks `points` from `prev` to `next` (in parallel over points), with the forward-backward check when
/// `params.fb_max_error` is set.
pub fn track_pyramids(
    prev: &Pyramid,
    next: &Pyramid,
    points: &[[f32; 2]],
    params: &LkParams,
) -> Vec<Tracked> {
    // Points in row bands, left to right: neighbouring windows share image rows, so tracking them one after
    // another finds those rows in cache (the pyramids of a 640x480 frame far exceed it). The output keeps the
    // input order.
    let band = |p: [f32; 2]| (p[1].max(0.0) as u32 / 32, p[0].max(0.0) as u32);
    let mut order: Vec<usize> = (0..points.len()).collect();
    order.sort_by_key(|&i| band(points[i]));
    let tracked: Vec<Tracked> = order
        .par_iter()
        .map(|&i| points[i])
        .map(|p| match track_one(prev, next, p, params) {
            None => Tracked { next: p, found: false, fb_error: f32::NAN },
            Some(q) => match params.fb_max_error {
                None => Tracked { next: q, found: true, fb_error: f32::NAN },
                Some(max) => {
                    let back = track_one(next, prev, q, params);
                    let err = back
                        .map_or(f32::INFINITY, |b| ((b[0] - p[0]).powi(2) + (b[1] - p[1]).powi(2)).sqrt());
                    Tracked { next: q, found: err <= max, fb_error: err }
                }
            },
        })
        .collect();
    let mut out = vec![Tracked { next: [f32::NAN; 2], found: false, fb_error: f32::NAN }; points.len()];
    for (&i, t) in order.iter().zip(tracked) {
        out[i] = t;
    }
    out
}

/// [`track_pyramids`] from two images.
pub fn track(prev: &Grey, next: &Grey, points: &[[f32; 2]], params: &LkParams) -> Result<Vec<Tracked>> {
    params.check()?;
    if (prev.width, prev.height) != (next.width, next.height) {
        return Err(param(
            "next",
            format!(
                "{}x{} differs from the previous image's {}x{}",
                next.width, next.height, prev.width, prev.height
            ),
        ));
    }
    Ok(track_pyramids(&Pyramid::new(prev, params), &Pyramid::new(next, params), points, params))
}

/// Tracks through a window of frames: where each surviving track started and ended.
#[derive(Clone, Debug, PartialEq)]
pub struct WindowTracks {
    /// Start positions (in the first frame) of the tracks followed to the last frame.
    pub start: Vec<[f32; 2]>,
    /// Their positions in the last frame.
    pub end: Vec<[f32; 2]>,
    /// Corners found in the first frame.
    pub corners: usize,
    /// The frames' width and height.
    pub size: (usize, usize),
    /// Frame-to-frame steps tracked (frames less one).
    pub steps: usize,
}

impl WindowTracks {
    /// Tracks whose mean speed over the window exceeds `min_speed` (pixels per step).
    pub fn moving(&self, min_speed: f32) -> usize {
        let steps = self.steps.max(1) as f32;
        self.start
            .iter()
            .zip(&self.end)
            .filter(|(a, b)| ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt() / steps > min_speed)
            .count()
    }
}

/// Follows the corners of the first of `frames` through every frame (frame to frame, each step checked
/// as `params` says); a track lost once is dropped. `frames` yields the images in order.
pub fn track_window(
    mut frames: impl Iterator<Item = Result<Grey>>,
    corners: &CornerParams,
    params: &LkParams,
) -> Result<WindowTracks> {
    params.check()?;
    let Some(first) = frames.next().transpose()? else {
        return Err(param("frames", "need at least one frame"));
    };
    let start = good_features(&first, corners);
    let mut pts = start.clone();
    let mut alive = vec![true; pts.len()];
    let mut prev = Pyramid::new(&first, params);
    let mut steps = 0;
    for img in frames {
        let img = img?;
        steps += 1;
        if (img.width, img.height) != (first.width, first.height) {
            return Err(param(
                "frames",
                format!("a {}x{} frame among {}x{} ones", img.width, img.height, first.width, first.height),
            ));
        }
        let next = Pyramid::new(&img, params);
        for (k, r) in track_pyramids(&prev, &next, &pts, params).iter().enumerate() {
            alive[k] &= r.found;
            pts[k] = r.next;
        }
        prev = next;
    }
    let keep: Vec<usize> = (0..pts.len()).filter(|&k| alive[k]).collect();
    Ok(WindowTracks {
        start: keep.iter().map(|&k| start[k]).collect(),
        end: keep.iter().map(|&k| pts[k]).collect(),
        corners: start.len(),
        size: (first.width, first.height),
        steps,
    })
}

/// A candidate moving object: tracks that moved together.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MovingCluster {
    /// Indices of its tracks.
    pub tracks: Vec<usize>,
    /// Mean velocity, pixels per frame.
    pub velocity: [f32; 2],
    /// Image region: `[x_min, y_min, x_max, y_max]` of its tracks' last positions.
    pub region: [f32; 4],
}

/// Parameters of [`moving_clusters`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ClusterParams {
    /// A track moves when its mean speed over the window exceeds this (pixels per frame).
    pub min_speed: f32,
    /// Two moving tracks belong together when their positions are closer than this (pixels) ...
    pub max_gap: f32,
    /// ... and their velocities differ by less than this (pixels per frame).
    pub max_velocity_difference: f32,
    /// Clusters with fewer tracks are dropped.
    pub min_tracks: usize,
}

impl Default for ClusterParams {
    fn default() -> Self {
        ClusterParams { min_speed: 0.5, max_gap: 40.0, max_velocity_difference: 0.8, min_tracks: 3 }
    }
}

/// Groups tracks (`start` and `end` positions over `frames` frames) into moving clusters: tracks slower than
/// `min_speed` are background; moving tracks are linked when near each other and moving alike (relative
/// velocity), and each connected group is a candidate object.
pub fn moving_clusters(
    start: &[[f32; 2]],
    end: &[[f32; 2]],
    frames: usize,
    params: &ClusterParams,
) -> Vec<MovingCluster> {
    let frames = frames.max(1) as f32;
    let vel: Vec<[f32; 2]> =
        start.iter().zip(end).map(|(a, b)| [(b[0] - a[0]) / frames, (b[1] - a[1]) / frames]).collect();
    let moving: Vec<usize> = (0..start.len())
        .filter(|&i| (vel[i][0].powi(2) + vel[i][1].powi(2)).sqrt() > params.min_speed)
        .collect();
    // Union-find over the moving tracks.
    let mut parent: Vec<usize> = (0..moving.len()).collect();
    fn find(p: &mut [usize], i: usize) -> usize {
        let mut r = i;
        while p[r] != r {
            r = p[r];
        }
        let mut i = i;
        while p[i] != r {
            let next = p[i];
            p[i] = r;
            i = next;
        }
        r
    }
    for a in 0..moving.len() {
        for b in a + 1..moving.len() {
            let (i, j) = (moving[a], moving[b]);
            let gap = ((end[i][0] - end[j][0]).powi(2) + (end[i][1] - end[j][1]).powi(2)).sqrt();
            let dv = ((vel[i][0] - vel[j][0]).powi(2) + (vel[i][1] - vel[j][1]).powi(2)).sqrt();
            if gap < params.max_gap && dv < params.max_velocity_difference {
                let (ra, rb) = (find(&mut parent, a), find(&mut parent, b));
                parent[ra] = rb;
            }
        }
    }
    let mut groups: std::collections::BTreeMap<usize, Vec<usize>> = std::collections::BTreeMap::new();
    for a in 0..moving.len() {
        let r = find(&mut parent, a);
        groups.entry(r).or_default().push(moving[a]);
    }
    groups
        .into_values()
        .filter(|g| g.len() >= params.min_tracks)
        .map(|tracks| {
            let n = tracks.len() as f32;
            let velocity = [
                tracks.iter().map(|&i| vel[i][0]).sum::<f32>() / n,
                tracks.iter().map(|&i| vel[i][1]).sum::<f32>() / n,
            ];
            let mut region = [f32::INFINITY, f32::INFINITY, f32::NEG_INFINITY, f32::NEG_INFINITY];
            for &i in &tracks {
                region[0] = region[0].min(end[i][0]);
                region[1] = region[1].min(end[i][1]);
                region[2] = region[2].max(end[i][0]);
                region[3] = region[3].max(end[i][1]);
            }
            MovingCluster { tracks, velocity, region }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn blob(w: usize, h: usize, cx: f32, cy: f32) -> Grey {
        let data = (0..w * h)
            .map(|i| {
                let (x, y) = ((i % w) as f32, (i / w) as f32);
                let r2 = (x - cx).powi(2) + (y - cy).powi(2);
                let stripes = 40.0 * ((x * 0.35).sin() * (y * 0.27).cos());
                (100.0 + 120.0 * (-r2 / 60.0).exp() + stripes).clamp(0.0, 255.0)
            })
            .collect();
        Grey { width: w, height: h, data }
    }

    #[test]
    fn a_known_shift_is_recovered() {
        let a = blob(120, 100, 60.0, 50.0);
        // The same texture moved by (2.5, -1.25).
        let b = Grey {
            width: 120,
            height: 100,
            data: (0..120 * 100).map(|i| a.sample((i % 120) as f32 - 2.5, (i / 120) as f32 + 1.25)).collect(),
        };
        let pts = good_features(&a, &CornerParams { max_corners: 40, ..CornerParams::default() });
        assert!(pts.len() >= 10);
        let t = track(&a, &b, &pts, &LkParams::default()).unwrap();
        let inner: Vec<_> = pts
            .iter()
            .zip(&t)
            .filter(|(p, r)| r.found && p[0] > 15.0 && p[0] < 105.0 && p[1] > 15.0 && p[1] < 85.0)
            .collect();
        assert!(inner.len() >= 5);
        for (p, r) in inner {
            assert!(
                (r.next[0] - p[0] - 2.5).abs() < 0.15 && (r.next[1] - p[1] + 1.25).abs() < 0.15,
                "{p:?} {r:?}"
            );
        }
    }

    #[test]
    fn scharr_matches_the_kernel_with_reflected_edges() {
        let g = Grey { width: 7, height: 5, data: (0..35).map(|i| ((i * 37) % 23) as f32).collect() };
        let (dx, dy) = g.scharr();
        for y in 0..5isize {
            for x in 0..7isize {
                let p = |i: isize, j: isize| g.at(x + i, y + j);
                let gx =
                    3.0 * (p(1, -1) - p(-1, -1)) + 10.0 * (p(1, 0) - p(-1, 0)) + 3.0 * (p(1, 1) - p(-1, 1));
                let gy =
                    3.0 * (p(-1, 1) - p(-1, -1)) + 10.0 * (p(0, 1) - p(0, -1)) + 3.0 * (p(1, 1) - p(1, -1));
                let i = (y * 7 + x) as usize;
                assert!(
                    (dx.data[i] - gx / 32.0).abs() < 1e-5 && (dy.data[i] - gy / 32.0).abs() < 1e-5,
                    "{x},{y}"
                );
            }
        }
    }

    #[test]
    fn differentiating_a_sampled_window_equals_sampling_the_derivative_images() {
        // The tracker's shortcut: Scharr and bilinear interpolation commute, inside the image and near its
        // edge (where both read the same reflected border), and the padding past the window is 0.
        let g = blob(90, 70, 40.0, 30.0);
        let padded = g.padded(23);
        let (dx, dy) = padded.scharr_of_padded();
        let (n, stride) = (21, 24);
        for &(x0, y0) in &[(30.25f32, 27.75f32), (23.5, 23.125), (60.9, 41.3), (2.5, 3.5)] {
            let (mut big, mut out) = (Vec::new(), [Vec::new(), Vec::new(), Vec::new()]);
            window_and_derivatives(&padded, (x0, y0), n, stride, &mut big, &mut out);
            let [wi, wx, wy] = &out;
            for j in 0..n {
                for i in 0..stride {
                    let k = j * stride + i;
                    let (x, y) = (x0 + i as f32, y0 + j as f32);
                    let expect = |img: &Grey| if i < n { img.sample(x, y) } else { 0.0 };
                    assert!((wi[k] - expect(&padded)).abs() < 1e-3, "I at {x0},{y0} ({i},{j})");
                    assert!((wx[k] - expect(&dx)).abs() < 1e-3, "Ix at {x0},{y0} ({i},{j})");
                    assert!((wy[k] - expect(&dy)).abs() < 1e-3, "Iy at {x0},{y0} ({i},{j})");
                }
            }
        }
    }

    #[test]
    fn pyr_down_is_the_reflected_five_tap_filter_rounded() {
        // Odd and even sizes, and sizes too small for the vectorised interior.
        for (w, h) in [(13, 9), (12, 10), (4, 3), (1, 1)] {
            let g = Grey { width: w, height: h, data: (0..w * h).map(|i| ((i * 53) % 256) as f32).collect() };
            let d = g.pyr_down();
            assert_eq!((d.width, d.height), (w.div_ceil(2), h.div_ceil(2)));
            let k = [1.0f32, 4.0, 6.0, 4.0, 1.0];
            for y in 0..d.height {
                for x in 0..d.width {
                    let mut s = 0.0;
                    for (j, kj) in k.iter().enumerate() {
                        for (i, ki) in k.iter().enumerate() {
                            s += kj
                                * ki
                                * g.at(2 * x as isize + i as isize - 2, 2 * y as isize + j as isize - 2);
                        }
                    }
                    assert_eq!(d.data[y * d.width + x], ((s as i32 + 128) >> 8) as f32, "{w}x{h} at {x},{y}");
                }
            }
        }
    }

    #[test]
    fn clusters_group_tracks_that_move_together() {
        let start = vec![
            [10.0, 10.0],
            [12.0, 11.0],
            [14.0, 9.0],
            [100.0, 100.0],
            [102.0, 101.0],
            [104.0, 99.0],
            [50.0, 50.0],
        ];
        let mut end = start.clone();
        for e in end.iter_mut().take(3) {
            e[0] += 10.0;
        }
        for e in end.iter_mut().skip(3).take(3) {
            e[1] -= 10.0;
        }
        let c = moving_clusters(&start, &end, 10, &ClusterParams::default());
        assert_eq!(c.len(), 2);
        assert!(c.iter().all(|c| c.tracks.len() == 3 && !c.tracks.contains(&6)));
    }
}
